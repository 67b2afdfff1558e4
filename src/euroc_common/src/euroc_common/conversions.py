"""Conversions between euroc_msgs messages and numpy, without importing ROS.

Messages are duck-typed: a VoxelGrid is anything with the fields of euroc_msgs/VoxelGrid,
a quaternion anything with ``x, y, z, w`` (or a sequence in ``xyzw`` order, as ROS), a
vector anything with ``x, y, z`` (or a sequence of three).

Voxel arrays are indexed ``grid[ix, iy, iz]``; the message stores them x fastest
(``data[ix + size_x * (iy + size_y * iz)]``), which is numpy's Fortran order for that
shape.
"""

import math

import numpy as np

from euroc_common.errors import ConversionError

FREE = 0
OCCUPIED = 1
UNKNOWN = 2

# Angle below which two rotations count as the same symmetry (radians).
_SAME_ROTATION = 1e-6


# --------------------------------------------------------------------------- voxels


def voxelgrid_to_numpy(msg):
    """Return ``(grid[ix, iy, iz] uint8, origin[3], resolution)`` from a VoxelGrid message."""
    size = (int(msg.size_x), int(msg.size_y), int(msg.size_z))
    resolution = float(msg.resolution)
    if not resolution > 0.0 or not math.isfinite(resolution):
        raise ConversionError("resolution", f"must be a finite number > 0, got {resolution}")
    data = msg.data
    if isinstance(data, bytes | bytearray | memoryview):
        flat = np.frombuffer(data, dtype=np.uint8)
    else:
        flat = np.asarray(data, dtype=np.int64)
        if flat.size and (flat.min() < 0 or flat.max() > 255):
            raise ConversionError("data", "values must fit in uint8")
        flat = flat.astype(np.uint8)
    expected = size[0] * size[1] * size[2]
    if flat.size != expected:
        raise ConversionError(
            "data",
            f"has {flat.size} cells, size_x*size_y*size_z = {size[0]}*{size[1]}*{size[2]}"
            f" = {expected}",
        )
    if flat.size and flat.max() > UNKNOWN:
        bad = int(np.argmax(flat > UNKNOWN))
        raise ConversionError(f"data[{bad}]", f"value {int(flat[bad])} is not 0, 1 or 2")
    grid = flat.reshape(size, order="F").copy()
    origin = np.array([msg.origin.x, msg.origin.y, msg.origin.z], dtype=float)
    return grid, origin, resolution


def numpy_to_voxelgrid(grid, origin, resolution, header=None, msg_class=None):
    """Fill a VoxelGrid message from ``grid[ix, iy, iz]`` (values 0, 1, 2).

    ``msg_class`` builds an empty message (e.g. ``euroc_msgs.msg.VoxelGrid``); its
    ``origin`` must be a Point-like object. ``header`` is copied in when given.
    """
    if msg_class is None:
        raise ConversionError("msg_class", "a message class (euroc_msgs.msg.VoxelGrid) is needed")
    arr = np.asarray(grid)
    if arr.ndim != 3:
        raise ConversionError("grid", f"must be 3-D [ix, iy, iz], got shape {arr.shape}")
    if arr.size and (arr.min() < 0 or arr.max() > UNKNOWN):
        raise ConversionError("grid", "values must be 0 (free), 1 (occupied) or 2 (unknown)")
    resolution = float(resolution)
    if not resolution > 0.0 or not math.isfinite(resolution):
        raise ConversionError("resolution", f"must be a finite number > 0, got {resolution}")
    o = np.asarray(origin, dtype=float).reshape(-1)
    if o.shape != (3,) or not np.all(np.isfinite(o)):
        raise ConversionError("origin", f"must be 3 finite numbers, got {origin!r}")
    msg = msg_class()
    if header is not None:
        msg.header = header
    msg.origin.x, msg.origin.y, msg.origin.z = (float(v) for v in o)
    msg.resolution = resolution
    msg.size_x, msg.size_y, msg.size_z = (int(n) for n in arr.shape)
    msg.data = arr.astype(np.uint8).tobytes(order="F")
    return msg


