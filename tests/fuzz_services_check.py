#!/usr/bin/env python3
"""rostest node: a property-based fuzzer over every service and action of the simulator
and of the framework (issue 31, "bad input").

Requests are built by introspecting each request (goal) class: every field of every
service gets a hypothesis strategy for its ROS type (float64 with NaN, inf and 1e300,
integers at and beyond their range, strings with known and unknown names, arrays of
random lengths, nested messages), seeded (``@seed`` and ``derandomize``) with a fixed
number of examples per service. The property, per request: an answer within its wall
bound, either a success or an error in the service's error field. A handler exception
(rospy's ServiceException), an "internal error" answer (a catch-all net, not a
validation) and a missing answer fail the test. Actions get fuzzed goals through
actionlib's SimpleActionClient, with the same property on their results.

Phases, in order: calls before any scene (the framework has no description, no
telemetry, no clock); task1_v1 started through the task selector (its description
published here, as the scene starter would); the framework's services and actions; the
interface node's services; save_log and calls after it; stop_simulator and calls after
it; the scene started again; then every node must still be alive (rosnode ping) and
answer one good request correctly. The report (per service: requests, successes,
errors, refusals by rospy before sending, cancelled motions, exceptions, internal
errors, timeouts, wall time; the most frequent refusals; the good requests) is published
on /fuzz_services/report, which the launch file echoes into rostest's output.
"""

from __future__ import annotations

import collections
import contextlib
import io
import math
import re
import threading
import time
import unittest
from dataclasses import dataclass, field

import actionlib
import genpy
import numpy as np
import rosnode
import rospy
import rostest
from actionlib import SimpleGoalState
from actionlib_msgs.msg import GoalStatus
from check_common import ARM, IFACE
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3
from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st
from roslib.message import get_message_class
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from euroc_c2_msgs.msg import Configuration, Limits, StopCondition, Telemetry
from euroc_c2_msgs.srv import (
    EnableServoMode,
    GetEstimatedExternalForce,
    GetForwardKinematics,
    GetTimingAlongJointPath,
    ListScenes,
    MoveAlongJointPath,
    RequestNextObject,
    SaveLog,
    SearchIkSolution,
    SetObjectLoad,
    SetSensorUpdateDivisor,
    SetServoTarget,
    SetStopConditions,
    StartSimulator,
    StopSimulator,
)
from euroc_description import robot
from euroc_description.poses import pose_to_matrix, to_pose_msg
from euroc_msgs.msg import MoveLinearAction, MoveToJointsAction, MoveToPoseAction, ObjectPose
from euroc_msgs.srv import (
    ArmStopConditions,
    CheckGrip,
    CheckReachability,
    ClearMapBox,
    ComputeGrasps,
    ComputeIK,
    ExplainStop,
    FillMapBoxes,
    GetObserverState,
    LocateObject,
    ReleaseObject,
    StopNow,
    VisionCapture,
)
from euroc_sim.scenes import SceneLibrary

SEL = "/euroc_c2_task_selector"
SCENE = "task1_v1"
SEED = 31  # issue 31; every strategy below is drawn from it
BOUND = 10.0  # wall s: the bound of one answer of the simulator
FRAMEWORK_BOUND = 60.0  # wall s: of a framework module's (the state machine's module_timeout)
CANCEL_BOUND = 15.0  # wall s for the answer once a too long motion was cancelled
# wall s before a scene: the framework waits up to 10 s for its inputs (motion's
# input_wait, grasping's and the observer's description_wait), then refuses
BEFORE_BOUND = 20.0
NODES = (
    SEL,
    IFACE,
    "/euroc_vision",
    "/euroc_motion",
    "/euroc_grasping",
    "/euroc_observer",
    "/robot_model",
    "/joint_state_relay",
    "/robot_state_publisher",
)
# a condition that holds at once: how a caller cancels a running path
ALWAYS = StopCondition(
    condition_type="joint_ext_torque_threshold",
    joint_name="lwr_joint_1",
    condition_operator="|<",
    threshold=1e9,
)
HOME_Q = Configuration(q=[0.0] * len(ARM))  # the arm straight up
HOME_TCP_Z = 1.273  # its TCP's height above lwr_base (m), as get_forward_kinematics gives it

# --- strategies ---------------------------------------------------------------------------

JOINTS = list(robot.JOINT_NAMES)
OBJECTS = ["red_cube", "green_cylinder", "blue_handle"]  # task1_v1's
WEIRD_TEXT = [
    "",
    " ",
    "\x00",
    "\n",
    "a" * 5000,
    "../../../etc/passwd",
    "/tmp/x",
    "%s%n%x",
    "é€😀",
    "None",
    "nan",
    "-1",
]
# known names per field (a fuzzer goes deeper when some names are right)
NAMES = {
    "joint_names": [*JOINTS, "transport", "lwr_joint_0", "lwr_joint_8", "LWR_JOINT_1"],
    "joint_name": [*JOINTS, "", "lwr_joint_9"],
    "object_name": OBJECTS,
    "name": OBJECTS,
    "sensor": ["scene", "tcp", "scene_rgb_cam", "overview"],
    "sensor_name": ["scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam", "scene"],
    "phase": ["free_motion", "approach", "grasp", "transport", "place"],
    "group": ["arm", "axes", "all", "ARM", "gripper"],
    "planner": ["RRTConnect", "PRM", "KPIECE1", "RRTstar", "BITstar", "NoSuchPlanner"],
    "frame_id": ["world", "/world", "lwr_base", ""],
    "target": ["target_zone_1", "target_zone_2", "target_zone_3", "puzzle"],
    "condition_type": ["joint_ext_torque_threshold", "tool_force_threshold", "force"],
    "condition_operator": ["|>", "|<", ">", "<", "==", "!"],
    "stop_reason": [
        "stop_condition 0",
        "stop_condition 7",
        "stop_condition 99999999999999999999999",
        "stop_condition -1",
        "stop_condition ²",
        "stop_condition",
        "path finished",
    ],
    "reason": ["requested", "stop_condition 3"],
    "scene_name": ["task1_v1", "task2_v1_1", "task9_v1", "task1_v1.yml", "common/base", "TASK1_V1"],
    "user_id": ["fuzz", "root"],
}
# array lengths that mean something here: a joint, 7 arm joints, 9 planning joints, 12
INTERESTING_LENGTHS = [0, 1, 2, 3, 6, 7, 8, 9, 12, 13]
FLOAT_SPECIALS = [
    math.nan,
    math.inf,
    -math.inf,
    1e300,
    -1e300,
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1.0,
    -1.0,
    0.5,
]
INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "byte": (-(2**7), 2**7 - 1),
    "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
