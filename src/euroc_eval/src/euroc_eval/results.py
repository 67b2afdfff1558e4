"""The harness's results: the success rule, one record per run, the phase clock, tables,
JSON and CSV.

ROS-free. `judge` is the one success rule (of the harness and of the end-to-end
rostests). A run's record (`result.json` in its folder, one entry of `results.json`) is
a flat dict; `summarize` adds the per-task figures; `markdown`, `write_csv` and
`write_json` render them; `combine` joins the `results.json` of several shards.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from pathlib import Path

from euroc_eval.report import table
from euroc_state_machine.scheduler import CAUSE_TIME, CAUSES, Outcome

# euroc_msgs/StateMachineStatus phase constants -> names (checked against the message
# in the tests).
PHASES: dict[int, str] = {
    0: "idle",
    1: "scan",
    2: "locate",
    3: "grasp_planning",
    4: "motion_planning",
    5: "execution",
    6: "grip",
    7: "place",
    8: "recovery",
    9: "done",
}

# The columns of "time by phase": where the time went, in the framework's stages.
PHASE_GROUPS: dict[str, tuple[str, ...]] = {
    "scan": ("scan",),
    "vision": ("locate",),
    "planning": ("grasp_planning", "motion_planning"),
    "execution": ("execution", "grip", "place"),
    "recovery": ("recovery",),
    "other": ("idle", "done", "unknown"),
}

ROBOT_BODY = "robot"  # the simulator's name of the robot's body in its log

RUN_COLUMNS = (
    "key",
    "scene",
    "task",
    "seed",
    "repeat",
    "runner",
    "status",
    "success",
    "objects_in_zone",
    "objects_total",
    "puzzle_parts_ok",
    "puzzle_parts_total",
    "sim_time",
    "wall_time",
    "real_time_factor",
    "time_limit",
    "timed_out",
    "recoveries",
    "collisions",
    "refused_requests",
    "faults_fired",
    "kill",
    "reason",
    "gif",
)


class PhaseClock:
    """Adds up simulation time per phase from a stream of (stamp, phase) statuses.

    The time between two statuses belongs to the phase of the earlier one; `finish`
    closes the last phase at the end of the run and leaves out what came after that end
    (statuses published after the log was saved). Stamps that go backwards (a restarted
    clock) are ignored for the duration but still change the phase.
    """

    def __init__(self):
        self._spans: list[tuple[float, float, str]] = []  # (from, to, phase)
        self._last: tuple[float, str] | None = None
        self.recoveries: int | None = None
        self.state = ""

    @property
    def totals(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for t0, t1, name in self._spans:
            out[name] = out.get(name, 0.0) + (t1 - t0)
        return out

    def update(self, stamp: float, phase: int, recoveries: int | None = None, state: str = ""):
        name = PHASES.get(int(phase), "unknown")
        stamp = float(stamp)
        if self._last is not None:
            t0, previous = self._last
            if stamp > t0:
                self._spans.append((t0, stamp, previous))
            stamp = max(stamp, t0)
        self._last = (stamp, name)
        if recoveries is not None:
            self.recoveries = int(recoveries)
        self.state = state

    @property
    def phase(self) -> str:
        return self._last[1] if self._last else ""

    def finish(self, stamp: float) -> dict[str, float]:
        """The totals up to `stamp`, the current phase closed there (does not change
        state)."""
        end = float(stamp)
        spans = list(self._spans)
        if self._last is not None and end > self._last[0]:
            spans.append((self._last[0], end, self._last[1]))
        out: dict[str, float] = {}
        for t0, t1, name in spans:
            if t0 < end:
                out[name] = out.get(name, 0.0) + (min(t1, end) - t0)
        return out


def group_phases(phases: dict[str, float]) -> dict[str, float]:
    """Raw phase seconds -> the PHASE_GROUPS columns (empty dict when no phases)."""
    if not phases:
        return {}
    return {g: sum(phases.get(p, 0.0) for p in members) for g, members in PHASE_GROUPS.items()}


def record_from_log(log: dict | None) -> dict:
    """The fields of a run record that come from the simulator's JSON log."""
    if not log:
        return {}
    score = log.get("score") or {}
    out = {
        "objects_in_zone": int(score.get("objects_in_zone", 0)),
        "objects_total": int(score.get("objects_total", 0)),
        "sim_time": log.get("sim_time"),
        "time_limit": log.get("time_limit"),
        "timed_out": bool(log.get("timed_out", False)),
        "collisions": len(log.get("collisions") or []),
        "refused_requests": len(counted_refusals(log)),
        "faults_fired": sum(
            1 for e in (log.get("faults") or {}).get("entries", []) if e.get("fired")
        ),
    }
    if "puzzle_parts_total" in score:
        out["puzzle_parts_ok"] = int(score.get("puzzle_parts_ok", 0))
        out["puzzle_parts_total"] = int(score.get("puzzle_parts_total", 0))
    return out


