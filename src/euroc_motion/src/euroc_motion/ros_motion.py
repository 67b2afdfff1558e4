"""The ROS layer of euroc_motion: topics, action servers, services, execution.

Callbacks only store the latest message under a lock; the action callbacks (one thread
each, actionlib's) copy out what they need. One motion executes at a time (a lock).
move_along_joint_path blocks until the motion ends, so it runs in a worker thread while
the action thread watches for a cancel (then it asks the observer to stop now).
"""

from __future__ import annotations

import contextlib
import re
import threading
import time

import actionlib
import numpy as np
import rospy
from std_msgs.msg import String

from euroc_c2_msgs.msg import CartesianLimits, Configuration, Limits, Telemetry
from euroc_c2_msgs.srv import GetTimingAlongJointPath, MoveAlongJointPath
from euroc_common.conversions import voxelgrid_to_numpy
from euroc_common.params import node_params
from euroc_common.retry import send_again_if_refused
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.errors import DescriptionError
from euroc_description.poses import msg_to_matrix
from euroc_msgs.msg import (
    GripState,
    MoveLinearAction,
    MoveLinearFeedback,
    MoveLinearResult,
    MoveToJointsAction,
    MoveToJointsFeedback,
    MoveToJointsResult,
    MoveToPoseAction,
    MoveToPoseFeedback,
    MoveToPoseResult,
    ObserverEvent,
    VoxelGrid,
)
from euroc_msgs.srv import (
    ArmStopConditions,
    ArmStopConditionsRequest,
    CheckReachability,
    CheckReachabilityResponse,
    ComputeIK,
    ComputeIKResponse,
    StopNow,
)

from . import collision_kernels, planning
from .core import FollowingLine, MotionCore
from .errors import MotionError
from .kinematics import GROUPS, PLAN_JOINTS

IFACE = "/euroc_interface_node"
MAX_REACH_POSES = 5000  # poses in one check_reachability request
# s (sim) a goal's map_after may lie past this node's clock: the nodes' clocks differ by
# the /clock messages in flight; a stamp further on is refused
MAP_AFTER_AHEAD = 1.0
R = MoveToPoseResult  # the status constants (equal in all three results)
STATUS = {
    planning.SUCCEEDED: R.SUCCEEDED,
    "NO_IK": R.NO_IK,
    planning.START_IN_COLLISION: R.START_IN_COLLISION,
    planning.GOAL_IN_COLLISION: R.GOAL_IN_COLLISION,
    planning.NO_PLAN: R.NO_PLAN,
    planning.INVALID_REQUEST: R.INVALID_REQUEST,
}
_STOP_RE = re.compile(r"stop_condition\s*(\d+)")


# Joints outside the planning space: moving them moves no arm link through space.
TOOL_JOINTS = (robot.GRIPPER_JOINT, *robot.CAMERA_JOINTS)


def _tools_only(names) -> bool:
    return bool(names) and set(names) <= set(TOOL_JOINTS)


