"""Mass properties and bounds of the primitives (box, cylinder along z, sphere)."""

from __future__ import annotations

import math

import numpy as np


def box_volume(size) -> float:
    sx, sy, sz = size
    return float(sx * sy * sz)


def cylinder_volume(radius: float, length: float) -> float:
    return math.pi * radius * radius * length


def sphere_volume(radius: float) -> float:
    return 4.0 / 3.0 * math.pi * radius**3


def box_inertia(mass: float, size) -> np.ndarray:
    """Inertia (3x3, about the centre, box axes) of a solid box of full edge lengths size."""
    sx, sy, sz = size
    return mass / 12.0 * np.diag([sy * sy + sz * sz, sx * sx + sz * sz, sx * sx + sy * sy])


def cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Inertia about the centre of a solid cylinder whose axis is z."""
    ixx = mass * (3.0 * radius * radius + length * length) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius * radius])


def sphere_inertia(mass: float, radius: float) -> np.ndarray:
    return np.eye(3) * (0.4 * mass * radius * radius)


def combine_inertias(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, centre of mass and inertia about it of rigid parts.

    ``parts`` yields ``(mass, T, I)``: the part's mass, its 4x4 pose in the common frame
    and its inertia about its own centre in its own axes.
    """
    parts = list(parts)
    total = sum(m for m, _, _ in parts)
    if total <= 0.0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    com = sum(m * T[:3, 3] for m, T, _ in parts) / total
    inertia = np.zeros((3, 3))
    for m, T, I_local in parts:
        R = T[:3, :3]
        d = T[:3, 3] - com
        inertia += R @ I_local @ R.T + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return total, com, inertia


def box_bounds(size, T) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (lo, hi) in the common frame of a box posed by T."""
    half = np.abs(T[:3, :3]) @ (np.asarray(size, dtype=float) / 2.0)
    return T[:3, 3] - half, T[:3, 3] + half


def cylinder_bounds(radius: float, length: float, T) -> tuple[np.ndarray, np.ndarray]:
    """Exact axis-aligned bounds of a cylinder (axis along its z) posed by T."""
    axis = T[:3, 2]
    half = np.abs(axis) * length / 2.0 + radius * np.sqrt(np.clip(1.0 - axis * axis, 0.0, 1.0))
    return T[:3, 3] - half, T[:3, 3] + half


def sphere_bounds(radius: float, T) -> tuple[np.ndarray, np.ndarray]:
    return T[:3, 3] - radius, T[:3, 3] + radius
