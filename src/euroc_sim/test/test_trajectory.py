"""Tests of the trajectory law (euroc_sim.trajectory)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.interpolate import PchipInterpolator

from euroc_sim.errors import RequestError
from euroc_sim.trajectory import TcpLimits, _pchip, plan_trajectory

VEL_TOL = 1e-6
ACC_TOL = 1e-6
REVERSAL_LOSS = 5e-3
DT = 1e-3

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def requests(draw, min_via=1, max_via=10, max_joints=12):
    n = draw(st.integers(1, max_joints))
    k = draw(st.integers(min_via, max_via))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    start = rng.uniform(-2.5, 2.5, n)
    path = rng.uniform(-2.5, 2.5, (k, n))
    held = rng.random(n) < 0.2
    path[:, held] = start[held]
    vmax = rng.uniform(0.1, 4.0, n)
    amax = rng.uniform(0.2, 20.0, n)
    return start, path, vmax, amax


def dense(traj):
    t = np.concatenate([np.arange(0.0, traj.duration, DT), traj.times])
    return t, *traj.sample(t)


def bang_coast_bang(d, v, a):
    return 2.0 * math.sqrt(d / a) if d < v * v / a else d / v + v / a


@SETTINGS
@given(requests())
def test_limits_hold_when_sampled_densely(req):
    start, path, vmax, amax = req
    traj = plan_trajectory(start, path, vmax, amax)
    _, q, qd, qdd = dense(traj)
    assert np.all(np.abs(qd) <= vmax * (1.0 + VEL_TOL))
    assert np.all(np.abs(qdd) <= amax * (1.0 + ACC_TOL))
    assert np.all(np.isfinite(q))


@SETTINGS
@given(requests())
def test_passes_through_every_via_point(req):
    start, path, vmax, amax = req
    traj = plan_trajectory(start, path, vmax, amax)
    assert traj.via_times.shape == (path.shape[0],)
    assert np.all(np.diff(traj.via_times) >= 0.0)
    assert traj.via_times[-1] == pytest.approx(traj.duration)
    q = traj.sample(traj.via_times)[0]
    np.testing.assert_allclose(q, path, atol=1e-9, rtol=0)
    q0, qd0, _ = traj.sample(0.0)
    np.testing.assert_array_equal(q0, start)
    np.testing.assert_array_equal(qd0, 0.0)


@SETTINGS
@given(requests())
def test_no_overshoot_between_via_points(req):
    start, path, vmax, amax = req
    traj = plan_trajectory(start, path, vmax, amax)
    points = np.vstack([start, path])
    t, q, _, _ = dense(traj)
    knot_times = np.concatenate([[0.0], traj.via_times])
    for i in range(path.shape[0]):
        inside = (t >= knot_times[i]) & (t <= knot_times[i + 1])
        lo = np.minimum(points[i], points[i + 1]) - 1e-12
        hi = np.maximum(points[i], points[i + 1]) + 1e-12
        assert np.all((q[inside] >= lo) & (q[inside] <= hi))


def _passes_through(points, i):
    before = points[i] - points[i - 1]
    after = points[i + 1] - points[i]
    return np.any((before * after > 0.0) & (np.abs(before) > 1e-3) & (np.abs(after) > 1e-3))


@SETTINGS
@given(requests(min_via=2))
def test_moves_without_stopping_inside(req):
    start, path, vmax, amax = req
    points = np.vstack([start, path])
    assume(all(_passes_through(points, i) for i in range(1, points.shape[0] - 1)))
    traj = plan_trajectory(start, path, vmax, amax)
    t = np.linspace(0.0, traj.duration, 4001)[1:-1]
    speed = np.linalg.norm(traj.sample(t)[1] / vmax, axis=1)
    assert np.all(speed > 0.0)
    assert np.all(np.linalg.norm(traj.sample(traj.via_times[:-1])[1], axis=1) > 0.0)


@SETTINGS
@given(requests())
def test_held_joints_never_move(req):
    start, path, vmax, amax = req
    held = np.all(path == start, axis=0)
    traj = plan_trajectory(start, path, vmax, amax)
    _, q, qd, qdd = dense(traj)
    assert np.all(q[:, held] == start[held])
    assert np.all(qd[:, held] == 0.0)
    assert np.all(qdd[:, held] == 0.0)


@pytest.mark.parametrize(
    "d, v, a",
    [
        (1.0, 1.0, 1.0),
        (0.3, 1.0, 1.0),
        (2.0, 0.5, 3.0),
        (0.01, 2.0, 0.5),
        (3.0, 1.745, 8.7),
        (1e-6, 1.0, 1.0),
        (-1.2, 0.5, 0.25),
    ],
)
def test_single_segment_is_bang_coast_bang(d, v, a):
    traj = plan_trajectory([0.3], [[0.3 + d]], [v], [a])
    assert traj.duration == pytest.approx(bang_coast_bang(abs(d), v, a), rel=1e-3)


def test_straight_segment_in_many_joints_is_bang_coast_bang_of_the_fraction():
    goal = np.array([1.0, 0.5, -0.2])
    vmax = np.array([1.0, 2.0, 0.1])
    amax = np.array([2.0, 2.0, 2.0])
    traj = plan_trajectory(np.zeros(3), [goal], vmax, amax)
    v_frac = np.min(vmax / np.abs(goal))
    a_frac = np.min(amax / np.abs(goal))
    assert traj.duration == pytest.approx(bang_coast_bang(1.0, v_frac, a_frac), rel=1e-3)


def test_at_target_is_a_zero_length_trajectory():
    start = [0.1, 0.2]
    traj = plan_trajectory(start, [[0.1, 0.2], [0.1 + 1e-10, 0.2]], [1.0, 1.0], [1.0, 1.0])
    assert traj.already_at_target
    assert traj.duration == 0.0
    np.testing.assert_array_equal(traj.via_times, [0.0, 0.0])
    q, qd, qdd = traj.sample(0.5)
    np.testing.assert_array_equal(q, start)
    np.testing.assert_array_equal(qd, 0.0)


def test_consecutive_duplicates_share_a_time():
    traj = plan_trajectory([0.0], [[1.0], [1.0], [2.0], [2.0 + 1e-12]], [1.0], [1.0])
    assert traj.via_times[0] == traj.via_times[1]
    assert traj.via_times[2] == traj.via_times[3] == traj.duration


def test_after_the_end_at_rest():
    traj = plan_trajectory([0.0, 0.0], [[1.0, -1.0], [0.5, 0.5]], [1.0, 1.0], [2.0, 2.0])
    q, qd, qdd = traj.sample([traj.duration, traj.duration + 5.0])
    np.testing.assert_array_equal(q, [[0.5, 0.5], [0.5, 0.5]])
    np.testing.assert_array_equal(qd, 0.0)
    np.testing.assert_array_equal(qdd, 0.0)


def test_reversal_stops_at_the_turning_point():
    traj = plan_trajectory([0.0], [[1.0], [0.0]], [1.0], [1.0])
    q, qd, _ = traj.sample(traj.via_times[0])
    assert q[0] == 1.0
    assert abs(qd[0]) < 1e-12
    optimum = 2 * bang_coast_bang(1.0, 1.0, 1.0)
    assert optimum <= traj.duration <= optimum * (1 + REVERSAL_LOSS)


def test_tiny_segment_between_long_ones():
    path = [[1.0, 1.0], [1.0 + 1e-8, 1.0 + 2e-8], [2.0, 3.0]]
    traj = plan_trajectory([0.0, 0.0], path, [1.0, 1.0], [1.0, 1.0])
    _, q, qd, qdd = dense(traj)
    assert np.all(np.abs(qd) <= 1.0 + VEL_TOL)
    assert np.all(np.abs(qdd) <= 1.0 + ACC_TOL)
    np.testing.assert_allclose(traj.sample(traj.via_times)[0], path, atol=1e-9)


def test_zero_limit_joint_must_not_move():
    traj = plan_trajectory([0.0, 0.5], [[1.0, 0.5]], [1.0, 0.0], [1.0, 0.0])
    assert traj.duration > 0.0
    with pytest.raises(RequestError, match=r"joint 1 \(gripper\)"):
        plan_trajectory(
            [0.0, 0.5], [[1.0, 0.6]], [1.0, 0.0], [1.0, 1.0], joint_names=["axis_x", "gripper"]
        )


@pytest.mark.parametrize(
    "start, path, vmax, amax, match",
    [
        ([0.0, 0.0], [[1.0]], [1, 1], [1, 1], r"path\[0\] has 1 values"),
        ([0.0, 0.0], [], [1, 1], [1, 1], "at least one via point"),
        ([0.0, 0.0], [[1.0, math.nan]], [1, 1], [1, 1], r"path\[0\]: joint 1"),
        ([0.0, math.inf], [[1.0, 0.0]], [1, 1], [1, 1], "start: joint 1"),
        ([0.0, 0.0], [[1.0, 0.0]], [1, -1], [1, 1], "velocity limit of joint 1"),
        ([0.0, 0.0], [[1.0, 0.0]], [1, 1], [math.nan, 1], "acceleration limit of joint 0"),
        ([0.0, 0.0], [[1.0, 0.0]], [1], [1, 1], "velocity limits: expected 2"),
        ([], [[1.0]], [1], [1], "start must be"),
    ],
)
def test_invalid_requests_are_refused(start, path, vmax, amax, match):
    with pytest.raises(RequestError, match=match):
        plan_trajectory(start, path, vmax, amax)


@pytest.mark.parametrize("v", [1e-3, 1e-300])
def test_velocity_limit_tiny_for_the_path(v):
    # the fuzzer's move_along_joint_path / get_timing_along_joint_path with a velocity
    # limit of 1e-3 on 7 joints moving 1 rad took 530 000 grid points (15 s, 1.4 GB) under
    # the simulator's lock; 1e-6 would have exhausted the memory
    with pytest.raises(RequestError, match="too long for its velocity limits"):
        plan_trajectory(np.zeros(7), [np.ones(7)], np.full(7, v), np.ones(7))


def test_acceleration_limit_1e_140():
    # the fuzzer's get_timing_along_joint_path (lwr_joint_6, cam_tilt): 7.5e69 s to the
    # last via point, which no ROS time holds (rospy failed to send the answer)
    with pytest.raises(RequestError, match="would take 7.46e.69 s"):
        plan_trajectory([0.0, 0.0], [[0.0, 0.0], [2.22, 0.139]], [1.79, 1.02], [0.18, 1e-140])


def test_slow_paths_within_the_bounds_are_timed():
    traj = plan_trajectory(np.zeros(7), [np.ones(7)], np.full(7, 0.01), np.ones(7))
    assert traj.duration == pytest.approx(100.0, rel=1e-3)


def test_deterministic():
    rng = np.random.default_rng(7)
    args = (rng.uniform(-1, 1, 9), rng.uniform(-1, 1, (6, 9)), np.ones(9), 2 * np.ones(9))
    a = plan_trajectory(*args)
    b = plan_trajectory(*args)
    assert a.duration == b.duration
    np.testing.assert_array_equal(a.positions, b.positions)


def test_own_pchip_matches_scipy():
    rng = np.random.default_rng(3)
    s = np.cumsum(rng.uniform(0.1, 2.0, 8))
    y = rng.uniform(-1, 1, (8, 4))
    coef = _pchip(s, y)
    ref = PchipInterpolator(s, y, axis=0)
    for k in range(7):
        d = np.linspace(0.0, s[k + 1] - s[k], 11)[:, None]
        c = coef[k]
        ours = c[0] + d * (c[1] + d * (c[2] + d * c[3]))
        np.testing.assert_allclose(ours, ref(s[k] + d[:, 0]), atol=1e-12)


def test_sampling_scalar_and_vector_agree():
    traj = plan_trajectory([0.0, 0.0], [[1.0, 2.0], [-1.0, 0.5]], [1.0, 2.0], [3.0, 1.0])
    t = np.linspace(-0.1, traj.duration + 0.1, 37)
    q, qd, qdd = traj.sample(t)
    for i, ti in enumerate(t):
        qi, qdi, qddi = traj.sample(ti)
        np.testing.assert_array_equal(qi, q[i])
        np.testing.assert_array_equal(qdi, qd[i])
        np.testing.assert_array_equal(qddi, qdd[i])


def test_velocity_is_derivative_of_position():
    traj = plan_trajectory(
        [0.0, 0.0, 0.0],
        [[1.0, 2.0, 0.1], [-1.0, 0.5, 0.3], [0.0, 0.0, 1.0]],
        [1.0, 2.0, 0.5],
        [3.0, 1.0, 2.0],
    )
    t = np.linspace(0.01, traj.duration - 0.01, 500)
    eps = 1e-6
    q_plus = traj.sample(t + eps)[0]
    q_minus = traj.sample(t - eps)[0]
    np.testing.assert_allclose((q_plus - q_minus) / (2 * eps), traj.sample(t)[1], atol=1e-5)


def _planar_fk(q):
    a = q[0]
    b = q[0] + q[1]
    p = np.array([0.5 * math.cos(a) + 0.4 * math.cos(b), 0.5 * math.sin(a) + 0.4 * math.sin(b), 0])
    c, s = math.cos(b), math.sin(b)
    return p, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tcp_rates(traj, t):
    q = traj.sample(t)[0]
    frames = [_planar_fk(qi) for qi in q]
    p = np.array([f[0] for f in frames])
    yaw = np.unwrap(np.array([math.atan2(f[1][1, 0], f[1][0, 0]) for f in frames]))
    dt = np.diff(t)[:, None]
    v = np.diff(p, axis=0) / dt
    w = np.diff(yaw) / dt[:, 0]
    acc = np.diff(v, axis=0) / dt[1:]
    return np.linalg.norm(v, axis=1), np.abs(w), np.linalg.norm(acc, axis=1)


def test_tcp_limits_slow_the_motion_down():
    start, path = [0.0, 0.5], [[1.5, -0.5], [2.5, 1.0]]
    vmax, amax = [2.0, 2.0], [10.0, 10.0]
    free = plan_trajectory(start, path, vmax, amax)
    v_free, w_free, a_free = _tcp_rates(free, np.linspace(0, free.duration, 4000))
    tcp = TcpLimits(_planar_fk, max_velocity=0.3, max_angular_velocity=0.8, max_acceleration=1.0)
    limited = plan_trajectory(start, path, vmax, amax, tcp=tcp)
    assert limited.duration > free.duration
    assert v_free.max() > 0.3 and a_free.max() > 1.0
    v, w, acc = _tcp_rates(limited, np.linspace(0, limited.duration, 4000))
    assert v.max() <= 0.3 * 1.01
    assert w.max() <= 0.8 * 1.01
    assert acc.max() <= 1.0 * 1.05
    np.testing.assert_allclose(limited.sample(limited.via_times)[0], path, atol=1e-9)


def test_tcp_limits_are_validated():
    with pytest.raises(RequestError, match="tcp_limits"):
        plan_trajectory(
            [0.0, 0.0], [[1.0, 1.0]], [1, 1], [1, 1], tcp=TcpLimits(_planar_fk, max_velocity=-1.0)
        )
