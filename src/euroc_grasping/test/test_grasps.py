"""Property tests of the grasping core over random sizes and poses (hypothesis)."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from euroc_description import robot
from euroc_description.poses import invert_transform, make_transform, pose_to_matrix, rpy_to_matrix
from euroc_grasping.grasps import (
    COLLISION,
    OUT_OF_STROKE,
    GraspConfig,
    GraspPlanner,
    Obstacles,
    translation,
)
from euroc_grasping.places import PlacePlanner, resting_height
from euroc_grasping.solid import GripperModel, ObjectSolid, Primitive, cube_rotations

SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
G = GripperModel()
STROKE = robot.GRIPPER_MAX_OPENING - GraspConfig().stroke_margin


def box_solid(size, density=1000.0):
    size = tuple(float(s) for s in size)
    return ObjectSolid(
        "box", [Primitive("box", np.eye(4), size)], density * np.prod(size), np.zeros(3)
    )


def cylinder_solid(r, length, density=1000.0):
    m = density * math.pi * r * r * length
    return ObjectSolid("cyl", [Primitive("cylinder", np.eye(4), (r, length))], m, np.zeros(3))


def handle_solid():
    bar = Primitive("cylinder", pose_to_matrix([0, 0, 0, 0, math.pi / 2, 0]), (0.01, 0.25))
    cubes = [
        Primitive("box", pose_to_matrix([x, 0, 0, 0, 0, 0]), (0.05, 0.05, 0.05))
        for x in (-0.15, 0.15)
    ]
    return ObjectSolid("handle", [bar, *cubes], 0.49, np.zeros(3))


def cube_group():
    """The 24 rotations of a cube (3x3), the identity first."""
    return [np.eye(3), *cube_rotations()]


def test_cube_rotations_are_the_cube_group_without_the_identity():
    rots = cube_rotations()
    assert len(rots) == 23
    for R in rots:
        assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
        assert not np.allclose(R, np.eye(3))
    assert len({tuple(R.ravel()) for R in rots}) == 23


def test_cube_symmetries_are_the_turns_that_keep_the_solid():
    assert len(box_solid((0.05, 0.05, 0.05)).cube_symmetries()) == 23
    # an upright cylinder: quarter turns about its axis, half turns about four axes across
    cyl = cylinder_solid(0.025, 0.1).cube_symmetries()
    assert len(cyl) == 7
    assert all(
        np.allclose(R @ [0, 0, 1], [0, 0, 1]) or np.allclose(R @ [0, 0, 1], [0, 0, -1]) for R in cyl
    )
    # a flat box 4 x 6 x 2 cm: the three half turns about its axes
    assert len(box_solid((0.04, 0.06, 0.02)).cube_symmetries()) == 3
    # the handle (bar along x, a cube at each end): as the cylinder, about x
    assert len(handle_solid().cube_symmetries()) == 7


def rotation(draw):
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 0.1:
        q = np.array([0.0, 0.0, 0.0, 1.0])
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def object_pose(draw, solid, on_table=None):
    """Either resting on the table with a random yaw, or anywhere above it, turned."""
    if on_table is None:
        on_table = draw(st.booleans())
    x, y = draw(st.floats(-0.6, 0.6)), draw(st.floats(-0.6, 0.6))
    if on_table:
        R = rpy_to_matrix(0, 0, draw(st.floats(-math.pi, math.pi)))
        z = resting_height(solid, R)
    else:
        R = rotation(draw)
        z = resting_height(solid, R) + draw(st.floats(0.0, 0.2))
    return make_transform(R, (x, y, z))


def finger_volume_points(grasp, n=6):
    """Sample points inside both fingers and the body, closed on the object, in world."""
    pts = []
    for b in G.boxes(grasp.width):
        lin = [np.linspace(-h, h, n) * 0.999 for h in b.half]
        g = np.stack([a.ravel() for a in np.meshgrid(*lin, indexing="ij")], 1)
        pts.append(g @ b.T[:3, :3].T + b.T[:3, 3])
    P = np.vstack(pts)
    T = grasp.T_grasp
    return P @ T[:3, :3].T + T[:3, 3]


def assert_no_finger_inside(solid, T_wo, grasps):
    Ti = invert_transform(T_wo)
    for gr in grasps:
        P = finger_volume_points(gr)
        P_obj = P @ Ti[:3, :3].T + Ti[:3, 3]
        assert not np.any(solid.contains(P_obj, tol=2e-4)), gr.label


ROT_TOL = math.radians(0.5)


def _covered(X, Y, pos_tol, rot_tol):
    for T in X:
        ok = False
        for U in Y:
            if np.linalg.norm(T[:3, 3] - U[:3, 3]) < pos_tol:
                c = (np.trace(T[:3, :3].T @ U[:3, :3]) - 1) / 2
                if math.acos(max(-1, min(1, c))) < rot_tol:
                    ok = True
                    break
        if not ok:
            return False
    return True


def pose_set_equal(A, B, pos_tol=5e-4, rot_tol=ROT_TOL):
    """Every pose of A has a match in B and vice versa."""
    return _covered(A, B, pos_tol, rot_tol) and _covered(B, A, pos_tol, rot_tol)


def same_grasps(a, b, margin=5e-4):
    """Every grasp of one set that is not on the edge of the table check (clearance within
    ``margin`` of its threshold, where sampling may tip the decision) is in the other."""
    edge = GraspConfig().table_clearance + margin
    sure_a = [g.T_grasp for g in a if g.clearance > edge]
    sure_b = [g.T_grasp for g in b if g.clearance > edge]
    all_a, all_b = [g.T_grasp for g in a], [g.T_grasp for g in b]
    return (
        bool(a)
        and _covered(sure_a, all_b, 5e-4, ROT_TOL)
        and _covered(sure_b, all_a, 5e-4, ROT_TOL)
    )


def all_grasps(solid, T, symmetries=(), obstacles=None):
    planner = GraspPlanner(GraspConfig(max_grasps=0))
    return planner.plan(solid, T, symmetries, obstacles)


sizes = st.tuples(*[st.floats(0.02, 0.09)] * 3)


@SETTINGS
@given(data=st.data(), size=sizes)
def test_box_grasps_on_opposite_faces_within_stroke(data, size):
    solid = box_solid(size)
    T = data.draw(object_pose(solid))
    grasps, dropped = all_grasps(solid, T)
    h = np.asarray(size) / 2
    for gr in grasps:
        assert 0 < gr.width <= STROKE + 1e-9
        assert gr.close_width < gr.width <= gr.open_width <= robot.GRIPPER_MAX_OPENING + 1e-12
        # The closing line is a box axis and both inner finger faces lie on that axis' faces.
        R_bt = T[:3, :3].T @ gr.T_grasp[:3, :3]
        y_box = R_bt[:, 1]
        a = int(np.argmax(np.abs(y_box)))
        assert abs(abs(y_box[a]) - 1) < 1e-9
        assert abs(gr.width - size[a]) < 1e-6
        c = (invert_transform(T) @ gr.T_grasp)[:3, 3]
        for side in (1, -1):
            face = c + side * (gr.width / 2) * y_box
            assert abs(abs(face[a]) - h[a]) < 1e-6
        assert gr.T_grasp[2, 3] > 0
    assert_no_finger_inside(solid, T, grasps)
    # Everything dropped has a reason; too wide faces only as out of stroke.
    assert all(d.reason for d in dropped)
    if min(size) > STROKE:
        assert not grasps
        assert any(d.reason == OUT_OF_STROKE for d in dropped)


@SETTINGS
@given(data=st.data(), size=sizes)
def test_twins_are_both_present(data, size):
    solid = box_solid(size)
    T = data.draw(object_pose(solid))
    grasps, _ = all_grasps(solid, T)
    poses = [g.T_grasp for g in grasps]
    twins = [g.T_grasp @ make_transform(rpy_to_matrix(0, 0, math.pi)) for g in grasps]
    assert pose_set_equal(poses, twins)


@SETTINGS
@given(data=st.data(), r=st.floats(0.01, 0.034), length=st.floats(0.03, 0.2))
def test_cylinder_grasps_across_the_diameter_or_along_the_axis(data, r, length):
    solid = cylinder_solid(r, length)
    T = data.draw(object_pose(solid))
    grasps, _ = all_grasps(solid, T)
    axis = T[:3, 2]
    for gr in grasps:
        y = gr.T_grasp[:3, 1]
        if abs(np.dot(y, axis)) > 1 - 1e-9:
            assert abs(gr.width - length) < 1e-6
        else:
            assert abs(np.dot(y, axis)) < 1e-9
            assert abs(gr.width - 2 * r) < 2e-4
        assert gr.width <= STROKE
    assert_no_finger_inside(solid, T, grasps)
    if 2 * r <= STROKE:
        assert grasps  # a cylinder that fits the stroke can always be grasped somewhere


@settings(max_examples=8, deadline=None)
@given(data=st.data(), edge=st.floats(0.03, 0.06), k=st.integers(0, 23))
def test_equivalent_cube_poses_give_the_same_grasps(data, edge, k):
    solid = box_solid((edge, edge, edge))
    group = cube_group()
    T = data.draw(object_pose(solid))
    Te = T.copy()
    Te[:3, :3] = T[:3, :3] @ group[k]
    a, _ = all_grasps(solid, T, group[1:] if k == 0 else group)
    b, _ = all_grasps(solid, Te, group)
    assert same_grasps(a, b)


@settings(max_examples=8, deadline=None)
@given(data=st.data(), spin=st.floats(-math.pi, math.pi), flip=st.booleans())
def test_equivalent_cylinder_poses_give_the_same_grasps(data, spin, flip):
    solid = cylinder_solid(0.025, 0.1)
    T = data.draw(object_pose(solid))
    flip_x = rpy_to_matrix(math.pi, 0, 0)
    Te = T.copy()
    Te[:3, :3] = T[:3, :3] @ (flip_x if flip else np.eye(3)) @ rpy_to_matrix(0, 0, spin)
    a, _ = all_grasps(solid, T, [flip_x])
    b, _ = all_grasps(solid, Te, [flip_x])
    assert same_grasps(a, b)


@settings(max_examples=6, deadline=None)
@given(data=st.data(), k=st.integers(0, 3))
def test_handle_prefers_the_bar_and_symmetric_poses_agree(data, k):
    solid = handle_solid()
    group = [rpy_to_matrix(*r) for r in ((math.pi, 0, 0), (0, math.pi, 0), (0, 0, math.pi))]
    T = data.draw(object_pose(solid, on_table=True))
    Te = T.copy()
    if k:
        Te[:3, :3] = T[:3, :3] @ group[k - 1]
    a, _ = all_grasps(solid, T, group)
    b, _ = all_grasps(solid, Te, group)
    assert same_grasps(a, b)
    assert a[0].com_distance < 0.01 and a[0].family == "top"
    assert abs(a[0].width - 0.02) < 2e-4
    assert_no_finger_inside(solid, T, a)


def test_side_grasps_keep_the_fingers_off_a_handles_end_blocks():
    # a finger at the bar's very end lands on the end block when the pose is a few mm off:
    # the gripper then stalls on the block and lifts the handle at one end only
    from euroc_grasping.grasps import propose

    cfg = GraspConfig()
    reach = 0.125 - cfg.end_clearance  # the bar's half length less the clearance
    box_bar = ObjectSolid(
        "box handle",
        [
            Primitive("box", np.eye(4), (0.25, 0.02, 0.02)),
            *[
                Primitive("box", pose_to_matrix([x, 0, 0, 0, 0, 0]), (0.05,) * 3)
                for x in (-0.15, 0.15)
            ],
        ],
        0.49,
        np.zeros(3),
    )
    # the bar's side grasps: the cylinder's from the side, the box's not approaching along x
    for solid, side_of in (
        (handle_solid(), lambda label: "from the side" in label),
        (box_bar, lambda label: "approach +x" not in label and "approach -x" not in label),
    ):
        side = [
            q.T[0, 3]
            for q in propose(solid, np.eye(4), cfg, G, [])
            if q.primitive == 0 and side_of(q.label)
        ]
        assert len({round(x, 4) for x in side}) == 3, solid.name  # the COM and both ends
        assert all(abs(x) + G.finger_width / 2 <= reach + 1e-9 for x in side), solid.name
    # a cylinder on its own keeps its extremes at its ends
    ends = {
        round(q.T[2, 3], 4)
        for q in propose(cylinder_solid(0.02, 0.1), np.eye(4), cfg, G, [])
        if "from the side" in q.label
    }
    assert ends == {0.0, round(0.05 - G.finger_width / 2, 4), round(G.finger_width / 2 - 0.05, 4)}


def test_compound_too_wide_between_the_fingers_is_out_of_stroke():
    # Two cubes side by side: closing across both is 0.1 wide.
    cubes = [
        Primitive("box", pose_to_matrix([x, 0, 0, 0, 0, 0]), (0.05, 0.05, 0.05)) for x in (0, 0.05)
    ]
    solid = ObjectSolid("pair", cubes, 0.5, np.array([0.025, 0, 0]))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    grasps, dropped = all_grasps(solid, T)
    assert grasps
    for gr in grasps:
        y = gr.T_grasp[:3, 1]
        assert abs(y[0]) < 1e-9  # never closing along the pair
    assert any(d.reason == OUT_OF_STROKE and "close x" in d.label for d in dropped)


def test_occupied_voxels_in_the_way_drop_grasps_as_collision():
    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    free, _ = all_grasps(solid, T)
    assert any(g.family == "top" for g in free)
    # A slab of occupied cells just above the cube (e.g. an overhanging obstacle).
    res = 0.01
    grid = np.zeros((40, 40, 30), np.uint8)
    origin = np.array([0.2, -0.2, 0.0])
    grid[:, :, 10:12] = 1  # z 0.10 .. 0.12
    planner = GraspPlanner(GraspConfig(max_grasps=0))
    obs = planner.obstacles(solid, T, grid, origin, res)
    blocked, dropped = planner.plan(solid, T, obstacles=obs)
    assert not any(g.family == "top" for g in blocked)
    assert any(d.reason == COLLISION and "map" in d.detail for d in dropped)
    # The object's own cells are not obstacles.
    grid2 = np.zeros_like(grid)
    grid2[17:23, 17:23, 0:5] = 1  # the cube itself
    assert len(planner.obstacles(solid, T, grid2, origin, res).centres) == 0


def test_grasps_come_with_pre_grasp_and_retreat():
    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    cfg = GraspConfig()
    grasps, _ = all_grasps(solid, T)
    for gr in grasps:
        back = invert_transform(gr.T_grasp) @ gr.T_pre
        assert np.allclose(back[:3, 3], [0, 0, -cfg.pregrasp_distance])
        assert np.allclose(gr.T_retreat[:3, 3] - gr.T_grasp[:3, 3], [0, 0, cfg.retreat_height])
        assert np.allclose(gr.T_grasp @ gr.T_obj_in_tcp, T)


def test_ranking_prefers_top_near_the_centre_of_mass():
    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(rpy_to_matrix(0, 0, 0.3), (0.45, 0.3, 0.025))
    grasps, _ = all_grasps(solid, T)
    assert grasps[0].family == "top"
    scores = [g.score for g in grasps]
    assert scores == sorted(scores)


@SETTINGS
@given(data=st.data(), size=sizes, zx=st.floats(-0.8, 0.8), zy=st.floats(-0.8, 0.8))
def test_place_poses_put_the_object_in_its_zone(data, size, zx, zy):
    solid = box_solid(size)
    T = data.draw(object_pose(solid, on_table=True))
    grasps, _ = all_grasps(solid, T)
    places = PlacePlanner()
    for gr in grasps[:6]:
        for p in places.zone(solid, gr.T_obj_in_tcp, T, "zone", (zx, zy, 0.0), gr.width):
            assert np.hypot(p.T_object[0, 3] - zx, p.T_object[1, 3] - zy) < 1e-9
            low = float(solid.world_points(p.T_object)[:, 2].min())
            assert 0.0 <= low < 0.02
            assert np.allclose(p.T_place @ gr.T_obj_in_tcp, p.T_object)
            # upright as held, only turned about z
            assert abs(p.T_object[2, 2] - T[2, 2]) < 1e-9
            assert p.T_pre[2, 3] > p.T_place[2, 3]


def test_puzzle_place_is_the_fixture_target():
    solid = box_solid((0.049, 0.049, 0.049))
    T = make_transform(rpy_to_matrix(0, 0, 0.5), (-0.35, -0.3, 0.0245))
    grasps, _ = all_grasps(solid, T)
    fixture, rel = [0.25, -0.55, 0.0, 0.0, 0.0, 0.3], [0.075, 0.075, 0.0245, 0, 0, 0]
    target = pose_to_matrix(fixture) @ pose_to_matrix(rel)
    places = PlacePlanner().puzzle(
        solid, grasps[0].T_obj_in_tcp, "p1", fixture, rel, grasps[0].width
    )
    assert places
    p = places[0]
    assert np.allclose(p.T_object[:3, :3], target[:3, :3])
    assert np.allclose(p.T_object[:3, 3], target[:3, 3] + [0, 0, p.release_height])
    assert np.allclose(p.T_place @ grasps[0].T_obj_in_tcp, p.T_object)


def test_obstacles_empty_without_a_map():
    solid = box_solid((0.05, 0.05, 0.05))
    assert len(GraspPlanner().obstacles(solid, np.eye(4)).centres) == 0
    assert isinstance(Obstacles.empty(), Obstacles)


def test_translation_helper():
    assert np.allclose(translation(1, 2, 3)[:3, 3], [1, 2, 3])


def test_reachability_is_one_batch_and_places_one_more():
    """plan() asks the reachability of all checked candidates in one call (through
    BatchReach), and the place poses of the grasps it may return in one more; the answers
    decide which grasps are returned, and their solutions are kept."""
    from euroc_grasping.reach import BatchReach

    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    calls = []

    def check(poses):
        calls.append(len(poses))
        # "reachable" when the TCP points down-ish: side grasps fail
        return [(bool(P[2, 2] < -0.5), np.full(9, float(k))) for k, P in enumerate(poses)]

    reach = BatchReach(check)
    places = PlacePlanner()
    cfg = GraspConfig(max_grasps=4)
    planner = GraspPlanner(cfg, G)

    target = places.zone_target(solid, T, "z", (-0.4, 0.3, 0.0))
    grasps, dropped = planner.plan(solid, T, (), None, reach, target)
    assert len(calls) == 2
    assert 0 < len(grasps) <= 4
    for gr in grasps:
        assert gr.reachable and gr.family == "top"
        assert gr.q_grasp is not None and gr.q_pre is not None
        assert gr.places
    assert any(x.reason == "unreachable" for x in dropped)
    # the same poses again: answered from the cache
    assert reach([grasps[0].T_grasp]) == [True] and len(calls) == 2


def test_thin_tilted_cylinder_resting_has_raised_top_grasps():
    # r 15.6 mm, 125 mm long, its axis 2.5 degrees off the table: every top grasp must be
    # raised to the table clearance, and the raised pose lands on it up to rounding (all
    # were dropped as "gripper 0.0150 m from the table")
    solid = cylinder_solid(0.0156, 0.125)
    R = rpy_to_matrix(-1.803096, 1.378207, 2.816312)
    T = make_transform(R, (0.3, 0.2, resting_height(solid, R)))
    grasps, _ = all_grasps(solid, T)
    assert grasps
    assert_no_finger_inside(solid, T, grasps)


def test_tilted_twin_on_a_box_edge_keeps_the_body_out():
    # the tilted (180° twin) grasps across the 20.5 mm of this box had the gripper body's
    # corner 0.5 mm into the box's edge, between the object's sample points
    size = (0.053, 0.0392, 0.0205)
    solid = box_solid(size)
    R = np.array([[-0.4011, 0.916, 0.0081], [-0.3582, -0.165, 0.919], [0.8431, 0.3657, 0.3942]])
    U, _, Vt = np.linalg.svd(R)
    T = make_transform(U @ Vt, (0.3, 0.2, 0.0766))
    grasps, _ = all_grasps(solid, T)
    assert grasps
    assert_no_finger_inside(solid, T, grasps)
    for gr in grasps:
        assert np.isfinite(gr.score) and np.isfinite(gr.contact_centre).all()


def held_handle_over_its_zone():
    """A 35 cm handle, its first grasp, a zone 0.6 m away and the first yaw's place
    there: (solid, object pose, grasp, zone, planner, first place)."""
    solid = handle_solid()
    T = make_transform(np.eye(3), (-0.1, 0.55, 0.025))
    grasps, _ = all_grasps(solid, T)
    gr = grasps[0]
    zone = (-0.55, 0.1, 0.0)
    places = PlacePlanner()
    first = places.zone_candidates(solid, gr.T_obj_in_tcp, T, "zone", zone, gr.width)[0]
    return solid, T, gr, zone, places, first


def test_place_poses_whose_held_object_keeps_clear_of_the_map_come_first():
    """A 35 cm handle over its zone with a post of map cells beside it, at the height of
    the pre-place: the yaws that keep the handle off the post come first (the planner
    found every IK solution of the pre-place in collision for the handle of task1_v1)."""
    from euroc_grasping.grasps import Obstacles

    solid, T, gr, zone, places, place = held_handle_over_its_zone()
    free = places.zone_candidates(solid, gr.T_obj_in_tcp, T, "zone", zone, gr.width)
    first = place.T_object
    # a post where the first yaw's far cube hangs at the pre-place, 10 cm up
    end = first[:3, :3] @ np.array([0.15, 0.0, 0.0]) + first[:3, 3]
    xs, ys, zs = np.meshgrid(
        np.arange(-0.02, 0.03, 0.01), np.arange(-0.02, 0.03, 0.01), np.arange(0.08, 0.2, 0.01)
    )
    post = np.stack([xs.ravel() + end[0], ys.ravel() + end[1], zs.ravel()], axis=1)
    obstacles = Obstacles(post, 0.01)
    ordered = places.zone_candidates(
        solid, gr.T_obj_in_tcp, T, "zone", zone, gr.width, obstacles=obstacles
    )
    assert len(ordered) == len(free)
    lift = make_transform(np.eye(3), (0.0, 0.0, places.cfg.pre_place_height))
    gaps = [obstacles.gap(solid.world_points(lift @ p.T_object)) for p in ordered]
    assert gaps[0] >= places.cfg.object_clearance
    assert min(gaps) < places.cfg.object_clearance  # the first yaw of before: now later
    assert not np.allclose(ordered[0].T_object, first)


def test_unknown_cells_around_the_zone_order_the_places_of_a_held_object():
    """The same post as unknown cells of a voxel grid: the map's obstacles (occupied only,
    as configured) do not see it; the cells around the zone taken with the unknown ones
    (what the motion planner counts as taken) put the yaws clear of it first. The box
    crop keeps every cell of the box at its place."""
    solid, T, gr, zone, places, first = held_handle_over_its_zone()
    planner = GraspPlanner(GraspConfig(), GripperModel())
    end = first.T_object[:3, :3] @ np.array([0.15, 0.0, 0.0]) + first.T_object[:3, 3]
    origin, res = np.array([-1.1, -1.1, -0.05]), 0.01
    grid = np.zeros((220, 220, 60), dtype=np.uint8)
    i, j = ((end[:2] - origin[:2]) / res).astype(int)
    grid[i - 2 : i + 3, j - 2 : j + 3, 13:25] = 2  # z 0.08-0.2, unknown
    box = places.held_space(solid, zone)
    assert planner.obstacles(solid, T, grid, origin, res, within=box).gap([end]) == math.inf
    held = planner.obstacles(solid, T, grid, origin, res, unknown=True, within=box)
    whole = planner.obstacles(solid, T, grid, origin, res, unknown=True)
    assert len(held.centres) == len(whole.centres) == 5 * 5 * 12
    assert np.allclose(np.sort(held.centres, axis=0), np.sort(whole.centres, axis=0))
    ordered = places.zone_candidates(
        solid, gr.T_obj_in_tcp, T, "zone", zone, gr.width, held_obstacles=held
    )
    lift = make_transform(np.eye(3), (0.0, 0.0, places.cfg.pre_place_height))
    gaps = [held.gap(solid.world_points(lift @ p.T_object)) for p in ordered]
    assert gaps[0] >= places.cfg.object_clearance > min(gaps)


def test_grasp_and_place_poses_are_asked_as_straight_lines():
    """A checker that takes the straight-line flags gets them: of each (pre, pose, retreat)
    triple only the pre-pose is planned to; the answers are cached per flag."""
    from euroc_grasping.reach import TRIPLE_LINEAR, BatchReach

    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    asked = []

    def check(poses, linear):
        asked.extend(zip([np.asarray(P) for P in poses], linear, strict=True))
        return [(True, np.zeros(9)) for _ in poses]

    reach = BatchReach(check, takes_linear=True)
    planner = GraspPlanner(GraspConfig(max_grasps=2), G)
    target = PlacePlanner().zone_target(solid, T, "z", (-0.4, 0.3, 0.0))
    grasps, _ = planner.plan(solid, T, (), None, reach, target)
    assert grasps and all(g.places for g in grasps)
    flag = {(np.round(P, 6).tobytes(), line) for P, line in asked}
    for g in grasps:
        for triple in (
            (g.T_pre, g.T_grasp, g.T_retreat),
            *[(p.T_pre, p.T_place, p.T_retreat) for p in g.places],
        ):
            for P, line in zip(triple, TRIPLE_LINEAR, strict=True):
                assert (np.round(np.asarray(P, float), 6).tobytes(), line) in flag
    # the same pose asked both ways: two answers, one call each
    n = reach.calls
    P = grasps[0].T_grasp
    reach([P], [False])
    assert reach.calls == n + 1
    reach([P], [True])
    assert reach.calls == n + 1


def test_a_grasp_without_a_place_says_what_refused_its_first_place():
    """The checker's reason for the first place candidate's refused pose reaches the
    dropped grasp's detail (the log then says why there was no place)."""
    from euroc_grasping.reach import BatchReach

    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.4, 0.0, 0.025))
    zone = np.array([-0.4, 0.3])

    def check(poses, linear):
        out = []
        for P, line in zip(poses, linear, strict=True):
            near_zone = np.linalg.norm(np.asarray(P)[:2, 3] - zone) < 0.2
            if near_zone and line:
                out.append((False, None, "every IK solution collides (first: table clearance)"))
            else:
                out.append((True, np.zeros(9), ""))
        return out

    planner = GraspPlanner(GraspConfig(max_grasps=2), G)
    target = PlacePlanner().zone_target(solid, T, "z", (*zone, 0.0))
    grasps, dropped = planner.plan(solid, T, (), None, BatchReach(check, takes_linear=True), target)
    assert not grasps
    no_place = [x for x in dropped if x.reason == "no_place"]
    assert no_place
    assert "the first's place: every IK solution collides (first: table clearance)" in (
        no_place[0].detail
    )


