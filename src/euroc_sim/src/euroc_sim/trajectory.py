"""The trajectory law behind move_along_joint_path and get_timing_along_joint_path.

The geometric path is a shape-preserving piecewise cubic (PCHIP) through the start and
the via points, parameterised by chord length in joint space scaled by the velocity
limits. It is timed by the time-optimal profile of the path speed under the joint (and
optional TCP) velocity and acceleration limits, at rest only at both ends. The law is
described in docs/trajectory_and_scoring.md. Pure numpy, deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from euroc_sim.errors import RequestError

DUPLICATE_TOL = 1e-9
GRID_PER_SEGMENT = 20
MAX_STEP = 0.005
MAX_PATH_SPEED_SQ = 1e12
TCP_FK_POINTS = 1000
# The most grid points of one trajectory: a path its velocity limits make longer is
# refused before the grid is built (the grid grows as the path's length over the limits:
# 1 rad on 7 joints at 1e-3 rad/s took 530 000 points, 15 s and 1.4 GB; at 1e-6 rad/s it
# would exhaust the memory). 100 000 is a path of about 500 s along one joint at full speed.
MAX_GRID_POINTS = 100_000
# The longest trajectory, s (a day: far beyond any scene's time limit; its via times must
# fit a ROS time). Tiny acceleration limits on a short path make it 1e69 s and more.
MAX_DURATION = 86_400.0


@dataclass(frozen=True)
class TcpLimits:
    """Cartesian limits of the TCP; a limit of 0 is ignored.

    ``fk(q) -> (position[3], rotation 3x3)`` takes the configuration of the path's joints.
    """

    fk: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    max_velocity: float = 0.0
    max_angular_velocity: float = 0.0
    max_acceleration: float = 0.0
    max_angular_acceleration: float = 0.0

    def limits(self) -> tuple[float, float, float, float]:
        return (
            self.max_velocity,
            self.max_angular_velocity,
            self.max_acceleration,
            self.max_angular_acceleration,
        )

    def active(self) -> bool:
        return any(v > 0.0 for v in self.limits())


class Trajectory:
    """A timed trajectory; ``sample(t)`` is cheap (two binary searches) and vectorised."""

    def __init__(self, start, end, via_times, moving, vmax, grid=None):
        self._start = np.array(start, dtype=float)
        self._end = np.array(end, dtype=float)
        self._moving = np.array(moving, dtype=bool)
        self.vmax = np.array(vmax, dtype=float)
        self.via_times = np.array(via_times, dtype=float)
        self.n_joints = self._start.size
        if grid is None:
            self._t = np.zeros(1)
            self.duration = 0.0
            self.times = np.zeros(1)
            self.positions = self._start[None, :].copy()
            return
        (self._knot_s, self._coef, self._s, self._x, self._u, self._t, self._seg) = grid
        self._sqrt_x = np.sqrt(self._x)
        self.duration = float(self._t[-1])
        self.times = self._t.copy()
        self.positions = self.sample(self._t)[0]

    @property
    def already_at_target(self) -> bool:
        return self.duration == 0.0

    @property
    def end(self) -> np.ndarray:
        return self._end.copy()

    @property
    def path_parameter(self) -> tuple[np.ndarray, np.ndarray]:
        """The grid of the path parameter s and the squared path speed x = ṡ² on it."""
        if self.already_at_target:
            return np.zeros(1), np.zeros(1)
        return self._s.copy(), self._x.copy()

    def sample(self, t):
        """Position, velocity and acceleration at time(s) t: each [n] or [len(t), n]."""
        t_arr = np.asarray(t, dtype=float)
        scalar = t_arr.ndim == 0
        if scalar:
            return self._sample_one(float(t_arr))
        t_arr = np.atleast_1d(t_arr)
        m = t_arr.size
        q = np.empty((m, self.n_joints))
        qd = np.zeros((m, self.n_joints))
        qdd = np.zeros((m, self.n_joints))
        before = t_arr <= 0.0
        after = t_arr >= self.duration
        inside = ~(before | after)
        q[before] = self._start
        q[after & ~before] = self._end
        if np.any(inside):
            ti = t_arr[inside]
            i = np.clip(np.searchsorted(self._t, ti, side="right") - 1, 0, self._s.size - 2)
            tau = ti - self._t[i]
            u = self._u[i]
            sd = np.maximum(self._sqrt_x[i] + u * tau, 0.0)
            s = np.minimum(self._s[i] + self._sqrt_x[i] * tau + 0.5 * u * tau * tau, self._s[i + 1])
            seg = self._seg[i]
            d = s - self._knot_s[seg]
            c = self._coef[seg]
            dd = d[:, None]
            pos = c[:, 0] + dd * (c[:, 1] + dd * (c[:, 2] + dd * c[:, 3]))
            der = c[:, 1] + dd * (2.0 * c[:, 2] + 3.0 * dd * c[:, 3])
            der2 = 2.0 * c[:, 2] + 6.0 * dd * c[:, 3]
            rows = np.flatnonzero(inside)
            q[np.ix_(rows, self._moving)] = pos
            q[np.ix_(rows, ~self._moving)] = self._start[~self._moving]
            qd[np.ix_(rows, self._moving)] = der * sd[:, None]
            qdd[np.ix_(rows, self._moving)] = der * u[:, None] + der2 * (sd * sd)[:, None]
        return q, qd, qdd

    def _sample_one(self, t: float):
        zero = np.zeros(self.n_joints)
        if t <= 0.0:
            return self._start.copy(), zero, zero.copy()
        if t >= self.duration:
            return self._end.copy(), zero, zero.copy()
        i = min(int(np.searchsorted(self._t, t, side="right")) - 1, self._s.size - 2)
        tau = t - self._t[i]
        u = self._u[i]
        root = self._sqrt_x[i]
        sd = max(root + u * tau, 0.0)
        s = min(self._s[i] + root * tau + 0.5 * u * tau * tau, self._s[i + 1])
        seg = self._seg[i]
        d = s - self._knot_s[seg]
        c0, c1, c2, c3 = self._coef[seg]
        q = self._start.copy()
        qd = zero
        qdd = zero.copy()
        der = c1 + d * (2.0 * c2 + 3.0 * d * c3)
        q[self._moving] = c0 + d * (c1 + d * (c2 + d * c3))
        qd[self._moving] = der * sd
        qdd[self._moving] = der * u + (2.0 * c2 + 6.0 * d * c3) * (sd * sd)
        return q, qd, qdd

    def max_abs_velocity(self, dt: float = 1e-3) -> np.ndarray:
        """Largest |velocity| per joint, sampled every dt."""
        return np.max(np.abs(self.sample(self._dense(dt))[1]), axis=0)

    def max_abs_acceleration(self, dt: float = 1e-3) -> np.ndarray:
        """Largest |acceleration| per joint, sampled every dt."""
        return np.max(np.abs(self.sample(self._dense(dt))[2]), axis=0)

    def _dense(self, dt: float) -> np.ndarray:
        return np.concatenate([np.arange(0.0, self.duration, dt), self._t])


def plan_trajectory(
    start,
    path,
    vmax,
    amax,
    tcp: TcpLimits | None = None,
    grid_per_segment: int = GRID_PER_SEGMENT,
    max_step: float = MAX_STEP,
    joint_names: Sequence[str] | None = None,
) -> Trajectory:
    """Time-optimal trajectory from start through the via points of path.

    start [n], path [k][n], vmax [n], amax [n]: the limits in force (the caller passes
    the smaller of the request's and the scene's). A joint with a zero limit must not
    move. Raises RequestError naming what is wrong.
    """
    start, path, vmax, amax = _validate(start, path, vmax, amax, joint_names)
    _validate_tcp(tcp)
    if grid_per_segment < 1 or not max_step > 0.0:
        raise ValueError("grid_per_segment must be >= 1 and max_step > 0")
    points = np.vstack([start[None, :], path])
    moving = np.max(np.abs(points - start), axis=0) > DUPLICATE_TOL
    frozen = moving & ((vmax <= 0.0) | (amax <= 0.0))
    if np.any(frozen):
        j = _namer(joint_names)(int(np.flatnonzero(frozen)[0]))
        raise RequestError(f"{j} has a zero velocity or acceleration limit but must move")
    knots, point_to_knot = _knots(points, moving)
    end = np.where(moving, points[-1], start)
    if len(knots) == 1:
        return Trajectory(start, end, np.zeros(path.shape[0]), moving, vmax)

    y = points[knots][:, moving]
    v = vmax[moving]
    a = amax[moving]
    with np.errstate(over="ignore", invalid="ignore"):  # tiny limits: refused below
        lengths = np.linalg.norm(np.diff(y / v, axis=0), axis=1)
    knot_s = np.concatenate([[0.0], np.cumsum(lengths)])
    coef = _pchip(knot_s, y)

    grid = float(np.sum(np.maximum(grid_per_segment, np.ceil(lengths / max_step))))
    if not grid <= MAX_GRID_POINTS:  # also NaN: lengths that overflow
        raise RequestError(
            f"the path is too long for its velocity limits: {grid:.3g} grid points "
            f"(at most {MAX_GRID_POINTS}; a path of about {MAX_GRID_POINTS * max_step:g} s "
            "along one joint at full speed)"
        )
    counts = np.maximum(grid_per_segment, np.ceil(lengths / max_step).astype(int))
    s_parts = [knot_s[:1]]
    for k, cnt in enumerate(counts):
        s_parts.append(np.linspace(knot_s[k], knot_s[k + 1], cnt + 1)[1:])
    s = np.concatenate(s_parts)
    seg = np.repeat(np.arange(counts.size), counts)
    knot_grid = np.concatenate([[0], np.cumsum(counts)])
    h = np.diff(s)

    cap = _velocity_caps(coef, knot_s, s, seg, v)
    rows = [_joint_rows(coef, knot_s, s, seg, a)]
    if tcp is not None and tcp.active():
        stride = max(1, math.ceil(s.size / TCP_FK_POINTS))
        coarse = np.unique(np.concatenate([np.arange(0, s.size, stride), [s.size - 1]]))
        q_coarse = np.repeat(start[None, :], coarse.size, axis=0)
        q_coarse[:, moving] = _evaluate(coef, knot_s, _seg_of_point(seg)[coarse], s[coarse])[0]
        tcp_cap, tcp_rows = _tcp_constraints(tcp, q_coarse, s, coarse)
        cap = np.minimum(cap, tcp_cap)
        rows.extend(tcp_rows)
    A, B, C = (np.concatenate(parts, axis=1) for parts in zip(*rows, strict=True))
    x = _time_optimal(A, B, C, cap)

    root = np.sqrt(x)
    dt = 2.0 * h / np.maximum(root[:-1] + root[1:], 1e-300)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    u = np.diff(x) / (2.0 * h)
    if not t[-1] <= MAX_DURATION:
        raise RequestError(
            f"the path would take {t[-1]:.3g} s (at most {MAX_DURATION:g}): its acceleration "
            "limits are too small for it"
        )
    via_times = t[knot_grid[point_to_knot[1:]]]
    return Trajectory(start, end, via_times, moving, vmax, grid=(knot_s, coef, s, x, u, t, seg))


def _validate_tcp(tcp: TcpLimits | None) -> None:
    if tcp is None:
        return
    names = (
        "translational velocity",
        "rotational velocity",
        "translational acceleration",
        "rotational acceleration",
    )
    for name, value in zip(names, tcp.limits(), strict=True):
        if not (math.isfinite(value) and value >= 0.0):
            raise RequestError(f"tcp_limits: {name} must be finite and >= 0, got {value}")


def _knots(points: np.ndarray, moving: np.ndarray) -> tuple[list[int], np.ndarray]:
    """The via points that move some moving joint by more than DUPLICATE_TOL from the
    previous knot (the start is one), and for each point the knot it belongs to."""
    knots = [0]
    point_to_knot = np.zeros(points.shape[0], dtype=int)
    for i in range(1, points.shape[0]):
        step = np.abs(points[i, moving] - points[knots[-1], moving])
        if np.max(step, initial=0.0) > DUPLICATE_TOL:
            knots.append(i)
        point_to_knot[i] = len(knots) - 1
    return knots, point_to_knot


def _namer(joint_names):
    def name(j: int) -> str:
        if joint_names is not None and j < len(joint_names):
            return f"joint {j} ({joint_names[j]})"
        return f"joint {j}"

    return name


def _validate(start, path, vmax, amax, joint_names):
    names = _namer(joint_names)
    try:
        start = np.asarray(start, dtype=float)
        path = np.asarray(path, dtype=float)
        vmax = np.asarray(vmax, dtype=float)
        amax = np.asarray(amax, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RequestError(f"path or limits are not numeric arrays: {exc}") from exc
    if start.ndim != 1 or start.size == 0:
        raise RequestError(f"start must be a non-empty vector, got shape {start.shape}")
    n = start.size
    if path.ndim == 1 and path.size == n:
        path = path[None, :]
    if path.ndim != 2 or path.shape[0] == 0:
        raise RequestError(f"path must hold at least one via point of {n} values")
    for i, row in enumerate(path):
        if row.size != n:
            raise RequestError(f"path[{i}] has {row.size} values, expected {n}")
    for what, arr in (("velocity limits", vmax), ("acceleration limits", amax)):
        if arr.shape != (n,):
            raise RequestError(f"{what}: expected {n} values, got shape {arr.shape}")
    for j in range(n):
        if not math.isfinite(start[j]):
            raise RequestError(f"start: {names(j)} is not finite")
        for what, arr in (("velocity limit", vmax), ("acceleration limit", amax)):
            if not math.isfinite(arr[j]) or arr[j] < 0.0:
                raise RequestError(f"{what} of {names(j)} must be finite and >= 0, got {arr[j]}")
    bad = ~np.isfinite(path)
    if np.any(bad):
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise RequestError(f"path[{i}]: {names(j)} is not finite")
    return start, path, vmax, amax


def _pchip(s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Coefficients [segment, power 0..3, joint] of the monotone cubic Hermite through y(s).

    Interior slopes are the weighted harmonic mean of the neighbouring secants (zero at a
    local extremum), end slopes the shape-preserving three-point estimate, so that each
    piece stays between the values at its two ends.
    """
    h = np.diff(s)[:, None]
    delta = np.diff(y, axis=0) / h
    slope = np.zeros_like(y)
    if y.shape[0] == 2:
        slope[:] = delta[0]
    else:
        h0, h1 = h[:-1], h[1:]
        d0, d1 = delta[:-1], delta[1:]
        w0, w1 = 2.0 * h1 + h0, h1 + 2.0 * h0
        same = d0 * d1 > 0.0
        num = (w0 + w1) * d0 * d1
        den = w0 * d1 + w1 * d0
        slope[1:-1] = np.divide(num, den, out=np.zeros_like(num), where=same)
        slope[0] = _end_slope(h[0], h[1], delta[0], delta[1])
        slope[-1] = _end_slope(h[-1], h[-2], delta[-1], delta[-2])
    coef = np.empty((y.shape[0] - 1, 4, y.shape[1]))
    m0, m1 = slope[:-1], slope[1:]
    coef[:, 0] = y[:-1]
    coef[:, 1] = m0
    coef[:, 2] = (3.0 * delta - 2.0 * m0 - m1) / h
    coef[:, 3] = (m0 + m1 - 2.0 * delta) / (h * h)
    return coef