BLOW_UP = {"poses": 5001}  # a length beyond a documented limit (check_reachability's 5000)


def rarely(usual: st.SearchStrategy, rare: st.SearchStrategy, one_in: int = 20):
    """``rare`` about one draw in ``one_in``, else ``usual`` (hypothesis' own choice
    between the branches of one_of favours the ends)."""
    return st.integers(0, one_in - 1).flatmap(lambda k: rare if k == one_in // 2 else usual)


def text_strategy(name: str, names: dict) -> st.SearchStrategy:
    other = st.one_of(
        st.sampled_from(WEIRD_TEXT),
        st.text(max_size=24),
        st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=1, max_size=16),
    )
    known = names.get(name, [])
    if not known:
        return other
    k = st.sampled_from(known)
    variant = st.tuples(k, st.sampled_from(WEIRD_TEXT[1:])).map("".join)
    # about half the draws a known name, a fifth one with something appended
    return st.integers(0, 9).flatmap(lambda i: k if i < 5 else variant if i < 7 else other)


def within(joint: str) -> st.SearchStrategy:
    """A value of ``joint``: mostly within its limits (robot.POSITION_LIMITS), else any."""
    lo, hi = robot.POSITION_LIMITS.get(joint, (-3.2, 3.2))
    inside = st.floats(lo, hi)
    return st.integers(0, 19).flatmap(lambda i: float_strategy("q") if i == 7 else inside)


def joint_values(joints) -> st.SearchStrategy:
    return st.tuples(*(within(j) for j in joints)).map(list)


def float_strategy(name: str, width: int = 64) -> st.SearchStrategy:
    specials = [v for v in FLOAT_SPECIALS if width == 64 or abs(v) < 3e38 or math.isinf(v)]
    near = (
        st.floats(-3.2, 3.2, width=width)
        if name in ("q", "positions", "seed")
        else st.floats(-2.0, 2.0, width=width)
    )
    parts = [near, near, st.sampled_from(specials), st.floats(width=width)]
    if width == 32:
        # beyond float32: rospy cannot pack it (never sent)
        return rarely(st.one_of(parts), st.just(1e300))
    return st.one_of(parts)


def int_strategy(kind: str) -> st.SearchStrategy:
    lo, hi = INT_RANGES[kind]
    small = st.integers(max(lo, 0), min(hi, 12))
    inside = st.one_of(small, small, st.sampled_from([lo, hi, 0, 1, 2]), st.integers(lo, hi))
    # beyond the type's range: rospy refuses to pack it (never sent)
    return rarely(inside, st.sampled_from([lo - 1, hi + 1]), one_in=60)


def time_strategy(kind: str) -> st.SearchStrategy:
    if kind == "time":
        secs = st.one_of(st.just(0), st.integers(0, 20), st.sampled_from([2**31, 2**32 - 1]))
        return st.builds(genpy.Time, secs=secs, nsecs=st.integers(0, 999_999_999))
    secs = st.one_of(st.just(0), st.integers(-5, 5), st.sampled_from([-(2**31), 2**31 - 1]))
    return st.builds(genpy.Duration, secs=secs, nsecs=st.integers(0, 999_999_999))


def unit_quaternion() -> st.SearchStrategy:
    comp = st.floats(-1.0, 1.0)
    return (
        st.tuples(comp, comp, comp, comp)
        .filter(lambda v: sum(x * x for x in v) > 1e-3)
        .map(lambda v: Quaternion(*(np.array(v) / np.linalg.norm(v)).tolist()))
    )


def plausible_pose() -> st.SearchStrategy:
    """A pose that could be asked for: above the table within reach, any turn."""
    return st.builds(
        Pose,
        position=st.builds(
            Point, x=st.floats(-0.9, 0.9), y=st.floats(-0.9, 0.9), z=st.floats(-0.1, 1.2)
        ),
        orientation=st.one_of(unit_quaternion(), st.just(Quaternion(1.0, 0.0, 0.0, 0.0))),
    )


def special_strategy(msg_type: str):
    """Plausible values of some message types, mixed with the generic ones (so that the
    fuzzer also gets past the first checks)."""
    if msg_type == "geometry_msgs/Quaternion":
        return unit_quaternion()
    if msg_type == "geometry_msgs/Pose":
        return plausible_pose()
    if msg_type == "euroc_c2_msgs/Limits":
        return st.builds(
            Limits, max_velocity=st.floats(0.0, 2.0), max_acceleration=st.floats(0.0, 5.0)
        )
    if msg_type == "euroc_c2_msgs/Configuration":  # an arm configuration
        return st.builds(Configuration, q=joint_values(ARM))
    if msg_type == "euroc_msgs/ObjectPose":  # a described object resting on the table
        return st.builds(
            ObjectPose,
            name=st.sampled_from(OBJECTS),
            status=st.just(ObjectPose.FOUND),
            pose=st.builds(
                PoseStamped,
                header=st.builds(Header, frame_id=st.sampled_from(["world", ""])),
                pose=st.builds(
                    Pose,
                    position=st.builds(
                        Point,
                        x=st.floats(-0.8, 0.8),
                        y=st.floats(-0.8, 0.8),
                        z=st.floats(0.0, 0.1),
                    ),
                    orientation=unit_quaternion(),
                ),
            ),
            discrete_symmetries=st.lists(unit_quaternion(), max_size=3),
        )
    if msg_type == "euroc_msgs/FillMapBoxesRequest":  # as many sizes as centres
        centre = st.builds(
            PoseStamped,
            header=st.builds(Header, frame_id=st.sampled_from(["world", ""])),
            pose=plausible_pose(),
        )
        small = st.floats(0.001, 0.3)
        size = st.builds(Vector3, x=small, y=small, z=small)
        return st.integers(1, 4).flatmap(
            lambda n: st.builds(
                FillMapBoxes._request_class,
                centers=st.lists(centre, min_size=n, max_size=n),
                sizes=st.lists(size, min_size=n, max_size=n),
            )
        )
    if msg_type == "geometry_msgs/Vector3":
        small = st.floats(0.0, 0.3)
        return st.builds(Vector3, x=small, y=small, z=small)
    return None


