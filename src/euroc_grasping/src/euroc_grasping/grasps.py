"""Grasp candidates for the PG70 on boxes, cylinders and their unions, checked and ranked.

Strategy (paper II-B.3, Fig. 8): no sampling-based search; for each primitive of the
object, predefined candidates on pairs of parallel faces (boxes: every closing axis, both
other axes as approach, both sides; cylinders: across the diameter from the side and
from either end, along the axis when the length fits the stroke), each with its 180°
twin (turned about the approach axis) and, for boxes, tilted variants (turned about the
closing line). The finger contact is placed as close to the centre of mass as the finger
depth allows. Each candidate is then measured against the whole object (a union of
primitives, sampled as points): the width between the fingers, the stroke, the finger
depth, collisions of the fingers and the body (swept from the pre-grasp) with the object,
the table plane and the occupied voxels of the map; then ranked by the distance of the
contact centre to the centre of mass, the approach direction (top before side) and the
clearance, and checked for reachability in rank order.

Symmetries: candidates are proposed from every equivalent pose (the given discrete
rotations) and merged, and cylinder candidates are sampled at angles anchored to the
world (not to the object's own frame), so that equivalent poses give the same set.

All poses are 4x4 matrices in the world frame (TCP: z approach, y closing line).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from euroc_description import robot
from euroc_description.poses import invert_transform, make_transform, rpy_to_matrix
from euroc_grasping import squeeze
from euroc_grasping.errors import GraspingError
from euroc_grasping.reach import TRIPLE_LINEAR, ask
from euroc_grasping.solid import GripperModel, ObjectSolid

# Reasons a candidate is dropped (DroppedGrasp.reason).
OUT_OF_STROKE = "out_of_stroke"
FINGER_DEPTH = "finger_depth"
COLLISION = "collision"
UNREACHABLE = "unreachable"
NO_PLACE = "no_place"
NOT_CHECKED = "not_checked"
WEAK_HOLD = "weak_hold"  # the fingers cannot hold the weight's turn about the grip
# m: an object whose lowest point lies this near the table top rests on it, and the table
# is where its bottom is: a close look sees the object where the arm, calibration error and
# all, finds it, which can be centimetres into or above the nominal table
REST_BAND = 0.03
# The map's table: depth noise spreads the table top over the layers above it (up to 15 mm
# of scene depth noise in the scenes). A layer up to TABLE_LAYER_SPAN above the table top whose
# cells cover TABLE_LAYER_COVER of the ring around the object (TABLE_LAYER_RING beyond its
# footprint) is the table's; what stands on the table covers far less of it.
TABLE_LAYER_SPAN = 0.03
TABLE_LAYER_COVER = 0.3
TABLE_LAYER_RING = 0.1

TOP, SIDE, TILTED, BELOW = "top", "side", "tilted", "below"
_AXES = "xyz"


@dataclass
class GraspConfig:
    """Parameters of candidate generation, checks and ranking. The node reads every field
    as a parameter of the same name, its default from config/grasping.yaml
    (`config_from_params`); these defaults are for offline use and agree with the file but
    for ``max_reach_checks`` (test/test_grasping_config.py)."""

    stroke_margin: float = 0.005  # the widest object: GRIPPER_MAX_OPENING - this
    approach_clearance: float = 0.01  # per side: opening on approach = width + 2 * this
    pregrasp_distance: float = 0.10  # pre-grasp: back along the TCP's -z
    retreat_height: float = 0.10  # retreat: up along world z from the grasp
    tip_clearance: float = 0.005  # finger tip before the primitive's far face
    # gripper body before the approached face, and the gap every body fixed to the TCP
    # (body, TCP cameras, flange) keeps from the whole object: the host counts any contact
    # of a held object with the robot but the fingers'
    body_clearance: float = 0.005
    min_contact_depth: float = 0.01  # finger overlap with a box face (along the approach)
    # the fingers keep this far inside a face's or an axis's end where another part of the
    # object begins (more than a close look's position error), so that a finger never
    # lands on the part beside it: a handle's bar ends in its end blocks
    end_clearance: float = 0.008
    min_contact_below_axis: float = 0.005  # finger tip beyond a cylinder's axis line
    tilt_angles_deg: tuple[float, ...] = (30.0,)  # box variants turned about the closing line
    cylinder_angles: int = 12  # angles around a cylinder's axis (even: twins included)
    table_z: float = robot.TABLE_TOP_Z
    table_clearance: float = 0.015  # lowest gripper point above the table
    max_raise: float = 0.03  # a top grasp may move up the object this much to keep it
    top_angle_deg: float = 30.0  # approach within this of straight down counts as top
    side_angle_deg: float = 20.0  # within this of horizontal counts as side
    friction: float = 1.0
    safety_factor: float = 4.0
    min_grip_force: float = 20.0
    max_grip_force: float = 60.0
    turn_safety: float = 2.0  # the grip holds this times the weight's turn about it
    weight_com: float = 10.0  # score per metre of contact-centre-to-COM distance
    weight_approach: float = 0.2  # score per radian of approach away from straight down
    weight_clearance: float = 5.0  # score per metre of clearance below clearance_target
    clearance_target: float = 0.02
    own_voxel_margin: float = 0.012  # occupied voxels this close to the object are its own
    unknown_is_occupied: bool = False
    max_grasps: int = 10  # stop once this many reachable grasps (0 = all)
    # at most this many candidates checked for reachability (the node's config: 24)
    max_reach_checks: int = 60
    point_spacing: float = 0.0025


def config_from_params(cls, params: dict, prefix: str = ""):
    """A config dataclass (`GraspConfig`, `places.PlaceConfig`) with every field from
    ``params[<prefix><field>]``: the node's parameters (config/grasping.yaml, whose values
    the node takes over these dataclass defaults); KeyError when one of its fields is
    missing."""
    return cls(**{f.name: params[prefix + f.name] for f in fields(cls)})


@dataclass
class Proposal:
    T: np.ndarray
    label: str
    primitive: int


@dataclass
class Grasp:
    label: str
    family: str
    T_grasp: np.ndarray
    T_pre: np.ndarray
    T_retreat: np.ndarray
    T_obj_in_tcp: np.ndarray
    width: float
    open_width: float
    close_width: float
    grip_force: float
    contact_centre: np.ndarray
    com_distance: float
    approach_angle: float
    clearance: float
    score: float
    reachable: bool | None = None
    q_grasp: np.ndarray | None = None
    q_pre: np.ndarray | None = None
    places: list = field(default_factory=list)


@dataclass
class Dropped:
    label: str
    family: str
    reason: str
    detail: str
    T_grasp: np.ndarray | None = None


@dataclass
class Obstacles:
    """Occupied voxel centres (world) that are not the object's own, and their size."""

    centres: np.ndarray
    resolution: float

    @classmethod
    def empty(cls):
        return cls(np.zeros((0, 3)), 0.0)

    def gap(self, points) -> float:
        """The smallest distance (m) from the points to an obstacle cell (its centre less
        half its diagonal); inf when there is none."""
        if not len(self.centres) or not len(points):
            return math.inf
        tree = self.__dict__.get("_tree")
        if tree is None:
            from scipy.spatial import cKDTree

            tree = self.__dict__["_tree"] = cKDTree(self.centres)
        d, _ = tree.query(np.asarray(points, float), k=1)
        return float(np.min(d)) - self.resolution * math.sqrt(3) / 2


