"""The modules behind one facade for the executor: vision, motion, grasping, observer and
the challenge interface, over ROS.

Every method blocks until its module answers (the state machine calls them from its
worker thread, never from its main loop) and returns the executor's plain results
(`executor.Result`, `Located`, `Grasp`); ROS failures become results with a status, not
exceptions. Motions go through the motion node's actions, so that `cancel()` can stop
the robot at any moment from the main loop.
"""

from __future__ import annotations

import copy
import threading
import time

import actionlib
import numpy as np
import rospy
import tf2_ros
from actionlib.action_client import CommState
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3
from std_msgs.msg import Header

from euroc_c2_msgs.srv import SaveLog, SetSensorUpdateDivisor, StopSimulator
from euroc_common import retry
from euroc_common.clock import sleep_sim
from euroc_common.node_probe import NodeProbeError, node_identity
from euroc_description import robot
from euroc_description.poses import (
    matrix_to_position_quaternion,
    msg_to_matrix,
    position_quaternion_to_matrix,
)
from euroc_msgs.msg import (
    GripState,
    MoveLinearAction,
    MoveLinearGoal,
    MoveToJointsAction,
    MoveToJointsGoal,
    MoveToPoseAction,
    MoveToPoseGoal,
    MoveToPoseResult,
    ObjectPose,
)
from euroc_msgs.srv import (
    CheckGrip,
    CheckReachability,
    ClearMapBox,
    ComputeGrasps,
    FillMapBoxes,
    LocateObject,
    ReleaseObject,
    VisionCapture,
)
from euroc_state_machine import calls
from euroc_state_machine.executor import Grasp, Located, MotionStatus, Result
from euroc_state_machine.plausible import extent_corners, same_colour_spheres
from euroc_state_machine.timing import CallTimes
from euroc_state_machine.views import HOME_ARM

IFACE = "/euroc_interface_node"
SELECTOR = "/euroc_c2_task_selector"
VISION = "/euroc_vision"
MOTION = "/euroc_motion"
GRASPING = "/euroc_grasping"
OBSERVER = "/euroc_observer"
# the result's status code -> its name (the codes are equal in the three motion results;
# TIMEOUT is the client's own)
MOTION_STATUS = {
    getattr(MoveToPoseResult, m.name): m for m in MotionStatus if hasattr(MoveToPoseResult, m.name)
}
ARM = robot.ARM_JOINTS
TOUCH_MARGIN = 0.03  # m around the object to be gripped that the fingers may touch
CLEAR_MARGIN = 0.03  # m around an object cleared from the map before grasping it
MAX_GRASPS = 4  # ranked grasps asked for: enough to move on when one has no plan
CAPTURE_RETRIES = 3  # captures again after one whose camera sent no or too noisy frames
CAPTURE_PAUSE = 1.0  # simulated s before each of them
# how euroc_vision's capture says that its camera sent no frames, or too noisy ones
BAD_FRAMES = ("no frames from", "frames too noisy")
# the framework modules the state machine watches (launch files respawn their nodes)
MODULE_NODES = {"vision": VISION, "motion": MOTION, "grasping": GRASPING, "observer": OBSERVER}
PROBE_TIMEOUT = 2.0  # wall s for the master's and a node's XML-RPC answer
ACTION_SLICE = 0.5  # wall s between two looks at a running motion's module
ACK_TIMEOUT = 5.0  # wall s for the motion node to acknowledge a goal
NOT_TAKEN = "no motion node took the goal"
STILL_TOLERANCE = 0.001  # m the TCP may move in STILL_PERIOD and count as at rest
STILL_PERIOD = 0.2  # simulated s
STILL_WAIT = 15.0  # wall s at most for the robot to come to rest


# what each framework module offers once it is ready: (module, name, an action?)
MODULE_ENDPOINTS = (
    ("motion", f"{MOTION}/move_to_pose", True),
    ("motion", f"{MOTION}/move_to_joints", True),
    ("motion", f"{MOTION}/move_linear", True),
    ("vision", f"{VISION}/capture", False),
    ("vision", f"{VISION}/locate", False),
    ("grasping", f"{GRASPING}/compute_grasps", False),
    ("observer", f"{OBSERVER}/check_grip", False),
)
READY_POLL = 0.2  # wall s between two looks at the master while modules come up


