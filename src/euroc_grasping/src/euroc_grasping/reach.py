"""Reachability: ``BatchReach`` (a cache in front of one batch check of many poses), and
the kinematics alone (``KinematicReach``), a small damped-least-squares IK.

``KinematicReach`` is used only when the motion module's batch reachability service is
absent. It answers "is there an arm configuration within the joint limits whose TCP is at this pose"
(position within 1 mm, orientation within 0.01 rad) from a few seeds, with the linear
axes where they stand (or, when they are free, also at a point between the robot base
and the target). It ignores collisions of the arm: that is the motion module's job.
"""

from __future__ import annotations

import math

import numpy as np

from euroc_description import robot
from euroc_description.poses import invert_transform

_SEEDS = (
    (0.0, 0.6, 0.0, -1.3, 0.0, 1.2, 0.0),
    (0.0, 0.2, 0.0, -1.7, 0.0, 1.2, 0.0),
    (0.0, 1.0, 0.0, -0.8, 0.0, 1.3, 0.0),
    (0.0, -0.3, 0.0, -1.6, 0.0, -0.3, 0.0),
)


def _rotation_error(R_target, R):
    """Axis-angle vector (world) that turns R into R_target."""
    E = R_target @ R.T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(E) - 1.0) / 2.0)))
    if angle < 1e-9:
        return np.zeros(3)
    v = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    s = math.sin(angle)
    if abs(s) < 1e-6:  # angle near pi: take the axis from the symmetric part
        w, V = np.linalg.eigh((E + E.T) / 2.0)
        return V[:, int(np.argmax(w))] * angle
    return v / (2.0 * s) * angle


class KinematicReach:
    """``check(poses) -> list[(ok, q9)]`` for TCP poses in the world frame."""

    def __init__(
        self,
        model,
        axes=(0.0, 0.0),
        axes_locked=True,
        pos_tol=1e-3,
        rot_tol=0.01,
        iterations=120,
        damping=0.05,
    ):
        self.model = model
        self.axes = tuple(float(a) for a in axes)
        self.axes_locked = bool(axes_locked)
        self.pos_tol, self.rot_tol = pos_tol, rot_tol
        self.iterations, self.damping = iterations, damping
        self.lo = np.array([robot.POSITION_LIMITS[j][0] for j in robot.ARM_JOINTS])
        self.hi = np.array([robot.POSITION_LIMITS[j][1] for j in robot.ARM_JOINTS])
        self._base = {}

    def base(self, axes):
        key = tuple(round(a, 6) for a in axes)
        if key not in self._base:
            F = self.model.forward({"axis_x": axes[0], "axis_y": axes[1]})
            self._base[key] = F["lwr_base"]
        return self._base[key]

    def _axes_options(self, T_world_tcp):
        opts = [self.axes]
        if not self.axes_locked:
            p = T_world_tcp[:2, 3]
            n = np.linalg.norm(p)
            u = p / n if n > 1e-6 else np.zeros(2)
            a = np.clip(p - 0.45 * u, -robot.AXIS_RANGE, robot.AXIS_RANGE)
            opts.append((float(a[0]), float(a[1])))
        return opts

    def solve(self, T_base_tcp, seed):
        q = np.clip(np.asarray(seed, float), self.lo, self.hi)
        lam2 = self.damping**2
        for _ in range(self.iterations):
            T = self.model.arm_fk(q)
            e = np.concatenate(
                [T_base_tcp[:3, 3] - T[:3, 3], _rotation_error(T_base_tcp[:3, :3], T[:3, :3])]
            )
            if np.linalg.norm(e[:3]) < self.pos_tol and np.linalg.norm(e[3:]) < self.rot_tol:
                return q
            J = self.model.arm_jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), e)
            n = np.linalg.norm(dq)
            if n > 0.5:
                dq *= 0.5 / n
            q = np.clip(q + dq, self.lo, self.hi)
        return None

    def check_one(self, T_world_tcp, seed=None):
        T_world_tcp = np.asarray(T_world_tcp, float)
        for axes in self._axes_options(T_world_tcp):
            T_bt = invert_transform(self.base(axes)) @ T_world_tcp
            yaw = math.atan2(T_bt[1, 3], T_bt[0, 3])
            seeds = [] if seed is None else [seed]
            seeds += [(yaw, *s[1:]) for s in _SEEDS]
            for s in seeds:
                q = self.solve(T_bt, s)
                if q is not None:
                    return True, np.concatenate([axes, q])
        return False, None

    def check(self, poses, seeds=None):
        """One (ok, q9 or None) per pose; ``seeds`` optional 7-vectors, one per pose."""
        out = []
        for i, T in enumerate(poses):
            s = None if seeds is None else seeds[i]
            out.append(self.check_one(T, s))
        return out


