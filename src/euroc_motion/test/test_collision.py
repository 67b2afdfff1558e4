"""The collision checker on known configurations, and the distance field's bound."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_description import robot
from euroc_motion.collision import (
    HELD_RIGID_MIN_GAP,
    CollisionChecker,
    DistanceField,
    box_spheres,
    cylinder_spheres,
)
from euroc_motion.kinematics import Kinematics
from euroc_motion.maps import grid_from_boxes

UP = np.zeros(9)  # arm straight up
READY = np.array([0.0, 0.0, 0.0, 0.5, 0.0, -1.2, 0.0, 1.4, 0.0])  # TCP ahead, pointing down


def _box_distance(p, T, size):
    local = (p - T[:3, 3]) @ T[:3, :3]
    return np.linalg.norm(np.maximum(np.abs(local) - np.asarray(size) / 2, 0.0), axis=-1)


def test_primitive_spheres_cover_the_primitive():
    rng = np.random.default_rng(0)
    c, r = box_spheres((0.06, 0.10, 0.06))
    pts = rng.uniform(-1, 1, (2000, 3)) * [0.03, 0.05, 0.03]
    assert np.all(np.min(np.linalg.norm(pts[:, None] - c[None], axis=2) - r, axis=1) <= 1e-12)
    c, r = cylinder_spheres(0.07, 0.2)
    ang = rng.uniform(0, 2 * np.pi, 2000)
    rad = 0.07 * np.sqrt(rng.uniform(0, 1, 2000))
    pts = np.stack([rad * np.cos(ang), rad * np.sin(ang), rng.uniform(-0.1, 0.1, 2000)], 1)
    assert np.all(np.min(np.linalg.norm(pts[:, None] - c[None], axis=2) - r, axis=1) <= 1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_distance_field_is_a_lower_bound(seed):
    rng = np.random.default_rng(seed)
    T = np.eye(4)
    T[:3, 3] = rng.uniform(-0.3, 0.3, 3)
    a = rng.uniform(-np.pi, np.pi)
    T[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    size = rng.uniform(0.02, 0.3, 3)
    grid, origin, res = grid_from_boxes([(T, size)], (-0.6, -0.6, -0.6), (0.6, 0.6, 0.6), 0.02)
    field = DistanceField(grid, origin, res)
    p = rng.uniform(-0.55, 0.55, (500, 3))
    true = np.minimum(_box_distance(p, T, size), 0.6 - np.max(np.abs(p), axis=1))
    assert np.all(field.distance(p) <= true + 1e-9)


def test_known_configurations(task4):
    desc, _ = task4
    kin = Kinematics(desc, 0.07)
    c = CollisionChecker(kin, margin=0.01)
    assert c.is_valid(UP) and c.is_valid(READY)
    low = READY.copy()
    low[7] = 0.3  # J6 straightened: the gripper dips into the table
    low[3] = 1.3
    assert not c.is_valid(low)
    assert "table" in c.explain(low)
    folded = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2.09, 0.0, -2.2, 0.0])  # gripper into link 5
    assert "self-collision" in c.explain(folded)


def test_map_obstacle_allowed_touch_and_held_object(task4):
    desc, _ = task4
    kin = Kinematics(desc, 0.07)
    c = CollisionChecker(kin, margin=0.01)
    tcp = kin.tcp_one(READY)
    # a 5 cm cube between the fingers: blocked, unless touching it is allowed
    cube = np.eye(4)
    cube[:3, 3] = tcp[:3, 3]
    grid, origin, res = grid_from_boxes([(cube, [0.05, 0.05, 0.05])], resolution=0.02)
    c.set_map(DistanceField(grid, origin, res))
    assert not c.is_valid(READY)
    assert "map" in c.explain(READY)
    # the message names what the map holds there: cells seen occupied, near the TCP
    near = c.explain(READY).split("occupied at (")[1].split(")")[0]
    assert np.linalg.norm(np.array([float(v) for v in near.split(",")]) - tcp[:3, 3]) < 0.06
    c.set_allowed_touch(tcp[:3, 3] - 0.05, tcp[:3, 3] + 0.05)
    assert c.is_valid(READY)
    c.set_allowed_touch(None)
    # unknown space is not free
    c.set_map(DistanceField(np.full((10, 10, 10), 2, np.uint8), tcp[:3, 3] - 0.1, 0.02))
    assert not c.is_valid(READY)
    assert "(lwr_base; outside the map at (" in c.explain(READY)  # the grid is 20 cm wide
    # a held bar sticking out sideways hits an obstacle the gripper alone misses
    wall = np.eye(4)
    wall[:3, 3] = tcp[:3, 3] + [0.0, 0.25, 0.0]
    grid, origin, res = grid_from_boxes([(wall, [0.2, 0.05, 0.3])], resolution=0.02)
    c.set_map(DistanceField(grid, origin, res))
    assert c.is_valid(READY)
    from euroc_description.description import Shape

    bar = Shape(type="box", pose=(0.0,) * 6, density=1000.0, size=(0.02, 0.5, 0.02))
    c.set_held_object([bar], np.eye(4))
    assert not c.is_valid(READY)
    assert "held_object" in c.explain(READY)
    c.set_held_object(None)
    assert c.is_valid(READY)


def _mapped(task4) -> tuple[Kinematics, CollisionChecker]:
    """The task 4 robot and a checker with the scene's obstacles mapped (2 cm)."""
    desc, boxes = task4
    kin = Kinematics(desc, 0.07)
    c = CollisionChecker(kin)
    c.set_map(DistanceField(*grid_from_boxes(boxes)))
    return kin, c


