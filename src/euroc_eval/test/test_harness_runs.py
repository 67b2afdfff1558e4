"""The harness end to end (needs ROS: runs inside `make test`, env.sh sourced).

Two short scenes with the scripted runner in two parallel jobs give the table, the
JSON, the CSV, the plots and one GIF; runs that never finish are stopped at the time
limit plus the margin (simulation time) or at the wall cap, and reported with why.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (env.sh)"),
]

TIMEOUT = 240  # wall s for one harness invocation before the test gives up


def _harness(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("ROS_MASTER_URI", None)
    proc = subprocess.run(
        [sys.executable, "-m", "euroc_eval.harness", *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        env=env,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def _png_size(path: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "PNG"
        return im.size


def test_two_scenes_in_parallel(tmp_path):
    out = tmp_path / "run"
    _harness(
        "--scenes", "task1_v1", "task3_v1",
        "--jobs", "2",
        "--runner", "scripted",
        "--real-time-factor", "0",
        "--video", "task1_v1_s0",
        "--out", str(out),
        "--quiet",
    )  # fmt: skip
    doc = json.loads((out / "results.json").read_text())
    runs = {r["key"]: r for r in doc["runs"]}
    assert set(runs) == {"task1_v1_s0", "task3_v1_s0"}
    for key, r in runs.items():
        assert r["status"] == "ok", (key, r.get("reason"))
        assert r["runner"] == "scripted"
        # The scripted runner places nothing: 0 of 3, not a success.
        assert (r["objects_in_zone"], r["objects_total"], r["success"]) == (0, 3, False)
        assert r["sim_time"] > 0 and r["wall_time"] > 0 and r["real_time_factor"] > 0
        assert r["time_limit"] == 600 and r["collisions"] == 0
        assert Path(r["log"]).is_file()
        job = out / key
        for name in ("roscore.log", "sim.log", "runner.log", "job.log", "result.json"):
            assert (job / name).is_file(), name
        assert (job / "ros_home").is_dir()
        # The scripted runner publishes its phases as the state machine will.
        assert r["phases"]["execution"] > 0
        assert sum(r["phases"].values()) <= r["sim_time"] + 1e-6
    assert runs["task1_v1_s0"]["master"] != runs["task3_v1_s0"]["master"]
    assert [t["task"] for t in doc["tasks"]] == [1, 3]
    assert all(t["success_rate"] == 0.0 for t in doc["tasks"])

    md = (out / "results.md").read_text()
    assert "| `task1_v1_s0` | 0/3 | no |" in md and "| `task3_v1_s0` | 0/3 | no |" in md
    assert "| 1 | 1 | 0 | 0/3 | 0 |" in md and "| 3 | 1 | 0 | 0/3 | 0 |" in md
    assert "## Time by phase" in md
    # every run that is not a success is listed with its reason
    failures = md.split("## Failures")[1]
    # the scripted runner prints no summary of the framework: no cause is known
    assert "- `task1_v1_s0` (unknown, unknown, unknown): 0/3 objects in zone" in failures
    assert "- `task3_v1_s0` (unknown, unknown, unknown): 0/3 objects in zone" in failures
    phase_rows = [ln for ln in md.split("## Time by phase")[1].splitlines() if ln.startswith("| `")]
    assert len(phase_rows) == 2 and all("|  |" not in line for line in phase_rows)

    rows = list(csv.DictReader((out / "results.csv").read_text(encoding="utf-8").splitlines()))
    assert sorted(r["key"] for r in rows) == ["task1_v1_s0", "task3_v1_s0"]
    assert {r["objects_total"] for r in rows} == {"3"}

    for name in ("success_per_task.png", "time_per_object.png", "time_by_phase.png"):
        w, h = _png_size(out / name)
        assert w > 100 and h > 100

    gifs = sorted(out.rglob("*.gif"))
    assert gifs == [out / "task1_v1_s0" / "task1_v1_s0.gif"]
    assert runs["task1_v1_s0"]["gif"] == str(gifs[0]) and runs["task3_v1_s0"]["gif"] is None
    from PIL import Image

    with Image.open(gifs[0]) as im:
        assert im.n_frames >= 2 and im.size == (320, 240)

    # A merge of this run alone reproduces its table.
    merged = tmp_path / "merged"
    proc = subprocess.run(
        [sys.executable, "-m", "euroc_eval.harness", "merge", str(merged), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    again = json.loads((merged / "results.json").read_text())
    assert [r["key"] for r in again["runs"]] == ["task1_v1_s0", "task3_v1_s0"]
    assert "| `task3_v1_s0` | 0/3 | no |" in (merged / "results.md").read_text()


def _scene(folder: Path, name: str, time_limit: float) -> None:
    from euroc_sim.scenes import BUILTIN_SCENE_DIR

    raw = yaml.safe_load((BUILTIN_SCENE_DIR / "task1_v1.yml").read_text())
    raw["includes"] = [os.path.relpath(BUILTIN_SCENE_DIR / inc, folder) for inc in raw["includes"]]
    raw["public_description"].update(task_name=name, time_limit=time_limit)
    (folder / f"{name}.yml").write_text(yaml.safe_dump(raw))


def test_hung_runs_are_stopped_and_reported(tmp_path):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    _scene(scenes, "task1_short", 5.0)  # stopped at 5 + 2 s of simulation time
    _scene(scenes, "task1_long", 300.0)  # stopped by the wall cap
    out = tmp_path / "run"
    _harness(
        "--scene-dirs", str(scenes),
        "--runner", "sleep",
        "--jobs", "2",
        "--margin", "2",
        "--wall-cap", "20",
        "--out", str(out),
        "--quiet",
    )  # fmt: skip
    runs = {r["key"]: r for r in json.loads((out / "results.json").read_text())["runs"]}
    assert set(runs) == {"task1_short_s0", "task1_long_s0"}
    short, long = runs["task1_short_s0"], runs["task1_long_s0"]
    for r in (short, long):
        assert r["status"] == "failed" and r["success"] is False
        assert r["reason"].startswith("hung:")
        # The harness saved the log after stopping the runner: the score is there.
        assert (r["objects_in_zone"], r["objects_total"]) == (0, 3)
    assert "time limit 5 s + margin 2 s" in short["reason"]
    assert short["sim_time"] >= 7.0
    assert "wall time (cap 20 s)" in long["reason"]
    assert long["sim_time"] < 300.0
    md = (out / "results.md").read_text()
    assert "## Failures" in md
    assert "- `task1_short_s0` (run failed): hung:" in md
    assert "- `task1_long_s0` (run failed): hung:" in md
    assert "| `task1_short_s0` | 0/3 | no |" in md and "| failed |" in md


def test_launch_runner(tmp_path):
    fixtures = Path(__file__).parent / "fixtures" / "launch"
    out = tmp_path / "run"
    _harness(
        "--scenes", "task1_v1", "task3_v1",
        "--runner", "launch",
        "--launch-dir", str(fixtures),
        "--jobs", "2",
        "--out", str(out),
        "--quiet",
    )  # fmt: skip
    runs = {r["key"]: r for r in json.loads((out / "results.json").read_text())["runs"]}
    ok, missing = runs["task1_v1_s0"], runs["task3_v1_s0"]
    assert ok["runner"] == "launch" and ok["status"] == "ok", ok.get("reason")
    assert "notes" not in ok  # the harness's simulator (evaluation:=true), not the file's
    assert (ok["objects_in_zone"], ok["objects_total"]) == (0, 3)
    assert ok["phases"]["execution"] > 0
    assert missing["status"] == "failed"
    assert "there is no" in missing["reason"] and "task3.launch" in missing["reason"]


def test_failed_runner_is_reported_with_its_error(tmp_path):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    _scene(scenes, "task1_instant", 0.001)  # over before the first motion: refused
    out = tmp_path / "run"
    _harness("--scene-dirs", str(scenes), "--runner", "scripted", "--out", str(out), "--quiet")
    (r,) = json.loads((out / "results.json").read_text())["runs"]
    assert r["status"] == "failed" and not r["success"]
    assert r["reason"].startswith("runner exited with code 1: [scripted] failed:")
    assert "time limit" in r["reason"]
    assert r["objects_total"] == 3  # the harness saved the log the runner did not
