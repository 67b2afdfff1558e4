"""The harness's command line and outputs without ROS: scene selection, specs and
their watchdog caps, outputs from records, merge."""

import json

import pytest

from euroc_eval import harness
from euroc_eval import results as res
from euroc_eval.jobs import make_jobs


def _rec(key, task, in_zone, total, status="ok"):
    reason = "" if status == "ok" else "hung: stopped"
    log = {"score": {"objects_in_zone": in_zone, "objects_total": total}}
    success, failures = res.judge(log, reason)
    return {
        "key": key,
        "scene": key.rsplit("_s", 1)[0],
        "task": task,
        "seed": 0,
        "status": status,
        "success": success,
        "failures": failures,
        "reason": reason,
        "objects_in_zone": in_zone,
        "objects_total": total,
        "sim_time": 80.0,
        "wall_time": 40.0,
        "real_time_factor": 2.0,
        "phases": {"scan": 10.0, "execution": 50.0},
        "gif": None,
    }


def test_scene_selection(tmp_path):
    default = harness.select_scenes(None, [])
    assert "task1_v1" in default and "task4_v3_3" in default
    assert not any(s.startswith(("task5", "task6")) for s in default)
    assert harness.select_scenes(["task6_v1", "task1_v1"], []) == ["task6_v1", "task1_v1"]
    # a typo or a comma-separated list is refused before any run starts
    with pytest.raises(ValueError, match="unknown scene.*'task1_v9'"):
        harness.select_scenes(["task1_v1", "task1_v9"], [])
    with pytest.raises(ValueError, match="separate them by spaces"):
        harness.select_scenes(["task1_v1,task1_v2"], [])
    # --scene-dirs: the scenes of those folders only (not the built-in ones).
    (tmp_path / "mine_a.yml").write_text("x: 1\n")
    (tmp_path / "task1_v1.yml").write_text("x: 1\n")  # shadows the built-in one
    (tmp_path / "notes.txt").write_text("")
    assert harness.select_scenes(None, [str(tmp_path)]) == ["mine_a", "task1_v1"]


def test_specs_and_watchdog_caps(tmp_path):
    parser = harness.build_parser()
    args = parser.parse_args(["--scenes", "task1_v1", "task3_v1", "--video", "task3_v1_s0"])
    specs = harness.make_specs(make_jobs(["task1_v1", "task3_v1"]), args, tmp_path)
    assert [s["key"] for s in specs] == ["task1_v1_s0", "task3_v1_s0"]
    assert [s["video"] for s in specs] == [False, True]
    assert specs[0]["job_dir"] == str(tmp_path / "task1_v1_s0")
    # Factor 0 (idle runs at real time): the cap scales with limit + margin in seconds.
    assert specs[0]["wall_cap"] == pytest.approx(60 + 2 * (600 + 30))
    fast = parser.parse_args(["--real-time-factor", "4", "--margin", "10", "--video"])
    spec = harness.make_specs(make_jobs(["task1_v1"]), fast, tmp_path)[0]
    assert spec["wall_cap"] == pytest.approx(60 + 2 * 610 / 4) and spec["video"]
    capped = parser.parse_args(["--wall-cap", "12"])
    assert harness.make_specs(make_jobs(["task1_v1"]), capped, tmp_path)[0]["wall_cap"] == 12


def test_a_fault_schedule_goes_to_every_run_and_a_bad_one_to_none(tmp_path, capsys):
    schedule = tmp_path / "f.yml"
    schedule.write_text("faults: [{kind: calibration_scale, factor: 2}]\n", encoding="utf-8")
    args = harness.build_parser().parse_args(["--faults", str(schedule)])
    specs = harness.make_specs(make_jobs(["task1_v1", "task3_v1"]), args, tmp_path)
    assert [s["faults"] for s in specs] == [str(schedule)] * 2
    plain = harness.build_parser().parse_args([])
    assert harness.make_specs(make_jobs(["task1_v1"]), plain, tmp_path)[0]["faults"] == ""
    schedule.write_text("faults: [{kind: slip}]\n", encoding="utf-8")
    assert harness.main(["--scenes", "task1_v1", "--faults", str(schedule)]) == 2
    assert "[faults[0].duration]: missing" in capsys.readouterr().err


def test_a_kill_goes_to_every_run_and_a_malformed_one_is_refused(tmp_path, capsys):
    args = harness.build_parser().parse_args(["--kill", "/euroc_vision@60"])
    specs = harness.make_specs(make_jobs(["task1_v1"]), args, tmp_path)
    assert specs[0]["kill"] == "/euroc_vision@60"
    with pytest.raises(SystemExit):
        harness.build_parser().parse_args(["--kill", "euroc_vision"])
    assert "NODE@SECONDS" in capsys.readouterr().err


