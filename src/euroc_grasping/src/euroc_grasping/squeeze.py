"""The commanded closing width: how far below the object's width the PG70 is told to close.

The PG70 is position controlled; it presses with ``robot.grip_force(measured,
commanded)``, which grows with the squeeze (measured - commanded width). Two fingers with
friction coefficient mu hold a weight m g when 2 mu F >= m g. We ask for
``F = clamp(safety * m * g / (2 mu), min_force, max_force)`` and choose the smallest
squeeze at which the force law reaches it (bisection on `robot.grip_force`, so that the
law's constants live in one place). ``min_force`` covers what the weight does not:
transport accelerations and the torque of an off-centre grip (a 5 cm, 0.1 kg cube held
10 of 10 times with 20 N per finger in pybullet; 50 N squeezed it off centre).

The weight also turns the object about the closing line when the grip is off its centre
of mass: each finger's contact, a line a finger wide across the object, holds a torque of
at most mu F ``TORSION_RADIUS`` (the mean lever of friction spread over that line), so the
two hold ``turn_safety * torque`` when ``F >= turn_safety * torque / (2 mu r)``. A grasp
that needs more than the fingers can press on its width is not taken (a 0.5 kg handle
gripped 10.7 cm from its centre turned by 16 degrees as it was lifted and 36 in transport).
"""

from __future__ import annotations

from euroc_description import robot
from euroc_grasping.errors import GraspingError

TORSION_RADIUS = robot.FINGER_WIDTH / 4.0  # m: mean |lever| over a line a finger wide


def required_force(
    mass: float,
    friction: float = 1.0,
    safety: float = 4.0,
    min_force: float = 20.0,
    max_force: float = 60.0,
    gravity: float = robot.GRAVITY,
) -> float:
    """Per-finger clamping force (N) that holds ``mass`` with the given safety factor."""
    if not friction > 0 or not safety > 0 or mass < 0:
        raise GraspingError("friction and safety must be > 0, mass >= 0")
    if not 0 < min_force <= max_force:
        raise GraspingError("need 0 < min_force <= max_force")
    need = safety * mass * gravity / (2.0 * friction)
    return min(max(need, min_force), max_force, robot.GRIPPER_MAX_FORCE)


def turn_force(torque: float, friction: float = 1.0, safety: float = 2.0) -> float:
    """Per-finger clamping force (N) whose friction holds ``safety`` times ``torque``
    (N m, about the closing line) with both fingers' contact lines."""
    if not friction > 0 or not safety > 0 or torque < 0:
        raise GraspingError("friction and safety must be > 0, torque >= 0")
    return safety * torque / (2.0 * friction * TORSION_RADIUS)


def strongest(width: float) -> float:
    """The most a finger presses on an object of ``width`` (closed fully on it)."""
    return min(robot.GRIPPER_MAX_FORCE, robot.grip_force(width, 0.0))


def squeeze_for_force(width: float, force: float, tol: float = 1e-6) -> float:
    """Smallest squeeze (m) at which the PG70 presses with at least ``force`` on an object
    of ``width`` (bounded by the width itself: the command cannot go below 0)."""
    if width <= 0:
        raise GraspingError(f"object width must be > 0, got {width}")
    if robot.grip_force(width, width) >= force:
        return 0.0
    lo, hi = 0.0, width
    if robot.grip_force(width, 0.0) < force:
        return width
    while hi - lo > tol:
        mid = (lo + hi) / 2.0
        if robot.grip_force(width, width - mid) >= force:
            hi = mid
        else:
            lo = mid
    return hi


def closing_command(
    width: float, mass: float, hold: float = 0.0, **force_kw
) -> tuple[float, float]:
    """(commanded closing width, expected per-finger force) for an object width and mass;
    ``hold``: a force (N) the grip needs at least besides (``turn_force``), bounded by
    what the fingers can press on that width."""
    force = max(required_force(mass, **force_kw), min(hold, strongest(width)))
    s = squeeze_for_force(width, force)
    cmd = max(0.0, width - s)
    return cmd, robot.grip_force(width, cmd)
