"""Benchmark reports: Markdown tables, the machine they ran on, docs/benchmarks.md sections.

Each benchmark rewrites only its own section of `docs/benchmarks.md`, between the
markers `<!-- section:NAME -->` and `<!-- /section:NAME -->`.
"""

from __future__ import annotations

import os
import platform
import re
import subprocess
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[4]
BENCHMARKS_MD = REPO / "docs" / "benchmarks.md"


def machine() -> str:
    """One line naming the machine: CPU model, cores, memory, OS, date."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo", encoding="utf-8") as f:
            kb = int(f.readline().split()[1])
            mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    osname = platform.platform(terse=True)
    try:
        osname = (
            subprocess.run(
                ["sh", "-c", ". /etc/os-release && echo $PRETTY_NAME"],
                capture_output=True,
                text=True,
                check=False,
            ).stdout.strip()
            or osname
        )
    except OSError:
        pass
    date = datetime.now(UTC).strftime("%Y-%m-%d")
    return f"{cpu}, {os.cpu_count()} cores{mem}, {osname}; measured {date}"


def table(headers: list[str], rows: list[list]) -> str:
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def write_section(name: str, title: str, body: str, path: Path = BENCHMARKS_MD) -> None:
    """Replaces (or appends) the section `name` of docs/benchmarks.md."""
    begin, end = f"<!-- section:{name} -->", f"<!-- /section:{name} -->"
    block = f"{begin}\n## {title}\n\n{body.strip()}\n{end}"
    text = path.read_text(encoding="utf-8") if path.exists() else "# Benchmarks\n"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _m: block, text)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
