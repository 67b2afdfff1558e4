"""Planning benchmark: euroc_motion's planners against plain OMPL over pybullet checks.

For each scene (task 3 and task 4 maps), seeded queries in 9 DOF: a chain of TCP goals
above the table (gripper down), each solved by euroc_motion's collision-free IK, and
planned from the previous goal. Planners RRTConnect, LBKPIECE1 and BKPIECE1 of
euroc_motion (sphere model + distance field over a VoxelGrid built from the true
obstacles and objects, since vision may not publish one yet) run side by side with the
baseline: plain OMPL RRTConnect with its default motion checks (resolution 0.005 of the
space) over pybullet collision checks of the true geometry, simplified by OMPL.

Per planner: success, planning time (median, p95; simplification and dense re-check
included), joint-space path length, collision checks per second, penetration of the
executed curve (the host's trajectory law sampled at <= 1 mm of motion, checked in
pybullet against the true obstacles, the table and the true robot base from the
evaluation service), the executed duration from get_timing_along_joint_path against
time-optimal references of the same path, and for RRTConnect the real execution
(collisions in the host's log).

    python -m euroc_eval.bench planning [--queries 10] [--quick] [--no-write]
    python -m euroc_eval.bench planning --only task4_v1_2:1,3 --only task4_v2_1:5 --no-grasps

``--only`` runs the named queries of the same seeded chains (for iterating on the hard
ones; OMPL's generator, seeded once per process, then draws another sequence), without
executing them and without writing docs/benchmarks.md; so does ``--no-grasps``.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

import numpy as np
import yaml

from euroc_eval.report import machine, table, write_section

SCENES = ("task3_v1", "task4_v1_2", "task4_v2_1")
PLANNERS = ("RRTConnect", "LBKPIECE1", "BKPIECE1")
BUDGET = 2.0
BASELINE_BUDGET = 10.0
DOWN = np.diag([1.0, -1.0, -1.0])


# --- the truth -------------------------------------------------------------------------
def true_boxes(world_state: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    from euroc_description.poses import pose_to_matrix

    out = []
    for group in ("obstacles", "objects"):
        for body in (world_state.get(group) or {}).values():
            T = pose_to_matrix(body["pose"])
            for s in body["shape"]:
                M = T @ pose_to_matrix(s.get("pose", [0.0] * 6))
                if s["type"] == "box":
                    out.append((M, np.asarray(s["size"], dtype=float)))
                else:
                    r, h = float(s["radius"]), float(s["length"])
                    out.append((M, np.array([2 * r, 2 * r, h])))
    return out


class PybulletWorld:
    """The robot (URDF of the description, at the true base) and the true boxes and
    table in a DIRECT client: the baseline's checker and the penetration re-check."""

    def __init__(self, description, boxes, T_base_correction=None):
        import pybullet as pb

        from euroc_description.poses import matrix_to_position_quaternion
        from euroc_description.urdf import generate_urdf

        self.pb = pb
        self.cid = pb.connect(pb.DIRECT)
        fd, path = tempfile.mkstemp(suffix=".urdf")
        with os.fdopen(fd, "w") as f:
            f.write(generate_urdf(description))
        C = np.eye(4) if T_base_correction is None else T_base_correction
        p, q = matrix_to_position_quaternion(C)
        self.robot = pb.loadURDF(
            path, p.tolist(), q.tolist(), useFixedBase=True, physicsClientId=self.cid
        )
        os.unlink(path)
        self.index = {}
        for j in range(pb.getNumJoints(self.robot, physicsClientId=self.cid)):
            info = pb.getJointInfo(self.robot, j, physicsClientId=self.cid)
            self.index[info[1].decode()] = j
            self.index["link:" + info[12].decode()] = j
        self.joints = [
            self.index[n] for n in ("axis_x", "axis_y", *[f"lwr_joint_{i}" for i in range(1, 8)])
        ]
        for n in ("gripper_finger_left_joint", "gripper_finger_right_joint"):
            if n in self.index:
                pb.resetJointState(self.robot, self.index[n], 0.035, physicsClientId=self.cid)
        self.obstacles = []
        sx, sy = description.table.size
        for T, size in [*boxes, (_translation(0, 0, -0.375), np.array([sx, sy, 0.75]))]:
            shape = pb.createCollisionShape(
                pb.GEOM_BOX, halfExtents=(size / 2).tolist(), physicsClientId=self.cid
            )
            p, q = matrix_to_position_quaternion(T)
            self.obstacles.append(
                pb.createMultiBody(0, shape, -1, p.tolist(), q.tolist(), physicsClientId=self.cid)
            )
        self.table = self.obstacles[-1]
        self.base_link = self.index["link:lwr_base"]
        self.checks = 0

    def penetration(self, q9) -> float:
        """Deepest penetration (m, > 0 inside) of the robot into a box or the table."""
        pb = self.pb
        for j, v in zip(self.joints, q9, strict=True):
            pb.resetJointState(self.robot, j, float(v), physicsClientId=self.cid)
        pb.performCollisionDetection(physicsClientId=self.cid)
        self.checks += 1
        worst = -1.0
        for c in pb.getContactPoints(bodyA=self.robot, physicsClientId=self.cid):
            if c[2] == self.table and c[3] == self.base_link:
                continue  # the arm's base stands on the table
            worst = max(worst, -c[8])
        return worst

    def valid(self, q9) -> bool:
        return self.penetration(q9) <= 0.0

    def close(self):
        self.pb.disconnect(self.cid)


