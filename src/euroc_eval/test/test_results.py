"""Run records: the success rule, the phase clock, log fields, tables, CSV, JSON, combine."""

import csv
import json

import pytest

from euroc_eval import results as res


def _log(in_zone=3, total=3, **kw):
    """A simulator log as build_log writes it (the fields the rule reads)."""
    return {
        "score": {"objects_in_zone": in_zone, "objects_total": total},
        "sim_time": 100.0,
        "time_limit": 600.0,
        "timed_out": False,
        "collisions": [],
        "refused_requests": [],
        **kw,
    }


def _record(key, task, in_zone, total, status="ok", sim=100.0, phases=None, **kw):
    r = {
        "key": key,
        "scene": key.rsplit("_s", 1)[0],
        "task": task,
        "seed": 0,
        "status": status,
        "reason": "" if status == "ok" else "hung: stopped",
        "objects_in_zone": in_zone,
        "objects_total": total,
        "sim_time": sim,
        "wall_time": 50.0,
        "real_time_factor": sim / 50.0,
        "recoveries": 2,
        "collisions": 0,
        "phases": phases or {},
        **kw,
    }
    r["success"], r["failures"] = res.judge(_log(in_zone, total), r["reason"])
    return r


GRAZE = {
    "start": 12.0,
    "end": 12.1,
    "body_a": "robot",
    "link_a": "gripper_base",
    "body_b": "red_cube",
    "link_b": "",
    "kind": "object",
    "max_depth": 0.00002,
}


def test_the_whole_task_without_a_flaw_succeeds():
    assert res.judge(_log()) == (True, [])
    puzzle = _log(0, 0, score={"puzzle_parts_ok": 2, "puzzle_parts_total": 2})
    assert res.judge(puzzle) == (True, [])
    # a held object set down on the table is a touch, not a collision
    touch = {**GRAZE, "body_a": "blue_cylinder", "link_a": "", "body_b": "table", "kind": "table"}
    assert res.judge(_log(touches=[touch, touch])) == (True, [])


def test_each_flaw_fails_with_its_reason():
    assert res.judge(_log(2, 3)) == (False, ["2/3 objects in zone"])
    # a graze of 0.02 mm is a collision: the rule allows none
    assert res.judge(_log(collisions=[GRAZE])) == (
        False,
        ["1 collision: gripper_base with red_cube"],
    )
    mast = {**GRAZE, "link_a": "lwr_link_4", "body_b": "robot", "link_b": "mast_link"}
    two = res.judge(_log(collisions=[mast, mast, GRAZE]))[1]
    assert two == ["3 collisions: lwr_link_4 with mast_link (2x), gripper_base with red_cube"]
    flat = {"robot_link": "lwr_link_4", "other": "mast", "kind": "robot", "max_depth": 0.01}
    assert res.judge(_log(collisions=[flat]))[1] == ["1 collision: lwr_link_4 with mast"]
    refused = {"time": 3.0, "service": "move_along_joint_path", "reason": "limit " * 40}
    ok, reasons = res.judge(_log(refused_requests=[refused]))
    assert not ok and reasons[0].startswith("refused: move_along_joint_path: limit limit")
    assert len(reasons[0]) < 160
    assert res.judge(_log(timed_out=True)) == (False, ["timed out"])
    parts = _log(0, 0, score={"puzzle_parts_ok": 1, "puzzle_parts_total": 2})
    assert res.judge(parts) == (False, ["1/2 puzzle parts placed"])
    assert res.judge(_log(0, 0)) == (False, ["nothing to place"])


def test_a_run_that_did_not_end_by_itself_fails():
    assert res.judge(_log(), "hung: stopped") == (False, ["hung: stopped"])
    assert res.judge(None) == (False, ["no log"])
    assert res.judge(None, "runner exited with code 1") == (False, ["runner exited with code 1"])
    # every flaw is listed, the harness's reason first
    both = res.judge(_log(1, 3, timed_out=True, collisions=[GRAZE]), "hung: stopped")[1]
    assert both[:3] == ["hung: stopped", "timed out", "1/3 objects in zone"]
    assert both[3].startswith("1 collision") and len(both) == 4
    r = res.failed_record({"key": "a_s0", "scene": "a", "seed": 0}, "job process died")
    assert (r["success"], r["failures"], r["status"]) == (False, ["job process died"], "failed")