def test_when_the_best_candidates_are_all_out_of_reach_the_next_are_asked():
    """max_reach_checks at a time: a first batch with no reachable grasp is followed by
    the next batch, not by 'no grasp' (side grasps of a standing cylinder out of reach,
    its top grasps never asked)."""
    from euroc_grasping.reach import BatchReach

    solid = cylinder_solid(0.03, 0.12)
    T = make_transform(np.eye(3), (0.4, 0.0, 0.06))
    asked = []

    def check(poses):
        asked.append(len(poses))
        return [(bool(P[2, 2] < -0.9), np.zeros(9)) for P in poses]  # only from above

    cfg = GraspConfig(max_grasps=2, max_reach_checks=4)
    planner = GraspPlanner(cfg, G)
    grasps, dropped = planner.plan(solid, T, (), None, BatchReach(check), None)
    assert grasps and all(g.family == "top" for g in grasps)
    assert len(asked) >= 2 and all(n <= 3 * 4 for n in asked)
    unreachable = [x for x in dropped if x.reason == "unreachable"]
    assert len(unreachable) >= 4  # the first batch, from the side
    # with one batch only (as before), the same case had no grasp
    ranked = sorted(
        (g for g in planner.plan(solid, T, (), None, None, None)[0]), key=lambda g: g.score
    )
    assert any(g.family != "top" for g in ranked[:4])


