"""The planning benchmark's split of our planning time (no ROS, synthetic records)."""

import pytest

from euroc_eval.bench_planning import time_split


def rec(time, ompl, simplify, verify):
    return {"time": time, "split": {"ompl": ompl, "simplify": simplify, "verify": verify}}


def test_the_split_adds_up_to_all_of_the_time_and_names_the_rest():
    rows = {
        "a": {
            "results": {"RRTConnect": [rec(1.0, 0.5, 0.2, 0.1)], "baseline": [rec(9.0, 0, 0, 0)]}
        },
        "b": {"results": {"RRTConnect": [rec(1.0, 0.1, 0.6, 0.2)]}},
    }
    (row,) = time_split(rows)
    name, n, total, ompl, simplify, verify, rest = row
    assert (name, n, total) == ("RRTConnect", 2, 2.0)
    assert ompl == pytest.approx(30.0) and simplify == pytest.approx(40.0)
    assert verify == pytest.approx(15.0) and rest == pytest.approx(15.0)
    assert time_split({"a": {"results": {}}}) == []
