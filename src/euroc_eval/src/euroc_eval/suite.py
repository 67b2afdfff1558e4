"""The suite: the one set of runs that the README's end-to-end results publish.

    python -m euroc_eval.harness suite [--shard I/N] [--ray ADDRESS] [--out DIR] [--publish]
    python -m euroc_eval.harness merge OUT SHARD_DIR... --publish

ROS-free but for the scene library. The suite is every scene of FRAMEWORK_TASKS at seed 0,
seeds 1 and 2 of SEEDED_SCENES, and one generated variant per task (VARIANT_SOURCES at
VARIANT_SEED, written into the output folder and run through scene_dirs). It runs only
on a tree whose tracked files equal HEAD but for README.md and docs/ (where the results
are published), so that every record names exactly the code that ran. Publishing writes
the README's results section and docs/end_to_end.json from the suite's runs alone,
replacing what was there.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

from euroc_eval import results as res
from euroc_eval.jobs import Job, default_scenes

# The scenes that also run with the seeds EXTRA_SEEDS: two per task where a task has
# several kinds of scene (task 2: calibration errors small and large, task 4: the
# obstacles near and far), one otherwise.
SEEDED_SCENES: tuple[str, ...] = (
    "task1_v1",
    "task2_v1_1",
    "task2_v3_3",
    "task3_v1",
    "task4_v1_1",
    "task4_v3_3",
)
EXTRA_SEEDS: tuple[int, ...] = (1, 2)
# One variant per task (scenes nobody tuned for), drawn by euroc_eval.variants.
VARIANT_SOURCES: tuple[str, ...] = ("task1_v1", "task2_v2_1", "task3_v1", "task4_v1_1")
VARIANT_SEED = 5
VARIANTS_DIR = "variants"  # under the suite's output folder
# Tracked paths that may differ from HEAD while the suite runs: where it publishes.
MAY_DIFFER = ("README.md", "docs/")
# The plots published beside docs/end_to_end.json (the README shows them).
PUBLISHED_PLOTS = ("end_to_end_success.png", "end_to_end_phases.png")
# Where a record points into one machine's results folder: not published.
LOCAL_FIELDS = ("job_dir", "log", "master", "gif")


# The hard suite (`harness suite --hard`): HARD_PER_TASK hard variants of each task of
# HARD_TASKS (euroc_eval.variants_hard), the task's scenes taken in turn, variant i with
# seed i + 1. Published in a README section and a JSON document of its own.
HARD_TASKS: tuple[int, ...] = (1, 2, 3, 4)
HARD_PER_TASK = 20


@dataclass(frozen=True)
class SuiteKind:
    """What a suite runs and where it is published."""

    name: str
    section: str  # the README's <!-- section:NAME --> markers
    title: str
    json_name: str  # beside docs/end_to_end.json
    plots: bool  # PUBLISHED_PLOTS are the main suite's


KINDS = {
    "main": SuiteKind("main", "results", "End-to-end suite", "end_to_end.json", True),
    "hard": SuiteKind("hard", "hard", "Hard variants", "end_to_end_hard.json", False),
}


class SuiteError(ValueError):
    """The suite cannot start, or its shards cannot be combined (the message says why)."""


def suite_jobs(scene_names: list[str], kind: str = "main") -> list[Job]:
    """The runs of a suite of that kind, given the names of the built-in scenes."""
    from euroc_eval.variants import variant_name
    from euroc_eval.variants_hard import hard_name

    if kind == "hard":
        return [Job(hard_name(s, seed)) for s, seed in hard_sources(scene_names)]
    jobs = [Job(s) for s in default_scenes(scene_names)]
    jobs += [Job(s, seed) for s in SEEDED_SCENES for seed in EXTRA_SEEDS]
    jobs += [Job(variant_name(s, VARIANT_SEED)) for s in VARIANT_SOURCES]
    return jobs


def hard_sources(scene_names: list[str]) -> list[tuple[str, int]]:
    """(source scene, seed) of each hard variant: per task, its scenes in turn."""
    out = []
    for task in HARD_TASKS:
        scenes = default_scenes(scene_names, tasks=(task,))
        if not scenes:
            raise SuiteError(f"no scene of task {task} to draw hard variants from")
        out += [(scenes[i % len(scenes)], i + 1) for i in range(HARD_PER_TASK)]
    return out


def write_variants(folder: Path, kind: str = "main", scene_names: list[str] = ()) -> Path:
    """The variants of a suite of that kind into `folder` (same seed -> the same files);
    returns it. The hard kind needs the built-in scenes' names."""
    from euroc_eval.variants import variant_name, write_variant
    from euroc_eval.variants_hard import hard_name

    if kind == "hard":
        wanted = [(s, seed, hard_name(s, seed)) for s, seed in hard_sources(list(scene_names))]
    else:
        wanted = [(s, VARIANT_SEED, variant_name(s, VARIANT_SEED)) for s in VARIANT_SOURCES]
    for scene, seed, name in wanted:
        path = write_variant(scene, folder, seed, hard=kind == "hard")
        if path.stem != name:
            raise SuiteError(f"variant of {scene} written as {path}, not as the suite names it")
    return folder


