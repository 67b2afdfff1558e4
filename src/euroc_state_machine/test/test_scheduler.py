"""The scheduler's sequence and recovery rules, without ROS."""

from euroc_state_machine.scheduler import (
    CAUSE_TIME,
    CAUSES,
    PICK_SEQUENCE,
    SUMMARY_TAG,
    Kind,
    Limits,
    Outcome,
    Scheduler,
    Step,
    read_summary_line,
    summary_line,
)


def run(s: Scheduler, script: dict, max_steps: int = 400) -> list[Step]:
    """Runs the queue; `script` maps (kind, obj) to a list of outcomes used in turn."""
    done = []
    for _ in range(max_steps):
        step = s.next_step()
        if step is None:
            return done
        outcomes = script.get((step.kind, step.obj), [])
        outcome = outcomes.pop(0) if outcomes else Outcome.SUCCESS
        info = {"grasps": 3} if step.kind == Kind.PLAN_GRASPS else {}
        s.report(step, outcome, "scripted", **info)
        done.append(step)
    raise AssertionError("the queue never ran out")


def kinds(steps, obj=None):
    return [s.kind for s in steps if obj is None or s.obj == obj]


def test_alg1_sequence_without_errors():
    s = Scheduler(["a", "b"])
    steps = run(s, {})
    assert kinds(steps)[0] == Kind.SCAN
    assert kinds(steps, "a") == list(PICK_SEQUENCE)
    assert kinds(steps, "b") == list(PICK_SEQUENCE)
    assert kinds(steps)[-3:] == [Kind.HOME, Kind.SAVE_LOG, Kind.STOP]
    assert all(r["outcome"] == "placed" for r in s.summary())
    assert s.recoveries_used == 0


def test_not_found_scans_again_then_locates():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.LOCATE, "a"): [Outcome.NOT_FOUND]})
    k = kinds(steps)
    i = k.index(Kind.LOCATE)
    assert k[i + 1] == Kind.SCAN and k[i + 2] == Kind.LOCATE
    assert steps[i + 1].scan_round == 1
    assert s.summary()[0]["outcome"] == "placed"


def test_never_found_is_given_up_and_the_next_object_is_taken():
    s = Scheduler(["a", "b"], limits=Limits(max_scan_rounds=2))
    steps = run(s, {(Kind.LOCATE, "a"): [Outcome.NOT_FOUND] * 10})
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "given up" and "not found" in summary["a"]["reason"]
    assert summary["b"]["outcome"] == "placed"
    assert kinds(steps).count(Kind.SCAN) == 3


def test_no_plan_takes_the_next_grasp():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.MOVE_TO_OBJECT, "a"): [Outcome.NO_PLAN]})
    moves = [st for st in steps if st.kind == Kind.MOVE_TO_OBJECT]
    grips = [st for st in steps if st.kind == Kind.GRIP]
    assert [m.grasp_index for m in moves] == [0, 1]
    assert [g.grasp_index for g in grips] == [1]


def test_grasps_exhausted_relocates_close_range():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.MOVE_TO_OBJECT, "a"): [Outcome.NO_PLAN] * 3})
    locates = [st for st in steps if st.kind == Kind.LOCATE]
    assert [lc.close_range for lc in locates] == [False, True, True]


def test_grip_failure_relocates_close_range_and_grips_again():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.GRIP, "a"): [Outcome.NOT_GRIPPED]})
    k = kinds(steps, "a")
    assert k.count(Kind.GRIP) == 2 and k.count(Kind.LOCATE) == 3
    assert [st.close_range for st in steps if st.kind == Kind.LOCATE] == [False, True, True]


def test_stop_condition_relaxes_then_aborts_puts_down_and_homes():
    s = Scheduler(["a"], limits=Limits(max_relaxation=2))
    script = {(Kind.MOVE_TO_ZONE, "a"): [Outcome.STOPPED] * 3}
    steps = run(s, script)
    zone = [st for st in steps if st.kind == Kind.MOVE_TO_ZONE]
    assert [z.relaxation for z in zone][:3] == [0, 1, 2]
    i = [j for j, st in enumerate(steps) if st.kind == Kind.MOVE_TO_ZONE][2]
    # held: set it down where it is, home, then the pick again from a close look
    assert [st.kind for st in steps[i + 1 : i + 4]] == [Kind.PUT_DOWN, Kind.HOME, Kind.LOCATE]
    assert steps[i + 3].close_range
    assert s.summary()[0]["outcome"] == "placed"


