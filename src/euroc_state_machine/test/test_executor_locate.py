"""The executor's locating and its check after placing: close looks, estimates, zone edges."""

import numpy as np
import pytest
from executor_fakes import CallLog, GripModules, PoseLog, _zone, task1

from euroc_state_machine.executor import Executor, Located, Result
from euroc_state_machine.scheduler import Kind, Outcome, Step


class Modules:
    """Sees the object only after a move (the retreat's view missed it)."""

    def __init__(self, at, seen_from_where_it_is=False):
        self.at, self.moved, self.calls = at, False, []
        self.seen_now = seen_from_where_it_is
        self.tcp = None  # no TCP pose: no close view along a straight line
        self.line_free = True

    def tcp_pose(self):
        return self.tcp

    def move_linear(self, T, **kw):
        self.calls.append("move_linear")
        if not self.line_free:
            return Result(False, "NO_PLAN", "line blocked")
        self.moved = True
        return Result(True, "SUCCEEDED")

    def capture(self, sensor, fresh=False):
        self.calls.append("capture")
        return Result(True)

    def locate(self, obj, close_range):
        self.calls.append("locate")
        if self.moved or self.seen_now:
            T = np.eye(4)
            T[:3, 3] = self.at
            return Located(True, T, "found")
        return Located(False, message="no points")

    def move_to_pose(self, T, **kw):
        self.calls.append("move_to_pose")
        self.moved = True
        return Result(True, "SUCCEEDED")

    def wait(self, seconds):
        pass

    def fill_object(self, obj, T):
        self.calls.append("fill")
        self.filled = T.copy()
        return Result(True, "", "120 cells")


def test_an_object_missed_from_the_retreat_is_looked_for_closer():
    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    m = Modules(zone + [0.01, 0.0, 0.02])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls == ["capture", "locate", "move_to_pose", "capture", "locate", "fill"]
    # seen at once: no move
    m = Modules(zone, seen_from_where_it_is=True)
    assert Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))[0] == Outcome.SUCCESS
    assert "move_to_pose" not in m.calls
    # seen, but out of its zone
    m = Modules(zone + [0.5, 0.0, 0.0])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "from the zone centre" in reason
    assert m.calls.count("move_to_pose") == 1  # that was the close look: not taken twice


def test_a_close_view_near_the_tcp_is_reached_along_a_straight_line_t4seeds_s2():
    """bench scenes task4_v1_1 seed 2: after the retreat over the zone in the table's
    corner, eight free motions to the close views ran out of their planning budget and
    the check judged the handle by the retreat's partial view (6.9 cm off): out of its
    zone, picked again. The close view turned as the TCP is, a few centimetres away, is
    reached along a straight line first; a free motion only when that line is blocked."""
    from euroc_state_machine.views import tcp_yaw

    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    retreat = np.eye(4)
    retreat[:3, :3] = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]  # turned by 90°
    retreat[:3, 3] = zone + [0.0, 0.0, 0.15]
    assert abs(tcp_yaw(retreat) - np.pi / 2) < 1e-9
    m = PartViewModules(zone + [0.006, 0.0, 0.02], off=[0.069, 0.0, 0.0])
    m.tcp = retreat
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls == ["capture", "locate", "move_linear", "capture", "locate", "fill"]
    m = PartViewModules(zone + [0.006, 0.0, 0.02], off=[0.069, 0.0, 0.0])
    m.tcp, m.line_free = retreat, False
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls[2:4] == ["move_linear", "move_to_pose"]
    # a TCP that does not point down has no view of its own turn
    assert tcp_yaw(np.eye(4)) is None


def test_no_line_to_a_close_view_from_fingers_that_may_be_round_the_object():
    """After a grip or an approach that failed the fingers may stand round the object
    (its map cells cleared for the approach): a straight line from there would sweep
    them across it, so the close look is a free motion."""
    from euroc_state_machine.executor import CLOSE_LINE_ABOVE

    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    at_object = np.eye(4)
    at_object[:3, :3] = np.diag([1.0, -1.0, -1.0])
    at_object[:3, 3] = zone + [0.0, 0.0, 0.02 + CLOSE_LINE_ABOVE / 2]
    m = PartViewModules(zone + [0.006, 0.0, 0.02], off=[0.069, 0.0, 0.0])
    m.tcp = at_object
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert "move_linear" not in m.calls and "move_to_pose" in m.calls