def judge(log: dict | None, failure: str = "") -> tuple[bool, list[str]]:
    """The success rule of every run, for the harness and the end-to-end rostests alike.

    A run succeeds only when it ended by itself (``failure`` is empty: the harness's
    reason when the runner was stopped, failed or left no log), before the time limit,
    with every object in its zone and every puzzle part placed, with no entry at all in
    the simulator's ``collisions`` (a graze of 0.01 mm is a collision: the rule allows
    none; ``touches`` are not collisions) and no refused request (but for the refusals a
    fault schedule injected, marked ``injected`` in the log: `counted_refusals`). Returns
    (success, the reasons it failed, short strings)."""
    reasons = [failure] if failure else []
    if not log:
        return False, reasons or ["no log"]
    if log.get("timed_out"):
        reasons.append("timed out")
    score = log.get("score") or {}
    in_zone, total = int(score.get("objects_in_zone", 0)), int(score.get("objects_total", 0))
    parts_ok, parts = int(score.get("puzzle_parts_ok", 0)), int(score.get("puzzle_parts_total", 0))
    if total + parts == 0:
        reasons.append("nothing to place")
    if in_zone < total:
        reasons.append(f"{in_zone}/{total} objects in zone")
    if parts_ok < parts:
        reasons.append(f"{parts_ok}/{parts} puzzle parts placed")
    collisions = list(log.get("collisions") or [])
    if collisions:
        reasons.append(collisions_reason(collisions))
    refused = counted_refusals(log)
    if refused:
        reasons.append(refused_reason(refused))
    return not reasons, reasons


# The causes a failed run is counted under (issue vocabulary plus the framework's own):
# per object not in its zone, the framework's cause for giving it up ("not found", "no
# grasp", ...: euroc_state_machine.scheduler.CAUSES), "wrong estimate" for one it counted
# as placed, "time" when the time limit ended it; per run, "collision" and "refused".
CAUSE_WRONG_ESTIMATE = CAUSES[Outcome.NOT_IN_ZONE]
CAUSE_COLLISION = "collision"
CAUSE_REFUSED = "refused"
CAUSE_NO_RUN = "run failed"  # the runner died, hung or left no log
CAUSE_UNKNOWN = "unknown"  # not in zone, and the framework's summary says nothing of it


def failure_causes(log: dict | None, objects: list[dict] | None, failure: str = "") -> list[str]:
    """The causes of a run's failure, one per object not in its zone and one per kind of
    rule broken (sorted; empty for a run that succeeded). `objects`: the framework's
    summary (euroc_state_machine.scheduler.read_summary_line), None when it left none."""
    if failure or not log:
        return [CAUSE_NO_RUN]
    framework = {o.get("object"): o for o in objects or [] if isinstance(o, dict)}
    causes = []
    for o in log.get("objects") or []:
        if o.get("in_zone"):
            continue
        mine = framework.get(o.get("name")) or {}
        if mine.get("outcome") == "placed":
            causes.append(CAUSE_WRONG_ESTIMATE)
        elif mine.get("cause"):
            causes.append(str(mine["cause"]))
        else:
            causes.append(CAUSE_TIME if log.get("timed_out") else CAUSE_UNKNOWN)
    if log.get("timed_out") and CAUSE_TIME not in causes:
        causes.append(CAUSE_TIME)
    if log.get("collisions"):
        causes.append(CAUSE_COLLISION)
    if counted_refusals(log):
        causes.append(CAUSE_REFUSED)
    return sorted(causes)