def _translation(x, y, z):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


# --- queries ---------------------------------------------------------------------------
def make_queries(core, start9, n, seed):
    """A chain of n collision-free goals (IK of seeded TCP poses, gripper down)."""
    rng = np.random.default_rng(seed)
    goals = []
    prev = np.asarray(start9, dtype=float)
    tries = 0
    while len(goals) < n and tries < 40 * n:
        tries += 1
        T = np.eye(4)
        yaw = rng.uniform(-math.pi, math.pi)
        Rz = np.array(
            [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
        )
        T[:3, :3] = Rz @ DOWN
        T[:3, 3] = [rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8), rng.uniform(0.08, 0.35)]
        sols, _ = core.goal_configurations(T, prev, "all", n=1)
        if sols:
            goals.append(sols[0])
            prev = sols[0]
    starts = [np.asarray(start9, dtype=float), *goals[:-1]]
    return list(zip(starts, goals, strict=True))


# --- planners --------------------------------------------------------------------------
def baseline_plan(world, kin, start, goal, budget):
    from ompl import base as ob
    from ompl import geometric as og

    space = ob.RealVectorStateSpace(9)
    bounds = ob.RealVectorBounds(9)
    for i in range(9):
        bounds.setLow(i, float(kin.lower[i]))
        bounds.setHigh(i, float(kin.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: world.valid([s[i] for i in range(9)]))
    ss.getSpaceInformation().setStateValidityCheckingResolution(0.005)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    a, b = space.allocState(), space.allocState()
    for i in range(9):
        a[i], b[i] = float(start[i]), float(goal[i])
    ss.setStartAndGoalStates(a, b)
    checks0 = world.checks
    t0 = time.perf_counter()
    status = ss.solve(budget)
    ok = ss.haveExactSolutionPath() and "Exact" in str(status)
    path = None
    if ok:
        ss.simplifySolution(1.0)
        p = ss.getSolutionPath()
        path = np.array([[p.getState(k)[i] for i in range(9)] for k in range(p.getStateCount())])
    dt = time.perf_counter() - t0
    return ok, dt, path, world.checks - checks0


def executed_curve(path, v, a, step=0.001, lever=None):
    """Samples of the host's trajectory law through the via points (<= step of motion)."""
    from euroc_sim.trajectory import plan_trajectory

    traj = plan_trajectory(path[0], path[1:], v, a)
    lever = np.ones(path.shape[1]) if lever is None else lever
    motion = float(np.sum(np.abs(np.diff(path, axis=0)) * lever))
    n = max(2, int(math.ceil(motion / step)) * 2)
    t = np.linspace(0.0, traj.duration, n)
    return traj, traj.sample(t)[0]


def _pchip_path(P, v):
    """The host's geometric curve through the via points P (as docs/trajectory_and_scoring.md
    defines it): a PCHIP of the moving joints over the chord length of q / vmax. Returns
    (scipy PchipInterpolator, moving mask), or (None, mask) when nothing moves."""
    from scipy.interpolate import PchipInterpolator

    P = np.asarray(P, dtype=float)
    moving = np.max(np.abs(P - P[0]), axis=0) > 1e-9
    keep = [0]
    for i in range(1, len(P)):
        if np.max(np.abs(P[i, moving] - P[keep[-1], moving]), initial=0.0) > 1e-9:
            keep.append(i)
    if len(keep) < 2:
        return None, moving
    y = P[keep][:, moving]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(y / v[moving], axis=0), axis=1))])
    return PchipInterpolator(s, y, axis=0), moving


