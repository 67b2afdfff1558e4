"""The executor's scans: views, the calibration look, leans, survey and zone looks (no ROS)."""

import numpy as np
from executor_fakes import CallLog, PoseLog, ViewModules, _zone, task1

from euroc_sim.scenes import SceneLibrary
from euroc_state_machine.executor import TCP_VIEWS_PER_ROUND, Executor, Located, Result
from euroc_state_machine.scheduler import Kind, Outcome, Step


def test_a_scan_view_the_arm_cannot_take_is_tried_turned():
    d = SceneLibrary().load("task1_v1").description
    m = ViewModules()
    outcome, reason, _ = Executor(m, d).run(Step(Kind.SCAN))
    assert outcome == Outcome.SUCCESS, reason
    first, turned = m.poses[0], m.poses[1]
    assert np.allclose(first[:3, 3], turned[:3, 3])  # the same view point
    assert abs(float(first[:3, 0] @ turned[:3, 0])) < 1e-9  # turned by 90 degrees
    assert np.allclose(turned[:3, 2], [0.0, 0.0, -1.0])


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
