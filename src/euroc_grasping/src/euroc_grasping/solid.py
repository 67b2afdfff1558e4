"""An object as a set of primitives and sample points, and the gripper as boxes.

`ObjectSolid` turns an `ObjectDescription` (boxes and cylinders in the object frame)
into sample points on and inside every primitive (used for finger widths, collisions and
resting heights), its mass and centre of mass. `GripperModel` holds the PG70 as three
boxes in the TCP frame (two fingers at a given opening, the body), from the constants of
`euroc_description.robot` and the description's `gripper_tcp`, and the bodies fixed to
the TCP (the body, and from a description's model the TCP cameras and the flange) as
exact primitives.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from euroc_description import robot
from euroc_description.model import build_model
from euroc_description.poses import invert_transform, pose_to_matrix
from euroc_grasping.errors import GraspingError
from euroc_motion.convex import Convex, held_rigid_gap, tcp_rigid_bodies


@dataclass(frozen=True)
class Primitive:
    """One shape in the object frame: ``kind`` box (``dims`` = size) or cylinder
    (``dims`` = radius, length along its z); ``T`` object <- shape."""

    kind: str
    T: np.ndarray
    dims: tuple[float, ...]


def _grid(lo: float, hi: float, spacing: float) -> np.ndarray:
    n = max(2, int(math.ceil((hi - lo) / spacing)) + 1)
    return np.linspace(lo, hi, n)


def box_points(size, spacing: float) -> np.ndarray:
    """Points on the six faces (edges and corners included) and a coarse interior grid."""
    h = np.asarray(size, float) / 2.0
    axes = [_grid(-h[i], h[i], spacing) for i in range(3)]
    pts = []
    for a in range(3):
        b, c = [i for i in range(3) if i != a]
        gb, gc = np.meshgrid(axes[b], axes[c], indexing="ij")
        for s in (-1.0, 1.0):
            p = np.zeros((gb.size, 3))
            p[:, a] = s * h[a]
            p[:, b] = gb.ravel()
            p[:, c] = gc.ravel()
            pts.append(p)
    inner = [_grid(-h[i], h[i], 2.5 * spacing) for i in range(3)]
    g = np.meshgrid(*inner, indexing="ij")
    pts.append(np.stack([x.ravel() for x in g], axis=1))
    return np.unique(np.round(np.vstack(pts), 9), axis=0)


def cylinder_points(radius: float, length: float, spacing: float) -> np.ndarray:
    """Points on the side and both caps (rings) and a coarse interior grid, axis along z."""
    n_theta = max(128, int(math.ceil(2 * math.pi * radius / spacing)))
    theta = np.linspace(0.0, 2 * math.pi, n_theta, endpoint=False)
    ring = np.stack([np.cos(theta), np.sin(theta)], 1) * radius
    pts = [
        np.column_stack([ring, np.full(n_theta, z)])
        for z in _grid(-length / 2, length / 2, spacing)
    ]
    for rr in _grid(0.0, radius, spacing)[:-1]:
        m = max(1, int(math.ceil(2 * math.pi * rr / spacing)))
        th = np.linspace(0.0, 2 * math.pi, m, endpoint=False)
        disk = np.stack([rr * np.cos(th), rr * np.sin(th)], 1)
        for z in (-length / 2, length / 2):
            pts.append(np.column_stack([disk, np.full(m, z)]))
    c = _grid(-radius, radius, 2.5 * spacing)
    g = np.meshgrid(c, c, _grid(-length / 2, length / 2, 2.5 * spacing), indexing="ij")
    inner = np.stack([x.ravel() for x in g], axis=1)
    pts.append(inner[np.hypot(inner[:, 0], inner[:, 1]) < radius])
    return np.vstack(pts)


class ObjectSolid:
    """Primitives, sample points, mass and centre of mass of one object (object frame)."""

    def __init__(self, name: str, primitives, mass: float, com, spacing: float = 0.0025):
        if not primitives:
            raise GraspingError(f"object {name!r} has no shapes")
        if not spacing > 0:
            raise GraspingError(f"point spacing must be > 0, got {spacing}")
        self.name = name
        self.primitives = tuple(primitives)
        self.mass = float(mass)
        self.com = np.asarray(com, float).reshape(3)
        self.spacing = float(spacing)
        pts, owner = [], []
        for i, p in enumerate(self.primitives):
            if p.kind == "box":
                local = box_points(p.dims, spacing)
            elif p.kind == "cylinder":
                local = cylinder_points(p.dims[0], p.dims[1], spacing)
            else:
                raise GraspingError(f"object {name!r}: unknown primitive {p.kind!r}")
            pts.append(local @ p.T[:3, :3].T + p.T[:3, 3])
            owner.append(np.full(len(local), i))
        self.points = np.vstack(pts)
        self.owner = np.concatenate(owner)

    @classmethod
    def from_description(cls, obj, spacing: float = 0.0025) -> ObjectSolid:
        """From an `euroc_description.description.ObjectDescription`."""
        prims = []
        for s in obj.shapes:
            T = pose_to_matrix(s.pose)
            if s.type == "box":
                prims.append(Primitive("box", T, tuple(float(v) for v in s.size)))
            else:
                prims.append(Primitive("cylinder", T, (float(s.radius), float(s.length))))
        return cls(obj.name, prims, obj.mass, obj.center_of_mass, spacing)

    def world_points(self, T_world_obj) -> np.ndarray:
        T = np.asarray(T_world_obj, float)
        return self.points @ T[:3, :3].T + T[:3, 3]

    def contains(self, points_obj, tol: float = 1e-6) -> np.ndarray:
        """Whether each point (object frame) lies strictly inside some primitive (by tol)."""
        p = np.asarray(points_obj, float).reshape(-1, 3)
        inside = np.zeros(len(p), bool)
        for prim in self.primitives:
            Ti = invert_transform(prim.T)
            q = p @ Ti[:3, :3].T + Ti[:3, 3]
            if prim.kind == "box":
                h = np.asarray(prim.dims) / 2.0
                inside |= np.all(np.abs(q) < h - tol, axis=1)
            else:
                r, length = prim.dims
                inside |= (np.hypot(q[:, 0], q[:, 1]) < r - tol) & (
                    np.abs(q[:, 2]) < length / 2 - tol
                )
        return inside

    def cube_symmetries(self, stride: int = 5) -> list[np.ndarray]:
        """The rotations of the cube's group (`cube_rotations`) that map the solid into
        itself: every `stride`-th sample point stays strictly inside after the turn."""
        P = self.points[::stride]
        return [R for R in cube_rotations() if np.all(self.contains(P @ R.T, tol=-1e-6))]


def cube_rotations() -> list[np.ndarray]:
    """The 23 proper rotations of the cube's group other than the identity: the signed
    permutation matrices with determinant +1."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in range(8):
            R = np.zeros((3, 3))
            for r in range(3):
                R[r, perm[r]] = -1.0 if (signs >> r) & 1 else 1.0
            if np.linalg.det(R) > 0 and not np.allclose(R, np.eye(3)):
                out.append(R)
    return out