def field_strategy(slot_type: str, name: str, names: dict, depth: int) -> st.SearchStrategy:
    if slot_type.endswith("]"):
        base, size = slot_type[:-1].split("[")
        if base in ("uint8", "char"):  # rospy's bytes
            if size:
                return st.binary(min_size=int(size), max_size=int(size))
            return st.binary(max_size=64)
        elem = field_strategy(base, name, names, depth + 1)
        if name == "seed" and base == "float64":  # motion's: none, or 9 planning joints
            nine = joint_values(JOINTS[:9])
            return st.one_of(st.just([]), nine, field_strategy(f"{base}[]", "q", names, depth))
        if size:
            n = int(size)
            # a wrong length of a fixed array: refused by rospy before it is sent
            right = st.lists(elem, min_size=n, max_size=n)
            return rarely(right, st.lists(elem, min_size=n + 1, max_size=n + 1))
        many = 5001 if name in BLOW_UP else (1000 if "/" not in base else 40)
        lengths = st.sampled_from(INTERESTING_LENGTHS) if depth == 0 or "/" not in base else None
        parts = [st.lists(elem, max_size=4 if "/" in base else 13)]
        if lengths is not None and "/" not in base:
            parts.append(
                lengths.flatmap(lambda n, e=elem: st.lists(e, min_size=n, max_size=n)),
            )
        # a long array: one to three values repeated (hypothesis need not draw them all)
        long = st.lists(elem, min_size=1, max_size=3).map(lambda v, m=many: (v * m)[:m])
        return rarely(st.one_of(parts), long)
    if slot_type in ("float64", "float32"):
        return float_strategy(name, 64 if slot_type == "float64" else 32)
    if slot_type in INT_RANGES:
        return int_strategy(slot_type)
    if slot_type == "bool":
        return st.booleans()
    if slot_type == "string":
        return text_strategy(name, names)
    if slot_type in ("time", "duration"):
        return time_strategy(slot_type)
    if slot_type == "Header":
        slot_type = "std_msgs/Header"
    return message_strategy(get_message_class(slot_type), names, depth + 1)


def message_strategy(cls, names: dict, depth: int = 0) -> st.SearchStrategy:
    """Every field of ``cls`` fuzzed by its ROS type (introspected: __slots__,
    _slot_types); a request naming joints also drawn with matching lengths."""
    fields = {
        slot: field_strategy(t, slot, names, depth)
        for slot, t in zip(cls.__slots__, cls._slot_types, strict=True)
    }
    generic = st.builds(cls, **fields)
    if cls._type == "geometry_msgs/Point":  # allowed_touch_*: mostly none (zeros)
        return rarely(st.just(Point()), generic)
    special = special_strategy(cls._type)
    if special is None and "joint_names" in fields:
        special = coherent_joints(cls, fields)
    return generic if special is None else st.one_of(special, generic)


def coherent_joints(cls, fields: dict) -> st.SearchStrategy:
    """``cls`` with distinct known joint_names and every joint-wise field (positions,
    path, target, start_pose, joint_limits) of their length; the other fields fuzzed."""

    def build(joints):
        n = len(joints)
        conf = st.builds(Configuration, q=joint_values(joints))
        limits = st.builds(
            Limits, max_velocity=st.floats(0.0, 2.0), max_acceleration=st.floats(0.0, 5.0)
        )
        over = {
            "joint_names": st.just(joints),
            "positions": joint_values(joints),
            "path": st.lists(conf, min_size=1, max_size=3),
            "target": conf,
            "start_pose": conf,
            "joint_limits": st.one_of(st.just([]), st.lists(limits, min_size=n, max_size=n)),
        }
        return st.builds(cls, **{**fields, **{k: v for k, v in over.items() if k in fields}})

    # task1_v1 locks the axes: mostly joints that may move there
    free = [j for j in JOINTS if j not in robot.AXIS_JOINTS]
    subset = st.one_of(
        st.lists(st.sampled_from(free), min_size=1, max_size=len(free), unique=True),
        st.lists(st.sampled_from(JOINTS), min_size=1, max_size=len(JOINTS), unique=True),
    )
    return subset.flatmap(build)


def packable(msg) -> str:
    """'' when rospy can serialize ``msg``, else why not (such a request is never sent:
    a client-side refusal, not the node's)."""
    try:
        msg.serialize(io.BytesIO())
    except Exception as exc:  # noqa: BLE001 (any reason rospy cannot pack it)
        return f"{type(exc).__name__}: {exc}"
    return ""


def full(msg) -> str:
    """A request on one line, whole (up to 4000 characters): a failure must be
    reproducible from the report."""
    return short(msg, 4000)


def short(msg, n: int = 300) -> str:
    text = " ".join(str(msg).split())
    return text if len(text) <= n else text[:n] + "..."


# --- calls and outcomes --------------------------------------------------------------------

