"""The Ray integration test (needs ROS and ray): harness jobs through a local Ray instance
give the records they give here.

Two short jobs with the scripted runner (its short path over the table and back) run as
Ray tasks on a local instance of 2 CPUs: task1_v1, and a variant whose scene file travels
with its job. Then task1_v1 runs here, as `bench scenes` runs it without --ray; both
records must agree: the same seed, the same score, the same verdict.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from euroc_eval import harness, suite
from euroc_eval.jobs import make_jobs

pytestmark = [
    pytest.mark.integration,
    pytest.mark.ray_integration,
    pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (env.sh)"),
]
ray = pytest.importorskip("ray")

SAME = (
    "scene",
    "seed",
    "status",
    "success",
    "failures",
    "objects_in_zone",
    "objects_total",
    "collisions",
    "refused_requests",
)


def test_a_scene_run_here_and_through_ray_gives_the_same_record(tmp_path):
    from euroc_eval.ray_jobs import run_jobs_ray

    variants = suite.write_variants(tmp_path / "variants")
    argv = ["--runner", "scripted", "--wall-cap", "150", "--scene-dirs", str(variants)]
    args = harness.build_parser().parse_args(argv)
    jobs = make_jobs(["task1_v1", "task3_v1_var5"])
    through_ray = harness.make_specs(jobs, args, tmp_path / "ray")
    here = harness.make_specs(jobs[:1], args, tmp_path / "here")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_jobs_ray(through_ray, None, cpus=1, quiet=True)
    finally:
        ray.shutdown()
    (local,) = harness.run_jobs(here, 1, quiet=True)

    assert [r["key"] for r in remote] == ["task1_v1_s0", "task3_v1_var5_s0"]
    for r in remote:
        assert r["status"] == "ok", r.get("reason")
        # the scripted runner places nothing: 0 of 3, failed by the rule with that reason
        assert (r["objects_in_zone"], r["objects_total"]) == (0, 3)
        assert r["failures"][0] == "0/3 objects in zone"
        # its files came back into the job's folder here, the record points at them
        job_dir = tmp_path / "ray" / r["key"]
        assert r["job_dir"] == str(job_dir) and r["worker"]
        for name in ("result.json", "job.log", "runner.log", "sim.log", "spec.json"):
            assert (job_dir / name).is_file(), name
        assert Path(r["log"]).is_file() and Path(r["log"]).parent == job_dir / "log"
    assert local["status"] == "ok", local.get("reason")
    assert {k: remote[0][k] for k in SAME} == {k: local[k] for k in SAME}
    assert remote[0]["master"] != local["master"]  # each job had a ROS master of its own