def test_phase_names_match_the_message():
    msg = pytest.importorskip("euroc_msgs.msg")
    S = msg.StateMachineStatus
    for value, name in res.PHASES.items():
        assert getattr(S, name.upper()) == value


def test_phase_clock_attributes_time_to_the_earlier_status():
    c = res.PhaseClock()
    assert c.finish(10.0) == {}
    c.update(1.0, 1)  # scan from 1
    c.update(4.0, 2, recoveries=0)  # locate from 4
    c.update(4.5, 5)  # execution
    c.update(3.0, 1)  # stamp backwards: no time, phase changes to scan
    c.update(6.0, 8, recoveries=1, state="retry")
    out = c.finish(10.0)
    assert out == pytest.approx({"scan": 3.0 + 1.5, "locate": 0.5, "recovery": 4.0})
    assert c.recoveries == 1 and c.state == "retry" and c.phase == "recovery"
    assert c.finish(10.0) == out  # finish does not change the clock
    c.update(7.0, 200)
    assert "unknown" in c.finish(8.0)


def test_phase_clock_leaves_out_what_came_after_the_end():
    c = res.PhaseClock()
    c.update(1.0, 1)  # scan
    c.update(5.0, 5)  # execution
    c.update(9.0, 10)  # done, published after the log was saved at 8
    out = c.finish(8.0)
    assert out == pytest.approx({"scan": 4.0, "execution": 3.0})
    assert sum(out.values()) <= 8.0


def test_group_phases():
    assert res.group_phases({}) == {}
    g = res.group_phases(
        {
            "scan": 1,
            "locate": 2,
            "grasp_planning": 3,
            "motion_planning": 4,
            "execution": 5,
            "grip": 6,
            "place": 7,
            "idle": 8,
        }
    )
    assert g == {"scan": 1, "vision": 2, "planning": 7, "execution": 18, "recovery": 0, "other": 8}


def test_injected_refusals_do_not_count_and_the_fired_faults_do():
    injected = {"time": 3.0, "service": "search_ik_solution", "reason": "x", "injected": True}
    own = {"time": 4.0, "service": "set_object_load", "reason": "mass must be within"}
    faults = {"entries": [{"fired": True}, {"fired": False}, {"fired": True}]}
    log = _log(refused_requests=[injected, injected], faults=faults)
    assert res.judge(log) == (True, [])
    r = res.record_from_log(log)
    assert r["refused_requests"] == 0 and r["faults_fired"] == 2
    # every other part of the rule holds: a refusal of the host's own still fails the run
    ok, reasons = res.judge(_log(2, 3, refused_requests=[injected, own], faults=faults))
    assert not ok and reasons == [
        "2/3 objects in zone",
        "refused: set_object_load: mass must be within",
    ]
    assert res.record_from_log(_log(refused_requests=[own]))["faults_fired"] == 0


def test_record_from_log():
    log = _log(2, 3, sim_time=42.5, collisions=[GRAZE] * 4, refused_requests=[{"a": 1}])
    r = res.record_from_log(log)
    assert r["objects_in_zone"] == 2 and r["objects_total"] == 3 and r["sim_time"] == 42.5
    assert r["collisions"] == 4 and r["refused_requests"] == 1
    assert "puzzle_parts_total" not in r
    log["score"].update(puzzle_parts_ok=1, puzzle_parts_total=2)
    assert res.record_from_log(log)["puzzle_parts_total"] == 2
    assert res.record_from_log(None) == {}


