"""Where a step's time went: simulated and wall seconds per kind of module call.

The ROS layer measures every service call and action goal with `CallTimes.measure(name)`;
the state machine takes a `snapshot()` when a step starts and logs `since(snapshot)` with
its outcome, so that each transition line says what the step's time was spent on
("capture 9× 31.2 s (wall 20.4 s), move_to_joints 10× 40.1 s ..."). Nothing here talks
to ROS: the clocks are passed in.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass(frozen=True)
class Spent:
    name: str
    count: int
    sim: float
    wall: float

    def __str__(self) -> str:
        return f"{self.name} {self.count}× {self.sim:.1f} s (wall {self.wall:.1f} s)"


class CallTimes:
    def __init__(self, sim_clock: Callable[[], float], wall_clock=time.monotonic):
        self._sim, self._wall = sim_clock, wall_clock
        self._lock = threading.Lock()
        self._totals: dict[str, tuple[int, float, float]] = {}

    @contextmanager
    def measure(self, name: str):
        s0, w0 = self._sim(), self._wall()
        try:
            yield
        finally:
            ds, dw = self._sim() - s0, self._wall() - w0
            with self._lock:
                n, s, w = self._totals.get(name, (0, 0.0, 0.0))
                self._totals[name] = (n + 1, s + ds, w + dw)

    def snapshot(self) -> dict[str, tuple[int, float, float]]:
        with self._lock:
            return dict(self._totals)

    def since(self, before: dict[str, tuple[int, float, float]]) -> list[Spent]:
        """The calls made since `before` (a snapshot), the most simulated time first."""
        out = []
        for name, (n, s, w) in self.snapshot().items():
            n0, s0, w0 = before.get(name, (0, 0.0, 0.0))
            if n > n0:
                out.append(Spent(name, n - n0, s - s0, w - w0))
        return sorted(out, key=lambda x: -x.sim)


def describe(spent: list[Spent]) -> str:
    return ", ".join(str(x) for x in spent) if spent else "no module calls"
