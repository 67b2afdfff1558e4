"""Which framework modules are up, and which came back as a new process.

The launch files respawn vision, motion, grasping and the observer when their node dies.
A module is known by its node's identity, (XML-RPC URI, pid): a respawned node registers
under the same name with a new pid (and port). The ROS layer asks the master and the
node itself (``ros_modules.probe_node``); this core turns its answers into events:

- ``down``: the node that was up does not answer ``misses`` polls in a row (dead, or its
  master entry gone; one slow answer is not a death);
- ``back``: a node answers with an identity other than the last one seen up: a new
  process, which has lost what the old one held (the map, a grip watch), so the state
  machine rebuilds it;
- ``up``: the same node answers again after a probe that failed (a slow answer, not a
  restart): nothing to rebuild.

``generation(module)`` counts the downs and comebacks: a call that started in one
generation and ends in another lost its module while it ran.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field


@dataclass(frozen=True)
class ModuleEvent:
    module: str
    kind: str  # "down" | "back" | "up"
    identity: Hashable | None = None

    def __str__(self) -> str:
        return f"{self.module} {self.kind}" + (f" ({self.identity})" if self.identity else "")


@dataclass
class _State:
    identity: Hashable | None = None  # the last identity seen up
    up: bool = False
    generation: int = 0
    restarts: int = 0
    down_since: float | None = None
    missed: int = 0  # polls in a row without an answer


@dataclass
class ModuleWatch:
    """``nodes``: module name -> its node's name. ``probe(node)``: the node's identity,
    or None when it does not answer. ``clock()``: seconds (for how long one is down).
    ``misses``: the polls in a row without an answer that make a module down."""

    nodes: dict[str, str]
    probe: Callable[[str], Hashable | None]
    clock: Callable[[], float]
    misses: int = 2
    states: dict[str, _State] = field(init=False)

    def __post_init__(self):
        self.states = {m: _State() for m in self.nodes}

    def poll(self) -> list[ModuleEvent]:
        """Probes every module once; the events since the last poll."""
        events = []
        for module, node in self.nodes.items():
            ev = self._update(module, self.probe(node))
            if ev is not None:
                events.append(ev)
        return events

    def _update(self, module: str, identity) -> ModuleEvent | None:
        s = self.states[module]
        if identity is None:
            s.missed += 1
            if not s.up or s.missed < self.misses:
                return None
            s.up, s.down_since = False, self.clock()
            s.generation += 1
            return ModuleEvent(module, "down")
        s.missed = 0
        known = s.identity
        was_up = s.up
        s.up, s.down_since, s.identity = True, None, identity
        if known is None:
            return None  # first seen: the module as the run started with it
        if identity != known:
            s.restarts += 1
            if was_up:  # restarted between two polls: it was down in between
                s.generation += 1
            s.generation += 1
            return ModuleEvent(module, "back", identity)
        if not was_up:
            s.generation += 1
            return ModuleEvent(module, "up", identity)
        return None

    def down(self) -> list[str]:
        """The modules seen up once and not answering now."""
        return [m for m, s in self.states.items() if s.identity is not None and not s.up]

    def down_for(self, module: str) -> float:
        """Seconds the module has been down (0 when up)."""
        s = self.states[module]
        return 0.0 if s.down_since is None else self.clock() - s.down_since

    def generation(self, module: str) -> int:
        return self.states[module].generation

    def restarts(self) -> dict[str, int]:
        return {m: s.restarts for m, s in self.states.items()}