def toppra_time(P, v, a, per_segment: int = 20, max_step: float = 0.005):
    """Duration of TOPP-RA's time-optimal parameterisation of the host's curve through P
    under the same joint velocity and acceleration limits (at rest at both ends); None
    when toppra is not installed (requirements-bench.txt) or fails."""
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
        from toppra.interpolator import AbstractGeometricPath
    except ImportError:
        return None
    curve, moving = _pchip_path(P, v)
    if curve is None:
        return 0.0
    knots = curve.x

    class Curve(AbstractGeometricPath):
        def __call__(self, ss, order=0):
            return curve(ss, nu=order) if order else curve(ss)

        @property
        def dof(self):
            return int(np.count_nonzero(moving))

        @property
        def path_interval(self):
            return np.array([knots[0], knots[-1]])

    grid = [knots[:1]]
    for k in range(len(knots) - 1):
        n = max(per_segment, int(math.ceil((knots[k + 1] - knots[k]) / max_step)))
        grid.append(np.linspace(knots[k], knots[k + 1], n + 1)[1:])
    vm, am = v[moving], a[moving]
    try:
        inst = toppra.algorithm.TOPPRA(
            [
                toppra.constraint.JointVelocityConstraint(np.stack([-vm, vm], axis=1)),
                toppra.constraint.JointAccelerationConstraint(np.stack([-am, am], axis=1)),
            ],
            Curve(),
            gridpoints=np.concatenate(grid),
            parametrizer="ParametrizeConstAccel",
        )
        traj = inst.compute_trajectory(0.0, 0.0)
    except Exception:  # noqa: BLE001 (a reference that failed is reported as missing)
        return None
    return None if traj is None else float(traj.duration)


def polyline_time(P, v, a) -> float:
    """Exact time-optimal duration along a polyline at rest at every vertex (straight
    segments, rest-to-rest: triangle or trapezoid profile per segment)."""
    total = 0.0
    for d in np.diff(P, axis=0):
        moving = np.abs(d) > 1e-12
        if not np.any(moving):
            continue
        vs = float(np.min(v[moving] / np.abs(d[moving])))
        acc = float(np.min(a[moving] / np.abs(d[moving])))
        if vs * vs / acc >= 1.0:  # triangle
            total += 2.0 * math.sqrt(1.0 / acc)
        else:
            total += 1.0 / vs + vs / acc
    return total


