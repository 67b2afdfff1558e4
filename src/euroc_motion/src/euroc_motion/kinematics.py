"""Batched forward kinematics, Jacobians and IK of the robot on its two axes.

Planning works in the 9-vector ``q9 = (axis_x, axis_y, lwr_joint_1..7)`` (``PLAN_JOINTS``);
a group (``axes``, ``arm``, ``all``) selects which of them move. Everything is built from
``euroc_description.model`` (the one robot model) and vectorised over a batch of
configurations (``Q`` of shape (N, 9)), which is what makes tens of thousands of
collision checks per second possible in numpy.

IK is a damped least-squares iteration run on many seeds at once (the seed
configuration first, then seeded uniform restarts), within the joint limits; solutions
are returned nearest to the seed first, distinct ones on request.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model

from . import collision_kernels
from .errors import MotionError

PLAN_JOINTS: tuple[str, ...] = robot.AXIS_JOINTS + robot.ARM_JOINTS
GROUPS: dict[str, tuple[int, ...]] = {
    "axes": (0, 1),
    "arm": tuple(range(2, 9)),
    "all": tuple(range(9)),
}
IK_POSITION_TOLERANCE = 1e-5  # m
IK_ANGLE_TOLERANCE = 1e-4  # rad
IK_ITERATIONS = 120
IK_DAMPING = 0.01
IK_MAX_STEP = 0.4  # rad (or m) per iteration and joint
DISTINCT = 0.2  # rad: solutions closer than this (max norm) are the same


def group_indices(group: str) -> tuple[int, ...]:
    if group not in GROUPS:
        raise MotionError(f"unknown group {group!r}; known: {', '.join(GROUPS)}")
    return GROUPS[group]


def _rodrigues(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (N,3,3) about a fixed unit axis by angles (N,)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    k = np.flatnonzero(np.abs(axis) > 1e-12)
    if k.size == 1 and abs(abs(float(axis[k[0]])) - 1.0) < 1e-12:  # a principal axis
        i = int(k[0])
        a, b = (i + 1) % 3, (i + 2) % 3
        s = s * float(np.sign(axis[i]))
        R = np.zeros(angles.shape + (3, 3))
        R[..., i, i] = 1.0
        R[..., a, a] = c
        R[..., b, b] = c
        R[..., a, b] = -s
        R[..., b, a] = s
        return R
    C = 1.0 - c
    R = np.empty(angles.shape + (3, 3))
    R[..., 0, 0] = c + x * x * C
    R[..., 0, 1] = x * y * C - z * s
    R[..., 0, 2] = x * z * C + y * s
    R[..., 1, 0] = y * x * C + z * s
    R[..., 1, 1] = c + y * y * C
    R[..., 1, 2] = y * z * C - x * s
    R[..., 2, 0] = z * x * C - y * s
    R[..., 2, 1] = z * y * C + x * s
    R[..., 2, 2] = c + z * z * C
    return R


def rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (N,3) of rotation matrices (N,3,3)."""
    w = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1
    )
    sin = np.linalg.norm(w, axis=1)
    cos = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    angle = np.arctan2(sin, cos)
    out = np.where((sin > 1e-9)[:, None], w * (angle / np.maximum(sin, 1e-300))[:, None], w)
    near_pi = (sin <= 1e-6) & (cos < 0.0)
    for i in np.flatnonzero(near_pi):  # rare: angle ~ pi, take the axis from R + I
        B = (R[i] + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        axis = B[:, k] / np.sqrt(max(B[k, k], 1e-300))
        out[i] = axis * angle[i]
    return out


@dataclass
class _Step:
    frame: str
    parent: str
    origin: np.ndarray
    kind: str  # fixed, revolute, prismatic
    axis: np.ndarray
    index: int | None  # index into q9, or None (fixed, or a joint held constant)
    constant: float = 0.0  # value of a joint outside q9 (the finger mimics)


class Kinematics:
    """FK / Jacobian / IK of the robot below ``world`` for batches of q9."""

    def __init__(self, description: TaskDescription, gripper_opening: float = 0.0):
        self.description = description
        self.model = build_model(description)
        limits = description.joint_limits
        self.lower = np.array([limits[j].lower for j in PLAN_JOINTS])
        self.upper = np.array([limits[j].upper for j in PLAN_JOINTS])
        self.velocity = np.array([limits[j].velocity for j in PLAN_JOINTS])
        self.acceleration = np.array([limits[j].acceleration for j in PLAN_JOINTS])
        self.axes_locked = bool(description.axes_locked)
        # The frames that move with the robot: everything below axes_base.
        self.robot_frames = [
            f for f in self.model.frames if "axes_base" in self.model.chain(f) and f != "axes_base"
        ]
        self._steps: list[_Step] = []
        self._build_steps(gripper_opening)
        self._tcp_chain = [s for s in self._steps if s.frame in set(self.model.chain("tcp"))]

    def _build_steps(self, gripper_opening: float) -> None:
        self._steps.clear()
        self._packed = None  # packed_steps(), rebuilt with the steps
        values = self.model.joint_values({robot.GRIPPER_JOINT: float(gripper_opening)})
        wanted = {"axes_base", *self.robot_frames}
        for frame in self.model.frames:
            if frame not in wanted:
                continue
            j = self.model.parent_joint(frame)
            index = PLAN_JOINTS.index(j.name) if j.name in PLAN_JOINTS else None
            self._steps.append(
                _Step(
                    frame,
                    j.parent,
                    j.origin.copy(),
                    j.type,
                    np.asarray(j.axis, float),
                    index,
                    float(values.get(j.name, 0.0)),
                )
            )

    def packed_steps(self) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
        """The steps as flat arrays for the compiled kernels (``step_floats``, ``step_ints`` in
        collision_kernels) and each frame's row in their frame table (row 0 the world)."""
        if self._packed is None:
            rows = {"world": 0}
            step_floats = np.zeros((len(self._steps), 16))
            step_ints = np.zeros((len(self._steps), 3), dtype=np.int64)
            # as _forward: a kind other than revolute or prismatic does not move
            kinds = {
                "revolute": collision_kernels.REVOLUTE,
                "prismatic": collision_kernels.PRISMATIC,
            }
            for k, s in enumerate(self._steps):
                step_floats[k, :12] = s.origin[:3, :4].ravel()
                step_floats[k, 12:15] = s.axis
                step_floats[k, 15] = s.constant
                step_ints[k] = (
                    rows[s.parent],
                    kinds.get(s.kind, collision_kernels.FIXED),
                    -1 if s.index is None else s.index,
                )
                rows[s.frame] = k + 1
            self._packed = (step_floats, step_ints, rows)
        return self._packed

    def set_gripper_opening(self, opening: float) -> None:
        """The finger frames follow the gripper opening (m, 0 .. 0.07)."""
        self._build_steps(float(np.clip(opening, 0.0, robot.GRIPPER_MAX_OPENING)))

    # --- forward kinematics ----------------------------------------------------------
    def _as_batch(self, Q) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim == 1:
            Q = Q[None, :]
        if Q.ndim != 2 or Q.shape[1] != 9:
            raise MotionError(f"configurations need 9 values (axes + arm), got shape {Q.shape}")
        return Q

    def _forward(self, Q: np.ndarray, steps, frames_wanted=None) -> dict[str, np.ndarray]:
        n = Q.shape[0]
        out = {"world": np.broadcast_to(np.eye(4), (n, 4, 4))}
        for s in steps:
            T = out[s.parent] @ s.origin
            value = Q[:, s.index] if s.index is not None else None
            if s.kind == "revolute":
                angles = value if value is not None else np.full(n, s.constant)
                T = np.array(T, copy=True)
                T[:, :3, :3] = T[:, :3, :3] @ _rodrigues(s.axis, angles)
            elif s.kind == "prismatic":
                d = value if value is not None else np.full(n, s.constant)
                T = T.copy()
                T[:, :3, 3] += (T[:, :3, :3] @ s.axis)[:, :] * d[:, None]
            out[s.frame] = T
        if frames_wanted is not None:
            return {f: out[f] for f in frames_wanted}
        return out

    def frames(self, Q) -> dict[str, np.ndarray]:
        """World pose (N,4,4) of every robot frame for configurations Q (N,9)."""
        return self._forward(self._as_batch(Q), self._steps)

    def tcp(self, Q) -> np.ndarray:
        """World pose of the TCP, (N,4,4)."""
        return self._forward(self._as_batch(Q), self._tcp_chain)["tcp"]

    def tcp_one(self, q9) -> np.ndarray:
        return self.tcp(q9)[0]

    def lwr_base(self, q9) -> np.ndarray:
        """World pose of lwr_base for q9 (depends on the axes only)."""
        return self._forward(self._as_batch(q9), self._tcp_chain)["lwr_base"][0]

    def arm_fk(self, q7) -> np.ndarray:
        """lwr_base → tcp (what the host's get_forward_kinematics answers)."""
        q9 = np.concatenate([[0.0, 0.0], np.asarray(q7, dtype=float).reshape(7)])
        return np.linalg.solve(self.lwr_base(q9), self.tcp_one(q9))

    def jacobian(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """(TCP world poses (N,4,4), geometric Jacobians (N,6,9) in world, at the TCP)."""
        Q = self._as_batch(Q)
        n = Q.shape[0]
        out = {"world": np.broadcast_to(np.eye(4), (n, 4, 4))}
        cols: dict[int, tuple[np.ndarray, np.ndarray, str]] = {}
        for s in self._tcp_chain:
            T = out[s.parent] @ s.origin
            if s.index is not None:
                cols[s.index] = (T[:, :3, :3] @ s.axis, T[:, :3, 3].copy(), s.kind)
                if s.kind == "revolute":
                    M = np.zeros((n, 4, 4))
                    M[:, :3, :3] = _rodrigues(s.axis, Q[:, s.index])
                    M[:, 3, 3] = 1.0
                    T = T @ M
                else:
                    T = T.copy()
                    T[:, :3, 3] += (T[:, :3, :3] @ s.axis) * Q[:, s.index][:, None]
            out[s.frame] = T
        tip = out["tcp"][:, :3, 3]
        J = np.zeros((n, 6, 9))
        for i, (a, p, kind) in cols.items():
            if kind == "revolute":
                J[:, :3, i] = np.cross(a, tip - p)
                J[:, 3:, i] = a
            else:
                J[:, :3, i] = a
        return out["tcp"], J

    # --- inverse kinematics ----------------------------------------------------------
    def ik(
        self,
        target: np.ndarray,
        seed_q9,
        group: str = "arm",
        n_solutions: int = 1,
        seed: int = 0,
        restarts: int = 24,
        lower=None,
        upper=None,
    ) -> list[np.ndarray]:
        """Configurations q9 whose TCP reaches ``target`` (4x4 in world), nearest to
        ``seed_q9`` first; joints outside ``group`` keep their seed values. The ``axes``
        group solves the TCP position in x and y only (the arm cannot turn the TCP).
        At most ``n_solutions`` distinct ones (max-norm apart by more than DISTINCT)."""
        target = np.asarray(target, dtype=float)
        if target.shape != (4, 4) or not np.all(np.isfinite(target)):
            raise MotionError("target must be a finite 4x4 transform")
        seed_q9 = np.asarray(seed_q9, dtype=float).reshape(-1)
        if seed_q9.size != 9 or not np.all(np.isfinite(seed_q9)):
            raise MotionError("seed configuration needs 9 finite values")
        idx = np.array(group_indices(group))
        lo = self.lower.copy() if lower is None else np.asarray(lower, float).copy()
        hi = self.upper.copy() if upper is None else np.asarray(upper, float).copy()
        if self.axes_locked:
            if group == "axes":
                raise MotionError("the axes are locked in this scene")
            idx = idx[idx >= 2]
        rng = np.random.default_rng(seed)
        k = max(0, int(restarts))
        Q = np.repeat(np.clip(seed_q9, lo, hi)[None, :], k + 1, axis=0)
        Q[1:, idx] = rng.uniform(lo[idx], hi[idx], size=(k, idx.size))
        if group == "axes":
            rows = np.array([0, 1])
        else:
            rows = np.arange(6)
        done = np.zeros(Q.shape[0], dtype=bool)
        lam2 = IK_DAMPING**2
        for _ in range(IK_ITERATIONS):
            T, J = self.jacobian(Q)
            err = np.zeros((Q.shape[0], 6))
            err[:, :3] = target[:3, 3] - T[:, :3, 3]
            err[:, 3:] = rotation_log(target[:3, :3] @ np.transpose(T[:, :3, :3], (0, 2, 1)))
            pos_ok = np.linalg.norm(err[:, rows[rows < 3]], axis=1) < IK_POSITION_TOLERANCE
            ang_ok = (
                np.ones(Q.shape[0], bool)
                if group == "axes"
                else np.linalg.norm(err[:, 3:], axis=1) < IK_ANGLE_TOLERANCE
            )
            done = pos_ok & ang_ok
            if np.all(done) or (done[0] and np.count_nonzero(done) >= n_solutions):
                break
            Jg = J[:, rows][:, :, idx]
            e = err[:, rows]
            JJt = Jg @ np.transpose(Jg, (0, 2, 1)) + lam2 * np.eye(rows.size)
            dq = np.einsum("nji,nj->ni", Jg, np.linalg.solve(JJt, e[:, :, None])[:, :, 0])
            step = np.max(np.abs(dq), axis=1, keepdims=True)
            dq *= np.minimum(1.0, IK_MAX_STEP / np.maximum(step, 1e-300))
            dq[done] = 0.0
            Q[:, idx] = np.clip(Q[:, idx] + dq, lo[idx], hi[idx])
        good = Q[done]
        if good.shape[0] == 0:
            return []
        order = np.argsort(np.max(np.abs(good - seed_q9), axis=1))
        out: list[np.ndarray] = []
        for q in good[order]:
            if all(np.max(np.abs(q - p)) > DISTINCT for p in out):
                out.append(q.copy())
            if len(out) >= n_solutions:
                break
        return out

    def ik_rows(
        self,
        targets: np.ndarray,
        Q0: np.ndarray,
        row_target: np.ndarray,
        group: str = "all",
        need: int = 1,
        iterations: int = IK_ITERATIONS,
        deadline: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Damped least squares for many targets at once: row r of Q0 (R,9) iterates
        towards targets[row_target[r]] (targets (M,4,4) in world), within the limits,
        moving the group's joints. Rows stop when they converge; the remaining rows of a
        target stop once ``need`` of its rows converged, rows that stall stop early, and
        everything stops at ``deadline`` (time.perf_counter). Returns (Q (R,9),
        converged (R,) bool)."""
        import time

        targets = np.asarray(targets, dtype=float).reshape(-1, 4, 4)
        Q = np.array(Q0, dtype=float).reshape(-1, 9)
        tgt = np.asarray(row_target, dtype=int).reshape(-1)
        if tgt.size != Q.shape[0]:
            raise MotionError("row_target needs one target index per row")
        idx = np.array(group_indices(group))
        if self.axes_locked:
            if group == "axes":
                raise MotionError("the axes are locked in this scene")
            idx = idx[idx >= 2]
        lo, hi = self.lower, self.upper
        Q[:, idx] = np.clip(Q[:, idx], lo[idx], hi[idx])
        rows = np.array([0, 1]) if group == "axes" else np.arange(6)
        lam2 = IK_DAMPING**2
        done = np.zeros(Q.shape[0], dtype=bool)
        active = np.ones(Q.shape[0], dtype=bool)
        best = np.full(Q.shape[0], np.inf)  # the smallest error norm seen
        since = np.zeros(Q.shape[0], dtype=int)  # iterations without a 10 % improvement
        n_targets = targets.shape[0]
        for _ in range(int(iterations)):
            a = np.flatnonzero(active)
            if a.size == 0 or (deadline is not None and time.perf_counter() > deadline):
                break
            Ta = targets[tgt[a]]
            T, J = self.jacobian(Q[a])
            err = np.zeros((a.size, 6))
            err[:, :3] = Ta[:, :3, 3] - T[:, :3, 3]
            err[:, 3:] = rotation_log(Ta[:, :3, :3] @ np.transpose(T[:, :3, :3], (0, 2, 1)))
            pos = np.linalg.norm(err[:, rows[rows < 3]], axis=1)
            ang = np.zeros(a.size) if group == "axes" else np.linalg.norm(err[:, 3:], axis=1)
            ok = (pos < IK_POSITION_TOLERANCE) & (ang < IK_ANGLE_TOLERANCE)
            done[a[ok]] = True
            active[a[ok]] = False
            # stalled rows (clamped at a limit, or circling): no 10 % gain in 15 steps
            e = pos + 0.1 * ang
            better = e < 0.9 * best[a]
            best[a] = np.where(better, e, best[a])
            since[a] = np.where(better, 0, since[a] + 1)
            active[a[since[a] > 15]] = False
            # targets with enough converged rows stop their other rows
            count = np.bincount(tgt[done], minlength=n_targets)
            active &= count[tgt] < need
            step_rows = ~ok & active[a]
            if not np.any(step_rows):
                continue
            b = a[step_rows]
            Jg = J[step_rows][:, rows][:, :, idx]
            eb = err[step_rows][:, rows]
            JJt = Jg @ np.transpose(Jg, (0, 2, 1)) + lam2 * np.eye(rows.size)
            dq = np.einsum("nji,nj->ni", Jg, np.linalg.solve(JJt, eb[:, :, None])[:, :, 0])
            step = np.max(np.abs(dq), axis=1, keepdims=True)
            dq *= np.minimum(1.0, IK_MAX_STEP / np.maximum(step, 1e-300))
            Q[np.ix_(b, idx)] = np.clip(Q[np.ix_(b, idx)] + dq, lo[idx], hi[idx])
        return Q, done

    def pose_error(self, q9, target: np.ndarray) -> tuple[float, float]:
        """(position error m, angle error rad) of q9's TCP against target."""
        T = self.tcp_one(q9)
        dp = float(np.linalg.norm(target[:3, 3] - T[:3, 3]))
        da = float(np.linalg.norm(rotation_log((target[:3, :3] @ T[:3, :3].T)[None])[0]))
        return dp, da


class ReachModel:
    """The cheapest rejection of a TCP pose: the LWR's wrist centre (origin of
    ``lwr_link_6``, fixed in the TCP frame) must lie within the arm's reach (the
    distances it can take from the shoulder, origin of ``lwr_link_2``, whose position
    depends on the axes only). Both facts are checked on the model at construction
    (random configurations); if either fails, the model rejects nothing."""

    SLACK = 0.005  # m added to the reach interval on either side

    def __init__(self, kin: Kinematics, samples: int = 2000, seed: int = 0):
        self.enabled = False
        frames = set(kin.robot_frames)
        if not {"lwr_link_2", "lwr_link_6", "tcp"} <= frames:
            return
        rng = np.random.default_rng(seed)
        Q = rng.uniform(kin.lower, kin.upper, size=(samples, 9))
        F = kin.frames(Q)
        w_tcp = np.linalg.solve(F["tcp"], F["lwr_link_6"][:, :, 3:])[:, :3, 0]
        self.wrist_in_tcp = w_tcp.mean(axis=0)
        # the shoulder: affine in the axes (s0 + A @ axes), the same for every arm pose
        sh = F["lwr_link_2"][:, :3, 3]
        Z = np.zeros((3, 9))
        Z[1, 0] = Z[2, 1] = 1.0
        S = kin.frames(Z)["lwr_link_2"][:, :3, 3]
        self.s0 = S[0]
        self.A = np.stack([S[1] - S[0], S[2] - S[0]], axis=1)  # (3, 2)
        pred = self.s0 + Q[:, :2] @ self.A.T
        A = self.A
        orthogonal = abs(float(A[:, 0] @ A[:, 1])) < 1e-9 and np.all(np.linalg.norm(A, axis=0) > 0)
        # the reach: extreme distances over J4 (the elbow) with the other joints at zero
        q = np.zeros((3, 9))
        q[1, 5], q[2, 5] = kin.lower[5], kin.upper[5]
        G = kin.frames(q)
        d_fix = np.linalg.norm(G["lwr_link_6"][:, :3, 3] - G["lwr_link_2"][:, :3, 3], axis=1)
        d = np.linalg.norm(F["lwr_link_6"][:, :3, 3] - sh, axis=1)
        self.d_min = float(d_fix.min()) - self.SLACK
        self.d_max = float(d_fix.max()) + self.SLACK
        self.lo, self.hi = kin.lower[:2].copy(), kin.upper[:2].copy()
        self.enabled = bool(
            np.max(np.std(w_tcp, axis=0)) < 1e-9
            and np.max(np.abs(pred - sh)) < 1e-9
            and orthogonal
            and np.all(d >= self.d_min)
            and np.all(d <= self.d_max)
        )

    def out_of_reach(self, T_world_tcp: np.ndarray, seed9, axes_move: bool) -> np.ndarray:
        """(M,) True where no configuration (axes at seed9's, or anywhere within their
        limits if ``axes_move``) can put the wrist centre where the pose needs it."""
        T = np.asarray(T_world_tcp, dtype=float).reshape(-1, 4, 4)
        if not self.enabled:
            return np.zeros(T.shape[0], dtype=bool)
        w = T[:, :3, :3] @ self.wrist_in_tcp + T[:, :3, 3]
        if axes_move:
            # nearest and farthest shoulder positions over the axes' box
            A = self.A
            n2 = np.sum(A * A, axis=0)
            u = ((w - self.s0) @ A) / n2  # unconstrained nearest, per axis (orthogonal A)
            near = np.clip(u, self.lo, self.hi)
            far = np.where(u < (self.lo + self.hi) / 2, self.hi, self.lo)
            dn = np.linalg.norm(self.s0 + near @ A.T - w, axis=1)
            df = np.linalg.norm(self.s0 + far @ A.T - w, axis=1)
            return (dn > self.d_max) | (df < self.d_min)
        s = self.s0 + np.asarray(seed9, dtype=float)[:2] @ self.A.T
        d = np.linalg.norm(w - s, axis=1)
        return (d > self.d_max) | (d < self.d_min)