def _key(T) -> bytes:
    return np.round(np.asarray(T, float), 9).tobytes()


class BatchReach:
    """``reach(poses) -> list[bool]`` in front of a batch checker.

    ``check(poses)`` answers many TCP poses in one call, each answer a bool,
    ``(bool, q9 or None)`` or ``(bool, q9 or None, reason)``. Answers are cached by pose,
    so a ``prefetch`` of every pose that may be asked later (all grasp candidates, all
    place candidates) costs one call and the later calls cost none. ``calls`` and
    ``checked`` count the checker's calls and poses; ``solution(T)`` is the configuration
    found for T (None if unknown), ``reason(T)`` the checker's why for a refused T."""

    def __init__(self, check, takes_linear: bool = False):
        self._check = check
        # check(poses, linear): the checker holds poses reached by a straight line to the
        # line's clearance (the motion module's); otherwise check(poses), one rule for all
        self._takes_linear = bool(takes_linear)
        # (reachable, q9 or None, the checker's reason or '') per (pose, linear)
        self._cache: dict[tuple[bytes, bool], tuple[bool, np.ndarray | None, str]] = {}
        self.calls = 0
        self.checked = 0

    def _k(self, T, line: bool):
        return (_key(T), bool(line) and self._takes_linear)

    def prefetch(self, poses, linear=None) -> None:
        """``linear``: per pose, whether a straight line takes the arm there (the grasp and
        place from their pre-poses, the retreats); None: none."""
        flags = [False] * len(poses) if linear is None else [bool(x) for x in linear]
        missing, lines, seen = [], [], set()
        for T, line in zip(poses, flags, strict=True):
            k = self._k(T, line)
            if k not in self._cache and k not in seen:
                seen.add(k)
                missing.append(np.asarray(T, float))
                lines.append(k[1])
        if not missing:
            return
        self.calls += 1
        self.checked += len(missing)
        answers = list(self._check(missing, lines) if self._takes_linear else self._check(missing))
        if len(answers) != len(missing):
            answers = [False] * len(missing)
        for T, line, a in zip(missing, lines, answers, strict=True):
            ok, q = (a[0], a[1]) if isinstance(a, tuple) else (a, None)
            why = str(a[2] or "") if isinstance(a, tuple) and len(a) > 2 else ""
            q = None if q is None else np.asarray(q, float)
            self._cache[self._k(T, line)] = (bool(ok), q, why)

    def __call__(self, poses, linear=None) -> list[bool]:
        self.prefetch(poses, linear)
        flags = [False] * len(poses) if linear is None else linear
        return [self._cache[self._k(T, line)][0] for T, line in zip(poses, flags, strict=True)]

    def solution(self, T, linear: bool = False):
        hit = self._cache.get(self._k(T, linear))
        return None if hit is None else hit[1]

    def reason(self, T, linear: bool = False) -> str:
        """Why T was answered unreachable ('' if the checker gave no reason)."""
        hit = self._cache.get(self._k(T, linear))
        return "" if hit is None else hit[2]


# Of a (pre, pose, retreat) triple: the pre-pose is planned to, the pose and the retreat
# are straight lines from it.
TRIPLE_LINEAR = (False, True, True)


def ask(reach, poses, linear=None) -> list[bool]:
    """reach(poses) for any checker; with the per-pose ``linear`` flags when it is a
    ``BatchReach``."""
    return reach(poses, linear) if isinstance(reach, BatchReach) else reach(poses)
