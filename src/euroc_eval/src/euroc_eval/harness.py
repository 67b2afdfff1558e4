"""The evaluation harness: scenes x seeds in parallel jobs, each on a ROS master of its
own; a table, JSON, CSV, plots and (on request) a GIF per run.

    python -m euroc_eval.bench scenes [options]          # = python -m euroc_eval.harness
    python -m euroc_eval.harness suite [--hard] [--shard I/N] [--ray ADDRESS] [--publish]
    python -m euroc_eval.harness merge OUT RUN_DIR... [--publish]   # combine shards

Scenes: every scene of FRAMEWORK_TASKS by default, or --scenes, or every scene of
--scene-dirs. Each job runs `python -m euroc_eval.run_job` (see there), here or on a Ray
cluster (--ray), and leaves its logs in OUT/<scene>_s<seed>/. `suite` runs the suite of
euroc_eval.suite, whose merged shards are what the README publishes. See
src/euroc_eval/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

from tqdm import tqdm

from euroc_eval import results as res
from euroc_eval import suite
from euroc_eval.jobs import FRAMEWORK_TASKS, Job, default_scenes, make_jobs, parse_shard, shard
from euroc_eval.report import BENCHMARKS_MD, REPO, machine, write_section
from euroc_eval.run_job import RUNNERS
from euroc_eval.session import stop_group

README = REPO / "README.md"
# the records behind the README's results section (results/ is not kept)
PUBLISHED_JSON = BENCHMARKS_MD.parent / "end_to_end.json"
OUTER_SLACK = 90.0  # wall s a job process gets beyond its own cap before it is killed


def select_scenes(scenes: list[str] | None, scene_dirs: list[str]) -> list[str]:
    from euroc_sim.scenes import SceneLibrary

    if scenes:
        known = set(SceneLibrary(scene_dirs).names())
        unknown = [s for s in scenes if s not in known]
        if unknown:
            hint = (
                " (several scenes: separate them by spaces)"
                if any("," in s for s in unknown)
                else ""
            )
            raise ValueError(
                f"unknown scene(s) {', '.join(repr(s) for s in unknown)}{hint}; known: "
                + ", ".join(sorted(known))
            )
        return list(scenes)
    if scene_dirs:
        names = set()
        for d in scene_dirs:
            library = SceneLibrary([d])
            folder = Path(d).resolve()
            names |= {n for n in library.names() if library.path(n).parent.resolve() == folder}
        return sorted(names)
    return default_scenes(SceneLibrary().names())


def _kill_spec(text: str) -> str:
    """argparse's check of --kill: NODE@SECONDS."""
    from euroc_eval.node_kill import Kill, KillError

    try:
        Kill.parse(text)
    except KillError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def check_faults(path: str | None, scenes: list[str], scene_dirs: list[str]) -> None:
    """A fault schedule that does not fit one of the scenes is refused before any run
    (ValueError, with the simulator's message: file and key)."""
    if not path:
        return
    from euroc_sim.faults import load_schedule
    from euroc_sim.scenes import SceneLibrary

    library = SceneLibrary(scene_dirs)
    for name in scenes:
        try:
            load_schedule(path, library.load(name))
        except Exception as exc:  # noqa: BLE001 - a bad schedule or scene: its message
            raise ValueError(f"--faults for {name}: {exc}") from None


class Progress:
    """The runs' progress on stderr (tqdm): runs done and failed, and each running job's
    sim time, time limit and phase; redrawn in place on a terminal, a line every few
    seconds otherwise."""

    def __init__(self, total: int, stream=sys.stderr):
        tty = stream.isatty()
        self.bar = tqdm(
            total=total,
            file=stream,
            unit="run",
            mininterval=0.5 if tty else 5.0,
            dynamic_ncols=tty,
            ncols=None if tty else 120,
            ascii=not tty,
        )

    def show(self, done: int, failed: int, running: dict[str, dict]) -> None:
        parts = [f"{failed} failed"] if failed else []
        for key, p in sorted(running.items()):
            t, lim = p.get("sim_time", 0.0), p.get("time_limit")
            phase = f" {p['phase']}" if p.get("phase") else ""
            parts.append(f"{key} {t:.0f}/{lim:.0f} s{phase}" if lim else f"{key} starting")
        self.bar.set_postfix_str("; ".join(parts), refresh=False)
        self.bar.update(done - self.bar.n)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def start_job(spec: dict) -> tuple[subprocess.Popen, object]:
    """Starts `python -m euroc_eval.run_job` on the spec (written to its folder), its output
    into job.log; returns the process and that open file."""
    job_dir = Path(spec["job_dir"])
    job_dir.mkdir(parents=True, exist_ok=True)
    (job_dir / "result.json").unlink(missing_ok=True)
    spec_path = job_dir / "spec.json"
    spec_path.write_text(json.dumps(spec, indent=2) + "\n", encoding="utf-8")
    out = open(job_dir / "job.log", "w", encoding="utf-8")  # noqa: SIM115
    proc = subprocess.Popen(
        [sys.executable, "-m", "euroc_eval.run_job", str(spec_path)],
        stdout=out,
        stderr=subprocess.STDOUT,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
        start_new_session=True,
    )
    return proc, out


