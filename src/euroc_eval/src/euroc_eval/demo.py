"""`make demo`: one scene, headless, on defaults, ending with its score.

By default the whole framework runs the scene (`launch/task<N>.launch`: the simulator, the
framework's modules and the state machine, which runs the scene to its end, saves the log
and exits); `--scripted` instead drives the host with a short scripted client (the arm
over the table and back, the gripper closed and opened), which checks the host alone.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from euroc_eval.session import REPO, RosSession


def _scripted_run(scene: str) -> None:
    import rospy

    from euroc_eval.client import ChallengeClient
    from euroc_eval.scripted import motion as scripted_motion

    rospy.init_node("euroc_demo", anonymous=True, disable_signals=True)
    client = ChallengeClient("demo")
    print(f"[demo] starting {scene}", flush=True)
    client.start(scene)
    scripted_motion(client, status=lambda *_: None)
    client.save_log()
    client.stop()


def _follow(log_file: Path, proc, started: float, wall_cap: float) -> None:
    """Prints the state machine's transitions while the task runs; stops it at the cap."""
    seen, in_summary = 0, False
    while proc.poll() is None and time.monotonic() - started < wall_cap:
        time.sleep(2.0)
        if log_file.exists():
            lines = log_file.read_text(errors="replace").splitlines()
            for line in lines[seen:]:
                tag = line.find("[euroc_state_machine]")
                if tag >= 0:
                    in_summary = "summary of" in line
                    print(line[tag:])
                elif in_summary and line.startswith("  "):
                    print(line)
            seen = len(lines)
    if proc.poll() is None:
        print(f"[demo] stopped after {wall_cap:.0f} s of wall time", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="task1_v1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--real-time-factor", type=float, default=0.0)
    parser.add_argument("--log-dir", default=str(REPO / "results" / "demo"))
    parser.add_argument("--scripted", action="store_true", help="the scripted client only")
    parser.add_argument(
        "--wall-cap", type=float, default=1800.0, help="stop the run after this many wall s"
    )
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    log_dir = Path(args.log_dir).resolve()
    log_dir.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="euroc_demo_") as tmp, RosSession(tmp) as session:
        if args.scripted:
            session.launch(
                "sim.launch",
                real_time_factor=args.real_time_factor,
                seed=args.seed,
                log_dir=log_dir,
            )
            try:
                _scripted_run(args.scene)
            except Exception as exc:  # noqa: BLE001 - report why the demo failed, then clean up
                print(f"[demo] failed: {exc}; logs in {tmp}", file=sys.stderr)
                for f in sorted(Path(tmp).glob("*.log")):
                    print(f"--- {f.name} ---\n" + f.read_text()[-3000:], file=sys.stderr)
                return 1
        else:
            task = args.scene.split("_")[0].removeprefix("task")
            print(f"[demo] running {args.scene} with launch/task{task}.launch", flush=True)
            proc = session.launch(
                f"task{task}.launch",
                name="task",
                scene=args.scene,
                real_time_factor=args.real_time_factor,
                seed=args.seed,
                log_dir=log_dir,
            )
            _follow(Path(tmp) / "task.log", proc, started, args.wall_cap)
    logs = sorted(log_dir.glob("*.json"), key=lambda p: p.stat().st_mtime)
    if not logs:
        print(f"[demo] no log was written in {log_dir}", file=sys.stderr)
        return 1
    log = json.loads(logs[-1].read_text())
    print(f"[demo] log: {logs[-1]}")
    print(
        f"[demo] {log['scene']}: simulation time {log['sim_time']:.1f} s of "
        f"{log['time_limit']:.0f} s, wall {time.monotonic() - started:.1f} s, "
        f"{len(log.get('collisions', []))} collisions"
    )
    print(f"[demo] score: {json.dumps(log['score'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
