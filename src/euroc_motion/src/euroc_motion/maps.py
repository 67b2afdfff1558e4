"""Voxel grids built from known boxes (for tests, benchmarks and tools while vision does
not publish a map), in the VoxelGrid layout: array [ix, iy, iz], 0 free, 1 occupied.

A cell is marked occupied when it may intersect a box (its centre lies within half a
cell diagonal of the box), so the grid covers the boxes from the outside.
"""

from __future__ import annotations

import math

import numpy as np

FREE, OCCUPIED, UNKNOWN = 0, 1, 2


def grid_from_boxes(boxes, lo=(-2.0, -2.0, -0.2), hi=(2.0, 2.0, 1.7), resolution=0.02):
    """(grid uint8 [nx, ny, nz], origin [3], resolution) with every box (T_world_box 4x4,
    full size [3]) marked OCCUPIED; the rest FREE."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    shape = np.maximum(1, np.ceil((hi - lo) / resolution).astype(int))
    grid = np.zeros(tuple(shape), dtype=np.uint8)
    half_diag = math.sqrt(3.0) * resolution / 2.0
    for T, size in boxes:
        T = np.asarray(T, dtype=float)
        half = np.asarray(size, dtype=float) / 2.0
        corners = (
            np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        )
        world = corners @ T[:3, :3].T + T[:3, 3]
        a = np.clip(np.floor((world.min(0) - half_diag - lo) / resolution).astype(int), 0, shape)
        b = np.clip(np.ceil((world.max(0) + half_diag - lo) / resolution).astype(int), 0, shape)
        if np.any(b <= a):
            continue
        axes = [lo[i] + (np.arange(a[i], b[i]) + 0.5) * resolution for i in range(3)]
        C = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
        local = (C - T[:3, 3]) @ T[:3, :3]
        excess = np.maximum(np.abs(local) - half, 0.0)
        hit = np.linalg.norm(excess, axis=-1) <= half_diag
        sub = grid[a[0] : b[0], a[1] : b[1], a[2] : b[2]]
        sub[hit] = OCCUPIED
    return grid, lo, float(resolution)


def boxes_of_shapes(shapes, T_world_object):
    """Boxes (T, size) bounding each description shape of an object at a world pose
    (a cylinder by its bounding box)."""
    from euroc_description.poses import pose_to_matrix

    out = []
    for s in shapes:
        T = np.asarray(T_world_object) @ pose_to_matrix(s.pose)
        if s.type == "box":
            out.append((T, np.asarray(s.size, dtype=float)))
        else:
            out.append((T, np.array([2 * s.radius, 2 * s.radius, s.length])))
    return out


def table_grid(table_size, boxes, resolution=0.01, margin=0.1, z_range=(-0.05, 1.5)):
    """(grid, origin, resolution) over a table of ``table_size`` (x, y, centred on the world
    origin, its top at z = 0) and ``margin`` around it, from ``z_range``: the boxes
    (T_world_box, size) and the table's cells below z = 0 OCCUPIED, the rest FREE. The grid's
    corners in x and y lie on multiples of the resolution."""
    sx, sy = (float(v) for v in table_size)
    r = float(resolution)
    lo = (
        math.floor((-sx / 2 - margin) / r) * r,
        math.floor((-sy / 2 - margin) / r) * r,
        z_range[0],
    )
    hi = (math.ceil((sx / 2 + margin) / r) * r, math.ceil((sy / 2 + margin) / r) * r, z_range[1])
    grid, origin, r = grid_from_boxes(boxes, lo, hi, r)
    c = [origin[k] + (np.arange(grid.shape[k]) + 0.5) * r for k in range(3)]
    grid[np.ix_(np.abs(c[0]) < sx / 2, np.abs(c[1]) < sy / 2, c[2] < 0.0)] = OCCUPIED
    return grid, origin, r
