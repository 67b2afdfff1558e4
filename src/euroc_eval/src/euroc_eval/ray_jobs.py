"""Harness jobs on a Ray cluster (`--ray ADDRESS`): each job is the same process as here,
`python -m euroc_eval.run_job` with a ROS master of its own, started by a Ray task on a
worker in a folder of the worker's; its record and its files come back to the driver,
which writes them into the job's folder of the results, as a local job leaves them.

Every worker needs the checkout at the same path, built, with `source env.sh` done
before `EUROC_LOOPBACK_ONLY=0 ray start` (the task starts the job with the worker's Python
and environment). Ray's processes listen on the machine's address, a cluster spans
machines and even a local instance reaches its GCS there, so env.sh's loopback preload
must leave them alone: with EUROC_LOOPBACK_ONLY=0 it does (it reads the variable at every
bind), and importing this module sets it so for this process and the Ray processes it
starts. Each job's ROS processes get the preload back from its RosSession.
A scene file that is not built in (the suite's variants, `--scene-dirs`) travels with
its job, so it must be self-contained (variants are: their includes are flattened).
Ray is imported only here, and this module only with --ray.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

from euroc_common import loopback
from euroc_eval import results as res

os.environ[loopback.FLAG] = "0"  # Ray's processes listen beyond loopback (see above)

# What a job folder holds that comes back (the frames of a video stay on the worker).
RETURNED = ("*.log", "result.json", "progress.json", "log/*.json", "*.gif")


def connect(address: str) -> None:
    """`local`: a Ray instance of this machine (started unless one runs already);
    otherwise the cluster at host:port. Nothing when this process is connected already."""
    import ray

    if ray.is_initialized():
        return
    if address == "local":
        ray.init(include_dashboard=False)
    else:
        ray.init(address=address)


def scene_files(spec: dict) -> dict[str, str]:
    """The file of the spec's scene when it comes from one of its scene_dirs (not built in):
    {file name: text}; empty for a built-in scene."""
    if not spec.get("scene_dirs"):
        return {}
    from euroc_sim.scenes import BUILTIN_SCENE_DIR, SceneLibrary

    try:
        path = SceneLibrary(spec["scene_dirs"]).path(spec["scene"])
    except Exception:  # noqa: BLE001 - an unknown scene: the job reports it itself
        return {}
    if path.parent.resolve() == BUILTIN_SCENE_DIR.resolve():
        return {}
    return {path.name: path.read_text(encoding="utf-8")}


def run_remote(spec: dict, scenes: dict[str, str], outer_slack: float) -> dict:
    """On a worker: the job in a fresh folder of the worker's, its scene file (if any)
    beside it; returns {record, files: {relative path: bytes}, host}. The job process is
    killed when it outlives its wall cap by `outer_slack`."""
    from euroc_eval.harness import finish_job, start_job

    work = Path(tempfile.mkdtemp(prefix=f"euroc_{spec['key']}_"))
    try:
        local = {**spec, "job_dir": str(work / spec["key"])}
        if scenes:
            folder = work / "scenes"
            folder.mkdir()
            for name, text in scenes.items():
                (folder / name).write_text(text, encoding="utf-8")
            local["scene_dirs"] = [str(folder)]
        proc, out = start_job(local)
        overdue = False
        try:
            proc.wait(spec["wall_cap"] + outer_slack)
        except subprocess.TimeoutExpired:
            overdue = True
        finally:  # also when the task is cancelled: the job process goes with it
            record = finish_job(local, proc, out, overdue)
        job_dir = Path(local["job_dir"])
        files = {
            str(p.relative_to(job_dir)): p.read_bytes()
            for pattern in RETURNED
            for p in job_dir.glob(pattern)
            if p.is_file()
        }
        return {"record": record, "files": files, "host": socket.gethostname()}
    finally:
        shutil.rmtree(work, ignore_errors=True)


def land(spec: dict, returned: dict) -> dict:
    """Writes what a remote job returned into the spec's job folder; returns its record
    with the paths of this machine (job_dir, log, gif) and the worker's host."""
    job_dir = Path(spec["job_dir"])
    job_dir.mkdir(parents=True, exist_ok=True)
    (job_dir / "spec.json").write_text(json.dumps(spec, indent=2) + "\n", encoding="utf-8")
    for rel, data in returned["files"].items():
        path = (job_dir / rel).resolve()
        if job_dir.resolve() not in path.parents:
            continue  # only into the job's folder
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    record = dict(returned["record"])
    remote_dir = Path(record.get("job_dir") or "/nonexistent")
    record["job_dir"] = str(job_dir)
    for field in ("log", "gif"):
        path = Path(record.get(field) or "")
        if remote_dir in path.parents:
            record[field] = str(job_dir / path.relative_to(remote_dir))
    record["worker"] = returned.get("host", "")
    (job_dir / "result.json").write_text(
        json.dumps(record, indent=2, default=str) + "\n", encoding="utf-8"
    )
    return record


def run_jobs_ray(
    specs: list[dict], address: str | None, cpus: float = 2.0, quiet: bool = False
) -> list[dict]:
    """Runs the job specs as Ray tasks (each reserving `cpus`; Ray decides how many run at
    once) and returns their records in order. `address` None: the Ray instance this
    process is connected to."""
    import ray

    from euroc_eval.harness import OUTER_SLACK, Progress

    if address:
        connect(address)
    task = ray.remote(num_cpus=cpus, max_retries=0)(run_remote)
    refs = {task.remote(s, scene_files(s), OUTER_SLACK): s for s in specs}
    pending, done = list(refs), {}
    progress = Progress(len(specs))
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=2.0)
            for ref in ready:
                spec = refs[ref]
                try:
                    done[spec["key"]] = land(spec, ray.get(ref))
                except Exception as exc:  # noqa: BLE001 - a lost worker fails its run only
                    done[spec["key"]] = res.failed_record(spec, f"ray task failed: {exc}")
            if not quiet:
                failed = sum(1 for r in done.values() if r.get("status") != "ok")
                progress.show(len(done), failed, {})
    finally:
        for ref in pending:  # interrupted: the tasks stop their jobs
            ray.cancel(ref)
        if not quiet:
            progress.close()
    return [done[s["key"]] for s in specs]
