"""The collision checker's inner loop, compiled with numba: forward kinematics of the
robot's frames and, per configuration, the sphere model against the distance fields, the
table, the mast and the robot itself (the rules are CollisionChecker's, collision.py).

Numpy batches cost ~90 µs per configuration here, most of it in the overhead of many small
array calls (FK alone is 13-19 µs: one call per joint and frame); the compiled loop pays
no such overhead, and it stops a configuration at its first sphere out of clearance and a
motion at its first invalid sample. The validity checks first test a bounding sphere per
group of up to six spheres (same frame, same field) and look at the group's spheres only
when the bound is not clear: the same verdicts (see _group_clear), 3.7 µs instead of 15 µs
per valid configuration of task4_v1_2 (docs/benchmarks.md, planning). The gap kernels
(batch_gaps, sphere_gaps) look at every sphere.

Everything a kernel needs comes packed in flat arrays (``Packed``), handed to the kernels
as one tuple ``model = Packed.args()`` in this order:

- steps ``step_floats`` (K, 16): a step's origin as 3x4 (12), its joint axis (3), its
  constant value (1); ``step_ints`` (K, 3): the parent's row in the frame table (0 = world,
  step k is row k + 1), the kind (FIXED, REVOLUTE, PRISMATIC), the index into q9 (-1: the
  constant).
- ``spheres`` (S, 4): centre in the frame, radius; ``sphere_frame_flags`` (S, 2): frame
  row, flags (TOUCH: the gripper's, which see the touch field and may touch inside the
  allowed box; BASE: the arm base's, exempt from the table, with a field of their own).
- groups ``group_spheres`` (G, 4): bounding sphere (centre in the frame, radius);
  ``group_frame_field_span`` (G, 4): frame row, the field its spheres see (MAIN,
  TOUCH_FIELD, BASE_FIELD, NO_MAP), the span of its members in ``group_members`` (S,), the
  sphere indices; ``group_levers`` (G, 9): per joint of q9, how far the group's spheres
  move at most per unit of the joint (0 for the joints after it).
- self-collision spheres ``self_centres`` (C, 3), ``self_frame_rows`` (C,) their frame
  rows; pairs ``pair_spheres`` (P, 2) the two self spheres' indices, ``pair_radii`` (P,)
  the radii's sum, ``pair_levers`` (P, 9) how fast the pair's distance may change per unit
  of each joint (0 for the joints before both: they move the two as one).
- the three fields ``main_field``, ``touch_field``, ``base_field`` as float32 arrays
  padded by one cell, with ``field_origins`` (3, 4): origin and resolution of each.
- the mast's capsules ``mast_capsules`` (M, 7): end a, end b, radius.
- ``params`` (PARAMS,): table centre and half edges, the mast's bounding box, the allowed
  box, the flags HAS_MAP, HAS_TOUCH, HAS_BASE, HAS_BOX, HAS_MAST (1.0 / 0.0), and the
  held object's gap to the bodies fixed to the TCP with its least allowed value
  (HELD_GAP < HELD_MIN: no configuration is valid).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields

import numba as nb
import numpy as np

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2
TOUCH, BASE = 1, 2
# indices into params
TABLE_C, TABLE_H, MAST_LO, MAST_HI, BOX_LO, BOX_HI = 0, 3, 6, 9, 12, 15
HAS_MAP, HAS_TOUCH, HAS_BASE, HAS_BOX, HAS_MAST = 18, 19, 20, 21, 22
# the held object's gap to the bodies fixed to the TCP (one for every configuration) and
# the least it may have
HELD_GAP, HELD_MIN = 23, 24
PARAMS = 25
HALF_SQRT3 = 0.5 * math.sqrt(3.0)  # half a cell's diagonal, in cells
MAIN, TOUCH_FIELD, BASE_FIELD, NO_MAP = 0, 1, 2, 3  # the field a group of spheres sees
MAST_NEAR = 0.3  # m: farther from the mast's bounding box, the box's distance stands for it
GAPS = ("map", "table", "mast", "self", "held")  # the columns of batch_gaps


@dataclass
class Packed:
    """The arrays of the module docstring (see collision.CollisionChecker._pack)."""

    step_floats: np.ndarray
    step_ints: np.ndarray
    spheres: np.ndarray
    sphere_frame_flags: np.ndarray
    group_spheres: np.ndarray
    group_frame_field_span: np.ndarray
    group_members: np.ndarray
    group_levers: np.ndarray
    self_centres: np.ndarray
    self_frame_rows: np.ndarray
    pair_spheres: np.ndarray
    pair_radii: np.ndarray
    pair_levers: np.ndarray
    main_field: np.ndarray
    touch_field: np.ndarray
    base_field: np.ndarray
    field_origins: np.ndarray
    mast_capsules: np.ndarray
    params: np.ndarray

    def __post_init__(self):
        self._args = tuple(getattr(self, f.name) for f in fields(self))

    def args(self) -> tuple:
        """The kernels' model tuple ``model``: the arrays in the order above. Each kernel
        unpacks it into these names: a named tuple read field by field in compiled code
        makes a check about 2.5 times slower (task4_v1_2, 20 000 random configurations)."""
        return self._args


NO_FIELD = np.full((1, 1, 1), -1.0, dtype=np.float32)


def c_array(a) -> np.ndarray:
    """a as a writable C-contiguous float64 array (copied only if it is not one): numba
    compiles a kernel anew for each array type, and read-only or strided arrays are
    other types (a 15 s compile in the middle of a plan)."""
    return np.require(a, dtype=np.float64, requirements="CW")


def warm_up() -> float:
    """Compiles every kernel (or loads it from numba's cache, __pycache__ beside this
    file) on a tiny model of the types CollisionChecker packs, so that no plan waits for
    a compile; returns the seconds it took (~15 s the first time, ~0.3 s from the cache)."""
    t0 = time.perf_counter()
    f = np.zeros((2, 2, 2), dtype=np.float32)
    step_floats = np.zeros((1, 16))
    step_floats[0, 0] = step_floats[0, 5] = step_floats[0, 10] = 1.0
    packed = Packed(
        step_floats=step_floats,
        step_ints=np.array([[0, REVOLUTE, 0]], dtype=np.int64),
        spheres=np.array([[0.0, 0.0, 0.0, 0.1]]),
        sphere_frame_flags=np.array([[1, 0]], dtype=np.int64),
        group_spheres=np.array([[0.0, 0.0, 0.0, 0.1]]),
        group_frame_field_span=np.array([[1, MAIN, 0, 1]], dtype=np.int64),
        group_members=np.array([0], dtype=np.int64),
        group_levers=np.ones((1, 9)),
        self_centres=np.zeros((2, 3)),
        self_frame_rows=np.array([1, 1], dtype=np.int64),
        pair_spheres=np.array([[0, 1]], dtype=np.int64),
        pair_radii=np.array([0.0]),
        pair_levers=np.ones((1, 9)),
        main_field=f,
        touch_field=NO_FIELD,
        base_field=NO_FIELD,
        field_origins=np.ones((3, 4)),
        mast_capsules=np.zeros((1, 7)),
        params=np.zeros(PARAMS),
    )
    model = packed.args()
    Q = np.zeros((2, 9))
    q = np.zeros(9)
    margins = np.zeros(4)
    lever = np.ones(9)
    lever.flags.writeable = False  # as CollisionChecker.lever_arms gives it
    batch_valid(Q, model, margins)
    one_valid(q, model, margins)
    first_invalid(Q, np.arange(2, dtype=np.int64), model, margins)
    motion_checked(q, q + 0.1, lever, 0.02, True, model, margins)
    batch_gaps(Q, model)
    sphere_gaps(q, model)
    centres(
        Q, step_floats, packed.step_ints, packed.spheres, packed.sphere_frame_flags[:, 0].copy()
    )
    return time.perf_counter() - t0


@nb.njit(cache=True, inline="always")
def _fk(q, step_floats, step_ints, T):
    """Frame table T (K+1, 3, 4) for q9 (row 0 the world)."""
    T[0, :, :] = 0.0
    T[0, 0, 0] = 1.0
    T[0, 1, 1] = 1.0
    T[0, 2, 2] = 1.0
    for k in range(step_ints.shape[0]):
        p = step_ints[k, 0]
        row = k + 1
        for i in range(3):
            a0 = T[p, i, 0]
            a1 = T[p, i, 1]
            a2 = T[p, i, 2]
            for j in range(4):
                v = a0 * step_floats[k, j] + a1 * step_floats[k, 4 + j] + a2 * step_floats[k, 8 + j]
                if j == 3:
                    v += T[p, i, 3]
                T[row, i, j] = v
        kind = step_ints[k, 1]
        if kind == FIXED:
            continue
        value = step_floats[k, 15] if step_ints[k, 2] < 0 else q[step_ints[k, 2]]
        x = step_floats[k, 12]
        y = step_floats[k, 13]
        z = step_floats[k, 14]
        if kind == REVOLUTE:
            c = math.cos(value)
            s = math.sin(value)
            C = 1.0 - c
            r00 = c + x * x * C
            r01 = x * y * C - z * s
            r02 = x * z * C + y * s
            r10 = y * x * C + z * s
            r11 = c + y * y * C
            r12 = y * z * C - x * s
            r20 = z * x * C - y * s
            r21 = z * y * C + x * s
            r22 = c + z * z * C
            for i in range(3):
                a0 = T[row, i, 0]
                a1 = T[row, i, 1]
                a2 = T[row, i, 2]
                T[row, i, 0] = a0 * r00 + a1 * r10 + a2 * r20
                T[row, i, 1] = a0 * r01 + a1 * r11 + a2 * r21
                T[row, i, 2] = a0 * r02 + a1 * r12 + a2 * r22
        else:
            for i in range(3):
                T[row, i, 3] += (T[row, i, 0] * x + T[row, i, 1] * y + T[row, i, 2] * z) * value


@nb.njit(cache=True, inline="always")
def _lookup(field, field_origins, which, x, y, z):
    """The field's value at (x, y, z) (its cell's; outside the grid, the nearest border
    cell's), and the distance from the point, clamped to the padded grid, to that cell's
    centre (at most sqrt(3)/2 cells). The value is 1-Lipschitz over cell centres, so at a
    point d away it is at least value - d - offset - sqrt(3)/2 cells."""
    res = field_origins[which, 3]
    i = int(math.floor((x - field_origins[which, 0]) / res)) + 1
    j = int(math.floor((y - field_origins[which, 1]) / res)) + 1
    k = int(math.floor((z - field_origins[which, 2]) / res)) + 1
    i = min(max(i, 0), field.shape[0] - 1)
    j = min(max(j, 0), field.shape[1] - 1)
    k = min(max(k, 0), field.shape[2] - 1)
    half = 0.5 * res
    ox = min(abs(x - field_origins[which, 0] - (i - 0.5) * res), half)
    oy = min(abs(y - field_origins[which, 1] - (j - 0.5) * res), half)
    oz = min(abs(z - field_origins[which, 2] - (k - 0.5) * res), half)
    return field[i, j, k], math.sqrt(ox * ox + oy * oy + oz * oz)


@nb.njit(cache=True, inline="always")
def _to_world(T, f, c, k):
    """World coordinates of point c[k, :3] given in frame row f."""
    cx = c[k, 0]
    cy = c[k, 1]
    cz = c[k, 2]
    x = T[f, 0, 0] * cx + T[f, 0, 1] * cy + T[f, 0, 2] * cz + T[f, 0, 3]
    y = T[f, 1, 0] * cx + T[f, 1, 1] * cy + T[f, 1, 2] * cz + T[f, 1, 3]
    z = T[f, 2, 0] * cx + T[f, 2, 1] * cy + T[f, 2, 2] * cz + T[f, 2, 3]
    return x, y, z


@nb.njit(cache=True, inline="always")
def _table_distance(x, y, z, params):
    """Distance of a point to the table model (a box)."""
    ex = max(abs(x - params[TABLE_C]) - params[TABLE_H], 0.0)
    ey = max(abs(y - params[TABLE_C + 1]) - params[TABLE_H + 1], 0.0)
    ez = max(abs(z - params[TABLE_C + 2]) - params[TABLE_H + 2], 0.0)
    return math.sqrt(ex * ex + ey * ey + ez * ez)


@nb.njit(cache=True, inline="always")
def _mast_box_distance(x, y, z, params):
    """Distance of a point to the bounding box of the mast's capsules."""
    bx = max(max(params[MAST_LO] - x, x - params[MAST_HI]), 0.0)
    by = max(max(params[MAST_LO + 1] - y, y - params[MAST_HI + 1]), 0.0)
    bz = max(max(params[MAST_LO + 2] - z, z - params[MAST_HI + 2]), 0.0)
    return math.sqrt(bx * bx + by * by + bz * bz)


