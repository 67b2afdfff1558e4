"""Runs the gtest binaries of euroc_vision under pytest, one pytest item per gtest case, so
that pytest's count includes them and each failing gtest case fails here.

The binaries are ordinary build targets (CATKIN_ENABLE_TESTING is off in our build);
`bash scripts/setup.sh` builds them into devel/lib/euroc_vision/.
"""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
BINARIES = ["euroc_vision_gtest"]


def _find(name: str) -> Path | None:
    for folder in (REPO / "devel" / "lib" / "euroc_vision", REPO / "build" / "euroc_vision"):
        path = folder / name
        if path.is_file():
            return path
    return None


def _list_cases() -> list:
    params = []
    for name in BINARIES:
        binary = _find(name)
        if binary is None:
            params.append(pytest.param(name, None, id=f"{name}-not-built"))
            continue
        out = subprocess.run(
            [str(binary), "--gtest_list_tests"], capture_output=True, text=True, timeout=60
        ).stdout
        suite = ""
        for line in out.splitlines():
            if not line.strip():
                continue
            if not line.startswith(" "):
                suite = line.strip()
            else:
                case = f"{suite}{line.split('#')[0].strip()}"
                params.append(pytest.param(name, case, id=case))
    return params


@pytest.mark.parametrize(("name", "case"), _list_cases())
def test_gtest_case(name, case, tmp_path):
    binary = _find(name)
    if binary is None or case is None:
        pytest.skip(f"{name} is not built: run `bash scripts/setup.sh` first")
    report = tmp_path / "report.xml"
    proc = subprocess.run(
        [str(binary), f"--gtest_filter={case}", f"--gtest_output=xml:{report}"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert report.exists(), (
        f"{name} wrote no report (exit {proc.returncode}):\n{proc.stdout[-3000:]}"
    )
    cases = list(ET.parse(report).getroot().iter("testcase"))
    assert cases, f"{case} did not run"
    failures = [f.get("message", "") for c in cases for f in c.findall("failure")]
    assert not failures and proc.returncode == 0, "\n".join(failures) or proc.stdout[-3000:]
