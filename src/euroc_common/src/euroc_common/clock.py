"""Waits in simulated time, bounded in wall time.

A node waits for simulated seconds to pass (a settle, a sampling period) by the clock the
simulator publishes. A clock that stops (the scene ended, the simulator died or hangs)
must not hold the caller for ever: each wait gives up after a bound in wall time and says
so. ROS-free: the clock is the caller's (``rospy.get_time`` in a node).
"""

from __future__ import annotations

import time
from collections.abc import Callable

# the wall bound of a wait of s simulated seconds: max(WALL_FLOOR, WALL_PER_SIM_SECOND * s);
# the framework's runs reach a real-time factor of 0.2 and more on 2 cores (the bound
# holds down to 1/20 of real time)
WALL_FLOOR = 2.0
WALL_PER_SIM_SECOND = 20.0
POLL = 0.002  # wall s between two readings of the clock


def wall_bound(seconds: float) -> float:
    return max(WALL_FLOOR, WALL_PER_SIM_SECOND * max(0.0, float(seconds)))


def sleep_sim(
    seconds: float,
    now: Callable[[], float],
    wall_limit: float | None = None,
    stop: Callable[[], bool] = lambda: False,
    poll: float = POLL,
) -> bool:
    """Waits until ``now()`` (simulated time) has advanced by ``seconds``; False if the
    wall bound (``wall_limit``, else ``wall_bound(seconds)``) passed first or ``stop()``
    said so."""
    end = now() + max(0.0, float(seconds))
    limit = wall_bound(seconds) if wall_limit is None else float(wall_limit)
    deadline = time.monotonic() + limit
    while now() < end:
        if stop() or time.monotonic() >= deadline:
            return False
        time.sleep(poll)
    return True


__all__ = ["sleep_sim", "wall_bound", "WALL_FLOOR", "WALL_PER_SIM_SECOND"]
