"""Poses, rotations and transforms.

A pose is ``[x, y, z, roll, pitch, yaw]`` (metres, radians) with the URDF convention
``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.  Quaternions are ``[x, y, z, w]`` (ROS order).
Transforms are 4x4 homogeneous matrices; ``T_a_b`` maps coordinates in ``b`` to ``a``.
ROS messages are handled by duck typing, so that nothing here imports ROS.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _vec(values, n: int, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{what} needs {n} numbers, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3x3 rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(R) -> np.ndarray:
    """Roll, pitch, yaw of a rotation (pitch in [-pi/2, pi/2]; at gimbal lock roll = 0)."""
    R = np.asarray(R, dtype=float)[:3, :3]
    if math.hypot(R[0, 0], R[1, 0]) > 1e-12:
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:
        yaw = math.atan2(-R[0, 1], R[1, 1])
    cy, sy = math.cos(yaw), math.sin(yaw)
    m0 = cy * R[0] + sy * R[1]  # rows 0 and 1 of Rz(-yaw) @ R = Ry(pitch) @ Rx(roll)
    m1 = cy * R[1] - sy * R[0]
    pitch = math.atan2(-R[2, 0], m0[0])
    roll = math.atan2(-m1[2], m1[1])
    return np.array([roll, pitch, yaw])


def make_transform(R=None, t=None) -> np.ndarray:
    """4x4 from a 3x3 rotation (default identity) and a translation (default zero)."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float)[:3, :3]
    if t is not None:
        T[:3, 3] = _vec(t, 3, "translation")
    return T


def pose_to_matrix(pose) -> np.ndarray:
    """[x, y, z, roll, pitch, yaw] → 4x4."""
    p = _vec(pose, 6, "pose")
    T = np.eye(4)
    T[:3, :3] = rpy_to_matrix(p[3], p[4], p[5])
    T[:3, 3] = p[:3]
    return T


def matrix_to_pose(T) -> np.ndarray:
    """4x4 → [x, y, z, roll, pitch, yaw]."""
    T = np.asarray(T, dtype=float)
    return np.concatenate([T[:3, 3], matrix_to_rpy(T)])


def invert_transform(T) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    T = np.asarray(T, dtype=float)
    out = np.eye(4)
    Rt = T[:3, :3].T
    out[:3, :3] = Rt
    out[:3, 3] = -Rt @ T[:3, 3]
    return out


def compose_poses(*poses) -> np.ndarray:
    """Pose of the chain pose_1 · pose_2 · … (each a pose [6])."""
    T = np.eye(4)
    for p in poses:
        T = T @ pose_to_matrix(p)
    return matrix_to_pose(T)


def quaternion_normalize(q) -> np.ndarray:
    q = _vec(q, 4, "quaternion")
    n = np.linalg.norm(q)
    if n < 1e-12:
        raise ValueError("quaternion has zero norm")
    return q / n


def quaternion_to_matrix(q) -> np.ndarray:
    """[x, y, z, w] (normalised here) → 3x3 rotation."""
    x, y, z, w = quaternion_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(R) -> np.ndarray:
    """3x3 (or 4x4) rotation → [x, y, z, w] with w >= 0."""
    m = np.asarray(R, dtype=float)[:3, :3]
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + m[0, 0] - m[1, 1] - m[2, 2], 1e-300))
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] >= m[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + m[1, 1] - m[0, 0] - m[2, 2], 1e-300))
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(max(1.0 + m[2, 2] - m[0, 0] - m[1, 1], 1e-300))
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Roll, pitch, yaw → [x, y, z, w]."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    q = np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )
    return -q if q[3] < 0 else q


def quaternion_to_rpy(q) -> np.ndarray:
    return matrix_to_rpy(quaternion_to_matrix(q))


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton product a ⊗ b of [x, y, z, w] quaternions: the rotation R_a @ R_b."""
    ax, ay, az, aw = _vec(a, 4, "quaternion")
    bx, by, bz, bw = _vec(b, 4, "quaternion")
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def quaternion_conjugate(q) -> np.ndarray:
    x, y, z, w = _vec(q, 4, "quaternion")
    return np.array([-x, -y, -z, w])


def quaternion_angle(a, b) -> float:
    """Angle (rad, in [0, pi]) of the rotation between two orientations."""
    d = abs(float(np.dot(quaternion_normalize(a), quaternion_normalize(b))))
    return 2.0 * math.acos(min(1.0, d))


def rotation_angle(R) -> float:
    """Angle (rad) of a rotation matrix."""
    R = np.asarray(R, dtype=float)[:3, :3]
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))


def pose_to_position_quaternion(pose) -> tuple[np.ndarray, np.ndarray]:
    p = _vec(pose, 6, "pose")
    return p[:3].copy(), rpy_to_quaternion(*p[3:])


def position_quaternion_to_matrix(position, quaternion) -> np.ndarray:
    return make_transform(quaternion_to_matrix(quaternion), position)


def matrix_to_position_quaternion(T) -> tuple[np.ndarray, np.ndarray]:
    T = np.asarray(T, dtype=float)
    return T[:3, 3].copy(), matrix_to_quaternion(T)


def _as_matrix(pose_or_matrix) -> np.ndarray:
    arr = np.asarray(pose_or_matrix, dtype=float)
    if arr.shape == (4, 4):
        return arr
    return pose_to_matrix(arr)


def msg_to_matrix(msg) -> np.ndarray:
    """geometry_msgs/Pose-like (``.position.x/y/z``, ``.orientation.x/y/z/w``) → 4x4.

    A ``Transform``-like object (``.translation``, ``.rotation``) is accepted as well.
    """
    pos = getattr(msg, "position", None)
    rot = getattr(msg, "orientation", None)
    if pos is None or rot is None:
        pos = getattr(msg, "translation", None)
        rot = getattr(msg, "rotation", None)
    if pos is None or rot is None:
        raise TypeError(f"{type(msg).__name__} has no position/orientation")
    return position_quaternion_to_matrix([pos.x, pos.y, pos.z], [rot.x, rot.y, rot.z, rot.w])


def msg_to_pose(msg) -> np.ndarray:
    """geometry_msgs/Pose-like → [x, y, z, roll, pitch, yaw]."""
    return matrix_to_pose(msg_to_matrix(msg))


def _simple_pose():
    return SimpleNamespace(
        position=SimpleNamespace(x=0.0, y=0.0, z=0.0),
        orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0),
    )


def to_pose_msg(pose_or_matrix, factory=None):
    """A pose [6] or 4x4 → a Pose-like object.

    ``factory`` builds an empty pose whose ``.position`` and ``.orientation`` can be
    assigned to field by field, e.g. ``geometry_msgs.msg.Pose``; without it a
    SimpleNamespace with the same attributes is returned.
    """
    T = _as_matrix(pose_or_matrix)
    position, q = matrix_to_position_quaternion(T)
    msg = (factory or _simple_pose)()
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    (msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w) = (
        float(v) for v in q
    )
    return msg