def test_a_placed_object_read_in_zone_from_a_partial_view_gets_a_close_look_t4seeds_s2():
    """bench scenes task4_v1_1 seed 2: from the retreat, a fit explaining 0.65 of the
    handle's points read it 3.0 cm from its zone's centre, inside the zone: a partial view
    slides along a long object, so it is checked from close by before it counts."""
    from euroc_state_machine.executor import PLACED_TRUST_INLIERS

    class Partial(PartViewModules):
        def locate(self, obj, close_range):
            r = super().locate(obj, close_range)
            r.inliers = 0.97 if self.moved else 0.65
            return r

    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    m = Partial(zone + [0.006, 0.0, 0.02], off=[0.024, 0.0, 0.0])
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert 0.65 < PLACED_TRUST_INLIERS
    assert outcome == Outcome.SUCCESS and "0.030 m from the retreat, 0.006 m" in reason
    assert m.calls == ["capture", "locate", "move_to_pose", "capture", "locate", "fill"]


class NoFillModules(Modules):
    """Vision refuses to fill the map."""

    def fill_object(self, obj, T):
        super().fill_object(obj, T)
        return Result(False, "", "/euroc_vision/fill_boxes: no answer within 60 s")


def test_a_placed_object_fills_its_map_cells_task2_v1_1():
    """task2_v1_1: the carried blue handle brushed the green cylinder set down before it and
    pushed it out of its zone: the map had the cylinder's top, and the free space the scan
    had seen where its sides are. The check after placing fills the object's cells at the
    pose it reads, in its zone or not (out, it is an obstacle until it is picked again)."""
    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    cases = (([0.01, 0.0, 0.02], Outcome.SUCCESS), ([0.5, 0.0, 0.02], Outcome.NOT_IN_ZONE))
    for off, expected in cases:
        m = Modules(zone + off, seen_from_where_it_is=True)
        outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
        assert outcome == expected, reason
        assert "fill" in m.calls
        assert np.allclose(m.filled[:3, 3], zone + off)
    # a map that could not be filled does not undo the place; the reason says so
    m = NoFillModules(zone, seen_from_where_it_is=True)
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS
    assert "its map cells not filled (/euroc_vision/fill_boxes: no answer" in reason


class PartViewModules(Modules):
    """From where the retreat ended the object reads `off` from where it lies; a close
    look sees it where it is."""

    def __init__(self, at, off):
        super().__init__(at, seen_from_where_it_is=True)
        self.off = np.asarray(off, dtype=float)

    def locate(self, obj, close_range):
        r = super().locate(obj, close_range)
        if not self.moved:
            r.pose[:3, 3] += self.off
        return r


def test_an_object_read_out_of_its_zone_gets_a_second_look_before_it_is_picked_again():
    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    m = PartViewModules(zone + [0.006, 0.0, 0.02], off=[0.061, 0.0, 0.0])
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert "0.067 m from the retreat, 0.006 m from a close look" in reason
    assert m.calls == ["capture", "locate", "move_to_pose", "capture", "locate", "fill"]
    assert np.allclose(ex.memory[obj].pose[:2, 3], zone[:2] + [0.006, 0.0])
    # the close look agrees that it is out: picked again (and the memory has it there)
    m = PartViewModules(zone + [0.2, 0.0, 0.02], off=[0.0, 0.0, 0.0])
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "0.200 m from a close look" in reason
    assert np.allclose(ex.memory[obj].pose[:2, 3], zone[:2] + [0.2, 0.0])


class EmptyViewModules(CallLog):
    """The close view is taken; vision answers not found, with the points of the
    object's colour it had."""

    def __init__(self, message, colour_points):
        super().__init__()
        self.message, self.colour_points = message, colour_points

    def locate(self, obj, close_range):
        return Located(False, message=self.message, colour_points=self.colour_points)


