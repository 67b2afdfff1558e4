"""GJK gaps between convex primitives against closed forms."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_description.poses import make_transform, rpy_to_matrix
from euroc_motion.convex import Convex, gap, held_rigid_gap, separation


def _random_pose(rng, spread=0.1):
    return make_transform(
        rpy_to_matrix(*rng.uniform(-math.pi, math.pi, 3)), rng.uniform(-spread, spread, 3)
    )


def _point_to_box(p, T, size):
    q = (p - T[:3, 3]) @ T[:3, :3]
    return float(np.linalg.norm(np.maximum(np.abs(q) - np.asarray(size) / 2, 0.0)))


def _point_to_cylinder(p, T, r, length):
    q = (p - T[:3, 3]) @ T[:3, :3]
    radial = max(math.hypot(q[0], q[1]) - r, 0.0)
    return math.hypot(radial, max(abs(q[2]) - length / 2, 0.0))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_sphere_gaps_equal_the_closed_forms(seed):
    """A sphere's gap to a box or a cylinder is its centre's distance less its radius."""
    rng = np.random.default_rng(seed)
    rad = rng.uniform(0.005, 0.05)
    ball = Convex("sphere", make_transform(t=rng.uniform(-0.15, 0.15, 3)), (rad,))
    c = ball.T[:3, 3]
    size = tuple(rng.uniform(0.01, 0.1, 3))
    box = Convex("box", _random_pose(rng), size)
    want = max(_point_to_box(c, box.T, size) - rad, 0.0)
    assert abs(gap(ball, box) - want) < 1e-6
    r, length = rng.uniform(0.005, 0.05), rng.uniform(0.01, 0.2)
    cyl = Convex("cylinder", _random_pose(rng), (r, length))
    want = max(_point_to_cylinder(c, cyl.T, r, length) - rad, 0.0)
    assert abs(gap(ball, cyl) - want) < 1e-6
    assert abs(gap(cyl, ball) - want) < 1e-6


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_aligned_box_gaps_equal_the_closed_form(seed):
    """Two boxes with parallel edges: the gap is the norm of the per-axis gaps; a bound
    answer (``enough``) is no smaller than ``enough`` when the gap is not."""
    rng = np.random.default_rng(seed)
    R = rpy_to_matrix(*rng.uniform(-math.pi, math.pi, 3))
    a_size, b_size = rng.uniform(0.01, 0.1, 3), rng.uniform(0.01, 0.1, 3)
    offset = rng.uniform(-0.12, 0.12, 3)
    a = Convex("box", make_transform(R, np.zeros(3)), tuple(a_size))
    b = Convex("box", make_transform(R, R @ offset), tuple(b_size))
    want = float(np.linalg.norm(np.maximum(np.abs(offset) - (a_size + b_size) / 2, 0.0)))
    assert abs(gap(a, b) - want) < 1e-6
    for enough in (0.5 * want, 2.0 * want + 1e-3):
        got = gap(a, b, enough)
        assert got >= enough - 1e-9 if want >= enough else abs(got - want) < 1e-6
    d = R @ np.eye(3)[int(np.argmax(np.abs(offset) - (a_size + b_size) / 2))]
    d = d * np.sign(d @ (b.T[:3, 3] - a.T[:3, 3]))
    assert separation(b, a, d) <= want + 1e-9


def test_overlap_and_touch_are_zero_and_the_nearest_body_is_named():
    a = Convex("box", np.eye(4), (0.05, 0.05, 0.05))
    assert gap(a, Convex("cylinder", make_transform(t=(0, 0, 0.06)), (0.01, 0.08))) == 0.0
    assert gap(a, Convex("box", make_transform(t=(0.05, 0, 0)), (0.05, 0.05, 0.05))) < 1e-7
    tilted = Convex(
        "box", make_transform(rpy_to_matrix(0, math.pi / 4, 0), (0, 0, 0.06)), (0.02,) * 3
    )
    assert abs(gap(a, tilted) - (0.06 - 0.025 - 0.01 * math.sqrt(2))) < 1e-6
    far = Convex("sphere", make_transform(t=(0.3, 0, 0)), (0.01,))
    near = Convex("sphere", make_transform(t=(0, 0, 0.045)), (0.01,))
    g, frame = held_rigid_gap([("far", far), ("near", near)], [a])
    assert frame == "near" and abs(g - 0.01) < 1e-9
    assert held_rigid_gap([], [a]) == (math.inf, "")
