"""One harness job in a process of its own: `python -m euroc_eval.run_job SPEC.json`.

The job starts a ROS master of its own (RosSession: free port on loopback, ROS_HOME
and every log in the job's folder), the simulator with evaluation:=true (and the
overview recorder when a video is wanted), then its runner; it watches /clock and
/euroc_state_machine/status, writes `progress.json` about once a second, and stops a
runner that is still going at the scene's time limit plus a margin in simulation time,
or at a wall-clock cap. It writes `result.json` (one run record) and exits 0 — also for
a failed run: the record says why.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from euroc_eval.node_kill import Kill, KillError, kill_node
from euroc_eval.results import (
    PhaseClock,
    failed_record,
    failure_causes,
    judge,
    record_from_log,
)
from euroc_eval.session import LAUNCH, RosSession, stop_group
from euroc_state_machine.scheduler import read_summary_line

RUNNERS = ("auto", "scripted", "launch", "sleep")
POLL = 0.2  # wall seconds between two looks at the runner and the clock


def task_launch_file(task: int | None, launch_dir=None) -> Path | None:
    """launch/task<N>.launch (or in `launch_dir`) when it exists."""
    if task is None:
        return None
    path = Path(launch_dir or LAUNCH) / f"task{task}.launch"
    return path if path.is_file() else None


def resolve_runner(runner: str, task: int | None, launch_dir=None) -> str:
    """`auto` is `launch` when launch/task<N>.launch exists, else `scripted`."""
    if runner == "auto":
        return "launch" if task_launch_file(task, launch_dir) else "scripted"
    return runner


def launch_args(path: Path, _seen: frozenset = frozenset()) -> set[str]:
    """The names of the arguments a launch file takes: its top-level <arg>s and those of
    the files it includes with pass_all_args="true" (`$(dirname)` resolved), as roslaunch
    hands a command-line argument on to them."""
    path = Path(path).resolve()
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return set()
    names = {a.get("name") for a in root.findall("arg") if a.get("name")}
    for inc in root.findall("include"):
        target = (inc.get("file") or "").replace("$(dirname)", str(path.parent))
        if inc.get("pass_all_args") == "true" and "$(" not in target and path not in _seen:
            names |= launch_args(Path(target), _seen | {path})
    return names


def _write_atomic(path: Path, doc: dict) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _newest_log(folder: Path) -> Path | None:
    logs = sorted(folder.glob("*.json"), key=lambda p: p.stat().st_mtime)
    return logs[-1] if logs else None


def _last_line(path: Path) -> str:
    """The last non-empty line of a log (what went wrong, usually), or where to look."""
    try:
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines()]
    except OSError:
        return f"see {path}"
    lines = [ln for ln in lines if ln]
    return (lines[-1][:300] + f" (see {path})") if lines else f"see {path}"


def _read_text(path: Path) -> str:
    """A log's text ("" when it cannot be read: the record then has no summary)."""
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _stop(proc: subprocess.Popen, grace: float = 5.0) -> None:
    stop_group(proc, ((signal.SIGINT, grace), (signal.SIGKILL, grace)))