def test_an_object_seen_sunk_into_the_table_is_gripped_as_resting_on_it():
    """A close look sees the object where the arm finds it, calibration error and all: a
    lying cylinder (task2_v2_3's, r 3 cm) read 21 mm into the table keeps the grasps it
    has resting on it, each 21 mm lower; the table there is where its bottom is. Deeper
    than REST_BAND it is not taken to rest on the table."""
    from euroc_grasping.grasps import REST_BAND

    solid = cylinder_solid(0.03, 0.12)
    R = rpy_to_matrix(math.pi / 2, 0.0, 0.2)
    z = resting_height(solid, R)
    on, dropped_on = all_grasps(solid, make_transform(R, (0.3, 0.2, z)))
    sunk, dropped = all_grasps(solid, make_transform(R, (0.3, 0.2, z - 0.021)))

    def table_drops(ds):
        return sum(d.reason == COLLISION and "from the table" in d.detail for d in ds)

    assert on and len(sunk) == len(on)
    lowered = [translation(z=-0.021) @ g.T_grasp for g in on]
    assert pose_set_equal([g.T_grasp for g in sunk], lowered)
    assert table_drops(dropped) == table_drops(dropped_on)
    # below the band: the configured table, which the fingers would go through
    deep, dropped = all_grasps(solid, make_transform(R, (0.3, 0.2, z - REST_BAND - 0.01)))
    assert len(deep) < len(on)
    assert table_drops(dropped) > table_drops(dropped_on)


