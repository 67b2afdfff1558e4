"""Modules that go down and come back (respawned): the watch's events, the scheduler's
resume steps and the executor's rebuild, without ROS."""

import numpy as np
from executor_fakes import GripModules, task1

from euroc_state_machine.executor import Executor
from euroc_state_machine.module_watch import ModuleWatch
from euroc_state_machine.scheduler import HELD_STEPS, Kind, Outcome, Scheduler, Step


class Nodes:
    """Answers per node: an identity, or None (no answer)."""

    def __init__(self, **answers):
        self.answers = answers

    def __call__(self, node):
        return self.answers.get(node)


def watch(nodes: Nodes, misses=2) -> ModuleWatch:
    t = iter(range(1000))
    return ModuleWatch({"vision": "v", "motion": "m"}, nodes, lambda: float(next(t)), misses)


def test_a_killed_node_is_down_after_two_missed_polls_and_back_with_a_new_pid():
    nodes = Nodes(v=("uri", 1), m=("uri2", 5))
    w = watch(nodes)
    assert w.poll() == []  # as the run starts
    nodes.answers["v"] = None
    assert w.poll() == []  # one miss is a slow answer, not a death
    assert [str(e) for e in w.poll()] == ["vision down"]
    assert w.down() == ["vision"] and w.generation("vision") == 1
    nodes.answers["v"] = ("uri3", 2)
    events = w.poll()
    assert [(e.module, e.kind) for e in events] == [("vision", "back")]
    assert w.down() == [] and w.restarts() == {"vision": 1, "motion": 0}
    assert w.generation("motion") == 0


def test_the_same_node_answering_again_is_up_not_back():
    nodes = Nodes(v=("uri", 1), m=("uri2", 5))
    w = watch(nodes, misses=1)
    w.poll()
    nodes.answers["v"] = None
    w.poll()
    nodes.answers["v"] = ("uri", 1)
    assert [(e.module, e.kind) for e in w.poll()] == [("vision", "up")]
    assert w.restarts()["vision"] == 0


def test_a_restart_between_two_polls_is_back_and_changes_the_generation_of_a_call():
    nodes = Nodes(v=("uri", 1), m=("uri2", 5))
    w = watch(nodes)
    w.poll()
    before = w.generation("motion")
    nodes.answers["m"] = ("uri9", 6)
    assert [(e.module, e.kind) for e in w.poll()] == [("motion", "back")]
    assert w.generation("motion") != before


def test_a_module_never_seen_is_not_down():
    w = watch(Nodes(m=("uri2", 5)))
    w.poll()
    w.poll()
    assert w.down() == []


def _at(s: Scheduler, kind: Kind) -> None:
    """Runs the queue with successes until `kind` is next."""
    while s.next_step().kind != kind:
        s.report(s.next_step(), Outcome.SUCCESS, "", grasps=2)


def test_a_new_vision_node_gets_a_scan_from_round_0_before_the_next_locate():
    s = Scheduler(["a", "b"])
    _at(s, Kind.PLAN_GRASPS)
    s.module_back("vision")
    q = list(s.queue)
    assert q[0] == Step(Kind.RESUME, module="vision")
    assert q[1] == Step(Kind.SCAN, scan_round=0, module="vision")
    assert q[2].kind == Kind.PLAN_GRASPS
    assert str(q[1]) == "scan round 0 (for vision)"


def test_a_new_vision_node_while_an_object_is_held_scans_once_it_is_set_down():
    s = Scheduler(["a"])
    _at(s, Kind.MOVE_TO_ZONE)
    s.module_back("vision")
    kinds = [st.kind for st in s.queue]
    scan = kinds.index(Kind.SCAN)
    assert kinds[:scan] == [Kind.RESUME, Kind.MOVE_TO_ZONE, Kind.PLACE]
    assert kinds[scan + 1] == Kind.CHECK_PLACED
    assert all(k in HELD_STEPS for k in kinds[1:scan])


def test_a_new_motion_or_grasping_node_is_resumed_without_a_scan():
    s = Scheduler(["a"])
    _at(s, Kind.GRIP)
    s.module_back("motion")
    assert [st.kind for st in s.queue][:2] == [Kind.RESUME, Kind.GRIP]
    assert Kind.SCAN not in [st.kind for st in s.queue]


def test_no_scan_for_a_new_vision_node_when_only_the_finish_is_left():
    s = Scheduler(["a"])
    _at(s, Kind.HOME)
    s.module_back("vision")
    assert [st.kind for st in s.queue] == [Kind.RESUME, Kind.HOME, Kind.SAVE_LOG, Kind.STOP]


def test_a_held_object_that_a_new_observer_finds_gone_is_picked_again():
    s = Scheduler(["a"])
    _at(s, Kind.MOVE_TO_ZONE)
    s.module_back("observer")
    s.report(s.next_step(), Outcome.DROPPED, "gone", object="a")
    kinds = [st.kind for st in s.queue]
    assert kinds[0] == Kind.LOCATE and Kind.MOVE_TO_ZONE in kinds
    assert s.records["a"].recoveries == 1


def _holding(modules, label="b"):
    d, obj = task1()
    ex = Executor(modules, d)
    T = np.eye(4)
    from euroc_state_machine.executor import Grasp

    ex.memory[obj].grasps = [Grasp(T, T, T, 0.02, label=label)]
    ex.memory[obj].grasp_used = 0
    ex.held = obj
    return ex, obj


def test_a_new_observer_checks_the_held_grip_again():
    modules = GripModules()
    checked = []
    modules.check_grip = lambda obj, g: (
        checked.append(obj) or GripModules.check_grip(modules, obj, g)
    )
    ex, obj = _holding(modules)
    outcome, note, _ = ex.run(Step(Kind.RESUME, module="observer"))
    assert outcome == Outcome.SUCCESS and checked == [obj] and ex.held == obj


def test_a_new_observer_that_feels_no_load_reports_the_object_dropped():
    ex, obj = _holding(GripModules(), label="a")  # grasp "a" never holds
    outcome, _, info = ex.run(Step(Kind.RESUME, module="observer"))
    assert outcome == Outcome.DROPPED and info == {"object": obj} and ex.held == ""


def test_releasing_forgets_the_held_object():
    ex, obj = _holding(GripModules())
    ex._release(obj)
    assert ex.held == ""
    outcome, note, _ = ex.run(Step(Kind.RESUME, module="observer"))
    assert outcome == Outcome.SUCCESS and "nothing" in note


def test_a_new_vision_node_gets_a_map_from_the_mast_before_any_arm_motion_kill_vision():
    """bench faults, kill_vision: the new node's first map (from a clear_box) knew nothing,
    and the arm at the grasp pose could go nowhere. The resume maps from the mast first."""
    from executor_fakes import CallLog

    d, _ = task1()
    m = CallLog()
    ex = Executor(m, d)
    outcome, note, _ = ex.run(Step(Kind.RESUME, module="vision"))
    assert outcome == Outcome.SUCCESS and "mast views" in note
    assert set(m.calls) == {"pan_tilt", "capture scene"}
    assert m.calls.count("capture scene") == len(ex.scene_views) + 1