@nb.njit(cache=True, inline="always")
def _sphere_gaps(T, s, model):
    """(map, table, mast) gaps of sphere s (its radius subtracted), its gap to the table
    had it no allowed box, and the offset of its field lookup (_lookup)."""
    (
        step_floats, step_ints, spheres, sphere_frame_flags, group_spheres,
        group_frame_field_span, group_members, group_levers, self_centres, self_frame_rows,
        pair_spheres, pair_radii, pair_levers, main_field, touch_field, base_field,
        field_origins, mast_capsules, params,
    ) = model  # fmt: skip
    x, y, z = _to_world(T, sphere_frame_flags[s, 0], spheres, s)
    r = spheres[s, 3]
    flags = sphere_frame_flags[s, 1]
    # the map
    map_gap = np.inf
    off = 0.0
    if params[HAS_MAP] > 0.0:
        if flags & BASE:
            if params[HAS_BASE] > 0.0:
                v, off = _lookup(base_field, field_origins, 2, x, y, z)
                map_gap = v - r
        elif (flags & TOUCH) and params[HAS_TOUCH] > 0.0:
            v, off = _lookup(touch_field, field_origins, 1, x, y, z)
            map_gap = v - r
        else:
            v, off = _lookup(main_field, field_origins, 0, x, y, z)
            map_gap = v - r
    # the table (a box); the base stands on it, the gripper may touch inside the box
    table_gap = np.inf
    exempt = (flags & BASE) != 0
    if not exempt and (flags & TOUCH) and params[HAS_BOX] > 0.0:
        exempt = (
            x >= params[BOX_LO] - r
            and y >= params[BOX_LO + 1] - r
            and z >= params[BOX_LO + 2] - r
            and x <= params[BOX_HI] + r
            and y <= params[BOX_HI + 1] + r
            and z <= params[BOX_HI + 2] + r
        )
    raw = np.inf  # the gap to the table even inside the allowed box (motion_checked)
    if (flags & BASE) == 0:
        raw = _table_distance(x, y, z, params) - r
    if not exempt:
        table_gap = raw
    # the mast (capsules)
    mast_gap = np.inf
    if mast_capsules.shape[0] > 0:
        box = _mast_box_distance(x, y, z, params)
        if box > MAST_NEAR:
            mast_gap = box - r
        else:
            for cap in range(mast_capsules.shape[0]):
                ax = mast_capsules[cap, 3] - mast_capsules[cap, 0]
                ay = mast_capsules[cap, 4] - mast_capsules[cap, 1]
                az = mast_capsules[cap, 5] - mast_capsules[cap, 2]
                qx = x - mast_capsules[cap, 0]
                qy = y - mast_capsules[cap, 1]
                qz = z - mast_capsules[cap, 2]
                L2 = ax * ax + ay * ay + az * az
                t = 0.0
                if L2 > 0.0:
                    t = min(max((qx * ax + qy * ay + qz * az) / L2, 0.0), 1.0)
                dx = qx - t * ax
                dy = qy - t * ay
                dz = qz - t * az
                d = math.sqrt(dx * dx + dy * dy + dz * dz) - mast_capsules[cap, 6] - r
                mast_gap = min(mast_gap, d)
    return map_gap, table_gap, mast_gap, raw, off


