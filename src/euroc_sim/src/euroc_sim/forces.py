"""External torques, the wrench at the TCP and the interface's stop conditions.

External torque = measured joint torque - the model's own torque (gravity, inertia of
the commanded motion, and the load declared with `set_object_load`). The wrench at the
TCP is the least-squares solution of J^T w = tau_ext over the arm's 7 joints. Stop
conditions compare either one joint's external torque or the TCP force (projected on
a direction in the TCP frame, or its magnitude) with a threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from euroc_description import robot
from euroc_sim.errors import RequestError

CONDITION_TYPES = ("joint_ext_torque_threshold", "tool_force_threshold")
OPERATORS = ("<", ">", "|<", "|>")
WRENCH_DAMPING = 0.02  # m: damping of the torque-to-wrench least squares


@dataclass(frozen=True)
class StopCondition:
    kind: str
    operator: str
    threshold: float
    joint: str = ""
    direction: np.ndarray | None = None  # unit vector in the TCP frame; None = magnitude

    def value(self, ext_torque: dict[str, float], force_tcp: np.ndarray) -> float:
        if self.kind == "joint_ext_torque_threshold":
            return float(ext_torque[self.joint])
        if self.direction is None:
            return float(np.linalg.norm(force_tcp))
        return float(np.dot(force_tcp, self.direction))

    def holds(self, value: float) -> bool:
        t = self.threshold
        if self.operator == "<":
            return value < t
        if self.operator == ">":
            return value > t
        if self.operator == "|<":
            return abs(value) < t
        return abs(value) > t


def parse_conditions(msgs) -> list[StopCondition]:
    """Validates `euroc_c2_msgs/StopCondition` messages (duck-typed)."""
    out = []
    for i, c in enumerate(msgs):
        where = f"conditions[{i}]"
        if c.condition_type not in CONDITION_TYPES:
            raise RequestError(
                f"{where}: condition_type {c.condition_type!r} is not one of {CONDITION_TYPES}"
            )
        if c.condition_operator not in OPERATORS:
            raise RequestError(
                f"{where}: condition_operator {c.condition_operator!r} is not one of {OPERATORS}"
            )
        threshold = float(c.threshold)
        if not math.isfinite(threshold):
            raise RequestError(f"{where}: threshold must be finite, not {threshold}")
        if c.condition_type == "joint_ext_torque_threshold":
            if c.joint_name not in robot.ARM_JOINTS:
                raise RequestError(
                    f"{where}: joint_name {c.joint_name!r} is not an arm joint "
                    f"(external torques are measured on {', '.join(robot.ARM_JOINTS)})"
                )
            out.append(
                StopCondition(c.condition_type, c.condition_operator, threshold, c.joint_name)
            )
            continue
        d = np.array([c.force_direction.x, c.force_direction.y, c.force_direction.z], dtype=float)
        if not np.all(np.isfinite(d)):
            raise RequestError(f"{where}: force_direction must be finite")
        n = float(np.linalg.norm(d))
        direction = None if n < 1e-12 else d / n
        out.append(
            StopCondition(c.condition_type, c.condition_operator, threshold, direction=direction)
        )
    return out


def first_holding(
    conditions: list[StopCondition], ext_torque: dict[str, float], force_tcp: np.ndarray
) -> int | None:
    """Index of the first condition that holds, or None."""
    for i, c in enumerate(conditions):
        if c.holds(c.value(ext_torque, force_tcp)):
            return i
    return None


def tcp_wrench(J_world: np.ndarray, tau_ext: np.ndarray, R_world_tcp: np.ndarray) -> np.ndarray:
    """The wrench [force, torque] the environment exerts on the TCP, in the TCP frame.

    J_world is the 6x7 geometric Jacobian (linear rows first) of the TCP in a frame with
    the world's orientation; tau_ext the arm's 7 external torques (measured - model), so
    that tau_ext = -J^T w: a held mass m reads w = (0, 0, -m g) in world axes.
    """
    # Damped least squares: near a singular arm (e.g. upright) the wrench is unobservable
    # in some directions, and plain least squares would amplify the torque noise there.
    J = np.asarray(J_world, dtype=float)
    w = -np.linalg.solve(J @ J.T + WRENCH_DAMPING**2 * np.eye(6), J @ np.asarray(tau_ext, float))
    R = np.asarray(R_world_tcp)[:3, :3]
    return np.concatenate([R.T @ w[:3], R.T @ w[3:]])


def load_torques(J_point_world: np.ndarray, mass: float, gravity: float) -> np.ndarray:
    """Arm torques that hold a point mass (Jacobian of its point, linear rows, world)."""
    return J_point_world[:3].T @ np.array([0.0, 0.0, mass * gravity])