def test_batch_equals_single(task4):
    kin, c = _mapped(task4)
    rng = np.random.default_rng(5)
    Q = rng.uniform(kin.lower, kin.upper, (200, 9))
    batch = c.check(Q)
    assert 0 < batch.sum() < 200
    assert list(batch) == [c.is_valid(q) for q in Q]


def test_the_base_sees_what_lies_on_the_table_not_its_noise_nor_unknown_space(task4):
    desc, _ = task4
    kin = Kinematics(desc, 0.07)
    c = CollisionChecker(kin, margin=0.01)
    foot = kin.lwr_base(UP)[:3, 3]
    beside = np.eye(4)
    beside[:3, 3] = foot + [0.12, 0.0, 0.02]  # a fallen bar 4 cm high, 12 cm from the axis
    lo, hi = (
        foot - [0.5, 0.5, 0.05],
        foot + [0.5, 0.5, 1.6],
    )  # the grid starts under the table as the map does
    grid, origin, res = grid_from_boxes([(beside, [0.06, 0.2, 0.04])], lo, hi, 0.01)
    c.set_map(DistanceField(grid, origin, res))
    assert not c.is_valid(UP)
    assert "lwr_base" in c.explain(UP)
    # the same bar as a 1 cm layer on the table top (noise) does not block the base
    flat = beside.copy()
    flat[2, 3] = foot[2] + 0.005
    grid, origin, res = grid_from_boxes([(flat, [0.06, 0.2, 0.01])], lo, hi, 0.01)
    c.set_map(DistanceField(grid, origin, res))
    assert c.is_valid(UP)
    # unknown space around the foot (no camera sees it) does not block the base
    X, Y, Z = np.meshgrid(
        *[origin[k] + (np.arange(grid.shape[k]) + 0.5) * res - foot[k] for k in range(3)],
        indexing="ij",
    )
    ring = (np.hypot(X, Y) > 0.09) & (np.hypot(X, Y) < 0.2) & (Z > 0.02) & (Z < 0.035)
    grid[ring] = 2
    c.set_map(DistanceField(grid, origin, res))
    assert c.is_valid(UP)
    grid[ring] = 1  # the same cells seen occupied do
    c.set_map(DistanceField(grid, origin, res))
    assert "lwr_base" in c.explain(UP)


def test_a_base_that_never_moves_is_exempt_from_the_map(task1):
    desc = task1
    kin = Kinematics(desc, 0.07)
    c = CollisionChecker(kin, margin=0.01)
    foot = kin.lwr_base(UP)[:3, 3]
    beside = np.eye(4)
    beside[:3, 3] = foot + [0.12, 0.0, 0.02]
    lo, hi = foot - [0.5, 0.5, 0.05], foot + [0.5, 0.5, 1.6]
    grid, origin, res = grid_from_boxes([(beside, [0.06, 0.2, 0.04])], lo, hi, 0.01)
    c.set_map(DistanceField(grid, origin, res))
    assert c.is_valid(UP)