@nb.njit(cache=True, inline="always")
def _group_bounds(T, g, model):
    """Lower bounds of the (map, table, mast) gaps of every sphere of group g from its
    bounding sphere alone, and the cell edge of the field it sees (0: none). They hold
    because the table's and the mast's bounding boxes are 1-Lipschitz lower bounds of what
    the spheres see, and the field's value falls by at most the distance between cell
    centres (_lookup: the members' cells are within the group centre's offset, the
    member's distance and sqrt(3)/2 cells of its cell's centre); the table's bound ignores
    the allowed box (a lower bound still). The same bounds hold for members moved by d,
    less d: they are measured from the group's centre as it is."""
    (
        step_floats, step_ints, spheres, sphere_frame_flags, group_spheres,
        group_frame_field_span, group_members, group_levers, self_centres, self_frame_rows,
        pair_spheres, pair_radii, pair_levers, main_field, touch_field, base_field,
        field_origins, mast_capsules, params,
    ) = model  # fmt: skip
    x, y, z = _to_world(T, group_frame_field_span[g, 0], group_spheres, g)
    R = group_spheres[g, 3]
    kind = group_frame_field_span[g, 1]
    lm = np.inf
    res = 0.0
    if kind < NO_MAP:
        field = main_field if kind == MAIN else (touch_field if kind == TOUCH_FIELD else base_field)
        res = field_origins[kind, 3]
        v, off = _lookup(field, field_origins, kind, x, y, z)
        lm = v - R - off - HALF_SQRT3 * res
    lt = _table_distance(x, y, z, params) - R
    ls = np.inf
    if params[HAS_MAST] > 0.0:
        ls = _mast_box_distance(x, y, z, params) - R
    return lm, lt, ls, res