def voxel_indices(points, origin, resolution):
    """Integer cell indices ``[n, 3]`` of points ``[n, 3]`` (may lie outside the grid)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return np.floor((p - np.asarray(origin, dtype=float)) / float(resolution)).astype(np.int64)


def voxel_centers(indices, origin, resolution):
    """Centres ``[n, 3]`` of the cells with indices ``[n, 3]``."""
    i = np.asarray(indices, dtype=float).reshape(-1, 3)
    return np.asarray(origin, dtype=float) + (i + 0.5) * float(resolution)


# --------------------------------------------------------------------------- rotations


def _quat_xyzw(q):
    if hasattr(q, "w"):
        v = np.array([q.x, q.y, q.z, q.w], dtype=float)
    else:
        v = np.asarray(q, dtype=float).reshape(-1)
    if v.shape != (4,) or not np.all(np.isfinite(v)):
        raise ConversionError("quaternion", f"needs 4 finite numbers (x, y, z, w), got {q!r}")
    n = np.linalg.norm(v)
    if n < 1e-9:
        raise ConversionError("quaternion", "has zero norm")
    return v / n


def _vector3(v):
    if v is None:
        return np.zeros(3)
    if hasattr(v, "x"):
        a = np.array([v.x, v.y, v.z], dtype=float)
    else:
        a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConversionError("axis", f"needs 3 finite numbers, got {v!r}")
    return a


def quaternion_to_matrix(q):
    """3x3 rotation of a quaternion (``xyzw`` sequence or object with x, y, z, w)."""
    x, y, z, w = _quat_xyzw(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def axis_angle_matrix(axis, angle):
    """3x3 rotation by ``angle`` about the unit vector ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def rotation_angle(r_a, r_b):
    """Angle (radians, 0..pi) of the rotation between two 3x3 rotations."""
    c = (np.trace(np.asarray(r_a).T @ np.asarray(r_b)) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


def _pose(pose):
    t = np.asarray(pose, dtype=float)
    if t.shape != (4, 4) or not np.all(np.isfinite(t)):
        raise ConversionError("pose", f"must be a finite 4x4 matrix, got shape {t.shape}")
    return t


def _axis_or_none(axis):
    a = _vector3(axis)
    n = np.linalg.norm(a)
    return None if n < 1e-9 else a / n


def _discrete_group(discrete_quats):
    """The identity plus the given rotations, duplicates removed."""
    rotations = [np.eye(3)]
    for q in discrete_quats or ():
        r = quaternion_to_matrix(q)
        if all(rotation_angle(r, s) > _SAME_ROTATION for s in rotations):
            rotations.append(r)
    return rotations


def apply_symmetries(pose, discrete_quats=(), axis=None, continuous_steps=36):
    """Equivalent 4x4 poses ``pose @ S`` for the shape's symmetries ``S``.

    ``discrete_quats`` are rotations in the object frame (the identity need not be
    among them); ``axis`` the continuous symmetry axis (``None`` or zero: none), sampled
    at ``continuous_steps`` angles. The first pose returned is ``pose`` itself; all share
    its position (the symmetries turn about the object's origin).
    """
    t = _pose(pose)
    a = _axis_or_none(axis)
    if a is not None and int(continuous_steps) < 1:
        raise ConversionError("continuous_steps", f"must be >= 1, got {continuous_steps}")
    spins = [np.eye(3)]
    if a is not None:
        steps = int(continuous_steps)
        spins = [axis_angle_matrix(a, 2.0 * math.pi * k / steps) for k in range(steps)]
    found = []
    for d in _discrete_group(discrete_quats):
        for s in spins:
            r = t[:3, :3] @ d @ s
            if all(rotation_angle(r, e[:3, :3]) > _SAME_ROTATION for e in found):
                e = t.copy()
                e[:3, :3] = r
                found.append(e)
    return found


def nearest_equivalent(pose, reference, discrete_quats=(), axis=None):
    """The pose equivalent to ``pose`` whose rotation is nearest ``reference``'s.

    Both are 4x4; the position of ``pose`` is kept. A continuous symmetry is resolved
    exactly (not sampled). Returns ``(pose_4x4, angle_to_reference)``.
    """
    t = _pose(pose)
    r_ref = _pose(reference)[:3, :3]
    a = _axis_or_none(axis)
    best, best_angle = None, math.inf
    for d in _discrete_group(discrete_quats):
        r = t[:3, :3] @ d
        if a is not None:
            # Maximise trace(r_ref^T r R(a, theta)): A cos(theta) + B sin(theta) + const.
            m = r_ref.T @ r
            k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            coef_cos = np.trace(m) - a @ m @ a
            coef_sin = np.trace(m @ k)
            r = r @ axis_angle_matrix(a, math.atan2(coef_sin, coef_cos))
        angle = rotation_angle(r_ref, r)
        if angle < best_angle - 1e-12:
            best, best_angle = r, angle
    out = t.copy()
    out[:3, :3] = best
    return out, best_angle