def test_touch_fields_are_kept_while_the_map_stays(task4):
    """Setting the same allowed-touch box again reuses its field (no new distance
    transform), with the same answers as a fresh checker; a new map forgets them."""
    desc, _ = task4
    kin = Kinematics(desc, 0.07)
    tcp = kin.tcp_one(READY)
    cube = np.eye(4)
    cube[:3, 3] = tcp[:3, 3]
    grid, origin, res = grid_from_boxes([(cube, [0.05, 0.05, 0.05])], resolution=0.02)
    field = DistanceField(grid, origin, res)
    lo, hi = tcp[:3, 3] - 0.05, tcp[:3, 3] + 0.05
    c = CollisionChecker(kin, margin=0.01)
    c.set_map(field)
    c.set_allowed_touch(lo, hi)
    first = c._touch_field
    Q = np.array([READY, UP, READY + 0.05])
    ok = c.check(Q)
    c.set_allowed_touch(None)
    assert c._touch_field is None
    c.set_allowed_touch(lo + 0.01, hi)  # another box, its own field
    assert c._touch_field is not first
    c.set_allowed_touch(lo, hi)
    assert c._touch_field is first
    assert np.array_equal(c.check(Q), ok)
    fresh = CollisionChecker(kin, margin=0.01)
    fresh.set_map(field)
    fresh.set_allowed_touch(lo, hi)
    assert np.array_equal(fresh.check(Q), ok)
    for k, v in fresh.clearances(Q).items():
        assert np.array_equal(c.clearances(Q)[k], v), k
    c.set_map(DistanceField(grid, origin, res))  # a new map
    assert c._touch_field is not first


def test_nearest_obstacle_names_the_cell_and_the_border():
    grid = np.zeros((10, 10, 10), np.uint8)
    grid[7, 5, 5] = 2
    f = DistanceField(grid, np.zeros(3), 0.01)
    state, c = f.nearest_obstacle([0.055, 0.055, 0.055], reach=0.05)
    assert state == "unknown" and np.allclose(c, [0.075, 0.055, 0.055])
    assert f.nearest_obstacle([0.055, 0.055, 0.055], reach=0.01) is None
    state, c = f.nearest_obstacle([0.005, 0.05, 0.05], reach=0.05)  # the border is nearer
    assert state == "outside the map" and np.allclose(c, [0.0, 0.05, 0.05])
    assert f.nearest_obstacle([-0.2, 0.05, 0.05])[0] == "outside the map"


def _reference_gaps(c: CollisionChecker, Q) -> np.ndarray:
    """A numpy oracle of the compiled kernels (collision_kernels): per configuration the smallest
    gap to the map, the table, the mast (exact capsules) and between links, (N, 4)."""
    from euroc_motion.collision import HELD

    F = c.kin.frames(Q)

    def world(centres):
        parts = []
        for f, cen in zip(c._groups, centres, strict=True):
            T = F["tcp" if f == HELD else f]
            parts.append(np.einsum("nij,sj->nsi", T[:, :3, :3], cen) + T[:, None, :3, 3])
        return np.concatenate(parts, axis=1)

    P, r, n = world(c._centres), c.radii, len(Q)
    flat = P.reshape(-1, 3)
    gm = np.full((n, r.size), np.inf)
    if c.field is not None:
        gm = c.field.distance(flat).reshape(n, -1) - r
        if c._touch_field is not None:
            idx = np.flatnonzero(c._touch_ok)
            gm[:, idx] = c._touch_field.distance(P[:, idx].reshape(-1, 3)).reshape(n, -1) - r[idx]
        base = np.flatnonzero(c._on_table_exempt)
        if c._base_field is None:
            gm[:, base] = np.inf
        else:
            gm[:, base] = c._base_field.distance(P[:, base].reshape(-1, 3)).reshape(n, -1) - r[base]
    centre, half = c._table_box()
    gt = np.linalg.norm(np.maximum(np.abs(P - centre) - half, 0.0), axis=2) - r
    exempt = np.broadcast_to(c._on_table_exempt, gt.shape).copy()
    if c.allowed_box is not None:
        lo, hi = c.allowed_box
        inside = np.all((P >= lo - r[:, None]) & (P <= hi + r[:, None]), axis=2)
        exempt |= inside & c._touch_ok
    gt[exempt] = np.inf
    gs = np.full(flat.shape[0], np.inf)
    for a, b, rad in zip(c.static_a, c.static_b, c.static_radii, strict=True):
        ab = b - a
        t = np.clip(((flat - a) @ ab) / (ab @ ab), 0.0, 1.0) if ab @ ab > 0 else 0.0 * flat[:, 0]
        gs = np.minimum(gs, np.linalg.norm(flat - (a + t[:, None] * ab), axis=1) - rad)
    gs = gs.reshape(n, -1) - r
    S = world(c._self_centres)
    gp = np.linalg.norm(S[:, c._pa] - S[:, c._pb], axis=2) - c._pair_r
    gp = gp.min(1) if gp.size else np.full(n, np.inf)
    return np.stack([gm.min(1), gt.min(1), gs.min(1), gp], 1)


