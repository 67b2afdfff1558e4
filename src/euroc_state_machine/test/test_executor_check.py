"""The check after placing, with stand-in modules (no ROS)."""

import numpy as np
import pytest

from euroc_sim.scenes import SceneLibrary
from euroc_state_machine.executor import TCP_VIEWS_PER_ROUND, Executor, Located, Result
from euroc_state_machine.scheduler import Kind, Outcome, Step


class Modules:
    """Sees the object only after a move (the retreat's view missed it)."""

    def __init__(self, at, seen_from_where_it_is=False):
        self.at, self.moved, self.calls = at, False, []
        self.seen_now = seen_from_where_it_is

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


def task1():
    """task1_v1's description and its first object."""
    d = SceneLibrary().load("task1_v1").description
    return d, next(iter(d.objects))


def _zone(d, obj):
    return next(z for z in d.target_zones.values() if z.expected_object == obj)


def test_every_step_kind_has_its_handler():
    d, _ = task1()
    handlers = Executor(object(), d).handlers()
    assert set(handlers) == set(Kind)
    assert len({h.__name__ for h in handlers.values()}) == len(Kind)


def test_an_object_missed_from_the_retreat_is_looked_for_closer():
    d, obj = task1()
    zone = np.asarray(_zone(d, obj).target_position, dtype=float)
    m = Modules(zone + [0.01, 0.0, 0.02])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.calls == ["capture", "locate", "move_to_pose", "capture", "locate"]
    # seen at once: no move
    m = Modules(zone, seen_from_where_it_is=True)
    assert Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))[0] == Outcome.SUCCESS
    assert "move_to_pose" not in m.calls
    # seen, but out of its zone
    m = Modules(zone + [0.5, 0.0, 0.0])
    outcome, reason, _ = Executor(m, d).run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "from the zone centre" in reason
    assert m.calls.count("move_to_pose") == 1  # that was the close look: not taken twice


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
    assert m.calls == ["capture", "locate", "move_to_pose", "capture", "locate"]
    assert np.allclose(ex.memory[obj].pose[:2, 3], zone[:2] + [0.006, 0.0])
    # the close look agrees that it is out: picked again (and the memory has it there)
    m = PartViewModules(zone + [0.2, 0.0, 0.02], off=[0.0, 0.0, 0.0])
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.CHECK_PLACED, obj))
    assert outcome == Outcome.NOT_IN_ZONE and "0.200 m from a close look" in reason
    assert np.allclose(ex.memory[obj].pose[:2, 3], zone[:2] + [0.2, 0.0])


class ViewModules:
    """The first yaw of every TCP view collides; turned, it is reachable."""

    def __init__(self):
        self.poses = []

    def capture(self, sensor, fresh=False, refit=False):
        return Result(True)

    def move_pan_tilt(self, pan, tilt):
        return Result(True)

    def move_joints(self, names, positions, **kw):
        return Result(True, "SUCCEEDED")

    def move_home(self, **kw):
        return Result(True, "SUCCEEDED")

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        if len(self.poses) % 2 == 1:
            return Result(False, "GOAL_IN_COLLISION", "every IK solution collides")
        return Result(True, "SUCCEEDED")

    def wait(self, seconds):
        pass


def test_a_scan_view_the_arm_cannot_take_is_tried_turned():
    d = SceneLibrary().load("task1_v1").description
    m = ViewModules()
    outcome, reason, _ = Executor(m, d).run(Step(Kind.SCAN))
    assert outcome == Outcome.SUCCESS, reason
    first, turned = m.poses[0], m.poses[1]
    assert np.allclose(first[:3, 3], turned[:3, 3])  # the same view point
    assert abs(float(first[:3, 0] @ turned[:3, 0])) < 1e-9  # turned by 90 degrees
    assert np.allclose(turned[:3, 2], [0.0, 0.0, -1.0])


