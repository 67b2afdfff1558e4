"""Waits in simulated time: they end when the clock has advanced, or at their wall bound
when it stops."""

import time

from euroc_common.clock import WALL_FLOOR, sleep_sim, wall_bound


class Clock:
    """A simulated clock that advances by ``step`` at each reading, up to ``stops_at``."""

    def __init__(self, step=0.01, stops_at=float("inf")):
        self.t, self.step, self.stops_at = 0.0, step, stops_at

    def __call__(self):
        self.t = min(self.t + self.step, self.stops_at)
        return self.t


def test_a_wait_ends_when_the_clock_has_advanced():
    clock = Clock()
    assert sleep_sim(0.5, clock, wall_limit=5.0)
    assert clock.t >= 0.5


def test_a_clock_that_stops_ends_the_wait_at_its_wall_bound():
    clock = Clock(stops_at=0.1)
    t0 = time.monotonic()
    assert not sleep_sim(0.5, clock, wall_limit=0.05)
    assert time.monotonic() - t0 < 2.0  # ended at its bound, not held for ever
    assert clock.t == 0.1


def test_a_stop_ends_the_wait_and_the_bound_grows_with_the_wait():
    assert not sleep_sim(1.0, Clock(step=0.0), stop=lambda: True)
    assert wall_bound(0.01) == WALL_FLOOR and wall_bound(1.0) > WALL_FLOOR
