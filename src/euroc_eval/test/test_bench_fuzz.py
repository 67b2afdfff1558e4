"""bench fuzz: the fuzzer's report, as rostest printed it, read back into its table."""

from pathlib import Path

from euroc_eval import bench_fuzz

# an excerpt of rostest's output with the report echoed into it; {ping}: the last ping
REPORT = (Path(__file__).parent / "fixtures" / "fuzz_report.txt").read_text()


def test_the_report_is_read_back_with_the_nodes_lost():
    rep = bench_fuzz.parse_report(REPORT.format(ping="good rosnode ping /euroc_motion"))
    assert rep.wall == 190.0
    assert rep.rows["/euroc_motion/move_linear"] == dict(
        requests=13, ok=0, error=13, client=0, cancelled=0, exception=0, internal=0, timeout=0
    )
    assert rep.rows["all"]["requests"] == 15 and rep.lost == []
    text = bench_fuzz.report_text(rep, "abc1234")
    assert "| /euroc_motion/move_linear | 13 | 0 | 13 |" in text
    assert "| **all** | 15 |" in text and "lost: none" in text
    rep = bench_fuzz.parse_report(REPORT.format(ping="BAD rosnode ping /euroc_motion"))
    assert rep.lost == ["/euroc_motion"]
    assert "lost: /euroc_motion" in bench_fuzz.report_text(rep, "abc1234")


def test_of_two_reports_the_last_is_read():
    first = REPORT.format(ping="BAD rosnode ping /euroc_motion")
    rep = bench_fuzz.parse_report(first + REPORT.format(ping="good rosnode ping /euroc_motion"))
    assert rep.lost == [] and rep.rows["all"]["requests"] == 15


def test_without_a_report_nothing_is_written(tmp_path, capsys):
    log = tmp_path / "out.log"
    log.write_text("rostest: no such file\n")
    assert bench_fuzz.main(["--from-log", str(log), "--no-write"]) == 1
    assert "no fuzzer report" in capsys.readouterr().err
