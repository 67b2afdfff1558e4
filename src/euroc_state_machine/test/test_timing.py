"""The call-time accounting of the state machine's log lines."""

from euroc_state_machine.timing import CallTimes, describe


def test_calls_since_a_snapshot_are_summed_per_name_most_time_first():
    clock = {"sim": 0.0, "wall": 0.0}
    t = CallTimes(lambda: clock["sim"], lambda: clock["wall"])

    def call(name, sim, wall):
        with t.measure(name):
            clock["sim"] += sim
            clock["wall"] += wall

    call("capture", 2.0, 1.0)
    before = t.snapshot()
    call("capture", 3.0, 2.0)
    call("move_to_joints", 5.0, 0.5)
    call("capture", 1.0, 1.0)
    spent = t.since(before)
    assert [(s.name, s.count, s.sim, s.wall) for s in spent] == [
        ("move_to_joints", 1, 5.0, 0.5),
        ("capture", 2, 4.0, 3.0),
    ]
    assert describe(spent).startswith("move_to_joints 1× 5.0 s (wall 0.5 s), capture 2×")
    assert describe(t.since(t.snapshot())) == "no module calls"


def test_a_failing_call_is_measured_too():
    clock = {"sim": 0.0}
    t = CallTimes(lambda: clock["sim"], lambda: 0.0)
    try:
        with t.measure("locate"):
            clock["sim"] += 1.5
            raise RuntimeError("module down")
    except RuntimeError:
        pass
    assert t.since({})[0].sim == 1.5