def cause_counts(records: list[dict]) -> dict[str, int]:
    """How often each cause occurs over the records (most frequent first)."""
    counts: dict[str, int] = {}
    for r in records:
        for c in r.get("causes") or []:
            counts[c] = counts.get(c, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def counted_refusals(log: dict) -> list[dict]:
    """The log's refused requests that count against a run: all but those a fault
    schedule injected (the simulator marks them ``"injected": true``)."""
    return [r for r in log.get("refused_requests") or [] if not r.get("injected")]


def failed_record(spec: dict, reason: str) -> dict:
    """The record of a job that left none of its own (its process died, or never ran)."""
    keep = ("key", "scene", "task", "seed", "repeat", "runner", "job_dir")
    success, failures = judge(None, reason)
    return {
        **{k: spec.get(k) for k in keep},
        "status": "failed",
        "success": success,
        "reason": reason,
        "failures": failures,
        "causes": failure_causes(None, None, reason),
        "phases": {},
    }


def collisions_reason(collisions: list[dict]) -> str:
    """The collisions as a reason, e.g. `1 collision: lwr_link_4 with mast`; several name
    each pair once, with its count."""
    pairs: dict[str, int] = {}
    for c in collisions:
        pair = collision_pair(c)
        pairs[pair] = pairs.get(pair, 0) + 1
    n = len(collisions)
    listed = ", ".join(p + (f" ({k}x)" if k > 1 else "") for p, k in pairs.items())
    return f"{n} collision{'s' if n > 1 else ''}: {listed}"


def collision_pair(c: dict) -> str:
    """`lwr_link_4 with mast_link`: the two sides of a logged collision, a robot side by its
    link, any other body by its name. The log names the sides as body and link a and b;
    a flat entry (robot_link, other) reads the same."""

    def side(body, link) -> str:
        return (link or ROBOT_BODY) if body == ROBOT_BODY else str(body)

    if "body_a" in c:
        a = side(c["body_a"], c.get("link_a"))
        return f"{a} with {side(c.get('body_b', '?'), c.get('link_b'))}"
    return f"{c.get('robot_link', '?')} with {c.get('other', '?')}"


def refused_reason(refused: list[dict]) -> str:
    """The refused requests as a reason, `refused: <service>: <why>` (each why cut to 120
    characters)."""
    items = [f"{r.get('service', '?')}: {str(r.get('reason', ''))[:120]}" for r in refused]
    return "refused: " + "; ".join(items)


def sim_times(records: list[dict]) -> tuple[float | None, float | None]:
    """The median and the worst (longest) simulation time of runs (None, None: none)."""
    times = sorted(r["sim_time"] for r in records if _num(r.get("sim_time")))
    if not times:
        return None, None
    return statistics.median(times), times[-1]


def figures(records: list[dict]) -> dict:
    """Runs, successes, objects in zone and collisions summed, sim time median and worst."""
    median, worst = sim_times(records)
    ok = sum(1 for r in records if r.get("success"))
    return {
        "runs": len(records),
        "successes": ok,
        "success_rate": ok / len(records) if records else 0.0,
        "objects_in_zone": sum(r.get("objects_in_zone") or 0 for r in records),
        "objects_total": sum(r.get("objects_total") or 0 for r in records),
        "collisions": sum(r.get("collisions") or 0 for r in records),
        "median_sim_time": median,
        "worst_sim_time": worst,
    }


def summarize(records: list[dict]) -> list[dict]:
    """Per task (in task order, runs without a task last): its `figures`."""
    by_task: dict[object, list[dict]] = {}
    for r in records:
        by_task.setdefault(r.get("task"), []).append(r)
    order = sorted(by_task, key=lambda t: (t is None, t if t is not None else 0))
    return [{"task": task, **figures(by_task[task])} for task in order]


def _num(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _fmt(v, digits: int = 1) -> str:
    if v is None or v == "":
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}f}" if math.isfinite(v) else ""
    return str(v)