class CallLog(ViewModules):
    """Every move reachable; records the order of pan-tilt moves and captures."""

    def __init__(self):
        super().__init__()
        self.calls = []

    def capture(self, sensor, fresh=False, refit=False):
        self.calls.append(f"capture {sensor}" + (" refit" if refit else ""))
        return Result(True)

    def move_pan_tilt(self, pan, tilt):
        self.calls.append("pan_tilt")
        return Result(True)

    def move_joints(self, names, positions, **kw):
        self.calls.append("move_joints")
        return Result(True, "SUCCEEDED")

    def move_home(self, **kw):
        self.calls.append("home")
        return Result(True, "SUCCEEDED")

    def move_to_pose(self, T, **kw):
        self.calls.append("move_to_pose")
        return Result(True, "SUCCEEDED")


def test_the_scan_starts_with_the_calibration_look_and_zone_looks_skip_the_shadow_later():
    """The first captures are the calibration look (the arm at home, then leaned out and
    the scene camera's view correction refitted, the arm home again); the arm's shadow is
    captured again by the first look at a zone only."""
    d = SceneLibrary().load("task1_v1").description
    m = CallLog()
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.SCAN))
    assert outcome == Outcome.SUCCESS and "calibration" not in reason
    assert m.calls[:7] == [
        "pan_tilt",
        "capture scene",
        "pan_tilt",
        "move_joints",
        "capture scene refit",
        "home",
        "pan_tilt",
    ]
    assert m.calls.count("capture scene refit") == 1
    obj = next(iter(d.objects))
    m.calls.clear()
    assert ex.run(Step(Kind.LOOK_AT_ZONE, obj))[0] == Outcome.SUCCESS
    first = m.calls.count("capture scene")
    m.calls.clear()
    assert ex.run(Step(Kind.LOOK_AT_ZONE, obj))[0] == Outcome.SUCCESS
    assert m.calls.count("capture scene") == 3 < first


class LeanRefused(CallLog):
    """The planner refuses the lean to the first side (or to both)."""

    def __init__(self, refused):
        super().__init__()
        self.refused, self.leans = refused, []

    def move_joints(self, names, positions, **kw):
        self.calls.append("move_joints")
        self.leans.append(tuple(positions))
        if len(self.leans) <= self.refused:
            return Result(False, "GOAL_IN_COLLISION", "occupied at (0, -0.4, 0.8)")
        return Result(True, "SUCCEEDED")


def test_a_refused_lean_is_tried_on_the_other_side_and_a_second_refusal_is_said():
    from euroc_state_machine import views

    d = SceneLibrary().load("task1_v1").description
    looks = views.calibration_looks(d)
    m = LeanRefused(1)
    outcome, reason, _ = Executor(m, d).run(Step(Kind.SCAN))
    assert outcome == Outcome.SUCCESS and "calibration" not in reason
    assert m.leans == [looks[0].arm, looks[1].arm]
    assert m.calls.count("capture scene refit") == 1 and "home" in m.calls
    m = LeanRefused(2)
    outcome, reason, _ = Executor(m, d).run(Step(Kind.SCAN))
    assert outcome == Outcome.SUCCESS
    assert "no calibration look" in reason and "GOAL_IN_COLLISION" in reason
    assert "capture scene refit" not in m.calls and "home" not in m.calls


class ReachModules(CallLog):
    """The motion node says which TCP poses have no IK: here those whose TCP x axis points
    along +x (the views as they are, unturned)."""

    def __init__(self):
        super().__init__()
        self.asked = 0
        self.poses = []

    def reachability(self, poses, group="all"):
        self.asked += 1
        return ["no IK solution within the joint limits" if T[0, 0] > 0.99 else "" for T in poses]

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        return super().move_to_pose(T, **kw)