# --- grasp planning with motion's reachability -------------------------------------------
def grasp_timing(scene_name="task1_v1", seed=1):
    """Grasp planning (euroc_grasping, target zone places) with MotionCore.reachability
    on a 2 cm map of the true objects (no ROS): one batch for the candidates and one for
    their places, against one reachability call per pose. Rows: object, mode, seconds,
    calls, poses, grasps."""
    from euroc_description.description import TaskDescription
    from euroc_description.poses import pose_to_matrix
    from euroc_grasping.grasps import GraspConfig, GraspPlanner
    from euroc_grasping.places import PlaceConfig, PlacePlanner
    from euroc_grasping.reach import BatchReach
    from euroc_grasping.solid import GripperModel, ObjectSolid
    from euroc_motion.core import MotionCore
    from euroc_motion.maps import boxes_of_shapes, grid_from_boxes
    from euroc_sim.scenes import SceneLibrary
    from euroc_sim.world import START_CONFIGURATION

    scene = SceneLibrary().load(scene_name)
    desc = TaskDescription.from_yaml(scene.public_yaml, scene_name)
    poses = {n: pose_to_matrix(o["start_pose"]) for n, o in scene.internal["objects"].items()}
    boxes = [b for n, o in desc.objects.items() for b in boxes_of_shapes(o.shapes, poses[n])]
    core = MotionCore(desc, seed=seed)
    core.set_map(*grid_from_boxes(boxes, resolution=0.02))
    q9 = np.array(
        [
            START_CONFIGURATION[j]
            for j in ("axis_x", "axis_y", *[f"lwr_joint_{i}" for i in range(1, 8)])
        ]
    )
    gripper = GripperModel(desc.robot.gripper_tcp)
    zone = next(iter(desc.target_zones.values()))
    rows = []
    for name, obj in desc.objects.items():
        T_wo = poses[name]
        solid = ObjectSolid.from_description(obj, GraspConfig().point_spacing)
        pts = solid.world_points(T_wo)
        lo, hi = pts.min(axis=0) - 0.02, pts.max(axis=0) + 0.02
        hi[2] = pts.max(axis=0)[2] + 0.06
        for mode in ("one call per pose", "batch"):

            def check(ps, lo=lo, hi=hi, mode=mode):
                core.checker.set_allowed_touch(lo, hi)
                try:
                    if mode == "batch":
                        return [(a.reachable, a.q9) for a in core.reachability(ps, q9)]
                    return [(a.reachable, a.q9) for T in ps for a in core.reachability([T], q9)]
                finally:
                    core.checker.set_allowed_touch(None)

            reach = BatchReach(check)
            places = PlacePlanner(PlaceConfig(), gripper)

            target = places.zone_target(solid, T_wo, "zone", zone.target_position)
            t0 = time.perf_counter()
            grasps, _ = GraspPlanner(GraspConfig(), gripper).plan(
                solid, T_wo, (), None, reach, target
            )
            dt = time.perf_counter() - t0
            calls = reach.calls if mode == "batch" else reach.checked
            rows.append([name, mode, dt, calls, reach.checked, len(grasps)])
            print(f"grasps {name} ({mode}): {dt:.2f} s, {len(grasps)} grasps", flush=True)
    return rows


# --- main ------------------------------------------------------------------------------
def parse_only(items) -> dict[str, set[int]]:
    """{scene: query indices} from ``--only SCENE:i,j`` arguments."""
    out: dict[str, set[int]] = {}
    for item in items or ():
        scene, _, idx = item.partition(":")
        if not idx:
            raise SystemExit(f"--only needs SCENE:i[,j...], got {item!r}")
        out.setdefault(scene, set()).update(int(i) for i in idx.split(","))
    return out


def run(scenes, n_queries, seed, log_dir, execute=True, only=None):
    """Each scene in one simulator (evaluation on): its queries planned by ours and by the
    baseline, every path found judged, and with `execute` the RRTConnect chain run;
    {scene: {results: {planner: [record]}, executed, collisions, n}}."""
    import rospy

    from euroc_eval.client import ChallengeClient
    from euroc_eval.session import RosSession

    rows = {}
    with RosSession(log_dir) as session:
        session.launch(
            "sim.launch", real_time_factor=0, evaluation="true", log_dir=log_dir, seed=seed
        )
        rospy.init_node("bench_planning", anonymous=True, disable_signals=True)
        client = ChallengeClient("bench_planning")
        rospy.wait_for_service("/euroc_c2_task_selector/start_simulator", timeout=60)
        for scene in scenes:
            bench = SceneBench(client, scene, n_queries, seed)
            results = bench.plan(only)
            bench.judge(results)
            executed, collisions = bench.execute(results, log_dir) if execute else (0, None)
            client.stop()
            bench.world.close()
            rows[scene] = dict(
                results=results, executed=executed, collisions=collisions, n=len(bench.queries)
            )
    return rows


