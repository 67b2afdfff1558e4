"""What a Ray job takes along and brings back, without Ray or ROS: the scene file of a
scene that is not built in, and the job's files landed in the results folder here."""

from __future__ import annotations

import json

from euroc_eval import ray_jobs, suite


def test_only_a_scene_that_is_not_built_in_travels(tmp_path):
    variants = suite.write_variants(tmp_path / "variants")
    spec = {"scene": "task3_v1_var5", "scene_dirs": [str(variants)]}
    files = ray_jobs.scene_files(spec)
    assert files == {"task3_v1_var5.yml": (variants / "task3_v1_var5.yml").read_text()}
    assert ray_jobs.scene_files({"scene": "task3_v1", "scene_dirs": [str(variants)]}) == {}
    assert ray_jobs.scene_files({"scene": "task3_v1", "scene_dirs": []}) == {}


def test_what_comes_back_lands_in_the_job_folder(tmp_path):
    remote = "/tmp/euroc_task1_v1_s0_x/task1_v1_s0"
    record = {
        "key": "task1_v1_s0",
        "status": "ok",
        "job_dir": remote,
        "log": f"{remote}/log/euroc_c2s1_task1_v1.json",
        "gif": None,
    }
    returned = {
        "record": record,
        "host": "worker-1",
        "files": {
            "log/euroc_c2s1_task1_v1.json": b'{"score": {}}',
            "job.log": b"ran\n",
            "../escape.txt": b"never written",
        },
    }
    spec = {"key": "task1_v1_s0", "job_dir": str(tmp_path / "out" / "task1_v1_s0")}
    landed = ray_jobs.land(spec, returned)
    job_dir = tmp_path / "out" / "task1_v1_s0"
    assert landed["job_dir"] == str(job_dir) and landed["worker"] == "worker-1"
    assert landed["log"] == str(job_dir / "log" / "euroc_c2s1_task1_v1.json")
    assert (job_dir / "log" / "euroc_c2s1_task1_v1.json").read_bytes() == b'{"score": {}}'
    assert (job_dir / "job.log").read_text() == "ran\n"
    assert not (tmp_path / "out" / "escape.txt").exists()
    assert json.loads((job_dir / "result.json").read_text()) == landed
    assert json.loads((job_dir / "spec.json").read_text()) == spec
