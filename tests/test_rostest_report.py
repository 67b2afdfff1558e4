"""A failed rostest's report says first what the run did (tests/rostest_report.py), and its
failures are read from every junit file rostest writes.

A CI log may keep only the head and the tail of a failure, so the report puts the junit
failures, the run's closing summary and the state machine's last transitions (in
simulated time, stdout and stderr merged) before the raw tails of the two streams.
"""

from __future__ import annotations

from rostest_report import failure_report, read_results, run_summary, state_trail

SM = "[euroc_state_machine]"
OUT = "\n".join(
    [
        f"[INFO] [100.0, 10.000000]: {SM} -> locate red_handle",
        f"[INFO] [101.0, 12.500000]: {SM} locate red_handle -> success (2.5 s): found",
        "[INFO] [101.5, 12.600000]: [euroc_motion] holding nothing",
        f"[INFO] [102.0, 30.000000]: {SM} summary of task4_v1_1:",
        "  red_handle: not placed after 3 attempt(s)",
        "[INFO] [102.0, 30.000000]: done",
    ]
)
ERR = f"[WARN] [101.2, 11.000000]: {SM} observer: condition 0 fired"


def test_the_trail_merges_both_streams_in_simulated_time():
    trail = state_trail(OUT + "\n" + ERR)
    assert [ln.split(",")[1].split("]")[0].strip() for ln in trail] == [
        "10.000000",
        "11.000000",
        "12.500000",
    ]
    assert not any("euroc_motion" in ln for ln in trail)


def test_the_summary_ends_at_the_latest_stamp_of_either_stream():
    summary = run_summary("e2e", ERR + "\n" + OUT)
    assert summary.startswith("e2e: ended at 30.0 s of simulated time; task4_v1_1:")
    assert "red_handle: not placed after 3 attempt(s)" in summary


def test_a_report_without_junit_failures_still_says_what_the_run_did():
    report = failure_report(2, 1, [], OUT, ERR).splitlines()
    assert report[:2] == ["rostest exit 2, 1 testcases, 0 failed:", "(no junit failure recorded)"]
    assert report[2].startswith("run: ended at 30.0 s")
    trail_at = report.index("--- the state machine's last transitions ---")
    assert trail_at < report.index("--- stdout (tail) ---") < report.index("--- stderr (tail) ---")
    assert report[-1] == ERR


ROSTEST_XML = (
    '<testsuite errors="0" failures="0" tests="1"><testcase classname="rostest.runner.RosTest"'
    ' name="testend_to_end_task4" /></testsuite>'
)
ROSUNIT_XML = (
    '<testsuite errors="0" failures="1" tests="1"><testcase classname="__main__.EndToEnd"'
    ' name="test_runs_a_scene_whose_file_is_gone"><failure type="AssertionError">'
    "red_handle: not in its zone</failure></testcase></testsuite>"
)


def test_a_failure_in_the_nodes_own_junit_file_fails_the_item(tmp_path):
    """rostest's own file says "ok" for a node whose unittest failed; the node's failure
    is in rosunit-<name>.xml beside it."""
    (tmp_path / "euroc_tests").mkdir()
    (tmp_path / "euroc_tests" / "rostest-end_to_end_task4.xml").write_text(ROSTEST_XML)
    (tmp_path / "euroc_tests" / "rosunit-end_to_end_task4.xml").write_text(ROSUNIT_XML)
    cases, failures = read_results(tmp_path)
    assert cases == 1
    assert failures == [
        "__main__.EndToEnd.test_runs_a_scene_whose_file_is_gone: red_handle: not in its zone"
    ]