@nb.njit(cache=True, inline="always")
def _group_clear(T, g, model, margins):
    """Is every sphere of group g within the margins, judged by the group's bounds
    (a sufficient test: never a different verdict than the spheres')?"""
    lm, lt, ls, _ = _group_bounds(T, g, model)
    return lm >= margins[0] and lt >= margins[1] and ls >= margins[2]


@nb.njit(cache=True, inline="always")
def _centre(T, f, c, k, out):
    for i in range(3):
        out[i] = T[f, i, 0] * c[k, 0] + T[f, i, 1] * c[k, 1] + T[f, i, 2] * c[k, 2] + T[f, i, 3]


@nb.njit(cache=True, inline="always")
def _buffers(model):
    """The frame table and the self spheres' world centres that a kernel fills."""
    step_ints = model[1]
    self_centres = model[8]
    return np.empty((step_ints.shape[0] + 1, 3, 4)), np.empty((self_centres.shape[0], 3))


@nb.njit(cache=True, inline="always")
def _pair_gap(W, pair_spheres, pair_radii, p):
    """Gap of self pair p (W: the self spheres' world centres)."""
    a = pair_spheres[p, 0]
    b = pair_spheres[p, 1]
    dx = W[a, 0] - W[b, 0]
    dy = W[a, 1] - W[b, 1]
    dz = W[a, 2] - W[b, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - pair_radii[p]


@nb.njit(cache=True, inline="always")
def _valid(q, model, margins, T, W):
    """One configuration within every margin (map, table, mast, self)?"""
    (
        step_floats, step_ints, spheres, sphere_frame_flags, group_spheres,
        group_frame_field_span, group_members, group_levers, self_centres, self_frame_rows,
        pair_spheres, pair_radii, pair_levers, main_field, touch_field, base_field,
        field_origins, mast_capsules, params,
    ) = model  # fmt: skip
    if params[HELD_GAP] < params[HELD_MIN]:
        return False
    _fk(q, step_floats, step_ints, T)
    for g in range(group_spheres.shape[0]):
        if _group_clear(T, g, model, margins):
            continue
        for k in range(group_frame_field_span[g, 2], group_frame_field_span[g, 3]):
            dm, dt, ds, _, _ = _sphere_gaps(T, group_members[k], model)
            if dm < margins[0] or dt < margins[1] or ds < margins[2]:
                return False
    for k in range(self_centres.shape[0]):
        _centre(T, self_frame_rows[k], self_centres, k, W[k])
    for p in range(pair_spheres.shape[0]):
        a = pair_spheres[p, 0]
        b = pair_spheres[p, 1]
        dx = W[a, 0] - W[b, 0]
        dy = W[a, 1] - W[b, 1]
        dz = W[a, 2] - W[b, 2]
        lim = pair_radii[p] + margins[3]
        if dx * dx + dy * dy + dz * dz < lim * lim:
            return False
    return True


@nb.njit(cache=True)
def batch_valid(Q, model, margins):
    """Valid (N,) for configurations Q (N, 9); model: Packed.args()."""
    T, W = _buffers(model)
    out = np.empty(Q.shape[0], dtype=np.bool_)
    for n in range(Q.shape[0]):
        out[n] = _valid(Q[n], model, margins, T, W)
    return out


@nb.njit(cache=True)
def one_valid(q, model, margins):
    """batch_valid for one configuration q (9,)."""
    T, W = _buffers(model)
    return _valid(q, model, margins, T, W)


@nb.njit(cache=True)
def first_invalid(Q, order, model, margins):
    """The first k of ``order`` whose configuration Q[order[k]] is invalid, or -1."""
    T, W = _buffers(model)
    for k in range(order.shape[0]):
        if not _valid(Q[order[k]], model, margins, T, W):
            return k
    return -1


@nb.njit(cache=True)
def _travel(dq, levers, out):
    """out[k] = sum_i |dq_i| levers[k, i]: how far item k moves at most along dq."""
    for k in range(levers.shape[0]):
        v = 0.0
        for i in range(dq.shape[0]):
            v += abs(dq[i]) * levers[k, i]
        out[k] = v


@nb.njit(cache=True)
def _clearance(q, model, margins, Lg, Lp, span, gact, ng, pact, npr, T, W):
    """(valid, advance, ng, npr) for configuration q moving along a direction whose unit
    step moves group g by at most Lg[g] and changes pair p's distance by at most Lp[p]:
    valid as _valid says; advance, how many unit steps q may move and stay valid (0 when
    invalid or unproven). A sphere that moves by d changes its table and mast gaps by at
    most d (the mast's by more only where both exceed MAST_NEAR - r, far above any
    margin) and its field value by at most d + its lookup's offset + sqrt(3)/2 cells
    (_lookup; that is taken off; a group's bound already has it, see _group_bounds). The
    gripper's allowed box is ignored (the sphere may leave it): the table's gap counts as
    if none.

    Only the groups gact[:ng] and the pairs pact[:npr] are looked at; one whose slack
    covers ``span`` unit steps is safe along the whole motion and is dropped from them
    (moved past the new ng, npr)."""
    (
        step_floats, step_ints, spheres, sphere_frame_flags, group_spheres,
        group_frame_field_span, group_members, group_levers, self_centres, self_frame_rows,
        pair_spheres, pair_radii, pair_levers, main_field, touch_field, base_field,
        field_origins, mast_capsules, params,
    ) = model  # fmt: skip
    if params[HELD_GAP] < params[HELD_MIN]:
        return False, 0.0, ng, npr
    _fk(q, step_floats, step_ints, T)
    adv = np.inf
    i = 0
    while i < ng:
        g = gact[i]
        lm, lt, ls, res = _group_bounds(T, g, model)
        if lm >= margins[0] and lt >= margins[1] and ls >= margins[2]:
            slack = min(lm - margins[0], lt - margins[1], ls - margins[2])
        else:
            slack = np.inf
            for k in range(group_frame_field_span[g, 2], group_frame_field_span[g, 3]):
                dm, dt, ds, raw, off = _sphere_gaps(T, group_members[k], model)
                if dm < margins[0] or dt < margins[1] or ds < margins[2]:
                    return False, 0.0, ng, npr
                dm -= off + HALF_SQRT3 * res  # what the field may lose as the sphere moves
                slack = min(slack, dm - margins[0], raw - margins[1], ds - margins[2])
        if slack >= Lg[g] * span:
            ng -= 1
            gact[i] = gact[ng]
            gact[ng] = g
            continue
        if Lg[g] > 0.0:
            adv = min(adv, slack / Lg[g])
        i += 1
    for k in range(self_centres.shape[0]):
        _centre(T, self_frame_rows[k], self_centres, k, W[k])
    i = 0
    while i < npr:
        p = pact[i]
        d = _pair_gap(W, pair_spheres, pair_radii, p)
        if d < margins[3]:
            return False, 0.0, ng, npr
        if d - margins[3] >= Lp[p] * span:
            npr -= 1
            pact[i] = pact[npr]
            pact[npr] = p
            continue
        if Lp[p] > 0.0:
            adv = min(adv, (d - margins[3]) / Lp[p])
        i += 1
    return True, max(adv, 0.0), ng, npr


@nb.njit(cache=True, inline="always")
def _travels(dq, model):
    """Per group and per self pair, its travel bound along dq (see _clearance)."""
    group_levers = model[7]
    pair_levers = model[12]
    Lg = np.empty(group_levers.shape[0])
    Lp = np.empty(pair_levers.shape[0])
    _travel(dq, group_levers, Lg)
    _travel(dq, pair_levers, Lp)
    return Lg, Lp


@nb.njit(cache=True)
def clearance(q, dq, model, margins):
    """(valid, advance) of _clearance for configuration q moving along dq, every group
    and pair looked at (tests)."""
    T, W = _buffers(model)
    Lg, Lp = _travels(dq, model)
    gact = np.arange(Lg.shape[0])
    pact = np.arange(Lp.shape[0])
    ok, adv, _, _ = _clearance(
        q, model, margins, Lg, Lp, np.inf, gact, Lg.shape[0], pact, Lp.shape[0], T, W
    )
    return ok, adv


@nb.njit(cache=True)
def motion_checked(qa, qb, lever, delta, skip_start, model, margins):
    """The straight segment qa -> qb by conservative advancement, coarse first: the end,
    the start, then the middle of each stretch not yet proven, breadth first (an
    invalid motion is found early). Each valid sample proves the stretch around it that
    its advance covers, both ways; a stretch no longer than the step that moves no
    sphere more than delta (``lever``: per joint the bound of any sphere's travel) is
    left, so that the motion is checked at least every delta, and wherever the clearance
    allows, every configuration on it is proven valid, not only the samples. A group or
    pair whose slack at a sample covers the whole motion is not looked at again (most of
    them, for OMPL's short motions). Returns (samples checked, t of the invalid one or
    -1); ``skip_start``: qa is not judged (its advance is used)."""
    T, W = _buffers(model)
    dq = qb - qa
    Lg, Lp = _travels(dq, model)
    gact = np.arange(Lg.shape[0])
    pact = np.arange(Lp.shape[0])
    ng = Lg.shape[0]
    npr = Lp.shape[0]
    span = 1.0  # t from 0 to 1: an item safe for one unit step is safe along the motion
    L = 0.0
    for i in range(qa.shape[0]):
        L += abs(dq[i]) * lever[i]
    ok, adv_b, ng, npr = _clearance(qb, model, margins, Lg, Lp, span, gact, ng, pact, npr, T, W)
    if not ok:
        return 1, 1.0
    if L <= 0.0:
        return 1, -1.0
    step = delta / L  # in t: no sphere moves more than delta
    ok, adv_a, ng, npr = _clearance(qa, model, margins, Lg, Lp, span, gact, ng, pact, npr, T, W)
    checked = 1 if skip_start else 2
    if not ok:
        if not skip_start:
            return checked, 0.0
        adv_a = 0.0
    # the stretches not yet proven, a ring buffer: they are disjoint and longer than step
    cap = int(1.0 / step) + 4
    lo = np.empty(cap)
    hi = np.empty(cap)
    head = 0
    size = 0
    if (1.0 - adv_b) - adv_a > step:
        lo[0] = adv_a
        hi[0] = 1.0 - adv_b
        size = 1
    q = np.empty(qa.shape[0])
    while size > 0:
        a = lo[head]
        b = hi[head]
        head = (head + 1) % cap
        size -= 1
        t = 0.5 * (a + b)
        for i in range(qa.shape[0]):
            q[i] = qa[i] + dq[i] * t
        ok, adv, ng, npr = _clearance(q, model, margins, Lg, Lp, span, gact, ng, pact, npr, T, W)
        checked += 1
        if not ok:
            return checked, t
        for s0, s1 in ((a, t - adv), (t + adv, b)):
            if s1 - s0 > step:
                k = (head + size) % cap
                lo[k] = s0
                hi[k] = s1
                size += 1
    return checked, -1.0


@nb.njit(cache=True)
def sphere_gaps(q, model):
    """For one configuration: (S, 3) gaps of every sphere to the map, the table and the
    mast, and (P,) the gap of every self-collision pair (what explains a collision)."""
    (
        step_floats, step_ints, spheres, sphere_frame_flags, group_spheres,
        group_frame_field_span, group_members, group_levers, self_centres, self_frame_rows,
        pair_spheres, pair_radii, pair_levers, main_field, touch_field, base_field,
        field_origins, mast_capsules, params,
    ) = model  # fmt: skip
    T, W = _buffers(model)
    _fk(q, step_floats, step_ints, T)
    g = np.empty((spheres.shape[0], 3))
    for s in range(spheres.shape[0]):
        dm, dt, ds, _, _ = _sphere_gaps(T, s, model)
        g[s, 0] = dm
        g[s, 1] = dt
        g[s, 2] = ds
    for k in range(self_centres.shape[0]):
        _centre(T, self_frame_rows[k], self_centres, k, W[k])
    pg = np.empty(pair_spheres.shape[0])
    for p in range(pair_spheres.shape[0]):
        pg[p] = _pair_gap(W, pair_spheres, pair_radii, p)
    return g, pg


@nb.njit(cache=True)
def batch_gaps(Q, model):
    """(N, 5): per configuration the smallest gap (m, radii subtracted, margins not) to the
    map, the table, the mast, between two links, and the held object's to the bodies fixed
    to the TCP (GAPS)."""
    params = model[18]
    out = np.full((Q.shape[0], 5), np.inf)
    for n in range(Q.shape[0]):
        out[n, 4] = params[HELD_GAP]
        g, pg = sphere_gaps(Q[n], model)
        for j in range(3):
            for s in range(g.shape[0]):
                out[n, j] = min(out[n, j], g[s, j])
        for p in range(pg.shape[0]):
            out[n, 3] = min(out[n, 3], pg[p])
    return out


@nb.njit(cache=True)
def centres(Q, step_floats, step_ints, points, frame_rows):
    """(N, len(points), 3) world coordinates of sphere centres ``points`` (each given in
    the frame of its row in ``frame_rows``)."""
    T = np.empty((step_ints.shape[0] + 1, 3, 4))
    out = np.empty((Q.shape[0], points.shape[0], 3))
    for n in range(Q.shape[0]):
        _fk(Q[n], step_floats, step_ints, T)
        for s in range(points.shape[0]):
            _centre(T, frame_rows[s], points, s, out[n, s])
    return out


@nb.njit(cache=True)
def frames(Q, step_floats, step_ints):
    """(N, K+1, 3, 4) the frame table of every configuration (tests: FK against numpy)."""
    out = np.empty((Q.shape[0], step_ints.shape[0] + 1, 3, 4))
    T = np.empty((step_ints.shape[0] + 1, 3, 4))
    for n in range(Q.shape[0]):
        _fk(Q[n], step_floats, step_ints, T)
        out[n] = T
    return out