class SceneBench:
    """One scene started in the simulator: its truth (world state), our MotionCore on a map
    of the true boxes, the baseline's pybullet world, the seeded chain of queries and the
    host's execution limits."""

    JOINTS = ["axis_x", "axis_y", *[f"lwr_joint_{i}" for i in range(1, 8)]]

    def __init__(self, client, scene, n_queries, seed):
        import rospy

        from euroc_c2_msgs.msg import Limits
        from euroc_c2_msgs.srv import GetTimingAlongJointPath
        from euroc_description.description import TaskDescription
        from euroc_description.poses import pose_to_matrix
        from euroc_motion import collision_kernels
        from euroc_motion.core import MotionCore
        from euroc_motion.maps import grid_from_boxes
        from euroc_sim.srv import GetWorldState

        self.client, self.scene = client, scene
        self.desc = desc = TaskDescription.from_yaml(client.start(scene), scene)
        rospy.wait_for_service("/euroc_sim_eval/world_state", timeout=30)
        ws = yaml.safe_load(
            rospy.ServiceProxy("/euroc_sim_eval/world_state", GetWorldState)().world_state_yaml
        )
        boxes = true_boxes(ws)
        self.core = core = MotionCore(desc, seed=seed)
        core.set_map(*grid_from_boxes(boxes, resolution=0.02))
        collision_kernels.warm_up()  # no query pays for a compile
        joints = ws["robot"]["joints"]
        start = np.array([joints[n] for n in self.JOINTS])
        T_true = pose_to_matrix(ws["robot"]["frames"]["axes_base"])
        correction = T_true @ np.linalg.inv(pose_to_matrix(desc.robot.pose))
        self.world = PybulletWorld(desc, boxes, correction)
        self.queries = make_queries(core, start, n_queries, seed)
        self.v, self.a = core.execution_limits(1.0)
        self.timing = rospy.ServiceProxy(
            "/euroc_interface_node/get_timing_along_joint_path", GetTimingAlongJointPath
        )
        self.limits = [
            Limits(max_velocity=float(x), max_acceleration=float(y))
            for x, y in zip(self.v, self.a, strict=True)
        ]

    def plan(self, only=None) -> dict[str, list[dict]]:
        """Every query (those of `only` for this scene, when given) planned by each of ours
        and by the baseline; {planner: [record]}, one line printed per query."""
        results = {p: [] for p in (*PLANNERS, "baseline")}
        for qi, (qs, qg) in enumerate(self.queries):
            if only and qi not in only.get(self.scene, ()):
                continue
            for name in PLANNERS:
                results[name].append(self.ours(name, qs, qg, qi))
            results["baseline"].append(self.baseline(qs, qg, qi))
            print(
                f"{self.scene} query {qi}: "
                + ", ".join(
                    f"{k} {'ok' if r[-1]['ok'] else 'FAIL'} {r[-1]['time'] * 1e3:.0f} ms"
                    for k, r in results.items()
                ),
                flush=True,
            )
        return results

    def ours(self, name, qs, qg, qi) -> dict:
        """The record of euroc_motion's planner `name` on one query, with the split of its
        planning time (OMPL, simplification, dense re-check)."""
        core = self.core
        before = dict(core.planner.timing)
        res = core.plan_to_joints(qs, qg, "all", name, BUDGET)
        split = {k: core.planner.timing[k] - before[k] for k in before}
        return dict(
            ok=res.ok,
            split=split,
            time=res.planning_time,
            checks=res.checks,
            length=res.length,
            path=res.path,
            way=res.waypoints,
            query=qi,
        )

    def baseline(self, qs, qg, qi) -> dict:
        """The record of plain OMPL RRTConnect over pybullet checks on one query."""
        ok, dt, path, checks = baseline_plan(self.world, self.core.kin, qs, qg, BASELINE_BUDGET)
        length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if ok else 0
        return dict(ok=ok, time=dt, checks=checks, length=length, path=path, way=path, query=qi)

    def judge(self, results: dict[str, list[dict]]) -> None:
        """Adds to every successful record the penetration of its executed curve and its
        executed duration against the time-optimal references."""
        for recs in results.values():
            for rec in recs:
                if rec["ok"]:
                    self.judge_path(rec)

    def judge_path(self, rec: dict) -> None:
        """penetration (m, of the host's trajectory law sampled at <= 1 mm of motion),
        duration (get_timing_along_joint_path), law, polyline and toppra (s)."""
        from euroc_c2_msgs.msg import CartesianLimits, Configuration

        v, a = self.v, self.a
        P = rec["path"]
        traj, curve = executed_curve(P, v, a, 0.001, self.core.checker.lever_arms())
        rec["penetration"] = max(self.world.penetration(q) for q in curve)
        resp = self.timing(
            joint_names=self.JOINTS,
            start_pose=Configuration(q=list(P[0])),
            path=[Configuration(q=list(p)) for p in P[1:]],
            joint_limits=self.limits,
            tcp_limits=CartesianLimits(),
        )
        executed = resp.time_at_via_point[-1].to_sec() if resp.time_at_via_point else 0
        rec["duration"] = executed
        rec["law"] = traj.duration
        rec["polyline"] = polyline_time(rec["way"], v, a)
        rec["toppra"] = toppra_time(P, v, a)

    def execute(self, results: dict[str, list[dict]], log_dir) -> tuple[int, list]:
        """The RRTConnect chain run in the simulator until a path fails or stops, then the
        log saved; (paths executed, the log's collisions)."""
        import json

        from euroc_sim.simulation import log_file_name

        executed = 0
        for rec in results["RRTConnect"]:
            if not rec["ok"]:
                break
            P = rec["path"]
            reason = self.client.move(self.JOINTS, P[1:], self.limits)
            if "path finished" not in reason:
                print(f"{self.scene}: execution stopped: {reason}")
                break
            executed += 1
        self.client.save_log()
        log_path = os.path.join(log_dir, log_file_name(self.desc.log_filename, self.scene))
        with open(log_path, encoding="utf-8") as f:
            collisions = json.load(f)["collisions"]
        return executed, collisions