def test_a_due_kill_is_done_once_and_recorded(monkeypatch):
    from euroc_eval import run_job
    from euroc_eval.node_kill import Kill

    killed = []
    monkeypatch.setattr(run_job, "kill_node", lambda node: killed.append(node) or 42)
    record = {}
    kill = Kill.parse("/euroc_motion@10")
    assert run_job._kill_when_due(kill, 9.9, record) is kill and killed == []
    assert run_job._kill_when_due(kill, 10.2, record) is None
    assert killed == ["/euroc_motion"]
    assert record["kill"] == "killed /euroc_motion (pid 42) at 10.2 s"


def test_bad_arguments(capsys):
    assert harness.main(["--scenes", "task1_v1", "--repeat", "0"]) == 2
    assert harness.main(["--shard", "3/2", "--scenes", "task1_v1"]) == 2
    assert "shard" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        harness.main(["--runner", "nonsense"])


def test_outputs_and_merge(tmp_path, capsys):
    a = [_rec("task1_v1_s0", 1, 3, 3), _rec("task2_v1_1_s0", 2, 0, 3, status="failed")]
    b = [_rec("task3_v1_s0", 3, 1, 3)]
    for name, records in (("a", a), ("b", b)):
        settings = {"commit": "c1"}
        md = harness.write_outputs(records, tmp_path / name, f"shard {name}", "m-" + name, settings)
        assert md.is_file()
        for f in ("results.json", "results.csv", "success_per_task.png", "time_by_phase.png"):
            assert (tmp_path / name / f).is_file(), f
    out = tmp_path / "merged"
    assert harness.main(["merge", str(out), str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert [r["key"] for r in doc["runs"]] == ["task1_v1_s0", "task2_v1_1_s0", "task3_v1_s0"]
    assert doc["machine"] == "m-a; m-b"
    assert doc["settings"]["commit"] == "c1"
    assert [r["commit"] for r in doc["runs"]] == ["c1", "c1", "c1"]
    md = (out / "results.md").read_text()
    assert "| ok | c1 |" in md
    assert [(t["task"], t["successes"]) for t in doc["tasks"]] == [(1, 1), (2, 0), (3, 0)]
    assert "- `task2_v1_1_s0`: hung: stopped; 0/3 objects in zone" in md
    assert "- `task3_v1_s0`: 1/3 objects in zone" in md
    assert harness.main(["merge", str(out), str(tmp_path / "missing")]) == 2
    # the same run in two inputs: refused, not silently replaced
    assert harness.main(["merge", str(out), str(tmp_path / "a"), str(tmp_path / "a")]) == 2
    assert "appears in two inputs" in capsys.readouterr().err


def test_merge_refuses_shards_at_different_commits(tmp_path, capsys):
    for name, key, commit in (("a", "task1_v1_s0", "c1"), ("b", "task3_v1_s0", "c2")):
        records = [_rec(key, int(key[4]), 3, 3)]
        harness.write_outputs(records, tmp_path / name, name, "m", {"commit": commit})
    out = tmp_path / "merged"
    assert harness.main(["merge", str(out), str(tmp_path / "a"), str(tmp_path / "b")]) == 2
    assert "different commits: c1, c2" in capsys.readouterr().err
    assert not out.exists()


def test_the_commit_of_the_code_that_ran():
    c = harness.code_commit()
    if (harness.REPO / ".git").exists():  # a checkout: its HEAD, perhaps "+changes"
        assert len(c.split("+")[0]) >= 7 and c.split("+")[1:] in ([], ["changes"])
    else:
        assert c == "?"


def test_agree_compares_the_same_scenes_at_two_factors(tmp_path, capsys):
    test = [_rec("task1_v1_s0", 1, 3, 3), _rec("task3_v1_s0", 3, 3, 3)]
    f1 = [_rec("task1_v1_s0", 1, 3, 3)]
    for name, records in (("test", test), ("f1", f1)):
        harness.write_outputs(records, tmp_path / name, name, "m", {"commit": "c"})
    argv = ["agree", "--test", str(tmp_path / "test"), "--factor1", str(tmp_path / "f1")]
    assert harness.main(argv) == 0
    assert "1 of 1 scenes agree" in capsys.readouterr().out
    # one object fewer at factor 1: they disagree
    harness.write_outputs([_rec("task1_v1_s0", 1, 2, 3)], tmp_path / "f1", "f1", "m", {})
    assert harness.main(argv) == 1
    assert "0 of 1 scenes agree" in capsys.readouterr().out
    # nothing run both ways, or no results at all: a usage error
    harness.write_outputs([_rec("task2_v1_1_s0", 2, 3, 3)], tmp_path / "f1", "f1", "m", {})
    assert harness.main(argv) == 2
    assert harness.main(["agree", "--test", str(tmp_path / "none"), "--factor1", "x"]) == 2