@dataclass(frozen=True)
class Box:
    """An oriented box: ``T`` (parent <- box centre frame) and half sizes."""

    name: str
    T: np.ndarray
    half: np.ndarray

    def __post_init__(self):
        # An unrotated box (the fingers, the slab; the body for an unturned gripper_tcp)
        # takes the shortcut of `_local`: q = p - t is what (p - t) @ I gives, bit for bit.
        object.__setattr__(self, "_unrotated", bool(np.array_equal(self.T[:3, :3], np.eye(3))))

    def _local(self, points) -> np.ndarray:
        p = np.asarray(points, float)
        if self._unrotated:
            return p - self.T[:3, 3]
        return (p - self.T[:3, 3]) @ self.T[:3, :3]

    def corners(self) -> np.ndarray:
        s = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        return (s * self.half) @ self.T[:3, :3].T + self.T[:3, 3]

    def inside(self, points, tol: float = 0.0) -> np.ndarray:
        """Points (parent frame) strictly inside the box shrunk by ``tol``."""
        p = np.asarray(points, float)
        lim = self.half - tol
        if not self._unrotated:
            q = (p - self.T[:3, 3]) @ self.T[:3, :3]
            return np.all(np.abs(q) < lim, axis=1)
        # axis by axis, each on the points still inside: the same comparisons, fewer of them
        t = self.T[:3, 3]
        idx = np.flatnonzero(np.abs(p[:, 2] - t[2]) < lim[2])
        sub = p[idx]
        keep = (np.abs(sub[:, 0] - t[0]) < lim[0]) & (np.abs(sub[:, 1] - t[1]) < lim[1])
        out = np.zeros(len(p), dtype=bool)
        out[idx[keep]] = True
        return out

    def distance(self, points) -> np.ndarray:
        """Distance of each point (parent frame) to the box (0 inside)."""
        q = self._local(points)
        return np.linalg.norm(np.maximum(np.abs(q) - self.half, 0.0), axis=1)

    def moved(self, T_new_parent) -> Box:
        return Box(self.name, np.asarray(T_new_parent) @ self.T, self.half)

    def extended_z(self, dz_back: float) -> Box:
        """The box swept by a motion of ``dz_back`` along -z of its parent (the TCP)."""
        T = self.T.copy()
        # Sweep along the parent's z: grow the box along the parent-z direction only when
        # the box is axis-aligned with its parent (true for the fingers).
        T[:3, 3] = T[:3, 3] - np.array([0.0, 0.0, dz_back / 2.0])
        half = self.half + np.abs(self.T[:3, :3].T @ np.array([0.0, 0.0, dz_back / 2.0]))
        return Box(self.name, T, half)