def test_a_close_view_with_nothing_of_the_objects_colour_is_not_found():
    """A close look that saw the object poorly keeps the scan's estimate; one whose view
    holds no point of the object's colour says the estimate is wrong: not found (a scan
    follows), never a grip at the same empty place again."""
    d, obj = task1()
    for message, colour_points, expected in (
        ("fitness 0.19 < 0.25: too little of the object seen", 800, Outcome.SUCCESS),
        ("no points of colour ff0000", 0, Outcome.NOT_FOUND),
        ("no answer", -1, Outcome.SUCCESS),  # not known: the estimate is kept
    ):
        ex = Executor(EmptyViewModules(message, colour_points), d)
        T = np.eye(4)
        T[:3, 3] = [0.45, 0.3, 0.025]
        ex.memory[obj].pose, ex.memory[obj].located = T, Located(True, T, "found")
        outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj, close_range=True))
        assert outcome == expected, reason


def test_an_object_read_near_its_zones_edge_counts_as_out():
    """Inside the zone's radius by less than ZONE_READ_MARGIN is too near to trust the
    read: picked again (after the second look agrees); well inside is in."""
    from euroc_state_machine.executor import ZONE_READ_MARGIN

    d, obj = task1()
    z = _zone(d, obj)
    centre = np.asarray(z.target_position, dtype=float)
    edge = z.max_distance - ZONE_READ_MARGIN / 2
    m = PartViewModules(centre + [edge, 0.0, 0.02], off=[0.0, 0.0, 0.0])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE, reason
    inside = z.max_distance - 2 * ZONE_READ_MARGIN
    m = PartViewModules(centre + [inside, 0.0, 0.02], off=[0.0, 0.0, 0.0])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls == ["capture", "locate", "fill"]


class HighReadModules(CallLog):
    """Vision reads the object `dz` above where it would rest on the table."""

    def __init__(self, at):
        super().__init__()
        self.at = np.asarray(at, dtype=float)

    def locate(self, obj, close_range):
        T = np.eye(4)
        T[:3, 3] = self.at
        return Located(True, T, "found")


def test_a_scene_estimate_is_set_on_the_table_and_a_close_one_is_kept():
    """The scene camera's estimate near the table is set on it (the mast's calibration
    error); a close look's is kept as read: the TCP cameras see the object where the arm,
    with its own calibration error, will grasp it."""
    d, obj = task1()
    lo, _ = d.objects[obj].extents
    resting = -float(np.min(lo))  # origin height of the object lying as described
    m = HighReadModules([0.45, 0.3, resting + 0.009])
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.SUCCESS and "set on the table (-9 mm)" in reason
    assert ex.memory[obj].pose[2, 3] == pytest.approx(resting)
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj, close_range=True))
    assert outcome == Outcome.SUCCESS and "set on the table" not in reason
    assert ex.memory[obj].pose[2, 3] == pytest.approx(resting + 0.009)


class TcpOnlyModules(CallLog):
    """The object is in the TCP cameras' cloud only (the mast cannot see it)."""

    def locate(self, obj, close_range):
        self.calls.append(f"locate {'tcp' if close_range else 'scene'}")
        if not close_range:
            return Located(False, message="no points of colour 0000ff", colour_points=0)
        T = np.eye(4)
        T[:3, 3] = [-0.3, 0.62, 0.025]
        return Located(True, T, "found")


def test_an_object_the_mast_cannot_see_is_located_in_the_tcp_views_cloud():
    d, obj = task1()
    m = TcpOnlyModules()
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls == ["locate scene", "locate tcp"]
    assert np.allclose(ex.memory[obj].pose[:2, 3], [-0.3, 0.62])