def runs_table(records: list[dict]) -> str:
    headers = [
        "run",
        "objects in zone",
        "success",
        "sim time (s)",
        "wall time (s)",
        "real-time factor",
        "recoveries",
        "collisions",
        "status",
        "code",
    ]
    rows = []
    for r in records:
        zone = f"{r.get('objects_in_zone') or 0}/{r.get('objects_total') or 0}"
        if r.get("puzzle_parts_total"):
            zone += f" (+{r.get('puzzle_parts_ok') or 0}/{r['puzzle_parts_total']} parts)"
        if r.get("objects_total") is None and r.get("status") != "ok":
            zone = ""
        rows.append(
            [
                f"`{r['key']}`",
                zone,
                _fmt(bool(r.get("success"))),
                _fmt(r.get("sim_time")),
                _fmt(r.get("wall_time")),
                _fmt(r.get("real_time_factor"), 2),
                _fmt(r.get("recoveries")),
                _fmt(r.get("collisions")),
                r.get("status", ""),
                r.get("commit", ""),
            ]
        )
    return table(headers, rows)


FIGURE_HEADERS = [
    "runs",
    "successes",
    "objects in zone",
    "collisions",
    "sim time median (s)",
    "sim time worst (s)",
]


def _figure_cells(f: dict) -> list[str]:
    return [
        str(f["runs"]),
        str(f["successes"]),
        f"{f['objects_in_zone']}/{f['objects_total']}",
        str(f["collisions"]),
        _fmt(f["median_sim_time"]),
        _fmt(f["worst_sim_time"]),
    ]


def causes_cell(records: list[dict]) -> str:
    """`no grasp 2, collision 1`: the failures of the records by cause."""
    return ", ".join(f"{c} {n}" for c, n in cause_counts(records).items())


def tasks_table(records: list[dict]) -> str:
    rows = []
    by_task: dict[object, list[dict]] = {}
    for r in records:
        by_task.setdefault(r.get("task"), []).append(r)
    for s in summarize(records):
        task = "–" if s["task"] is None else str(s["task"])
        causes = causes_cell(by_task[s["task"]])
        rows.append([task, *_figure_cells(s), f"{100 * s['success_rate']:.0f} %", causes])
    return table(["task", *FIGURE_HEADERS, "success rate", "failures by cause"], rows)


def scenes_table(records: list[dict], not_run: list[dict] = ()) -> str:
    """Per scene: its runs' `figures`. `not_run` (jobs, dicts with `scene`, that should have
    run and did not) are counted beside their scene's runs; a scene none of whose runs
    exist still has its row."""
    by_scene: dict[str, list[dict]] = {}
    missing: dict[str, int] = {}
    for r in records:
        by_scene.setdefault(r.get("scene") or r["key"], []).append(r)
    for job in not_run:
        by_scene.setdefault(job["scene"], [])
        missing[job["scene"]] = missing.get(job["scene"], 0) + 1
    rows = []
    for scene in sorted(by_scene):
        cells = _figure_cells(figures(by_scene[scene]))
        if missing.get(scene):
            cells[0] += f" ({missing[scene]} not run)"
        rows.append([f"`{scene}`", *cells])
    return table(["scene", *FIGURE_HEADERS], rows)


def failure_lines(records: list[dict]) -> list[str]:
    """`- `key` (cause, cause): reason; reason` for every run that did not succeed."""
    lines = []
    for r in records:
        if r.get("success"):
            continue
        causes = f" ({', '.join(r['causes'])})" if r.get("causes") else ""
        why = "; ".join(r.get("failures") or [r.get("reason") or "unknown"])
        lines.append(f"- `{r['key']}`{causes}: {why}")
    return lines


def phases_table(records: list[dict]) -> str:
    groups = list(PHASE_GROUPS)
    rows = []
    for r in records:
        g = group_phases(r.get("phases") or {})
        rows.append([f"`{r['key']}`"] + [_fmt(g.get(name)) if g else "" for name in groups])
    return table(["run"] + groups, rows)


def markdown(records: list[dict], title: str, machine: str, settings: dict) -> str:
    """results.md: the runs, the per-task success rate, the time by phase, the failures."""
    lines = [f"# {title}", "", f"Machine: {machine}.", ""]
    scalars = {k: v for k, v in settings.items() if not isinstance(v, list | dict)}
    if scalars:
        lines += ["Settings: " + ", ".join(f"{k} `{v}`" for k, v in scalars.items()) + ".", ""]
    lines += ["## Runs", "", runs_table(records), ""]
    lines += ["## Success per task", "", tasks_table(records), ""]
    lines += [
        "## Time by phase",
        "",
        "Simulation seconds per phase, from `/euroc_state_machine/status` (empty when the "
        "runner publishes no status).",
        "",
        phases_table(records),
        "",
    ]
    failed = failure_lines(records)
    if failed:
        lines += ["## Failures", "", *failed, ""]
    return "\n".join(lines)


