"""The host's own kinematics services: forward kinematics and an IK search of the arm.

These answer `get_forward_kinematics` and `search_ik_solution` from the simulator's
model (the arm chain lwr_base → TCP, which no calibration error touches). The IK is a
damped least-squares iteration on the model's geometric Jacobian, within the joint
limits, started at the request's start configuration and then at seeded random
restarts (a start whose error stalls is given up); the solution nearest the start wins.
It is the host's service, not the framework's solver.
"""

from __future__ import annotations

import numpy as np

from euroc_description import robot
from euroc_sim.trajectory import TcpLimits

IK_POSITION_TOLERANCE = 1e-5  # m
IK_ANGLE_TOLERANCE = 1e-4  # rad
IK_ITERATIONS = 150
IK_RESTARTS = 40
IK_DAMPING = 0.02
# A start whose pose error has not fallen by IK_STALL_GAIN (relative) within
# IK_STALL_ITERATIONS iterations is given up: it sits in a local minimum, where an
# unreachable pose leaves every start (a converging one falls far faster).
IK_STALL_ITERATIONS = 20
IK_STALL_GAIN = 1e-3


def arm_fk(world, q7) -> np.ndarray:
    return world.model.arm_fk(q7)


def _pose_error(T: np.ndarray, target: np.ndarray) -> np.ndarray:
    dp = target[:3, 3] - T[:3, 3]
    dR = target[:3, :3] @ T[:3, :3].T
    angle = np.arccos(np.clip((np.trace(dR) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-9:
        w = np.zeros(3)
    else:
        axis = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
        norm = np.linalg.norm(axis)
        if norm < 1e-9:  # angle near pi: take the axis from the symmetric part
            vals, vecs = np.linalg.eigh((dR + dR.T) / 2.0)
            axis = vecs[:, np.argmax(vals)]
            norm = 1.0
        w = axis / norm * angle
    return np.concatenate([dp, w])


def _solve_from(model, q0, target, lower, upper) -> np.ndarray | None:
    q = np.clip(q0.astype(float).copy(), lower, upper)
    lam2 = IK_DAMPING**2
    best, gained = np.inf, 0
    for i in range(IK_ITERATIONS):
        err = _pose_error(model.arm_fk(q), target)
        if (
            np.linalg.norm(err[:3]) < IK_POSITION_TOLERANCE
            and np.linalg.norm(err[3:]) < IK_ANGLE_TOLERANCE
        ):
            return q
        size = float(np.linalg.norm(err))
        if size < best * (1.0 - IK_STALL_GAIN):
            best, gained = size, i
        elif i - gained >= IK_STALL_ITERATIONS:
            return None
        J = model.arm_jacobian(q)
        dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), err)
        step = np.max(np.abs(dq))
        if step > 0.5:
            dq *= 0.5 / step
        q = np.clip(q + dq, lower, upper)
    return None


def arm_reach(model) -> tuple[np.ndarray, float]:
    """The shoulder (lwr_link_2's origin, on joint 1's axis: the same point in lwr_base
    for every configuration) and the farthest the TCP can be from it: the lengths from
    the shoulder to the elbow (lwr_link_4), to the wrist (lwr_link_6) and to the TCP,
    which the joints turn about but never stretch."""
    F = model.forward(np.zeros(robot.N_JOINTS))
    base = np.linalg.inv(F["lwr_base"])
    points = [(base @ F[f])[:3, 3] for f in ("lwr_link_2", "lwr_link_4", "lwr_link_6", "tcp")]
    reach = sum(float(np.linalg.norm(b - a)) for a, b in zip(points, points[1:], strict=False))
    return points[0], reach


def search_ik(world, start, target: np.ndarray, limits) -> np.ndarray | None:
    """The arm configuration within limits nearest to `start` reaching `target`, or None.

    A target farther from the shoulder than the arm reaches is None at once (else every
    restart runs all its iterations: seconds, and more on a loaded machine)."""
    shoulder, reach = arm_reach(world.model)
    if np.linalg.norm(np.asarray(target, dtype=float)[:3, 3] - shoulder) > reach + 1e-6:
        return None
    lower = np.array([limits[j].lower for j in robot.ARM_JOINTS])
    upper = np.array([limits[j].upper for j in robot.ARM_JOINTS])
    start = np.asarray(start, dtype=float)
    rng = np.random.default_rng(0)  # the same request always gets the same answer
    solutions = []
    first = _solve_from(world.model, start, target, lower, upper)
    if first is not None:
        solutions.append(first)
    for k in range(IK_RESTARTS):
        if len(solutions) >= 3 or (first is not None and k >= 5):
            break
        seed = rng.uniform(lower, upper)
        q = _solve_from(world.model, seed, target, lower, upper)
        if q is not None:
            solutions.append(q)
    if not solutions:
        return None
    return min(solutions, key=lambda q: float(np.linalg.norm(q - start)))


def tcp_limit_spec(world, joint_idx, base_q12, limits) -> TcpLimits:
    """Cartesian TCP limits for a path over the joints `joint_idx` (interface indices).

    The TCP is taken in the world frame, so the linear axes count; joints outside the
    path keep their values from `base_q12`. `limits` is (translational velocity,
    translational acceleration, rotational velocity, rotational acceleration).
    """
    base = np.asarray(base_q12, dtype=float).copy()
    idx = list(joint_idx)

    def fk(q_path):
        q = base.copy()
        q[idx] = q_path
        T = world.model.forward(q)["tcp"]
        return T[:3, 3], T[:3, :3]

    tv, ta, rv, ra = (float(v) for v in limits)
    return TcpLimits(
        fk=fk,
        max_velocity=tv,
        max_angular_velocity=rv,
        max_acceleration=ta,
        max_angular_acceleration=ra,
    )