def test_stop_condition_past_the_last_level_before_the_grip_homes_without_put_down():
    s = Scheduler(["a"], limits=Limits(max_relaxation=1))
    steps = run(s, {(Kind.MOVE_TO_OBJECT, "a"): [Outcome.STOPPED] * 2})
    i = [j for j, st in enumerate(steps) if st.kind == Kind.MOVE_TO_OBJECT][1]
    assert [st.kind for st in steps[i + 1 : i + 3]] == [Kind.HOME, Kind.LOCATE]
    assert Kind.PUT_DOWN not in kinds(steps)


def test_no_plan_to_the_zone_looks_there_then_puts_down_surveys_the_zone_and_picks_again():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.MOVE_TO_ZONE, "a"): [Outcome.NO_PLAN] * 2})
    i = [j for j, st in enumerate(steps) if st.kind == Kind.MOVE_TO_ZONE][0]
    assert [st.kind for st in steps[i : i + 6]] == [
        Kind.MOVE_TO_ZONE,
        Kind.LOOK_AT_ZONE,
        Kind.MOVE_TO_ZONE,
        Kind.PUT_DOWN,
        Kind.SCAN,
        Kind.LOCATE,
    ]
    scan = steps[i + 4]
    assert scan.zone_of == "a" and scan.scan_round == 1  # with empty fingers
    assert steps[i + 5].close_range  # from where it was set down
    assert s.summary()[0]["outcome"] == "placed"


def test_a_second_no_plan_to_the_zone_after_a_look_puts_down_at_once_task2_v1_1():
    """task2_v1_1: one unknown cell above the handle's zone, looked at with the handle
    held, blocked every transport; each pick again is preceded by a scan round with a
    look at the zone (empty fingers) while rounds are left."""
    s = Scheduler(["a"], limits=Limits(max_scan_rounds=1))
    steps = run(s, {(Kind.MOVE_TO_ZONE, "a"): [Outcome.NO_PLAN, Outcome.NO_PLAN, Outcome.NO_PLAN]})
    k = kinds(steps, "a")
    assert k.count(Kind.LOOK_AT_ZONE) == 1
    assert k.count(Kind.PUT_DOWN) == 2
    scans = [st for st in steps if st.kind == Kind.SCAN]
    assert [(st.scan_round, st.zone_of) for st in scans] == [(0, ""), (1, "a")]
    assert s.summary()[0]["outcome"] == "placed"


def test_place_failure_puts_the_object_down_and_picks_it_again():
    s = Scheduler(["a"])
    steps = run(
        s, {(Kind.PLACE, "a"): [Outcome.FAILED], (Kind.CHECK_PLACED, "a"): [Outcome.NOT_IN_ZONE]}
    )
    k = kinds(steps, "a")
    i = k.index(Kind.PLACE)
    assert k[i + 1 : i + 4] == [Kind.PUT_DOWN, Kind.CHECK_PLACED, Kind.LOCATE]
    assert s.summary()[0]["outcome"] == "placed"


def test_an_object_set_down_over_its_zone_that_lies_in_it_is_not_picked_again():
    s = Scheduler(["a", "b"])
    steps = run(s, {(Kind.PLACE, "a"): [Outcome.FAILED]})
    k = kinds(steps, "a")
    i = k.index(Kind.PLACE)
    assert k[i + 1 :] == [Kind.PUT_DOWN, Kind.CHECK_PLACED]
    assert kinds(steps, "b") == list(PICK_SEQUENCE)
    assert all(r["outcome"] == "placed" for r in s.summary())


def test_giving_up_sets_a_held_object_down_first():
    s = Scheduler(["a", "b"], limits=Limits(max_recoveries=1, max_passes=1))
    steps = run(s, {(Kind.MOVE_TO_ZONE, "a"): [Outcome.FAILED, Outcome.FAILED]})
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "given up"
    assert summary["b"]["outcome"] == "placed"
    k = kinds(steps)
    last_a = max(j for j, st in enumerate(steps) if st.obj == "a")
    assert steps[last_a].kind == Kind.PUT_DOWN and k[last_a + 1] == Kind.HOME


def test_a_failed_put_down_of_an_object_given_up_changes_nothing():
    s = Scheduler(["a", "b"], limits=Limits(max_recoveries=1, max_passes=1))
    run(
        s,
        {
            (Kind.MOVE_TO_ZONE, "a"): [Outcome.FAILED, Outcome.FAILED],
            (Kind.PUT_DOWN, "a"): [Outcome.SUCCESS, Outcome.FAILED],
        },
    )
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "given up"
    assert summary["b"]["outcome"] == "placed"