def test_agreement_of_the_test_factor_and_factor_1():
    test = [_record("a_s0", 1, 3, 3), _record("b_s0", 2, 3, 3), _record("c_s0", 3, 3, 3)]
    f1 = [_record("a_s0", 1, 3, 3, sim=120.0), _record("b_s0", 2, 2, 3), _record("d_s0", 4, 3, 3)]
    rows = res.agreement(test, f1)
    assert [(a["scene"], a["agree"]) for a in rows] == [("a", True), ("b", False)]
    md = res.agreement_table(rows)
    assert "| `a` | 3/3 | 3/3 | 100.0 / 120.0 | 2.40 | yes |" in md
    assert "| `b` | 3/3 | 2/3 |" in md and md.rstrip().endswith("| no |")


def test_summary_and_markdown():
    records = [
        _record("task1_v1_s0", 1, 3, 3, phases={"scan": 5.0, "execution": 20.0}),
        _record("task1_v2_s0", 1, 1, 3, sim=140.0, collisions=2, causes=["no grasp", "time"]),
        _record("task1_v2_s1", 1, 3, 3, sim=90.0),
        _record("task3_v1_s0", 3, 0, 3, status="failed", causes=["run failed"]),
    ]
    s = {t["task"]: t for t in res.summarize(records)}
    assert s[1]["runs"] == 3 and s[1]["successes"] == 2 and s[1]["success_rate"] == 2 / 3
    assert s[1]["objects_in_zone"] == 7 and s[1]["objects_total"] == 9
    assert (s[1]["collisions"], s[1]["median_sim_time"], s[1]["worst_sim_time"]) == (2, 100, 140)
    assert s[3]["success_rate"] == 0.0
    md = res.markdown(records, "Results: x", "some machine", {"runner": "scripted", "l": [1]})
    assert "Settings: runner `scripted`." in md  # lists and dicts are not settings lines
    runs = [line for line in md.splitlines() if line.startswith("| `task")]
    assert len(runs) == 8  # runs table and phase table
    assert "| `task1_v1_s0` | 3/3 | yes |" in md
    head = "| task | runs | successes | objects in zone | collisions | sim time median (s) |"
    assert head in md
    assert "| 1 | 3 | 2 | 7/9 | 2 | 100.0 | 140.0 | 67 % | no grasp 1, time 1 |" in md
    assert "| 3 | 1 | 0 | 0/3 | 0 | 100.0 | 100.0 | 0 % | run failed 1 |" in md
    assert "| `task1_v1_s0` | 5.0 | 0.0 | 0.0 | 20.0 | 0.0 | 0.0 |" in md
    assert "| `task1_v2_s0` |  |  |  |  |  |  |" in md
    # every run that did not succeed, with the rule's reasons
    assert "## Failures" in md and "- `task3_v1_s0` (run failed): hung: stopped" in md
    assert (
        "- `task1_v2_s0` (no grasp, time): 1/3 objects in zone" in md and "`task1_v2_s1`:" not in md
    )


def test_scenes_table_sums_per_scene_and_keeps_what_did_not_run():
    records = [
        _record("task1_v1_s0", 1, 3, 3, sim=100.0),
        _record("task1_v1_s1", 1, 2, 3, sim=130.0, collisions=1),
        _record("task2_v1_1_s0", 2, 3, 3, sim=110.0),
    ]
    not_run = [{"key": "task1_v1_s2", "scene": "task1_v1"}, {"key": "t4_s0", "scene": "t4"}]
    md = res.scenes_table(records, not_run)
    lines = md.splitlines()
    assert lines[0] == (
        "| scene | runs | successes | objects in zone | collisions | sim time median (s) "
        "| sim time worst (s) |"
    )
    assert lines[2] == "| `t4` | 0 (1 not run) | 0 | 0/0 | 0 |  |  |"
    assert lines[3] == "| `task1_v1` | 2 (1 not run) | 1 | 5/6 | 1 | 115.0 | 130.0 |"
    assert lines[4] == "| `task2_v1_1` | 1 | 1 | 3/3 | 0 | 110.0 | 110.0 |"