class NoisyClusterModules(PoseLog):
    """The scene cloud has a cluster of the object's colour and size at `near` that its
    fit does not accept (noisy depth); the TCP cameras, once over it, find the object."""

    def __init__(self, near, found_close=True):
        super().__init__()
        self.near, self.found_close, self.over = np.asarray(near), found_close, None

    def move_to_pose(self, T, **kw):
        self.over = T[:2, 3].copy()
        return super().move_to_pose(T, **kw)

    def locate(self, obj, close_range):
        self.calls.append(f"locate {'tcp' if close_range else 'scene'}")
        close_by = self.over is not None and np.linalg.norm(self.over - self.near[:2]) < 0.15
        if close_range and close_by and self.found_close:
            T = np.eye(4)
            T[:3, 3] = self.near + [0.004, 0.0, 0.0]
            return Located(True, T, "found")
        why = "best fit explains only 0.43 of the cluster's points"
        return Located(False, message=why, colour_points=300, near=self.near.copy())


def test_a_cluster_of_its_colour_that_the_scene_fit_rejects_is_looked_at_closer():
    d, obj = task1()
    near = np.array([0.52, 0.07, 0.02])
    m = NoisyClusterModules(near)
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert "close look at its colour's cluster" in reason and "0.43" in reason
    assert m.calls == ["locate scene", "locate tcp", "capture tcp", "locate tcp"]
    assert len(m.poses) == 1  # one close view, over the cluster
    assert np.allclose(ex.memory[obj].pose[:3, 3], near + [0.004, 0.0, 0.0])
    # not found from close by either: not found, with the scene's reason
    m = NoisyClusterModules(near, found_close=False)
    outcome, reason, _ = Executor(m, d).run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.NOT_FOUND and "0.43" in reason
    # nothing of its size anywhere: no close look
    m = PoseLog()
    assert Executor(m, d).run(Step(Kind.LOCATE, obj))[0] == Outcome.NOT_FOUND
    assert m.poses == []


def test_grasps_of_a_close_look_count_the_scene_cameras_copy_as_the_objects_own():
    """The map holds the object where the mast saw it; a close look, apart by the arm's
    calibration error, plans from its own estimate and hands the mast's pose along."""
    d, obj = task1()

    class Both(GripModules):
        def locate(self, name, close_range):
            T = np.eye(4)
            T[:3, 3] = [0.4, 0.1, 0.025 - (0.021 if close_range else 0.0)]
            return Located(True, T, "found")

    m = Both()
    ex = Executor(m, d)
    assert ex.run(Step(Kind.LOCATE, obj))[0] == Outcome.SUCCESS
    scene = ex.memory[obj].pose.copy()
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert m.own_poses == []  # planned from the mast's pose itself
    assert ex.run(Step(Kind.LOCATE, obj, close_range=True))[0] == Outcome.SUCCESS
    assert ex.memory[obj].pose[2, 3] < scene[2, 3] - 0.02
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert len(m.own_poses) == 1 and np.allclose(m.own_poses[0], scene)
    # once gripped it has left that place: no copy there any more
    m.move_linear = lambda T, **kw: Result(True, "SUCCEEDED")
    ex.memory[obj].grasps = list(m.grasps)
    assert ex.run(Step(Kind.GRIP, obj, grasp_index=1))[0] == Outcome.SUCCESS
    assert ex.memory[obj].scene_pose is None


def test_the_scene_cameras_copy_is_where_the_mast_read_the_object_not_where_it_is_set():
    """An estimate of the mast 12 mm into the table is set on it for the plan, but the
    map's cells of it lie where it was read: that pose goes along as the object's own,
    whether the grasps come from the scene estimate or from a close look."""
    d, obj = task1()

    class Sunk(GripModules):
        def locate(self, name, close_range):
            T = np.eye(4)
            T[:3, 3] = [0.4, 0.1, 0.025 - 0.012 if not close_range else 0.035]
            return Located(True, T, "found")

    m = Sunk()
    ex = Executor(m, d)
    assert ex.run(Step(Kind.LOCATE, obj))[0] == Outcome.SUCCESS
    assert ex.memory[obj].pose[2, 3] == pytest.approx(0.025)  # set on the table
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert len(m.own_poses) == 1 and m.own_poses[0][2, 3] == pytest.approx(0.013)
    assert ex.run(Step(Kind.LOCATE, obj, close_range=True))[0] == Outcome.SUCCESS
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert len(m.own_poses) == 1 and m.own_poses[0][2, 3] == pytest.approx(0.013)