def test_cells_of_a_second_copy_of_the_object_are_its_own():
    """The map may hold the object twice (the mast's cells and a close look's, apart by
    the arm's calibration error): cells near either pose given are not obstacles; a body
    beside it stays one."""
    solid = box_solid((0.05, 0.05, 0.05))
    T = make_transform(np.eye(3), (0.3, 0.2, 0.025 - 0.021))
    T_mast = make_transform(np.eye(3), (0.3, 0.2, 0.025))
    res = 0.01
    origin = np.array([0.0, 0.0, -0.05])
    grid = np.zeros((60, 50, 20), dtype=np.int8)

    def fill(lo, hi):
        a = np.floor((np.asarray(lo) - origin) / res).astype(int)
        b = np.ceil((np.asarray(hi) - origin) / res).astype(int)
        grid[a[0] : b[0], a[1] : b[1], a[2] : b[2]] = 1

    fill((0.275, 0.175, 0.0), (0.325, 0.225, 0.05))  # the mast's copy
    fill((0.45, 0.175, 0.0), (0.5, 0.225, 0.05))  # another body
    planner = GraspPlanner()
    alone = planner.obstacles(solid, T, grid, origin, res)
    both = planner.obstacles(solid, T, grid, origin, res, also=[T_mast])
    assert np.any(alone.centres[:, 2] > 0.04)  # the copy's top: not the close estimate's
    assert not np.any(np.abs(both.centres[:, 0] - 0.3) < 0.05)
    assert np.sum(np.abs(both.centres[:, 0] - 0.475) < 0.03) == np.sum(
        np.abs(alone.centres[:, 0] - 0.475) < 0.03
    )