def _end_slope(h0, h1, d0, d1):
    m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    m = np.where(np.sign(m) != np.sign(d0), 0.0, m)
    return np.where((np.sign(d0) != np.sign(d1)) & (np.abs(m) > 3.0 * np.abs(d0)), 3.0 * d0, m)


def _seg_of_point(seg: np.ndarray) -> np.ndarray:
    """Segment of each grid point, given the segment of each grid interval."""
    return np.concatenate([seg, seg[-1:]])


def _evaluate(coef, knot_s, seg, s):
    c = coef[seg]
    d = (s - knot_s[seg])[:, None]
    pos = c[:, 0] + d * (c[:, 1] + d * (c[:, 2] + d * c[:, 3]))
    der = c[:, 1] + d * (2.0 * c[:, 2] + 3.0 * d * c[:, 3])
    der2 = 2.0 * c[:, 2] + 6.0 * d * c[:, 3]
    return pos, der, der2


def _velocity_caps(coef, knot_s, s, seg, v):
    """Largest x = ṡ² per grid point such that no joint exceeds its velocity limit.

    The bound uses the exact maximum of |q'(s)| over each grid interval (q' is a
    quadratic there); since x is linear in s on an interval, it holds everywhere.
    """
    c = coef[seg]
    lo = (s[:-1] - knot_s[seg])[:, None]
    hi = (s[1:] - knot_s[seg])[:, None]
    c1, c2, c3 = c[:, 1], c[:, 2], c[:, 3]

    def der(d):
        return c1 + d * (2.0 * c2 + 3.0 * d * c3)

    peak = np.maximum(np.abs(der(lo)), np.abs(der(hi)))
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(c3 != 0.0, -c2 / (3.0 * c3), lo)
    vertex = np.clip(vertex, lo, hi)
    peak = np.maximum(peak, np.abs(der(vertex)))
    with np.errstate(divide="ignore"):
        interval_cap = np.min(np.where(peak > 0.0, (v / peak) ** 2, np.inf), axis=1)
    interval_cap = np.minimum(interval_cap, MAX_PATH_SPEED_SQ)
    cap = np.empty(s.size)
    cap[0] = interval_cap[0]
    cap[-1] = interval_cap[-1]
    cap[1:-1] = np.minimum(interval_cap[:-1], interval_cap[1:])
    return cap


