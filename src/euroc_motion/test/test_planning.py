"""Planning around the tall block of task4_v1_2: solved, never through an obstacle, and
the via points timed by the host's trajectory law stay within the limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from euroc_motion import planning
from euroc_motion.core import MotionCore
from euroc_motion.errors import MotionError
from euroc_motion.maps import grid_from_boxes

START = np.array([0.0, 0.0, 0.0, 0.3, 0.0, -1.2, 0.0, 1.0, 0.0])
DOWN = np.diag([1.0, -1.0, -1.0])


@pytest.fixture(scope="module")
def core(task4):
    desc, boxes = task4
    m = MotionCore(desc, seed=7)
    m.set_map(*grid_from_boxes(boxes))
    return m


def penetration(core, path, boxes):
    """Deepest penetration (m, > 0 = inside) of any robot sphere into a true box along
    the path, sampled at 1 mm of sphere motion."""
    from euroc_motion.planning import densify

    dense = densify(path, core.checker.lever_arms(), 0.001)
    worst = -np.inf
    for chunk in np.array_split(dense, max(1, len(dense) // 500)):
        P = core.checker._world_centres(chunk)
        for T, size in boxes:
            local = (P - T[:3, 3]) @ T[:3, :3]
            d = np.linalg.norm(np.maximum(np.abs(local) - size / 2, 0.0), axis=-1)
            worst = max(worst, float(np.max(core.checker.radii - d)))
    return worst


def target(xy, z=0.08):
    T = np.eye(4)
    T[:3, :3] = DOWN
    T[:3, 3] = [xy[0], xy[1], z]
    return T


def test_plans_behind_the_block(core, task4):
    _, boxes = task4
    res = core.plan_to_pose(START, target((-0.3, 0.7)), "all", "RRTConnect", budget=10.0)
    assert res.ok, res.message
    assert np.allclose(res.path[0], START)
    assert core.kin.pose_error(res.path[-1], target((-0.3, 0.7)))[0] < 1e-4
    ok, why = core.planner.verify(res.path)
    assert ok, why
    assert penetration(core, res.path, boxes) < 0.0
    # the straight line would pass through the block
    assert not core.planner.verify(
        planning.densify(np.vstack([START, res.path[-1]]), core.checker.lever_arms(), 0.01)
    )[0]


@settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    x=st.floats(-0.55, 0.05),
    y=st.floats(0.55, 0.8),
    name=st.sampled_from(["RRTConnect", "LBKPIECE1", "BKPIECE1"]),
)
def test_never_through_an_obstacle(core, task4, x, y, name):
    _, boxes = task4
    res = core.plan_to_pose(START, target((x, y)), "all", name, budget=4.0)
    if res.ok:
        assert penetration(core, res.path, boxes) < 0.0
        assert core.planner.verify(res.path)[0]
    else:
        assert res.status in (planning.NO_PLAN, "NO_IK", planning.GOAL_IN_COLLISION)


def test_statuses(core):
    bad = START.copy()
    bad[3] = 1.9  # arm flat on the table
    bad[5] = 0.0
    assert core.plan_to_joints(bad, START, "all").status == planning.START_IN_COLLISION
    assert core.plan_to_joints(START, bad, "all").status == planning.GOAL_IN_COLLISION
    far = np.eye(4)
    far[:3, 3] = [3.0, 3.0, 0.5]
    assert core.plan_to_pose(START, far, "all").status == "NO_IK"
    moved = START.copy()
    moved[0] = 0.3
    assert core.plan_to_joints(START, moved, "arm").status == planning.INVALID_REQUEST
    with pytest.raises(MotionError):
        planning.make_planner("NoSuchPlanner", None)


def test_axes_group_and_transport(core):
    q = core.transport_configuration(START)
    assert core.checker.is_valid(q)
    res = core.plan_to_joints(START, q, "arm", budget=5.0)
    assert res.ok, res.message
    goal = q.copy()
    goal[:2] = [0.6, -0.6]
    res = core.plan_to_joints(q, goal, "axes", budget=5.0)
    assert res.ok, res.message
    assert np.allclose(res.path[:, 2:], q[2:])


def test_via_transport_goes_on_in_9_dof_where_the_folded_arm_cannot_stand(task4):
    """A long move: arm folded, axes, last leg. Where every folded arm would stand inside
    an obstacle at the goal's base position (the yellow cube's zone of task4_v1_1: the
    transport failed there as GOAL_IN_COLLISION, twice), one 9-DOF plan takes it."""
    desc, _ = task4
    m = MotionCore(desc, seed=7)
    free = grid_from_boxes([], resolution=0.02)
    m.set_map(*free)
    T = target((-0.55, -0.15), z=0.1)
    legs = m.plan_via_transport(START, T, budget=10.0)
    assert [r.ok for r in legs] == [True, True, True], legs[-1].message
    assert np.allclose(legs[1].path[:, 2:], legs[0].path[-1, 2:])  # the axes leg
    goal = legs[-1].path[-1]
    # a block above the goal's base position, where the folded arm's wrist stands
    fold = m.transport_configuration(START, at_xy=goal[:2])
    there = fold.copy()
    there[:2] = goal[:2]
    P = m.checker._world_centres(there[None])[0]
    wrist = P[m.checker.owner == m.checker._groups.index("lwr_link_5")].mean(axis=0)
    block = np.eye(4)
    block[:3, 3] = wrist
    m.set_map(*grid_from_boxes([(block, np.array([0.12, 0.12, 0.12]))], resolution=0.02))
    assert not m.checker.is_valid(there)
    legs = m.plan_via_transport(START, T, budget=10.0)
    assert all(r.ok for r in legs), legs[-1].message
    assert m.kin.pose_error(legs[-1].path[-1], T)[0] < 1e-4
    assert all(m.planner.verify(r.path)[0] for r in legs)
    if len(legs) == 3:  # another IK solution, whose folded arm stands elsewhere
        assert not np.allclose(legs[1].path[-1, :2], goal[:2])
    # no folded arm can stand anywhere: one 9-DOF leg
    bad = START.copy()
    bad[3] = 1.9  # arm flat on the table
    bad[5] = 0.0
    m.transport_configuration = lambda q9, at_xy=None: bad.copy()
    legs = m.plan_via_transport(START, T, budget=10.0)
    assert len(legs) == 1 and legs[0].ok, legs[0].message
    assert m.kin.pose_error(legs[0].path[-1], T)[0] < 1e-4
    assert m.planner.verify(legs[0].path)[0]


def test_straight_line_down(core):
    T0 = core.kin.tcp_one(START)
    T1 = T0.copy()
    T1[2, 3] -= 0.15
    line = core.straight_line(START, T1, "arm")
    assert line.status == planning.SUCCEEDED, line.message
    P = core.kin.tcp(line.path)[:, :3, 3]
    off = np.linalg.norm(np.cross(P - T0[:3, 3], [0.0, 0.0, 1.0]), axis=1)
    assert np.max(off) < 1e-3
    T2 = T0.copy()
    T2[2, 3] = -0.05  # into the table
    assert core.straight_line(START, T2, "arm").status != planning.SUCCEEDED


def test_time_parameterisation_within_limits(core):
    """The via points and limits we hand to move_along_joint_path, timed by the host's
    own law (a test-only import of the simulator's core), keep every joint within the
    scene's limits × the speed scaling."""
    traj = pytest.importorskip("euroc_sim.trajectory")
    res = core.plan_to_pose(START, target((-0.3, 0.7)), "all", budget=10.0)
    assert res.ok
    for scale in (1.0, 0.5):
        v, a = core.execution_limits(scale)
        t = traj.plan_trajectory(res.path[0], res.path[1:], v, a)
        assert np.all(t.max_abs_velocity() <= v * 1.01)
        assert np.all(t.max_abs_acceleration() <= a * 1.05)
        assert t.duration > 0


def test_batch_reachability_agrees_with_known_configurations(core):
    """Poses of random collision-free configurations are reachable with a collision-free
    solution at the pose; poses far from the robot are rejected by the wrist check; bad
    entries get a reason; one batch answers them all in order."""
    rng = np.random.default_rng(11)
    print("seed 11")
    kin = core.kin
    Q = rng.uniform(kin.lower, kin.upper, size=(400, 9))
    Q = Q[core.checker.check(Q)][:12]
    assert len(Q) >= 6
    poses = [kin.tcp_one(q) for q in Q]
    far = target((0.0, 0.0), z=2.5)
    nan = np.full((4, 4), np.nan)
    answers = core.reachability([*poses, far, nan], START)
    assert len(answers) == len(poses) + 2
    found = 0
    for T, a in zip(poses, answers, strict=False):
        if a.reachable:
            found += 1
            dp, da = kin.pose_error(a.q9, T)
            assert dp < 1e-4 and da < 1e-3
            assert core.checker.is_valid(a.q9)
            assert np.all(a.q9 >= kin.lower - 1e-9) and np.all(a.q9 <= kin.upper + 1e-9)
        else:
            assert a.reason
    assert found >= len(poses) - 1
    assert not answers[-2].reachable and "reach" in answers[-2].reason
    assert not answers[-1].reachable and "finite" in answers[-1].reason
    assert core.reachability([], START) == []


def test_reach_model_never_rejects_a_reachable_pose(core):
    rng = np.random.default_rng(12)
    print("seed 12")
    kin = core.kin
    assert core.reach_model.enabled
    Q = rng.uniform(kin.lower, kin.upper, size=(500, 9))
    assert not np.any(core.reach_model.out_of_reach(kin.tcp(Q), START, True))
    Q[:, :2] = START[:2]  # the axes where the seed has them
    assert not np.any(core.reach_model.out_of_reach(kin.tcp(Q), START, False))
    # the arm on its axes at the origin does not reach 1.2 m away, but the axes do
    T1 = target((1.2 + 0.0, 0.0), z=0.3)
    assert core.reach_model.out_of_reach(T1[None], np.zeros(9), False)[0]
    assert not core.reach_model.out_of_reach(T1[None], np.zeros(9), True)[0]


def test_batch_reachability_time_budget(core):
    """With no time at all every pose is still answered (undecided = not reachable)."""
    poses = [target((0.4, 0.3)), target((0.3, -0.4))]
    answers = core.reachability(poses, START, time_per_pose=0.0)
    assert len(answers) == 2
    for a in answers:
        assert a.reachable is False and "time budget" in a.reason


def test_transport_takes_an_alternative_where_the_first_fold_is_unknown(task4):
    """The space just behind the base, hidden from the mast by the arm at home, may still
    be unknown: the fold that leans back is then refused, the upright one taken."""
    from euroc_motion.core import TRANSPORT_ARM

    desc, boxes = task4
    grid, origin, res = grid_from_boxes(boxes)
    centres = [origin[k] + (np.arange(grid.shape[k]) + 0.5) * res for k in range(3)]
    ix = np.flatnonzero((centres[0] > -0.2) & (centres[0] < -0.13))
    iy = np.flatnonzero(np.abs(centres[1]) < 0.05)
    iz = np.flatnonzero((centres[2] > 0.45) & (centres[2] < 0.6))
    grid = grid.copy()
    grid[np.ix_(ix, iy, iz)] = 2  # UNKNOWN
    m = MotionCore(desc, seed=7)
    m.set_map(grid, origin, res)
    leaning = START.copy()
    leaning[2:] = TRANSPORT_ARM
    assert not m.checker.is_valid(leaning)
    fold = m.transport_configuration(START, at_xy=(0.6, -0.6))
    assert m.checker.is_valid(fold)
    assert not np.allclose(fold[2:], TRANSPORT_ARM)
    there = fold.copy()
    there[:2] = (0.6, -0.6)
    assert m.checker.is_valid(there)


def test_a_start_the_map_puts_in_collision_is_left_through_its_own_volume(task4):
    """Unknown cells where the robot stands (space it hid from the cameras, a stale cell
    of what it holds) are its own volume: the plan starts there all the same."""
    desc, boxes = task4
    grid, origin, res = grid_from_boxes(boxes)
    m = MotionCore(desc, seed=7)
    m.set_map(grid, origin, res)
    P = m.checker._world_centres(START[None])[0]
    k = int(np.argmax(P[:, 2]))  # a sphere high on the arm, far from the table
    grid = grid.copy()
    i = np.floor((P[k] - origin) / res).astype(int)
    grid[i[0] - 2 : i[0] + 3, i[1] - 2 : i[1] + 3, i[2] - 2 : i[2] + 3] = 2  # UNKNOWN
    m.set_map(grid, origin, res)
    assert not m.checker.is_valid(START)
    goal = START.copy()
    goal[3] += 0.3
    res_plan = m.plan_to_joints(START, goal, "arm", budget=5.0)
    assert res_plan.ok, res_plan.message
    assert m.checker.is_valid(START)


def test_freeing_its_own_volume_leaves_the_margin_clear(task1):
    """Cells just outside the spheres, as the unseen shadow beside a gripped handle, are
    freed far enough that the distance field (a lower bound, up to 2.6 cells short) reads
    the margin clear: with a slack of one cell it read 3 mm of an asked 15 mm and the
    transport of a handle failed as START_IN_COLLISION five times in task1_v1."""
    m = MotionCore(task1, seed=7)
    res = 0.01
    origin = np.array([-1.1, -1.1, -0.05])
    grid = np.zeros((220, 220, 155), dtype=np.uint8)
    P = m.checker._world_centres(START[None])[0]
    axes = [origin[k] + (np.arange(grid.shape[k]) + 0.5) * res for k in range(3)]
    for k in np.argsort(P[:, 2])[::7]:  # spheres of every height, not only one link
        lo = np.floor((P[k] - 0.08 - origin) / res).astype(int)
        hi = lo + 17
        X, Y, Z = np.meshgrid(*(a[lo[i] : hi[i]] for i, a in enumerate(axes)), indexing="ij")
        d = np.sqrt((X - P[k, 0]) ** 2 + (Y - P[k, 1]) ** 2 + (Z - P[k, 2]) ** 2)
        r = m.checker.radii[k]
        shell = (d > r + 0.5 * res) & (d < r + m.checker.margin + 3 * res)
        block = grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        block[shell] = 2  # UNKNOWN
    m.set_map(grid, origin, res)
    assert float(m.checker.clearances(START)["map"][0]) < m.checker.margin
    assert m.free_robot_volume(START) > 0
    assert float(m.checker.clearances(START)["map"][0]) >= m.checker.margin
    assert m.checker.is_valid(START)


def test_straight_lines_keep_the_smaller_line_margin_from_the_map(core):
    from euroc_motion.core import LINE_MAP_MARGIN

    c = core.checker.clearances(START)
    d = float(c["map"][0])
    assert core.checker.check(START, map_margin=d - 1e-6)[0]
    assert not core.checker.check(START, map_margin=d + 1e-6)[0]
    assert LINE_MAP_MARGIN < core.checker.margin


def _arm_distances(m, lo, hi, res):
    """The map's shape over [lo, hi] at res, and each cell's distance (flat) from the
    arm's links (not the gripper) at START."""
    shape = np.ceil((hi - lo) / res).astype(int)
    axes = [lo[k] + (np.arange(shape[k]) + 0.5) * res for k in range(3)]
    C = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    P = m.checker._world_centres(START[None])[0]
    arm = ~m.checker._touch_ok
    d = np.full(len(C), np.inf)
    for c, r in zip(P[arm], m.checker.radii[arm], strict=True):
        d = np.minimum(d, np.linalg.norm(C - c, axis=1) - r)
    return shape, d


def test_a_line_may_graze_the_unseen_surroundings_of_the_arm_not_what_the_gripper_meets(task4):
    from euroc_motion.core import ARM_CLEAR_MARGIN

    desc, _ = task4
    m = MotionCore(desc, seed=7)
    lo, hi = np.array([-1.1, -1.1, -0.05]), np.array([1.1, 1.1, 1.5])
    res = 0.02
    shape, d = _arm_distances(m, lo, hi, res)
    grid = np.zeros(tuple(shape), dtype=np.uint8)
    # a shell of unknown cells around the arm's links (never seen: the arm hid it)
    grid.reshape(-1)[(d > 0.035) & (d < ARM_CLEAR_MARGIN - 0.005)] = 2
    T0 = m.kin.tcp_one(START)
    T1 = T0.copy()
    T1[0, 3] += 0.15  # a line that swings the upper arm out into its shell
    m.set_map(grid, lo, res)
    line = m.straight_line(START, T1, "arm")
    assert line.status == planning.SUCCEEDED, line.message
    # an obstacle in the gripper's way still blocks
    block = np.eye(4)
    block[:3, 3] = T1[:3, 3]
    g2, o2, r2 = grid_from_boxes([(block, [0.04, 0.04, 0.04])], lo, hi, res)
    g2[grid == 2] = 2
    m.set_map(g2, o2, r2)
    assert m.straight_line(START, T1, "arm").status != planning.SUCCEEDED


def test_a_line_keeps_clear_of_a_seen_obstacle_beside_the_arm_new_obstacle_fault(task4):
    """bench faults, new_obstacle: the upper arm stood beside a post put down after the
    scan; the line down to the place freed the arm's surroundings, the post's cells with
    them, and the elbow met the post. Seen (occupied) cells beside the arm stay; unknown
    ones, which the arm hid, are still taken as free."""
    desc, _ = task4
    m = MotionCore(desc, seed=7)
    lo, hi = np.array([-1.1, -1.1, -0.05]), np.array([1.1, 1.1, 1.5])
    res = 0.01
    shape, d = _arm_distances(m, lo, hi, res)
    T1 = m.kin.tcp_one(START)
    T1[0, 3] += 0.15
    for state, expected in ((1, planning.NO_PLAN), (2, planning.SUCCEEDED)):
        grid = np.zeros(tuple(shape), dtype=np.uint8)
        grid.reshape(-1)[(d > 0.025) & (d < 0.045)] = state
        m.set_map(grid, lo, res)
        assert m.straight_line(START, T1, "arm").status == expected, state


def _line_end_block(m, q, T_line, frames, size):
    """A map of one cube of ``size`` where a sphere of ``frames`` stands at the end of the
    line from q to T_line, the one farthest from where the robot stands at q."""
    lo, hi = np.array([-1.1, -1.1, -0.05]), np.array([1.1, 1.1, 1.5])
    m.set_map(np.zeros(tuple(np.ceil((hi - lo) / 0.01).astype(int)), np.uint8), lo, 0.01)
    end = m.straight_line(q, T_line, "all").path[-1]
    P0 = m.checker._world_centres(q[None])[0]
    P1 = m.checker._world_centres(end[None])[0]
    gap = np.array([np.min(np.linalg.norm(P0 - p, axis=1) - m.checker.radii) for p in P1])
    mine = np.isin(m.checker.owner, [m.checker._groups.index(f) for f in frames])
    i = int(np.argmax(np.where(mine, gap, -np.inf)))
    block = np.eye(4)
    block[:3, 3] = P1[i]
    m.set_map(*grid_from_boxes([(block, [size] * 3)], lo, hi, 0.01))


def test_a_goal_is_one_from_which_the_line_that_follows_is_free_place_line_blocked(task4):
    """e2e task4 and bench faults new_obstacle: the transport ended where the set-down
    line then met what stood beside the elbow (or the base), the set-down and the put-down
    were blocked, and the object was let go 11 cm up. With the line that follows, the
    goal is one from which that line is free."""
    from euroc_motion.core import FollowingLine

    desc, _ = task4
    m = MotionCore(desc, seed=7)
    T_pre, T_down = target((0.5, 0.3), 0.30), target((0.5, 0.3), 0.09)
    first = m.goal_configurations(T_pre, START, "all", n=8)[0][0]
    _line_end_block(m, first, T_down, ("lwr_link_3", "lwr_link_4"), 0.03)
    assert m.checker.check(first[None])[0]

    def lines(goals):
        return [m.straight_line(q, T_down, "all", free_start=False).ok for q in goals]

    plain, _, _ = m.goals_for(T_pre, START, "all", 4)
    assert not lines(plain)[0]
    lined, _, note = m.goals_for(T_pre, START, "all", 4, FollowingLine(T_down))
    assert lined and all(lines(lined)) and note == ""
    res = m.plan_to_pose(START, T_pre, "all", line_to=FollowingLine(T_down))
    assert res.ok and m.straight_line(res.path[-1], T_down, "all", free_start=False).ok
    assert res.note == ""


def test_with_no_goal_whose_line_is_free_the_goals_are_taken_as_they_are(task4):
    from euroc_motion.core import FollowingLine

    desc, _ = task4
    m = MotionCore(desc, seed=7)
    T_pre, T_down = target((0.5, 0.3), 0.30), target((0.5, 0.3), 0.09)
    first = m.goal_configurations(T_pre, START, "all", n=8)[0][0]
    # the wrist stands where the line puts it whichever the goal
    _line_end_block(m, first, T_down, ("lwr_link_6",), 0.03)
    lined, why, note = m.goals_for(T_pre, START, "all", 4, FollowingLine(T_down))
    assert lined and why == "" and "no goal of" in note
    res = m.plan_to_pose(START, T_pre, "all", line_to=FollowingLine(T_down))
    assert res.ok and res.note == note  # the node logs it


def test_a_line_of_all_nine_joints_keeps_the_base_where_it_stands_when_the_arm_reaches(core):
    T0 = core.kin.tcp_one(START)
    T1 = T0.copy()
    T1[2, 3] -= 0.15
    line = core.straight_line(START, T1, "all")
    assert line.ok and np.allclose(line.path[:, :2], START[:2])
    # beyond the arm's reach from where the base stands, the axes take part
    far = T0.copy()
    far[:3, 3] += [0.3, 0.0, -0.2]
    assert core.straight_line(START, far, "arm").status != planning.SUCCEEDED
    line = core.straight_line(START, far, "all")
    assert line.ok and not np.allclose(line.path[-1, :2], START[:2])


def test_a_line_keeps_the_links_above_the_gripper_at_the_planners_margin_new_obstacle_fault(
    task4,
):
    """bench faults, new_obstacle: set down along a line with the elbow a few millimetres
    from a post put down after the scan, the elbow grazed it (the map's cells are coarse at
    an obstacle's edges). The gripper keeps the line's small margin, the links above it
    the planner's."""
    from euroc_motion.core import LINE_MAP_MARGIN

    desc, _ = task4
    m = MotionCore(desc, seed=7)
    lo, hi, res = np.array([-1.1, -1.1, -0.05]), np.array([1.1, 1.1, 1.5]), 0.02
    shape = tuple(np.ceil((hi - lo) / res).astype(int))
    m.set_map(np.zeros(shape, np.uint8), lo, res)
    T1 = m.kin.tcp_one(START)
    T1[2, 3] -= 0.10
    path = m.straight_line(START, T1, "arm").path
    axes = [lo[k] + (np.arange(shape[k]) + 0.5) * res for k in range(3)]
    C = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    P = m.checker._world_centres(path[::4])
    near = np.all((C >= P.min(axis=(0, 1)) - 0.3) & (C <= P.max(axis=(0, 1)) + 0.3), axis=1)
    cells = np.flatnonzero(near)
    links = ~m.checker._touch_ok
    d = {True: np.full(len(cells), np.inf), False: np.full(len(cells), np.inf)}
    for Pq in P:
        for c, r, link in zip(Pq, m.checker.radii, links, strict=True):
            d[bool(link)] = np.minimum(d[bool(link)], np.linalg.norm(C[cells] - c, axis=1) - r)
    for gap, free in ((0.06, False), (0.075, True)):
        grid = np.zeros(shape, np.uint8)
        # a shell of seen cells beside the links, far from the gripper
        shell = (d[True] > gap) & (d[True] < gap + 0.02) & (d[False] > 0.08)
        grid.reshape(-1)[cells[shell]] = 1
        m.set_map(grid, lo, res)
        assert m.checker.check(path, map_margin=LINE_MAP_MARGIN).all()
        line = m.straight_line(START, T1, "arm")
        assert line.ok == free, line.message
        assert free or "within the planner's margin" in line.message
        # reachability's poses reached by a line are held to the line's own rule
        assert m._check_with(path, np.full(len(path), LINE_MAP_MARGIN)).all() == free


def test_simplification_stops_for_the_re_check_reserve(core):
    planner = core.planner
    import time

    P = np.array([START, START + 0.5, START])
    saved = core.checker.batch_seconds
    try:
        core.checker.batch_seconds = 10.0  # a re-check that cannot fit before the deadline
        assert planner._reserve_stop(time.perf_counter() + 1.0, lambda: False)(P)
        core.checker.batch_seconds = 0.0
        stop = planner._reserve_stop(time.perf_counter() + 1e6, lambda: False)
        assert not stop(P) and not stop()
        # the hard stop always wins
        assert planner._reserve_stop(time.perf_counter() + 1e6, lambda: True)()
    finally:
        core.checker.batch_seconds = saved
    assert planner.dense_count(P) == len(
        planning.densify(P, core.checker.lever_arms(), planner.via_delta)
    )


def test_a_goal_region_skips_a_colliding_solution_and_reaches_another(core, task4):
    """Several goal configurations at once (the IK solutions of one pose): the one in
    collision is dropped, OMPL reaches one of the others; never through an obstacle."""
    _, boxes = task4
    goals, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=3)
    assert goals, why
    rng = np.random.default_rng(5)
    Q = rng.uniform(core.kin.lower, core.kin.upper, size=(200, 9))
    bad = Q[~core.checker.check(Q)][0]  # a configuration in collision, offered first
    region = np.array([bad, *goals])
    res = core.planner.plan(START, region, "all", "RRTConnect", budget=10.0)
    assert res.ok, res.message
    assert np.allclose(res.path[0], START)
    reached = np.min(np.max(np.abs(np.array(goals) - res.path[-1]), axis=1))
    assert reached < 1e-6
    assert core.planner.verify(res.path)[0]
    assert penetration(core, res.path, boxes) < 0.0
    # only colliding goals: a status, not an exception
    assert core.planner.plan(START, np.array([bad, bad]), "all").status == (
        planning.GOAL_IN_COLLISION
    )