OUTCOMES = ("ok", "error", "client", "cancelled", "exception", "internal", "timeout")
FAILURES = ("exception", "internal", "timeout")


@dataclass
class Tally:
    counts: dict = field(default_factory=lambda: dict.fromkeys(OUTCOMES, 0))
    failures: list = field(default_factory=list)
    errors: collections.Counter = field(default_factory=collections.Counter)
    wall: float = 0.0  # s spent waiting for the answers
    slowest: float = 0.0  # s of the slowest answer
    slowest_request: str = ""

    def timed(self, seconds: float, request):
        self.wall += seconds
        if seconds > self.slowest:
            self.slowest, self.slowest_request = seconds, short(request, 400)

    def add(self, outcome: str, detail: str = ""):
        self.counts[outcome] += 1
        if outcome in FAILURES:
            self.failures.append(f"{outcome}: {detail}")
        elif outcome == "error" and detail:
            # the refusal's kind (numbers and quoted names left out): what was exercised
            kind = re.sub(r"'[^']*'|\"[^\"]*\"|-?\d[\d.e+-]*", "#", detail)
            self.errors[kind[:70]] += 1


def error_of(resp) -> str:
    """The error a response reports ('' for none): error_message, or a Trigger's
    message when it did not succeed."""
    if hasattr(resp, "error_message"):
        return resp.error_message
    if hasattr(resp, "success") and not resp.success:
        return resp.message or "not successful"
    return ""


def bounded(fn, bound: float):
    """fn() in a thread, waited for ``bound`` wall s: (done, value or exception)."""
    box = {}

    def run():
        try:
            box["value"] = fn()
        except Exception as exc:  # noqa: BLE001 (reported as the outcome)
            box["exc"] = exc

    th = threading.Thread(target=run, daemon=True)
    th.start()
    th.join(bound)
    return th, box


class Fuzzer:
    """Sends requests, classifies the answers, keeps one tally per service."""

    def __init__(self):
        self.tallies: dict[str, Tally] = {}
        self.order: list[str] = []
        self.clients: dict[str, actionlib.SimpleActionClient] = {}

    def tally(self, name) -> Tally:
        if name not in self.tallies:
            self.tallies[name] = Tally()
            self.order.append(name)
        return self.tallies[name]

    def classify(self, name, req, resp_or_exc, what="") -> str:
        t = self.tally(name)
        if isinstance(resp_or_exc, Exception):
            t.add("exception", f"{name} {full(req)} -> {resp_or_exc!r}")
            return "exception"
        err = error_of(resp_or_exc)
        if "internal error" in err:
            t.add("internal", f"{name} {full(req)} -> {err}")
            return "internal"
        outcome = "error" if err else "ok"
        t.add(outcome, err)
        return outcome

    def call(self, name, srv, req, bound=BOUND, cancel=None):
        """One service request; returns (outcome, response or None)."""
        why = packable(req)
        if why:
            self.tally(name).add("client")
            return "client", None
        proxy = rospy.ServiceProxy(name, srv)
        t0 = time.monotonic()
        try:
            return self._call(name, proxy, req, bound, cancel)
        finally:
            self.tally(name).timed(time.monotonic() - t0, req)

    def _call(self, name, proxy, req, bound, cancel):
        th, box = bounded(lambda: proxy.call(req), bound)
        if th.is_alive() and cancel is not None:
            cancel()
            th.join(CANCEL_BOUND)
            if not th.is_alive() and "value" in box:
                self.tally(name).add("cancelled")
                return "cancelled", box["value"]
        if th.is_alive():
            self.tally(name).add("timeout", f"{name} {full(req)}: no answer in {bound:g} s")
            return "timeout", None
        if "exc" in box:
            return self.classify(name, req, box["exc"]), None
        return self.classify(name, req, box["value"]), box["value"]

    def client(self, name, action) -> actionlib.SimpleActionClient:
        if name not in self.clients:
            self.clients[name] = actionlib.SimpleActionClient(name, action)
        return self.clients[name]

    def goal(self, name, action, goal, bound=30.0):
        """One action goal; the result within ``bound`` wall s, else cancelled and the
        result within CANCEL_BOUND. Returns (outcome, result or None)."""
        why = packable(goal)
        if why:
            self.tally(name).add("client")
            return "client", None
        t0 = time.monotonic()
        try:
            return self._goal(name, action, goal, bound)
        finally:
            self.tally(name).timed(time.monotonic() - t0, goal)

    def _goal(self, name, action, goal, bound):
        c = self.client(name, action)
        connected(c, 30.0)
        c.send_goal(goal)
        done = wait_done(c, bound)
        cancelled = False
        if not done:
            c.cancel_goal()
            cancelled = wait_done(c, CANCEL_BOUND)
            if not cancelled:
                self.tally(name).add("timeout", f"{name} {full(goal)}: no result in {bound:g} s")
                return "timeout", None
        result = c.get_result()
        state = c.get_state()
        if result is None:
            self.tally(name).add("exception", f"{name} {full(goal)}: state {state}, no result")
            return "exception", None
        if "internal error" in result.message:
            self.tally(name).add("internal", f"{name} {full(goal)} -> {result.message}")
            return "internal", result
        if cancelled:
            self.tally(name).add("cancelled")
            return "cancelled", result
        ok = state == GoalStatus.SUCCEEDED and result.status == result.SUCCEEDED
        self.tally(name).add("ok" if ok else "error", result.message or f"status {result.status}")
        return ("ok" if ok else "error"), result

    def table(self) -> str:
        head = ["service or action", "requests", *OUTCOMES, "wall s", "slowest s"]
        rows = []
        total = dict.fromkeys(OUTCOMES, 0)
        for name in sorted(self.order, key=service_rank):
            c = self.tallies[name].counts
            t = self.tallies[name]
            times = [f"{t.wall:.1f}", f"{t.slowest:.1f}"]
            rows.append([name, str(sum(c.values())), *(str(c[o]) for o in OUTCOMES), *times])
            for o in OUTCOMES:
                total[o] += c[o]
        times = [
            f"{sum(t.wall for t in self.tallies.values()):.1f}",
            f"{max(t.slowest for t in self.tallies.values()):.1f}",
        ]
        rows.append(["all", str(sum(total.values())), *(str(total[o]) for o in OUTCOMES), *times])
        widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
        fmt = "  ".join(f"{{:{'<' if i == 0 else '>'}{w}}}" for i, w in enumerate(widths))
        lines = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
        lines += [fmt.format(*r) for r in rows]
        lines.append("slowest answers (over 5 s):")
        for name in sorted(self.order, key=service_rank):
            t = self.tallies[name]
            if t.slowest > 5.0:
                lines.append(f"  {name}: {t.slowest:.1f} s for {t.slowest_request}")
        lines.append("most frequent refusals per service (numbers and names as #):")
        for name in sorted(self.order, key=service_rank):
            for kind, n in self.tallies[name].errors.most_common(3):
                lines.append(f"  {name}: {n} x {kind}")
        return "\n".join(lines)

    def failures(self) -> list[str]:
        return [f for name in self.order for f in self.tallies[name].failures]