def _offered(name: str, is_action: bool) -> bool:
    """Is the service, or the action (its status topic), offered now? (the master's word;
    False when the master does not answer)."""
    try:
        if is_action:
            return any(t == f"{name}/status" for t, _ in rospy.get_published_topics())
        rospy.wait_for_service(name, timeout=PROBE_TIMEOUT)
        return True
    except (rospy.ROSException, OSError):
        return False


def probe_node(node: str, caller: str = "/euroc_state_machine", timeout=PROBE_TIMEOUT):
    """The node's identity (its XML-RPC URI, its pid), or None when the master or the node
    does not answer (euroc_common.node_probe)."""
    try:
        return node_identity(node, caller, timeout=timeout)
    except NodeProbeError:
        return None


def pose_msg(T: np.ndarray) -> Pose:
    p, q = matrix_to_position_quaternion(T)
    return Pose(position=Point(*p.tolist()), orientation=Quaternion(*q.tolist()))


def stamped(T: np.ndarray) -> PoseStamped:
    return PoseStamped(header=Header(frame_id="world", stamp=rospy.Time.now()), pose=pose_msg(T))


class TrackingClient(actionlib.SimpleActionClient):
    """A SimpleActionClient that knows its new goal's handle before that goal's first
    transition arrives. The stock one stores the handle only after the goal is published,
    so a status that comes back in between is dropped as "a goal handle that we're not
    tracking" (actionlib issue #206: an ERROR line at about every tenth motion in the
    runs' logs). A dropped DONE would leave wait_for_result waiting for the time-out."""

    def __init__(self, ns, action_spec):
        self._handle_lock = threading.RLock()
        super().__init__(ns, action_spec)

    def send_goal(self, goal, done_cb=None, active_cb=None, feedback_cb=None):
        with self._handle_lock:
            super().send_goal(goal, done_cb, active_cb, feedback_cb)

    def _handle_transition(self, gh):
        with self._handle_lock:
            super()._handle_transition(gh)

    def _handle_feedback(self, gh, feedback):
        with self._handle_lock:
            super()._handle_feedback(gh, feedback)