class GripperModel:
    """The PG70 as boxes in the TCP frame (z approach, y closing line).

    Fingers: inner faces at y = +-opening/2, ``FINGER_THICKNESS`` outward, ``FINGER_WIDTH``
    along x, spanning z from ``FINGER_TIP_BEYOND_TCP - FINGER_LENGTH`` to
    ``FINGER_TIP_BEYOND_TCP``. Body: ``GRIPPER_BODY_SIZE`` in the gripper_base frame
    (z from 0 up), placed by the description's ``gripper_tcp``. ``rigid``: (frame,
    primitive in the TCP frame) of the bodies fixed to the TCP, which a gripped object
    must keep clear of (the body alone, or what ``from_description`` takes from the
    robot model: the body, the TCP cameras, the flange).
    """

    def __init__(
        self, gripper_tcp=(0.0, 0.0, robot.GRIPPER_TCP_DEFAULT, 0.0, 0.0, 0.0), rigid=None
    ):
        self.T_gb_tcp = pose_to_matrix(gripper_tcp)
        self.tip = robot.FINGER_TIP_BEYOND_TCP
        self.finger_length = robot.FINGER_LENGTH
        self.finger_width = robot.FINGER_WIDTH
        self.finger_thickness = robot.FINGER_THICKNESS
        self.max_opening = robot.GRIPPER_MAX_OPENING
        T_tcp_gb = invert_transform(self.T_gb_tcp)
        size = np.asarray(robot.GRIPPER_BODY_SIZE, float)
        centre = np.eye(4)
        centre[2, 3] = size[2] / 2.0
        self.body = Box("gripper body", T_tcp_gb @ centre, size / 2.0)
        # The finger root (where the body begins) measured along TCP z from the TCP.
        self.root_z = self.tip - self.finger_length
        if rigid is None:
            rigid = [("gripper_base", Convex("box", self.body.T, tuple(2.0 * self.body.half)))]
        self.rigid = list(rigid)

    @classmethod
    def from_description(cls, description, model=None) -> GripperModel:
        """The gripper of a TaskDescription: its gripper_tcp, and every body fixed to the
        TCP in its robot model (``model``, built from the description if not given)."""
        model = build_model(description) if model is None else model
        return cls(description.robot.gripper_tcp, tcp_rigid_bodies(model))

    def rigid_gap(self, solid: ObjectSolid, T_tcp_obj, enough=math.inf) -> tuple[float, str]:
        """The exact gap between the object (its primitives, placed by T_tcp_obj) and the
        bodies fixed to the TCP, and the nearest one's frame (a gap of at least
        ``enough`` may be answered by a bound >= enough)."""
        T = np.asarray(T_tcp_obj, float)
        held = [Convex(p.kind, T @ p.T, tuple(p.dims)) for p in solid.primitives]
        return held_rigid_gap(self.rigid, held, enough)

    def finger(self, side: int, opening: float) -> Box:
        """Finger box for ``side`` +1 (left, +y) or -1 (right, -y) at an opening width."""
        T = np.eye(4)
        T[1, 3] = side * (opening / 2.0 + self.finger_thickness / 2.0)
        T[2, 3] = (self.tip + self.root_z) / 2.0
        half = np.array([self.finger_width / 2, self.finger_thickness / 2, self.finger_length / 2])
        return Box("left finger" if side > 0 else "right finger", T, half)

    def boxes(self, opening: float) -> list[Box]:
        return [self.finger(1, opening), self.finger(-1, opening), self.body]

    def contact_slab(self) -> Box:
        """Where an object between the fingers touches them (any y)."""
        T = np.eye(4)
        T[2, 3] = (self.tip + self.root_z) / 2.0
        half = np.array([self.finger_width / 2, 1e3, self.finger_length / 2])
        return Box("finger slab", T, half)
