"""Simulator benchmark: physics steps per second and real-time factor with the robot
moving, without cameras and with one or all four image streams rendered at the scene's
rate (update_rate / divisor), and the time per frame.

Runs the host's core (`euroc_sim.simulation.Simulation`) in this process, without ROS,
so that the figures are the simulator's own and not the middleware's. With
``--baseline REV`` it also runs the case without cameras on the simulator of git
revision REV (checked out in a temporary worktree), alternating with this tree's, and
gives this tree's speed as a ratio of that one's: what the host's bookkeeping costs.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from euroc_eval.report import REPO, machine, table, write_section

STREAMS = ("scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam")


def _arm_path():
    a = [0.4, 0.7, -0.3, -1.1, 0.2, 0.9, 0.5]
    b = [-0.4, 0.5, 0.3, -1.4, -0.2, 1.1, -0.5]
    return [a, b]


class _Cfg:
    def __init__(self, q):
        self.q = q


def run_case(scene_name: str, seconds: float, streams: tuple[str, ...], seed: int = 0) -> dict:
    from euroc_sim.scenes import SceneLibrary
    from euroc_sim.simulation import Simulation

    scene = SceneLibrary().load(scene_name)
    sim = Simulation(scene, seed=seed, log_dir="/tmp")
    arm = [f"lwr_joint_{i}" for i in range(1, 8)]
    path = _arm_path()
    renderer = getattr(sim, "render_stream", None)
    if streams and renderer is None:
        sim.close()
        return {}
    period = {s: 1.0 / sim.stream_rate(s) for s in streams} if streams else {}
    next_frame = dict.fromkeys(streams, 0.0)
    frame_times: list[float] = []
    steps = 0
    start = time.perf_counter()
    k = 0
    while sim.time < seconds:
        if sim.path is None:
            sim.start_path(arm, [_Cfg(path[k % 2])], 0.0, [], None)
            k += 1
        sim.advance(5)
        steps += 5
        for s in streams:
            if sim.time >= next_frame[s]:
                t0 = time.perf_counter()
                renderer(s)
                frame_times.append(time.perf_counter() - t0)
                next_frame[s] += period[s]
    wall = time.perf_counter() - start
    sim_time = sim.time
    sim.close()
    return {
        "steps_per_s": steps / wall,
        "rtf": sim_time / wall,
        "frame_ms": 1000 * float(np.mean(frame_times)) if frame_times else float("nan"),
        "frames": len(frame_times),
    }


BASELINE_PACKAGES = ("euroc_sim", "euroc_description")  # taken from the baseline's tree
BASELINE_ROUNDS = 3  # alternating runs of each tree; the medians are compared


def _case_in_subprocess(tree: Path | None, scene: str, seconds: float) -> float:
    """Physics steps per second without cameras, in a fresh process on ``tree``'s
    simulator (None: this one's)."""
    env = dict(os.environ)
    if tree is not None:
        paths = [str(tree / "src" / p / "src") for p in BASELINE_PACKAGES]
        env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    code = (
        "import json; from euroc_eval.bench_sim import run_case; "
        f"print(json.dumps(run_case({scene!r}, {seconds!r}, ())))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900
    )
    if out.returncode:
        raise RuntimeError(f"baseline case failed: {out.stderr.strip()[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])["steps_per_s"]


def baseline_rows(rev: str, scene: str, seconds: float) -> tuple[list[list[str]], str]:
    """Rows (tree, steps / s) and a sentence: this tree's speed against revision rev's."""
    rev_name = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", rev],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout.strip()
    tmp = Path(tempfile.mkdtemp(prefix="bench_sim_"))
    tree = tmp / "tree"
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree), rev_name],
        check=True,
        capture_output=True,
        timeout=300,
    )
    try:
        here, there = [], []
        for _ in range(BASELINE_ROUNDS):
            there.append(_case_in_subprocess(tree, scene, seconds))
            here.append(_case_in_subprocess(None, scene, seconds))
    finally:
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "remove", "--force", str(tree)],
            capture_output=True,
            timeout=300,
        )
    a, b = statistics.median(here), statistics.median(there)
    rows = [[f"`{rev_name}`", f"{b:.0f}"], ["this tree", f"{a:.0f}"]]
    note = (
        f"Without cameras, this tree steps physics at {a / b:.2f}× the speed of `{rev_name}` "
        f"(medians of {BASELINE_ROUNDS} alternating runs each, a fresh process per run)."
    )
    return rows, note


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="task1_v1")
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per case")
    parser.add_argument("--no-write", action="store_true", help="do not touch docs/benchmarks.md")
    parser.add_argument(
        "--baseline", metavar="REV", help="also compare the no-camera case with git revision REV"
    )
    return parser


def case_rows(scene: str, seconds: float) -> list[list[str]]:
    """One table row per camera case (no camera, the scene RGB stream, all four), each
    case run as `run_case` runs it; "n/a" for a case that gave no result."""
    cases = [("no camera", ()), ("one stream (scene RGB)", STREAMS[:1]), ("all four", STREAMS)]
    rows = []
    for label, streams in cases:
        r = run_case(scene, seconds, streams)
        if not r:
            rows.append([label, "n/a", "n/a", "n/a"])
            continue
        frame = "–" if np.isnan(r["frame_ms"]) else f"{r['frame_ms']:.0f}"
        rows.append([label, f"{r['steps_per_s']:.0f}", f"{r['rtf']:.1f}", frame])
        print(f"{label}: {r}", flush=True)
    return rows


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    rows = case_rows(args.scene, args.seconds)
    body = (
        f"Scene `{args.scene}`, the arm moving back and forth between two configurations for "
        f"{args.seconds:g} s of simulated time, physics at 1 kHz, streams rendered at the "
        f"scene's rate over the update divisor (`python -m euroc_eval.bench sim`).\n\n"
        + table(["cameras", "physics steps / s", "real-time factor", "ms per frame (mean)"], rows)
    )
    if args.baseline:
        brows, note = baseline_rows(args.baseline, args.scene, args.seconds)
        body += "\n\n" + table(["simulator", "physics steps / s (no camera)"], brows)
        body += "\n\n" + note
    body += f"\n\nMachine: {machine()}."
    print(body)
    if not args.no_write:
        write_section("simulator", "Simulator", body)
    return 0
