"""The executor's motions: handlers, transports, grips, set-downs, joint groups (no ROS)."""

import numpy as np
from executor_fakes import CallLog, GripModules, task1

from euroc_sim.scenes import SceneLibrary
from euroc_state_machine.executor import Executor, Located, Result
from euroc_state_machine.scheduler import Kind, Outcome, Step


def test_every_step_kind_has_its_handler():
    d, _ = task1()
    handlers = Executor(object(), d).handlers()
    assert set(handlers) == set(Kind)
    assert len({h.__name__ for h in handlers.values()}) == len(Kind)


class PatientModules(CallLog):
    """Transport: no plan within the planning budget unless it is at least ``needs``
    times the default; then through. Records each move_to_pose's patience and speed."""

    def __init__(self, needs=2.0):
        super().__init__()
        self.needs = needs
        self.patience = []
        self.speeds = []

    def grip_state(self, obj):
        return "GRIPPED"

    def move_to_pose(self, T, **kw):
        self.patience.append(kw.get("patience", 1.0))
        self.speeds.append(kw.get("speed", 1.0))
        if self.patience[-1] < self.needs:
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


def test_a_handle_is_carried_slower_than_a_cube_task4_v1_1():
    """task4_v1_1's red handle turned by 45° in the grip at full speed and hit the TCP
    camera: an object with much inertia about the closing line is carried slower (its
    accelerations at the square of the factor); a cube or a cylinder at full speed."""
    from euroc_state_machine.executor import Grasp, transport_speed_factor

    d = SceneLibrary().load("task4_v1_1").description
    speeds = {}
    for obj in d.objects:
        m = PatientModules(needs=1.0)
        ex = Executor(m, d)
        T = np.eye(4)
        ex.memory[obj].grasps = [Grasp(T, T, T, 0.04, pre_place=T, place=T, object_in_tcp=T)]
        ex.memory[obj].grasp_used = 0
        outcome, reason, _ = ex.run(Step(Kind.MOVE_TO_ZONE, obj))
        assert outcome == Outcome.SUCCESS, reason
        speeds[obj] = m.speeds[-1]
    assert speeds["yellow_cube"] == speeds["cyan_cylinder"] == 1.0
    assert 0.3 < speeds["red_handle"] < 0.7
    handle = d.objects["red_handle"]
    # about its long axis (x) the handle turns easily: gripped with the closing line along
    # it (as no grasp does), the handle would be carried at full speed
    along_x = np.array([[0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0, 0, -1.0, 0], [0, 0, 0, 1]])
    assert transport_speed_factor(handle, along_x) == 1.0
    assert transport_speed_factor(handle, None) == speeds["red_handle"]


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


class TouchModules(GripModules):
    """Records each move_to_pose's allowed object; the free motion without one is refused
    with ``refuse`` (None: every motion succeeds)."""

    def __init__(self, refuse=None):
        super().__init__()
        self.refuse = refuse
        self.allowed = []

    def clear_object(self, obj):
        return Result(True)

    def move_to_pose(self, T, **kw):
        self.allowed.append(kw.get("allowed_object", ""))
        if self.refuse and not self.allowed[-1]:
            return Result(False, self.refuse, "every IK solution collides")
        return Result(True, "SUCCEEDED")


def test_the_way_to_a_pre_grasp_keeps_clear_of_the_object_task3_v3():
    """task3_v3: the TCP camera brushed the cyan cube on the way to its pre-grasp, where
    the planner had leave to touch the cube's box: the free motion asks for no leave, and
    takes it only when its goal or start lies among the object's own cells."""
    from euroc_state_machine.executor import Grasp

    d, obj = task1()
    T = np.eye(4)
    for refuse, want in ((None, [""]), ("GOAL_IN_COLLISION", ["", obj]), ("NO_PLAN", [""])):
        m = TouchModules(refuse)
        ex = Executor(m, d)
        ex.memory[obj].grasps = [Grasp(T, T, T, 0.04)]
        ex.run(Step(Kind.MOVE_TO_OBJECT, obj))
        assert m.allowed == want, refuse


