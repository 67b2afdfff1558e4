"""The offline vision re-run's parsing and judgement (no ROS, no locate_offline run)."""

import math

import numpy as np
import pytest

from euroc_eval.bench_vision import pose6_to_matrix
from euroc_eval.offline_vision import (
    changes,
    judge,
    parse_args,
    parse_output,
    summary,
    support_plane,
)

CUBE_SYMS = "0,0,0.707107,0.707107 0,0,1,0 0,0,-0.707107,0.707107"


def line(t):
    return "1 0.9 1 0.12 " + " ".join(f"{v:.9f}" for v in t[:3, :].ravel())


def test_parse_output_reads_the_pose_and_the_symmetries():
    t = pose6_to_matrix([0.1, -0.2, 0.03, 0.0, 0.0, 0.4])
    status, secs, pose, discrete, axis = parse_output(
        line(t), f"656 colour points; \nsymmetries: {CUBE_SYMS} axis 0,0,0\n"
    )
    assert (status, secs) == (1, pytest.approx(0.12))
    assert np.allclose(pose, t, atol=1e-8)
    assert len(discrete) == 3 and axis is None
    *_, axis = parse_output(line(t), "symmetries: 1,0,0,0 axis 0,0,1\n")
    assert axis == [0.0, 0.0, 1.0]


def test_parse_output_says_what_is_missing():
    with pytest.raises(ValueError, match="no pose"):
        parse_output("usage: locate_offline ...", "")
    with pytest.raises(ValueError, match="no symmetries"):
        parse_output(line(np.eye(4)), "no symmetries line\n")


def test_judge_is_modulo_the_symmetries_and_relative_to_the_tcp():
    truth = pose6_to_matrix([0.5, 0.2, 0.025, 0.0, 0.0, 0.3])
    quarter = pose6_to_matrix([0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2])
    est = truth @ quarter @ pose6_to_matrix([0.001, 0.0, 0.0, 0.0, 0.0, math.radians(2)])
    discrete = [[float(v) for v in q.split(",")] for q in CUBE_SYMS.split()]
    # The TCP in tf 1 cm off the true one, the estimate (in tf's frame) as far off.
    tcp_true = pose6_to_matrix([0.5, 0.2, 0.3, math.pi, 0.0, 0.0])
    shift = pose6_to_matrix([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    meta = {"truth": truth.tolist(), "mode": "tcp", "tcp_true": tcp_true.tolist()}
    meta["tcp_belief"] = (shift @ tcp_true).tolist()
    e = judge(shift @ est, meta, discrete, None)
    pos, ang, rel_pos, rel_ang = (e[k] for k in ("pos_mm", "ang_deg", "rel_pos_mm", "rel_ang_deg"))
    assert ang == pytest.approx(2.0, abs=1e-6)
    assert pos == pytest.approx(np.linalg.norm((shift @ est)[:3, 3] - truth[:3, 3]) * 1000)
    assert pos > 9.0
    assert rel_pos == pytest.approx(1.0, abs=1e-6) and rel_ang == pytest.approx(2.0, abs=1e-6)
    # without the symmetries: the quarter turn; a scene view: no errors relative to the TCP
    plain = judge(est, dict(meta, mode="scene"), [], None)
    assert plain["ang_deg"] > 80.0 and "rel_ang_deg" not in plain


def test_support_plane_is_the_table_as_the_believed_tcp_saw_it():
    # The table (z = 0) seen through a TCP believed 2 deg tilted and 1 cm high: the plane in
    # the believed world carries the same turn and shift.
    tcp_true = pose6_to_matrix([0.4, 0.1, 0.3, math.pi, 0.0, 0.0])
    err = pose6_to_matrix([0.0, 0.0, 0.01, math.radians(2), 0.0, 0.0])
    meta = {"mode": "tcp", "tcp_true": tcp_true.tolist(), "tcp_belief": (err @ tcp_true).tolist()}
    a, b, c, d = support_plane(meta)
    assert np.allclose([a, b, c], err[:3, :3] @ [0.0, 0.0, 1.0])
    # points of the true table, moved as the belief moves them, lie on it
    for x, y in ((0.4, 0.1), (0.6, -0.2)):
        q = err @ [x, y, 0.0, 1.0]
        assert a * q[0] + b * q[1] + c * q[2] + d == pytest.approx(0.0, abs=1e-12)
    # what the node saw wins; the scene views: z = 0
    assert support_plane(dict(meta, support=[0, 0, 1, -0.002])) == [0, 0, 1, -0.002]
    assert support_plane({"mode": "scene"}) == [0.0, 0.0, 1.0, 0.0]


def test_summary_and_changes():
    rows = [
        {
            "scene": "task1_v1",
            "calib": False,
            "mode": "tcp",
            "object": "a",
            "status": 1,
            "time": 0.2,
            "pos_mm": 1.0,
            "ang_deg": 0.5,
            "rel_pos_mm": 1.0,
            "rel_ang_deg": 0.5,
        },
        {
            "scene": "task2_v1_1",
            "calib": True,
            "mode": "tcp",
            "object": "b",
            "status": 1,
            "time": 0.4,
            "pos_mm": 9.0,
            "ang_deg": 1.0,
            "rel_pos_mm": 2.0,
            "rel_ang_deg": 5.0,
        },
        {"scene": "task2_v1_1", "calib": True, "mode": "tcp", "object": "c", "status": 0},
        {"scene": "old_dump", "calib": None, "mode": "tcp", "object": "d", "status": 0},
    ]
    text = "\n".join(summary(rows))
    assert "tcp   calib. errors no  found 1/1" in text
    assert "tcp   calib. errors yes found 1/2" in text
    assert "rel. TCP mm 2.00/2.00 deg 5.00/5.00" in text
    assert "tcp   calib. errors ?   found 0/1" in text  # a dump that does not say
    after = [dict(rows[1], rel_ang_deg=1.0), rows[0]]
    better, worse = changes(rows, after)
    assert better[0] == "task2_v1_1 tcp b: 5.00 -> 1.00"
    assert worse[0] == "task1_v1 tcp a: 0.50 -> 0.50"


def test_overrides_count_before_and_after_the_options():
    for argv in (["d", "a=1", "b=2", "--mode", "tcp"], ["d", "--mode", "tcp", "a=1", "b=2"]):
        args = parse_args(argv)
        assert args.overrides == ["a=1", "b=2"] and args.mode == "tcp"