def test_dropped_and_not_in_zone_pick_again():
    s = Scheduler(["a"])
    steps = run(
        s,
        {
            (Kind.MOVE_TO_ZONE, "a"): [Outcome.DROPPED],
            (Kind.CHECK_PLACED, "a"): [Outcome.NOT_IN_ZONE],
        },
    )
    assert kinds(steps, "a").count(Kind.LOCATE) == 6  # each pick: from the scan, then close
    assert s.summary()[0]["attempts"] == 3


def test_attempt_budget_gives_up():
    s = Scheduler(["a", "b"], limits=Limits(max_attempts=2))
    run(s, {(Kind.CHECK_PLACED, "a"): [Outcome.NOT_IN_ZONE] * 5})
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "given up"
    assert summary["b"]["outcome"] == "placed"


def test_an_object_given_up_gets_one_more_pass_after_the_others():
    s = Scheduler(["a", "b"], limits=Limits(max_recoveries=1))
    steps = run(s, {(Kind.GRIP, "a"): [Outcome.NOT_GRIPPED] * 2})
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "placed" and summary["a"]["passes"] == 2
    assert summary["b"]["outcome"] == "placed"
    # b is placed before a's second pass starts
    b_done = max(j for j, st in enumerate(steps) if st.obj == "b")
    a_grips = [j for j, st in enumerate(steps) if st.obj == "a" and st.kind == Kind.GRIP]
    assert a_grips[-1] > b_done
    # and a second give-up is final, with both reasons
    s = Scheduler(["a"], limits=Limits(max_recoveries=1))
    run(s, {(Kind.GRIP, "a"): [Outcome.NOT_GRIPPED] * 10})
    r = s.summary()[0]
    assert r["outcome"] == "given up" and r["passes"] == 2 and "; then " in r["reason"]
    assert s.recoveries_used == 4


def test_time_running_out_gives_no_further_pass():
    s = Scheduler(["a", "b"])
    s.report(s.next_step(), Outcome.SUCCESS)
    s.time_running_out()
    s._queue_next_object()
    assert [st.kind for st in s.queue if st.obj] == []


def test_time_running_out_finishes_with_the_log():
    s = Scheduler(["a", "b"])
    step = s.next_step()
    s.report(step, Outcome.SUCCESS)
    s.time_running_out()
    steps = run(s, {})
    assert kinds(steps) == [Kind.SAVE_LOG, Kind.STOP]
    assert all(r["outcome"] == "given up" for r in s.summary())


def test_report_must_match_the_next_step():
    s = Scheduler(["a"])
    try:
        s.report(Step(Kind.GRIP, "a"), Outcome.SUCCESS)
    except ValueError as exc:
        assert "next step" in str(exc)
    else:
        raise AssertionError("a report out of order must be refused")


def test_a_put_down_that_cannot_move_lets_go_as_a_last_resort():
    s = Scheduler(["a"])
    steps = run(s, {(Kind.PLACE, "a"): [Outcome.NO_PLAN], (Kind.PUT_DOWN, "a"): [Outcome.NO_PLAN]})
    puts = [st for st in steps if st.kind == Kind.PUT_DOWN]
    assert [p.last_resort for p in puts] == [False, True]
    k = kinds(steps, "a")
    i = max(j for j, kk in enumerate(k) if kk == Kind.PUT_DOWN)
    assert k[i + 1] == Kind.CHECK_PLACED  # let go over its zone: it may lie in it
    assert s.summary()[0]["outcome"] == "placed"
    # let go on the way (transport failed): picked again
    s = Scheduler(["a"])
    steps = run(
        s, {(Kind.MOVE_TO_ZONE, "a"): [Outcome.FAILED], (Kind.PUT_DOWN, "a"): [Outcome.NO_PLAN]}
    )
    k = kinds(steps, "a")
    i = max(j for j, kk in enumerate(k) if kk == Kind.PUT_DOWN)
    assert steps[[j for j, st in enumerate(steps) if st.obj == "a"][i]].last_resort
    assert k[i + 1] == Kind.LOCATE
    assert s.summary()[0]["outcome"] == "placed"


