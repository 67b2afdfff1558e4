"""Telemetry to joint states, without ROS: which names and numbers go where."""

from __future__ import annotations

from collections.abc import Sequence

from euroc_observer.errors import RelayError


def _expected_names() -> tuple[str, ...]:
    from euroc_description.robot import JOINT_NAMES

    return JOINT_NAMES


def joint_state_fields(
    joint_names: Sequence[str],
    position: Sequence[float],
    torque: Sequence[float],
    expected: Sequence[str] | None = None,
) -> tuple[list[str], list[float], list[float]]:
    """``(name, position, effort)`` of a JointState from the telemetry's measured part.

    Every joint of ``expected`` (default: the interface's 12) must be named once;
    ``position`` has one entry per name; ``torque`` one per name, or none (then the
    efforts stay empty, as JointState allows). Raises :class:`RelayError` otherwise.
    """
    expected = tuple(_expected_names() if expected is None else expected)
    names = [str(n) for n in joint_names]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise RelayError(f"joint_names: '{dup}' appears more than once")
    missing = [n for n in expected if n not in names]
    if missing:
        raise RelayError(f"joint_names: missing {', '.join(missing)} (got {len(names)} names)")
    if len(position) != len(names):
        raise RelayError(f"measured.position: {len(position)} entries for {len(names)} joint names")
    if len(torque) not in (0, len(names)):
        raise RelayError(f"measured.torque: {len(torque)} entries for {len(names)} joint names")
    return names, [float(v) for v in position], [float(v) for v in torque]