class RosModules:
    def __init__(self, description, timeout: float = 60.0, planning_time: float = 5.0):
        self.description = description
        self.timeout = timeout
        self.planning_time = planning_time
        self.lock = threading.Lock()
        self._grip = GripState()
        self._active = None  # the action client of the running motion
        self.watch = None  # module_watch.ModuleWatch of the state machine, if any
        self.log_saved = False  # then nothing but the scene's stop is sent
        self.times = CallTimes(rospy.get_time)  # per kind of call: sim and wall seconds
        self.poses: dict[str, np.ndarray] = {}
        # objects set down (their pose as the check after it saw them), until gripped again:
        # a locate of another object of their colour leaves them out
        self.set_down: dict[str, np.ndarray] = {}
        # the stamp of the last map vision published for us: every motion goal waits for it
        # (MoveToPose.map_after), so that no plan is made on the map before the last view
        self.map_stamp = rospy.Time()
        rospy.Subscriber("/euroc_observer/grip", GripState, self._on_grip, queue_size=1)
        self.tf = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self._tf_listener = tf2_ros.TransformListener(self.tf)
        self.pose_client = TrackingClient(f"{MOTION}/move_to_pose", MoveToPoseAction)
        self.joints_client = TrackingClient(f"{MOTION}/move_to_joints", MoveToJointsAction)
        self.linear_client = TrackingClient(f"{MOTION}/move_linear", MoveLinearAction)

    # --- readiness -------------------------------------------------------------------
    @staticmethod
    def wait_modules(timeout: float = 60.0) -> tuple[list[str], dict[str, float]]:
        """Before the scene starts (no /clock yet: wall time only, at most `timeout` in
        all): waits for each framework module's actions and services to be offered (the
        motion node offers its actions once its collision kernels are loaded). Returns
        what is missing and, per module, the wall seconds until it was ready."""
        t0 = time.monotonic()
        deadline = t0 + timeout
        missing, ready = [], {}
        for module, name, is_action in MODULE_ENDPOINTS:
            while not rospy.is_shutdown() and not _offered(name, is_action):
                if time.monotonic() > deadline:
                    missing.append(name)
                    break
                time.sleep(READY_POLL)
            ready[module] = round(time.monotonic() - t0, 1)
        return missing, ready

    def wait_ready(self, timeout: float = 60.0) -> list[str]:
        """Waits (wall time, bounded) for every module; returns what is missing."""
        missing = []
        for c, name in (
            (self.pose_client, "motion move_to_pose"),
            (self.joints_client, "motion move_to_joints"),
            (self.linear_client, "motion move_linear"),
        ):
            if not c.wait_for_server(rospy.Duration(timeout)):
                missing.append(name)
        for srv in (
            f"{VISION}/capture",
            f"{VISION}/locate",
            f"{GRASPING}/compute_grasps",
            f"{OBSERVER}/check_grip",
            f"{IFACE}/save_log",
        ):
            try:
                rospy.wait_for_service(srv, timeout=timeout)
            except rospy.ROSException:
                missing.append(srv)
        return missing

    def _on_grip(self, msg: GripState) -> None:
        with self.lock:
            self._grip = msg

    def _call(self, name, srv_type, after_log: bool = False, **kwargs):
        """(answer, its error_message) or (None, why there is none); bounded by the module
        timeout twice over: once for the service to appear, once for its answer. Once the
        log is saved nothing but the scene's stop (``after_log``) is sent: a step
        abandoned at the time limit may still be running in its thread."""
        if self.log_saved and not after_log:
            rospy.logwarn("%s not called: the log is saved", name)
            return None, f"{name}: not called, the log is saved"
        try:
            with self.times.measure(name.rsplit("/", 1)[-1]):
                rospy.wait_for_service(name, timeout=self.timeout)
                proxy = rospy.ServiceProxy(name, srv_type)
                ask = lambda: proxy(**kwargs)  # noqa: E731
                if name.startswith((IFACE, SELECTOR)):
                    # the challenge's interface refuses now and then: sent again
                    once = ask
                    ask = lambda: retry.send_again_if_refused(  # noqa: E731
                        once, name, log=rospy.logwarn, errors=(rospy.ServiceException,)
                    )
                resp = calls.within(ask, self.timeout, name)
        except calls.NoAnswer as exc:
            why = str(exc)
        except (rospy.ROSException, rospy.ServiceException) as exc:
            why = f"{name}: {exc}"
        else:
            return resp, getattr(resp, "error_message", "")
        rospy.logwarn("%s", why)
        return None, why

    # --- vision ----------------------------------------------------------------------
    def capture(self, sensor: str, fresh: bool = False, refit: bool = False) -> Result:
        """A capture into the map; a camera that sent no frames in the vision node's frame
        time-out, or frames too noisy to use, is given CAPTURE_RETRIES more captures
        CAPTURE_PAUSE apart (a camera falls silent or noisy for a while in a real cell
        too), each logged."""
        for attempt in range(CAPTURE_RETRIES + 1):
            resp, err = self._call(
                f"{VISION}/capture",
                VisionCapture,
                sensor=sensor,
                frames=0,
                update_map=True,
                clear_previous=fresh,
                timeout=0.0,
                refit_correction=refit,
            )
            if not (err.startswith(BAD_FRAMES) and attempt < CAPTURE_RETRIES):
                break
            rospy.logwarn("capture %s: %s; once more", sensor, err)
            self.wait(CAPTURE_PAUSE)
        if resp is None or err or not resp.success:
            return Result(False, "CAPTURE_FAILED", err or "no points")
        self._map_published(resp.map_stamp)
        return Result(True, "", f"{resp.point_count} points")

    def _map_published(self, stamp) -> None:
        if stamp > self.map_stamp:
            self.map_stamp = stamp

    def locate(self, obj: str, close_range: bool) -> Located:
        # other objects of its colour set down (not gripped since) are left out
        spheres = same_colour_spheres(self.description, obj, self.set_down)
        resp, err = self._call(
            f"{VISION}/locate",
            LocateObject,
            object_name=obj,
            sensor="tcp" if close_range else "scene",
            exclude_centres=[Point(*c.tolist()) for c, _ in spheres],
            exclude_radii=[r for _, r in spheres],
        )
        if resp is None or err:
            return Located(False, message=err)
        if resp.object.status != ObjectPose.FOUND:
            c = resp.cluster_centre
            return Located(
                False,
                message=resp.message or "not found",
                colour_points=resp.colour_points,
                near=np.array([c.x, c.y, c.z]) if resp.candidates > 0 else None,
            )
        T = msg_to_matrix(resp.object.pose.pose)
        self.poses[obj] = T
        x, y, z = T[:3, 3]
        where = f"at ({x:.3f}, {y:.3f}, {z:.3f}), inliers {resp.inlier_ratio:.2f}"
        return Located(True, T, where, raw=resp.object, inliers=float(resp.inlier_ratio))

    def clear_object(self, obj: str) -> Result:
        T = self.poses.get(obj)
        if T is None:
            return Result(False, "UNKNOWN", "no pose")
        lo, hi = self.description.objects[obj].extents
        size = np.asarray(hi) - np.asarray(lo) + 2 * CLEAR_MARGIN
        center = T.copy()
        center[:3, 3] = T[:3, :3] @ ((np.asarray(lo) + np.asarray(hi)) / 2) + T[:3, 3]
        resp, err = self._call(
            f"{VISION}/clear_box",
            ClearMapBox,
            center=stamped(center),
            size=Vector3(*size.tolist()),
        )
        if resp is not None and not err:
            self._map_published(resp.map_stamp)
        return Result(resp is not None and not err, "", err)

    def fill_object(self, obj: str, T: np.ndarray) -> Result:
        """The map cells of the object's shapes (their boxes) at world pose T occupied: the
        object was set down where the map had seen free space, and the cameras see only
        its top (euroc_vision/fill_boxes)."""
        shapes = self.description.objects[obj].shapes
        resp, err = self._call(
            f"{VISION}/fill_boxes",
            FillMapBoxes,
            centers=[stamped(T @ s.matrix) for s in shapes],
            sizes=[Vector3(*s.box_size.tolist()) for s in shapes],
        )
        if resp is None or err:
            return Result(False, "", err)
        self.set_down[obj] = T
        self._map_published(resp.map_stamp)
        return Result(True, "", f"{resp.filled_cells} cells")

    # --- motion ----------------------------------------------------------------------
    def _touch_box(self, obj: str, at: np.ndarray | None = None):
        """The box the gripper (and the held object) may touch: the object where it lies,
        or where it is about to be set down (`at`, its pose there)."""
        T = self.poses.get(obj) if at is None else at
        if not obj or T is None:
            return Point(), Point()
        corners = extent_corners(self.description.objects[obj].extents)
        world = corners @ T[:3, :3].T + T[:3, 3]
        a = world.min(axis=0) - TOUCH_MARGIN
        b = world.max(axis=0) + TOUCH_MARGIN
        return Point(*a.tolist()), Point(*b.tolist())

    def _run_action(self, client, goal, name: str = "") -> Result:
        """One goal to its end; its time counted under `name` (default: the action's)."""
        name = name or client.action_client.ns.rsplit("/", 1)[-1]
        if self.log_saved:
            return Result(False, MotionStatus.CANCELLED, "not sent: the log is saved")
        with self.lock:
            self._active = client
        try:
            with self.times.measure(name):
                client.send_goal(goal)
                ended = self._wait_for_result(client)
                if ended == NOT_TAKEN:
                    # lost on its way to a node that came back: once more, once the
                    # server is seen again
                    rospy.logwarn("%s: %s; sent again", name, NOT_TAKEN)
                    client.wait_for_server(rospy.Duration(ACK_TIMEOUT))
                    client.send_goal(goal)
                    ended = self._wait_for_result(client)
                if ended is not True:
                    client.cancel_goal()
                    client.wait_for_result(rospy.Duration(10.0))
                    return Result(False, MotionStatus.TIMEOUT, ended)
                res = client.get_result()
        finally:
            with self.lock:
                self._active = None
        if res is None:
            return Result(False, MotionStatus.CANCELLED, "no result")
        status = MOTION_STATUS.get(res.status, str(res.status))
        message = res.message
        if res.condition_meaning:
            message = f"{message} ({res.condition_meaning})"
        return Result(status == MotionStatus.SUCCEEDED, status, message)

    def _wait_for_result(self, client) -> bool | str:
        """True when the goal ended; else why not: the time-out (four module time-outs,
        wall), the motion node went down or came back while the goal ran (a new node
        knows nothing of the goal, and the old one's result never comes), or NOT_TAKEN:
        no server acknowledged the goal within ACK_TIMEOUT (published on a connection to
        a node that had just died)."""
        watch = self.watch
        generation = watch.generation("motion") if watch is not None else 0
        sent = time.monotonic()
        deadline = sent + self.timeout * 4
        while time.monotonic() < deadline:
            if client.wait_for_result(rospy.Duration(ACTION_SLICE)):
                return True
            if watch is not None and watch.generation("motion") != generation:
                return "the motion node went down during the motion"
            gh = client.gh
            if (
                gh is not None
                and gh.get_comm_state() == CommState.WAITING_FOR_GOAL_ACK
                and time.monotonic() - sent > ACK_TIMEOUT
            ):
                return NOT_TAKEN
            if rospy.is_shutdown():
                return "shutting down"
        return "the motion did not end in time"

    def wait_until_still(self) -> bool:
        """Whether the TCP came to rest (moved less than STILL_TOLERANCE over STILL_PERIOD
        of simulated time) within STILL_WAIT wall seconds."""
        deadline = time.monotonic() + STILL_WAIT
        last = self.tcp_pose()
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if not sleep_sim(STILL_PERIOD, rospy.get_time, stop=rospy.is_shutdown):
                return False  # the clock stopped: not known to be at rest
            now = self.tcp_pose()
            if last is not None and now is not None:
                if np.linalg.norm(now[:3, 3] - last[:3, 3]) < STILL_TOLERANCE:
                    return True
            last = now
        return False

    def cancel(self) -> None:
        with self.lock:
            client = self._active
        if client is not None:
            client.cancel_goal()

    def _goal_fields(self, phase, relaxation, speed, allowed_object, at=None) -> dict:
        """What every motion goal carries besides its target."""
        lo, hi = self._touch_box(allowed_object, at)
        return {
            "planner": "",
            "planning_time": self.planning_time,
            "speed_scale": speed,
            "phase": phase,
            "relaxation_level": relaxation,
            "allowed_touch_min": lo,
            "allowed_touch_max": hi,
            "map_after": self.map_stamp,
        }

    def reachability(self, poses, group="all") -> list[str] | None:
        """Per world TCP pose '' if the motion node finds a collision-free IK solution
        with the map it has now, else why (its reason); None if it could not be asked."""
        resp, err = self._call(
            f"{MOTION}/check_reachability",
            CheckReachability,
            header=Header(frame_id="world"),
            poses=[pose_msg(T) for T in poses],
            group=group,
        )
        if resp is None or err or len(resp.reachable) != len(poses):
            return None
        reasons = (list(resp.reasons) + [""] * len(poses))[: len(poses)]
        return [
            "" if ok else (why or "unreachable")
            for ok, why in zip(resp.reachable, reasons, strict=True)
        ]

    def move_to_pose(
        self,
        T,
        group="arm",
        phase="free_motion",
        relaxation=0,
        speed=1.0,
        allowed_object="",
        via_transport=False,
        patience=1.0,
        line_to=None,
        line_object="",
        line_object_at=None,
    ) -> Result:
        """``patience``: the planning budget as a multiple of ``planning_time``;
        ``line_to``: the TCP pose of the straight line that follows (the goal is one from
        which that line is free); on it the gripper may touch ``line_object`` where it
        lies, or where the line sets it down (``line_object_at``)."""
        goal = MoveToPoseGoal(
            target=stamped(T),
            group=group,
            via_transport=via_transport,
            **self._goal_fields(phase, relaxation, speed, allowed_object),
        )
        if line_to is not None:
            goal.then_line_to = [stamped(line_to)]
            goal.then_touch_min, goal.then_touch_max = self._touch_box(line_object, line_object_at)
        goal.planning_time = self.planning_time * max(float(patience), 0.1)
        return self._run_action(self.pose_client, goal)

    def move_linear(
        self,
        T,
        phase="approach",
        relaxation=0,
        speed=1.0,
        allowed_object="",
        group="arm",
        object_at=None,
    ) -> Result:
        goal = MoveLinearGoal(
            target=stamped(T),
            group=group,
            **self._goal_fields(phase, relaxation, speed, allowed_object, object_at),
        )
        return self._run_action(self.linear_client, goal)

    def move_joints(
        self,
        names,
        positions,
        phase="free_motion",
        relaxation=0,
        speed=1.0,
        allowed_object="",
        timing="",
    ) -> Result:
        goal = MoveToJointsGoal(
            joint_names=list(names),
            positions=[float(v) for v in positions],
            **self._goal_fields(phase, relaxation, speed, allowed_object),
        )
        return self._run_action(self.joints_client, goal, timing)

    def move_pan_tilt(self, pan: float, tilt: float) -> Result:
        return self.move_joints(["cam_pan", "cam_tilt"], [pan, tilt], timing="pan_tilt")

    def gripper(self, width: float, obj: str = "") -> Result:
        return self.move_joints(
            ["gripper"], [width], phase="grasp", allowed_object=obj, timing="gripper"
        )

    def move_home(self, relaxation=0, speed=1.0) -> Result:
        names, values = list(ARM), list(HOME_ARM)
        return self.move_joints(names, values, relaxation=relaxation, speed=speed)

    def wait(self, seconds: float) -> None:
        """Simulation time passes (the robot stands still); bounded in wall time
        (euroc_common.clock) for a clock that stops."""
        if seconds > 0 and not sleep_sim(seconds, rospy.get_time, stop=rospy.is_shutdown):
            rospy.logwarn("waited %.1f s of simulated time: the clock did not advance", seconds)

    def tcp_pose(self) -> np.ndarray | None:
        """The TCP in world now (tf from the observer's joint states), or None."""
        return self._frame_pose("tcp")

    def base_xy(self) -> np.ndarray | None:
        """Where the arm base stands now (world x, y; it moves with the axes), or None."""
        T = self._frame_pose("lwr_base")
        return None if T is None else T[:2, 3]

    def _frame_pose(self, frame: str) -> np.ndarray | None:
        try:
            t = self.tf.lookup_transform("world", frame, rospy.Time(0), rospy.Duration(2.0))
        except (
            tf2_ros.LookupException,
            tf2_ros.ExtrapolationException,
            tf2_ros.ConnectivityException,
            tf2_ros.TimeoutException,
        ) as exc:
            rospy.logwarn("no pose of %s from tf: %s", frame, exc)
            return None
        p, q = t.transform.translation, t.transform.rotation
        return position_quaternion_to_matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])

    # --- grasping --------------------------------------------------------------------
    def plan_grasps(
        self, obj: str, located: Located, target: str, own_poses=()
    ) -> tuple[list[Grasp], dict[str, int]]:
        """The ranked grasps with their places, and how many candidates were dropped for
        each reason (euroc_grasping's reasons: collision, no_place, ...). ``own_poses``:
        other world poses of the object whose map cells are its own."""
        object_pose = copy.deepcopy(located.raw)
        object_pose.pose.pose = pose_msg(located.pose)  # as the executor refined it
        self.poses[obj] = located.pose
        resp, err = self._call(
            f"{GRASPING}/compute_grasps",
            ComputeGrasps,
            object_name=obj,
            object_pose=object_pose,
            target=target,
            own_poses=[pose_msg(T) for T in own_poses],
            max_grasps=MAX_GRASPS,
            skip_reachability=False,
        )
        if resp is None or err:
            rospy.logwarn("grasp planning for %s failed: %s", obj, err)
            return [], {}
        out = []
        for g in resp.grasps:
            place = g.places[0] if g.places else None
            out.append(
                Grasp(
                    pre_grasp=msg_to_matrix(g.pre_grasp),
                    grasp=msg_to_matrix(g.grasp),
                    retreat=msg_to_matrix(g.retreat),
                    opening=g.close_width,
                    open_width=g.open_width,
                    object_in_tcp=msg_to_matrix(g.object_in_tcp),
                    pre_place=msg_to_matrix(place.pre_place) if place else None,
                    place=msg_to_matrix(place.place) if place else None,
                    post_place=msg_to_matrix(place.retreat) if place else None,
                    label=g.label,
                )
            )
        by_reason: dict[str, list[str]] = {}
        for dropped in resp.dropped:
            by_reason.setdefault(dropped.reason, []).append(f"{dropped.label}: {dropped.detail}")
        why = "; ".join(f"{len(v)} {k} (e.g. {v[0]})" for k, v in sorted(by_reason.items()))
        if out:
            rospy.loginfo("grasps for %s: %s first; dropped: %s", obj, out[0].label, why)
        else:
            rospy.logwarn("no grasp for %s: %s", obj, why)
        return out, {k: len(v) for k, v in by_reason.items()}

    # --- observer --------------------------------------------------------------------
    def check_grip(self, obj: str, grasp: Grasp) -> Result:
        resp, err = self._call(
            f"{OBSERVER}/check_grip",
            CheckGrip,
            object_name=obj,
            object_in_tcp=pose_msg(grasp.object_in_tcp),
            samples=0,
        )
        if resp is None or err:
            return Result(False, "OBSERVER", err)
        ok = resp.state == GripState.GRIPPED
        if ok:
            self.set_down.pop(obj, None)  # in the fingers: no longer where it was set down
        return Result(ok, "GRIPPED" if ok else "EMPTY", resp.reason)

    def release(self, obj: str = "") -> Result:
        resp, err = self._call(f"{OBSERVER}/release_object", ReleaseObject)
        return Result(resp is not None and not err, "", err)

    def grip_state(self, obj: str = "") -> str:
        with self.lock:
            g = self._grip
        return {GripState.EMPTY: "EMPTY", GripState.GRIPPED: "GRIPPED", GripState.LOST: "LOST"}.get(
            g.state, "EMPTY"
        )

    # --- the challenge interface -----------------------------------------------------
    def set_camera_divisor(self, divisor: int) -> list[str]:
        """Every camera of the description at update_rate / divisor (the host's default is
        5 Hz: six averaged frames then cost 1.2 s of simulated time per capture, against
        0.2 s at 30 Hz; the host renders a stream only while it is captured). Returns the
        errors, one per camera that refused."""
        errors = []
        for name in self.description.sensors:
            resp, err = self._call(
                f"{IFACE}/set_sensor_update_divisor",
                SetSensorUpdateDivisor,
                sensor_name=name,
                update_divisor=int(divisor),
            )
            if resp is None or err:
                errors.append(f"{name}: {err or 'no answer'}")
        return errors

    def save_log(self) -> Result:
        resp, err = self._call(f"{IFACE}/save_log", SaveLog)
        ok = resp is not None and not err
        self.log_saved = self.log_saved or ok
        return Result(ok, "", err)

    def stop_scene(self) -> Result:
        resp, err = self._call(f"{SELECTOR}/stop_simulator", StopSimulator, after_log=True)
        return Result(resp is not None and not err, "", err)
