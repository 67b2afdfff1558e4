"""The observer's stop conditions: per phase and relaxation level, with what each means.

A phase arms, in the phases near the table first (index 0), a condition on the tool
force, then one condition per arm joint (external torque, ``|>``, a fraction of the
joint's torque limit ``robot.TORQUE_LIMITS``) and, in the phases near the table
(approach, grasp, place), one on the tool force (magnitude of the force at the TCP,
``|>``, newtons). Free motion and transport arm no tool force: the force at the TCP is
solved from the joint torques through the Jacobian, and near the straight-up home pose
(a singular configuration) the torque noise alone reads as kilonewtons. The winning team
used thresholds of 50–90 % of the torque limits; here each phase starts at its base
fraction and each relaxation level adds ``step`` until 90 % is reached: that level is
the phase's last, and asking for more recommends aborting (return home). A threshold
that the present value already exceeds (the arm still presses where a stop left it) is
not watched until the next arming, so that the motion out of the contact can start. The
tool force threshold grows by ``force_step`` of its base per level.

Stop now: the armed list plus one condition that always holds (an external torque below
1e9 Nm), so that the indices of the armed conditions keep their meaning and the extra
index says "stopped on request".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from euroc_description import robot
from euroc_observer.errors import ObserverError

FREE_MOTION, APPROACH, GRASP, TRANSPORT, PLACE = (
    "free_motion",
    "approach",
    "grasp",
    "transport",
    "place",
)
STOP_NOW = "stop_now"
PHASES = (FREE_MOTION, APPROACH, GRASP, TRANSPORT, PLACE)
JOINT_TORQUE = "joint_ext_torque_threshold"
TOOL_FORCE = "tool_force_threshold"
MAX_FRACTION = 0.9
ALWAYS_THRESHOLD = 1e9


class ConditionError(ObserverError):
    """An unknown phase or a bad relaxation level."""


@dataclass(frozen=True)
class PhasePolicy:
    joint_fraction: float  # level 0: fraction of each joint's torque limit
    tool_force: float | None  # level 0: N, magnitude at the TCP; None: not armed
    joint_meaning: str
    force_meaning: str
    step: float = 0.1  # fraction added per level
    force_step: float = 0.5  # of the base tool force, added per level

    @property
    def max_level(self) -> int:
        return int(math.floor((MAX_FRACTION - self.joint_fraction) / self.step + 1e-9))


DEFAULT_POLICIES: dict[str, PhasePolicy] = {
    FREE_MOTION: PhasePolicy(0.5, None, "collision during free motion", ""),
    APPROACH: PhasePolicy(
        0.5, 20.0, "contact of the arm on approach", "gripper touched something on approach"
    ),
    GRASP: PhasePolicy(
        0.6, 40.0, "arm pushed while grasping or lifting", "gripper pushed while grasping"
    ),
    TRANSPORT: PhasePolicy(0.5, None, "collision while carrying the object", ""),
    PLACE: PhasePolicy(
        0.5, 15.0, "contact of the arm while placing", "touch-down or contact while placing"
    ),
}


@dataclass(frozen=True)
class Condition:
    """One stop condition as sent (fields of euroc_c2_msgs/StopCondition) and its meaning."""

    condition_type: str
    joint_name: str
    operator: str
    threshold: float
    direction: tuple[float, float, float]
    meaning: str

    def describe(self) -> str:
        what = f"external torque {self.joint_name}" if self.joint_name else "tool force"
        unit = "Nm" if self.condition_type == JOINT_TORQUE else "N"
        return f"{what} {self.operator} {self.threshold:.3g} {unit}: {self.meaning}"


def phase_conditions(phase: str, level: int, policies=None) -> list[Condition]:
    """The conditions of a phase at a level (0 = strictest; see ``max_level``)."""
    policies = policies or DEFAULT_POLICIES
    if phase not in policies:
        raise ConditionError(f"unknown phase {phase!r} (one of {', '.join(policies)})")
    p = policies[phase]
    level = int(level)
    if level < 0 or level > p.max_level:
        raise ConditionError(f"phase {phase}: level {level} outside 0..{p.max_level}")
    frac = min(MAX_FRACTION, p.joint_fraction + p.step * level)
    out = []
    if p.tool_force is not None:
        force = p.tool_force * (1.0 + p.force_step * level)
        out.append(
            Condition(
                TOOL_FORCE,
                "",
                "|>",
                force,
                (0.0, 0.0, 0.0),
                f"{p.force_meaning} (tool force above {force:.0f} N; {phase}, level {level})",
            )
        )
    for j in robot.ARM_JOINTS:
        limit = robot.TORQUE_LIMITS[j]
        out.append(
            Condition(
                JOINT_TORQUE,
                j,
                "|>",
                frac * limit,
                (0.0, 0.0, 0.0),
                f"{p.joint_meaning} ({j} above {frac * 100:.0f} % of {limit:g} Nm; "
                f"{phase}, level {level})",
            )
        )
    return out


def above_present(conditions, values):
    """Conditions that do not hold already. When the arm still presses where a stop left
    it (some present value above its threshold; the motor may even saturate, and the
    other joints' external torques swing as the contact unloads), every joint threshold is
    raised to ``MAX_FRACTION`` of its limit and the conditions that hold are not watched
    until the next arming (threshold 1e9, so that the indices keep their meaning)."""
    conditions = list(conditions)
    holding = [
        c.operator == "|>" and math.isfinite(v) and abs(v) >= c.threshold
        for c, v in zip(conditions, values, strict=True)
    ]
    if not any(holding):
        return conditions
    out = []
    for c, v, h in zip(conditions, values, holding, strict=True):
        if h:
            out.append(
                Condition(
                    c.condition_type,
                    c.joint_name,
                    c.operator,
                    ALWAYS_THRESHOLD,
                    c.direction,
                    f"{c.meaning}; not watched: {abs(v):.3g} present at arming",
                )
            )
        elif c.condition_type == JOINT_TORQUE:
            t = max(c.threshold, MAX_FRACTION * robot.TORQUE_LIMITS[c.joint_name])
            out.append(
                Condition(
                    c.condition_type,
                    c.joint_name,
                    c.operator,
                    t,
                    c.direction,
                    f"{c.meaning}; at {MAX_FRACTION * 100:.0f} %: contact at arming",
                )
            )
        else:
            out.append(c)
    return out


def max_level(phase: str, policies=None) -> int:
    policies = policies or DEFAULT_POLICIES
    if phase not in policies:
        raise ConditionError(f"unknown phase {phase!r}")
    return policies[phase].max_level


def stop_now_condition(reason: str) -> Condition:
    """A condition that holds at once (any external torque is below 1e9 Nm)."""
    return Condition(
        JOINT_TORQUE,
        robot.ARM_JOINTS[0],
        "|<",
        ALWAYS_THRESHOLD,
        (0.0, 0.0, 0.0),
        f"stop now: {reason or 'requested'}",
    )


def parse_stop_reason(text: str) -> int | None:
    """The index i of ``stop_condition <i>`` in a move_along_joint_path stop_reason
    (ASCII digits only: ``str.isdigit`` also holds for '²', which ``int`` refuses)."""
    parts = str(text).split("stop_condition")
    if len(parts) < 2:
        return None
    digits = ""
    for ch in parts[1].strip():
        if ch not in "0123456789":
            break
        digits += ch
    return int(digits) if digits else None


class ConditionBook:
    """What was sent last and what each index meant (pure bookkeeping; no ROS).

    ``arm`` records an armed phase; ``stop_now`` the temporary list with the extra
    condition; ``restore`` goes back to the armed list; ``explain(index)`` tells what an
    index of the list active at the stop meant (a stop-now index stays explainable after
    the restore until the next ``arm``).
    """

    def __init__(self):
        self.phase = ""
        self.level = 0
        self.armed: list[Condition] = []
        self.stop_now_index: int | None = None
        self.stop_now_reason = ""

    def arm(self, phase: str, level: int, policies=None, present=None) -> list[Condition]:
        """Arm a phase; ``present`` (one value per condition, or None) raises thresholds
        that the present values already exceed (see `above_present`)."""
        conds = phase_conditions(phase, level, policies)
        if present is not None:
            conds = above_present(conds, present)
        self.phase, self.level, self.armed = phase, int(level), conds
        self.stop_now_index = None
        return conds

    def stop_now(self, reason: str) -> list[Condition]:
        self.stop_now_index = len(self.armed)
        self.stop_now_reason = reason
        return [*self.armed, stop_now_condition(reason)]

    def explain(self, index: int) -> tuple[Condition, str, int] | None:
        """(condition, phase, level) for an index, or None if unknown."""
        if self.stop_now_index is not None and index == self.stop_now_index:
            return stop_now_condition(self.stop_now_reason), STOP_NOW, self.level
        if 0 <= index < len(self.armed):
            return self.armed[index], self.phase, self.level
        return None