def test_a_goal_region_takes_a_straight_segment_to_any_of_its_goals(core):
    near = START.copy()
    near[8] += 0.2  # the wrist turns: a straight segment
    goals, _ = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
    res = core.planner.plan(START, np.array([goals[0], near]), "all", "RRTConnect", 5.0)
    assert res.ok and res.attempts == 0  # no OMPL call
    assert np.allclose(res.path[-1], near)


def test_poses_reached_by_a_straight_line_keep_the_line_clearance(task4):
    """A pose flagged linear (a grasp or place, reached by a straight line from its
    pre-pose) is held to the straight line's clearance from the map and the table, the
    others to the planner's: with every configuration 10 mm from both, only the linear one
    is reachable."""
    from euroc_motion.core import LINE_MAP_MARGIN

    desc, _ = task4
    m = MotionCore(desc, seed=7)
    real = m.checker.clearances

    def ten_mm_from_the_map(Q):
        c = real(Q)
        c["map"] = np.full(c["map"].shape, 0.010)
        c["table"] = np.minimum(c["table"], 0.010)  # the fingers near the zone's surface
        return c

    def check(Q, map_margin=None, table_margin=None):  # check's rule on those clearances
        c = ten_mm_from_the_map(Q)
        mm = m.checker.margin if map_margin is None else map_margin
        tm = m.checker.margin if table_margin is None else table_margin
        return (
            (c["map"] >= mm)
            & (c["table"] >= tm)
            & (c["mast"] >= m.checker.margin)
            & (c["self"] >= m.checker.self_margin)
        )

    m.checker.clearances = ten_mm_from_the_map
    m.checker.check = check
    assert LINE_MAP_MARGIN < 0.010 < m.checker.margin
    T = target((0.45, 0.2), z=0.15)
    planned, line = m.reachability([T, T], START, linear=[False, True])
    assert not planned.reachable and "map clearance 0.010 m < 0.015" in planned.reason
    assert line.reachable and line.q9 is not None
    assert [a.reachable for a in m.reachability([T], START)] == [False]
    with pytest.raises(MotionError):
        m.reachability([T, T], START, linear=[True])


