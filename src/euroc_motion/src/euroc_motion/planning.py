"""Joint-space planning with OMPL in the 2-, 7- or 9-DOF space, simplification, and the
dense re-check that makes the executed path safe.

``Planner.plan(start9, goal9, group, planner, budget)`` returns a ``PlanResult`` with a
status (never raises for an expected failure). The planner is chosen by name
(``make_planner``); the motions OMPL tries are checked by ``BatchMotionValidator``, which
samples a straight segment so that no robot sphere moves more than ``plan_delta``
between samples and checks all samples in one numpy batch.

What the result guarantees (``densify`` + ``verify``): consecutive via points are so close
that no sphere centre moves more than ``via_delta`` between them (bound: Σ|Δq_i|·lever_i),
and every via point keeps the full clearance ``margin``. The simulator's PCHIP curve between two via
points stays inside the joint-wise box they span, and any configuration in that box is
within ``via_delta`` (same bound) of a via point, so the executed motion keeps at least
``margin - via_delta`` from every obstacle of the (conservative) sphere/distance model.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .collision import CollisionChecker
from .errors import MotionError
from .kinematics import group_indices

SUCCEEDED = "SUCCEEDED"
START_IN_COLLISION = "START_IN_COLLISION"
START_LIMIT_TOLERANCE = 0.01  # rad or m a measured start may lie beyond a limit
GOAL_IN_COLLISION = "GOAL_IN_COLLISION"
NO_PLAN = "NO_PLAN"
KPIECE_RANGE = 1.0  # rad: OMPL range of KPIECE1, BKPIECE1, LBKPIECE1
OMPL_SHARE = 0.8  # of the budget for OMPL; the rest for simplification and the re-check
VERIFY_RESERVE = 1.5  # x the estimated dense re-check time kept free by simplification
SHORTCUTS = 60  # seeded random shortcut attempts at most
SHORTCUT_PATIENCE = 12  # consecutive attempts without a shortcut end the shortcutting
INVALID_REQUEST = "INVALID_REQUEST"

PLANNER_NAMES = (
    "RRTConnect",
    "LBKPIECE1",
    "BKPIECE1",
    "KPIECE1",
    "RRT",
    "RRTstar",
    "InformedRRTstar",
    "PRM",
    "PRMstar",
    "BITstar",
    "FMT",
    "BFMT",
    "AORRTC",
    "SORRTstar",
)
_SEEDED = []


def seed_ompl(seed: int) -> bool:
    """Seeds OMPL's global generator; works once per process (later calls are ignored,
    and return False)."""
    from ompl import util as ou

    if _SEEDED:
        return False
    ou.RNG.setSeed(int(seed) & 0x7FFFFFFF or 1)
    _SEEDED.append(int(seed))
    return True


def make_planner(name: str, si):
    """An OMPL geometric planner by name (see PLANNER_NAMES)."""
    from ompl import geometric as og

    if name not in PLANNER_NAMES or not hasattr(og, name):
        raise MotionError(f"unknown planner {name!r}; known: {', '.join(PLANNER_NAMES)}")
    return getattr(og, name)(si)


@dataclass
class PlanResult:
    status: str
    message: str = ""
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))  # dense via points
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))  # simplified
    planning_time: float = 0.0  # wall s, simplification and re-check included
    raw_length: float = 0.0
    length: float = 0.0  # joint-space length of the simplified path (rad / m)
    checks: int = 0
    attempts: int = 0
    note: str = ""  # a caveat of a plan that was found (e.g. its goal's following line)

    @property
    def ok(self) -> bool:
        return self.status == SUCCEEDED


def path_length(P: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1))) if len(P) > 1 else 0.0


def densify(P: np.ndarray, lever: np.ndarray, delta: float) -> np.ndarray:
    """Via points on the straight segments of P such that Σ|Δq_i|·lever_i <= delta."""
    P = np.asarray(P, dtype=float)
    out = [P[:1]]
    for a, b in zip(P[:-1], P[1:], strict=True):
        n = max(1, math.ceil(float(np.sum(np.abs(b - a) * lever)) / delta - 1e-12))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + (b - a) * t)
    return np.vstack(out)


@dataclass
class _Query:
    """One single-goal query of Planner.plan: its endpoints, the joints it moves, the
    planner's name, and its clock (``deadline`` for the whole query, ``ompl_deadline``
    for OMPL, which leaves time for simplification and the dense re-check)."""

    start: np.ndarray
    goal: np.ndarray
    idx: np.ndarray
    planner: str
    t0: float
    checks0: int
    deadline: float
    ompl_deadline: float
    should_stop: Callable[[], bool] | None

    def stop(self) -> bool:
        return time.perf_counter() > self.deadline or bool(self.should_stop and self.should_stop())

    def ompl_stop(self) -> bool:
        return time.perf_counter() > self.ompl_deadline or self.stop()


class Planner:
    """OMPL planning for one CollisionChecker (see the module docstring)."""

    def __init__(
        self,
        checker: CollisionChecker,
        seed: int = 0,
        plan_delta: float = 0.02,
        via_delta: float = 0.01,
        planner_range: float = 0.0,
    ):
        self.checker = checker
        self.kin = checker.kin
        self.seed = int(seed)
        self.plan_delta = float(plan_delta)
        self.via_delta = float(via_delta)
        self.planner_range = float(planner_range)  # rad (joint-space step; 0 = OMPL's)
        # per planner name, overrides planner_range: the KPIECE family's extensions with
        # OMPL's default range (0.2 x the extent, 2.85 rad in 9 D) are long motions, each
        # ~250 samples and mostly invalid; 1 rad doubled their success (docs/euroc_motion.md)
        self.ranges: dict[str, float] = {
            n: KPIECE_RANGE for n in ("KPIECE1", "BKPIECE1", "LBKPIECE1")
        }
        self.timing = {"ompl": 0.0, "simplify": 0.0, "verify": 0.0}  # wall s, cumulative
        seed_ompl(self.seed)
        self._queries = 0

    # --- checks ----------------------------------------------------------------------
    def verify(self, path: np.ndarray) -> tuple[bool, str]:
        """The guarantee of the module docstring for a dense via-point path."""
        lever = self.checker.lever_arms()
        P = np.asarray(path, dtype=float)
        if P.shape[0] >= 2:
            step = np.sum(np.abs(np.diff(P, axis=0)) * lever, axis=1)
            if np.max(step) > self.via_delta * (1 + 1e-9):
                return False, f"via points too far apart ({np.max(step):.4f} m of motion)"
        bad = self.checker.first_invalid(P)
        if bad >= 0:
            return False, f"via point {bad} in collision: {self.checker.explain(P[bad])}"
        return True, ""

    # --- planning --------------------------------------------------------------------
    def plan(
        self,
        start9,
        goal9,
        group: str = "all",
        planner: str = "RRTConnect",
        budget: float = 2.0,
        should_stop: Callable[[], bool] | None = None,
        simplify: bool = True,
    ) -> PlanResult:
        """A collision-free path from start9 to goal9 moving only the group's joints,
        within ``budget`` wall seconds (and until ``should_stop()`` says so).

        ``goal9`` may also be several goal configurations (k, 9), e.g. the IK solutions of
        one TCP pose: the ones in collision are dropped, the straight segment is tried to
        each, and OMPL gets the others at once as a goal region (``ob.GoalStates``); the
        path ends at whichever it reaches."""
        t0 = time.perf_counter()
        checks0 = self.checker.checks
        request = self._parse_request(start9, goal9, group)
        if isinstance(request, PlanResult):
            return request
        start, goals, idx = request
        if len(goals) > 1:
            return self._plan_region(start, goals, group, planner, budget, should_stop, t0)
        goal = goals[0]
        endpoints = self._checked_endpoints(start, goal, idx, group)
        if isinstance(endpoints, PlanResult):
            return endpoints
        start, idx = endpoints
        self._queries += 1
        query = _Query(
            start=start,
            goal=goal,
            idx=idx,
            planner=planner,
            t0=t0,
            checks0=checks0,
            deadline=t0 + float(budget),
            ompl_deadline=t0 + float(budget) * OMPL_SHARE,
            should_stop=should_stop,
        )
        direct = np.vstack([start, goal])
        dense = self._straight_via_points(direct)
        if dense is not None:
            return self._result(direct, direct, dense, t0, checks0, 0)
        return self._plan_with_ompl(query, simplify)

    def _parse_request(
        self, start9, goal9, group: str
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | PlanResult:
        """(start (9,), goals (k, 9), the group's joint indices), or the INVALID_REQUEST
        result for a malformed, empty or non-finite request."""
        try:
            start = np.asarray(start9, dtype=float).reshape(9)
            goals = np.asarray(goal9, dtype=float).reshape(-1, 9)
            idx = np.array(group_indices(group))
        except (ValueError, MotionError) as exc:
            return PlanResult(INVALID_REQUEST, str(exc))
        if len(goals) == 0:
            return PlanResult(INVALID_REQUEST, "no goal configuration")
        if not (np.all(np.isfinite(start)) and np.all(np.isfinite(goals))):
            return PlanResult(INVALID_REQUEST, "start and goal must be finite")
        return start, goals, idx

    def _checked_endpoints(
        self, start: np.ndarray, goal: np.ndarray, idx: np.ndarray, group: str
    ) -> tuple[np.ndarray, np.ndarray] | PlanResult:
        """(start, the joints to plan) for one goal: the group's joints without the axes
        where they are locked, the start clipped onto a limit it overshoots by at most
        START_LIMIT_TOLERANCE. Or the result that refuses the query: INVALID_REQUEST (the
        goal moves other joints, or lies outside the limits), START_IN_COLLISION,
        GOAL_IN_COLLISION."""
        if self.kin.axes_locked:
            idx = idx[idx >= 2]
            if idx.size == 0:
                return PlanResult(INVALID_REQUEST, "the axes are locked in this scene")
        fixed = np.setdiff1d(np.arange(9), idx)
        if np.max(np.abs(goal[fixed] - start[fixed]), initial=0.0) > 1e-6:
            return PlanResult(INVALID_REQUEST, f"goal moves joints outside group {group!r}")
        lo, hi = self.kin.lower, self.kin.upper
        # a measured start may overshoot a limit it was driven to by a hair: clip it
        near = (start >= lo - START_LIMIT_TOLERANCE) & (start <= hi + START_LIMIT_TOLERANCE)
        if np.all(near[idx]):
            start = np.where(near, np.clip(start, lo, hi), start)
        for name, q in (("start", start), ("goal", goal)):
            if np.any(q[idx] < lo[idx] - 1e-9) or np.any(q[idx] > hi[idx] + 1e-9):
                return PlanResult(INVALID_REQUEST, f"{name} outside the joint limits")
        if not self.checker.is_valid(start):
            return PlanResult(START_IN_COLLISION, self.checker.explain(start))
        if not self.checker.is_valid(goal):
            return PlanResult(GOAL_IN_COLLISION, self.checker.explain(goal))
        return start, idx

    def _straight_via_points(self, direct: np.ndarray) -> np.ndarray | None:
        """The via points of the straight segment ``direct`` (start, goal) if they pass
        the re-check, else None: often enough for short moves. A coarse subset of them is
        checked first, so that a blocked segment costs little (and a free one about 1/8
        more than its re-check alone)."""
        dense = densify(direct, self.checker.lever_arms(), self.via_delta)
        if np.all(self.checker.check(dense[:: max(1, len(dense) // 8)])):
            ok, _ = self.verify(dense)
            if ok:
                return dense
        return None

    def _plan_with_ompl(self, query: _Query, simplify: bool) -> PlanResult:
        """OMPL, then simplification and the dense re-check, until a path passes or the
        time is up. A path whose re-check fails is simplified again from the same raw
        path with every segment checked at the via points' spacing; if that fails too,
        OMPL plans anew with motions checked at half the previous spacing."""
        delta = self.plan_delta
        attempts = 0
        message = "no plan within the budget"
        while not query.ompl_stop():
            attempts += 1
            ta = time.perf_counter()
            raw = self._ompl_plan(
                query.start, query.goal, query.idx, query.planner, query.ompl_stop, delta
            )
            tb = time.perf_counter()
            self.timing["ompl"] += tb - ta
            if raw is None:
                break
            way, dense, ok, why = self._simplify_and_verify(raw, query, delta, simplify, tb)
            if not ok and simplify and delta > self.via_delta and not query.stop():
                # a shortcut checked at delta grazed between its samples: simplify the same
                # raw path again with every segment checked at the via points' spacing
                # (the samples of the re-check), rather than planning from scratch
                way, dense, ok, why = self._simplify_and_verify(
                    raw, query, self.via_delta, True, time.perf_counter()
                )
            if ok:
                return self._result(raw, way, dense, query.t0, query.checks0, attempts)
            message = f"re-check failed ({why}); replanning finer"
            delta /= 2.0
        return PlanResult(
            NO_PLAN,
            message,
            planning_time=time.perf_counter() - query.t0,
            checks=self.checker.checks - query.checks0,
            attempts=attempts,
        )

    def _simplify_and_verify(
        self, raw: np.ndarray, query: _Query, delta: float, simplify: bool, since: float
    ) -> tuple[np.ndarray, np.ndarray, bool, str]:
        """(waypoints, via points, passed, why): the raw path simplified with its new
        segments checked at ``delta`` (the raw path itself without ``simplify``), densified
        and re-checked (verify). Simplification stops early enough for the re-check of its
        path (_reserve_stop). The time from ``since`` goes to timing["simplify"], the
        re-check's to timing["verify"]."""
        reserve = self._reserve_stop(query.deadline, query.stop)
        way = self._simplify(raw, query.idx, reserve, delta) if simplify else raw
        simplified = time.perf_counter()
        self.timing["simplify"] += simplified - since
        dense = densify(way, self.checker.lever_arms(), self.via_delta)
        ok, why = self.verify(dense)
        self.timing["verify"] += time.perf_counter() - simplified
        return way, dense, ok, why

    def dense_count(self, P: np.ndarray) -> int:
        """Number of via points that densify(P) gives (without building them)."""
        P = np.asarray(P, dtype=float)
        if len(P) < 2:
            return len(P)
        move = np.sum(np.abs(np.diff(P, axis=0)) * self.checker.lever_arms(), axis=1)
        return 1 + int(np.sum(np.maximum(1, np.ceil(move / self.via_delta - 1e-12))))

    def _reserve_stop(self, deadline: float, stop: Callable[[], bool]):
        """A stop condition for simplification: true once the time left before the
        deadline no longer covers the dense re-check of the path (``VERIFY_RESERVE`` x
        its via points at the checker's measured batch rate); called with the path."""

        def reserve_stop(P=None) -> bool:
            if stop():
                return True
            if P is None:
                return False
            need = VERIFY_RESERVE * self.dense_count(P) * self.checker.batch_seconds
            return time.perf_counter() + need > deadline

        return reserve_stop

    def _plan_region(self, start, goals, group, planner, budget, should_stop, t0):
        """plan() to the first reachable of several goals (see plan)."""
        checks0 = self.checker.checks
        idx = np.array(group_indices(group))
        if self.kin.axes_locked:
            idx = idx[idx >= 2]
        fixed = np.setdiff1d(np.arange(9), idx)
        if np.max(np.abs(goals[:, fixed] - start[fixed]), initial=0.0) > 1e-6:
            return PlanResult(INVALID_REQUEST, f"a goal moves joints outside group {group!r}")
        lo, hi = self.kin.lower, self.kin.upper
        inside = np.all((goals >= lo - 1e-9) & (goals <= hi + 1e-9), axis=1)
        if not np.any(inside):
            return PlanResult(INVALID_REQUEST, "goal outside the joint limits")
        goals = goals[inside]
        ok = self.checker.check(goals)
        if not np.any(ok):
            return PlanResult(GOAL_IN_COLLISION, self.checker.explain(goals[0]))
        goals = goals[ok]
        goals = goals[np.argsort(np.max(np.abs(goals - start), axis=1), kind="stable")]
        # the straight segments first, nearest goal first; then OMPL towards all of them
        first = 0
        for k, g in enumerate(goals):
            if self.checker.check_motion(start, g, self.via_delta):
                first = k
                break
        left = budget - (time.perf_counter() - t0)
        self._region = goals
        try:
            res = self.plan(start, goals[first], group, planner, left, should_stop)
        finally:
            self._region = None
        res.planning_time = time.perf_counter() - t0
        res.checks = self.checker.checks - checks0
        return res

    def _result(self, raw, way, dense, t0, checks0, attempts) -> PlanResult:
        return PlanResult(
            SUCCEEDED,
            "",
            path=dense,
            waypoints=way,
            planning_time=time.perf_counter() - t0,
            raw_length=path_length(raw),
            length=path_length(way),
            checks=self.checker.checks - checks0,
            attempts=attempts,
        )

    def _ompl_plan(self, start, goal, idx, planner_name, stop, delta):
        from ompl import base as ob

        n = idx.size
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for k, j in enumerate(idx):
            bounds.setLow(k, float(self.kin.lower[j]))
            bounds.setHigh(k, float(self.kin.upper[j]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        template = start.copy()
        checker = self.checker

        def full(state) -> np.ndarray:
            q = template.copy()
            q[idx] = [state[k] for k in range(n)]
            return q

        def valid(state) -> bool:
            return checker.is_valid(full(state))

        validator = BatchMotionValidator(si, checker, full, delta)
        si.setStateValidityChecker(valid)
        si.setMotionValidator(validator)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        s = space.allocState()
        g = space.allocState()
        for k, j in enumerate(idx):
            s[k] = float(start[j])
            g[k] = float(goal[j])
        region = getattr(self, "_region", None)
        if region is not None and len(region) > 1:
            pdef.addStartState(s)
            gs = ob.GoalStates(si)
            for q in region:
                x = space.allocState()
                for k, j in enumerate(idx):
                    x[k] = float(q[j])
                gs.addState(x)
            pdef.setGoal(gs)
            ends = np.asarray(region)
        else:
            pdef.setStartAndGoalStates(s, g)
            ends = goal[None]
        planner = make_planner(planner_name, si)
        rng = self.ranges.get(planner_name, self.planner_range)
        if rng > 0 and hasattr(planner, "setRange"):
            planner.setRange(rng)
        planner.setProblemDefinition(pdef)
        planner.setup()
        status = planner.solve(ob.PlannerTerminationCondition(stop))
        if not pdef.hasExactSolution() and "Exact" not in str(status):
            return None
        path = pdef.getSolutionPath()
        states = [full(path.getState(i)) for i in range(path.getStateCount())]
        if not states or np.min(np.max(np.abs(ends - states[-1]), axis=1)) > 1e-6:
            return None
        return np.array(states)

    def _simplify(self, raw: np.ndarray, idx, stop, delta: float | None = None) -> np.ndarray:
        """Vertex reduction, then seeded random shortcuts; every new segment is checked at
        ``delta`` (default plan_delta; the final path is re-checked densely). ``stop(P)``
        ends it with the current path P kept (it is given P to weigh what the re-check
        of P will cost; ``stop()``, without a path, is the hard deadline)."""
        delta = self.plan_delta if delta is None else float(delta)
        rng = np.random.default_rng(self.seed * 1_000_003 + self._queries)
        P = [q for q in raw]

        def seg_ok(qa, qb) -> bool:
            return self.checker.check_motion(qa, qb, delta)

        # vertex reduction: from each vertex, jump to a far vertex that it sees (the last
        # one, else halving the jump: O(n log n) segment checks for KPIECE's long raw
        # paths); stops with the budget (the remaining vertices are kept)
        # (it runs to the hard deadline only: a shortcut costs fewer samples than the
        # re-check of the stretch of raw path it replaces, so it never adds to the reserve)
        out = [P[0]]
        i = 0
        while i < len(P) - 1:
            if stop():
                out.extend(P[i + 1 :])
                break
            j = len(P) - 1
            while j > i + 1 and not seg_ok(P[i], P[j]):
                j = i + max(1, (j - i) // 2)
            out.append(P[j])
            i = j
        P = out
        idle = 0
        for _ in range(SHORTCUTS):
            if len(P) < 3 or idle >= SHORTCUT_PATIENCE or stop(np.array(P)):
                break
            idle += 1
            a, b = sorted(rng.choice(len(P) - 1, 2, replace=False) if len(P) > 2 else (0, 1))
            ta, tb = rng.uniform(size=2)
            qa = P[a] + (P[a + 1] - P[a]) * ta
            qb = P[b] + (P[b + 1] - P[b]) * tb
            if b == a:
                continue
            old = path_length(np.array([qa, *P[a + 1 : b + 1], qb]))
            if np.linalg.norm(qb - qa) >= old - 1e-6:
                continue
            if seg_ok(qa, qb):
                P = [*P[: a + 1], qa, qb, *P[b + 1 :]]
                idle = 0
        # drop vertices that lie on straight lines
        keep = [P[0]]
        for k in range(1, len(P) - 1):
            if np.linalg.norm(P[k] - keep[-1]) < 1e-6:
                continue
            keep.append(P[k])
        keep.append(P[-1])
        return np.array(keep)


def _make_validator_class():
    from ompl import base as ob

    class _BatchMotionValidator(ob.MotionValidator):
        """Checks OMPL's straight motions in one numpy batch (see the module doc)."""

        def __init__(self, si, checker, full, delta):
            super().__init__(si)
            self.checker = checker
            self.full = full
            self.delta = delta
            self.lever = checker.lever_arms()

        def checkMotion(self, s1, s2, *rest):  # noqa: N802 (OMPL's name)
            return self.checker.check_motion(
                self.full(s1), self.full(s2), self.delta, include_start=False
            )

    return _BatchMotionValidator


_VALIDATOR = []


def BatchMotionValidator(si, checker, full, delta):  # noqa: N802 (a class factory)
    if not _VALIDATOR:
        _VALIDATOR.append(_make_validator_class())
    return _VALIDATOR[0](si, checker, full, delta)
