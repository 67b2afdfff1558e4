"""What a rostest's output says, for tests/conftest.py: the closing summary of an
end-to-end run, the state machine's last transitions, a failed run's report (most telling
first: a CI log may keep only its head and its tail) and the junit results. ROS-free; its
own module, not conftest.py, so that tests import it by a name no other folder's
conftest takes."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

# "[INFO] [wall, sim]: [euroc_state_machine] ..." of rospy's log lines
_SIM_STAMP = re.compile(r"^\[\s*\w+\]\s*\[[0-9.]+,\s*([0-9.]+)\]: \[euroc_state_machine\]")


def run_summary(name: str, output: str) -> str:
    """The state machine's last simulated time and its closing summary in ``output``
    ('' when the output has none: not an end-to-end run)."""
    lines = output.splitlines()
    last = 0.0  # the latest stamp: stdout and stderr may come joined in either order
    for ln in lines:
        m = _SIM_STAMP.match(ln)
        if m:
            last = max(last, float(m.group(1)))
    start = next((i for i, ln in enumerate(lines) if "] summary of " in ln), None)
    if start is None:
        return ""
    block = [lines[start].split("] summary of ", 1)[1]]
    for ln in lines[start + 1 :]:
        if not ln.startswith("  "):
            break
        block.append(ln.strip())
    return f"{name}: ended at {last:.1f} s of simulated time; " + "; ".join(block)


def state_trail(output: str, count: int = 30) -> list[str]:
    """The state machine's last ``count`` transitions and warnings in ``output`` (its
    stdout and stderr joined), in simulated time, each cut to 300 characters."""
    keep = []
    for ln in output.splitlines():
        m = _SIM_STAMP.match(ln)
        if m and ("->" in ln or "WARN" in ln or "ERROR" in ln):
            keep.append((float(m.group(1)), ln[:300]))
    keep.sort(key=lambda item: item[0])  # stdout and stderr each keep their own order
    return [ln for _, ln in keep[-count:]]


def failure_report(code: int, cases: int, failures: list[str], out: str, err: str) -> str:
    """A failed rostest's report, most telling first (a CI log may keep only its head and
    its tail): the junit failures, the run's closing summary, the state machine's last
    transitions, then the tails of stdout and stderr, each on its own."""
    parts = [
        f"rostest exit {code}, {cases} testcases, {len(failures)} failed:",
        "\n".join(failures) or "(no junit failure recorded)",
    ]
    summary = run_summary("run", out + "\n" + err)
    if summary:
        parts.append(summary)
    trail = state_trail(out + "\n" + err)
    if trail:
        parts += ["--- the state machine's last transitions ---", *trail]
    for name, text in (("stdout", out), ("stderr", err)):
        parts += [f"--- {name} (tail) ---", *text.splitlines()[-40:]]
    return "\n".join(parts)


def read_results(folder: Path) -> tuple[int, list[str]]:
    """(test nodes run, failures) of a rostest's junit folder. rostest writes one
    ``rostest-<file>.xml`` with a case per test node, and each node's own cases, with their
    failures, into ``rosunit-<test name>.xml``: nodes are counted in the first, failures
    read from every file."""
    cases, failures = 0, []
    for xml_file in sorted(folder.rglob("*.xml")):
        try:
            root = ET.parse(xml_file).getroot()
        except ET.ParseError as exc:
            failures.append(f"{xml_file.name}: unreadable junit ({exc})")
            continue
        for case in root.iter("testcase"):
            cases += xml_file.name.startswith("rostest-")
            for bad in list(case.findall("failure")) + list(case.findall("error")):
                text = (bad.get("message") or "") + "\n" + (bad.text or "")
                failures.append(f"{case.get('classname')}.{case.get('name')}: {text.strip()}")
    return cases, failures