def _count(collisions) -> str:
    return "n/a" if collisions is None else str(len(collisions))


def summarise(rows):
    out = []
    goals = {
        "median_9dof_ms": [],
        "baseline_solved_we_missed": 0,
        "missed": [],
        "penetrations": 0,
        "baseline_penetrations": 0,
        "ratio": [],
        "toppra": {},
    }
    for scene, r in rows.items():
        base = r["results"]["baseline"]
        for name, recs in r["results"].items():
            ok = [x for x in recs if x["ok"]]
            times = np.array([x["time"] for x in recs if x["ok"]]) * 1e3
            checks = sum(x["checks"] for x in recs)
            total = sum(x["time"] for x in recs)
            pen = [x["penetration"] for x in ok]
            dur = [x["duration"] for x in ok]
            ratio_law = [x["duration"] / x["law"] for x in ok if x["law"] > 0]
            ratio_poly = [x["duration"] / x["polyline"] for x in ok if x["polyline"] > 0]
            ratio_topp = [x["duration"] / x["toppra"] for x in ok if x.get("toppra")]
            goals["toppra"].setdefault(name, []).extend(ratio_topp)
            if name != "baseline":
                goals["median_9dof_ms"].extend(times.tolist())
                for x, b in zip(recs, base, strict=True):
                    if b["ok"] and b["time"] <= 10.0 and not (x["ok"] and x["time"] <= 2.0):
                        goals["baseline_solved_we_missed"] += 1
                        goals["missed"].append(
                            f"{scene} q{x['query']} {name} "
                            + (f"{x['time']:.2f} s" if x["ok"] else "no plan")
                        )
                goals["ratio"].extend(ratio_law)
            key = "baseline_penetrations" if name == "baseline" else "penetrations"
            goals[key] += sum(1 for p in pen if p > 0.0)
            out.append(
                [
                    scene,
                    name,
                    f"{len(ok)}/{len(recs)}",
                    float(np.median(times)) if len(times) else float("nan"),
                    float(np.percentile(times, 95)) if len(times) else float("nan"),
                    float(np.median([x["length"] for x in ok])) if ok else float("nan"),
                    checks / total if total > 0 else 0.0,
                    max(pen) * 1e3 if pen else float("nan"),
                    float(np.median(dur)) if dur else float("nan"),
                    float(np.median(ratio_law)) if ratio_law else float("nan"),
                    float(np.median(ratio_poly)) if ratio_poly else float("nan"),
                    float(np.median(ratio_topp)) if ratio_topp else float("nan"),
                    float(np.max(ratio_topp)) if ratio_topp else float("nan"),
                ]
            )
    return out, goals


