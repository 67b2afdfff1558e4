"""Fault benchmark: whole tasks run through one kind of fault at a time, against the same
scenes without one.

    python -m euroc_eval.bench faults [--scenes task1_v1 task2_v1_1] [--jobs 2] [--cases ...]

Each case is a fault schedule with one entry (src/euroc_sim/README.md, Faults), or the
kill of one framework node (`euroc_eval.node_kill`); the `none` case runs the same scenes
without a fault, and the sim time a fault cost is the mean, over the scenes, of the
faulted run's sim time minus the same scene's unfaulted one. The schedules are generic:
times and sizes that fit any task 1-4 scene, no scene's own numbers. The runs go through
the harness (its jobs, its success rule: injected refusals excepted); the table goes to
docs/benchmarks.md, section Faults.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import yaml

from euroc_eval.report import REPO, machine, table, write_section

# interface services the framework calls during a task (refused or late ones must be
# survived); save_log is never faulted (faults.py)
SERVICES = [
    "move_along_joint_path",
    "get_timing_along_joint_path",
    "set_stop_conditions",
    "set_object_load",
    "get_estimated_external_force",
]
CASES: dict[str, dict] = {
    "none": {},
    "slip": {"faults": [{"kind": "slip", "after": 0.0, "duration": 0.25}]},
    "camera_dropout": {
        "faults": [{"kind": "camera_dropout", "sensor": "scene_cam", "after": 2.0, "duration": 6.0}]
    },
    "camera_noise": {
        "faults": [
            {
                "kind": "camera_noise",
                "sensor": "scene_depth_cam",
                "after": 15.0,
                "duration": 5.0,
                "depth_sigma": 0.04,
            }
        ]
    },
    "new_obstacle": {
        "faults": [{"kind": "new_obstacle", "on": "first_grip", "size": [0.06, 0.06, 0.35]}]
    },
    "push_object": {
        "faults": [{"kind": "push_object", "after": 40.0, "object": "any", "distance": 0.04}]
    },
    "calibration_x2": {"faults": [{"kind": "calibration_scale", "factor": 2.0}]},
    "service_error": {
        "faults": [
            {
                "kind": "service_error",
                "after": 0.0,
                "duration": float("inf"),
                "probability": 0.1,
                "services": SERVICES,
            }
        ]
    },
    "service_late": {
        "faults": [
            {
                "kind": "service_late",
                "after": 0.0,
                "duration": float("inf"),
                "probability": 0.1,
                "delay": 1.0,
                "services": SERVICES,
            }
        ]
    },
    "kill_vision": {"kill": "/euroc_vision@70"},
    "kill_motion": {"kill": "/euroc_motion@30"},
    "kill_observer": {"kill": "/euroc_observer@90"},
    "kill_grasping": {"kill": "/euroc_grasping@75"},
}
DEFAULT_SCENES = ["task1_v1", "task2_v1_1", "task3_v1", "task4_v1_1"]


def write_schedules(out: Path) -> dict[str, str]:
    """Each case's schedule file (cases with faults only): {case: path}."""
    folder = out / "schedules"
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, case in CASES.items():
        if case.get("faults"):
            path = folder / f"{name}.yml"
            path.write_text(yaml.safe_dump({"seed": 0, "faults": case["faults"]}), "utf-8")
            paths[name] = str(path)
    return paths


def make_all_specs(args, out: Path) -> list[dict]:
    """Every case's harness specs, each with its case's name."""
    from euroc_eval import harness
    from euroc_eval.jobs import make_jobs

    schedules = write_schedules(out)
    specs = []
    for name in args.cases:
        hargs = harness.build_parser().parse_args(["--scenes", *args.scenes, "--quiet"])
        hargs.faults = schedules.get(name)
        hargs.kill = CASES[name].get("kill")
        jobs = make_jobs(args.scenes, [args.seed], 1)
        for spec in harness.make_specs(jobs, hargs, out / name):
            specs.append({**spec, "key": f"{name}_{spec['key']}", "case": name})
    return specs


def summarize(records: list[dict], cases: list[str]) -> list[list]:
    """One row per case: runs, tasks done, objects placed, recoveries, sim time, its cost
    against the unfaulted run of the same scene, faults fired."""
    base = {r["scene"]: r.get("sim_time") for r in records if r.get("case") == "none"}
    rows = []
    for name in cases:
        rs = [r for r in records if r.get("case") == name]
        if not rs:
            continue
        placed = sum(int(r.get("objects_in_zone") or 0) for r in rs)
        total = sum(int(r.get("objects_total") or 0) for r in rs)
        costs = [
            r["sim_time"] - base[r["scene"]]
            for r in rs
            if r.get("sim_time") is not None and base.get(r["scene"]) is not None
        ]
        fired = sum(int(r.get("faults_fired") or 0) for r in rs)
        killed = sum(1 for r in rs if str(r.get("kill", "")).startswith("killed"))
        rows.append(
            [
                name,
                len(rs),
                sum(1 for r in rs if r.get("success")),
                f"{placed}/{total}",
                statistics.mean(int(r.get("recoveries") or 0) for r in rs),
                statistics.mean(float(r.get("sim_time") or 0.0) for r in rs),
                f"{statistics.mean(costs):+.1f}" if costs and name != "none" else "",
                (f"{killed} killed" if CASES[name].get("kill") else str(fired)),
            ]
        )
    return rows


def report(args, rows: list[list], commit: str, wall: float) -> str:
    headers = [
        "case",
        "runs",
        "tasks done",
        "objects placed",
        "recoveries (mean)",
        "sim time (mean s)",
        "cost vs. none (s)",
        "fired",
    ]
    return "\n".join(
        [
            f"Machine: {machine()}. Commit `{commit}`; scenes {', '.join(args.scenes)}, seed "
            f"{args.seed}, real-time factor 0, {args.jobs} jobs in parallel; wall {wall:.0f} s.",
            "",
            table(headers, rows),
            "",
            "A task is done when every object lies in its zone with no collision and no "
            "refused request but those injected (the harness's rule). Cases: one fault "
            "schedule entry each (`euroc_eval.bench_faults.CASES`) or one node killed at a "
            "simulated second; `fired`: schedule entries that fired, or kills done.",
        ]
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=DEFAULT_SCENES)
    p.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", help="results folder (default results/bench_faults)")
    p.add_argument("--no-write", dest="write", action="store_false")
    return p


def main(argv=None) -> int:
    from euroc_eval.harness import code_commit, run_jobs

    args = build_parser().parse_args(argv)
    if "none" not in args.cases:
        args.cases = ["none", *args.cases]
    out = Path(args.out or REPO / "results" / "bench_faults").resolve()
    specs = make_all_specs(args, out)
    print(f"bench faults: {len(specs)} runs in {out}", file=sys.stderr)
    started = time.monotonic()
    records = run_jobs(specs, args.jobs, quiet=True)
    case_of = {s["key"]: s["case"] for s in specs}
    for r in records:
        r["case"] = case_of.get(r.get("key"), "")
    text = report(args, summarize(records, args.cases), code_commit(), time.monotonic() - started)
    print(text)
    if args.write:
        write_section("faults", "Faults", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