def test_compiled_frames_equal_the_numpy_kinematics(task4):
    from euroc_motion import collision_kernels

    desc, _ = task4
    kin = Kinematics(desc, 0.05)
    rng = np.random.default_rng(11)
    Q = rng.uniform(kin.lower, kin.upper, (50, 9))
    step_floats, step_ints, rows = kin.packed_steps()
    T = collision_kernels.frames(Q, step_floats, step_ints)
    F = kin.frames(Q)
    assert len(rows) > 10
    for name, row in rows.items():
        if name != "world":
            np.testing.assert_allclose(T[:, row], F[name][:, :3, :], atol=1e-12, err_msg=name)
    kin.set_gripper_opening(0.01)  # the fingers' frames follow: new packed steps
    step_floats2, step_ints2, _ = kin.packed_steps()
    assert step_floats2 is not step_floats
    T2 = collision_kernels.frames(Q, step_floats2, step_ints2)
    F2 = kin.frames(Q)
    for name in ("gripper_finger_left", "gripper_finger_right"):
        assert not np.allclose(F2[name], F[name])
        np.testing.assert_allclose(T2[:, rows[name]], F2[name][:, :3, :], atol=1e-12)


def test_compiled_checks_equal_a_numpy_reference(task4):
    """The kernels' gaps and verdicts against the numpy oracle, on random configurations
    with the task's obstacles mapped, an allowed-touch box and a held object."""
    from euroc_description.description import Shape

    kin, c = _mapped(task4)
    rng = np.random.default_rng(3)
    Q = rng.uniform(kin.lower, kin.upper, (300, 9))
    for stage in ("map", "touch", "held"):
        if stage == "touch":
            tcp = kin.tcp_one(READY)[:3, 3]
            c.set_allowed_touch(tcp - 0.08, tcp + 0.08)
            Q[:100] = READY + rng.normal(0.0, 0.05, (100, 9))
        if stage == "held":
            bar = Shape(type="box", pose=(0.0,) * 6, density=1000.0, size=(0.02, 0.3, 0.02))
            c.set_held_object([bar], np.eye(4))
        got = np.column_stack(list(c.clearances(Q).values()))
        ref = _reference_gaps(c, Q)
        assert list(c.clearances(Q)) == ["map", "table", "mast", "self", "held"]
        for k in (0, 1, 3):
            np.testing.assert_allclose(got[:, k], ref[:, k], atol=1e-6, err_msg=f"{stage} {k}")
        # the mast: exact within reach, a lower bound (the bounding box) farther away
        near = ref[:, 2] < 0.15
        np.testing.assert_allclose(got[near, 2], ref[near, 2], atol=1e-6)
        assert np.all(got[:, 2] <= ref[:, 2] + 1e-9)
        ok = c.check(Q)
        margins = [c.margin, c.margin, c.margin, c.self_margin, HELD_RIGID_MIN_GAP]
        want = np.all(got >= margins, axis=1)
        assert np.array_equal(ok, want), stage
        assert 0 < ok.sum() < len(Q)
        bad = np.flatnonzero(~ok)
        assert c.first_invalid(Q) == bad[0]
        assert c.first_invalid(Q, order=bad[::-1]) == bad[-1]
        assert c.first_invalid(Q[ok]) == -1
        assert [c.is_valid(q) for q in Q[:50]] == list(ok[:50])
        _check_motions(c, Q[ok][-40:], rng)