def test_when_the_reachable_grasps_have_no_place_the_next_batch_is_asked():
    """A batch whose reachable grasps all lack a place pose is followed by the next batch
    (task4_v1_3: a standing cylinder's top grasps in reach, none with a place in the far
    corner zone; the side grasps ranked below them, which had one, went unasked)."""
    from euroc_grasping.places import PlacePlanner
    from euroc_grasping.reach import BatchReach

    solid = cylinder_solid(0.03, 0.12)
    T = make_transform(np.eye(3), (0.4, 0.0, 0.06))

    def check(poses):
        # every pose at the object reachable; at the zone (x < 0) only from above
        return [(bool(P[0, 3] > 0.0 or P[2, 2] < -0.9), np.zeros(9)) for P in poses]

    reach = BatchReach(check)
    target = PlacePlanner().zone_target(solid, T, "z", (-0.4, 0.3, 0.0))
    cfg = GraspConfig(max_grasps=2, max_reach_checks=4)
    planner = GraspPlanner(cfg, G)
    ranked = sorted(planner.plan(solid, T, (), None, None, None)[0], key=lambda g: g.score)
    assert all(g.family == "side" for g in ranked[:4])  # the first batch: side grasps
    grasps, dropped = planner.plan(solid, T, (), None, reach, target)
    assert grasps and all(g.family == "top" and g.places for g in grasps)
    no_place = [x for x in dropped if x.reason == "no_place"]
    assert len(no_place) >= 4 and all(x.family == "side" for x in no_place)