def test_a_transport_stops_as_soon_as_the_object_is_lost_and_nothing_else_does():
    from euroc_state_machine.executor import stop_on_loss

    assert stop_on_loss(Step(Kind.MOVE_TO_ZONE, "a"), "LOST")
    assert not stop_on_loss(Step(Kind.MOVE_TO_ZONE, "a"), "GRIPPED")
    # a set-down lightens the load on purpose, and nothing is held before the grip check
    for kind in (Kind.PLACE, Kind.GRIP, Kind.MOVE_TO_OBJECT, Kind.PUT_DOWN):
        assert not stop_on_loss(Step(kind, "a"), "LOST"), kind


def test_a_transport_looks_at_its_way_first_so_an_obstacle_put_there_after_the_scan_is_mapped():
    from euroc_state_machine.executor import Grasp

    d, obj = task1()
    m = CallLog()
    ex = Executor(m, d)
    T = np.eye(4)
    T[:3, 3] = d.target_zones[ex.target_of(obj)].target_position
    ex.memory[obj].grasps = [Grasp(T, T, T, 0.04, pre_place=T, place=T)]
    ex.memory[obj].grasp_used = 0
    outcome, reason, _ = ex.run(Step(Kind.MOVE_TO_ZONE, obj))
    assert outcome == Outcome.SUCCESS and "not looked" not in reason
    assert m.calls == ["pan_tilt", "capture scene", "move_to_pose"]


class StuckGripper(GripModules):
    """The gripper refuses to move the first ``refusals`` times."""

    def __init__(self, refusals):
        super().__init__()
        self.refusals = refusals

    def gripper(self, opening, obj=""):
        self.refusals -= 1
        if self.refusals >= 0:
            return Result(False, "REJECTED_BY_SIMULATOR", "not accepted")
        return Result(True)


def test_a_gripper_that_does_not_open_is_commanded_again_then_fails_the_place_held():
    from euroc_state_machine.executor import Grasp

    d, obj = task1()
    T = np.eye(4)
    for refusals, expected in ((1, Outcome.SUCCESS), (2, Outcome.FAILED)):
        ex = Executor(StuckGripper(refusals), d)
        ex.memory[obj].grasps = [Grasp(T, T, T, 0.04, pre_place=T, place=T)]
        ex.memory[obj].grasp_used = 0
        ex.held = obj
        outcome, reason, _ = ex.run(Step(Kind.PLACE, obj))
        assert outcome == expected, reason
        assert ex.held == ("" if expected == Outcome.SUCCESS else obj)
    # held still: a put-down does not take it for nothing held
    ex.modules.grip_state = lambda obj="": "EMPTY"
    assert ex.run(Step(Kind.PUT_DOWN, obj))[1] != "nothing held"


def test_the_free_motions_before_an_approach_and_a_set_down_name_the_line_that_follows():
    """The pre-grasp is a goal from which the approach is free (the fingers may touch the
    object where it lies), the pre-place one from which the set-down is free (the object
    may touch where it is set down): a goal whose elbow stands where that line then meets
    an obstacle leaves the line nowhere to go."""
    from euroc_state_machine.executor import Grasp

    d, obj = task1()

    class Lines(TouchModules):
        def __init__(self):
            super().__init__()
            self.lines = []

        def move_to_pose(self, T, **kw):
            self.lines.append(
                tuple(kw.get(k) for k in ("line_to", "line_object", "line_object_at"))
            )
            return super().move_to_pose(T, **kw)

    pre, grasp, place, in_tcp = (np.eye(4) for _ in range(4))
    grasp[2, 3], place[0, 3], in_tcp[2, 3] = 0.1, 0.3, 0.05
    m = Lines()
    ex = Executor(m, d)
    g = Grasp(pre, grasp, pre, 0.04, object_in_tcp=in_tcp, pre_place=pre, place=place)
    ex.memory[obj].grasps = [g]
    assert ex.run(Step(Kind.MOVE_TO_OBJECT, obj))[0] == Outcome.SUCCESS
    assert ex.run(Step(Kind.MOVE_TO_ZONE, obj))[0] == Outcome.SUCCESS
    (a, a_obj, a_at), (p, p_obj, p_at) = m.lines
    assert a is grasp and a_obj == obj and a_at is None
    assert p is place and p_obj == obj and np.allclose(p_at, place @ in_tcp)