def translation(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def approach_angle(T) -> float:
    """Angle (rad) between the TCP's z (approach) and straight down."""
    return math.acos(max(-1.0, min(1.0, -float(T[2, 2]))))


def family_of(T, cfg: GraspConfig) -> str:
    a = math.degrees(approach_angle(T))
    if a <= cfg.top_angle_deg:
        return TOP
    if abs(a - 90.0) <= cfg.side_angle_deg:
        return SIDE
    if a > 90.0 + cfg.side_angle_deg:
        return BELOW
    return TILTED


def _cross(a, b) -> np.ndarray:
    """np.cross of two 3-vectors, by the same products and differences (without its
    overhead on single vectors)."""
    a0, a1, a2 = (float(v) for v in a)
    b0, b1, b2 = (float(v) for v in b)
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _frame(x, y, z, p) -> np.ndarray:
    return make_transform(np.column_stack([x, y, z]), p)


def _depth_range(h, cfg, g: GripperModel, cylinder_axis=False):
    """(lo, hi) of the TCP's outward coordinate from a primitive's centre (see module)."""
    lo = max(-h + g.tip + cfg.tip_clearance, h + cfg.body_clearance - g.finger_length + g.tip)
    if cylinder_axis:
        hi = g.tip - cfg.min_contact_below_axis
    else:
        hi = h - cfg.min_contact_depth + g.tip
    return lo, hi


def _laterals(c, h, g: GripperModel, ends=(0.0, 0.0)):
    """Finger positions across a face or along an axis (-h..h): nearest the COM first,
    then both extremes (which keep a wide gripper body off the table on side grasps),
    ``ends`` (at -h, at +h) further inside."""
    lo = -(h - g.finger_width / 2.0) + ends[0]
    hi = h - g.finger_width / 2.0 - ends[1]
    if hi <= lo:
        return [(lo + hi) / 2.0]
    out = [float(np.clip(c, lo, hi))]
    for v in (hi, lo):
        if all(abs(v - w) > 1e-4 for w in out):
            out.append(v)
    return out


def _abutting_ends(solid: ObjectSolid, prim, axis: int, h: float, cfg: GraspConfig):
    """The clearances (at -h, at +h) of positions along the primitive's ``axis``:
    end_clearance at an end where another part of the solid begins (a point 1 mm beyond
    it, on the primitive's centre line, lies inside the solid), 0 elsewhere."""
    probes = np.array([prim.T[:3, 3] + prim.T[:3, axis] * s * (h + 1e-3) for s in (-1, 1)])
    inside = solid.contains(probes)
    return tuple(cfg.end_clearance if x else 0.0 for x in inside)


def propose(solid: ObjectSolid, T_world_obj, cfg: GraspConfig, g: GripperModel, dropped: list):
    """Candidate TCP poses (world) for one pose of the object."""
    T_wo = np.asarray(T_world_obj, float)
    out = []
    tilts = [math.radians(t) for t in cfg.tilt_angles_deg if t != 0]
    for i, prim in enumerate(solid.primitives):
        T_ws = T_wo @ prim.T
        com_s = (invert_transform(prim.T) @ np.append(solid.com, 1.0))[:3]
        if prim.kind == "box":
            h = np.asarray(prim.dims) / 2.0
            ends = [_abutting_ends(solid, prim, k, h[k], cfg) for k in range(3)]
            out += _propose_box(i, h, ends, T_ws, com_s, tilts, cfg, g, dropped)
        else:
            ends = _abutting_ends(solid, prim, 2, prim.dims[1] / 2.0, cfg)
            cyl = _Cylinder.of(i, prim, T_ws, com_s, cfg, ends)
            out += _propose_cylinder_side(cyl, cfg, g, dropped)
            out += _propose_cylinder_ends(cyl, cfg, g, dropped)
            if cyl.length <= g.max_opening - cfg.stroke_margin:
                out += _propose_cylinder_along(cyl, cfg, g, dropped)
    return out


def _propose_box(i, h, ends, T_ws, com_s, tilts, cfg, g: GripperModel, dropped):
    """Box ``i`` (half sizes h, each axis's end clearances ``ends``, pose T_ws, COM com_s
    in its frame): every closing axis a,
    each other axis b as approach from either side, the finger contact as near the COM
    as the depth range allows, at each lateral position along the third axis c."""
    R, o = T_ws[:3, :3], T_ws[:3, 3]
    out = []
    for a in range(3):
        for b in [k for k in range(3) if k != a]:
            c = 3 - a - b
            for sign in (1.0, -1.0):
                name = f"shape {i} box: close {_AXES[a]}, approach {'-+'[sign > 0]}{_AXES[b]}"
                lo, hi = _depth_range(h[b], cfg, g)
                if lo > hi:
                    detail = f"face {2 * h[b]:.3f} m deep cannot hold the fingers"
                    dropped.append(Dropped(name, "", FINGER_DEPTH, detail))
                    continue
                u = float(np.clip(2 * sign * com_s[b] - h[b] + g.tip, lo, hi))
                z = -sign * R[:, b]
                for j, v in enumerate(_laterals(com_s[c], h[c], g, ends[c])):
                    p = o + R[:, b] * sign * u + R[:, c] * v
                    at = "" if j == 0 else f", offset {v:+.3f} along {_AXES[c]}"
                    out += _box_twins(name + at, R[:, a], z, p, tilts, i)
    return out


def _box_twins(name, closing, z, p, tilts, i):
    """The box grasp at p approaching along z and closing along ``closing``, then its 180°
    twin, each followed by its variants tilted by ±each of ``tilts`` about the closing
    line."""
    out = []
    for ys in (1.0, -1.0):
        y = ys * closing
        T = _frame(_cross(y, z), y, z, p)
        label = name + ("" if ys > 0 else " (180° twin)")
        out.append(Proposal(T, label, i))
        for t in tilts:
            for tt in (t, -t):
                Tt = T @ make_transform(rpy_to_matrix(0.0, tt, 0.0))
                out.append(Proposal(Tt, label + f", tilted {math.degrees(tt):+.0f}°", i))
    return out


@dataclass
class _Cylinder:
    """Cylinder ``i`` in world: centre o, axis e, and the radial directions ``radial(th)``
    at the candidate angles, measured from ``ref`` (the world's z, or x when the axis is
    near vertical, made normal to the axis) towards ``ref2`` = e x ref (see the module:
    angles anchored to the world)."""

    i: int
    r: float
    length: float
    o: np.ndarray
    e: np.ndarray
    ref: np.ndarray
    ref2: np.ndarray
    n: int
    angles: list
    com_axis: float  # the COM's coordinate along the axis
    ends: tuple  # the side grasps' clearances at its -z and +z ends (_abutting_ends)

    @classmethod
    def of(cls, i, prim, T_ws, com_s, cfg: GraspConfig, ends=(0.0, 0.0)):
        r, length = prim.dims
        e = T_ws[:3, :3][:, 2]
        ref = np.array([0.0, 0.0, 1.0]) - e[2] * e
        if np.linalg.norm(ref) < 0.2:
            ref = np.array([1.0, 0.0, 0.0]) - e[0] * e
        ref /= np.linalg.norm(ref)
        n = max(2, int(cfg.cylinder_angles))
        angles = [2 * math.pi * k / n for k in range(n)]
        o, ref2 = T_ws[:3, 3], _cross(e, ref)
        return cls(i, r, length, o, e, ref, ref2, n, angles, float(com_s[2]), tuple(ends))

    def radial(self, th) -> np.ndarray:
        return math.cos(th) * self.ref + math.sin(th) * self.ref2


def _propose_cylinder_side(cyl: _Cylinder, cfg, g: GripperModel, dropped):
    """(a) Across the diameter from the side: at each lateral position along the axis and
    each angle, closing across the axis, and the 180° twin."""
    lo, hi = _depth_range(cyl.r, cfg, g, cylinder_axis=True)
    if lo > hi:
        detail = f"radius {cyl.r:.3f} m too small for the finger depth"
        dropped.append(Dropped(f"shape {cyl.i} cylinder: side", "", FINGER_DEPTH, detail))
        return []
    out = []
    u = float(np.clip(0.0, lo, hi))
    for j, a_pos in enumerate(_laterals(cyl.com_axis, cyl.length / 2.0, g, cyl.ends)):
        at = "" if j == 0 else f", offset {a_pos:+.3f} along the axis"
        for k, th in enumerate(cyl.angles):
            nout = cyl.radial(th)
            z = -nout
            p = cyl.o + cyl.e * a_pos + nout * u
            for xs in (1.0, -1.0):
                x = xs * cyl.e
                y = _cross(z, x)
                twin = "" if xs > 0 else " (180° twin)"
                deg = k * 360 // cyl.n
                label = f"shape {cyl.i} cylinder: across, from the side at {deg}°{at}{twin}"
                out.append(Proposal(_frame(x, y, z, p), label, cyl.i))
    return out


def _propose_cylinder_ends(cyl: _Cylinder, cfg, g: GripperModel, dropped):
    """(b) Across the diameter from either end: approaching along the axis, closing at
    each angle."""
    out = []
    lo, hi = _depth_range(cyl.length / 2.0, cfg, g)
    for sign in (1.0, -1.0):
        name = f"shape {cyl.i} cylinder: across, from the {'+' if sign > 0 else '-'}z end"
        if lo > hi:
            dropped.append(Dropped(name, "", FINGER_DEPTH, "cylinder too short for the fingers"))
            continue
        u = float(np.clip(2 * sign * cyl.com_axis - cyl.length / 2.0 + g.tip, lo, hi))
        z = -sign * cyl.e
        p = cyl.o + cyl.e * sign * u
        for k, th in enumerate(cyl.angles):
            y = cyl.radial(th)
            label = f"{name} at {k * 360 // cyl.n}°"
            out.append(Proposal(_frame(_cross(y, z), y, z, p), label, cyl.i))
    return out


def _propose_cylinder_along(cyl: _Cylinder, cfg, g: GripperModel, dropped):
    """(c) Along the axis, on the end caps (for a cylinder short enough for the stroke):
    from the side at each angle, and the 180° twin."""
    lo, hi = _depth_range(cyl.r, cfg, g)
    if lo > hi:
        detail = f"caps of radius {cyl.r:.3f} m too small for the fingers"
        dropped.append(Dropped(f"shape {cyl.i} cylinder: along the axis", "", FINGER_DEPTH, detail))
        return []
    out = []
    u = float(np.clip(-cyl.r + g.tip, lo, hi))
    for k, th in enumerate(cyl.angles):
        nout = cyl.radial(th)
        z = -nout
        p = cyl.o + nout * u
        for ys in (1.0, -1.0):
            y = ys * cyl.e
            twin = "" if ys > 0 else " (180° twin)"
            label = f"shape {cyl.i} cylinder: along the axis, from {k * 360 // cyl.n}°" + twin
            out.append(Proposal(_frame(_cross(y, z), y, z, p), label, cyl.i))
    return out


def dedupe(proposals, pos_tol=1e-4, rot_tol=1e-3):
    """Drop proposals whose pose repeats an earlier one (position within ``pos_tol``,
    rotation within about ``rot_tol`` rad)."""
    # Each proposal is compared only with the kept ones in its own and the 26 neighbouring
    # cells of a grid of pos_tol (every pose within pos_tol lies there), by the test it
    # always had: the same proposals are kept.
    if not proposals:
        return []
    Ts = np.array([p.T for p in proposals])
    t = Ts[:, :3, 3]
    cell = np.floor(t / pos_tol).astype(np.int64)
    cell -= cell.min(axis=0) - 1
    span = cell.max(axis=0) + 2
    ids = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    steps = np.array(
        [
            (a * span[1] + b) * span[2] + c
            for a in (-1, 0, 1)
            for b in (-1, 0, 1)
            for c in (-1, 0, 1)
        ]
    )
    neighbours = (ids[:, None] + steps[None, :]).tolist()
    ids = ids.tolist()
    thr = 3.0 - rot_tol**2
    kept, cells = [], {}
    for i, p in enumerate(proposals):
        near = [j for k in neighbours[i] for j in cells.get(k, ())]
        if near:
            A = Ts[near]
            dp = np.linalg.norm(A[:, :3, 3] - t[i], axis=1)
            close = dp < pos_tol
            if np.any(close):
                tr = np.einsum("nij,ij->n", A[close, :3, :3], p.T[:3, :3])
                if np.any(tr > thr):
                    continue
        kept.append(p)
        cells.setdefault(ids[i], []).append(i)
    return kept


def _why_no_place(candidates, reach) -> str:
    """What kept the first place candidate out, for the log: none clear of the table and
    the map, or the first of its poses the reachability check refused, and why."""
    if not candidates:
        return " (no candidate clear of the table and the map)"
    why = getattr(reach, "reason", None)
    p = candidates[0]
    names = ("pre-place", "place", "retreat")
    for name, T, line in zip(names, (p.T_pre, p.T_place, p.T_retreat), TRIPLE_LINEAR, strict=True):
        said = why(T, line) if why is not None else ""
        if said:
            return f" ({len(candidates)} candidates; the first's {name}: {said})"
    return f" ({len(candidates)} candidates, none reachable)"


class GraspPlanner:
    """Computes, checks and ranks grasps of one object (see the module docstring)."""

    def __init__(self, cfg: GraspConfig | None = None, gripper: GripperModel | None = None):
        self.cfg = cfg or GraspConfig()
        self.g = gripper or GripperModel()
        if self.cfg.stroke_margin < 0 or self.cfg.pregrasp_distance < 0:
            raise GraspingError("stroke_margin and pregrasp_distance must be >= 0")

    def table_under(self, pts_world) -> float:
        """The table top under an object (its surface points in world): at its lowest
        point when that lies within REST_BAND of the configured table top (it rests on
        the table, as the estimate sees it), else the configured one."""
        low = float(np.min(np.asarray(pts_world)[:, 2]))
        return low if abs(low - self.cfg.table_z) <= REST_BAND else self.cfg.table_z

    # -------------------------------------------------------------------- candidates
    def candidates(self, solid: ObjectSolid, T_world_obj, symmetries=(), dropped=None):
        """Unique proposals over every equivalent pose ``T @ S`` (S: 3x3 rotations)."""
        dropped = [] if dropped is None else dropped
        T_wo = np.asarray(T_world_obj, float)
        poses = [T_wo]
        for S in symmetries:
            Te = T_wo.copy()
            Te[:3, :3] = T_wo[:3, :3] @ np.asarray(S, float)
            poses.append(Te)
        props = []
        for k, Te in enumerate(poses):
            props += propose(solid, Te, self.cfg, self.g, dropped if k == 0 else [])
        return dedupe(props)

    def _measure(self, solid, T_wo, prop, fam, T, pts):
        """The proposal at TCP pose T, centred between the object's extremes along the
        closing line: (T, points in its frame, slab mask, width, opening, swept gripper
        boxes), or a Dropped (nothing between the fingers, out of stroke, the gripper in
        the object)."""
        cfg, g = self.cfg, self.g
        P = (pts - T[:3, 3]) @ T[:3, :3]
        # every gripper box (and the slab) lies within |x| < reach_x of the TCP: the points
        # beyond cannot be inside any, the tests run on the others
        near = np.flatnonzero(np.abs(P[:, 0]) < self._reach_x())
        Pn = P[near]
        slab = np.zeros(len(P), dtype=bool)
        slab[near[g.contact_slab().inside(Pn, tol=-1e-9)]] = True
        if not np.any(slab):
            return Dropped(prop.label, fam, FINGER_DEPTH, "nothing between the fingers", T)
        y = P[slab, 1]
        ymax, ymin = float(y.max()), float(y.min())
        shift = (ymax + ymin) / 2.0
        T = T @ translation(y=shift)
        P[:, 1] -= shift
        Pn[:, 1] -= shift
        width = ymax - ymin
        if width > g.max_opening - cfg.stroke_margin:
            return Dropped(
                prop.label,
                fam,
                OUT_OF_STROKE,
                f"width {width:.4f} m > stroke {g.max_opening - cfg.stroke_margin:.4f} m",
                T,
            )
        opening = min(g.max_opening, width + 2.0 * cfg.approach_clearance)
        boxes = [b.extended_z(cfg.pregrasp_distance) for b in g.boxes(opening)]
        for b in boxes:
            if np.any(b.inside(Pn, tol=1e-6)):
                return Dropped(prop.label, fam, COLLISION, f"{b.name} inside the object", T)
        # the other way round: the object's sample points can miss a corner or an edge of
        # the gripper cutting into one of the object's edges between them; the gripper's
        # surface points against the primitives themselves do not
        Ti = invert_transform(T_wo) @ T
        for b, S in zip(boxes, self._surfaces(opening, boxes), strict=True):
            Q = S @ Ti[:3, :3].T + Ti[:3, 3]
            if np.any(solid.contains(Q, tol=1e-6)):
                return Dropped(prop.label, fam, COLLISION, f"{b.name} inside the object", T)
        # (a micrometre of slack: the depth rule puts the body at the clearance exactly)
        least = cfg.body_clearance - 1e-6
        gap, frame = g.rigid_gap(solid, invert_transform(T) @ T_wo, enough=least)
        if gap < least:
            detail = f"object {gap * 1000:.1f} mm from {frame} (< body_clearance)"
            return Dropped(prop.label, fam, COLLISION, detail, T)
        return T, P, slab, width, opening, boxes

    def _reach_x(self) -> float:
        """A bound on |x| (TCP frame) of every point of the swept gripper boxes and the
        contact slab, at any opening (the x extents do not depend on it)."""
        if getattr(self, "_reach_x_value", None) is None:
            g = self.g
            boxes = [*g.boxes(g.max_opening), g.contact_slab()]
            corners = np.vstack([b.extended_z(self.cfg.pregrasp_distance).corners() for b in boxes])
            self._reach_x_value = float(np.abs(corners[:, 0]).max()) + 1e-6
        return self._reach_x_value

    def _surfaces(self, opening, boxes, spacing=0.005):
        """Points on the faces of each box (TCP frame), at most ``spacing`` apart, its
        corners and edges included (kept per opening)."""
        cache = self.__dict__.setdefault("_surface_cache", {})
        if opening in cache:
            return cache[opening]
        if len(cache) >= 512:  # a planner kept for many objects: about 85 kB an opening
            cache.clear()
        out = []
        for b in boxes:
            n = [max(2, int(math.ceil(2 * h / spacing)) + 1) for h in b.half]
            lin = [np.linspace(-h, h, k) for h, k in zip(b.half, n, strict=True)]
            faces = []
            for a in range(3):
                u, v = [k for k in range(3) if k != a]
                gu, gv = np.meshgrid(lin[u], lin[v], indexing="ij")
                for sgn in (-1.0, 1.0):
                    f = np.empty((gu.size, 3))
                    f[:, a] = sgn * b.half[a]
                    f[:, u], f[:, v] = gu.ravel(), gv.ravel()
                    faces.append(f)
            L = np.vstack(faces)
            out.append(L @ b.T[:3, :3].T + b.T[:3, 3])
        cache[opening] = out
        return out

    def evaluate(
        self,
        solid: ObjectSolid,
        T_world_obj,
        prop: Proposal,
        pts_world=None,
        obstacles: Obstacles | None = None,
        table_z: float | None = None,
    ):
        """A Grasp or a Dropped for one proposal (the table top at table_z; None: where
        the object rests, see table_under)."""
        T_wo = np.asarray(T_world_obj, float)
        pts = solid.world_points(T_wo) if pts_world is None else pts_world
        if table_z is None:
            table_z = self.table_under(pts)
        cfg = self.cfg if table_z == self.cfg.table_z else replace(self.cfg, table_z=table_z)
        T = prop.T.copy()
        fam = family_of(T, cfg)
        m = self._measure(solid, T_wo, prop, fam, T, pts)
        if isinstance(m, Dropped):
            return m
        m = self._off_the_table(solid, T_wo, prop, fam, pts, m, cfg)
        if isinstance(m, Dropped):
            return m
        (T, P, slab, width, opening, boxes), low = m
        # (a nanometre of slack: a pose raised to the clearance lands on it up to rounding)
        if low < cfg.table_clearance - 1e-9:
            return Dropped(prop.label, fam, COLLISION, f"gripper {low:.4f} m from the table", T)
        clearance = self._map_clearance(T, boxes, obstacles, min(low, 0.1))
        if isinstance(clearance, str):
            return Dropped(prop.label, fam, COLLISION, clearance, T)
        left = P[slab & (P[:, 1] >= width / 2 - 1e-3)]
        right = P[slab & (P[:, 1] <= -width / 2 + 1e-3)]
        centre_tcp = (left.mean(axis=0) + right.mean(axis=0)) / 2.0
        centre = T[:3, :3] @ centre_tcp + T[:3, 3]
        com_w = T_wo[:3, :3] @ solid.com + T_wo[:3, 3]
        d_com = float(np.linalg.norm(centre - com_w))
        hold = self._turn_hold(solid, com_w - centre, T[:3, 1], cfg)
        most = min(cfg.max_grip_force, squeeze.strongest(width))
        if hold > most:
            why = (
                f"{hold:.0f} N per finger needed against the weight's turn about the grip "
                f"({d_com:.3f} m from the centre of mass); at most {most:.0f} N"
            )
            return Dropped(prop.label, fam, WEAK_HOLD, why, T)
        close, force = squeeze.closing_command(
            width,
            solid.mass,
            hold=hold,
            friction=cfg.friction,
            safety=cfg.safety_factor,
            min_force=cfg.min_grip_force,
            max_force=cfg.max_grip_force,
        )
        ang = approach_angle(T)
        score = (
            cfg.weight_com * d_com
            + cfg.weight_approach * ang
            + cfg.weight_clearance * max(0.0, cfg.clearance_target - clearance)
        )
        return Grasp(
            label=prop.label,
            family=fam,
            T_grasp=T,
            T_pre=T @ translation(z=-cfg.pregrasp_distance),
            T_retreat=translation(z=cfg.retreat_height) @ T,
            T_obj_in_tcp=invert_transform(T) @ T_wo,
            width=width,
            open_width=opening,
            close_width=close,
            grip_force=force,
            contact_centre=centre,
            com_distance=d_com,
            approach_angle=ang,
            clearance=clearance,
            score=score,
        )

    def _off_the_table(self, solid, T_wo, prop, fam, pts, m, cfg):
        """(the measure ``m``, the gripper's lowest point above the table): a grasp from
        above whose gripper comes nearer the table than ``table_clearance`` grips higher on
        the object, by at most ``max_raise`` and while the fingers still cover half the
        contact they had, measured anew there; a Dropped if that measure fails."""
        T, P, slab, width, opening, boxes = m
        low = self._lowest(T, boxes) - cfg.table_z
        up = -T[2, 2]  # how much backing off along the approach raises the gripper
        if low < cfg.table_clearance and up > 0.5:
            back = (cfg.table_clearance - low) / up
            T_up = T @ translation(z=-back)
            P_up = (pts - T_up[:3, 3]) @ T_up[:3, :3]
            if back <= cfg.max_raise and np.count_nonzero(
                self.g.contact_slab().inside(P_up, tol=-1e-9)
            ) >= 0.5 * np.count_nonzero(slab):
                # width and centring change where the object's cross-section does
                m = self._measure(solid, T_wo, prop, fam, T_up, pts)
                if isinstance(m, Dropped):
                    return m
                low = self._lowest(m[0], m[5]) - cfg.table_z
        return m, low

    @staticmethod
    def _lowest(T, boxes) -> float:
        corners = np.vstack([b.corners() for b in boxes]) @ T[:3, :3].T + T[:3, 3]
        return float(corners[:, 2].min())

    @staticmethod
    def _map_clearance(T, boxes, obstacles: Obstacles | None, clearance: float):
        """The gripper boxes' clearance to the map's occupied cells within 0.5 m (at most
        ``clearance``), or the reason the grasp collides with them (a str)."""
        if obstacles is None or not len(obstacles.centres):
            return clearance
        Q = (obstacles.centres - T[:3, 3]) @ T[:3, :3]
        Q = Q[np.linalg.norm(Q, axis=1) < 0.5]
        if not len(Q):
            return clearance
        d = np.min([b.distance(Q) for b in boxes], axis=0) - obstacles.resolution / 2.0
        if np.any(d <= 0.0):
            return f"{int(np.sum(d <= 0))} occupied map cells in the gripper's way"
        return min(clearance, float(d.min()))

    @staticmethod
    def _turn_hold(solid: ObjectSolid, lever, closing, cfg: GraspConfig) -> float:
        """The per-finger force that holds the weight's turn about the closing line
        (``closing``, a unit vector): its lever is the centre of mass's distance from
        the contact centre across that line (``lever``: contact centre to centre of
        mass), in whatever way the object is turned while carried."""
        r = np.asarray(lever, float)
        across = float(np.linalg.norm(r - np.dot(r, closing) * np.asarray(closing)))
        torque = solid.mass * robot.GRAVITY * across
        return squeeze.turn_force(torque, friction=cfg.friction, safety=cfg.turn_safety)

    def obstacles(
        self,
        solid: ObjectSolid,
        T_world_obj,
        grid=None,
        origin=None,
        resolution=0.0,
        unknown: bool | None = None,
        within=None,
        also=(),
    ):
        """Occupied (and unknown: if ``unknown``, by default as configured) voxel centres
        that are not the object's (near it at T_world_obj or at any pose of ``also``);
        ``within`` (lo, hi): only the cells of that world box."""
        if grid is None or not resolution > 0:
            return Obstacles.empty()
        from scipy.spatial import cKDTree

        g = np.asarray(grid)
        o = np.asarray(origin, float)
        lo_i = np.zeros(3, dtype=int)
        if within is not None:
            lo_i = np.clip(np.floor((np.asarray(within[0]) - o) / resolution), 0, g.shape)
            hi_i = np.clip(np.ceil((np.asarray(within[1]) - o) / resolution), 0, g.shape)
            lo_i, hi_i = lo_i.astype(int), hi_i.astype(int)
            g = g[lo_i[0] : hi_i[0], lo_i[1] : hi_i[1], lo_i[2] : hi_i[2]]
        mask = g == 1
        if self.cfg.unknown_is_occupied if unknown is None else unknown:
            mask |= g == 2
        idx = np.argwhere(mask)
        if not len(idx):
            return Obstacles.empty()
        centres = o + (idx + lo_i + 0.5) * resolution
        pts = np.vstack([solid.world_points(T) for T in (T_world_obj, *also)])
        # the table is a plane: its layers of the map are not obstacles
        top = self._table_layers_top(centres, solid.world_points(T_world_obj), resolution)
        centres = centres[centres[:, 2] > top]
        d, _ = cKDTree(pts).query(centres, distance_upper_bound=1.0)
        own = d < self.cfg.own_voxel_margin + resolution * math.sqrt(3) / 2
        return Obstacles(centres[~own], float(resolution))

    def _table_layers_top(self, centres, obj_pts, resolution: float) -> float:
        """The height up to which map cells are the table's: its top layer, and each
        layer above it (up to TABLE_LAYER_SPAN) whose cells cover TABLE_LAYER_COVER of the
        columns of the ring around the object's footprint (see TABLE_LAYER_SPAN)."""
        z0 = self.cfg.table_z
        top = z0 + resolution
        c = np.mean(obj_pts[:, :2], axis=0)
        r_in = float(np.max(np.linalg.norm(obj_pts[:, :2] - c, axis=1))) + resolution
        r_out = r_in + TABLE_LAYER_RING
        d = np.linalg.norm(centres[:, :2] - c, axis=1)
        ring = centres[(d > r_in) & (d <= r_out)]
        columns = math.pi * (r_out**2 - r_in**2) / resolution**2
        while top + resolution <= z0 + TABLE_LAYER_SPAN + 1e-9:
            layer = (ring[:, 2] > top) & (ring[:, 2] <= top + resolution)
            if np.count_nonzero(layer) < TABLE_LAYER_COVER * columns:
                break
            top += resolution
        return top

    # -------------------------------------------------------------------- the pipeline
    def _reachable(self, checked, reach, dropped) -> list:
        """The grasps of ``checked`` whose pre-grasp, grasp and retreat reach answers yes (all
        of them when reach is None), in order; the others go to ``dropped`` as unreachable."""
        if reach is None:
            return list(checked)
        ok = ask(
            reach,
            [T for gr in checked for T in (gr.T_pre, gr.T_grasp, gr.T_retreat)],
            TRIPLE_LINEAR * len(checked),
        )
        solution = getattr(reach, "solution", None)
        out = []
        for k, gr in enumerate(checked):
            three = list(ok[3 * k : 3 * k + 3])
            gr.reachable = bool(all(three))
            if gr.reachable:
                if solution is not None:
                    gr.q_pre, gr.q_grasp = solution(gr.T_pre), solution(gr.T_grasp, True)
                out.append(gr)
                continue
            which = [
                n for n, x in zip(("pre-grasp", "grasp", "retreat"), three, strict=True) if not x
            ]
            dropped.append(
                Dropped(
                    gr.label,
                    gr.family,
                    UNREACHABLE,
                    "no collision-free IK solution for the " + ", ".join(which),
                    gr.T_grasp,
                )
            )
        return out

    def _with_places(self, pending, out, reach, place_target, dropped) -> list:
        """Gives the reachable grasps of ``pending``, in rank order, their place poses until
        ``out`` holds max_grasps: those with a place go to ``out``, the others to
        ``dropped`` as no_place; answers those left unasked."""
        cfg = self.cfg
        pending = list(pending)
        while pending and not (cfg.max_grasps and len(out) >= cfg.max_grasps):
            n = (cfg.max_grasps - len(out)) if cfg.max_grasps else len(pending)
            batch, pending = pending[:n], pending[n:]
            cands = {}
            if place_target is not None:
                cands = {id(gr): place_target.candidates(gr) for gr in batch}
                if hasattr(reach, "prefetch"):
                    triples = [p for c in cands.values() for p in c]
                    reach.prefetch(
                        [T for p in triples for T in (p.T_pre, p.T_place, p.T_retreat)],
                        TRIPLE_LINEAR * len(triples),
                    )
            for gr in batch:
                if place_target is not None:
                    gr.places = place_target.accepted(cands[id(gr)], reach)
                    if not gr.places:
                        dropped.append(
                            Dropped(
                                gr.label,
                                gr.family,
                                NO_PLACE,
                                "no collision-free, reachable place pose"
                                + _why_no_place(cands[id(gr)], reach),
                                gr.T_grasp,
                            )
                        )
                        continue
                out.append(gr)
        return pending

    def plan(
        self,
        solid: ObjectSolid,
        T_world_obj,
        symmetries=(),
        obstacles=None,
        reach=None,
        place_target=None,
    ):
        """Ranked grasps and every dropped candidate.

        ``reach(poses) -> list[bool]`` checks TCP poses (None: not checked); it is called
        once for the pre-grasp, grasp and retreat of all the (at most
        ``max_reach_checks``) best feasible candidates, and again for the next as many
        while none of those checked is reachable with a place pose. ``place_target``
        (``places.PlaceTarget``, None: no target) gives each grasp its place poses; a grasp
        left without one is dropped. If reach has ``prefetch(poses)`` (``reach.BatchReach``)
        the place poses of all the grasps that may be returned are checked in one call per
        round.
        """
        cfg = self.cfg
        dropped: list[Dropped] = []
        props = self.candidates(solid, T_world_obj, symmetries, dropped)
        pts = solid.world_points(T_world_obj)
        table_z = self.table_under(pts)
        feasible = []
        for p in props:
            r = self.evaluate(solid, T_world_obj, p, pts, obstacles, table_z)
            (feasible if isinstance(r, Grasp) else dropped).append(r)
        feasible.sort(key=lambda gr: (gr.score, gr.label))
        # the best max_reach_checks at a time, until a batch gives a grasp with a place:
        # the best-ranked grasps can all be out of reach, or without a place in the zone
        rest = list(feasible)
        n = len(rest) if reach is None else max(0, cfg.max_reach_checks)
        out, pending = [], []
        while rest and not out and n > 0:
            checked, rest = rest[:n], rest[n:]
            pending = self._reachable(checked, reach, dropped)
            pending = self._with_places(pending, out, reach, place_target, dropped)
        for gr in [*pending, *rest]:
            dropped.append(
                Dropped(
                    gr.label,
                    gr.family,
                    NOT_CHECKED,
                    f"ranked below the {len(out)} grasps returned",
                    gr.T_grasp,
                )
            )
        return out, dropped