def test_scan_views_without_ik_are_not_tried():
    """One batch question before the TCP views: the turns the arm cannot take at all are
    skipped (each failed try cost about a second of simulated time in task4_v1_1)."""
    d = SceneLibrary().load("task1_v1").description
    m = ReachModules()
    assert Executor(m, d).run(Step(Kind.SCAN))[0] == Outcome.SUCCESS
    assert m.asked == 1
    assert m.poses and all(T[0, 0] <= 0.99 for T in m.poses)
    assert m.calls.count("move_to_pose") == m.calls.count("capture tcp")


class PatientModules(CallLog):
    """Transport: no plan within the planning budget unless it is at least twice the
    default; then through."""

    def __init__(self):
        super().__init__()
        self.patience = []

    def grip_state(self, obj):
        return "GRIPPED"

    def move_to_pose(self, T, **kw):
        self.patience.append(kw.get("patience", 1.0))
        if self.patience[-1] < 2.0:
            return Result(False, "NO_PLAN", "no plan within the budget")
        return Result(True, "SUCCEEDED")


def test_a_transport_out_of_planning_time_is_tried_once_more_with_a_longer_budget():
    from euroc_state_machine.executor import Grasp

    d, obj = task1()
    m = PatientModules()
    ex = Executor(m, d)
    T = np.eye(4)
    ex.memory[obj].grasps = [Grasp(T, T, T, 0.04, pre_place=T, place=T)]
    ex.memory[obj].grasp_used = 0
    outcome, reason, _ = ex.run(Step(Kind.MOVE_TO_ZONE, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert m.patience == [1.0, 2.0]
    # a goal in collision is not a matter of time: no second try
    m = PatientModules()
    m.move_to_pose = lambda T, **kw: (
        m.patience.append(kw.get("patience", 1.0)) or Result(False, "GOAL_IN_COLLISION", "x")
    )
    ex.modules = m
    assert ex.run(Step(Kind.MOVE_TO_ZONE, obj))[0] == Outcome.NO_PLAN
    assert m.patience == [1.0]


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


class GripModules(CallLog):
    """Two grasps; the first never holds the object."""

    def __init__(self):
        super().__init__()
        from euroc_state_machine.executor import Grasp

        T = np.eye(4)
        self.grasps = [Grasp(T, T, T, 0.04, label="a"), Grasp(T, T, T, 0.02, label="b")]

    def plan_grasps(self, obj, located, target, own_poses=()):
        self.own_poses = list(own_poses)
        return list(self.grasps), {"collision": 3}

    def gripper(self, opening, obj=""):
        return Result(True)

    def move_linear(self, T, **kw):
        return Result(True, "SUCCEEDED")

    def check_grip(self, obj, g):
        return Result(g.label != "a", "", "lifted at one end only" if g.label == "a" else "")

    def release(self, obj):
        return Result(True)


def test_a_grasp_that_did_not_hold_the_object_goes_last_when_planned_again():
    d, obj = task1()
    m = GripModules()
    ex = Executor(m, d)
    T = np.eye(4)
    ex.memory[obj].pose, ex.memory[obj].located = T, Located(True, T, "found")
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert ex.run(Step(Kind.GRIP, obj, grasp_index=0))[0] == Outcome.NOT_GRIPPED
    assert ex.run(Step(Kind.PLAN_GRASPS, obj))[0] == Outcome.SUCCESS
    assert [g.label for g in ex.memory[obj].grasps] == ["b", "a"]
    assert ex.run(Step(Kind.GRIP, obj, grasp_index=0))[0] == Outcome.SUCCESS


class SetDownModules(CallLog):
    """Each set-down is stopped by the force guard `stop_at` m above the place pose (the
    z of the TCP where the stop left it); the retreat runs."""

    def __init__(self, stop_at):
        super().__init__()
        self.stop_at, self.z, self.downs = stop_at, 0.5, []

    def move_linear(self, T, phase="", relaxation=0, **kw):
        if phase == "place":
            self.downs.append(relaxation)
            self.z = T[2, 3] + self.stop_at
            return Result(False, "STOPPED_BY_CONDITION", "stop_condition 0: touch-down")
        self.z = T[2, 3]
        return Result(True, "SUCCEEDED")

    def tcp_pose(self):
        T = np.eye(4)
        T[2, 3] = self.z
        return T

    def release(self, obj):
        self.calls.append("release")
        return Result(True)

    def gripper(self, opening, obj=""):
        self.calls.append("open")
        return Result(True)


def test_a_set_down_stopped_at_the_table_lets_go_there_and_one_stopped_above_goes_on():
    """A stop within TOUCH_DOWN_BAND of the place pose is the object on the table: it is
    released at once, not pushed down again relaxed (a tall object slides up in the fingers
    and tilts); a stop well above it goes on down, relaxed, before letting go."""
    from euroc_state_machine.executor import PLACE_RETRIES, TOUCH_DOWN_BAND, Grasp

    d, obj = task1()
    place = np.eye(4)
    place[:3, 3] = [0.4, 0.3, 0.1]
    for stop_at, downs in ((0.004, [0]), (TOUCH_DOWN_BAND + 0.02, list(range(PLACE_RETRIES + 1)))):
        m = SetDownModules(stop_at)
        ex = Executor(m, d)
        ex.memory[obj].grasps = [Grasp(place, place, place, 0.04, pre_place=place, place=place)]
        ex.memory[obj].grasp_used = 0
        outcome, reason, _ = ex.run(Step(Kind.PLACE, obj))
        assert outcome == Outcome.SUCCESS, reason
        assert m.downs == downs
        assert m.calls[:2] == ["release", "open"]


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
    assert m.calls == ["capture", "locate"]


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


class PoseLog(CallLog):
    """Every move reachable; keeps the TCP poses asked for."""

    def __init__(self):
        super().__init__()
        self.poses = []

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        return Result(True, "SUCCEEDED")

    def locate(self, obj, close_range):
        return Located(False, message="no points", colour_points=0)


def test_the_survey_views_come_first_in_the_second_scan_round_and_once():
    from euroc_state_machine import views

    d, _ = task1()
    survey = [v.tcp_pose() for v in views.survey_views(d)]
    ex = Executor(PoseLog(), d)
    ex.run(Step(Kind.SCAN, scan_round=0))
    assert not any(np.allclose(T, S) for T in ex.modules.poses for S in survey)
    ex.modules = PoseLog()
    ex.run(Step(Kind.SCAN, scan_round=1))
    assert "move_joints" not in ex.modules.calls and "capture scene refit" not in ex.modules.calls
    n = min(len(survey), TCP_VIEWS_PER_ROUND)
    assert all(np.allclose(T, S) for T, S in zip(ex.modules.poses[:n], survey[:n], strict=True))
    ex.modules = PoseLog()
    ex.run(Step(Kind.SCAN, scan_round=2))
    assert not any(np.allclose(T, S) for T in ex.modules.poses for S in survey)


def test_a_scan_for_a_zone_looks_at_it_from_afar_first_besides_the_rounds_views():
    """A scan after grasps without a place (zone_of) takes the zone look first, and as
    many views of its own round besides; a scan without one takes none."""
    from euroc_state_machine import views

    d, obj = task1()
    look = views.zone_look(d, _zone(d, obj)).tcp_pose()
    plain = PoseLog()
    Executor(plain, d).run(Step(Kind.SCAN, scan_round=1))
    assert not any(np.allclose(T, look) for T in plain.poses)
    m = PoseLog()
    Executor(m, d).run(Step(Kind.SCAN, scan_round=1, zone_of=obj))
    assert np.allclose(m.poses[0], look)
    assert len(m.poses) == len(plain.poses) + 1
    assert all(np.allclose(a, b) for a, b in zip(m.poses[1:], plain.poses, strict=True))
    # a zone look the arm cannot take (in any turn) leaves the round's views as they were
    out_of_reach = NoReachPoseLog(look)
    Executor(out_of_reach, d).run(Step(Kind.SCAN, scan_round=1, zone_of=obj))
    taken = [T for T, ok in zip(out_of_reach.poses, out_of_reach.ok, strict=True) if ok]
    assert all(np.allclose(a, b) for a, b in zip(taken, plain.poses, strict=True))
    assert len(taken) == len(plain.poses)


class NoReachPoseLog(PoseLog):
    """Like PoseLog, but no turn of the view whose line of sight is `look`'s is reached."""

    def __init__(self, look):
        super().__init__()
        self.look, self.ok = look, []

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        same = np.allclose(T[:3, 2], self.look[:3, 2]) and np.allclose(T[:3, 3], self.look[:3, 3])
        self.ok.append(not same)
        return Result(False, "NO_IK", "no IK") if same else Result(True, "SUCCEEDED")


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


def test_the_arm_alone_takes_targets_near_where_its_base_stands_now():
    """With the axes free, a target near the arm base as it stands now (moved by the
    axes) is the arm's alone; one near the description's base but far from where the
    base stands now needs all nine joints. Without the base's position, the
    description's."""
    d = SceneLibrary().load("task4_v2_2").description
    assert not d.axes_locked

    class Moved(CallLog):
        def base_xy(self):
            return np.array([0.6, 0.0])

    def at(x, y):
        T = np.eye(4)
        T[:2, 3] = (x, y)
        return T

    ex = Executor(Moved(), d)
    assert ex.group_for(at(0.5, 0.1)) == "arm"
    assert ex.group_for(at(-0.3, 0.0)) == "all"
    ex = Executor(CallLog(), d)
    assert ex.group_for(at(-0.3, 0.0)) == "arm"


def test_a_pose_the_arm_alone_cannot_reach_from_where_the_axes_stand_is_tried_with_all():
    d = SceneLibrary().load("task4_v2_2").description

    class ArmShort(CallLog):
        def __init__(self):
            super().__init__()
            self.groups = []

        def base_xy(self):
            return np.array([0.4, 0.0])

        def move_to_pose(self, T, group="", via_transport=False, **kw):
            self.groups.append((group, via_transport))
            if group == "arm":
                return Result(False, "NO_IK", "no IK solution within the joint limits")
            return Result(True, "SUCCEEDED")

    m = ArmShort()
    ex = Executor(m, d)
    T = np.eye(4)
    T[:3, 3] = (0.6, 0.1, 0.3)
    assert ex._move(T, Step(Kind.LOCATE, "x"), "free_motion").ok
    assert m.groups == [("arm", False), ("all", False)]
    # with the axes locked there is nothing else to try
    d1, _ = task1()
    m = ArmShort()
    assert not Executor(m, d1)._move(T, Step(Kind.LOCATE, "x"), "free_motion").ok
    assert m.groups == [("arm", False)]


def test_what_the_tcp_views_of_a_scan_saw_is_kept_past_the_next_close_look():
    """After a scan round with TCP views every object is located in their cloud and kept:
    a close look at another object clears that cloud before this one's turn comes. The
    kept sighting answers a locate once (its close look then checks it)."""
    d, obj = task1()

    class Sighting(PoseLog):
        cleared = False

        def locate(self, name, close_range):
            if close_range and name == obj and not self.cleared:
                T = np.eye(4)
                T[:3, 3] = [-0.3, 0.62, 0.025]
                return Located(True, T, "found")
            return Located(False, message="no points", colour_points=0)

    m = Sighting()
    ex = Executor(m, d)
    outcome, reason, _ = ex.run(Step(Kind.SCAN, scan_round=1))
    assert outcome == Outcome.SUCCESS and "1 seen by the TCP views" in reason
    m.cleared = True  # a close look at another object
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.SUCCESS, reason
    assert np.allclose(ex.memory[obj].pose[:2, 3], [-0.3, 0.62])
    assert ex.run(Step(Kind.LOCATE, obj))[0] == Outcome.NOT_FOUND  # used once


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