class Failure(Exception):
    """An expected failure on the way to a motion: carries the result status."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


def pose_matrix(pose, what: str) -> np.ndarray:
    """A requested geometry_msgs/Pose as a 4x4; Failure (INVALID_REQUEST) naming ``what``
    when it is not one: a non-finite or zero quaternion, a non-finite position."""
    try:
        T = msg_to_matrix(pose)
    except ValueError as exc:  # the quaternion: not finite, or of zero norm
        raise Failure(R.INVALID_REQUEST, f"{what}: {exc}") from None
    if not np.all(np.isfinite(T)):
        raise Failure(R.INVALID_REQUEST, f"{what} is not finite")
    return T


def status_on_wall_clock(server: actionlib.SimpleActionServer) -> None:
    """Publishes a started server's status on the wall clock, at actionlib's rate.

    actionlib publishes it from a rospy.Timer, on ROS time, whose thread ends when
    simulated time jumps back (a scene started again: the new interface node's /clock
    begins at 0). The server then sends no status, and a client made afterwards never
    finds it (``wait_for_server`` needs one). Its timer is stopped and this thread, which
    no clock can end, publishes instead.
    """
    a = server.action_server
    if a.status_timer is not None:
        a.status_timer.shutdown()
    period = 1.0 / a.status_frequency if a.status_frequency > 0 else 0.2

    def loop():
        while not rospy.is_shutdown():
            time.sleep(period)
            try:
                a.publish_status_async(None)
            except Exception as exc:  # noqa: BLE001 (a shutdown on the way: stop quietly)
                if not rospy.is_shutdown():
                    rospy.logwarn_throttle(10.0, f"[euroc_motion] action status: {exc!r}")

    threading.Thread(target=loop, name="action_status", daemon=True).start()


class MotionNode:
    def __init__(self):
        self.log = "euroc_motion"
        p = node_params("euroc_motion", "motion")  # config/motion.yaml
        self.params = dict(
            margin=p["clearance_margin"],
            self_margin=p["self_margin"],
            via_delta=p["via_delta"],
            plan_delta=p["plan_delta"],
            seed=p["seed"],
        )
        self.default_planner = p["planner"]
        self.default_budget = p["planning_time"]
        self.max_wall = p["max_wall_planning_time"]
        self.require_observer = p["require_observer"]
        self.require_map = p["require_map"]
        # wall s a request waits for the first map (the vision node publishes it after its
        # first capture; a move asked for right after that capture may come first)
        self.map_wait = p["map_wait"]
        self.map_after_wait = p["map_after_wait"]
        self._map_arrived = threading.Event()
        self._map_newer = threading.Condition()  # notified on every map that arrives
        # wall s a request waits for the first telemetry and the description: a state
        # machine that has just started the scene may ask before either has come
        self.input_wait = p["input_wait"]
        self._inputs_arrived = threading.Event()
        self.execution_timeout = p["execution_timeout"]
        self.reach_time_per_pose = p["reach_time_per_pose"]
        self._lock = threading.Lock()
        self._motion_lock = threading.Lock()
        self._core_lock = threading.RLock()  # the core is used by one thread at a time
        self._description_yaml: str | None = None
        self._core: MotionCore | None = None
        self._parsed_cache: tuple[str, TaskDescription] | None = None
        self._core_yaml: str | None = None
        self._map = None  # (grid, origin, resolution, stamp)
        self._map_applied = None
        self._grip: GripState | None = None
        self._grip_applied = None
        self._q12: np.ndarray | None = None
        self._events: list[ObserverEvent] = []
        self._warned_observer = False
        # the conditions armed for the execution under way: (sim time armed, their lines)
        self._armed: tuple[float, list[str]] = (0.0, [])

        # the compiled collision kernels, before the first request waits for them
        rospy.loginfo(
            "[%s] collision kernels ready in %.1f s (compiled once, then numba's cache)",
            self.log,
            collision_kernels.warm_up(),
        )
        rospy.Subscriber("/euroc/description", String, self._on_description, queue_size=1)
        rospy.Subscriber(f"{IFACE}/telemetry", Telemetry, self._on_telemetry, queue_size=1)
        rospy.Subscriber("/euroc_vision/voxels", VoxelGrid, self._on_voxels, queue_size=1)
        rospy.Subscriber("/euroc_observer/grip", GripState, self._on_grip, queue_size=1)
        rospy.Subscriber("/euroc_observer/events", ObserverEvent, self._on_event, queue_size=20)
        self.servers = {}
        for name, action, feedback, result in (
            ("move_to_pose", MoveToPoseAction, MoveToPoseFeedback, MoveToPoseResult),
            ("move_to_joints", MoveToJointsAction, MoveToJointsFeedback, MoveToJointsResult),
            ("move_linear", MoveLinearAction, MoveLinearFeedback, MoveLinearResult),
        ):
            server = actionlib.SimpleActionServer(
                f"~{name}",
                action,
                execute_cb=lambda goal, n=name, f=feedback, r=result: self._execute(n, goal, f, r),
                auto_start=False,
            )
            self.servers[name] = server
        rospy.Service("~compute_ik", ComputeIK, self._compute_ik)
        rospy.Service("~check_reachability", CheckReachability, self._check_reachability)
        for s in self.servers.values():
            s.start()
            status_on_wall_clock(s)
        rospy.loginfo("[%s] ready (planner %s)", self.log, self.default_planner)

    # --- callbacks (store only) ----------------------------------------------------------
    def _on_description(self, msg):
        with self._lock:
            self._description_yaml = msg.data
            self._note_inputs()

    def _on_telemetry(self, msg):
        try:
            names = list(msg.joint_names)
            pos = np.array([msg.measured.position[names.index(j)] for j in robot.JOINT_NAMES])
        except (ValueError, IndexError):
            rospy.logwarn_throttle(10.0, f"[{self.log}] telemetry without the 12 joints")
            return
        with self._lock:
            self._q12 = pos
            self._note_inputs()

    def _note_inputs(self):
        """(under the lock) Marks the inputs arrived once both have."""
        if self._q12 is not None and self._description_yaml is not None:
            self._inputs_arrived.set()

    def _on_voxels(self, msg):
        try:
            grid, origin, resolution = voxelgrid_to_numpy(msg)
        except Exception as exc:  # noqa: BLE001 (a bad message must not kill the node)
            rospy.logwarn(f"[{self.log}] voxel grid refused: {exc}")
            return
        with self._lock:
            self._map = (grid, origin, resolution, msg.header.stamp)
        self._map_arrived.set()
        with self._map_newer:
            self._map_newer.notify_all()

    def _await_map_after(self, after) -> None:
        """Waits (bounded: map_after_wait) for a map stamped at ``after`` or later: the map
        the caller's last vision call published may still be on its way (a few MB), and a
        plan on the map before it would not know what that view saw. Zero: no wait; a
        stamp more than MAP_AFTER_AHEAD past the node's clock is refused (no map can have
        it yet)."""
        if after.is_zero():
            return
        now = rospy.get_time()
        if after.to_sec() > now + MAP_AFTER_AHEAD:
            raise Failure(
                R.INVALID_REQUEST,
                f"map_after {after.to_sec():.3f} is later than the clock ({now:.3f})",
            )

        def newer():
            with self._lock:
                m = self._map
            return m is not None and m[3] >= after

        with self._map_newer:
            if self._map_newer.wait_for(newer, timeout=max(0.0, self.map_after_wait)):
                return
        with self._lock:
            have = self._map[3].to_sec() if self._map is not None else float("nan")
        rospy.logwarn(
            "[%s] no map stamped %.3f or later within %g s: planned on the latest (%.3f)",
            self.log,
            after.to_sec(),
            self.map_after_wait,
            have,
        )

    def _on_grip(self, msg):
        with self._lock:
            self._grip = msg

    def _on_event(self, msg):
        with self._lock:
            self._events = (self._events + [msg])[-50:]

    # --- state -------------------------------------------------------------------------
    def _parsed(self, yaml_text: str) -> TaskDescription:
        """The description parsed from yaml_text, parsed once per text (raises
        DescriptionError)."""
        cached = self._parsed_cache
        if cached is not None and cached[0] == yaml_text:
            return cached[1]
        desc = TaskDescription.from_yaml(yaml_text, "/euroc/description")
        self._parsed_cache = (yaml_text, desc)
        return desc

    def _await_inputs(self) -> None:
        """Waits (bounded: input_wait, map_wait) for the first telemetry and description
        and, with require_map, the first map. Called before the core lock is taken: a
        request that waits must not hold up the others (before a scene, concurrent
        requests each waited in turn for the whole input_wait)."""
        self._inputs_arrived.wait(max(0.0, self.input_wait))
        if self.require_map and not self._map_arrived.is_set():
            self._map_arrived.wait(max(0.0, self.map_wait))

    def _current(self) -> tuple[MotionCore, np.ndarray]:
        """The core (rebuilt when the description changed, updated with the latest map and
        grip) and the current q9; raises Failure when something is missing (the caller
        has waited for it: _await_inputs)."""
        with self._lock:
            yaml_text, grid, grip, q12 = self._description_yaml, self._map, self._grip, self._q12
        if yaml_text is None:
            raise Failure(
                R.INVALID_REQUEST,
                f"no task description on /euroc/description yet (waited {self.input_wait:g} s)",
            )
        if q12 is None:
            raise Failure(R.INVALID_REQUEST, f"no telemetry yet (waited {self.input_wait:g} s)")
        if self._core is None or yaml_text != self._core_yaml:
            try:
                desc = self._parsed(yaml_text)
            except DescriptionError as exc:
                raise Failure(R.INVALID_REQUEST, f"bad description: {exc}") from None
            self._core = MotionCore(desc, **self.params)
            self._core_yaml = yaml_text
            self._map_applied = None
            self._grip_applied = None
        core = self._core
        if grid is None and self.require_map:
            raise Failure(
                R.INVALID_REQUEST,
                f"no map on /euroc_vision/voxels yet (waited {self.map_wait:g} s)",
            )
        if grid is not None and grid is not self._map_applied:
            t0 = time.perf_counter()
            core.set_map(grid[0], grid[1], grid[2])
            self._map_applied = grid
            rospy.loginfo(
                "[%s] map %s at %.3f m: distance field in %.2f s",
                self.log,
                grid[0].shape,
                grid[2],
                time.perf_counter() - t0,
            )
        if grip is not self._grip_applied:
            self._apply_grip(core, grip)
            self._grip_applied = grip
        core.set_gripper_opening(float(q12[robot.JOINT_INDEX[robot.GRIPPER_JOINT]]))
        return core, q12[:9].copy()

    def _apply_grip(self, core, grip):
        if grip is None or grip.state != GripState.GRIPPED:
            core.checker.set_held_object(None)
            return
        obj = core.description.objects.get(grip.object_name)
        if obj is None:
            rospy.logwarn(f"[{self.log}] gripped object {grip.object_name!r} not described")
            core.checker.set_held_object(None)
            return
        refused = core.checker.set_held_object(obj.shapes, msg_to_matrix(grip.object_in_tcp))
        if refused:
            rospy.logwarn(
                "[%s] holding %s: every motion refused, %s", self.log, grip.object_name, refused
            )
        else:
            rospy.loginfo("[%s] holding %s", self.log, grip.object_name)

    def _target_matrix(self, core, q9, pose_stamped) -> np.ndarray:
        T = pose_matrix(pose_stamped.pose, "target pose")
        frame = pose_stamped.header.frame_id.lstrip("/")
        if frame in ("", "world"):
            return T
        if frame == "lwr_base":
            return core.kin.lwr_base(q9) @ T
        raise Failure(R.INVALID_REQUEST, f"unknown frame {frame!r} (world or lwr_base)")

    # --- actions -----------------------------------------------------------------------
    def _execute(self, name, goal, feedback_cls, result_cls):
        server = self.servers[name]
        result = result_cls()
        result.condition_index = -1
        t0 = time.perf_counter()

        def feedback(phase, progress):
            server.publish_feedback(feedback_cls(phase=phase, progress=float(progress)))

        if not self._motion_lock.acquire(timeout=1.0):
            result.status, result.message = R.INVALID_REQUEST, "another motion is running"
            server.set_aborted(result, result.message)
            return
        try:
            if name == "move_to_joints" and _tools_only(goal.joint_names):
                self._run_tools(goal, server, feedback, result)
            else:
                self._plan_and_run(name, goal, server, feedback, result, t0)
            result.status = R.SUCCEEDED
        except Failure as f:
            result.status, result.message = f.status, f.message
        except MotionError as exc:
            result.status, result.message = R.INVALID_REQUEST, str(exc)
        except Exception as exc:  # noqa: BLE001 (a result, never a dead server)
            rospy.logerr(f"[{self.log}] {name}: {exc!r}")
            result.status, result.message = R.INVALID_REQUEST, f"internal error: {exc!r}"
        finally:
            self._motion_lock.release()
        with self._lock:
            q12 = self._q12
        if q12 is not None:
            result.final_configuration = [float(v) for v in q12[:9]]
        if result.planning_time == 0.0:
            result.planning_time = time.perf_counter() - t0
        if result.status == R.SUCCEEDED:
            server.set_succeeded(result, result.message)
        elif result.status == R.CANCELLED:
            server.set_preempted(result, result.message)
        else:
            rospy.logwarn("[%s] %s failed: %s", self.log, name, result.message)
            server.set_aborted(result, result.message)

    def _plan_and_run(self, name, goal, server, feedback, result, t0) -> None:
        feedback("planning", 0.0)
        self._await_inputs()
        self._await_map_after(goal.map_after)
        with self._core_lock:
            core, q9 = self._current()
            self._set_touch(core, goal)
            try:
                paths = self._plan(name, core, q9, goal, server)
            finally:
                core.checker.set_allowed_touch(None)
        result.planning_time = time.perf_counter() - t0
        for k, path in enumerate(paths):
            if server.is_preempt_requested():
                raise Failure(R.CANCELLED, "cancelled before execution")
            self._run(core, path, goal, server, feedback, result, k, len(paths))

    def _set_touch(self, core, goal):
        core.checker.set_allowed_touch(
            *(_touch_box(goal.allowed_touch_min, goal.allowed_touch_max, "allowed_touch"))
        )

    def _following_line(self, core, q9, goal) -> FollowingLine | None:
        """A MoveToPose goal's then_line_to (none, or one pose) and its touch box."""
        poses = list(goal.then_line_to)
        if not poses:
            return None
        if len(poses) > 1:
            raise Failure(R.INVALID_REQUEST, f"then_line_to: at most one pose ({len(poses)})")
        box = _touch_box(goal.then_touch_min, goal.then_touch_max, "then_touch")
        return FollowingLine(
            self._target_matrix(core, q9, poses[0]), None if box[0] is None else box
        )

    def _budget(self, goal, server):
        budget = goal.planning_time if goal.planning_time > 0 else self.default_budget
        sim_start = rospy.get_time()

        def should_stop():
            return server.is_preempt_requested() or rospy.get_time() - sim_start > budget

        return min(budget, self.max_wall), should_stop

    def _plan(self, name, core, q9, goal, server) -> list[np.ndarray]:
        planner = goal.planner or self.default_planner
        wall, should_stop = self._budget(goal, server)
        if name == "move_linear":
            group = goal.group or "arm"
            T = self._target_matrix(core, q9, goal.target)
            line = core.straight_line(q9, T, group)
            if line.status != planning.SUCCEEDED:
                raise Failure(STATUS.get(line.status, R.NO_PLAN), line.message)
            return [line.path]
        if name == "move_to_joints":
            target, group = self._joint_goal(core, q9, goal)
            res = core.plan_to_joints(q9, target, group, planner, wall, should_stop)
            return [self._checked(res, server)]
        group = goal.group or "all"
        T = self._target_matrix(core, q9, goal.target)
        line = self._following_line(core, q9, goal)
        if goal.via_transport and group == "all" and not core.kin.axes_locked:
            legs = core.plan_via_transport(q9, T, planner, wall, should_stop, line_to=line)
        else:
            legs = [core.plan_to_pose(q9, T, group, planner, wall, should_stop, line_to=line)]
        paths = [self._checked(res, server) for res in legs]
        for note in filter(None, (res.note for res in legs)):
            rospy.logwarn("[%s] move_to_pose: %s", self.log, note)
        return paths

    def _checked(self, res, server) -> np.ndarray:
        if server.is_preempt_requested():
            raise Failure(R.CANCELLED, "cancelled while planning")
        if not res.ok:
            raise Failure(STATUS.get(res.status, R.NO_PLAN), res.message)
        rospy.loginfo(
            "[%s] planned %d via points (%d waypoints, length %.2f) in %.0f ms",
            self.log,
            len(res.path),
            len(res.waypoints),
            res.length,
            res.planning_time * 1e3,
        )
        return res.path

    def _joint_goal(self, core, q9, goal):
        names = list(goal.joint_names)
        if names == ["transport"] and not goal.positions:
            return core.transport_configuration(q9), "arm"
        if len(names) != len(goal.positions) or not names:
            raise Failure(R.INVALID_REQUEST, "joint_names and positions must match, non-empty")
        target = q9.copy()
        moved = set()
        for n, v in zip(names, goal.positions, strict=True):
            if n not in PLAN_JOINTS:
                raise Failure(R.INVALID_REQUEST, f"unknown joint {n!r}")
            if not np.isfinite(v):
                raise Failure(R.INVALID_REQUEST, f"{n}: value not finite")
            target[PLAN_JOINTS.index(n)] = float(v)
            moved.add(PLAN_JOINTS.index(n))
        for g in ("axes", "arm", "all"):
            if moved <= set(GROUPS[g]):
                return target, g
        return target, "all"

    # --- execution ---------------------------------------------------------------------
    def _arm_stop_conditions(self, goal):
        name = "/euroc_observer/arm_stop_conditions"
        try:
            rospy.wait_for_service(name, timeout=0.2)
        except rospy.ROSException:
            if self.require_observer:
                raise Failure(R.NO_OBSERVER, f"{name} not available") from None
            if not self._warned_observer:
                rospy.logwarn("[%s] %s absent: executing without stop conditions", self.log, name)
                self._warned_observer = True
            return
        phase = goal.phase or ArmStopConditionsRequest.FREE_MOTION
        try:
            resp = rospy.ServiceProxy(name, ArmStopConditions)(
                phase=phase, relaxation_level=goal.relaxation_level
            )
        except rospy.ServiceException as exc:
            raise Failure(R.NO_OBSERVER, f"arm_stop_conditions failed: {exc}") from None
        if resp.error_message:
            raise Failure(R.NO_OBSERVER, f"arm_stop_conditions: {resp.error_message}")
        if resp.abort_recommended:
            raise Failure(R.NO_OBSERVER, "observer recommends to abort (relaxation exhausted)")
        with self._lock:
            self._armed = (rospy.get_time(), list(resp.armed))

    def _stop_now(self, reason: str):
        name = "/euroc_observer/stop_now"
        try:
            rospy.wait_for_service(name, timeout=0.2)
            rospy.ServiceProxy(name, StopNow)(reason=reason)
        except (rospy.ROSException, rospy.ServiceException):
            rospy.logwarn("[%s] %s absent: the motion runs to its end", self.log, name)

    def _run(self, core, path, goal, server, feedback, result, leg, n_legs):
        with self._lock:
            q12 = self._q12
        names = list(PLAN_JOINTS)
        idx = list(range(9))
        if core.kin.axes_locked:
            names, idx = names[2:], idx[2:]
        moving = [i for i in idx if np.ptp(path[:, i]) > 1e-9] or idx[-1:]
        joints = [PLAN_JOINTS[i] for i in moving]
        scale = goal.speed_scale if goal.speed_scale > 0 else 1.0
        v, a = core.execution_limits(scale)
        limits = [Limits(max_velocity=float(v[i]), max_acceleration=float(a[i])) for i in moving]
        # IK and interpolation may end a hair beyond a limit the path runs along, which
        # the simulator refuses: the via points are clipped to the limits
        lo, hi = core.kin.lower, core.kin.upper
        via = [Configuration(q=[float(x) for x in np.clip(p, lo, hi)[moving]]) for p in path[1:]]
        if not via:
            return
        # the path must start where the robot is
        if q12 is not None and np.max(np.abs(q12[moving] - path[0, moving])) > 0.02:
            raise Failure(R.INVALID_REQUEST, "the robot moved away from the planned start")
        result.path = list(result.path) + [float(x) for x in path.reshape(-1)]
        self._execute_path(
            joints, path[0, moving], via, limits, goal, server, feedback, result, leg, n_legs
        )

    def _run_tools(self, goal, server, feedback, result) -> None:
        """Gripper and pan-tilt joints alone: nothing to plan (they move no link of the
        arm through space), executed directly within the scene's limits."""
        self._inputs_arrived.wait(max(0.0, self.input_wait))
        with self._lock:
            q12, yaml_text = self._q12, self._description_yaml
        if q12 is None or yaml_text is None:
            raise Failure(
                R.INVALID_REQUEST,
                f"no telemetry or description yet (waited {self.input_wait:g} s)",
            )
        desc = self._parsed(yaml_text)
        names = list(goal.joint_names)
        if len(names) != len(goal.positions) or len(set(names)) != len(names):
            raise Failure(R.INVALID_REQUEST, "joint_names and positions must match, no repeats")
        scale = goal.speed_scale if goal.speed_scale > 0 else 1.0
        target, limits = [], []
        for n, v in zip(names, goal.positions, strict=True):
            lim = desc.joint_limits[n]
            if not np.isfinite(v) or not lim.lower <= v <= lim.upper:
                raise Failure(
                    R.INVALID_REQUEST, f"{n} = {v} outside [{lim.lower:g}, {lim.upper:g}]"
                )
            target.append(float(v))
            limits.append(
                Limits(
                    max_velocity=lim.velocity * scale, max_acceleration=lim.acceleration * scale**2
                )
            )
        start = np.array([q12[robot.JOINT_INDEX[n]] for n in names])
        via = [Configuration(q=target)]
        self._execute_path(names, start, via, limits, goal, server, feedback, result, 0, 1)

    def _execute_path(
        self, joints, start, via, limits, goal, server, feedback, result, leg, n_legs
    ) -> None:
        """move_along_joint_path in a worker thread, cancellable; the answer as a status."""
        self._arm_stop_conditions(goal)
        expected = self._expected_duration(joints, start, via, limits)
        answer = {}

        proxy = rospy.ServiceProxy(f"{IFACE}/move_along_joint_path", MoveAlongJointPath)

        def send():
            return proxy(
                joint_names=joints, path=via, joint_limits=limits, tcp_limits=CartesianLimits()
            )

        def worker():
            try:
                # a refused path was not run: sent again (euroc_common.retry), unless the
                # goal was cancelled meanwhile
                resp = send_again_if_refused(
                    lambda: send() if not cancelled[0] else None,
                    "move_along_joint_path",
                    log=rospy.logwarn,
                    errors=(rospy.ServiceException,),
                )
                if resp is None:
                    raise rospy.ServiceException("cancelled before it was accepted")
                answer["resp"] = resp
            except (rospy.ServiceException, rospy.ROSException) as exc:
                answer["error"] = str(exc)

        sim0 = rospy.get_time()
        cancelled = [False]
        thread = threading.Thread(target=worker, daemon=True)
        thread.start()
        while thread.is_alive():
            thread.join(0.05)
            elapsed = rospy.get_time() - sim0
            if expected > 0:
                feedback("executing", (leg + min(1.0, elapsed / expected)) / n_legs)
            if server.is_preempt_requested() and not cancelled[0]:
                cancelled[0] = True
                self._stop_now("cancelled by euroc_motion")
            if elapsed > self.execution_timeout and not cancelled[0]:
                cancelled[0] = True
                self._stop_now("execution timeout")
        cancelled = cancelled[0]
        result.execution_time += rospy.get_time() - sim0
        if cancelled and "resp" not in answer:
            raise Failure(R.CANCELLED, "cancelled before the simulator accepted the path")
        if "error" in answer:
            raise Failure(R.REJECTED_BY_SIMULATOR, answer["error"])
        resp = answer["resp"]
        result.stop_reason = resp.stop_reason
        if resp.error_message:
            raise Failure(R.REJECTED_BY_SIMULATOR, resp.error_message)
        if "path finished" in resp.stop_reason and not cancelled:
            return
        m = _STOP_RE.search(resp.stop_reason)
        if cancelled:
            raise Failure(R.CANCELLED, f"cancelled ({resp.stop_reason})")
        if m:
            i = int(m.group(1))
            result.condition_index = i
            result.condition_meaning = self._meaning(i)
            raise Failure(
                R.STOPPED_BY_CONDITION,
                f"stop_condition {i}: {result.condition_meaning or 'meaning unknown'}",
            )
        if "path finished" in resp.stop_reason:
            return
        raise Failure(R.REJECTED_BY_SIMULATOR, resp.stop_reason)

    def _meaning(self, index: int) -> str:
        """The observer's event for condition `index` of this execution (its meaning and
        value), waited for briefly; else the line the observer armed it with (the event
        may come late on a loaded machine, and an older one means another motion)."""
        with self._lock:
            since, armed = self._armed
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline:
            with self._lock:
                events = list(self._events)
            for e in reversed(events):
                if e.condition_index == index and e.header.stamp.to_sec() >= since:
                    return e.meaning
            time.sleep(0.05)
        return armed[index] if 0 <= index < len(armed) else ""

    def _expected_duration(self, joints, start, via, limits) -> float:
        # the measured start may lie a hair beyond a limit the robot was driven to, which
        # get_timing_along_joint_path refuses: clipped to the description's limits
        with self._lock:
            yaml_text = self._description_yaml
        if yaml_text is not None:
            lims = self._parsed(yaml_text).joint_limits
            start = [
                float(np.clip(v, lims[n].lower, lims[n].upper)) if n in lims else float(v)
                for n, v in zip(joints, start, strict=True)
            ]
        try:
            rospy.wait_for_service(f"{IFACE}/get_timing_along_joint_path", timeout=1.0)
            resp = rospy.ServiceProxy(
                f"{IFACE}/get_timing_along_joint_path", GetTimingAlongJointPath
            )(
                joint_names=joints,
                start_pose=Configuration(q=[float(x) for x in start]),
                path=via,
                joint_limits=limits,
                tcp_limits=CartesianLimits(),
            )
        except (rospy.ROSException, rospy.ServiceException):
            return 0.0
        if resp.error_message or not resp.time_at_via_point:
            return 0.0
        return resp.time_at_via_point[-1].to_sec()

    # --- services ----------------------------------------------------------------------
    @contextlib.contextmanager
    def _answering(self, resp, service):
        """What the service's work raises goes into ``resp.error_message``: a Failure or
        MotionError its message, anything else "internal error" (logged): an answer, never
        a dead node."""
        try:
            yield
        except Failure as f:
            resp.error_message = f.message
        except MotionError as exc:
            resp.error_message = str(exc)
        except Exception as exc:  # noqa: BLE001 (answer, never die)
            rospy.logerr(f"[{self.log}] {service}: {exc!r}")
            resp.error_message = f"internal error: {exc!r}"

    def _seed(self, q9, seed):
        if len(seed) == 0:
            return q9
        if len(seed) != 9 or not np.all(np.isfinite(seed)):
            raise Failure(R.INVALID_REQUEST, "seed needs 9 finite values (or none)")
        return np.array(seed, dtype=float)

    def _compute_ik(self, req):
        resp = ComputeIKResponse(joint_names=list(PLAN_JOINTS))
        with self._answering(resp, "compute_ik"):
            self._await_inputs()
            with self._core_lock:
                core, q9 = self._current()
                seed = self._seed(q9, req.seed)
                T = self._target_matrix(core, seed, req.target)
                n = max(1, int(req.n_solutions))
                group = req.group or "all"
                if req.check_collision:
                    sols, why = core.goal_configurations(T, seed, group, n=n)
                else:
                    sols = core.kin.ik(T, seed, group, n_solutions=n, seed=core.seed, restarts=48)
                    why = "" if sols else "no IK solution within the joint limits"
            resp.solutions = [float(x) for s in sols for x in s]
            resp.n_solutions = len(sols)
            resp.reason = why
        return resp

    def _check_reachability(self, req):
        resp = CheckReachabilityResponse(joint_names=list(PLAN_JOINTS))
        with self._answering(resp, "check_reachability"):
            self._await_inputs()
            with self._core_lock:
                self._reachability(req, resp)
        return resp

    def _reachability(self, req, resp):
        core, q9 = self._current()
        seed = self._seed(q9, req.seed)
        frame = req.header.frame_id.lstrip("/")
        if frame not in ("", "world", "lwr_base"):
            raise Failure(R.INVALID_REQUEST, f"unknown frame {frame!r} (world or lwr_base)")
        base = core.kin.lwr_base(seed) if frame == "lwr_base" else np.eye(4)
        if len(req.poses) > MAX_REACH_POSES:
            raise Failure(
                R.INVALID_REQUEST, f"{len(req.poses)} poses; at most {MAX_REACH_POSES} per call"
            )
        Ts = []
        for i, p in enumerate(req.poses):
            Ts.append(base @ pose_matrix(p, f"poses[{i}]"))
        linear = list(req.linear) or None
        if linear is not None and len(linear) != len(Ts):
            raise Failure(
                R.INVALID_REQUEST, f"linear has {len(linear)} entries for {len(Ts)} poses"
            )
        self._set_touch(core, req)
        try:
            answers = core.reachability(
                Ts,
                seed,
                req.group or "all",
                time_per_pose=self.reach_time_per_pose,
                linear=linear,
            )
        finally:
            core.checker.set_allowed_touch(None)
        for a in answers:
            q = a.q9 if a.q9 is not None else np.zeros(9)
            resp.reachable.append(a.reachable)
            resp.solutions.extend([float(x) for x in q])
            resp.reasons.append(a.reason)


def _touch_box(lo_msg, hi_msg, name: str):
    """(lo, hi) of a box from two Points; (None, None) for all zeros (no box)."""
    lo = np.array([lo_msg.x, lo_msg.y, lo_msg.z], dtype=float)
    hi = np.array([hi_msg.x, hi_msg.y, hi_msg.z], dtype=float)
    if not (np.any(lo != 0) or np.any(hi != 0)):
        return None, None
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise Failure(R.INVALID_REQUEST, f"{name}: a bound is not finite")
    if np.any(hi < lo):
        raise Failure(R.INVALID_REQUEST, f"{name}_max below {name}_min")
    return lo, hi


def main():
    rospy.init_node("euroc_motion")
    MotionNode()
    rospy.spin()


__all__ = ["MotionNode", "main"]
