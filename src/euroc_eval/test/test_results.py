"""Run records: the phase clock, log fields, success, tables, CSV, JSON, merge."""

import csv
import json

import pytest

from euroc_eval import results as res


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
    r["success"] = res.is_success(r)
    return r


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


def test_record_from_log():
    log = {
        "score": {"objects_in_zone": 2, "objects_total": 3},
        "sim_time": 42.5,
        "time_limit": 600,
        "timed_out": False,
        "collisions": {"count": 4, "events": []},
        "refused_requests": [{"a": 1}],
    }
    r = res.record_from_log(log)
    assert r["objects_in_zone"] == 2 and r["objects_total"] == 3
    assert r["collisions"] == 4 and r["refused_requests"] == 1
    assert "puzzle_parts_total" not in r
    log["score"].update(puzzle_parts_ok=1, puzzle_parts_total=2)
    assert res.record_from_log(log)["puzzle_parts_total"] == 2
    assert res.record_from_log(None) == {}


def test_success():
    assert _record("a_s0", 1, 3, 3)["success"]
    assert not _record("a_s0", 1, 2, 3)["success"]
    assert not _record("a_s0", 1, 3, 3, status="failed")["success"]
    assert not _record("a_s0", 1, 0, 0)["success"]
    assert not _record("a_s0", 5, 0, 0, puzzle_parts_ok=1, puzzle_parts_total=2)["success"]
    assert _record("a_s0", 5, 0, 0, puzzle_parts_ok=2, puzzle_parts_total=2)["success"]
    # every object in its zone, but the robot hit something it did not hold, or late
    assert not _record("a_s0", 1, 3, 3, collisions=1)["success"]
    assert not _record("a_s0", 1, 3, 3, timed_out=True)["success"]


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
        _record("task1_v2_s0", 1, 1, 3),
        _record("task3_v1_s0", 3, 0, 3, status="failed"),
    ]
    s = {t["task"]: t for t in res.summarize(records)}
    assert s[1]["runs"] == 2 and s[1]["successes"] == 1 and s[1]["success_rate"] == 0.5
    assert s[3]["success_rate"] == 0.0 and s[1]["objects_in_zone"] == 4
    md = res.markdown(records, "Results: x", "some machine", {"runner": "scripted"})
    runs = [line for line in md.splitlines() if line.startswith("| `task")]
    assert len(runs) == 6  # runs table and phase table
    assert "| `task1_v1_s0` | 3/3 | yes |" in md
    assert "| 1 | 2 | 1 | 50 % | 4/3 |" not in md  # objects are summed per task
    assert "| 1 | 2 | 1 | 50 % | 4/6 |" in md
    assert "| 3 | 1 | 0 | 0 % | 0/3 |" in md
    assert "| `task1_v1_s0` | 5.0 | 0.0 | 0.0 | 20.0 | 0.0 | 0.0 |" in md
    assert "| `task1_v2_s0` |  |  |  |  |  |  |" in md
    assert "## Failures" in md and "`task3_v1_s0`: hung: stopped" in md


def test_csv_and_json(tmp_path):
    records = [_record("task1_v1_s0", 1, 3, 3, phases={"locate": 2.0}), _record("b_s1", None, 0, 1)]
    res.write_csv(records, tmp_path / "r.csv")
    rows = list(csv.DictReader(open(tmp_path / "r.csv", encoding="utf-8")))
    assert [r["key"] for r in rows] == ["task1_v1_s0", "b_s1"]
    assert rows[0]["phase_vision"] == "2.0" and rows[1]["phase_vision"] == ""
    assert rows[0]["success"] == "True"
    res.write_json(records, tmp_path / "r.json", "m", {"a": 1})
    doc = res.load_json(tmp_path / "r.json")
    assert doc["runs"] == json.loads(json.dumps(records))
    assert [t["task"] for t in doc["tasks"]] == [1, None]


def test_merge(tmp_path):
    a = {"runs": [_record("x_s0", 1, 1, 1), _record("y_s0", 1, 0, 1)]}
    b = {"runs": [_record("w_s1", 2, 1, 1), _record("y_s0", 1, 1, 1)]}
    records, warnings = res.merge([a, b])
    assert [r["key"] for r in records] == ["w_s1", "x_s0", "y_s0"]
    assert records[2]["objects_in_zone"] == 1 and len(warnings) == 1
    # a record judged by an older rule (collisions did not count) is judged again
    old = {**_record("z_s0", 1, 1, 1, collisions=2), "success": True}
    assert not res.merge([{"runs": [old]}])[0][0]["success"]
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
