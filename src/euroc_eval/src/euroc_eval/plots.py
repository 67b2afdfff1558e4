"""The harness's plots (matplotlib, Agg, PNG): success per task, time per object, time
split by phase. Numbers in (run records), files out."""

from __future__ import annotations

import math
from pathlib import Path

from euroc_eval.results import PHASE_GROUPS, group_phases, summarize

PLOTS = ("success_per_task.png", "time_per_object.png", "time_by_phase.png")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def success_per_task(records: list[dict], path: Path) -> None:
    plt = _pyplot()
    s = summarize(records)
    labels = [f"task {t['task']}" if t["task"] is not None else "other" for t in s]
    rates = [100.0 * t["success_rate"] for t in s]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    bars = ax.bar(labels, rates, color="tab:green")
    for bar, t in zip(bars, s, strict=True):
        ax.annotate(
            f"{t['successes']}/{t['runs']}",
            (bar.get_x() + bar.get_width() / 2, bar.get_height()),
            ha="center",
            va="bottom",
            fontsize=8,
        )
    ax.set_ylim(0, 110)
    ax.set_ylabel("success rate (%)")
    ax.set_title("Success per task")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def time_per_object(records: list[dict], path: Path) -> None:
    """Simulation time per object set down in its zone, per run (none placed: marked)."""
    plt = _pyplot()
    keys, values, marks = [], [], []
    for r in records:
        n, t = r.get("objects_in_zone") or 0, r.get("sim_time")
        keys.append(r["key"])
        ok = n > 0 and isinstance(t, int | float) and math.isfinite(t)
        values.append(t / n if ok else 0.0)
        marks.append(not ok)
    fig, ax = plt.subplots(figsize=(max(5, 0.5 * len(keys) + 2), 3.5))
    bars = ax.bar(range(len(keys)), values, color="tab:blue")
    for bar, none in zip(bars, marks, strict=True):
        if none:
            ax.annotate(
                "none placed",
                (bar.get_x() + bar.get_width() / 2, 0),
                ha="center",
                va="bottom",
                fontsize=7,
                rotation=90,
            )
    ax.set_xticks(range(len(keys)), keys, rotation=45, ha="right", fontsize=7)
    ax.set_ylim(0, max(values, default=0.0) * 1.1 or 1.0)
    ax.set_ylabel("sim time per object in zone (s)")
    ax.set_title("Time per object")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def time_by_phase(records: list[dict], path: Path) -> None:
    """Stacked bars of simulation seconds per phase group, per run."""
    plt = _pyplot()
    keys = [r["key"] for r in records]
    grouped = [group_phases(r.get("phases") or {}) for r in records]
    fig, ax = plt.subplots(figsize=(max(5, 0.5 * len(keys) + 2), 3.5))
    if not any(grouped):
        ax.text(
            0.5,
            0.5,
            "no phase data\n(no /euroc_state_machine/status)",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
    else:
        bottom = [0.0] * len(keys)
        for group in PHASE_GROUPS:
            vals = [g.get(group, 0.0) for g in grouped]
            ax.bar(range(len(keys)), vals, bottom=bottom, label=group)
            bottom = [b + v for b, v in zip(bottom, vals, strict=True)]
        ax.legend(fontsize=7)
    ax.set_xticks(range(len(keys)), keys, rotation=45, ha="right", fontsize=7)
    ax.set_ylabel("simulation time (s)")
    ax.set_title("Time by phase")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_plots(records: list[dict], folder: Path) -> list[Path]:
    folder = Path(folder)
    out = [folder / name for name in PLOTS]
    success_per_task(records, out[0])
    time_per_object(records, out[1])
    time_by_phase(records, out[2])
    return out