def test_a_failure_that_repeats_itself_spends_the_attempts_not_the_time():
    """A transport whose goal always collides: look, set down, pick again... until the
    attempts are spent (task1_v1: ten attempts and 24 recoveries of one handle)."""
    limits = Limits(max_attempts=3, max_passes=1)
    s = Scheduler(["a", "b"], limits=limits)
    steps = run(s, {(Kind.MOVE_TO_ZONE, "a"): [Outcome.NO_PLAN] * 50})
    summary = {r["object"]: r for r in s.summary()}
    assert summary["a"]["outcome"] == "given up"
    assert summary["a"]["attempts"] == 3
    assert "move_to_zone a: no_plan" in summary["a"]["reason"]
    assert kinds(steps, "a").count(Kind.MOVE_TO_ZONE) < 12
    assert summary["b"]["outcome"] == "placed"


def test_grasps_without_a_place_scan_again_before_the_pick_and_others_do_not():
    """No grasp because no place was reachable: the zone or the way to it is not mapped;
    a scan round (with its survey views) comes before the pick from a close look. No grasp
    for other reasons: the pick from a close look at once."""
    for no_place, scans in ((5, 1), (0, 0)):
        s = Scheduler(["a"])
        step = s.next_step()
        while step.kind != Kind.PLAN_GRASPS:
            s.report(step, Outcome.SUCCESS, "", grasps=3)
            step = s.next_step()
        s.report(step, Outcome.NO_GRASP, "no feasible grasp", grasps=0, no_place=no_place)
        steps = run(s, {})
        k = kinds(steps)
        assert k.count(Kind.SCAN) == scans
        if scans:
            assert k[0] == Kind.SCAN and steps[0].scan_round == 1
            assert steps[0].zone_of == "a" and not steps[0].obj  # a's zone looked at first
        locate = next(st for st in steps if st.kind == Kind.LOCATE)
        assert locate.close_range
        assert s.summary()[0]["outcome"] == "placed"


def test_an_object_given_up_names_the_cause_of_its_last_failure():
    cases = [
        ((Kind.LOCATE, Outcome.NOT_FOUND), "not found"),
        ((Kind.PLAN_GRASPS, Outcome.NO_GRASP), "no grasp"),
        ((Kind.GRIP, Outcome.NOT_GRIPPED), "no grasp"),
        ((Kind.MOVE_TO_OBJECT, Outcome.NO_PLAN), "no plan"),
        ((Kind.MOVE_TO_ZONE, Outcome.DROPPED), "dropped"),
        ((Kind.CHECK_PLACED, Outcome.NOT_IN_ZONE), "wrong estimate"),
        ((Kind.MOVE_TO_ZONE, Outcome.FAILED), "failed step"),
        ((Kind.MOVE_TO_OBJECT, Outcome.STOPPED), "contact"),
    ]
    for (kind, outcome), cause in cases:
        s = Scheduler(["a", "b"], limits=Limits(max_passes=1))
        run(s, {(kind, "a"): [outcome] * 60}, max_steps=2000)
        summary = {r["object"]: r for r in s.summary()}
        assert summary["a"]["outcome"] == "given up", kind
        assert summary["a"]["cause"] == cause, (kind, outcome, summary["a"]["reason"])
        assert summary["b"]["cause"] == ""  # placed
    assert set(CAUSES.values()) >= {c for _, c in cases}


def test_an_object_the_time_limit_ended_has_the_cause_time_and_a_second_pass_clears_it():
    s = Scheduler(["a", "b"])
    s.report(s.next_step(), Outcome.SUCCESS)
    s.time_running_out()
    assert {r["cause"] for r in s.summary()} == {CAUSE_TIME}
    s = Scheduler(["a"], limits=Limits(max_recoveries=1))
    run(s, {(Kind.GRIP, "a"): [Outcome.NOT_GRIPPED] * 2})
    assert s.summary()[0]["outcome"] == "placed" and s.summary()[0]["cause"] == ""


def test_the_summary_line_reads_back_from_a_nodes_output():
    s = Scheduler(["a"], limits=Limits(max_passes=1, max_scan_rounds=1))
    run(s, {(Kind.LOCATE, "a"): [Outcome.NOT_FOUND] * 10})
    text = "[INFO] noise\n" + summary_line([{"object": "x"}]) + "\nmore\n"
    text += "[rosout] " + summary_line(s.summary()) + "\n"
    assert read_summary_line(text) == s.summary()
    assert read_summary_line("no summary here\n") is None
    assert read_summary_line(SUMMARY_TAG + "{not json\n") is None
