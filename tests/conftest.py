"""Runs every rostest file of this folder as a pytest item.

Each `*.test` file is run with `rostest` (its own ROS master on a free port; loopback
only, as env.sh sets it: euroc_common.loopback.preload_env) and its junit results are
read back: the item fails with every failed testcase's message, so that pytest's closing
line counts the integration tests too. The ``*_check.py`` files of this folder are rostest
nodes, not pytest modules; its ``test_*.py`` files are pytest modules (ROS-free). Every
rostest item is marked `integration`, the end-to-end runs also `e2e` (`pytest -m "not
e2e"` leaves them out).

A failed rostest's report says first what the run did (failure_report). Each rostest's
whole output is kept in build/rostest_logs/<name>.log, and the closing
summary of an end-to-end run (the state machine's outcome per object, its last simulated
time) is printed before pytest's own closing line, so that a CI log says how the runs went.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest
from rostest_report import failure_report, read_results, run_summary

from euroc_common.loopback import preload_env

# an end-to-end run may use its whole 600 s limit at a real-time factor near 0.7
ROSTEST_TIMEOUT = float(os.environ.get("EUROC_ROSTEST_TIMEOUT", "1500"))
LOG_DIR = Path(__file__).resolve().parents[1] / "build" / "rostest_logs"
_SUMMARIES: list[str] = []


def pytest_terminal_summary(terminalreporter):
    if _SUMMARIES:
        terminalreporter.section("end-to-end runs")
        for line in _SUMMARIES:
            terminalreporter.write_line(line)


def pytest_collect_file(parent, file_path: Path):
    if file_path.suffix == ".test":
        return RostestFile.from_parent(parent, path=file_path)
    return None


class RostestFile(pytest.File):
    def collect(self):
        item = RostestItem.from_parent(self, name=self.path.stem)
        item.add_marker(pytest.mark.integration)
        if self.path.stem.startswith("end_to_end"):
            item.add_marker(pytest.mark.e2e)
        yield item


class RostestFailure(Exception):
    pass


def _stop_group(proc: subprocess.Popen, home: str) -> None:
    """SIGINT to rostest's process group (roslaunch shuts its nodes down), then SIGKILL to
    the group and to every process still running with the run's ROS_HOME (roslaunch's
    nodes each have a session of their own)."""
    for sig, wait in ((signal.SIGINT, 15.0), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.communicate(timeout=wait)
            break
        except subprocess.TimeoutExpired:
            continue
    # roslaunch starts each node in a session of its own: find them by their ROS_HOME
    mark = f"ROS_HOME={home}".encode()
    for env_file in Path("/proc").glob("[0-9]*/environ"):
        try:
            if mark in env_file.read_bytes().split(b"\0"):
                os.kill(int(env_file.parent.name), signal.SIGKILL)
        except (OSError, ValueError):
            continue


class RostestItem(pytest.Item):
    def runtest(self):
        with tempfile.TemporaryDirectory(prefix="rostest_") as home:
            # the loopback preload by env.sh's rule, also when this process's environment
            # lost it (importing euroc_eval.ray_jobs sets EUROC_LOOPBACK_ONLY=0 for Ray)
            env = preload_env(dict(os.environ, ROS_HOME=home))
            env.pop("ROS_MASTER_URI", None)
            cmd = ["rostest", str(self.path)]
            # its own session: on a timeout every node it launched goes with it (killing
            # rostest alone leaves them running, and their load fails the tests after it)
            proc = subprocess.Popen(
                cmd,
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                start_new_session=True,
            )
            try:
                out, err = proc.communicate(timeout=ROSTEST_TIMEOUT)
            except subprocess.TimeoutExpired as exc:
                _stop_group(proc, home)
                raise RostestFailure(f"rostest timed out after {ROSTEST_TIMEOUT:.0f} s") from exc
            proc.stdout, proc.stderr = out, err
            with contextlib.suppress(OSError):
                LOG_DIR.mkdir(parents=True, exist_ok=True)
                (LOG_DIR / f"{self.path.stem}.log").write_text(out + err, encoding="utf-8")
            summary = run_summary(self.path.stem, out)
            if summary:
                _SUMMARIES.append(summary)
            cases, failures = read_results(Path(home) / "test_results")
            self.user_properties.append(("rostest_cases", cases))
            if proc.returncode != 0 or failures or cases == 0:
                raise RostestFailure(failure_report(proc.returncode, cases, failures, out, err))

    def repr_failure(self, excinfo):
        if isinstance(excinfo.value, RostestFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, 0, f"rostest {self.path.name}"