def finish_job(spec: dict, proc: subprocess.Popen, out, overdue: bool) -> dict:
    """The record of a job process that exited (or is overdue: killed first)."""
    if proc.poll() is None:
        _kill(proc)
    out.close()
    record = _read_json(Path(spec["job_dir"]) / "result.json")
    if record is None:
        why = "did not finish in time" if overdue else f"exited with code {proc.returncode}"
        record = res.failed_record(spec, f"job process {why} without a result (see job.log)")
    return record


def run_jobs(specs: list[dict], parallel: int, quiet: bool = False) -> list[dict]:
    """Runs the job specs here, at most `parallel` at a time; returns their records in
    order."""
    pending = list(specs)
    running: dict[str, tuple[dict, subprocess.Popen, float, object]] = {}
    done: dict[str, dict] = {}
    progress = Progress(len(specs))
    try:
        while pending or running:
            while pending and len(running) < max(1, parallel):
                spec = pending.pop(0)
                proc, out = start_job(spec)
                running[spec["key"]] = (spec, proc, time.monotonic(), out)
            for key, (spec, proc, started, out) in list(running.items()):
                overdue = time.monotonic() - started > spec["wall_cap"] + OUTER_SLACK
                if proc.poll() is None and not overdue:
                    continue
                done[key] = finish_job(spec, proc, out, overdue)
                del running[key]
            if not quiet:
                snaps = {
                    k: _read_json(Path(s["job_dir"]) / "progress.json") or {}
                    for k, (s, _p, _t, _o) in running.items()
                }
                failed = sum(1 for r in done.values() if r.get("status") != "ok")
                progress.show(len(done), failed, snaps)
            time.sleep(0.5)
    finally:
        for _spec, proc, _t, out in running.values():
            _kill(proc)
            out.close()
        if not quiet:
            progress.close()
    return [done[s["key"]] for s in specs if s["key"] in done]


def _kill(proc: subprocess.Popen) -> None:
    """SIGTERM (the job closes its ROS session), then SIGKILL."""
    stop_group(proc, ((signal.SIGTERM, 30.0), (signal.SIGKILL, 5.0)))


def write_outputs(
    records: list[dict], out: Path, title: str, machine_line: str, settings: dict, extra: str = ""
) -> Path:
    """results.md (with `extra` Markdown after the tables), results.json, results.csv and
    the plots into `out`."""
    from euroc_eval.plots import write_plots

    out.mkdir(parents=True, exist_ok=True)
    md = res.markdown(records, title, machine_line, settings) + extra
    gifs = [r for r in records if r.get("gif")]
    if gifs:
        md += (
            "\n## Videos\n\n"
            + "\n".join(f"- `{r['key']}`: {os.path.relpath(r['gif'], out)}" for r in gifs)
            + "\n"
        )
    md += (
        "\n## Plots\n\n"
        + "\n".join(f"![{p.stem}]({p.name})" for p in write_plots(records, out))
        + "\n"
    )
    (out / "results.md").write_text(md, encoding="utf-8")
    res.write_json(records, out / "results.json", machine_line, settings)
    res.write_csv(records, out / "results.csv")
    return out / "results.md"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m euroc_eval.bench scenes", description=__doc__.splitlines()[0]
    )
    p.add_argument(
        "--scenes",
        nargs="+",
        help="scene names (default: every scene of tasks "
        + ", ".join(map(str, FRAMEWORK_TASKS))
        + ")",
    )
    p.add_argument(
        "--scene-dirs",
        nargs="+",
        default=[],
        help="extra scene folders; without --scenes, run every scene in them",
    )
    p.add_argument("--seeds", nargs="+", type=int, default=[0])
    p.add_argument("--repeat", type=int, default=1, help="runs per scene and seed")
    p.add_argument(
        "--real-time-factor",
        type=float,
        default=0.0,
        help="0 = as fast as possible (real time while idle)",
    )
    p.add_argument(
        "--runner",
        choices=RUNNERS,
        default="auto",
        help="auto: launch/task<N>.launch when it exists, else scripted; "
        "sleep: start the scene and never finish (tests)",
    )
    p.add_argument(
        "--launch-dir", help="where the launch runner finds task<N>.launch (default launch/)"
    )
    p.add_argument(
        "--margin",
        type=float,
        default=30.0,
        help="simulated s beyond the time limit before a run counts as hung",
    )
    p.add_argument(
        "--wall-cap",
        type=float,
        default=None,
        help="wall s per run before it counts as hung (default from the limit)",
    )
    p.add_argument(
        "--video",
        nargs="*",
        default=None,
        metavar="KEY",
        help="a GIF of every run, or of the named runs (<scene>_s<seed>)",
    )
    p.add_argument(
        "--record-period", type=float, default=1.0, help="simulated s between two video frames"
    )
    p.add_argument(
        "--kill",
        metavar="NODE@SECONDS",
        type=_kill_spec,
        help="kill a framework node once, by pid, at that simulated second "
        "(e.g. /euroc_vision@60; its launch file respawns it)",
    )
    p.add_argument(
        "--faults",
        metavar="FILE",
        help="a fault schedule for the simulator of every run (src/euroc_sim/README.md, Faults)",
    )
    add_common_options(p)
    return p