def _git(repo: Path, *args: str) -> str:
    out = subprocess.run(
        ["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=30, check=False
    )
    if out.returncode != 0:
        raise SuiteError(f"git {' '.join(args)} failed in {repo}: {out.stderr.strip()}")
    return out.stdout


def changed_files(repo: Path) -> list[str]:
    """Tracked files that differ from HEAD (staged or not), but README.md and docs/.
    Untracked files are no part of the code that runs from HEAD's files."""
    names = set(_git(repo, "diff", "--name-only", "HEAD").splitlines())
    for line in _git(repo, "status", "--porcelain", "--untracked-files=no").splitlines():
        # "XY path" or "R  old -> new": every path named counts
        names.update(p for p in line[3:].split(" -> ") if p)
    return sorted(n for n in names if not n.startswith(MAY_DIFFER[1]) and n != MAY_DIFFER[0])


def clean_commit(repo: Path) -> str:
    """HEAD's short commit when no tracked file but README.md and docs/ differs from it;
    SuiteError naming the files otherwise."""
    changed = changed_files(repo)
    if changed:
        shown = ", ".join(changed[:10]) + (f" and {len(changed) - 10} more" if changed[10:] else "")
        raise SuiteError(
            f"the tree differs from HEAD in {shown}: the suite measures committed code only "
            "(commit or set aside those changes; README.md and docs/ may differ)"
        )
    return _git(repo, "rev-parse", "--short", "HEAD").strip()


def job_dicts(jobs: list[Job]) -> list[dict]:
    return [{"key": j.key, "scene": j.scene, "seed": j.seed, "task": j.task} for j in jobs]


def shard_of_published(doc: dict) -> dict:
    """A published suite (docs/end_to_end.json) as a shard document for combine_shards:
    the shards it holds, at its commit, so that the rest of the suite can be run later and
    merged with it. A document that is not a published suite is returned as it is."""
    if "settings" in doc or not {"suite", "shards", "commit", "runs"} <= doc.keys():
        return doc
    settings = {k: doc[k] for k in ("commit", "suite", "shards", "wall_time_s") if k in doc}
    settings["suite_kind"] = doc.get("kind", "main")
    return {"settings": settings, "runs": doc["runs"], "machine": doc.get("machine", "?")}


def combine_shards(docs: list[dict]) -> tuple[list[dict], dict]:
    """The records of the suite's shards and what the publication says of them: commit,
    suite, the runs not made, the wall time (the shards' sum: they run one after another).
    SuiteError when a document is not a suite shard, the shards are at different commits or
    of different suites, the tree changed under one, or a run is in two shards."""
    if not docs:
        raise SuiteError("no shards given")
    settings = [d.get("settings") or {} for d in docs]
    if any("suite" not in s for s in settings):
        raise SuiteError("not every input is a suite shard (made by `harness suite`)")
    commits = sorted({s.get("commit", "?") for s in settings})
    if len(commits) != 1:
        raise SuiteError(f"the shards are at different commits: {', '.join(commits)}")
    kinds = sorted({s.get("suite_kind", "main") for s in settings})
    if len(kinds) != 1 or kinds[0] not in KINDS:
        raise SuiteError(f"the shards are of different or unknown kinds: {', '.join(kinds)}")
    if any(s["suite"] != settings[0]["suite"] for s in settings):
        raise SuiteError("the shards are of different suites (another job list)")
    changed = [s.get("tree_changed") for s in settings if s.get("tree_changed")]
    if changed:
        raise SuiteError(f"the tree changed while a shard ran: {changed[0]}")
    try:
        records = res.combine(docs)
    except ValueError as exc:
        raise SuiteError(str(exc)) from exc
    made = {r["key"] for r in records}
    shards = {}
    for s in settings:
        for name, wall in (s.get("shards") or {s.get("shard") or "1/1": s["wall_time_s"]}).items():
            shards[name] = wall
    info = {
        "commit": commits[0],
        "kind": kinds[0],
        "suite": settings[0]["suite"],
        "not_run": [j for j in settings[0]["suite"] if j["key"] not in made],
        "shards": dict(sorted(shards.items())),
        "wall_time_s": round(sum(shards.values()), 1),
    }
    return records, info


HARD_PROSE = (
    f"{HARD_PER_TASK} hard variants per task (`python -m euroc_eval.variants --hard`): objects "
    "placed anew anywhere reachable and turned freely, sizes scaled within the gripper, colours "
    "repeated among objects and obstacles, zones moved by up to 10 cm, calibration errors "
    "redrawn with random signs, obstacles moved and turned while still in an object's way."
)


def body(records: list[dict], info: dict, machine_line: str) -> str:
    """The published section: commit and machine lines, per scene, per task, failures."""
    n, ok = len(info["suite"]), sum(1 for r in records if r.get("success"))
    shards = ", ".join(f"{k} {v:.0f} s" for k, v in info["shards"].items())
    lines = [
        f"Commit `{info['commit']}`: {ok} of {n} runs succeeded"
        + (f", {len(info['not_run'])} not run" if info["not_run"] else "")
        + f"; wall time {info['wall_time_s']:.0f} s (shards {shards}).",
        "",
        f"Machine: {machine_line}.",
        "",
        "A run succeeds when it ended by itself within the time limit with every object in "
        "its zone, no collision at all in the simulator's log and no refused request.",
        "",
    ]
    if info.get("kind") == "hard":
        lines += [HARD_PROSE, "", res.tasks_table(records)]
    else:
        lines += [res.scenes_table(records, info["not_run"]), "", res.tasks_table(records)]
    failed = res.failure_lines(records)
    lines += ["", "Failed runs:" if failed else "Failed runs: none.", *failed]
    if info["not_run"]:
        lines += ["", "Not run:", *(f"- `{j['key']}`" for j in info["not_run"])]
    return "\n".join(lines)


def published_doc(records: list[dict], info: dict, machine_line: str) -> dict:
    """docs/end_to_end.json: the suite's runs (without one machine's local paths)."""
    runs = [{k: v for k, v in r.items() if k not in LOCAL_FIELDS} for r in records]
    return {
        **info,
        "not_run": [j["key"] for j in info["not_run"]],
        "machine": machine_line,
        "runs": runs,
        "tasks": res.summarize(records),
    }


def publish(
    records: list[dict], info: dict, machine_line: str, readme: Path, published_json: Path
) -> list[Path]:
    """Replaces the README's results section (between `<!-- section:results -->` and
    `<!-- /section:results -->`, which must be there), `published_json` and its plots
    (PUBLISHED_PLOTS, beside it) with this suite's results alone; a hard suite its own
    section and document (KINDS) instead. Returns the files
    written."""
    from euroc_eval import plots
    from euroc_eval.report import write_section

    kind = KINDS[info.get("kind", "main")]
    text = readme.read_text(encoding="utf-8") if readme.exists() else ""
    if f"<!-- section:{kind.section} -->" not in text:
        raise SuiteError(
            f"{readme} has no <!-- section:{kind.section} --> markers; nothing written"
        )
    write_section(kind.section, kind.title, body(records, info, machine_line), path=readme)
    doc = published_doc(records, info, machine_line)
    target = published_json.with_name(kind.json_name)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    if not kind.plots:
        return [readme, target]
    pictures = [target.parent / name for name in PUBLISHED_PLOTS]
    plots.success_per_task(records, pictures[0])
    plots.time_by_phase(records, pictures[1])
    return [readme, target, *pictures]