def time_split(rows) -> list[list]:
    """Per planner of ours, where the planning time of all queries went (wall %): OMPL's
    solve, simplification, the dense re-check, and the rest (the straight segment first,
    validation, setup)."""
    out = []
    for name in PLANNERS:
        recs = [x for r in rows.values() for x in r["results"].get(name, [])]
        total = sum(x["time"] for x in recs)
        if total <= 0:
            continue
        parts = {
            k: sum(x["split"].get(k, 0.0) for x in recs) for k in ("ompl", "simplify", "verify")
        }
        rest = max(0.0, total - sum(parts.values()))
        out.append(
            [name, len(recs), total, *(100 * v / total for v in parts.values()), 100 * rest / total]
        )
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=8, help="queries per scene")
    parser.add_argument("--quick", action="store_true", help="3 queries, two scenes")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-execute", action="store_true")
    parser.add_argument("--no-write", action="store_true", help="do not touch docs/benchmarks.md")
    parser.add_argument(
        "--only",
        action="append",
        metavar="SCENE:i,j",
        help="run only these queries (repeatable); implies --no-execute and --no-write",
    )
    parser.add_argument(
        "--no-grasps", action="store_true", help="skip the grasp-planning timing (and writing)"
    )
    return parser


def selection(args: argparse.Namespace) -> tuple[tuple[str, ...], dict[str, set[int]], int]:
    """The scenes, the queries of ``--only`` (by scene) and the number of queries per
    scene. ``--only`` sets ``args.no_execute`` and ``args.no_write``, ``--no-grasps`` sets
    ``args.no_write``: a partial run does not rewrite docs/benchmarks.md."""
    only = parse_only(args.only)
    scenes = SCENES[:2] if args.quick else SCENES
    if only:
        unknown = set(only) - set(SCENES)
        if unknown:
            raise SystemExit(f"--only: unknown scenes {sorted(unknown)}; known: {SCENES}")
        scenes = tuple(s for s in SCENES if s in only)
        args.no_execute = args.no_write = True
    if args.no_grasps:
        args.no_write = True
    n = 3 if args.quick else args.queries
    return scenes, only, n


HEADERS = [
    "scene",
    "planner",
    "solved",
    "plan ms median",
    "plan ms p95",
    "path length (rad, m)",
    "checks/s",
    "max penetration mm",
    "executed s (median)",
    "executed / law optimum",
    "executed / polyline optimum",
    "executed / TOPP-RA (median)",
    "executed / TOPP-RA (max)",
]


def goal_lines(goals: dict) -> list[str]:
    """The goals of `summarise` as Markdown list items, each with "met" or "NOT met"."""
    med = float(np.median(goals["median_9dof_ms"])) if goals["median_9dof_ms"] else float("nan")
    worst_ratio = max(goals["ratio"]) if goals["ratio"] else float("nan")
    topp = {k: v for k, v in goals["toppra"].items() if v}
    ours_topp = [r for k, v in topp.items() if k != "baseline" for r in v]
    worst_topp = max(ours_topp) if ours_topp else float("nan")
    topp_line = ", ".join(
        f"{k} median {np.median(v):.3f} (range {min(v):.3f}-{max(v):.3f})" for k, v in topp.items()
    )
    verdict = [
        f"- 9-DOF median planning time (ours, all three planners): {med:.0f} ms "
        f"(goal <= 50 ms: {'met' if med <= 50 else 'NOT met'})",
        f"- queries the baseline solved in 10 s that ours missed within 2 s: "
        f"{goals['baseline_solved_we_missed']} (goal 0: "
        f"{'met' if goals['baseline_solved_we_missed'] == 0 else 'NOT met'})"
        + (f": {', '.join(goals['missed'])}" if goals["missed"] else ""),
        f"- executed curves of ours with a penetration (1 mm re-check, true obstacles and "
        f"base): {goals['penetrations']} (goal 0: "
        f"{'met' if goals['penetrations'] == 0 else 'NOT met'}); the baseline's: "
        f"{goals['baseline_penetrations']}",
        f"- executed / TOPP-RA optimum of the same curve under the same limits (worst, ours): "
        f"{worst_topp:.3f} (goal <= 1.2: {'met' if worst_topp <= 1.2 else 'NOT met'}); per "
        f"planner: {topp_line or 'toppra not installed'}. The host's law is itself a "
        f"time-optimal profile along that curve (executed / law optimum, worst "
        f"{worst_ratio:.3f}), so the ratio only measures how closely two discretisations "
        "of the same optimum agree: it says nothing about how fast the path itself is.",
    ]
    return verdict