def add_common_options(p: argparse.ArgumentParser) -> None:
    """The options of `bench scenes` and `harness suite` alike."""
    p.add_argument(
        "--jobs",
        type=int,
        default=max(1, (os.cpu_count() or 2) // 2),
        help="parallel jobs here (each a ROS master, a simulator and a runner)",
    )
    p.add_argument("--shard", help="i/n: run only shard i of n (merge the shards later)")
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the jobs on a Ray cluster: 'local' starts one here, or host:port",
    )
    p.add_argument(
        "--ray-cpus",
        type=float,
        default=2.0,
        help="CPUs a job reserves on the Ray cluster (its simulator, framework and runner)",
    )
    p.add_argument("--out", help="results folder (default results/<date-time>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def make_specs(jobs: list[Job], args, out: Path) -> list[dict]:
    from euroc_sim.scenes import SceneLibrary

    library = SceneLibrary(args.scene_dirs)
    specs = []
    for job in jobs:
        try:
            limit = float(library.load(job.scene).description.time_limit)
        except Exception:  # noqa: BLE001 - the job reports the bad scene itself
            limit = 600.0
        rtf = args.real_time_factor
        cap = args.wall_cap or 60.0 + 2.0 * (limit + args.margin) / (rtf if rtf > 0 else 1.0)
        video = args.video is not None and (
            not args.video or job.key in args.video or job.scene in args.video
        )
        specs.append(
            {
                **job.to_dict(),
                "job_dir": str(out / job.key),
                "scene_dirs": [str(Path(d).resolve()) for d in args.scene_dirs],
                "real_time_factor": rtf,
                "runner": args.runner,
                "launch_dir": str(Path(args.launch_dir).resolve()) if args.launch_dir else "",
                "margin": args.margin,
                "wall_cap": cap,
                "video": video,
                "record_period": args.record_period,
                "faults": str(Path(args.faults).resolve()) if args.faults else "",
                "kill": args.kill or "",
            }
        )
    return specs


def run_specs(specs: list[dict], args) -> list[dict]:
    """The jobs here (at most --jobs at a time) or on the Ray cluster of --ray."""
    if args.ray:
        from euroc_eval.ray_jobs import run_jobs_ray

        return run_jobs_ray(specs, args.ray, args.ray_cpus, args.quiet)
    return run_jobs(specs, args.jobs, args.quiet)


def execute(jobs: list[Job], args, commit: str, settings: dict) -> tuple[list[dict], dict, Path]:
    """Runs the jobs with the options `args`; returns the records, the settings (the given
    ones, the run's and its wall time) and the output folder."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out = Path(args.out or REPO / "results" / stamp).resolve()
    specs = make_specs(jobs, args, out)
    where = f"on Ray ({args.ray})" if args.ray else f"{args.jobs} in parallel"
    print(f"harness: {len(specs)} runs, {where}, results in {out}", file=sys.stderr)
    started = time.monotonic()
    records = run_specs(specs, args)
    for r in records:
        r.setdefault("commit", commit)
    settings = {
        "commit": commit,
        "runner": args.runner,
        "real_time_factor": args.real_time_factor,
        "jobs": f"ray {args.ray}" if args.ray else args.jobs,
        "seeds": " ".join(map(str, args.seeds)),
        "shard": args.shard or "",
        **({"faults": str(Path(args.faults).resolve())} if args.faults else {}),
        **({"kill": args.kill} if args.kill else {}),
        **settings,
        "wall_time_s": round(time.monotonic() - started, 1),
    }
    return records, settings, out


def finish(records: list[dict], settings: dict, out: Path, machine_line: str, title: str) -> dict:
    """Writes the outputs (with the suite's section for suite runs on an unchanged tree)
    and prints results.md; returns the suite's info (None for other runs)."""
    info, extra = None, ""
    if "suite" in settings and not settings.get("tree_changed"):
        doc = {"settings": settings, "runs": records}
        _records, info = suite.combine_shards([doc])
        extra = "\n## Suite\n\n" + suite.body(records, info, machine_line) + "\n"
    md = write_outputs(records, out, title, machine_line, settings, extra)
    print(md.read_text(encoding="utf-8"))
    return info


def run(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        scenes = select_scenes(args.scenes, args.scene_dirs)
        jobs = make_jobs(scenes, args.seeds, args.repeat)
        check_faults(args.faults, scenes, args.scene_dirs)
        if args.shard:
            jobs = shard(jobs, *parse_shard(args.shard))
    except ValueError as exc:
        print(f"harness: {exc}", file=sys.stderr)
        return 2
    if not jobs:
        print("harness: this shard has no runs", file=sys.stderr)
        return 0
    command = " ".join(argv if argv is not None else sys.argv[1:])
    records, settings, out = execute(jobs, args, code_commit(), {"command": command})
    finish(records, settings, out, machine(), f"Results: {out.name}")
    return 0


def suite_main(argv) -> int:
    p = argparse.ArgumentParser(
        prog="python -m euroc_eval.harness suite",
        description="run the suite (euroc_eval.suite) on committed code, or one shard of it",
    )
    add_common_options(p)
    p.add_argument(
        "--publish",
        action="store_true",
        help="then write README.md's results section and docs/end_to_end.json (whole suite)",
    )
    p.add_argument(
        "--hard",
        action="store_true",
        help=f"the hard suite: {suite.HARD_PER_TASK} hard variants per task "
        f"{', '.join(map(str, suite.HARD_TASKS))} (published in README.md's hard section and "
        "docs/end_to_end_hard.json)",
    )
    args = p.parse_args(argv)
    kind = "hard" if args.hard else "main"
    try:
        if args.publish and args.shard:
            raise ValueError("--publish needs the whole suite: merge the shards with --publish")
        commit = suite.clean_commit(REPO)
        from euroc_sim.scenes import SceneLibrary

        names = SceneLibrary().names()
        every = suite.suite_jobs(names, kind)
        jobs = shard(every, *parse_shard(args.shard)) if args.shard else every
    except ValueError as exc:
        print(f"suite: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or REPO / "results" / datetime.now().strftime("suite-%Y%m%d-%H%M%S"))
    scene_args = build_parser().parse_args([])
    vars(scene_args).update({k: v for k, v in vars(args).items() if k not in ("publish", "hard")})
    scene_args.out = str(out)
    folder = suite.write_variants(out.resolve() / suite.VARIANTS_DIR, kind, names)
    scene_args.scene_dirs = [str(folder)]
    extra = {
        "command": " ".join(["suite", *argv]),
        "suite": suite.job_dicts(every),
        "suite_kind": kind,
    }
    records, settings, out = execute(jobs, scene_args, commit, extra)
    settings["shard"] = args.shard or "1/1"
    try:
        after = suite.clean_commit(REPO)
    except suite.SuiteError as exc:
        after = str(exc)
    if after != commit:
        settings["tree_changed"] = f"{commit} when the suite started; at its end: {after}"
    machine_line = machine()
    info = finish(records, settings, out, machine_line, f"Suite: {out.name}")
    if settings.get("tree_changed"):
        print(f"suite: the tree changed while it ran ({settings['tree_changed']})", file=sys.stderr)
        return 1
    if args.publish:
        return _publish(records, info, machine_line)
    return 0


def _publish(records: list[dict], info: dict, machine_line: str) -> int:
    try:
        written = suite.publish(records, info, machine_line, README, PUBLISHED_JSON)
    except suite.SuiteError as exc:
        print(f"publish: {exc}", file=sys.stderr)
        return 2
    print("published: " + ", ".join(str(p) for p in written), file=sys.stderr)
    return 0


def code_commit() -> str:
    """The short commit of the code that ran (with "+changes" when the tree differs from
    it), or "?" outside a git checkout."""

    def git(*args) -> str:
        out = subprocess.run(
            ["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10
        )
        return out.stdout.strip()

    try:
        head = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "?"
    return (head + ("+changes" if dirty else "")) if head else "?"


def merge_main(argv) -> int:
    p = argparse.ArgumentParser(
        prog="python -m euroc_eval.harness merge",
        description="combine the results of several shards (all at one commit)",
    )
    p.add_argument("out", help="folder of the merged results")
    p.add_argument("inputs", nargs="+", help="shard folders (or their results.json)")
    p.add_argument(
        "--publish",
        action="store_true",
        help="suite shards: write README.md's results section and docs/end_to_end.json "
        "from them alone",
    )
    args = p.parse_args(argv)
    try:
        docs = _load_docs(args.inputs)
        commits = sorted({d.get("settings", {}).get("commit", "?") for d in docs})
        if len(commits) > 1:
            raise ValueError(f"the shards are at different commits: {', '.join(commits)}")
        settings = {"merged": " ".join(args.inputs), "commit": commits[0]}
        if args.publish or all("suite" in d.get("settings", {}) for d in docs):
            records, info = suite.combine_shards(docs)
            settings.update({k: info[k] for k in ("suite", "shards", "wall_time_s")})
            settings["suite_kind"] = info["kind"]
        else:
            records, info = res.combine(docs), None
    except (OSError, ValueError) as exc:
        print(f"merge: {exc}", file=sys.stderr)
        return 2
    machine_line = res.machine_line(docs)
    out = Path(args.out).resolve()
    finish(records, settings, out, machine_line, f"Results: {out.name} (merged)")
    return _publish(records, info, machine_line) if args.publish else 0


def _load_docs(inputs) -> list[dict]:
    """The results.json documents of result folders (or the files themselves); a published
    suite (docs/end_to_end.json) counts as the shards it holds."""
    return [
        suite.shard_of_published(
            res.load_json(Path(i) / "results.json" if Path(i).is_dir() else Path(i))
        )
        for i in inputs
    ]


def agree_main(argv) -> int:
    """One scene per task also at the real-time factor 1, whose result must agree with the
    run at the test factor. Exit 1 when some scene disagrees."""
    p = argparse.ArgumentParser(
        prog="python -m euroc_eval.harness agree",
        description="compare runs at the test factor with runs of the same scenes at factor 1",
    )
    p.add_argument("--test", nargs="+", required=True, help="results of the test factor")
    p.add_argument("--factor1", nargs="+", required=True, help="results at factor 1")
    p.add_argument("--write-benchmarks", action="store_true")
    args = p.parse_args(argv)
    try:
        test_docs, f1_docs = _load_docs(args.test), _load_docs(args.factor1)
        rows = res.agreement(res.combine(test_docs), res.combine(f1_docs))
    except (OSError, ValueError) as exc:
        print(f"agree: {exc}", file=sys.stderr)
        return 2
    if not rows:
        print("agree: no scene was run both ways", file=sys.stderr)
        return 2
    docs = test_docs + f1_docs
    machine_line = res.machine_line(docs)
    commits = " ".join(dict.fromkeys(d.get("settings", {}).get("commit", "?") for d in docs))
    n_ok = sum(a["agree"] for a in rows)
    body = (
        res.agreement_table(rows)
        + f"\n\n{n_ok} of {len(rows)} scenes agree (the same objects in their zones, the same"
        " success). The factor-1 runs ask the simulator for real time; on this machine the"
        " factor reached is in the table." + f"\n\nMachine: {machine_line}. Code: {commits}."
    )
    print(body)
    if args.write_benchmarks:
        write_section("end_to_end_factor1", "End to end at the real-time factor 1", body)
    return 0 if n_ok == len(rows) else 1


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "merge":
        return merge_main(argv[1:])
    if argv and argv[0] == "agree":
        return agree_main(argv[1:])
    if argv and argv[0] == "suite":
        return suite_main(argv[1:])
    return run(argv)


if __name__ == "__main__":
    sys.exit(main())