def test_an_object_seen_in_the_air_over_its_zone_is_not_placed_task2_v1_1_faults():
    """A gripper that did not open carries the object up on the retreat; the TCP camera
    then sees it in the fingers, right over the zone: not placed."""
    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    ex = Executor(PartViewModules(zone + [0.0, 0.0, 0.15], off=[0.0, 0.0, 0.0]), d)
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "above the table" in reason


class HeldOver(Modules):
    """The object held with the TCP at height z over a point; a straight line down is
    free above ``floor`` (blocked everywhere by default)."""

    def __init__(self, at, z, floor=np.inf):
        super().__init__(at, seen_from_where_it_is=True)
        self.z, self.floor, self.lines = z, floor, []

    def tcp_pose(self):
        T = np.eye(4)
        T[:3, 3] = [self.at[0], self.at[1], self.z]
        return T

    def grip_state(self, obj=""):
        return "GRIPPED"

    def gripper(self, width, obj=""):
        return Result(True)

    def release(self, obj):
        return Result(True)

    def move_linear(self, T, **kw):
        self.lines.append(T[2, 3])
        if T[2, 3] < self.floor:
            return Result(False, "NO_PLAN", "line blocked")
        self.z = T[2, 3]
        return Result(True, "SUCCEEDED")


def test_an_object_let_go_in_the_air_is_not_placed_until_set_down_e2e_task4():
    """e2e task4: with no way down over its zone, the yellow cube was let go 11 cm above
    the table as a last resort, landed in its zone, and the check counted it placed. A
    drop is not a placing: the check says so until the object is gripped again."""
    from euroc_state_machine.executor import DROP_HEIGHT, Grasp

    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    below = -d.objects[obj].extents[0][2]  # from its origin down to its lowest point

    m = HeldOver(zone, zone[2] + 0.11 + below)  # no way down at all
    ex = Executor(m, d)
    mem = ex.memory[obj]
    mem.grasps = [Grasp(np.eye(4), np.eye(4), np.eye(4), 0.04, object_in_tcp=np.eye(4))]
    mem.grasp_used = 0
    outcome, reason, _ = ex.run(Step(Kind.PUT_DOWN, obj, last_resort=True))
    assert outcome == Outcome.SUCCESS and "where it was" in reason
    assert "cm above the table" in reason
    assert mem.dropped_from > DROP_HEIGHT
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "dropped from 11 cm" in reason
    mem.dropped_from = 0.0  # as a grip does
    assert ex.run(Step(Kind.CHECK_PLACED, obj))[0] == Outcome.SUCCESS


def test_a_last_resort_lowers_the_object_as_far_as_a_free_line_goes_before_letting_go():
    """A put-down whose way down is blocked near its end: the last resort takes the
    longest part of that way whose line is free, and lets go there, lower than it was."""
    from euroc_state_machine.executor import LAST_RESORT_DESCENTS, Grasp

    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    below = -d.objects[obj].extents[0][2]

    # the last 5 cm of the way are blocked
    m = HeldOver(zone, zone[2] + 0.11 + below, floor=zone[2] + 0.05 + below)
    ex = Executor(m, d)
    mem = ex.memory[obj]
    grasp = np.eye(4)
    grasp[:3, 3] = zone + [0.0, 0.0, below]  # picked with its lowest point on the table
    mem.grasps = [Grasp(grasp, grasp, grasp, 0.04, object_in_tcp=np.eye(4))]
    mem.grasp_used = 0
    outcome, reason, _ = ex.run(Step(Kind.PUT_DOWN, obj, last_resort=True))
    assert outcome == Outcome.SUCCESS
    assert len(m.lines) == 2 and LAST_RESORT_DESCENTS[:2] == (0.75, 0.5)  # 0.75: blocked
    assert "after 5 of 11 cm down" in reason and "6 cm above the table" in reason
    assert 0.05 < mem.dropped_from < 0.07
