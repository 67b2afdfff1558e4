"""Collision checking of batches of configurations: a sphere model of the robot against a
distance field of the voxel map, the table, the camera mast and the robot itself.

The sphere model covers every collision primitive of ``euroc_description.model`` (boxes,
cylinders, spheres) from the outside: a cylinder by spheres on its axis, a box by one
sphere per cell of a grid over it, each sphere large enough to cover its piece, so that
a sphere model that is free of an obstacle means the primitives are free of it.

The map is a ``VoxelGrid`` array (0 free, 1 occupied, 2 unknown; unknown and everything
outside the grid count as obstacles). The Euclidean distance transform (``edt``) over the
free cells gives, at each cell centre, the distance to the nearest obstacle cell centre;
``DistanceField.distance(p)`` returns ``edt(cell of p) - sqrt(3) * resolution``, a lower
bound on the distance from p to any point of an obstacle cell.

A configuration is valid when every sphere keeps ``margin`` from the map, the table top (a
box of ``table.size`` below z = 0) and the mast, and non-adjacent robot links keep
``self_margin`` from each other. The arm's base stands on the table (and slides on it with
the linear axes): it is exempt from the table, and it sees only the map's occupied cells
from ``BASE_MAP_FLOOR`` up (what lies on the table; not the table-top noise, nor the space
unknown around its own foot, which no camera can see) where the axes move; where they are
locked it never moves and is exempt from the map. A held object (shapes in the TCP
frame) is part of the robot: spheres against the map, the table, the mast and every link
whose pose to the TCP the configuration changes (not the fingers, which hold it); against
the bodies fixed to the TCP (gripper body, TCP cameras, flange) its gap is the same in
every configuration, so it is taken once when the object is attached, exactly between the
primitives (``convex``), and a gap below ``HELD_RIGID_MIN_GAP`` makes every configuration
invalid. The "allowed touch" box lets the gripper and the held object
touch what lies inside it (the object to be gripped): their spheres (and the flange's) see
the map with the box's cells freed, and those whose centres lie in the box are not checked
against the table.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass

import edt
import numpy as np

from euroc_description import robot
from euroc_description.poses import pose_to_matrix

from . import collision_kernels, convex
from .errors import MotionError
from .kinematics import PLAN_JOINTS, Kinematics

BOX_CELL = 0.03  # largest cell edge when covering a box with spheres
CYLINDER_SPACING = 0.5  # sphere spacing along a cylinder, in radii
GRIPPER_FRAMES = (
    "gripper_base",
    *robot.FINGER_LINKS,
    "tcp_rgb_cam",
    "tcp_depth_cam",
)
HELD = "held_object"
# Links whose self-collision spheres are the fine ones: joint 6 folds the tool (gripper
# body, TCP camera) onto the forearm (lwr_link_5), and the coarse spheres would forbid
# about 0.45 rad of that joint's range short of the contact (the fine: about 0.2 rad)
FINE_SELF_FRAMES = frozenset({"gripper_base", "tcp_rgb_cam", "lwr_link_5"})
# sphere pairs of two links in collision in this fraction of random samples are ignored
# (where the links' models overlap around the joint between them, as the wrist housing
# around joint 6); the rest of the two links' spheres are checked
ALWAYS_COLLIDING = 0.9
TABLE_THICKNESS = 0.75
BASE_MAP_FLOOR = 0.02  # m above the table top: the map cells below it do not block the base
BATCH_RATE_MIN = 32  # batches this large update CollisionChecker.batch_seconds
BASE_MAP_CEILING = 0.4  # m: the base's field covers the layers up to here (the base is 0.11 high)
TOUCH_FIELDS_KEPT = 3  # touch fields (allowed-touch boxes) kept per map, most recent first
GROUP_SIZE = 6  # spheres per bounding sphere of the compiled check (collision_kernels._group_clear)
# m: a held object nearer a body fixed to the TCP touches it, as far as the host can tell
# (it counts every contact but the fingers'; the grasps keep GraspConfig.body_clearance)
HELD_RIGID_MIN_GAP = 0.001
FINGER_FRAMES = robot.FINGER_LINKS


def box_spheres(size, origin=None, cell: float = BOX_CELL, coarse: bool = False):
    """Spheres (centres (k,3), radii (k,)) covering a box of full edges ``size`` (cells no
    larger than ``cell``, nor than the box's thinnest edge unless ``coarse``)."""
    size = np.asarray(size, dtype=float)
    if not coarse:
        cell = min(cell, float(size.min()))
    n = np.maximum(1, np.ceil(size / cell - 1e-9)).astype(int)
    step = size / n
    axes = [(-size[i] / 2 + step[i] * (np.arange(n[i]) + 0.5)) for i in range(3)]
    c = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    r = np.full(c.shape[0], 0.5 * float(np.linalg.norm(step)))
    return _place(c, origin), r


def cylinder_spheres(radius, length, origin=None, spacing: float = CYLINDER_SPACING):
    """Spheres covering a cylinder along its z (centred on its origin)."""
    d = spacing * radius
    n = max(1, math.ceil(length / d - 1e-9))
    z = np.linspace(-length / 2, length / 2, n + 1)
    c = np.stack([np.zeros_like(z), np.zeros_like(z), z], 1)
    r = np.full(z.size, math.sqrt(radius**2 + (length / n / 2) ** 2))
    return _place(c, origin), r


def _place(c, origin):
    if origin is None:
        return c
    origin = np.asarray(origin, dtype=float)
    return c @ origin[:3, :3].T + origin[:3, 3]


def primitive_spheres(p, coarse: bool = False):
    """Spheres of a euroc_description.model.Primitive, in its link frame (``coarse``: fewer,
    larger ones, for self-collision)."""
    if p.type == "box":
        return box_spheres(p.size, p.origin, cell=0.06 if coarse else BOX_CELL, coarse=coarse)
    if p.type == "cylinder":
        spacing = 1.0 if coarse else CYLINDER_SPACING
        return cylinder_spheres(p.radius, p.length, p.origin, spacing=spacing)
    return _place(np.zeros((1, 3)), p.origin), np.array([p.radius])


def shape_spheres(shape, T=None, coarse: bool = False):
    """Spheres of a description Shape (box or cylinder) placed by T @ shape.pose."""
    M = pose_to_matrix(shape.pose)
    if T is not None:
        M = np.asarray(T) @ M
    if shape.type == "box":
        return box_spheres(shape.size, M, cell=0.06 if coarse else BOX_CELL, coarse=coarse)
    return cylinder_spheres(shape.radius, shape.length, M, spacing=1.0 if coarse else 0.5)


def drop_contained(c: np.ndarray, r: np.ndarray):
    """The spheres that no other sphere of the set contains."""
    d = np.linalg.norm(c[:, None] - c[None], axis=2)
    inside = d + r[:, None] <= r[None, :] + 1e-12
    np.fill_diagonal(inside, False)
    # of two equal spheres keep the first
    same = np.triu(inside & inside.T, 1)
    inside &= ~same.T
    keep = ~inside.any(axis=1)
    return c[keep], r[keep]


class DistanceField:
    """Lower bounds of the distance to the obstacles of a voxel grid (see module doc)."""

    def __init__(self, grid: np.ndarray, origin, resolution: float):
        grid = np.asarray(grid)
        if grid.ndim != 3 or min(grid.shape) < 1:
            raise MotionError(f"voxel grid must be 3-D and non-empty, got shape {grid.shape}")
        if not (math.isfinite(resolution) and resolution > 0):
            raise MotionError(f"voxel resolution must be > 0, got {resolution}")
        self.origin = np.asarray(origin, dtype=float).reshape(3)
        self.resolution = float(resolution)
        self.shape = np.array(grid.shape)
        free = np.zeros(tuple(self.shape + 2), dtype=bool)  # padded: outside = obstacle
        free[1:-1, 1:-1, 1:-1] = grid == 0
        self.n_obstacle_cells = int(np.count_nonzero(grid != 0))
        self._grid = grid
        # the exact Euclidean distance transform (edt: 2.4-4.5x faster than scipy.ndimage's on
        # the task maps; docs/benchmarks.md, planning); the padding is the border
        d = edt.edt(free, black_border=False, parallel=1).astype(np.float32, copy=False)
        self._field = d * np.float32(self.resolution) - np.float32(math.sqrt(3.0) * self.resolution)

    def without_box(self, lo, hi) -> DistanceField:
        """The field of the same grid with every cell that meets the box [lo, hi] free."""
        a = np.floor((np.asarray(lo) - self.origin) / self.resolution).astype(int)
        b = np.ceil((np.asarray(hi) - self.origin) / self.resolution).astype(int)
        a = np.clip(a, 0, self.shape)
        b = np.clip(b, 0, self.shape)
        grid = self._grid.copy()
        grid[a[0] : b[0], a[1] : b[1], a[2] : b[2]] = 0
        return DistanceField(grid, self.origin, self.resolution)

    def base_layer(
        self, floor: float, ceiling: float, xy_lo=None, xy_hi=None, below: float = 0.2
    ) -> DistanceField:
        """The field of the grid's occupied cells whose centres lie in [floor, ceiling]
        (unknown cells free), over the grid's layers up to ceiling (and its columns within
        [xy_lo, xy_hi], if given) with ``below`` m of free layers added under it, so that
        the grid's bottom is no obstacle to what stands on the table."""
        res = self.resolution
        centres_z = self.origin[2] + (np.arange(self.shape[2]) + 0.5) * res
        keep = centres_z <= ceiling
        band = (centres_z >= floor) & keep
        a = np.zeros(2, dtype=int)
        b = self.shape[:2].copy()
        if xy_lo is not None:
            a = np.clip(np.floor((np.asarray(xy_lo) - self.origin[:2]) / res), 0, b).astype(int)
        if xy_hi is not None:
            b = np.clip(np.ceil((np.asarray(xy_hi) - self.origin[:2]) / res), a, b).astype(int)
        sub = self._grid[a[0] : b[0], a[1] : b[1], keep] == 1
        sub &= band[keep][None, None, :]
        pad = max(0, math.ceil(below / res))
        sub = np.concatenate([np.zeros((*sub.shape[:2], pad), dtype=bool), sub], axis=2)
        origin = self.origin + [a[0] * res, a[1] * res, -pad * res]
        return DistanceField(sub.astype(np.uint8), origin, res)

    def nearest_obstacle(self, point, reach: float = 0.3) -> tuple[str, np.ndarray] | None:
        """What the obstacle nearest a point within ``reach`` is: ("occupied" | "unknown",
        its cell centre), or ("outside the map", the nearest point of the grid's border);
        None when nothing lies within reach (for messages: why a pose collides)."""
        p = np.asarray(point, dtype=float).reshape(3)
        res = self.resolution
        k = max(1, math.ceil(reach / res))
        i = np.floor((p - self.origin) / res).astype(int)
        lo = np.clip(i - k, 0, self.shape)
        hi = np.clip(i + k + 1, 0, self.shape)
        best = None
        sub = self._grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        idx = np.argwhere(sub != 0)
        if idx.size:
            centres = self.origin + (idx + lo + 0.5) * res
            d = np.linalg.norm(centres - p, axis=1)
            j = int(np.argmin(d))
            state = "occupied" if sub[tuple(idx[j])] == 1 else "unknown"
            best = (float(d[j]), state, centres[j])
        top = self.origin + self.shape * res
        inside = np.clip(p, self.origin, top)
        gaps = np.concatenate([p - self.origin, top - p])
        if np.any(inside != p):
            best = (0.0, "outside the map", inside)
        elif float(gaps.min()) < min(reach, best[0] if best else reach):
            edge = inside.copy()
            a = int(np.argmin(gaps))
            edge[a % 3] = self.origin[a % 3] if a < 3 else top[a % 3]
            best = (float(gaps.min()), "outside the map", edge)
        return None if best is None or best[0] > reach else (best[1], best[2])

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Lower bound (m) of the distance from each point (M,3) to an obstacle."""
        idx = np.floor((np.asarray(points) - self.origin) / self.resolution).astype(np.int64) + 1
        idx = np.clip(idx, 0, self.shape + 1)
        return self._field[idx[:, 0], idx[:, 1], idx[:, 2]]


@dataclass
class CheckReport:
    valid: bool
    reason: str = ""


class CollisionChecker:
    """Validity of batches of q9 (see the module docstring)."""

    def __init__(
        self,
        kinematics: Kinematics,
        margin: float = 0.01,
        self_margin: float = 0.005,
        seed: int = 0,
    ):
        self.kin = kinematics
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.field: DistanceField | None = None
        self._touch_field: DistanceField | None = None
        self._touch_cache: list[tuple[tuple[bytes, bytes], DistanceField]] = []
        self._base_field: DistanceField | None = None
        self.allowed_box: tuple[np.ndarray, np.ndarray] | None = None
        self.checks = 0
        # wall seconds per configuration of large batches (exponential mean), for budgets
        self.batch_seconds = 1e-4
        d = kinematics.description
        self.table_half = np.array([d.table.size[0] / 2, d.table.size[1] / 2])
        self._held: tuple[np.ndarray, np.ndarray] | None = None
        # the held object's gap to the bodies fixed to the TCP, and the nearest one's frame
        self.held_rigid: tuple[float, str] = (math.inf, "")
        self._tcp_rigid = convex.tcp_rigid_bodies(kinematics.model)
        # where the base can stand (the axes' whole range), and room around it; where the
        # axes are locked it never moves, and nothing on the map can come its way
        self._base_xy = None
        if not kinematics.axes_locked:
            pad = 0.3
            ends = [kinematics.lwr_base(q)[:2, 3] for q in (kinematics.lower, kinematics.upper)]
            self._base_xy = (np.minimum(*ends) - pad, np.maximum(*ends) + pad)
        self._build_robot_spheres()
        self._build_static()
        self._build_pairs(seed)

    # --- the model ---------------------------------------------------------------------
    def _build_robot_spheres(self) -> None:
        frames, centres, radii, self_c, self_r = [], [], [], [], []
        for f in self.kin.robot_frames:
            prims = self.kin.model.links[f].primitives
            if not prims:
                continue
            cs, rs = zip(*(primitive_spheres(p) for p in prims), strict=True)
            c, r = drop_contained(np.vstack(cs), np.concatenate(rs))
            frames.append(f)
            centres.append(c)
            radii.append(r)
            if f not in FINE_SELF_FRAMES:
                cs, rs = zip(*(primitive_spheres(p, coarse=True) for p in prims), strict=True)
                c, r = drop_contained(np.vstack(cs), np.concatenate(rs))
            self_c.append(c)
            self_r.append(r)
        self.sphere_frames = frames
        self._link_centres = centres
        self._link_radii = radii
        self._link_self_centres = self_c
        self._link_self_radii = self_r
        self._assemble()

    def _assemble(self) -> None:
        frames = list(self.sphere_frames)
        centres = list(self._link_centres)
        radii = list(self._link_radii)
        self_c = list(self._link_self_centres)
        self_r = list(self._link_self_radii)
        if self._held is not None:
            frames.append(HELD)
            centres.append(self._held[0])
            radii.append(self._held[1])
            self_c.append(self._held[2])
            self_r.append(self._held[3])
        self._groups = frames
        # the frames the spheres hang on (the held object's on the TCP): FK of these only
        self._centres = centres
        self._self_centres = self_c
        self.radii = np.concatenate(radii)
        self.owner = np.concatenate([np.full(r.size, i) for i, r in enumerate(radii)])
        self.self_radii = np.concatenate(self_r)
        self.self_owner = np.concatenate([np.full(r.size, i) for i, r in enumerate(self_r)])
        self.n_spheres = self.radii.size
        self._on_table_exempt = self.owner == frames.index("lwr_base")
        gripperish = {f for f in frames if f in GRIPPER_FRAMES or f in (HELD, "lwr_link_7")}
        self._touch_ok = np.isin(self.owner, [frames.index(f) for f in gripperish])
        self._pack_cache = None
        self._lever = None  # lever_arms(), with the held object
        if hasattr(self, "_pair_links"):
            self._make_pair_index()

    def _build_static(self) -> None:
        """The camera mast as capsules fixed in the world (segment a-b, radius): its
        cylinders, and one sphere around the pan-tilt head and its cameras."""
        F = self.kin.model.forward(np.zeros(12))
        a, b, r = [], [], []
        for f in self.kin.model.frames:
            if "mast_base" not in self.kin.model.chain(f):
                continue
            for p in self.kin.model.links[f].primitives:
                M = F[f] @ p.origin
                if p.type == "cylinder":
                    half = M[:3, 2] * p.length / 2
                    a.append(M[:3, 3] - half)
                    b.append(M[:3, 3] + half)
                    r.append(p.radius)
                elif p.type == "box":
                    a.append(M[:3, 3])
                    b.append(M[:3, 3])
                    r.append(0.5 * float(np.linalg.norm(p.size)))
        if "pan_tilt_base" in F:
            a.append(F["pan_tilt_base"][:3, 3])
            b.append(F["pan_tilt_base"][:3, 3])
            r.append(0.15)
        self.static_a = np.array(a).reshape(-1, 3)
        self.static_b = np.array(b).reshape(-1, 3)
        self.static_radii = np.array(r)
        if len(r):
            rr = self.static_radii[:, None]
            ends = np.vstack([self.static_a - rr, self.static_b - rr])
            ends_hi = np.vstack([self.static_a + rr, self.static_b + rr])
            self._static_lo, self._static_hi = ends.min(axis=0), ends_hi.max(axis=0)

    def _adjacent(self) -> set[tuple[str, str]]:
        """Link pairs next to each other in the tree (skipping frames without spheres), the
        gripper's links with each other, and the pairs of robot.SELF_CONTACT_EXEMPT."""
        have = set(self.sphere_frames)
        pairs = set()
        for f in self.sphere_frames:
            chain = self.kin.model.chain(f)[:-1]
            for anc in reversed(chain):
                if anc in have:
                    pairs.add(tuple(sorted((f, anc))))
                    break
        pairs |= {tuple(sorted(p)) for p in robot.SELF_CONTACT_EXEMPT if p <= have}
        g = [f for f in self.sphere_frames if f in GRIPPER_FRAMES] + ["lwr_link_7"]
        for a in g:
            for b in g:
                if a < b:
                    pairs.add((a, b))
        return pairs

    def _build_pairs(self, seed: int) -> None:
        """The self-collision pairs: every two links not adjacent, without the sphere
        pairs that collide in ALWAYS_COLLIDING of 2000 seeded random configurations."""
        frames = self.sphere_frames
        adjacent = self._adjacent()
        self._pair_links = [
            (a, b)
            for i, a in enumerate(frames)
            for b in frames[i + 1 :]
            if tuple(sorted((a, b))) not in adjacent
        ]
        self._always: set[tuple[int, int]] = set()
        self._make_pair_index()
        rng = np.random.default_rng(seed)
        Q = rng.uniform(self.kin.lower, self.kin.upper, size=(2000, 9))
        P = self._world_centres(Q, coarse=True)
        diff = P[:, self._pa] - P[:, self._pb]
        frac = (np.einsum("nki,nki->nk", diff, diff) < self._pair_r2).mean(axis=0)
        always = frac >= ALWAYS_COLLIDING
        self._always = set(zip(self._pa[always].tolist(), self._pb[always].tolist(), strict=True))
        self._make_pair_index()
        left = set(self._pk.tolist())
        self._pair_links = [p for k, p in enumerate(self._pair_links) if k in left]
        self._make_pair_index()

    def _make_pair_index(self) -> None:
        idx_a, idx_b, which = [], [], []
        for k, (a, b) in enumerate(self._pair_links + self._held_pairs()):
            ia = np.flatnonzero(self.self_owner == self._groups.index(a))
            ib = np.flatnonzero(self.self_owner == self._groups.index(b))
            A, B = np.meshgrid(ia, ib, indexing="ij")
            keep = [(x, y) not in self._always for x, y in zip(A.ravel(), B.ravel(), strict=True)]
            idx_a.append(A.ravel()[keep])
            idx_b.append(B.ravel()[keep])
            which.append(np.full(int(np.sum(keep)), k))
        self._pa = np.concatenate(idx_a) if idx_a else np.zeros(0, int)
        self._pb = np.concatenate(idx_b) if idx_b else np.zeros(0, int)
        self._pk = np.concatenate(which) if which else np.zeros(0, int)
        self._n_pairs = len(self._pair_links) + len(self._held_pairs())
        self._pair_r = self.self_radii[self._pa] + self.self_radii[self._pb]
        self._pair_r2 = (self._pair_r + self.self_margin) ** 2
        self._pack_cache = None

    def _held_pairs(self) -> list[tuple[str, str]]:
        """The held object against every link but the fingers and the bodies fixed to the
        TCP (whose gap set_held_object takes once)."""
        if self._held is None:
            return []
        skip = set(FINGER_FRAMES) | {f for f, _ in self._tcp_rigid}
        return [(HELD, f) for f in self.sphere_frames if f not in skip]

    # --- state ---------------------------------------------------------------------------
    def set_map(self, field: DistanceField | None) -> None:
        if field is not self.field or field is None:
            # the fields derived from the map are kept while the map stays the same: the
            # base's, and the touch fields of the last few boxes (an allowed-touch box is set
            # and reset around every reachability batch and motion; each field is a distance
            # transform of the whole grid)
            self._touch_cache = []
            self._base_field = None
            if field is not None and self._base_xy is not None:
                z0 = robot.TABLE_TOP_Z
                self._base_field = field.base_layer(
                    z0 + BASE_MAP_FLOOR, z0 + BASE_MAP_CEILING, *self._base_xy
                )
        self.field = field
        self._touch_field = None
        self._pack_cache = None
        if field is not None and self.allowed_box is not None:
            # the box's column down to the grid's bottom: the map's cells below the table top
            # are the table, which the table model (exempt inside the box) already stands for
            lo, hi = self.allowed_box
            lo = lo.copy()
            lo[2] = min(lo[2], robot.TABLE_TOP_Z) - 1.0
            key = (lo.tobytes(), hi.tobytes())
            hit = [f for k, f in self._touch_cache if k == key]
            if hit:
                self._touch_field = hit[0]
            else:
                self._touch_field = field.without_box(lo, hi)
                self._touch_cache = [(key, self._touch_field), *self._touch_cache][
                    :TOUCH_FIELDS_KEPT
                ]

    def set_held_object(self, shapes=None, T_tcp_object=None) -> str:
        """Attach an object (description shapes, placed by T_tcp_object) or detach (None).
        Returns why the grip is refused ('' if it is not): the object within
        HELD_RIGID_MIN_GAP of a body fixed to the TCP, which makes every configuration
        invalid while it is held."""
        self.held_rigid = (math.inf, "")
        if shapes is None:
            self._held = None
        else:
            T = np.asarray(T_tcp_object, dtype=float)
            centres, radii = zip(*(shape_spheres(s, T) for s in shapes), strict=True)
            self_centres, self_radii = zip(
                *(shape_spheres(s, T, coarse=True) for s in shapes), strict=True
            )
            self._held = (
                np.vstack(centres),
                np.concatenate(radii),
                np.vstack(self_centres),
                np.concatenate(self_radii),
            )
            held = [convex.Convex.of_shape(s, T) for s in shapes]
            self.held_rigid = convex.held_rigid_gap(self._tcp_rigid, held)
        self._assemble()
        return self.held_rigid_refusal()

    def held_rigid_refusal(self) -> str:
        """'' or why the held object's grip is refused (see set_held_object)."""
        g, frame = self.held_rigid
        if g >= HELD_RIGID_MIN_GAP:
            return ""
        return (
            f"held object {g * 1000:.1f} mm from {frame} (fixed to the TCP, so in every "
            f"configuration; < {HELD_RIGID_MIN_GAP * 1000:.0f} mm counts as touching)"
        )

    def set_allowed_touch(self, lo=None, hi=None) -> None:
        """World box whose content the gripper (and a held object) may touch, or None."""
        if lo is None:
            self.allowed_box = None
        else:
            self.allowed_box = (np.asarray(lo, float).reshape(3), np.asarray(hi, float).reshape(3))
        self.set_map(self.field)

    @contextmanager
    def links_grown(self, extra: float):
        """Within: the spheres of the links but the gripper, the flange and a held object
        larger by ``extra`` (m), so that a check at a map margin keeps those links that
        margin plus extra from the map (and from the table and the mast); the self check
        keeps its own spheres."""
        radii = self.radii
        self.radii = radii + np.where(self._touch_ok, 0.0, float(extra))
        self._pack_cache = None
        try:
            yield
        finally:
            self.radii = radii
            self._pack_cache = None

    # --- checks (the compiled kernels of collision_kernels) ------------------------------
    def _pack(self) -> collision_kernels.Packed:
        """The model, the fields and the boxes as the arrays of collision_kernels (rebuilt
        when one of them changes: a map, an allowed-touch box, a held object, the gripper
        opening)."""
        step_floats, step_ints, rows = self.kin.packed_steps()
        packed = self._pack_cache
        if packed is not None and packed.step_floats is step_floats:
            return packed
        frame_rows = [rows["tcp" if f == HELD else f] for f in self._groups]
        spheres = np.hstack([np.vstack(self._centres), self.radii[:, None]])
        flags = np.where(self._touch_ok, collision_kernels.TOUCH, 0) | np.where(
            self._on_table_exempt, collision_kernels.BASE, 0
        )
        sphere_frame_flags = np.stack([np.asarray(frame_rows)[self.owner], flags], 1).astype(
            np.int64
        )
        self_centres = np.vstack(self._self_centres)
        self_frame_rows = np.asarray(frame_rows, dtype=np.int64)[self.self_owner]
        fields, field_origins = self._pack_fields()
        mast_capsules = np.hstack([self.static_a, self.static_b, self.static_radii[:, None]])
        group_spheres, group_frame_field_span, group_members = self._sphere_groups(
            spheres, sphere_frame_flags
        )
        frame_of_row = {row: name for name, row in rows.items()}
        group_levers = np.array(
            [
                self._levers(frame_of_row[int(k[0])], np.linalg.norm(c[:3]) + c[3])
                for c, k in zip(group_spheres, group_frame_field_span, strict=True)
            ]
        ).reshape(-1, 9)
        self_frames = [frame_of_row[int(k)] for k in self_frame_rows]
        self_levers = np.array(
            [
                self._levers(f, np.linalg.norm(c))
                for f, c in zip(self_frames, self_centres, strict=True)
            ]
        ).reshape(-1, 9)
        levers_a, levers_b = self_levers[self._pa], self_levers[self._pb]
        common = (levers_a > 0) & (levers_b > 0)  # joints before both spheres move them as one
        pair_levers = np.where(common, 0.0, levers_a + levers_b)
        pair_spheres = np.stack([self._pa, self._pb], 1).astype(np.int64)
        self._pack_cache = collision_kernels.Packed(
            step_floats=step_floats,
            step_ints=step_ints,
            spheres=np.ascontiguousarray(spheres),
            sphere_frame_flags=sphere_frame_flags,
            group_spheres=group_spheres,
            group_frame_field_span=group_frame_field_span,
            group_members=group_members,
            group_levers=np.ascontiguousarray(group_levers),
            self_centres=np.ascontiguousarray(self_centres),
            self_frame_rows=self_frame_rows,
            pair_spheres=np.ascontiguousarray(pair_spheres),
            pair_radii=np.ascontiguousarray(self._pair_r, dtype=float),
            pair_levers=np.ascontiguousarray(pair_levers),
            main_field=fields[0],
            touch_field=fields[1],
            base_field=fields[2],
            field_origins=field_origins,
            mast_capsules=np.ascontiguousarray(mast_capsules.reshape(-1, 7)),
            params=self._pack_params(),
        )
        return self._pack_cache

    def _pack_fields(self) -> tuple[list[np.ndarray], np.ndarray]:
        """The main, touch and base fields as collision_kernels takes them (NO_FIELD for
        one not set), and (3, 4) the origin and resolution of each."""
        field_origins = np.zeros((3, 4))
        field_origins[:, 3] = 1.0
        fields = []
        for k, f in enumerate((self.field, self._touch_field, self._base_field)):
            if f is None:
                fields.append(collision_kernels.NO_FIELD)
                continue
            fields.append(np.ascontiguousarray(f._field, dtype=np.float32))
            field_origins[k, :3] = f.origin
            field_origins[k, 3] = f.resolution
        return fields, field_origins

    def _pack_params(self) -> np.ndarray:
        """collision_kernels' ``params``: the table box, the mast's bounding box, the
        allowed-touch box, which of the fields and boxes are there, and the held object's
        gap to the bodies fixed to the TCP with its least allowed value."""
        params = np.zeros(collision_kernels.PARAMS)
        centre, half = self._table_box()
        params[collision_kernels.TABLE_C : collision_kernels.TABLE_C + 3] = centre
        params[collision_kernels.TABLE_H : collision_kernels.TABLE_H + 3] = half
        if self.static_radii.size:
            params[collision_kernels.MAST_LO : collision_kernels.MAST_LO + 3] = self._static_lo
            params[collision_kernels.MAST_HI : collision_kernels.MAST_HI + 3] = self._static_hi
        if self.allowed_box is not None:
            params[collision_kernels.BOX_LO : collision_kernels.BOX_LO + 3] = self.allowed_box[0]
            params[collision_kernels.BOX_HI : collision_kernels.BOX_HI + 3] = self.allowed_box[1]
        params[collision_kernels.HAS_MAP] = self.field is not None
        params[collision_kernels.HAS_TOUCH] = self._touch_field is not None
        params[collision_kernels.HAS_BASE] = self._base_field is not None
        params[collision_kernels.HAS_BOX] = self.allowed_box is not None
        params[collision_kernels.HELD_GAP] = self.held_rigid[0]
        params[collision_kernels.HELD_MIN] = HELD_RIGID_MIN_GAP
        params[collision_kernels.HAS_MAST] = self.static_radii.size > 0
        return params

    def _levers(self, frame: str, reach: float) -> np.ndarray:
        """(9,) per joint of q9, how far a point of ``frame`` at most ``reach`` from its
        origin moves at most per unit of the joint: 1 for a prismatic joint before it, the
        length of the chain from a revolute joint's axis to the point otherwise, 0 for a
        joint not before it."""
        model = self.kin.model
        out = np.zeros(9)
        tail = float(reach)
        for f in reversed(model.chain(frame)[1:]):
            j = model.parent_joint(f)
            if j.name in PLAN_JOINTS:
                out[PLAN_JOINTS.index(j.name)] = 1.0 if j.type == "prismatic" else tail
            tail += float(np.linalg.norm(j.origin[:3, 3]))
        return out

    def _sphere_groups(
        self, spheres, sphere_frame_flags
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """collision_kernels' groups: the spheres of one frame that see the same field, in
        chunks of at most GROUP_SIZE neighbours along the chunk's longest extent, each with
        its bounding sphere (``group_spheres``: centre in the frame, radius;
        ``group_frame_field_span``: frame row, field, the members' span in
        ``group_members``; ``group_members``: sphere indices)."""
        if self.field is None:
            seen = np.full(len(spheres), collision_kernels.NO_MAP)
        else:
            base = (
                collision_kernels.BASE_FIELD
                if self._base_field is not None
                else collision_kernels.NO_MAP
            )
            touch = (
                collision_kernels.TOUCH_FIELD
                if self._touch_field is not None
                else collision_kernels.MAIN
            )
            seen = np.where(
                self._on_table_exempt, base, np.where(self._touch_ok, touch, collision_kernels.MAIN)
            )
        sphere_frames = sphere_frame_flags[:, 0]
        group_spheres, group_frame_field_span, group_members = [], [], []
        for key in sorted({(int(f), int(k)) for f, k in zip(sphere_frames, seen, strict=True)}):
            members = np.flatnonzero((sphere_frames == key[0]) & (seen == key[1]))
            c = spheres[members, :3]
            if len(members) > 1:
                axis = np.linalg.svd(c - c.mean(axis=0))[2][0]
                members = members[np.argsort(c @ axis, kind="stable")]
            for chunk in np.array_split(members, math.ceil(len(members) / GROUP_SIZE)):
                centre = spheres[chunk, :3].mean(axis=0)
                reach = np.max(
                    np.linalg.norm(spheres[chunk, :3] - centre, axis=1) + spheres[chunk, 3]
                )
                first = len(group_members)
                group_frame_field_span.append((key[0], key[1], first, first + len(chunk)))
                group_spheres.append((*centre, reach))
                group_members.extend(chunk.tolist())
        return (
            np.asarray(group_spheres, dtype=float).reshape(-1, 4),
            np.asarray(group_frame_field_span, dtype=np.int64).reshape(-1, 4),
            np.asarray(group_members, dtype=np.int64),
        )

    def _margins(self, map_margin=None, table_margin=None) -> np.ndarray:
        mm = self.margin if map_margin is None else float(map_margin)
        tm = self.margin if table_margin is None else float(table_margin)
        return np.array([mm, tm, self.margin, self.self_margin])

    def _world_centres(self, Q, coarse: bool = False) -> np.ndarray:
        """(N, S, 3) world centres of the spheres (the self-collision ones if coarse)."""
        packed = self._pack()
        Q = collision_kernels.c_array(self.kin._as_batch(Q))
        if coarse:
            return collision_kernels.centres(
                Q, packed.step_floats, packed.step_ints, packed.self_centres, packed.self_frame_rows
            )
        return collision_kernels.centres(
            Q,
            packed.step_floats,
            packed.step_ints,
            packed.spheres,
            packed.sphere_frame_flags[:, 0].copy(),
        )

    def clearances(self, Q) -> dict[str, np.ndarray]:
        """Per configuration (N,): the smallest signed gap (m) to the map, the table, the
        mast and between links (gap minus the radii; margins not subtracted), and the held
        object's to the bodies fixed to the TCP (inf without one; the same everywhere)."""
        g = collision_kernels.batch_gaps(
            collision_kernels.c_array(self.kin._as_batch(Q)), self._pack().args()
        )
        return {k: g[:, i] for i, k in enumerate(collision_kernels.GAPS)}

    def _table_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre and half edges of the table model: its top at the table top, its size."""
        h = np.concatenate([self.table_half, [TABLE_THICKNESS / 2]])
        return np.array([0.0, 0.0, robot.TABLE_TOP_Z - TABLE_THICKNESS / 2]), h

    def _sphere_gaps(self, q9) -> tuple[np.ndarray, np.ndarray]:
        """((S, 3) map, table and mast gap of each sphere, (P,) each self pair's gap)."""
        q = collision_kernels.c_array(self.kin._as_batch(q9)[0])
        return collision_kernels.sphere_gaps(q, self._pack().args())

    def check(
        self, Q, map_margin: float | None = None, table_margin: float | None = None
    ) -> np.ndarray:
        """Valid (N,) bool for configurations Q (N,9) or one q9 (``map_margin``,
        ``table_margin``: another clearance to the map, to the table, than the checker's
        margin)."""
        t0 = time.perf_counter()
        Q = collision_kernels.c_array(self.kin._as_batch(Q))
        ok = collision_kernels.batch_valid(
            Q, self._pack().args(), self._margins(map_margin, table_margin)
        )
        self._count(Q.shape[0], t0)
        return ok

    def _count(self, n: int, t0: float) -> None:
        self.checks += n
        if n >= BATCH_RATE_MIN:
            per = (time.perf_counter() - t0) / n
            self.batch_seconds += 0.3 * (per - self.batch_seconds)

    def is_valid(self, q9) -> bool:
        """check() of one q9 (9,), with less overhead (OMPL's state validity callback)."""
        q = collision_kernels.c_array(q9)
        if q.shape != (9,):
            return bool(self.check(q9)[0])
        self.checks += 1
        return bool(collision_kernels.one_valid(q, self._pack().args(), self._margins()))

    def explain(
        self, q9, map_margin: float | None = None, table_margin: float | None = None
    ) -> str:
        """Why q9 is invalid ('' if valid): which check and which link."""
        c = {k: float(v[0]) for k, v in self.clearances(q9).items()}
        bad = []
        own = {"map": map_margin, "table": table_margin}
        for k in ("map", "table", "mast"):
            m = self.margin if own.get(k) is None else float(own[k])
            if c[k] < m:
                bad.append(f"{k} clearance {c[k]:.3f} m < {m:.3f} ({self._worst(q9, k)})")
                if k == "map":
                    bad[-1] = bad[-1][:-1] + self._what_is_near(q9) + ")"
        if c["self"] < self.self_margin:
            bad.append(f"self-collision {self._worst_pair(q9)} (gap {c['self']:.3f} m)")
        refused = self.held_rigid_refusal()
        if refused:
            bad.append(refused)
        return "; ".join(bad)

    def _worst(self, q9, kind: str) -> str:
        g, _ = self._sphere_gaps(q9)
        s = int(np.argmin(g[:, ("map", "table", "mast").index(kind)]))
        return self._groups[int(self.owner[s])]

    def _what_is_near(self, q9) -> str:
        """'; <state> at (x, y, z)', state occupied, unknown or outside the map: the
        obstacle nearest the sphere that comes closest to the map (did the cameras see
        something there, or never look?)."""
        if self.field is None:
            return ""
        g, _ = self._sphere_gaps(q9)
        s = int(np.argmin(g[:, 0]))
        P = self._world_centres(q9)[0]
        field = self.field
        if self._on_table_exempt[s]:
            field = self._base_field if self._base_field is not None else field
        elif self._touch_field is not None and self._touch_ok[s]:
            field = self._touch_field
        near = field.nearest_obstacle(P[s], reach=float(self.radii[s]) + 0.1)
        if near is None:
            return ""
        state, c = near
        return f"; {state} at ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f})"

    def _worst_pair(self, q9) -> str:
        _, pg = self._sphere_gaps(q9)
        i = int(np.argmin(pg))
        a, b = self.self_owner[self._pa[i]], self.self_owner[self._pb[i]]
        return f"{self._groups[a]}/{self._groups[b]}"

    # --- motions -------------------------------------------------------------------------
    def lever_arms(self) -> np.ndarray:
        """Per joint of q9, an upper bound of how far (m) any sphere centre moves per unit
        of that joint (1 for the axes; the reach beyond a revolute joint otherwise);
        read-only, kept until the held object changes."""
        if self._lever is None:
            self._lever = self._compute_lever_arms()
            self._lever.flags.writeable = False
        return self._lever

    def _compute_lever_arms(self) -> np.ndarray:
        held = 0.0 if self._held is None else float(np.linalg.norm(self._held[0], axis=1).max())
        # the TCP's chain, and beyond the TCP the fingers and camera plus the held object
        return self._levers("tcp", 0.15 + held)

    def check_motion(self, qa, qb, delta: float = 0.005, include_start: bool = True) -> bool:
        """The straight joint-space segment, sampled so that no sphere moves more than
        delta between samples, and farther apart where the clearance proves the
        configurations between valid (conservative advancement: collision_kernels.motion_checked;
        the end first, an invalid motion is found early)."""
        t0 = time.perf_counter()
        qa = collision_kernels.c_array(np.reshape(qa, 9))
        qb = collision_kernels.c_array(np.reshape(qb, 9))
        n, t_bad = collision_kernels.motion_checked(
            qa,
            qb,
            self.lever_arms(),
            float(delta),
            not include_start,
            self._pack().args(),
            self._margins(),
        )
        self._count(n, t0)
        return t_bad < 0

    def first_invalid(self, Q, order=None) -> int:
        """Index of the first invalid configuration of Q, or -1 (in the order ``order``,
        if given: the configurations after the first invalid one are not checked)."""
        t0 = time.perf_counter()
        Q = collision_kernels.c_array(self.kin._as_batch(Q))
        order = np.arange(len(Q)) if order is None else np.asarray(order, dtype=np.int64)
        k = collision_kernels.first_invalid(Q, order, self._pack().args(), self._margins())
        self._count(len(order) if k < 0 else k + 1, t0)
        return -1 if k < 0 else int(order[k])