class Watch:
    """The job's view of the run: the last /clock and the phase clock (thread-safe)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.clock = 0.0
        self.phases = PhaseClock()
        self.statuses = 0

    def on_clock(self, msg) -> None:
        with self.lock:
            self.clock = max(self.clock, msg.clock.to_sec())

    def on_status(self, msg) -> None:
        with self.lock:
            stamp = msg.header.stamp.to_sec() or self.clock
            self.phases.update(stamp, msg.phase, msg.recoveries_used, msg.state)
            self.statuses += 1

    def snapshot(self) -> dict:
        with self.lock:
            return {
                "sim_time": self.clock,
                "phase": self.phases.phase,
                "state": self.phases.state,
                "statuses": self.statuses,
            }


@dataclass(frozen=True)
class _Plan:
    """What a job runs, from its spec and its scene: the folders, the limits that stop a
    hung runner, the runner and whether the job starts the simulator itself."""

    job_dir: Path
    log_dir: Path
    frames: Path
    scene_dirs: list
    time_limit: float
    zones: dict
    margin: float
    rtf: float
    wall_cap: float
    record_video: bool
    runner: str
    launch_file: Path | None
    declared: set
    own_sim: bool


def _new_record(spec: dict, job_dir: Path, launch_dir) -> dict:
    """The record of a run that has not succeeded (yet): status failed, no reason."""
    return {
        "key": spec["key"],
        "scene": spec["scene"],
        "task": spec.get("task"),
        "seed": spec["seed"],
        "repeat": spec.get("repeat", 0),
        "runner": resolve_runner(spec.get("runner", "auto"), spec.get("task"), launch_dir),
        "status": "failed",
        "reason": "",
        "job_dir": str(job_dir),
        "phases": {},
        "recoveries": None,
        "gif": None,
    }


def _plan(spec: dict, record: dict, job_dir: Path, launch_dir) -> _Plan | None:
    """The job's plan, or None when it cannot run (a scene that does not load, a launch
    runner without its launch file): then `record` says why."""
    log_dir, frames = job_dir / "log", job_dir / "frames"
    from euroc_sim.scenes import SceneLibrary

    scene_dirs = [d for d in spec.get("scene_dirs", []) if d]
    try:
        scene = SceneLibrary(scene_dirs).load(spec["scene"])
    except Exception as exc:  # noqa: BLE001 - a bad scene is a failed run, not a crash
        record["reason"] = f"scene {spec['scene']!r} does not load: {exc}"
        return None
    time_limit = float(scene.description.time_limit)
    zones = scene.public.get("target_zones") or {}
    record["time_limit"] = time_limit
    margin = float(spec.get("margin", 30.0))
    rtf = float(spec.get("real_time_factor", 0.0))
    wall_cap = spec.get("wall_cap") or 60.0 + 2.0 * (time_limit + margin) / (rtf if rtf > 0 else 1)
    record_video = bool(spec.get("video", False))

    runner = record["runner"]
    launch_file = task_launch_file(spec.get("task"), launch_dir) if runner == "launch" else None
    if runner == "launch" and launch_file is None:
        where = Path(launch_dir or LAUNCH) / f"task{spec.get('task')}.launch"
        record["reason"] = f"runner 'launch': there is no {where}"
        return None
    declared = launch_args(launch_file) if launch_file else set()
    own_sim = runner != "launch" or "sim" in declared
    return _Plan(
        job_dir=job_dir,
        log_dir=log_dir,
        frames=frames,
        scene_dirs=scene_dirs,
        time_limit=time_limit,
        zones=zones,
        margin=margin,
        rtf=rtf,
        wall_cap=wall_cap,
        record_video=record_video,
        runner=runner,
        launch_file=launch_file,
        declared=declared,
        own_sim=own_sim,
    )


def _start_sim(session: RosSession, spec: dict, record: dict, plan: _Plan) -> dict:
    """Starts the simulator unless the task launch file does; returns the arguments that
    the simulator and the runner share."""
    common = {"seed": spec["seed"], "real_time_factor": plan.rtf, "log_dir": plan.log_dir}
    if plan.scene_dirs:
        common["scene_dirs"] = ":".join(plan.scene_dirs)
    if spec.get("faults"):
        common["faults"] = spec["faults"]
    if plan.own_sim:
        extra = {}
        if plan.record_video:
            extra = {"record_dir": plan.frames, "record_period": spec.get("record_period", 1.0)}
        session.launch("sim.launch", name="sim", evaluation="true", **common, **extra)
    else:
        record["notes"] = "the task launch file starts the simulator (no arg 'sim'): no video"
    return common


def _subscribe(watch: Watch) -> None:
    """This process as a ROS node that feeds `watch` with /clock and the state machine's
    status (when euroc_msgs is there)."""
    import rospy
    from rosgraph_msgs.msg import Clock

    rospy.init_node("euroc_eval_job", anonymous=True, disable_signals=True)
    rospy.Subscriber("/clock", Clock, watch.on_clock, queue_size=10)
    try:
        from euroc_msgs.msg import StateMachineStatus

        rospy.Subscriber(
            "/euroc_state_machine/status", StateMachineStatus, watch.on_status, queue_size=50
        )
    except ImportError:
        pass


def _start_runner(session: RosSession, spec: dict, plan: _Plan, common: dict) -> subprocess.Popen:
    """The task launch file with the arguments it declares (sim:=false when it has that
    one), or the scripted runner."""
    if plan.runner == "launch":
        args = {k: v for k, v in {**common, "scene": spec["scene"]}.items() if k in plan.declared}
        if "sim" in plan.declared:
            args["sim"] = "false"
        return session.launch(str(plan.launch_file), name="runner", **args)
    mode = "sleep" if plan.runner == "sleep" else "motion"
    cmd = [sys.executable, "-m", "euroc_eval.scripted", "--scene", spec["scene"]]
    return session._spawn("runner", cmd + ["--mode", mode])


def _kill_when_due(kill: Kill | None, sim_time: float, record: dict) -> Kill | None:
    """Kills the node of ``kill`` once its simulated second has come (what happened goes
    into the record's ``kill``); the kill still to come, or None."""
    if kill is None or not kill.due(sim_time):
        return kill
    try:
        pid = kill_node(kill.node)
        record["kill"] = f"killed {kill.node} (pid {pid}) at {sim_time:.1f} s"
    except (KillError, OSError) as exc:
        record["kill"] = f"not killed at {sim_time:.1f} s: {exc}"
    return None


def _watch_runner(
    proc: subprocess.Popen, watch: Watch, plan: _Plan, kill: Kill | None = None, record=None
) -> tuple[float, str]:
    """Waits for the runner, writing progress.json about once a second, until it exits or
    runs beyond the time limit plus the margin in simulation time or beyond the wall-clock
    cap; kills a framework node on the way when the spec asks (``kill``). Returns the wall
    seconds it ran and, when it was still running, why it counts as hung ("" when it
    exited); it does not stop a hung runner."""
    progress = plan.job_dir / "progress.json"
    time_limit, margin, wall_cap = plan.time_limit, plan.margin, plan.wall_cap
    start = time.monotonic()
    hung = ""
    last_write = 0.0
    while True:
        now = time.monotonic()
        snap = watch.snapshot()
        if now - last_write >= 1.0:
            _write_atomic(progress, {**snap, "wall": now - start, "time_limit": time_limit})
            last_write = now
        if proc.poll() is not None:
            break
        kill = _kill_when_due(kill, snap["sim_time"], record if record is not None else {})
        if snap["sim_time"] > time_limit + margin:
            hung = (
                f"hung: still running at {snap['sim_time']:.1f} s of simulation time "
                f"(time limit {time_limit:g} s + margin {margin:g} s); stopped"
            )
            break
        if now - start > wall_cap:
            hung = (
                f"hung: still running after {now - start:.0f} s of wall time (cap "
                f"{wall_cap:.0f} s) at {snap['sim_time']:.1f} s of simulation time; stopped"
            )
            break
        time.sleep(POLL)
    wall = time.monotonic() - start
    return wall, hung


def _find_log(plan: _Plan, record: dict) -> Path | None:
    """The newest log of the run; when the runner left none and the job runs the
    simulator, the one the evaluation side saves now (while the simulator still runs)."""
    log_path = _newest_log(plan.log_dir)
    if log_path is None and plan.own_sim:
        # The runner left no log: take the score as it stands now (evaluation side).
        try:
            from euroc_eval.client import ChallengeClient

            ChallengeClient("euroc_eval").save_log()
            log_path = _newest_log(plan.log_dir)
            if log_path is not None:
                record["notes"] = "log saved by the harness after the runner"
        except Exception as exc:  # noqa: BLE001 - no scene running, or it died
            record.setdefault("notes", f"no log: {exc}")
    return log_path


def _collect(
    record: dict,
    plan: _Plan,
    watch: Watch,
    *,
    log_path: Path | None,
    snap: dict,
    wall: float,
    code: int | None,
    hung: str,
) -> None:
    """Fills `record` from the log, the job's watch and how the runner ended: times,
    phases, status, reason and the judgement."""
    log = None
    if log_path is not None:
        try:
            log = json.loads(log_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            record["notes"] = f"log {log_path} unreadable: {exc}"
    record.update(record_from_log(log))
    record["log"] = str(log_path) if log_path else None
    sim_time = record.get("sim_time")
    if not isinstance(sim_time, int | float):
        sim_time = snap["sim_time"]
        record["sim_time"] = sim_time
    record["time_limit"] = plan.time_limit
    record["wall_time"] = wall
    record["real_time_factor"] = sim_time / wall if wall > 0 else None
    # The last phase lasts until the end of the run (the log's time when there is one).
    record["phases"] = watch.phases.finish(sim_time) if snap["statuses"] else {}
    record["recoveries"] = watch.phases.recoveries
    if hung:
        record["reason"] = hung
    elif code != 0:
        runner_log = plan.job_dir / "runner.log"
        record["reason"] = f"runner exited with code {code}: {_last_line(runner_log)}"
    elif log is None:
        record["reason"] = "runner finished without a log"
    else:
        record["status"] = "ok"
    record["success"], record["failures"] = judge(log, record["reason"])
    record["objects"] = read_summary_line(_read_text(plan.job_dir / "runner.log"))
    record["causes"] = (
        [] if record["success"] else failure_causes(log, record["objects"], record["reason"])
    )


def _add_gif(record: dict, spec: dict, plan: _Plan) -> None:
    """The GIF of the recorded frames with the target zones, named by the job's key."""
    from euroc_eval.video import make_gif

    gif = plan.job_dir / f"{spec['key']}.gif"
    try:
        if make_gif(plan.frames, plan.zones, gif, title=spec["key"]):
            record["gif"] = str(gif)
    except Exception as exc:  # noqa: BLE001 - a failed video does not fail the run
        record["notes"] = f"no GIF: {exc}"


def run(spec: dict) -> dict:
    """Runs one job and returns its record (never raises for a failed run).

    Everything that runs under ROS runs inside the job's RosSession: leaving it (also by
    an exception) stops the runner, the simulator and the master. A hung runner is
    stopped before the log is looked for, and the evaluation side is asked for a log
    before the session ends, while the simulator still answers."""
    job_dir = Path(spec["job_dir"])
    launch_dir = spec.get("launch_dir") or None
    job_dir.mkdir(parents=True, exist_ok=True)
    record = _new_record(spec, job_dir, launch_dir)
    plan = _plan(spec, record, job_dir, launch_dir)
    if plan is None:
        return record

    watch = Watch()
    with RosSession(job_dir) as session:
        record["master"] = session.uri
        common = _start_sim(session, spec, record, plan)
        _subscribe(watch)
        proc = _start_runner(session, spec, plan, common)
        kill = Kill.parse(spec["kill"]) if spec.get("kill") else None
        wall, hung = _watch_runner(proc, watch, plan, kill, record)
        code = proc.returncode
        if hung:
            _stop(proc)
        log_path = _find_log(plan, record)
        snap = watch.snapshot()
    _collect(record, plan, watch, log_path=log_path, snap=snap, wall=wall, code=code, hung=hung)
    if plan.record_video:
        _add_gif(record, spec, plan)
    return record


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 1:
        print("usage: python -m euroc_eval.run_job SPEC.json", file=sys.stderr)
        return 2
    spec_path = Path(argv[0])
    spec = json.loads(spec_path.read_text(encoding="utf-8"))

    def _terminate(_sig, _frame):
        raise SystemExit(143)

    signal.signal(signal.SIGTERM, _terminate)
    # The session stops roscore and roslaunch with SIGINT, and they inherit this process's
    # signal mask: unblock it (a Ray worker, which starts the job there, blocks it).
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    out = Path(spec["job_dir"]) / "result.json"
    try:
        record = run(spec)
    except SystemExit:
        record = failed_record(spec, "job stopped by the harness")
        _write_atomic(out, record)
        raise
    _write_atomic(out, record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