def test_a_goal_on_a_joint_limit_is_taken_only_when_no_round_finds_one_inside(core):
    """motion_planning.test: the one collision-free solution of the first IK round had
    lwr_joint_4 at its limit, and the straight line up from there found no continuous IK
    after 5 mm; another round's solution inside the limits is the goal instead."""
    from euroc_motion.core import GOAL_LIMIT_MARGIN

    goals, _ = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
    inside = goals[0]
    arm = slice(2, 9)
    assert np.all(inside[arm] >= core.kin.lower[arm] + GOAL_LIMIT_MARGIN)
    assert np.all(inside[arm] <= core.kin.upper[arm] - GOAL_LIMIT_MARGIN)
    on_limit = inside.copy()
    on_limit[5] = core.kin.lower[5]  # lwr_joint_4 on its limit
    assert core.checker.check(np.array([on_limit]))[0]
    rounds = []

    def ik(T, seed9, group, n_solutions, seed, restarts):
        rounds.append(seed)
        return [on_limit] if len(rounds) == 1 else [on_limit, inside]

    saved = core.kin.ik
    try:
        core.kin.ik = ik
        got, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=2)
        assert len(rounds) == 2 and len(got) == 1 and np.allclose(got[0], inside), why
        core.kin.ik = lambda *a, **kw: [on_limit]
        got, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=2)
        assert len(got) == 1 and np.allclose(got[0], on_limit), why  # none inside: taken
    finally:
        core.kin.ik = saved