def _check_motions(c: CollisionChecker, V, rng) -> None:
    """Conservative advancement (collision_kernels.motion_checked) on motions between the valid
    configurations V: a motion it rejects has an invalid configuration where it says; one
    whose every configuration (at 2 mm) is valid it accepts; and a configuration moved
    by less than its advance is valid."""
    from euroc_motion import collision_kernels
    from euroc_motion.planning import densify

    packed, margins, lever = c._pack(), c._margins(), c.lever_arms()
    verdicts = set()
    for qa, qb in zip(V[:20], V[20:], strict=True):
        for skip in (False, True):
            n, t = collision_kernels.motion_checked(
                qa, qb, lever, 0.02, skip, packed.args(), margins
            )
            assert n >= 1
            if t >= 0:
                assert not c.is_valid(qa + (qb - qa) * t)
            if np.all(c.check(densify(np.array([qa, qb]), lever, 0.002))):
                assert t < 0
            assert c.check_motion(qa, qb, 0.02, include_start=not skip) == (t < 0)
            verdicts.add(t < 0)
    assert verdicts == {True, False}
    moved = 0
    for q in V:
        for _ in range(20):
            dq = rng.normal(size=9) * 0.1
            ok, adv = collision_kernels.clearance(q, dq, packed.args(), margins)
            assert ok and adv >= 0.0
            for u in (1.0, rng.uniform(0.0, 1.0)):
                assert c.is_valid(q + dq * adv * u), (q, dq, adv)
            moved += np.sum(np.abs(dq * adv) * lever) > 0.02  # farther than 2 cm
    assert moved > 100  # most advances were not trivially small


def test_warm_up_compiles_every_type_the_checker_passes(task4):
    """After collision_kernels.warm_up no checker call compiles again (a compile takes seconds):
    with a map, an allowed box, a held object, and read-only or strided inputs."""
    from euroc_description.description import Shape
    from euroc_motion import collision_kernels

    kernels = ("batch_valid", "one_valid", "first_invalid", "motion_checked", "batch_gaps")
    kernels += ("sphere_gaps", "centres")
    collision_kernels.warm_up()
    before = {k: len(getattr(collision_kernels, k).signatures) for k in kernels}
    kin, c = _mapped(task4)
    tcp = kin.tcp_one(READY)[:3, 3]
    c.set_allowed_touch(tcp - 0.05, tcp + 0.05)
    bar = Shape(type="box", pose=(0.0,) * 6, density=1000.0, size=(0.02, 0.3, 0.02))
    c.set_held_object([bar], np.eye(4))
    Q = np.frombuffer(np.tile(READY, 4).tobytes()).reshape(4, 9)  # read-only
    assert not Q.flags.writeable
    strided = np.tile(READY, (4, 2))[:, ::2]
    for X in (Q, strided):
        c.check(X)
        c.clearances(X)
        c.first_invalid(X)
        c.is_valid(X[0])
        c.check_motion(X[0], X[1] + 0.1, 0.02)
        c.explain(X[0])
        c._world_centres(X, coarse=True)
    assert {k: len(getattr(collision_kernels, k).signatures) for k in kernels} == before


def _held_box(size, xyz):
    """A box-shaped held object of full edges ``size``, its centre at xyz in the TCP frame."""
    from euroc_description.description import Shape

    T = np.eye(4)
    T[:3, 3] = xyz
    return [Shape(type="box", pose=(0.0,) * 6, density=1000.0, size=tuple(size))], T


def test_held_object_against_the_bodies_fixed_to_the_tcp_is_taken_at_attach(task4):
    """The palm, the TCP camera and the flange do not move against a held object: its gap
    to them is taken once, exactly, and a grip within HELD_RIGID_MIN_GAP of one of them
    is refused (every configuration invalid, explained) until the object is released."""
    desc, _ = task4
    c = CollisionChecker(Kinematics(desc, 0.07))
    assert sorted({f for f, _ in c._tcp_rigid}) == ["gripper_base", "lwr_link_7", "tcp_rgb_cam"]
    Q = np.array([READY, UP, READY + [0, 0, 0, 0, 0, 0, 0, 0, 2.5]])
    assert c.check(Q).all()
    # a 5 cm cube as the grasps hold it: its near face 5 mm before the palm (the TCP is
    # 33 mm before it)
    palm = robot.GRIPPER_TCP_DEFAULT - robot.GRIPPER_BODY_SIZE[2]
    assert c.set_held_object(*_held_box((0.05,) * 3, (0, 0, 0.025 + 0.005 - palm))) == ""
    assert abs(c.held_rigid[0] - 0.005) < 1e-6 and c.held_rigid[1] == "gripper_base"
    assert c.check(Q).all()
    assert np.allclose(c.clearances(Q)["held"], c.held_rigid[0])
    # overlapping the palm, the TCP camera (beside the body, 7-10 cm behind the TCP), the
    # flange (behind the body, 4.5 cm in radius): refused, the body named
    for xyz, frame in (
        ((0, 0, 0.005 - palm), "gripper_base"),
        ((-0.055, 0.02, -0.083), "tcp_rgb_cam"),
        ((0.04, 0.0, -0.11), "lwr_link_7"),
    ):
        why = c.set_held_object(*_held_box((0.02,) * 3, xyz))
        assert f"from {frame}" in why, (frame, why)
        assert c.held_rigid[1] == frame and c.held_rigid[0] < HELD_RIGID_MIN_GAP
        assert not c.check(Q).any()
        assert not c.is_valid(READY) and c.first_invalid(Q) == 0
        assert not c.check_motion(READY, READY + 0.01)
        assert why in c.explain(READY)
    c.set_held_object(None)
    assert c.held_rigid_refusal() == "" and c.check(Q).all()


