"""Service fuzzer benchmark: the report of `tests/fuzz_services.test` as a table.

    python -m euroc_eval.bench fuzz                    # runs the rostest (about 4 minutes)
    python -m euroc_eval.bench fuzz --from-log FILE    # a report printed before, e.g.
                                                       # build/rostest_logs/fuzz_services.log

Per service or action: the requests tried, and how each ended (a success, an error in its
error field, not serializable by the client, cancelled, an exception, an internal error,
past its bound); then the nodes that answered no ping afterwards (the goal: none lost). The
requests and their bounds are the fuzzer's (tests/fuzz_services_check.py); the table goes
to docs/benchmarks.md, section Service fuzzer.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from euroc_eval.report import REPO, machine, table, write_section

COLUMNS = ["requests", "ok", "error", "client", "cancelled", "exception", "internal", "timeout"]
_ROW = re.compile(r"^(/\S+|all)\s+" + r"\s+".join([r"(\d+)"] * len(COLUMNS)) + r"\s")
_PING = re.compile(r"\b(good|BAD) rosnode ping (\S+)")
_WALL = re.compile(r"fuzz_services: (\d+) s wall")
RUN_TIMEOUT = 900.0  # s of wall time for the whole rostest


@dataclass
class FuzzReport:
    rows: dict[str, dict[str, int]] = field(default_factory=dict)  # per service, "all"
    pings: dict[str, bool] = field(default_factory=dict)  # node -> answered
    wall: float | None = None

    @property
    def lost(self) -> list[str]:
        return [n for n, ok in self.pings.items() if not ok]


def parse_report(text: str) -> FuzzReport:
    """The last report in ``text`` (a rostest output or a node's log); empty rows when
    there is none."""
    starts = [m.start() for m in _WALL.finditer(text)]
    if starts:
        text = text[starts[-1] :]
    out = FuzzReport()
    wall = _WALL.search(text)
    out.wall = float(wall.group(1)) if wall else None
    for line in text.splitlines():
        m = _ROW.match(line.strip())
        if m:
            out.rows[m.group(1)] = dict(zip(COLUMNS, map(int, m.groups()[1:]), strict=True))
        for ok, node in _PING.findall(line):
            out.pings[node] = ok == "good"
    return out


def report_text(rep: FuzzReport, commit: str) -> str:
    rows = [[name, *(r[c] for c in COLUMNS)] for name, r in rep.rows.items() if name != "all"]
    if "all" in rep.rows:
        rows.append(["**all**", *(rep.rows["all"][c] for c in COLUMNS)])
    lost = rep.lost
    nodes = (
        f"Nodes pinged afterwards: {len(rep.pings)}; lost: "
        + (", ".join(lost) if lost else "none")
        + "."
    )
    wall = f"; wall {rep.wall:.0f} s" if rep.wall is not None else ""
    return "\n\n".join(
        [
            f"Machine: {machine()}. Commit `{commit}`; `tests/fuzz_services.test` (seeded "
            f"hypothesis requests on an idle task1_v1){wall}.",
            table(["service or action", *COLUMNS], rows),
            nodes,
            "ok: answered with a success; error: answered with an error in its error field "
            "(a bad request refused); client: rospy could not serialize the request, which "
            "was never sent (a value its field's type cannot hold); "
            "cancelled: a call cancelled at the fuzzer's bound that then ended; "
            "exception, internal, timeout: a call that raised, an internal error answered, "
            "no answer within the bound. Any of the last three, or a node lost, fails the "
            "test.",
        ]
    )


def run_rostest() -> str:
    """Runs the fuzzer's rostest; its output (the report echoed into it)."""
    done = subprocess.run(
        ["rostest", str(REPO / "tests" / "fuzz_services.test")],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT,
        check=False,
    )
    return done.stdout + done.stderr


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m euroc_eval.bench fuzz", description=__doc__)
    p.add_argument("--from-log", default="", help="read a printed report instead of running")
    p.add_argument("--commit", default="", help="the commit the report is of (default: HEAD)")
    p.add_argument("--no-write", dest="write", action="store_false")
    return p


def main(argv=None) -> int:
    from euroc_eval.harness import code_commit

    args = build_parser().parse_args(argv)
    text = Path(args.from_log).read_text(encoding="utf-8") if args.from_log else run_rostest()
    rep = parse_report(text)
    if not rep.rows:
        print("bench fuzz: no fuzzer report found", file=sys.stderr)
        return 1
    out = report_text(rep, args.commit or code_commit())
    print(out)
    if args.write:
        write_section("fuzz", "Service fuzzer", out)
    return 0 if not rep.lost else 1


if __name__ == "__main__":
    raise SystemExit(main())
