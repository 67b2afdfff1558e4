"""bench_icp's ROS-free parts: the inputs it writes, the errors and the tables (no binary)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from euroc_eval import bench_icp as b

XYZ = """# a view
# viewpoint 0.1 0.2 0.3
# pose (row-major 3x4) 1 0 0 0.5 0 1 0 0.25 0 0 1 0.02
# support (plane) 0 0 1 -0.01
0.5 0.25 0.0
0.51 0.26 0.01
"""


def test_read_xyz_and_pcd(tmp_path):
    path = tmp_path / "v.xyz"
    path.write_text(XYZ)
    rec = b.read_xyz(path)
    assert rec["viewpoint"] == ["0.1", "0.2", "0.3"]
    assert rec["support"] == ["0", "0", "1", "-0.01"]
    assert rec["truth"][:3, 3].tolist() == [0.5, 0.25, 0.02]
    assert rec["points"] == [(0.5, 0.25, 0.0), (0.51, 0.26, 0.01)]
    text = b.pcd_text([(p[0], p[1], p[2], (0, 0, 255)) for p in rec["points"]])
    lines = text.splitlines()
    assert "FIELDS x y z rgb" in lines and "POINTS 2" in lines and lines[9] == "DATA ascii"
    assert lines[10:] == ["0.500000 0.250000 0.000000 255", "0.510000 0.260000 0.010000 255"]


def test_view_clouds_seeded():
    pts = [(0.01 * i, 0.0, 0.0) for i in range(14)]
    c1 = b.view_clouds(pts, (255, 0, 0), random.Random(5))
    c2 = b.view_clouds(pts, (255, 0, 0), random.Random(5))
    assert c1 == c2  # the same seed, the same noise
    assert len(c1["rec"]) == 14 + 2  # every 7th point again as grey scatter
    assert sum(c == b.SCATTER_RGB for *_, c in c1["rec"]) == 2
    assert len(c1["twin"]) == 16 + 14  # the object's points again, shifted
    assert c1["twin"][-1][:2] == pytest.approx((0.13 + 0.4, 0.1))
    assert len(c1["noisy"]) == 8
    assert c1["noisy"] != c1["rec"][::2]


def test_description_parses():
    yaml = pytest.importorskip("yaml")
    view = b.View("h", (0, 255, 0), ("handle", 0.25))
    d = yaml.safe_load("objects:\n" + b.shape_yaml("h", view))["objects"]["h"]
    assert d["color"] == "00ff00"
    assert [s["type"] for s in d["shape"]] == ["cylinder", "box", "box"]
    assert d["shape"][2]["pose"][0] == pytest.approx(0.15)


def test_errors_modulo_symmetry_and_twin():
    truth = np.eye(4)
    est = np.eye(4)
    c, s = math.cos(math.radians(92)), math.sin(math.radians(92))
    est[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]  # 92° about z
    est[:3, 3] = [0.4 + 0.003, 0.1, 0.0]  # near the twin
    quarters = "0,0,0.707107,0.707107 0,0,-0.707107,0.707107"  # ±90° about z (x,y,z,w)
    group, axis = b.parse_symmetries(f"x\nsymmetries: {quarters} axis 0,0,0\n")
    pos, ang = b.pose_errors(est, truth, group, axis, twin=True)
    assert pos == pytest.approx(3.0, abs=1e-6) and ang == pytest.approx(2.0, abs=0.01)
    pos, _ = b.pose_errors(est, truth, group, axis, twin=False)
    assert pos > 400
    # with an axis only its direction counts: a turn about it is no error
    group, axis = b.parse_symmetries("symmetries: axis 0,0,1\n")
    assert b.angle_error(truth[:3, :3], est[:3, :3], group, axis) == pytest.approx(0.0, abs=1e-4)


def test_icp_seconds():
    err = "  seeds 0.005 s\n  seed icp     0.133 s\n  ransac 0.1 s\n  dense icp    0.106 s\n"
    assert b.icp_seconds(err) == pytest.approx(0.239)


def run(stem, impl, status=1, pos=1.0, ang=0.5, secs=0.1):
    return dict(stem=stem, variant="rec", start="node", impl=impl, status=status, inl=0.9,
                pos=pos, ang=ang, secs=secs, icp=secs / 2)  # fmt: skip


def test_tables():
    stem = next(iter(b.VIEWS))
    rows = [
        run(stem, "own", pos=1.0),
        run(stem, "own", pos=3.0, ang=4.0),  # a failure: angle
        run(stem, "own", status=0, pos=99.0, ang=99.0),  # NOT_FOUND: not in the errors
        run(stem, "pcl", pos=2.0, secs=0.2),
        run(stem, "pcl", pos=6.0, secs=0.2),  # a failure: position
        run(stem, "pcl", pos=2.0, secs=0.2),
    ]
    own, pcl, ratio = b.summary_rows(rows)
    assert own == ["own", 3, 2, 2, "2.00 / 3.00", "2.25 / 4.00", "0.900", "0.100", "0.050"]
    assert pcl[1:5] == [3, 3, 1, "2.00 / 6.00"]
    assert ratio[0] == "pcl / own" and ratio[4] == "1.00 / 2.00" and ratio[7] == "2.00"
    view = b.view_rows(rows)[0]
    assert view[0] == stem.replace("_tcp_", " ") and view[3] == 2 and view[7] == 1
    assert len(b.view_rows(rows)) == len(b.VIEWS)  # the views without runs: nan
    assert "keep ours" in b.findings(rows)


def test_cases_and_parser():
    cases = b.cases()
    assert len(cases) == len(b.VIEWS) * 9
    assert all(s == "node" for _, v, s in cases if v == "twin")
    args = b.build_parser().parse_args([])
    assert (args.seed, args.reps, args.no_write) == (5, 3, False)