def test_held_object_swung_into_the_arm_or_the_mast_is_invalid(task4):
    """A held bar (50 cm across the fingers) that the configuration brings into the mast,
    and a bar held beside the gripper reaching back along the bent wrist: invalid, though
    the robot alone is valid there and the bar across the fingers is valid at READY."""
    desc, _ = task4
    c = CollisionChecker(Kinematics(desc, 0.07))
    into_mast = np.array([0.55, 0.29, -0.06, 1.63, -0.39, -1.06, 1.67, 0.29, -2.17])
    assert c.is_valid(READY) and c.is_valid(into_mast)
    c.set_held_object(*_held_box((0.02, 0.5, 0.02), (0, 0, 0)))
    assert c.is_valid(READY)
    assert not c.is_valid(into_mast)
    assert "mast clearance" in c.explain(into_mast) and "(held_object)" in c.explain(into_mast)
    assert c.set_held_object(*_held_box((0.02, 0.02, 0.2), (0.1, 0, -0.2))) == ""
    assert not c.is_valid(READY)
    assert "self-collision held_object/lwr_link_5" in c.explain(READY)


def test_held_object_is_paired_with_every_moving_link_but_the_fingers(task4):
    """The sphere pairs of a held object: every link but the fingers and the bodies fixed
    to the TCP, the wrist (lwr_link_6) among them; an object reaching back beside the
    wrist overlaps it there."""
    desc, _ = task4
    c = CollisionChecker(Kinematics(desc, 0.07))
    c.set_held_object(*_held_box((0.01,) * 3, (0, 0, 0)))
    paired = {b for a, b in c._held_pairs()}
    assert "lwr_link_6" in paired and {f"lwr_link_{k}" for k in range(1, 6)} <= paired
    assert "lwr_base" in paired
    assert not paired & {"gripper_finger_left", "gripper_finger_right", "gripper_base"}
    assert not paired & {"lwr_link_7", "tcp_rgb_cam"}
    # beside lwr_link_6's cylinder (4.5 cm in radius, from J6 5 cm towards the flange,
    # J6 17.3 cm behind the TCP), clear of the flange by 2 mm
    why = c.set_held_object(*_held_box((0.01,) * 3, (0.045, 0.0, -0.173 + 0.043)))
    assert why == "" and c.held_rigid[1] == "lwr_link_7"
    assert not c.is_valid(READY)
    _, pair_gaps = c._sphere_gaps(READY)
    wrist = c._groups.index("lwr_link_6")
    held = c._groups.index("held_object")
    on = (c.self_owner[c._pa] == held) & (c.self_owner[c._pb] == wrist)
    assert on.any() and pair_gaps[on].min() < c.self_margin


def test_the_tool_folded_onto_the_forearm_is_invalid(task1):
    """Joint 6 folds the gripper onto lwr_link_5 (the host's contact begins near
    |q6| = 1.75 on the camera's side, 2.0 on the gripper's): the checker finds it from
    the spheres of the two links that do not overlap at every configuration, and leaves
    out only the wrist housing's pair of robot.SELF_CONTACT_EXEMPT."""
    c = CollisionChecker(Kinematics(task1, 0.07))
    pairs = {tuple(sorted(p)) for p in c._pair_links}
    assert ("gripper_base", "lwr_link_5") in pairs and ("lwr_link_5", "tcp_rgb_cam") in pairs
    assert ("lwr_link_5", "lwr_link_7") not in pairs
    arm = [0.0, 0.6, 0.0, -1.2, 0.0]
    for q6 in (0.0, 1.0, 1.5, -1.0):
        assert c.is_valid(np.array([0.0, 0.0, *arm, q6, 0.0])), q6
    for q6, near in ((2.0, "lwr_link_5/gripper_base"), (-2.0, "lwr_link_5/tcp_rgb_cam")):
        q = np.array([0.0, 0.0, *arm, q6, 0.0])
        assert not c.is_valid(q) and near in c.explain(q), (q6, c.explain(q))
