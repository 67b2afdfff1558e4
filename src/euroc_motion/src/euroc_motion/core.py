"""The motion module without ROS: goals from TCP poses, plans, straight lines, the
transport configuration, reachability, and the limits handed to the simulator.

``MotionCore`` holds one ``Kinematics``, one ``CollisionChecker`` and one ``Planner`` for
a task description, and answers with status results (strings of ``planning``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from euroc_description import robot

from . import planning
from .collision import HELD_RIGID_MIN_GAP, CollisionChecker, DistanceField
from .errors import MotionError
from .kinematics import PLAN_JOINTS, Kinematics, ReachModel, group_indices, rotation_log
from .maps import UNKNOWN
from .planning import Planner, PlanResult, densify, path_length

NO_IK = "NO_IK"
OUT_OF_REACH = "no IK solution within the joint limits (wrist centre out of the arm's reach)"
REACH_RESTARTS = (8, 24, 24)  # seeded IK restarts per pose in the rounds of reachability()
REACH_TIME_PER_POSE = 0.05  # wall s per pose for one reachability() batch
REACH_NEIGHBOUR = 0.25  # m: solved poses this near seed the later rounds
# rad: a goal on a joint limit (IK clamps to the limits) is taken only when the IK rounds
# find none with every arm joint this far inside: from a joint at its limit the straight
# line that usually follows may need it beyond (motion_planning.test: lwr_joint_4 at
# -2.094 after the path, then no continuous IK 5 mm up the line)
GOAL_LIMIT_MARGIN = 0.05

# The transport configuration: the arm folded over its base with the gripper pointing
# down, the elbow high, so that the axes can carry it across the table: J2 forward
# by 0.5 rad, J4 folded by 1.6 rad (elbow up, -y axis), J6 by 1.0 rad points the TCP
# down. It comes from the LWR's geometry, not from a scene: the TCP stands about 0.2 m
# ahead of the base and 0.7 m above the table, the arm inside a cylinder of radius
# ~0.35 m around the base axis.
TRANSPORT_ARM = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.54, 0.0])
# The map clearance that straight lines keep (m); the planner keeps its margin.
LINE_MAP_MARGIN = 0.005
# m around the arm's links (not the gripper) that a straight line may take as free where
# the arm stands: what euroc_vision clears after each capture (robot_clear_margin), which
# a line started where no capture was taken has not had cleared
ARM_CLEAR_MARGIN = 0.06
# cells (of the resolution) beyond a sphere's radius and margin that free_robot_volume
# frees: the distance field's bound reads sqrt(3) cells short, and a sphere's centre lies
# up to sqrt(3)/2 of a cell off its cell's centre
FIELD_SLACK = 1.5 * 3.0**0.5
# Taken when the first collides where the arm stands (e.g. the space just behind the
# base, which the arm at home hides from the mast, is still unknown): the upper arm
# upright in the base's own column, the TCP lower and further ahead.
TRANSPORT_ARM_ALTERNATIVES = (np.array([0.0, 0.0, 0.0, -2.0, 0.0, 1.54, 0.0]),)


@dataclass
class LineResult:
    status: str
    message: str = ""
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))
    reached: float = 0.0  # fraction of the line that is feasible (0..1)

    @property
    def ok(self) -> bool:
        return self.status == planning.SUCCEEDED


@dataclass
class FollowingLine:
    """The straight TCP line that follows a motion: its end, and the box the gripper
    (and a held object) may touch on it (lo, hi), or None."""

    target: np.ndarray
    touch: tuple[np.ndarray, np.ndarray] | None = None


@dataclass
class Reachability:
    reachable: bool
    q9: np.ndarray | None
    reason: str


class MotionCore:
    """One task description's kinematics, collision model and planner."""

    def __init__(
        self,
        description,
        margin: float = 0.015,
        self_margin: float = 0.005,
        seed: int = 0,
        plan_delta: float = 0.02,
        via_delta: float = 0.01,
        gripper_opening: float = robot.GRIPPER_MAX_OPENING,
    ):
        self.description = description
        self.kin = Kinematics(description, gripper_opening)
        self.checker = CollisionChecker(self.kin, margin, self_margin, seed)
        self.planner = Planner(self.checker, seed, plan_delta, via_delta)
        self.reach_model = ReachModel(self.kin)
        self.seed = int(seed)
        self._ik_calls = 0
        self._map = None  # (grid, origin, resolution) as set, for free_robot_volume

    # --- world ---------------------------------------------------------------------------
    def set_map(self, grid, origin, resolution) -> None:
        """The voxel map; its cells below the table top within the table's extent are the
        table itself, which the checker's table model stands for (with its own margin and
        its exemption inside the allowed-touch box), so they are taken out of the map."""
        if grid is None:
            self._map = None
            self.checker.set_map(None)
            return
        grid = np.array(grid, copy=True)
        res = float(resolution)
        origin = np.asarray(origin, dtype=float)
        centres_z = origin[2] + (np.arange(grid.shape[2]) + 0.5) * res
        centres_x = origin[0] + (np.arange(grid.shape[0]) + 0.5) * res
        centres_y = origin[1] + (np.arange(grid.shape[1]) + 0.5) * res
        hx, hy = (np.asarray(self.description.table.size, dtype=float) / 2).tolist()
        ix = np.flatnonzero(np.abs(centres_x) <= hx)
        iy = np.flatnonzero(np.abs(centres_y) <= hy)
        iz = np.flatnonzero(centres_z < robot.TABLE_TOP_Z)
        if ix.size and iy.size and iz.size:
            grid[np.ix_(ix, iy, iz)] = 0
        self._map = (grid, origin, res)
        self.checker.set_map(DistanceField(grid, origin, res))

    def free_robot_volume(self, q9, margin: float | None = None, arm_only: bool = False) -> int:
        """Marks free the map cells that the robot (and the object it holds) fills at q9,
        with the clearance margin (or ``margin``): it stands there, so nothing else can. A
        start that the map (unknown space, a stale cell of the held object) puts in
        collision can then be left. ``arm_only``: the links but the gripper and a held
        object (whose surroundings hold what is to be gripped or set down on), and in the
        band beyond the links' own volume only unknown cells: an occupied cell there was
        seen, and may be an obstacle the arm stopped beside (a post put down after the
        scan). Returns how many cells changed; the distance field is rebuilt if any."""
        if getattr(self, "_map", None) is None:
            return 0
        grid, origin, res = self._map
        P = self.checker._world_centres(np.asarray(q9, dtype=float)[None])[0]
        m = self.checker.margin if margin is None else float(margin)
        # the field's bound (DistanceField) reads a cell D away (centre to centre) as
        # D - sqrt(3) res, and a sphere's centre lies up to sqrt(3)/2 res off its cell's
        # centre: cells nearer than that are what keeps the clearance below the margin
        r = self.checker.radii + m + FIELD_SLACK * res
        if arm_only:
            keep = ~self.checker._touch_ok
            P, r = P[keep], r[keep]
        changed = 0
        for c, rad in zip(P, r, strict=True):
            lo = np.maximum(np.floor((c - rad - origin) / res).astype(int), 0)
            hi = np.minimum(np.ceil((c + rad - origin) / res).astype(int) + 1, grid.shape)
            if np.any(hi <= lo):
                continue
            axes = [origin[k] + (np.arange(lo[k], hi[k]) + 0.5) * res for k in range(3)]
            X, Y, Z = np.meshgrid(*axes, indexing="ij")
            d2 = (X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2
            inside = d2 <= rad**2
            block = grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
            hit = inside & (block != 0)
            if arm_only:
                body = d2 <= (rad - m - FIELD_SLACK * res) ** 2  # the link's own sphere
                hit &= body | (block == UNKNOWN)
            changed += int(hit.sum())
            block[hit] = 0
        if changed:
            self.checker.set_map(DistanceField(grid, origin, res))
        return changed

    def set_gripper_opening(self, opening: float) -> None:
        self.kin.set_gripper_opening(opening)

    def transport_configuration(self, q9, at_xy=None) -> np.ndarray:
        """q9 with the arm in the transport configuration (axes unchanged): the first of
        TRANSPORT_ARM and its alternatives that is collision-free here and, if given,
        with the axes at ``at_xy`` (where the arm will be carried); TRANSPORT_ARM when
        none is."""
        first = None
        for arm in (TRANSPORT_ARM, *TRANSPORT_ARM_ALTERNATIVES):
            q = np.asarray(q9, dtype=float).copy()
            q[2:] = np.clip(arm, self.kin.lower[2:], self.kin.upper[2:])
            first = q if first is None else first
            there = q.copy()
            if at_xy is not None:
                there[:2] = at_xy
            if self.checker.is_valid(q) and self.checker.is_valid(there):
                return q
        return first

    # --- IK --------------------------------------------------------------------------
    def goal_configurations(
        self, T_world_tcp, seed9, group: str, n: int = 1, restarts: int = 48, rounds: int = 3
    ) -> tuple[list[np.ndarray], str]:
        """Collision-free IK solutions (nearest to seed9 first) and, if none, why. Those
        on a joint limit only if no round finds one inside (``GOAL_LIMIT_MARGIN``). Each
        round keeps the solutions nearest the seed; when all of those collide, a last
        round keeps every distinct one: near the table's edge the nearest may all leave
        the map while one farther off (the base elsewhere on its axes) is free."""
        self._ik_calls += 1
        found_any = False
        first_why = ""
        on_limit: list[np.ndarray] = []
        for round_ in range(rounds + 1):
            if round_ == rounds and (on_limit or not found_any):
                break  # the wide round only when every solution found collides
            sols = self.kin.ik(
                T_world_tcp,
                seed9,
                group,
                n_solutions=max(8, 4 * n) if round_ < rounds else restarts + 1,
                seed=self.seed * 7919 + self._ik_calls * 31 + round_,
                restarts=restarts,
            )
            if not sols:
                continue
            found_any = True
            ok = self.checker.check(np.array(sols))
            valid = [q for q, v in zip(sols, ok, strict=True) if v]
            inside = self._inside_limits(valid)
            if inside:
                return inside[:n], ""
            on_limit = on_limit or valid
            if not valid:
                first_why = first_why or self.checker.explain(sols[0])
        if on_limit:
            return on_limit[:n], ""
        if not found_any:
            return [], "no IK solution within the joint limits"
        return [], f"every IK solution collides (first: {first_why})"

    def goals_for(
        self, T_world_tcp, seed9, group: str, n: int, line_to: FollowingLine | None = None
    ) -> tuple[list[np.ndarray], str, str]:
        """(goals, why there are none, a note): goal_configurations; with ``line_to`` (the
        straight TCP line that follows the motion: an approach, a set-down) those first
        from which that line is free, as move_linear would plan it (see line_group), with
        its own allowed-touch box: a goal whose elbow or base stands where the line then
        meets an obstacle leaves the line nowhere to go. When no goal found has a free
        line, the goals as they are, and the note says so (the line's own planning then
        says why it is blocked)."""
        if line_to is None:
            return (*self.goal_configurations(T_world_tcp, seed9, group, n=n), "")
        goals, why = self.goal_configurations(T_world_tcp, seed9, group, n=2 * n)
        if not goals:
            return goals, why, ""
        free = self._with_free_line(goals, line_to, n)
        if free:
            return free, "", ""
        return goals[:n], "", f"no goal of {len(goals)} with a free line on; the nearest taken"

    def _with_free_line(self, goals, line_to: FollowingLine, n: int) -> list[np.ndarray]:
        """The first n goals (in their order) from which line_to is free."""
        box = self.checker.allowed_box
        self.checker.set_allowed_touch(*(line_to.touch or (None, None)))
        group = self.line_group()
        free: list[np.ndarray] = []
        try:
            for q in goals:
                if len(free) == n:
                    break
                if self.straight_line(q, line_to.target, group, free_start=False).ok:
                    free.append(q)
            return free
        finally:
            self.checker.set_allowed_touch(*(box or (None, None)))

    def line_group(self) -> str:
        """The group of a line the state machine asks for: all nine joints, the arm alone
        where the axes are locked."""
        return "arm" if self.kin.axes_locked else "all"

    def _inside_limits(self, sols: list[np.ndarray]) -> list[np.ndarray]:
        """The solutions (in their order) with every arm joint GOAL_LIMIT_MARGIN inside
        its limits."""
        arm = list(group_indices("arm"))
        lo, hi = self.kin.lower[arm] + GOAL_LIMIT_MARGIN, self.kin.upper[arm] - GOAL_LIMIT_MARGIN
        return [q for q in sols if np.all(q[arm] >= lo) and np.all(q[arm] <= hi)]

    def reachability(
        self,
        poses,
        seed9,
        group: str = "all",
        restarts: tuple[int, ...] = REACH_RESTARTS,
        time_per_pose: float = REACH_TIME_PER_POSE,
        linear=None,
    ) -> list[Reachability]:
        """For each candidate TCP pose (4x4 world): reachable, a joint solution, reason.

        One batch for all poses, cheapest rejections first: (1) the wrist centre out of
        the arm's reach from every shoulder position the group allows (no IK at all);
        (2) IK of every remaining pose at once, from the seed and ``restarts[0]`` seeded
        restarts per pose; (3) one collision check of all converged solutions; (4) for
        the poses still without a collision-free solution, rounds with the solutions of
        solved poses nearby as seeds plus ``restarts[k]`` new restarts. The batch stops
        after ``time_per_pose`` wall seconds per pose; poses undecided then are answered
        unreachable ("time budget ...").

        ``linear`` (one bool per pose, or None): poses reached by a straight line from a
        planned one keep the straight line's clearance (``_linear_clear``: the gripper,
        the flange and a held object ``LINE_MAP_MARGIN``, the links above the planner's
        margin), not the planner's: the line is what will take the arm there. The gripper
        keeps it from the table too: the line that sets an object down lets the fingers
        touch around the object (its allowed-touch box), which a batch of poses elsewhere
        cannot give each pose, so the planner's table margin would refuse fingers that end
        just above a zone."""

        t0 = time.perf_counter()
        seed9, idx, margins = self._reach_request(poses, seed9, group, linear)
        out, Ts = self._reach_targets(poses)
        if not poses:
            return []
        Ts = np.array(Ts)
        deadline = t0 + max(0.0, float(time_per_pose)) * len(poses)
        # (1) the wrist centre against the arm's reach
        if group != "axes":
            far = self.reach_model.out_of_reach(Ts, seed9, 0 in idx)
            for i in np.flatnonzero(far):
                if out[i] is None:
                    out[i] = Reachability(False, None, OUT_OF_REACH)
        self._ik_calls += 1
        rng = np.random.default_rng(self.seed * 7919 + self._ik_calls * 31)
        base = np.clip(seed9, self.kin.lower, self.kin.upper)
        rounds = np.zeros(len(poses), dtype=int)
        first_bad: dict[int, np.ndarray] = {}
        # (2)-(4) the IK rounds
        for round_, k in enumerate(restarts):
            todo = [i for i in range(len(poses)) if out[i] is None]
            if not todo or time.perf_counter() > deadline:
                break
            rows, tgt = self._reach_seeds(Ts, out, todo, round_, k, base, idx, rng)
            rounds[todo] += 1
            Q, done = self.kin.ik_rows(
                Ts, np.array(rows), np.array(tgt), group, need=2, deadline=deadline
            )
            tgt = np.array(tgt)
            if np.any(done):
                self._take_solutions(Q[done], tgt[done], margins, seed9, out, first_bad)
        for i in range(len(poses)):
            if out[i] is None:
                every_round_run = rounds[i] >= len(restarts)
                why = self._unreached_reason(
                    i, first_bad, margins, every_round_run, deadline, time_per_pose
                )
                out[i] = Reachability(False, None, why)
        return out

    def _reach_request(
        self, poses, seed9, group: str, linear
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """reachability()'s seed (9,), the joints its IK moves (the group's, without the
        axes where they are locked) and each pose's margin to the map and the table
        (LINE_MAP_MARGIN for a linear pose, NaN: the checker's own); MotionError for a bad
        seed, a group the scene cannot move, or ``linear`` of another length."""
        seed9 = np.asarray(seed9, dtype=float).reshape(-1)
        if seed9.size != 9 or not np.all(np.isfinite(seed9)):
            raise MotionError("seed configuration needs 9 finite values")
        idx = np.array(group_indices(group))
        if self.kin.axes_locked:
            if group == "axes":
                raise MotionError("the axes are locked in this scene")
            idx = idx[idx >= 2]
        if linear is not None and len(linear) != len(poses):
            raise MotionError(f"linear has {len(linear)} entries for {len(poses)} poses")
        flags = [False] * len(poses) if linear is None else [bool(x) for x in linear]
        margins = np.array([LINE_MAP_MARGIN if f else np.nan for f in flags])
        return seed9, idx, margins

    @staticmethod
    def _reach_targets(poses) -> tuple[list[Reachability | None], list[np.ndarray]]:
        """The answers so far (a bad pose's, None for the others) and the poses as 4x4
        arrays (the identity standing in for a bad one)."""
        out: list[Reachability | None] = [None] * len(poses)
        Ts = []
        for i, T in enumerate(poses):
            T = np.asarray(T, dtype=float)
            if T.shape != (4, 4) or not np.all(np.isfinite(T)):
                out[i] = Reachability(False, None, "target must be a finite 4x4 transform")
                T = np.eye(4)
            Ts.append(T)
        return out, Ts

    def _reach_seeds(self, Ts, out, todo, round_: int, k, base, idx, rng) -> tuple[list, list]:
        """The IK seed rows of one round and the index of the pose each is for: per pose of
        ``todo``, the seed configuration (``base``) in the first round, the solutions of
        the (at most two) nearest solved poses within REACH_NEIGHBOUR in the later ones,
        then ``k`` seeded restarts (the joints ``idx`` uniform within their limits)."""
        lo, hi = self.kin.lower, self.kin.upper
        rows, tgt = [], []
        solved = [i for i in range(len(out)) if out[i] is not None and out[i].reachable]
        for i in todo:
            seeds = [base] if round_ == 0 else []
            if round_ > 0 and solved:  # solved neighbours (pre-grasp, grasp, retreat)
                d = np.linalg.norm(Ts[solved, :3, 3] - Ts[i, :3, 3], axis=1)
                for j in np.argsort(d)[:2]:
                    if d[j] < REACH_NEIGHBOUR:
                        seeds.append(out[solved[j]].q9)
            R = np.repeat(base[None], int(k), axis=0)
            R[:, idx] = rng.uniform(lo[idx], hi[idx], size=(int(k), idx.size))
            seeds.extend(R)
            rows.extend(seeds)
            tgt.extend([i] * len(seeds))
        return rows, tgt

    def _take_solutions(self, Q, tgt, margins, seed9, out, first_bad) -> None:
        """From converged IK solutions Q (their poses' indices ``tgt``), checked with each
        pose's margins: a pose with a collision-free one is answered reachable with the
        one nearest the seed (largest joint difference); otherwise its first colliding
        solution is kept in ``first_bad`` (to explain why it is unreachable)."""
        valid = self._check_with(Q, margins[tgt])
        for i in np.unique(tgt):
            mine = tgt == i
            good = Q[mine & valid] if np.any(valid[mine]) else None
            if good is None:
                first_bad.setdefault(int(i), Q[mine][0])
                continue
            order = np.argsort(np.max(np.abs(good - seed9), axis=1))
            out[int(i)] = Reachability(True, good[order[0]].copy(), "")

    def _unreached_reason(
        self, i, first_bad, margins, every_round_run: bool, deadline: float, time_per_pose
    ) -> str:
        """Why pose i has no collision-free solution: its IK solutions collide (the first
        one explained), the batch's time ran out before its rounds did, or IK found
        none."""
        if i in first_bad:
            if np.isnan(margins[i]):
                return f"every IK solution collides (first: {self.checker.explain(first_bad[i])})"
            m = float(margins[i])
            with self.checker.links_grown(max(0.0, self.checker.margin - m)):
                why = self.checker.explain(first_bad[i], map_margin=m, table_margin=m)
            return f"every IK solution collides (first: {why})"
        if not every_round_run or time.perf_counter() > deadline:
            return f"undecided: time budget of the batch ({time_per_pose:g} s per pose) spent"
        return "no IK solution within the joint limits"

    def _check_with(self, Q, margins) -> np.ndarray:
        """Valid (N,) for configurations Q, row i against the map and the table with
        margins[i] (NaN: the checker's own margin)."""
        valid = np.zeros(len(Q), dtype=bool)
        own = np.isnan(margins)
        if np.any(own):
            valid[own] = self.checker.check(Q[own])
        for m in np.unique(margins[~own]):
            rows = margins == m
            valid[rows] = self._linear_clear(Q[rows], float(m))
        return valid

    def _linear_clear(self, Q, m: float) -> np.ndarray:
        """Valid (N,) for configurations reached by a straight line, with the line's rule
        (see _line_clear): the gripper, the flange and a held object keep m from the map
        and the table, the links above the planner's margin."""
        ok = self.checker.check(Q, map_margin=m, table_margin=m)
        extra = self.checker.margin - m
        if np.any(ok) and extra > 0:
            with self.checker.links_grown(extra):
                ok &= self.checker.check(Q, map_margin=m, table_margin=m)
        return ok

    # --- planning --------------------------------------------------------------------
    def plan_to_joints(
        self, start9, goal9, group="all", planner="RRTConnect", budget=2.0, should_stop=None
    ) -> PlanResult:
        res = self.planner.plan(start9, goal9, group, planner, budget, should_stop)
        if self._repair_start(start9, res):
            res = self.planner.plan(start9, goal9, group, planner, budget, should_stop)
        return res

    def _repair_start(self, start9, res: PlanResult) -> bool:
        """A start in collision with the map only: its own volume is set free (see
        free_robot_volume); True if the query should be tried again."""
        if res.status != planning.START_IN_COLLISION:
            return False
        c = self.checker.clearances(np.asarray(start9, dtype=float))
        if not (
            float(c["held"][0]) >= HELD_RIGID_MIN_GAP
            and float(c["table"][0]) >= 0.0
            and float(c["mast"][0]) >= 0.0
            and float(c["self"][0]) >= self.checker.self_margin
        ):
            return False
        return self.free_robot_volume(start9) > 0

    def plan_to_pose(
        self,
        start9,
        T_world_tcp,
        group="all",
        planner="RRTConnect",
        budget=2.0,
        should_stop=None,
        n_goals: int = 4,
        line_to: FollowingLine | None = None,
    ) -> PlanResult:
        """Plans to the collision-free IK solutions of the pose at once (a goal region:
        the straight segment to each, nearest first, then OMPL towards all of them), so
        that no single hard solution takes the whole budget. ``line_to``: the straight
        line that follows; see goals_for."""
        start9 = np.asarray(start9, dtype=float)
        try:
            goals, why, note = self.goals_for(T_world_tcp, start9, group, n_goals, line_to)
        except MotionError as exc:
            return PlanResult(planning.INVALID_REQUEST, str(exc))
        if not goals:
            status = NO_IK if "no IK" in why else planning.GOAL_IN_COLLISION
            return PlanResult(status, why)
        res = self.plan_to_joints(start9, np.array(goals), group, planner, budget, should_stop)
        res.note = note
        return res

    def plan_via_transport(
        self,
        start9,
        T_world_tcp,
        planner="RRTConnect",
        budget=2.0,
        should_stop=None,
        n_goals: int = 4,
        line_to: FollowingLine | None = None,
    ) -> list[PlanResult]:
        """The paper's C-space adaptation for a long move: the arm into the transport
        configuration, the axes alone towards the goal, the last leg in 9 DOF. Of the IK
        solutions (nearest first) the first whose base position takes a folded arm (see
        transport_configuration) is the goal; when none does (an obstacle where the folded
        arm would stand), or a leg finds no plan, one 9-DOF plan to the pose instead.
        Returns the legs' results, the last one failed if the move is not possible."""
        t0 = time.perf_counter()
        start9 = np.asarray(start9, dtype=float)

        def left():
            return max(0.1, budget - (time.perf_counter() - t0))

        try:
            goals, why, note = self.goals_for(T_world_tcp, start9, "all", n_goals, line_to)
        except MotionError as exc:
            return [PlanResult(planning.INVALID_REQUEST, str(exc))]
        if not goals:
            return [PlanResult(NO_IK if "no IK" in why else planning.GOAL_IN_COLLISION, why)]
        legs = self._transport_legs(start9, goals, planner, left, should_stop)
        legs[-1].note = note
        return legs

    def _transport_legs(self, start9, goals, planner, left, should_stop) -> list[PlanResult]:
        """plan_via_transport's legs towards the first goal a folded arm can take."""
        for goal in goals:
            fold = self.transport_configuration(start9, at_xy=goal[:2])
            base = fold.copy()
            base[:2] = goal[:2]
            if not (self.checker.is_valid(fold) and self.checker.is_valid(base)):
                continue
            legs = []
            for a, b, group in ((start9, fold, "arm"), (fold, base, "axes"), (base, goal, "all")):
                res = self.plan_to_joints(a, b, group, planner, left(), should_stop)
                legs.append(res)
                if not res.ok:
                    break
            if legs[-1].ok:
                return legs
            if should_stop is not None and should_stop():
                return legs[-1:]
            break  # a leg without a plan: the 9-DOF plan below, not the next goal
        return [self.plan_to_joints(start9, np.array(goals), "all", planner, left(), should_stop)]

    # --- straight lines -----------------------------------------------------------------
    def straight_line(
        self,
        start9,
        T_goal,
        group: str = "arm",
        step: float = 0.005,
        max_joint_jump: float = 0.2,
        free_start: bool = True,
    ) -> LineResult:
        """Joint path along the straight TCP line (position linear, rotation slerped) from
        start9's TCP to T_goal, IK per ``step`` metres (or 0.02 rad) seeded by the last
        solution; checked for collision with the planner's guarantee. In the group "all"
        the arm alone first, all nine joints where the arm alone does not make it: the
        nine-joint IK slides the base along (up to 10 cm over a 16 cm set-down), into
        space the planner never vetted for it, beside what the base stood clear of.
        ``free_start``: a start the map puts in collision may free its own volume (see
        free_robot_volume); False for a start the robot is not at (the map stays as it
        is). Of two failures, the one that got further along the line."""
        if group != "all":
            return self._line(start9, T_goal, group, step, max_joint_jump, free_start)
        arm = self._line(start9, T_goal, "arm", step, max_joint_jump, free_start)
        if arm.ok:
            return arm
        line = self._line(start9, T_goal, "all", step, max_joint_jump, free_start)
        return line if line.ok or line.reached >= arm.reached else arm

    def _line(self, start9, T_goal, group, step, max_joint_jump, free_start) -> LineResult:
        start9 = np.asarray(start9, dtype=float).reshape(9)
        T0 = self.kin.tcp_one(start9)
        T_goal = np.asarray(T_goal, dtype=float)
        dp = T_goal[:3, 3] - T0[:3, 3]
        w = rotation_log((T_goal[:3, :3] @ T0[:3, :3].T)[None])[0]
        n = max(1, int(np.ceil(max(np.linalg.norm(dp) / step, np.linalg.norm(w) / 0.02))))
        q = start9.copy()
        path = [q.copy()]
        for i in range(1, n + 1):
            s = i / n
            T = np.eye(4)
            T[:3, 3] = T0[:3, 3] + s * dp
            T[:3, :3] = _rotvec_matrix(w * s) @ T0[:3, :3]
            sols = self.kin.ik(T, q, group, n_solutions=1, seed=i, restarts=0)
            if not sols or np.max(np.abs(sols[0] - q)) > max_joint_jump:
                return LineResult(
                    NO_IK, f"no continuous IK at {s:.0%} of the line", np.array(path), (i - 1) / n
                )
            q = sols[0]
            path.append(q.copy())
        dense = densify(np.array(path), self.checker.lever_arms(), self.planner.via_delta)
        ok = self._line_clear(dense)
        if (
            free_start
            and not ok[0]
            and self._repair_start(start9, PlanResult(planning.START_IN_COLLISION, "line start"))
        ):
            ok = self._line_clear(dense)
        if (
            free_start
            and not np.all(ok)
            and self.free_robot_volume(start9, ARM_CLEAR_MARGIN, arm_only=True)
        ):
            # the arm's own surroundings where it stands, as the vision node clears them
            # after each capture: a line that only grazes their unseen cells may go
            ok = self._line_clear(dense)
        if not np.all(ok):
            k = int(np.flatnonzero(~ok)[0])
            why = self.checker.explain(dense[k], map_margin=self._line_margin())
            if not why:
                why = self._arm_too_near(dense[k])
            return LineResult(
                planning.GOAL_IN_COLLISION if k == len(dense) - 1 else planning.NO_PLAN,
                f"line blocked: {why}",
                dense[:k],
                k / len(dense),
            )
        return LineResult(planning.SUCCEEDED, "", dense, 1.0)

    def _line_margin(self) -> float:
        return min(self.checker.margin, LINE_MAP_MARGIN)

    def _line_clear(self, dense) -> np.ndarray:
        """Per configuration of a line: valid. Straight lines are the short, slow,
        force-guarded moves near the table (approach, set-down, lift): the gripper, the
        flange and a held object keep LINE_MAP_MARGIN from the map, as they must come near
        what they grip or set down. The links above keep the planner's margin: nothing
        there needs to come near, and the map's cells are coarse (a ray that passed an
        obstacle's edge marks free a cell it partly fills; the mast's calibration leaves a
        residual of millimetres) where a link passing a post 5 mm off grazes it."""
        m, extra = self._line_margin(), self.checker.margin - self._line_margin()
        ok = self.checker.check(dense, map_margin=m)
        if np.any(ok) and extra > 0:
            # (the table margin as it was: the links grown by extra keep margin - extra)
            with self.checker.links_grown(extra):
                ok &= self.checker.check(dense, map_margin=m, table_margin=m)
        return ok

    def _arm_too_near(self, q9) -> str:
        """Why the links' check of _line_clear refused q9: the nearest link, and what it
        comes near (the map's occupied or unknown cell), or the table."""
        with self.checker.links_grown(self.checker.margin - self._line_margin()):
            c = {k: float(v[0]) for k, v in self.checker.clearances(q9).items()}
            kind = "map" if c["map"] <= c["table"] else "table"
            link = self.checker._worst(q9, kind)
            near = self.checker._what_is_near(q9) if kind == "map" else ""
        return f"{link} within the planner's margin {self.checker.margin:.3f} m of the {kind}{near}"

    # --- execution limits ---------------------------------------------------------------
    def execution_limits(self, speed_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(velocity, acceleration) per joint of q9: the scene's limits × speed_scale
        (acceleration × speed_scale²), handed to move_along_joint_path."""
        s = float(np.clip(speed_scale, 1e-3, 1.0))
        return self.kin.velocity * s, self.kin.acceleration * s * s


def _rotvec_matrix(w: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(w))
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def joint_names(group: str, axes_locked: bool = False) -> list[str]:
    """Interface joint names of a group (the axes dropped when locked)."""
    idx = [i for i in group_indices(group) if not (axes_locked and i < 2)]
    return [PLAN_JOINTS[i] for i in idx]


__all__ = [
    "FollowingLine",
    "MotionCore",
    "LineResult",
    "Reachability",
    "TRANSPORT_ARM",
    "joint_names",
    "path_length",
]