def _joint_rows(coef, knot_s, s, seg, a):
    """Acceleration limits as rows |A x_i + B x_{i+1}| <= C for every grid interval.

    On an interval the joint acceleration q'(s) s̈ + q''(s) ṡ² is a quadratic in s; it
    is bounded by its three Bernstein coefficients, each linear in (x_i, x_{i+1}), so
    bounding those bounds it on the whole interval.
    """
    h = np.diff(s)[:, None]
    terms = []
    for lam in (0.0, 0.5, 1.0):
        _, der, der2 = _evaluate(coef, knot_s, seg, s[:-1] + lam * h[:, 0])
        terms.append((-der / (2.0 * h) + der2 * (1.0 - lam), der / (2.0 * h) + der2 * lam))
    (a0, b0), (am, bm), (a1, b1) = terms
    control = [(a0, b0), (2.0 * am - 0.5 * (a0 + a1), 2.0 * bm - 0.5 * (b0 + b1)), (a1, b1)]
    C = np.broadcast_to(a, a0.shape)
    return (
        np.hstack([A for A, _ in control]),
        np.hstack([B for _, B in control]),
        np.hstack([C] * len(control)),
    )


def _rotvec_steps(R: np.ndarray) -> np.ndarray:
    """World-frame rotation vectors from R[i] to R[i+1] (small steps)."""
    rel = np.einsum("nij,nkj->nik", R[1:], R[:-1])
    w = 0.5 * np.stack(
        [rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]],
        axis=1,
    )
    sin = np.linalg.norm(w, axis=1)
    cos = 0.5 * (np.trace(rel, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(sin, cos)
    scale = np.where(sin > 1e-12, angle / np.maximum(sin, 1e-300), 1.0)
    return w * scale[:, None]


def _tcp_constraints(tcp: TcpLimits, q_coarse: np.ndarray, s: np.ndarray, coarse: np.ndarray):
    """Velocity caps and acceleration rows of the TCP, by finite differences.

    The TCP is evaluated at the grid points ``coarse`` (a subset of the grid, at most
    TCP_FK_POINTS of them). Velocities: the chord of each coarse interval divided by its
    length gives |dp/ds|, which bounds x on the whole interval. Accelerations: on each
    grid interval the TCP acceleration p'·s̈ + p''·ṡ² (p' from the chord, p'' from
    neighbouring chords, both of the coarse interval holding it) is kept within
    limit/√3 in each world axis at the middle of the interval, which bounds its norm.
    """
    frames = [tcp.fk(q) for q in q_coarse]
    P = np.array([np.asarray(f[0], dtype=float).reshape(3) for f in frames])
    R = np.array([np.asarray(f[1], dtype=float)[:3, :3] for f in frames])
    v_lin, v_rot, a_lin, a_rot = tcp.limits()
    hc = np.diff(s[coarse])[:, None]
    owner = np.searchsorted(coarse, np.arange(s.size - 1), side="right") - 1
    h = np.diff(s)[:, None]
    derivs = ((np.diff(P, axis=0) / hc, v_lin, a_lin), (_rotvec_steps(R) / hc, v_rot, a_rot))
    cap = np.full(s.size, np.inf)
    rows = []
    for d1, vlim, alim in derivs:
        if vlim > 0.0:
            rate = np.linalg.norm(d1, axis=1)
            with np.errstate(divide="ignore"):
                icap = np.where(rate > 0.0, (vlim / rate) ** 2, np.inf)[owner]
            cap[:-1] = np.minimum(cap[:-1], icap)
            cap[1:] = np.minimum(cap[1:], icap)
        if alim > 0.0:
            d2 = np.zeros_like(d1)
            if d1.shape[0] > 1:
                second = np.diff(d1, axis=0) / (0.5 * (hc[:-1] + hc[1:]))
                weight = np.zeros((d1.shape[0], 1))
                d2[:-1] += second
                d2[1:] += second
                weight[:-1] += 1.0
                weight[1:] += 1.0
                d2 /= weight
            v1, v2 = d1[owner], d2[owner]
            A = -v1 / (2.0 * h) + 0.5 * v2
            B = v1 / (2.0 * h) + 0.5 * v2
            rows.append((A, B, np.full(A.shape, alim / math.sqrt(3.0))))
    return cap, rows


def _time_optimal(A, B, C, cap):
    """Largest feasible x = ṡ² per grid point, at rest at both ends.

    Each interval i is constrained by rows |A x_i + B x_{i+1}| <= C and by x <= cap.
    Each row bounds x_{i+1} to a band y in [-beta + delta x, beta + delta x]. A backward
    pass computes the largest x_i from which the end is still reachable (eliminating
    x_{i+1} by pairing every upper line with every lower line), a forward pass then
    takes the largest reachable x_{i+1} from x_0 = 0.
    """
    n_int = A.shape[0]
    b = np.abs(B)
    a = A * np.sign(B)
    flat = b <= 1e-12 * (np.abs(A) + b)
    safe_b = np.where(flat, 1.0, b)
    beta = np.where(flat, np.inf, C / safe_b)
    delta = np.where(flat, 0.0, -a / safe_b)

    fixed = cap[:-1].copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = np.where(flat & (A != 0.0), C / np.abs(A), np.inf)
        falling = np.where(delta < 0.0, beta / -delta, np.inf)
    fixed = np.minimum(fixed, np.minimum(direct, falling).min(axis=1))
    m = A.shape[1]
    chunk = max(1, 1_000_000 // (m * m))
    for lo in range(0, n_int, chunk):
        sl = slice(lo, lo + chunk)
        slope = delta[sl, None, :] - delta[sl, :, None]
        rhs = beta[sl, :, None] + beta[sl, None, :]
        bound = np.divide(rhs, slope, out=np.full(slope.shape, np.inf), where=slope > 0.0)
        fixed[sl] = np.minimum(fixed[sl], bound.reshape(bound.shape[0], -1).min(axis=1))
    fixed = np.maximum(fixed, 0.0)

    rising = delta > 0.0
    beta_r = np.where(rising, beta, np.inf)
    delta_r = np.where(rising, delta, 1.0)
    reach = np.empty(n_int + 1)
    reach[-1] = 0.0
    for i in range(n_int - 1, -1, -1):
        k = min(fixed[i], float(((reach[i + 1] + beta_r[i]) / delta_r[i]).min()))
        reach[i] = max(k, 0.0)
    reach[0] = 0.0

    x = np.empty(n_int + 1)
    x[0] = 0.0
    for i in range(n_int):
        y = min(reach[i + 1], float((beta[i] + delta[i] * x[i]).min()))
        x[i + 1] = max(y, 0.0)
    x[-1] = 0.0
    return x