def test_csv_and_json(tmp_path):
    records = [_record("task1_v1_s0", 1, 3, 3, phases={"locate": 2.0}), _record("b_s1", None, 0, 1)]
    res.write_csv(records, tmp_path / "r.csv")
    rows = list(csv.DictReader((tmp_path / "r.csv").read_text(encoding="utf-8").splitlines()))
    assert [r["key"] for r in rows] == ["task1_v1_s0", "b_s1"]
    assert rows[0]["phase_vision"] == "2.0" and rows[1]["phase_vision"] == ""
    assert rows[0]["success"] == "True"
    res.write_json(records, tmp_path / "r.json", "m", {"a": 1})
    doc = res.load_json(tmp_path / "r.json")
    assert doc["runs"] == json.loads(json.dumps(records))
    assert [t["task"] for t in doc["tasks"]] == [1, None]


def test_combine_refuses_a_run_in_two_inputs(tmp_path):
    a = {"settings": {"commit": "c1"}, "runs": [_record("x_s0", 1, 1, 1), _record("y_s0", 1, 0, 1)]}
    b = {"runs": [_record("w_s1", 2, 1, 1, commit="c2")]}
    records = res.combine([a, b])
    assert [(r["key"], r["commit"]) for r in records] == [
        ("w_s1", "c2"),
        ("x_s0", "c1"),
        ("y_s0", "c1"),
    ]
    with pytest.raises(ValueError, match="y_s0 appears in two inputs"):
        res.combine([a, {"runs": [_record("y_s0", 1, 1, 1)]}])
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError):
        res.load_json(tmp_path / "bad.json")


def test_machine_line_names_each_machine_once_also_after_a_merge():
    a = "AMD EPYC, 2 cores, 24 GiB, Debian; measured 2026-12-17"
    b = "AMD EPYC, 2 cores, 24 GiB, Debian; measured 2026-12-22"
    merged = {"machine": f"{a}; {b}; {b}"}
    assert res.machine_line([merged, {"machine": b}]) == f"{a}; {b}"
    assert res.machine_line([{"machine": b}, {"machine": a}, {}]) == f"{b}; {a}; ?"
    assert res.machine_line([]) == ""


def _objects(*states):
    """The simulator log's objects: (name, in_zone) pairs."""
    return [{"name": n, "in_zone": z} for n, z in states]


def test_each_object_not_in_its_zone_counts_under_the_frameworks_cause():
    log = _log(1, 4, objects=_objects(("a", True), ("b", False), ("c", False), ("d", False)))
    framework = [
        {"object": "a", "outcome": "placed", "cause": ""},
        {"object": "b", "outcome": "given up", "cause": "no grasp"},
        {"object": "c", "outcome": "placed", "cause": ""},  # counted placed: it was not
    ]
    assert res.failure_causes(log, framework) == ["no grasp", "unknown", "wrong estimate"]
    # the time limit: an object the summary does not name, and the run itself
    log = _log(0, 1, timed_out=True, objects=_objects(("a", False)))
    assert res.failure_causes(log, None) == ["time"]
    log = _log(1, 1, timed_out=True, objects=_objects(("a", True)))
    assert res.failure_causes(log, []) == ["time"]


def test_a_collision_or_a_refusal_is_a_cause_of_the_run_and_a_lost_run_one_of_its_own():
    log = _log(1, 1, objects=_objects(("a", True)), collisions=[{"body_a": "robot"}])
    log["refused_requests"] = [{"service": "x", "reason": "y"}]
    assert res.failure_causes(log, []) == ["collision", "refused"]
    assert res.failure_causes(None, None) == ["run failed"]
    assert res.failure_causes(_log(), None, failure="hung: stopped") == ["run failed"]
    assert res.failed_record({"key": "k"}, "never ran")["causes"] == ["run failed"]
    counts = res.cause_counts([{"causes": ["time", "no grasp"]}, {"causes": ["no grasp"]}, {}])
    assert list(counts.items()) == [("no grasp", 2), ("time", 1)]