def test_the_layers_of_a_noisy_table_are_the_table_what_stands_on_it_is_not():
    """Depth noise leaves layers of cells just above the table top all around the object
    (task2_v2_3: a layer at 1.5 cm, the fingers of every grasp in it): a layer that covers
    the ring around the object is the table's; a body beside the object, which covers a
    little of the ring, stays an obstacle, and above TABLE_LAYER_SPAN nothing is table."""
    from euroc_grasping.grasps import TABLE_LAYER_SPAN

    solid = cylinder_solid(0.03, 0.09)
    T = make_transform(rpy_to_matrix(math.pi / 2, 0.0, 0.0), (0.5, 0.5, 0.03))
    res = 0.01
    origin = np.array([0.0, 0.0, -0.05])
    grid = np.zeros((100, 100, 20), dtype=np.int8)

    def layer(z):
        return int(np.floor((z - origin[2]) / res))

    rng = np.random.default_rng(3)
    noisy = rng.uniform(size=grid.shape[:2]) < 0.6  # 60 % of the columns, at 1.5 cm
    grid[:, :, layer(0.015)][noisy] = 1
    grid[60:64, 45:55, layer(0.0) : layer(0.06)] = 1  # a block 6 cm tall beside it
    planner = GraspPlanner()
    obs = planner.obstacles(solid, T, grid, origin, res)
    z = obs.centres[:, 2]
    assert not np.any(np.isclose(z, 0.015))  # the noisy layer: the table's
    assert np.any(z > 0.04) and np.all(np.abs(obs.centres[:, 0] - 0.62) < 0.03)
    # the same cells standing higher than TABLE_LAYER_SPAN are obstacles
    high = np.zeros_like(grid)
    high[:, :, layer(TABLE_LAYER_SPAN + 0.015)][noisy] = 1
    assert len(planner.obstacles(solid, T, high, origin, res).centres) > 1000


def test_a_handle_gripped_far_off_its_centre_is_a_weak_hold_task2_v1_1():
    """task2_v1_1: the blue handle (0.49 kg) gripped 10.7 cm from its centre turned by 16°
    as it was lifted and by 36° in transport: the grasps whose weight's turn about the grip
    needs more than the fingers can press are dropped as weak_hold; nearer the centre the
    grip presses harder the farther off it is."""
    from euroc_grasping.grasps import WEAK_HOLD

    T = pose_to_matrix([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    grasps, dropped = all_grasps(handle_solid(), T)
    side = [g for g in grasps if "from the side" in g.label]
    assert side and all(g.com_distance < 0.05 for g in side)
    weak = [d for d in dropped if d.reason == WEAK_HOLD]
    assert any("offset +0.107" in d.label for d in weak), [d.label for d in weak]
    centred = min(side, key=lambda g: g.com_distance)
    assert centred.com_distance < 1e-3
    assert abs(centred.grip_force - GraspConfig().min_grip_force) < 1.0
    for g in side:
        assert g.grip_force >= centred.grip_force - 1e-9