def report(rows: dict, grasp_rows: list, seed: int, n: int, loads: tuple[float, float]) -> str:
    """The section's text from the runs of `run` and `grasp_timing`; `loads` is the load
    average at the start and at the end."""
    load0, load1 = loads
    lines, goals = summarise(rows)
    text = table(HEADERS, lines)
    exec_lines = [
        f"- {s}: executed {r['executed']}/{r['n']} RRTConnect paths in the simulator; "
        f"collisions in the host's log: {_count(r['collisions'])}"
        for s, r in rows.items()
    ]
    verdict = goal_lines(goals)
    grasp_text = table(
        ["object", "reachability", "grasp planning s", "checker calls", "poses checked", "grasps"],
        grasp_rows,
    )
    body = "\n".join(
        [
            f"Machine: {machine()}; load average {load0:.1f} at the start, {load1:.1f} at the "
            "end (every time here is wall time, and a load above the 2 cores stretches it). "
            f"Seed {seed}, {n} queries per scene (9 DOF, a chain of "
            "TCP goals above the table, gripper down, collision-free IK goals). Ours: "
            f"euroc_motion (sphere model, distance field of a 2 cm VoxelGrid from the true "
            f"obstacles and objects, margin 1.5 cm), budget {BUDGET} s, simplification and dense "
            "re-check included. Baseline: plain OMPL RRTConnect over pybullet checks of the true "
            f"geometry (resolution 0.005, environment only, no self-collision), budget "
            f"{BASELINE_BUDGET} s, OMPL's simplifier. Penetration: the host's trajectory law "
            "through the via points sampled at <= 1 mm of motion, checked in pybullet against "
            "the true boxes, table and robot base (evaluation service); negative = clear "
            "(-1000 mm = no contact within pybullet's margin). 'executed / law optimum': "
            "get_timing_along_joint_path over the time-optimal profile of the same via-point "
            "curve (euroc_sim.trajectory); 'executed / polyline optimum': over the exact "
            "rest-at-every-vertex optimum of the straight segments; 'executed / TOPP-RA': over "
            "toppra 0.6.10's time-optimal parameterisation (constant-acceleration "
            "parametrizer, the host's grid density) of the host's PCHIP curve through the "
            "same via points under the same joint velocity and acceleration limits.",
            "",
            text,
            "",
            "Where our planning time went (wall %, all queries of all scenes):",
            "",
            table(
                ["planner", "queries", "total s", "OMPL %", "simplify %", "re-check %", "rest %"],
                time_split(rows),
            ),
            "",
            *exec_lines,
            "",
            "Goals:",
            *verdict,
            "",
            "Grasp planning on task1_v1 (true object poses, target zone places, "
            "MotionCore.reachability on a 2 cm map of the objects, no ROS): the batch (one "
            "call for all candidates' pre-grasp, grasp and retreat, one for their places) "
            "against the same checker called once per pose. Before the batch (one call per "
            "candidate, one 24-restart IK search per pose) the same three objects took "
            "9.5 / 21.4 / 10.0 s "
            "(measured once on the previous commit, same machine).",
            "",
            grasp_text,
        ]
    )
    return body


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    scenes, only, n = selection(args)
    load0 = os.getloadavg()[0]
    grasp_rows = [] if args.no_grasps else grasp_timing("task1_v1", args.seed)
    with tempfile.TemporaryDirectory(prefix="bench_planning_") as log_dir:
        rows = run(scenes, n, args.seed, log_dir, execute=not args.no_execute, only=only)
    load1 = os.getloadavg()[0]
    body = report(rows, grasp_rows, args.seed, n, (load0, load1))
    print(body)
    if not args.no_write:
        write_section("planning", "Motion planning (euroc_motion)", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