def test_when_the_nearest_solutions_all_collide_a_last_round_keeps_every_one(core):
    """e2e task4 (CI): eight close views of the handle near the table's edge each failed
    with "every IK solution collides" (lwr_link_3 outside the map), from the solutions
    nearest the seed alone. A last IK round keeps every distinct solution, the far ones
    too, and takes a free one among them."""
    goals, _ = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
    free = goals[0]
    rng = np.random.default_rng(3)
    Q = rng.uniform(core.kin.lower, core.kin.upper, size=(200, 9))
    bad = Q[~core.checker.check(Q)][0]
    asked = []

    def ik(T, seed9, group, n_solutions, seed, restarts):
        asked.append(n_solutions)
        return [bad] * 8 + ([free] if n_solutions > restarts else [])

    saved = core.kin.ik
    try:
        core.kin.ik = ik
        got, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
        assert asked == [8, 8, 8, 49] and len(got) == 1 and np.allclose(got[0], free), why
        asked.clear()
        core.kin.ik = lambda T, seed9, group, n_solutions, seed, restarts: (
            asked.append(n_solutions) or [bad]
        )
        got, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
        assert got == [] and why.startswith("every IK solution collides") and len(asked) == 4
        asked.clear()
        core.kin.ik = lambda T, seed9, group, n_solutions, seed, restarts: asked.append(1) or []
        got, why = core.goal_configurations(target((-0.3, 0.7)), START, "all", n=1)
        assert why == "no IK solution within the joint limits" and len(asked) == 3  # no wide
    finally:
        core.kin.ik = saved