def service_rank(name: str):
    """The table's order: the simulator, then the framework's modules, as in the README."""
    prefixes = (SEL, IFACE, "/euroc_vision", "/euroc_motion", "/euroc_grasping", "/euroc_observer")
    rank = next((i for i, p in enumerate(prefixes) if name.startswith(p)), len(prefixes))
    return rank, name


def connected(client, timeout: float) -> bool:
    """Whether the action client reaches its server (wall time: before a scene there is
    no /clock, and actionlib's own wait counts in simulated time)."""
    ac = client.action_client
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (
            ac.pub_goal.get_num_connections() > 0
            and ac.pub_cancel.get_num_connections() > 0
            and ac.result_sub.get_num_connections() > 0
        ):
            return True
        time.sleep(0.05)
    return False


def wait_done(client, bound: float) -> bool:
    deadline = time.monotonic() + bound
    while time.monotonic() < deadline:
        if client.simple_state == SimpleGoalState.DONE:
            return True
        time.sleep(0.02)
    return False


# --- the targets ------------------------------------------------------------------------------


@dataclass
class Target:
    name: str
    kind: str  # "srv" or "action"
    cls: type  # the service class, or the action class
    examples: int
    bound: float = BOUND

    @property
    def request_class(self):
        if self.kind == "srv":
            return self.cls._request_class
        return type(goal_of(self.cls))


def framework_targets() -> list[Target]:
    # a module's answer within the state machine's module_timeout (60 s); a goal's result
    # within 30 s, else it is cancelled and must then end within CANCEL_BOUND
    m = FRAMEWORK_BOUND
    return [
        Target("/euroc_vision/capture", "srv", VisionCapture, 10, m),
        Target("/euroc_vision/locate", "srv", LocateObject, 10, m),
        Target("/euroc_vision/clear_box", "srv", ClearMapBox, 20, m),
        Target("/euroc_vision/fill_boxes", "srv", FillMapBoxes, 20, m),
        Target("/euroc_motion/compute_ik", "srv", ComputeIK, 25, m),
        Target("/euroc_motion/check_reachability", "srv", CheckReachability, 20, m),
        Target("/euroc_motion/move_to_pose", "action", MoveToPoseAction, 12, 30.0),
        Target("/euroc_motion/move_to_joints", "action", MoveToJointsAction, 15, 30.0),
        Target("/euroc_motion/move_linear", "action", MoveLinearAction, 12, 30.0),
        Target("/euroc_grasping/compute_grasps", "srv", ComputeGrasps, 14, m),
        Target("/euroc_observer/arm_stop_conditions", "srv", ArmStopConditions, 20, m),
        Target("/euroc_observer/stop_now", "srv", StopNow, 6, m),
        Target("/euroc_observer/check_grip", "srv", CheckGrip, 12, m),
        Target("/euroc_observer/explain_stop", "srv", ExplainStop, 20, m),
    ]


def interface_targets() -> list[Target]:
    return [
        Target(f"{IFACE}/get_forward_kinematics", "srv", GetForwardKinematics, 30),
        # the host's IK search: up to 41 starts of 150 iterations each for a pose it
        # cannot reach (2 s on an idle core, 7 s measured here under the fuzzing's load)
        Target(f"{IFACE}/search_ik_solution", "srv", SearchIkSolution, 25, 20.0),
        Target(f"{IFACE}/get_timing_along_joint_path", "srv", GetTimingAlongJointPath, 30),
        Target(f"{IFACE}/move_along_joint_path", "srv", MoveAlongJointPath, 30),
        Target(f"{IFACE}/set_stop_conditions", "srv", SetStopConditions, 25),
        Target(f"{IFACE}/set_object_load", "srv", SetObjectLoad, 25),
        Target(f"{IFACE}/enable_servo_mode", "srv", EnableServoMode, 6),
        Target(f"{IFACE}/set_servo_target", "srv", SetServoTarget, 25),
        Target(f"{IFACE}/set_sensor_update_divisor", "srv", SetSensorUpdateDivisor, 25),
    ]


# services without request fields: called a few times, in the state they are in
EMPTY = {
    f"{SEL}/list_scenes": ListScenes,
    f"{SEL}/stop_simulator": StopSimulator,
    f"{IFACE}/get_estimated_external_force": GetEstimatedExternalForce,
    f"{IFACE}/request_next_object": RequestNextObject,
    f"{IFACE}/save_log": SaveLog,
    "/euroc_vision/reset": Trigger,
    "/euroc_observer/get_state": GetObserverState,
    "/euroc_observer/release_object": ReleaseObject,
}


class FuzzServicesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fuzz_services_check")
        cls.fz = Fuzzer()
        cls.report_pub = rospy.Publisher("/fuzz_services/report", String, queue_size=1, latch=True)
        cls.description_pub = rospy.Publisher(
            "/euroc/description", String, queue_size=1, latch=True
        )
        for t in framework_targets():
            if t.kind == "srv":
                rospy.wait_for_service(t.name, timeout=180)
        for name in (f"{SEL}/start_simulator", "/euroc_vision/reset", "/euroc_observer/get_state"):
            rospy.wait_for_service(name, timeout=180)

    # --- helpers -----------------------------------------------------------------------------
    def fuzz(self, target: Target, names=None, seed_offset=0, cancel=None, after=None):
        """``target.examples`` hypothesis-drawn requests (goals) to ``target``."""
        strategy = message_strategy(target.request_class, names or NAMES)
        fz = self.fz

        @seed(SEED + seed_offset)
        @settings(
            max_examples=target.examples,
            derandomize=True,
            database=None,
            deadline=None,
            phases=[Phase.explicit, Phase.generate],
            suppress_health_check=list(HealthCheck),
            print_blob=False,
        )
        @given(strategy)
        def run(req):
            if target.kind == "srv":
                fz.call(target.name, target.cls, req, target.bound, cancel=cancel)
            else:
                fz.goal(target.name, target.cls, req, target.bound)
            if after is not None:
                after()

        run()

    def empty(self, name, times=1):
        srv = EMPTY[name]
        bound = BOUND if name.startswith((SEL, IFACE)) else FRAMEWORK_BOUND
        return [self.fz.call(name, srv, srv._request_class(), bound) for _ in range(times)]

    def set_conditions(self, conditions):
        return rospy.ServiceProxy(f"{IFACE}/set_stop_conditions", SetStopConditions)(
            conditions=conditions
        )

    def cancel_path(self):
        """Stops a running path the way a caller does: a condition that holds at once."""
        with contextlib.suppress(rospy.ServiceException):
            self.set_conditions([ALWAYS])

    def tidy_interface(self):
        """After a fuzzed request of the interface: no path left running and no stop
        conditions (so that the next request meets an idle robot; the load, the servo
        mode and the divisors are set back once, after the interface's fuzzing)."""
        with contextlib.suppress(rospy.ServiceException):
            self.set_conditions([ALWAYS])
            self.set_conditions([])

    def start_scene(self):
        resp = rospy.ServiceProxy(f"{SEL}/start_simulator", StartSimulator)(
            user_id="fuzz", scene_name=SCENE
        )
        self.assertEqual(resp.error_message, "")
        self.description_pub.publish(String(data=resp.description_yaml))
        rospy.wait_for_service(f"{IFACE}/save_log", timeout=60)
        tel = wait_message(f"{IFACE}/telemetry", Telemetry, 60)
        self.assertIsNotNone(tel, "no telemetry after the scene started")
        return resp

    def capture(self):
        return rospy.ServiceProxy("/euroc_vision/capture", VisionCapture)(
            sensor="scene", update_map=True
        )

    # --- the test --------------------------------------------------------------------------
    def test_fuzz_services(self):
        t0 = time.monotonic()
        fz = self.fz
        self.before_scene()
        self.start_scene()
        # the first map (with it motion plans instead of waiting for one)
        deadline = time.monotonic() + 60
        while not self.capture().success and time.monotonic() < deadline:
            time.sleep(0.5)
        self.framework_phase()
        self.interface_phase()
        self.after_log_phase()
        self.after_stop_phase()
        self.start_scene()
        good = self.good_requests()
        alive = self.nodes_alive()
        report = f"fuzz_services: {time.monotonic() - t0:.0f} s wall\n{fz.table()}\n" + "\n".join(
            good + alive
        )
        failures = fz.failures()
        problems = failures + [g for g in good + alive if g.startswith("BAD")]
        self.publish_report("\n".join([report, *(f"FAILED {p}" for p in problems)]))
        if problems:
            self.fail(report + "\n" + "\n".join(problems))

    def publish_report(self, text: str):
        """The report into rostest's output: printed by the launch file's rostopic echo
        (latched, so that it arrives however late that node subscribed)."""
        print(text, flush=True)  # the node's own log
        self.report_pub.publish(String(data=text))
        deadline = time.monotonic() + 10.0
        while self.report_pub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # time to print before rostest ends the launch

    def before_scene(self):
        """Calls in the wrong order: no scene yet (no description, no telemetry, no
        clock). One request of each framework service and action, concurrently (the
        framework waits for its inputs a while before it refuses); the task selector's."""
        fz = self.fz
        self.empty(f"{SEL}/stop_simulator", 2)
        self.empty(f"{SEL}/list_scenes")
        real = set(SceneLibrary().names())  # none of them may start here
        names = dict(NAMES, scene_name=[n for n in NAMES["scene_name"] if n not in real])
        self.fuzz(Target(f"{SEL}/start_simulator", "srv", StartSimulator, 15), names)
        pose = PoseStamped(pose=Pose(position=Point(0.4, 0.0, 0.3), orientation=Quaternion(w=1)))
        op = ObjectPose(name="red_cube", pose=pose)
        calls = [
            ("/euroc_vision/capture", VisionCapture, {"sensor": "scene", "update_map": True}),
            ("/euroc_vision/locate", LocateObject, {"object_name": "red_cube", "sensor": "scene"}),
            ("/euroc_vision/clear_box", ClearMapBox, {"center": pose, "size": Vector3(1, 1, 1)}),
            ("/euroc_vision/fill_boxes", FillMapBoxes, {"centers": [pose], "sizes": [Vector3()]}),
            ("/euroc_vision/reset", Trigger, {}),
            ("/euroc_motion/compute_ik", ComputeIK, {"target": pose, "group": "arm"}),
            ("/euroc_motion/check_reachability", CheckReachability, {"poses": [pose.pose]}),
            ("/euroc_grasping/compute_grasps", ComputeGrasps, {"object_pose": op}),
            ("/euroc_observer/arm_stop_conditions", ArmStopConditions, {"phase": "approach"}),
            ("/euroc_observer/stop_now", StopNow, {"reason": "before the scene"}),
            ("/euroc_observer/get_state", GetObserverState, {}),
            ("/euroc_observer/check_grip", CheckGrip, {"object_name": "red_cube"}),
            ("/euroc_observer/release_object", ReleaseObject, {}),
            ("/euroc_observer/explain_stop", ExplainStop, {"stop_reason": "stop_condition 1"}),
        ]
        goals = [
            ("/euroc_motion/move_to_pose", MoveToPoseAction, {"target": pose}),
            ("/euroc_motion/move_to_joints", MoveToJointsAction, {"joint_names": ["transport"]}),
            ("/euroc_motion/move_linear", MoveLinearAction, {"target": pose}),
        ]
        threads = []
        for name, srv, kw in calls:
            req = srv._request_class(**kw)
            threads.append(threading.Thread(target=fz.call, args=(name, srv, req, BEFORE_BOUND)))
        for name, action, kw in goals:
            g = goal_of(action, **kw)
            threads.append(threading.Thread(target=fz.goal, args=(name, action, g, BEFORE_BOUND)))
        for th in threads:
            th.start()
        for th in threads:
            th.join(120)

    def framework_phase(self):
        for i, target in enumerate(framework_targets()):
            self.fuzz(target, seed_offset=i)
        self.empty("/euroc_observer/get_state", 2)
        self.empty("/euroc_observer/release_object", 2)
        self.empty("/euroc_vision/reset", 1)
        self.capture()

    def interface_phase(self):
        fz = self.fz
        self.empty(f"{SEL}/list_scenes")
        self.fuzz(Target(f"{SEL}/start_simulator", "srv", StartSimulator, 5))  # one runs now
        tidy = self.tidy_interface
        for i, target in enumerate(interface_targets(), start=100):
            if target.name.endswith("set_servo_target"):
                servo = rospy.ServiceProxy(f"{IFACE}/enable_servo_mode", EnableServoMode)
                servo(servo_mode_active=True)
                self.fuzz(target, seed_offset=i)
                servo(servo_mode_active=False)
                continue
            cancel = self.cancel_path if target.name.endswith("move_along_joint_path") else None
            self.fuzz(target, seed_offset=i, cancel=cancel, after=tidy)
        self.empty(f"{IFACE}/get_estimated_external_force", 2)
        self.empty(f"{IFACE}/request_next_object", 2)
        # the state the fuzzing left: idle, no load, divisors back, servo off
        rospy.ServiceProxy(f"{IFACE}/enable_servo_mode", EnableServoMode)(servo_mode_active=False)
        rospy.ServiceProxy(f"{IFACE}/set_object_load", SetObjectLoad)(mass=0.0)
        divisor = rospy.ServiceProxy(f"{IFACE}/set_sensor_update_divisor", SetSensorUpdateDivisor)
        for cam in ("scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam"):
            divisor(sensor_name=cam, update_divisor=robot.CAMERA_UPDATE_DIVISOR)
        tidy()
        fz.call(
            f"{IFACE}/move_along_joint_path",
            MoveAlongJointPath,
            MoveAlongJointPath._request_class(
                joint_names=["gripper"], path=[Configuration([0.03])]
            ),
            BOUND,
            cancel=self.cancel_path,
        )

    def after_log_phase(self):
        """save_log ends the run: the second is refused, so are motions afterwards."""
        fz = self.fz
        self.empty(f"{IFACE}/save_log", 2)
        for i, target in enumerate(interface_targets()[:4], start=200):
            self.fuzz(Target(target.name, "srv", target.cls, 4, target.bound), seed_offset=i)
        self.fuzz(
            Target("/euroc_motion/move_to_joints", "action", MoveToJointsAction, 4), seed_offset=210
        )
        fz.goal(
            "/euroc_motion/move_to_joints",
            MoveToJointsAction,
            goal_of(MoveToJointsAction, joint_names=["gripper"], positions=[0.02]),
            30.0,
        )

    def after_stop_phase(self):
        """stop_simulator, then calls: the interface is gone; the framework answers
        without it (its last telemetry, no clock)."""
        fz = self.fz
        outcome, resp = self.empty(f"{SEL}/stop_simulator")[0]
        self.assertEqual((outcome, resp.error_message), ("ok", ""))
        self.empty(f"{SEL}/stop_simulator")
        with self.assertRaises(rospy.ROSException):
            rospy.wait_for_service(f"{IFACE}/save_log", timeout=3)
        pose = PoseStamped(pose=Pose(position=Point(0.4, 0.0, 0.3), orientation=Quaternion(w=1)))
        calls = [
            ("/euroc_vision/locate", LocateObject, {"object_name": "red_cube", "sensor": "scene"}),
            ("/euroc_motion/compute_ik", ComputeIK, {"target": pose, "group": "arm"}),
            ("/euroc_observer/arm_stop_conditions", ArmStopConditions, {"phase": "grasp"}),
            ("/euroc_observer/stop_now", StopNow, {"reason": "after the scene"}),
            ("/euroc_observer/check_grip", CheckGrip, {"object_name": "red_cube"}),
            ("/euroc_observer/release_object", ReleaseObject, {}),
        ]
        threads = [
            threading.Thread(target=fz.call, args=(n, s, s._request_class(**kw), 30.0))
            for n, s, kw in calls
        ]
        goal = goal_of(MoveToJointsAction, joint_names=["gripper"], positions=[0.02])
        threads.append(
            threading.Thread(
                target=fz.goal, args=("/euroc_motion/move_to_joints", MoveToJointsAction, goal)
            )
        )
        for th in threads:
            th.start()
        for th in threads:
            th.join(120)

    # --- afterwards: alive, and right --------------------------------------------------------
    def good_requests(self) -> list[str]:
        """One known-good request per node, on the scene started again (each bounded):
        'good ...' or 'BAD ...' lines."""
        out = []

        def ask(label, fn, judge, bound=60.0):
            th, box = bounded(fn, bound)
            if th.is_alive():
                out.append(f"BAD {label}: no answer in {bound:g} s")
                return None
            if "exc" in box:
                out.append(f"BAD {label}: {box['exc']!r}")
                return None
            ok, detail = judge(box["value"])
            out.append(f"{'good' if ok else 'BAD'} {label}: {detail}")
            return box["value"]

        def srv(name, cls, **kw):
            return lambda: rospy.ServiceProxy(name, cls)(**kw)

        ask(
            "list_scenes",
            srv(f"{SEL}/list_scenes", ListScenes),
            lambda r: (len(r.scenes) == 30, f"{len(r.scenes)} scenes"),
        )
        fk = ask(
            "get_forward_kinematics(home)",
            srv(f"{IFACE}/get_forward_kinematics", GetForwardKinematics, configuration=HOME_Q),
            lambda r: (
                r.error_message == "" and abs(r.ee_frame.position.z - HOME_TCP_Z) < 1e-3,
                f"tcp z {r.ee_frame.position.z:.4f} {r.error_message}",
            ),
        )
        # the scene cameras onto the table (as a scan's first view), then a view of it
        ask(
            "move_along_joint_path(cam_pan, cam_tilt)",
            srv(
                f"{IFACE}/move_along_joint_path",
                MoveAlongJointPath,
                joint_names=["cam_pan", "cam_tilt"],
                path=[Configuration(q=[0.0, 0.85])],
            ),
            lambda r: ("path finished" in r.stop_reason, r.stop_reason or r.error_message),
        )
        time.sleep(1.0)  # the pan-tilt settles (a capture refuses a moving camera)
        ask(
            "vision capture(scene)",
            srv("/euroc_vision/capture", VisionCapture, sensor="scene", update_map=True),
            lambda r: (r.success, r.error_message or " ".join(r.color_counts)),
        )
        loc = ask(
            "vision locate(red_cube)",
            srv("/euroc_vision/locate", LocateObject, object_name="red_cube", sensor="scene"),
            lambda r: (r.object.status == ObjectPose.FOUND, r.error_message or r.message),
        )
        if fk is not None:
            target = PoseStamped(pose=fk.ee_frame)
            target.header.frame_id = "lwr_base"
            ask(
                "motion compute_ik(home pose)",
                srv("/euroc_motion/compute_ik", ComputeIK, target=target, group="arm"),
                lambda r: (r.n_solutions >= 1, r.error_message or r.reason or "solved"),
            )
        # a client made now (as a state machine started after the restart would): it
        # must find the server, whose status came on the simulated clock that restarted
        fresh = actionlib.SimpleActionClient("/euroc_motion/move_to_joints", MoveToJointsAction)
        ask(
            "motion move_to_joints server found by a new client",
            lambda: fresh.wait_for_server(rospy.Duration(20.0)),
            lambda found: (found, "found" if found else "not found in 20 s"),
            bound=40.0,
        )

        def gripper_goal():
            fresh.send_goal(goal_of(MoveToJointsAction, joint_names=["gripper"], positions=[0.05]))
            return fresh.get_result() if wait_done(fresh, 50.0) else None

        ask(
            "motion move_to_joints(gripper)",
            gripper_goal,
            lambda r: (
                r is not None and r.status == r.SUCCEEDED,
                "no result" if r is None else r.message or "succeeded",
            ),
        )
        op = loc.object if loc is not None and loc.object.status == ObjectPose.FOUND else None
        if op is None:  # the true start pose (the scene's file: a test may read it)
            op = ObjectPose(name="red_cube", status=ObjectPose.FOUND)
            op.pose.header.frame_id = "world"
            op.pose.pose = to_pose_msg(
                pose_to_matrix(SceneLibrary().load(SCENE).start_pose("red_cube")), Pose
            )
        ask(
            "grasping compute_grasps(red_cube)",
            srv(
                "/euroc_grasping/compute_grasps",
                ComputeGrasps,
                object_name="red_cube",
                object_pose=op,
                skip_reachability=True,
            ),
            lambda r: (
                r.error_message == "" and len(r.grasps) > 0,
                f"{len(r.grasps)} grasps {r.error_message}",
            ),
        )
        ask(
            "observer arm_stop_conditions(free_motion, 0)",
            srv(
                "/euroc_observer/arm_stop_conditions",
                ArmStopConditions,
                phase="free_motion",
                relaxation_level=0,
            ),
            lambda r: (
                r.error_message == "" and len(r.armed) == len(ARM),
                f"{len(r.armed)} armed {r.error_message}",
            ),
        )
        ask(
            "observer get_state",
            srv("/euroc_observer/get_state", GetObserverState),
            lambda r: (r.armed_phase == "free_motion", f"armed {r.armed_phase!r}"),
        )
        return out

    def nodes_alive(self) -> list[str]:
        out = []
        for node in NODES:
            ok = rosnode.rosnode_ping(node, max_count=1, verbose=False)
            out.append(f"{'good' if ok else 'BAD'} rosnode ping {node}")
        return out


def goal_of(action, **fields):
    """A goal message of an action class."""
    return type(action().action_goal.goal)(**fields)


def wait_message(topic, cls, timeout):
    """The next message on ``topic`` within ``timeout`` wall s, or None."""
    got = threading.Event()
    box = {}

    def cb(msg):
        box["msg"] = msg
        got.set()

    sub = rospy.Subscriber(topic, cls, cb, queue_size=1)
    got.wait(timeout)
    sub.unregister()
    return box.get("msg")


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "fuzz_services", FuzzServicesTest)