def csv_rows(records: list[dict]) -> tuple[list[str], list[list]]:
    groups = [f"phase_{g}" for g in PHASE_GROUPS]
    headers = list(RUN_COLUMNS) + groups
    rows = []
    for r in records:
        g = group_phases(r.get("phases") or {})
        row = [r.get(c) for c in RUN_COLUMNS]
        row += [g.get(name[len("phase_") :]) if g else None for name in groups]
        rows.append(["" if v is None else v for v in row])
    return headers, rows


def write_csv(records: list[dict], path: Path) -> None:
    headers, rows = csv_rows(records)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(headers)
        w.writerows(rows)


def write_json(records: list[dict], path: Path, machine: str, settings: dict) -> None:
    doc = {
        "machine": machine,
        "settings": settings,
        "runs": records,
        "tasks": summarize(records),
    }
    Path(path).write_text(json.dumps(doc, indent=2, default=str) + "\n", encoding="utf-8")


def load_json(path: Path) -> dict:
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or not isinstance(doc.get("runs"), list):
        raise ValueError(f"{path}: not a harness results.json (no 'runs' list)")
    return doc


def machine_line(docs: list[dict]) -> str:
    """The machines of several results.json documents, each once, in order. A merged
    document's line (`report.machine()` lines, "<machine>; measured <date>", joined by
    "; ") is split into its entries again, so that merging into it repeats none."""
    entries: list[str] = []
    for d in docs:
        for part in str(d.get("machine", "?")).split("; "):
            part = part.strip()
            if part.startswith("measured ") and entries:
                entries[-1] += f"; {part}"
            elif part:
                entries.append(part)
    return "; ".join(dict.fromkeys(entries))


def combine(docs: list[dict]) -> list[dict]:
    """The runs of several results.json documents, sorted by key; each record keeps the
    commit of its document's code (``commit``). A key in two documents raises ValueError:
    shards are disjoint, and a run made twice is a choice the caller makes by passing one."""
    by_key: dict[str, dict] = {}
    for doc in docs:
        for r in doc["runs"]:
            if r["key"] in by_key:
                raise ValueError(f"run {r['key']} appears in two inputs")
            commit = r.get("commit") or doc.get("settings", {}).get("commit", "")
            by_key[r["key"]] = {**r, "commit": commit}
    return [by_key[k] for k in sorted(by_key)]


def agreement(test_records: list[dict], factor1_records: list[dict]) -> list[dict]:
    """Per scene run both at the test factor and at the real-time factor 1: whether the two
    results agree (the same objects in their zones, the same puzzle parts placed, both
    finished, and the same success). Scenes run only one way are left out."""
    test = {r.get("scene"): r for r in test_records}
    out = []
    for f in factor1_records:
        t = test.get(f.get("scene"))
        if t is None:
            continue
        keys = ("objects_in_zone", "objects_total", "puzzle_parts_ok", "status", "success")
        same = all((t.get(k) or 0) == (f.get(k) or 0) for k in keys)
        out.append({"scene": f.get("scene"), "test": t, "factor1": f, "agree": same})
    return out


def agreement_table(rows: list[dict]) -> str:
    headers = [
        "scene",
        "objects in zone (test factor)",
        "objects in zone (factor 1)",
        "sim time test / factor 1 (s)",
        "factor reached at 1",
        "agree",
    ]
    out = []
    for a in rows:
        t, f = a["test"], a["factor1"]
        out.append(
            [
                f"`{a['scene']}`",
                f"{t.get('objects_in_zone') or 0}/{t.get('objects_total') or 0}",
                f"{f.get('objects_in_zone') or 0}/{f.get('objects_total') or 0}",
                f"{_fmt(t.get('sim_time'))} / {_fmt(f.get('sim_time'))}",
                _fmt(f.get("real_time_factor"), 2),
                _fmt(a["agree"]),
            ]
        )
    return table(headers, out)
