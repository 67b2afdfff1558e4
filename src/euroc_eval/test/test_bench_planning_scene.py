"""The planning benchmark's steps on one scene (SceneBench, no ROS): the queries planned
by ours and by the baseline, and the RRTConnect chain executed until a path fails."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from euroc_eval import bench_planning
from euroc_eval.bench_planning import PLANNERS, SceneBench


class FakeCore:
    """MotionCore's planner: every plan found in 0.1 s, its time split advanced."""

    def __init__(self):
        self.planner = SimpleNamespace(timing={"ompl": 0.0, "simplify": 0.0, "verify": 0.0})
        self.kin = None
        self.asked = []

    def plan_to_joints(self, qs, qg, group, name, budget):
        self.asked.append((name, group, budget))
        self.planner.timing["ompl"] += 0.05
        path = np.array([qs, qg])
        return SimpleNamespace(
            ok=True, planning_time=0.1, checks=7, length=1.0, path=path, waypoints=path
        )


def bench_of(queries, core=None, client=None):
    bench = object.__new__(SceneBench)
    bench.scene, bench.queries = "sc", queries
    bench.core, bench.world, bench.client = core or FakeCore(), None, client
    bench.desc, bench.limits = SimpleNamespace(log_filename="euroc_c2s1_sc.log"), ["limits"]
    return bench


def test_only_the_named_queries_are_planned_by_ours_and_by_the_baseline(monkeypatch, capsys):
    q = [np.full(9, float(i)) for i in range(4)]
    monkeypatch.setattr(
        bench_planning,
        "baseline_plan",
        lambda world, kin, qs, qg, budget: (False, 10.0, None, 99),
    )
    bench = bench_of(list(zip(q[:-1], q[1:], strict=True)))
    results = bench.plan({"sc": {1}, "other": {0}})
    assert set(results) == {*PLANNERS, "baseline"}
    for name in PLANNERS:
        (rec,) = results[name]
        assert rec["query"] == 1 and rec["ok"] and rec["split"]["ompl"] == pytest.approx(0.05)
        assert np.array_equal(rec["path"], np.array([q[1], q[2]]))
    assert bench.core.asked == [(n, "all", bench_planning.BUDGET) for n in PLANNERS]
    (base,) = results["baseline"]
    assert (base["ok"], base["length"], base["checks"], base["query"]) == (False, 0, 99, 1)
    out = capsys.readouterr().out
    assert out.startswith("sc query 1: RRTConnect ok 100 ms") and "baseline FAIL 10000 ms" in out


class FakeClient:
    def __init__(self, reasons, log_dir, collisions):
        self.reasons, self.log_dir, self.collisions = list(reasons), log_dir, collisions
        self.moved = []

    def move(self, joints, points, limits=()):
        self.moved.append((joints, len(points), limits))
        return self.reasons.pop(0)

    def save_log(self):
        log = {"collisions": self.collisions}
        (self.log_dir / "euroc_c2s1_sc.json").write_text(json.dumps(log), encoding="utf-8")


def chain(*oks):
    return {"RRTConnect": [{"ok": ok, "path": np.zeros((3, 9))} for ok in oks]}


def test_the_chain_runs_until_a_path_was_not_found_and_the_log_gives_the_collisions(tmp_path):
    client = FakeClient(["path finished"] * 3, tmp_path, ["lwr_link_4 with wall"])
    bench = bench_of([], client=client)
    assert bench.execute(chain(True, True, False, True), tmp_path) == (2, ["lwr_link_4 with wall"])
    assert client.moved == [(SceneBench.JOINTS, 2, ["limits"])] * 2


def test_the_chain_stops_at_a_path_the_simulator_did_not_finish(tmp_path, capsys):
    client = FakeClient(["path finished", "stopped: collision"], tmp_path, [])
    bench = bench_of([], client=client)
    assert bench.execute(chain(True, True, True), tmp_path) == (1, [])
    assert capsys.readouterr().out == "sc: execution stopped: stopped: collision\n"
