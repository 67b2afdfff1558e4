"""ROS wiring of the state observer (node `euroc_observer`, script nodes/observer).

The only caller of /euroc_interface_node/set_stop_conditions. See README.md for the
interface; the decisions live in `stop_conditions` and `grip_check`.
"""

from __future__ import annotations

import collections
import threading

import numpy as np
import rospy
from geometry_msgs.msg import Pose, Vector3
from std_msgs.msg import String

from euroc_c2_msgs.msg import StopCondition, Telemetry
from euroc_c2_msgs.srv import GetEstimatedExternalForce, SetObjectLoad, SetStopConditions
from euroc_common.clock import sleep_sim
from euroc_common.params import node_params
from euroc_common.retry import send_again_if_refused
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_description.poses import msg_to_matrix
from euroc_msgs.msg import GripState, ObserverEvent
from euroc_msgs.srv import (
    ArmStopConditions,
    ArmStopConditionsResponse,
    CheckGrip,
    CheckGripResponse,
    ExplainStop,
    ExplainStopResponse,
    GetObserverState,
    GetObserverStateResponse,
    ReleaseObject,
    ReleaseObjectResponse,
    StopNow,
    StopNowResponse,
)
from euroc_observer import grip_check, stop_conditions
from euroc_observer.stop_conditions import JOINT_TORQUE, ConditionBook, ConditionError

ARM_IDX = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]
GRIPPER_IDX = robot.JOINT_INDEX[robot.GRIPPER_JOINT]
REST_VELOCITY = 1e-3  # rad/s or m/s of the commanded axes and arm joints: at rest
# The most force samples one grip check takes (10 s of simulated time at the default
# period); a request for more is refused instead of sampling for hours.
MAX_GRIP_SAMPLES = 500
# Phases during which a held object is watched for loss (touch-down on approach and place
# takes the load off on purpose).
WATCH_PHASES = (
    "",
    stop_conditions.FREE_MOTION,
    stop_conditions.TRANSPORT,
    stop_conditions.GRASP,
    stop_conditions.STOP_NOW,
)


class _Refused(Exception):
    """A request the observer answers with this message in error_message."""


class Observer:
    def __init__(self):
        p = node_params("euroc_observer", "observer")
        self.iface = p["interface_ns"].rstrip("/")
        self.samples = p["samples"]
        self.sample_period = p["sample_period"]
        self.history = p["history"]
        self.settle_timeout = p["stop_settle_timeout"]
        self.call_timeout = p["service_timeout"]
        self.grip_cfg = grip_check.GripConfig(
            stall_margin=p["stall_margin"],
            min_mass=p["min_mass"],
            close_margin=p["close_margin"],
            vanish_fraction=p["vanish_fraction"],
            partial_fraction=p["partial_fraction"],
            samples=p["loss_samples"],
        )
        # A grip check right after a scene start may come while the description is still
        # being parsed: it waits up to this long for one (then "no task description").
        self.description_wait = p["description_wait"]
        self.described = threading.Event()
        self.lock = threading.Lock()  # guards the state below (copied out by readers)
        self.send_lock = threading.Lock()  # serialises set_stop_conditions
        self.book = ConditionBook()
        self.armed_phase = ""
        self.level = 0
        self.events = collections.deque(maxlen=self.history)
        self.grip = self._grip_msg(grip_check.EMPTY, "", None, 0.0)
        self.telemetry = None
        self.recent = collections.deque(maxlen=5)
        self.description = None
        self.model = None
        self.watcher = None
        self.load_mass = 0.0
        self.moving = False
        self.segment = 0
        self.generation = 0  # counts armings
        self.reported = (-1, -1)  # (generation, segment) of the last event
        self.stop_now_segment = -1

        self.event_pub = rospy.Publisher("/euroc_observer/events", ObserverEvent, queue_size=20)
        self.grip_pub = rospy.Publisher("/euroc_observer/grip", GripState, queue_size=1, latch=True)
        self.grip_pub.publish(self.grip)
        rospy.Subscriber(
            p["description_topic"],
            String,
            self._on_description,
            queue_size=1,
        )
        rospy.Subscriber(
            f"{self.iface}/telemetry", Telemetry, self._on_telemetry, queue_size=5, tcp_nodelay=True
        )
        services = (
            ("arm_stop_conditions", ArmStopConditions, self._arm),
            ("stop_now", StopNow, self._stop_now),
            ("get_state", GetObserverState, self._get_state),
            ("check_grip", CheckGrip, self._check_grip),
            ("release_object", ReleaseObject, self._release),
            ("explain_stop", ExplainStop, self._explain),
        )
        self.servers = []
        for name, srv, cb in services:
            self.servers.append(rospy.Service(f"~{name}", srv, cb))

    # ------------------------------------------------------------------ helpers
    def _grip_msg(self, state, name, object_in_tcp, mass):
        m = GripState(state=state, object_name=name, estimated_mass=float(mass))
        m.header.stamp = rospy.Time.now()
        m.header.frame_id = "tcp"
        m.object_in_tcp = object_in_tcp if object_in_tcp is not None else Pose()
        if object_in_tcp is None:
            m.object_in_tcp.orientation.w = 1.0
        return m

    def _publish_grip(self, msg):
        with self.lock:
            self.grip = msg
        self.grip_pub.publish(msg)

    def _proxy(self, name, srv):
        """A call of the interface's service ``name``; a request it refuses is sent again
        (euroc_common.retry: it was not carried out)."""
        full = f"{self.iface}/{name}"
        rospy.wait_for_service(full, timeout=self.call_timeout)
        proxy = rospy.ServiceProxy(full, srv)

        def call(**kwargs):
            return send_again_if_refused(
                lambda: proxy(**kwargs), full, log=rospy.logwarn, errors=(rospy.ServiceException,)
            )

        return call

    def _send(self, conditions, failed="set_stop_conditions failed"):
        """Sets the conditions on the interface node; the error message ("" when set),
        prefixed by ``failed`` when the call itself fails."""
        try:
            return self._call_set(conditions)
        except (rospy.ROSException, rospy.ServiceException) as exc:
            return f"{failed}: {exc}"

    def _call_set(self, conditions):
        msgs = []
        for c in conditions:
            m = StopCondition(
                condition_type=c.condition_type,
                joint_name=c.joint_name,
                condition_operator=c.operator,
                threshold=float(c.threshold),
            )
            m.force_direction = Vector3(*c.direction)
            msgs.append(m)
        resp = self._proxy("set_stop_conditions", SetStopConditions)(conditions=msgs)
        return resp.error_message

    def _kinematics(self, q12):
        """(R_world_tcp, J_world 6x7) from the model, or None without a description."""
        with self.lock:
            model = self.model
        if model is None:
            return None
        q = np.asarray(q12, float)
        F = model.forward(q)
        J = model.arm_jacobian(q[ARM_IDX])
        Rb = F["lwr_base"][:3, :3]
        return F["tcp"][:3, :3], np.vstack([Rb @ J[:3], Rb @ J[3:]])

    def _world_force_from_telemetry(self, t):
        kin = self._kinematics(t.measured.position)
        if kin is None:
            return None
        R, J = kin
        f_tcp = grip_check.tcp_force_from_torques(
            J, np.asarray(t.measured.external_torque)[ARM_IDX], R
        )
        return R @ f_tcp

    def _condition_values(self, t, conditions):
        ext = np.asarray(t.measured.external_torque, float)
        force = None
        out = []
        for c in conditions:
            if c.condition_type == JOINT_TORQUE:
                out.append(float(ext[robot.JOINT_INDEX[c.joint_name]]))
            else:
                if force is None:
                    f = self._world_force_from_telemetry(t)
                    force = float(np.linalg.norm(f)) if f is not None else float("nan")
                out.append(force)
        return out

    def _event(self, index, cond, phase, level, value, note=""):
        e = ObserverEvent(
            condition_index=int(index),
            condition_type=cond.condition_type,
            joint_name=cond.joint_name,
            meaning=cond.meaning + note,
            phase=phase,
            relaxation_level=int(level),
            value=float(value),
            threshold=float(cond.threshold),
        )
        e.header.stamp = rospy.Time.now()
        with self.lock:
            self.events.append(e)
        self.event_pub.publish(e)
        rospy.loginfo(
            "[observer] stop condition %d fired: %s (value %.3g)", index, e.meaning, value
        )
        return e

    # ------------------------------------------------------------------ callbacks
    def _on_description(self, msg):
        try:
            d = TaskDescription.from_yaml(msg.data, source="/euroc/description")
            model = build_model(d)
        except Exception as exc:  # noqa: BLE001 - a bad description must not end the observer
            rospy.logerr("[observer] description not usable: %s", exc)
            return
        with self.lock:
            self.description, self.model = d, model
        self.described.set()

    def _on_telemetry(self, t):
        if (
            len(t.commanded.velocity) != robot.N_JOINTS
            or len(t.measured.position) != robot.N_JOINTS
        ):
            rospy.logwarn_throttle(5.0, "[observer] telemetry with wrong array sizes ignored")
            return
        moving = bool(np.any(np.abs(np.asarray(t.commanded.velocity)[: GRIPPER_IDX + 1]) > 1e-6))
        with self.lock:
            self.telemetry = t
            self.recent.append(t)
            started = moving and not self.moving
            self.moving = moving
            if started:
                self.segment += 1
            segment = self.segment
            conds = list(self.book.armed)
            phase, level = self.book.phase, self.book.level
            key = (self.generation, segment)
            reported = self.reported == key or self.stop_now_segment == segment
            watcher = self.watcher
            armed_phase = self.armed_phase
            recent = list(self.recent)
        if conds and not reported:
            best = None
            for sample in recent[-3:]:
                vals = self._condition_values(sample, conds)
                for i, (c, v) in enumerate(zip(conds, vals, strict=True)):
                    ratio = abs(v) / c.threshold if c.threshold > 0 else 0.0
                    if ratio >= 1.0 and (best is None or i < best[0]):
                        best = (i, v)
            if best is not None:
                with self.lock:
                    self.reported = key
                self._event(best[0], conds[best[0]], phase, level, best[1])
        if watcher is not None and armed_phase in WATCH_PHASES:
            # the load is judged at rest only: while the arm accelerates, the held object's
            # inertia and the tracking error read as forces the static load model lacks
            moving = any(abs(v) > REST_VELOCITY for v in t.commanded.velocity[:9])
            fz = None if moving else self._world_force_from_telemetry(t)
            reason = watcher.update(
                t.measured.position[GRIPPER_IDX],
                t.commanded.position[GRIPPER_IDX],
                None if fz is None else float(fz[2]),
            )
            if reason:
                self._lost(reason)

    def _lost(self, reason):
        with self.lock:
            if self.watcher is None:
                return
            self.watcher = None
            name, pose = self.grip.object_name, self.grip.object_in_tcp
        rospy.logwarn("[observer] object %s lost: %s", name, reason)
        self._publish_grip(self._grip_msg(grip_check.LOST, name, pose, 0.0))
        threading.Thread(target=self._clear_load, daemon=True).start()

    def _clear_load(self):
        try:
            self._proxy("set_object_load", SetObjectLoad)(mass=0.0, center_of_gravity=Vector3())
            with self.lock:
                self.load_mass = 0.0
        except (rospy.ROSException, rospy.ServiceException) as exc:
            rospy.logerr("[observer] set_object_load(0) failed: %s", exc)

    # ------------------------------------------------------------------ services
    def _arm(self, req):
        resp = ArmStopConditionsResponse()
        try:
            resp.max_relaxation_level = stop_conditions.max_level(req.phase)
        except ConditionError as exc:
            resp.error_message = str(exc)
            return resp
        if req.relaxation_level > resp.max_relaxation_level:
            resp.abort_recommended = True
            return resp
        with self.send_lock:
            with self.lock:
                t = self.telemetry
            trial = ConditionBook()
            plain = stop_conditions.phase_conditions(req.phase, req.relaxation_level)
            present = None if t is None else self._condition_values(t, plain)
            conds = trial.arm(req.phase, req.relaxation_level, present=present)
            err = self._send(conds)
            if err:
                resp.error_message = err
                return resp
            with self.lock:
                self.book = trial
                self.generation += 1
                self.recent.clear()
                self.armed_phase, self.level = req.phase, int(req.relaxation_level)
        resp.armed = [c.describe() for c in conds]
        for c in conds:
            if "not watched" in c.meaning:
                rospy.loginfo("[observer] %s", c.describe())
        rospy.logdebug("[observer] armed %s level %d", req.phase, req.relaxation_level)
        return resp

    def _stop_now(self, req):
        resp = StopNowResponse()
        with self.send_lock:
            with self.lock:
                book = self.book
                segment = self.segment
                self.stop_now_segment = segment
                t0 = self.telemetry
            conds = book.stop_now(req.reason)
            err = self._send(conds)
            if err:
                resp.error_message = err
                return resp
            with self.lock:
                self.armed_phase = stop_conditions.STOP_NOW
            self._event(
                len(conds) - 1,
                conds[-1],
                stop_conditions.STOP_NOW,
                book.level,
                0.0 if t0 is None else float(t0.measured.external_torque[ARM_IDX[0]]),
            )
            # Wait (sim time, bounded) until the commanded motion stopped, then restore.
            deadline = rospy.get_time() + self.settle_timeout
            while not rospy.is_shutdown() and rospy.get_time() < deadline:
                with self.lock:
                    moving = self.moving
                if not moving or not sleep_sim(0.01, rospy.get_time, stop=rospy.is_shutdown):
                    break
            err = self._send(book.armed, failed="restoring the armed conditions failed")
            with self.lock:
                self.armed_phase = book.phase
            resp.error_message = err
        return resp

    def _get_state(self, _req):
        with self.lock:
            return GetObserverStateResponse(
                grip=self.grip,
                armed_phase=self.armed_phase,
                relaxation_level=self.level,
                last_events=list(self.events),
            )

    def _explain(self, req):
        resp = ExplainStopResponse()
        index = stop_conditions.parse_stop_reason(req.stop_reason)
        if index is None:
            return resp
        resp.by_condition = True
        with self.lock:
            found = self.book.explain(index)
            events = list(self.events)
            t = self.telemetry
        for e in reversed(events):
            if e.condition_index == index and found and e.phase == found[1]:
                resp.event = e
                return resp
        if found is None:
            resp.error_message = f"condition {index} was never armed"
            return resp
        cond, phase, level = found
        value = self._condition_values(t, [cond])[0] if t is not None else float("nan")
        resp.event = self._event(index, cond, phase, level, value)
        return resp

    def _check_grip(self, req):
        """The grip check service: the request validated, the external force sampled, the
        verdict of `grip_check.classify`, and on GRIPPED the load declared and watched."""
        resp = CheckGripResponse()
        try:
            samples = int(req.samples) or self.samples
            if samples > MAX_GRIP_SAMPLES:
                raise _Refused(f"samples: at most {MAX_GRIP_SAMPLES} per grip check, not {samples}")
            obj, T_obj_in_tcp = self._grip_request(req)
            resp.expected_mass = obj.mass
            forces = self._sample_forces(samples)
        except _Refused as exc:
            resp.error_message = str(exc)
            return resp
        resp.force_world = Vector3(*[float(v) for v in np.mean(forces, axis=0)])
        with self.lock:
            t = self.telemetry
        resp.measured_opening = float(t.measured.position[GRIPPER_IDX])
        resp.commanded_opening = float(t.commanded.position[GRIPPER_IDX])
        verdict = grip_check.classify(
            resp.measured_opening,
            resp.commanded_opening,
            grip_check.mass_from_forces(forces),
            self.grip_cfg,
            obj.mass,
        )
        resp.state, resp.reason = verdict.state, verdict.reason
        resp.estimated_mass = verdict.mass
        if verdict.state != grip_check.GRIPPED:
            self._publish_grip(self._grip_msg(grip_check.EMPTY, "", None, 0.0))
        else:
            try:
                self._declare_load(
                    verdict.mass, T_obj_in_tcp[:3, :3] @ obj.center_of_mass + T_obj_in_tcp[:3, 3]
                )
            except _Refused as exc:
                resp.error_message = str(exc)
                return resp
            with self.lock:
                self.watcher = grip_check.LossWatcher(
                    resp.measured_opening, verdict.mass, self.grip_cfg
                )
            self._publish_grip(
                self._grip_msg(grip_check.GRIPPED, req.object_name, req.object_in_tcp, verdict.mass)
            )
        rospy.loginfo("[observer] grip check %s: %s", req.object_name, verdict.reason)
        return resp

    def _grip_request(self, req):
        """(the described object, object_in_tcp as a matrix); _Refused with the reason."""
        self.described.wait(self.description_wait)
        with self.lock:
            d = self.description
        if d is None:
            raise _Refused("no task description received yet on /euroc/description")
        if req.object_name not in d.objects:
            raise _Refused(f"unknown object {req.object_name!r}")
        try:
            return d.objects[req.object_name], msg_to_matrix(req.object_in_tcp)
        except Exception as exc:  # noqa: BLE001 - a malformed pose is answered, not raised
            raise _Refused(f"object_in_tcp: {exc}") from exc

    def _sample_forces(self, n: int) -> list:
        """n external forces in world axes, ``sample_period`` apart, with any declared load
        cleared first (a grip check weighs the object itself); _Refused with the reason."""
        with self.lock:
            had_load = self.load_mass > 0
            self.watcher = None
        try:
            if had_load:
                self._proxy("set_object_load", SetObjectLoad)(mass=0.0, center_of_gravity=Vector3())
                with self.lock:
                    self.load_mass = 0.0
                self._pause()
            force_srv = self._proxy("get_estimated_external_force", GetEstimatedExternalForce)
            forces = []
            for _ in range(n):
                r = force_srv()
                if r.error_message:
                    raise _Refused(f"get_estimated_external_force: {r.error_message}")
                with self.lock:
                    t = self.telemetry
                kin = None if t is None else self._kinematics(t.measured.position)
                if kin is None:
                    raise _Refused("no telemetry or robot model yet")
                f = r.external_force.force
                forces.append(grip_check.world_force([f.x, f.y, f.z], kin[0]))
                self._pause()
        except (rospy.ROSException, rospy.ServiceException) as exc:
            raise _Refused(f"interface not answering: {exc}") from exc
        return forces

    def _pause(self) -> None:
        """One sample period of simulated time; _Refused if the clock stops meanwhile."""
        if not sleep_sim(self.sample_period, rospy.get_time, stop=rospy.is_shutdown):
            raise _Refused("the simulated clock stopped while sampling the forces")

    def _declare_load(self, mass: float, cog) -> None:
        """set_object_load(mass, centre of gravity in the TCP frame); a centre more than
        0.5 m off the TCP is a wrong pose and declared at the TCP. _Refused on failure."""
        if np.linalg.norm(cog) > 0.5:
            cog = np.zeros(3)
        try:
            r = self._proxy("set_object_load", SetObjectLoad)(
                mass=float(mass), center_of_gravity=Vector3(*[float(v) for v in cog])
            )
        except (rospy.ROSException, rospy.ServiceException) as exc:
            raise _Refused(f"set_object_load failed: {exc}") from exc
        if r.error_message:
            raise _Refused(f"set_object_load: {r.error_message}")
        with self.lock:
            self.load_mass = float(mass)

    def _release(self, _req):
        resp = ReleaseObjectResponse()
        with self.lock:
            resp.object_name = self.grip.object_name
            self.watcher = None
        try:
            r = self._proxy("set_object_load", SetObjectLoad)(mass=0.0, center_of_gravity=Vector3())
            resp.error_message = r.error_message
            with self.lock:
                self.load_mass = 0.0
        except (rospy.ROSException, rospy.ServiceException) as exc:
            resp.error_message = f"set_object_load failed: {exc}"
        self._publish_grip(self._grip_msg(grip_check.EMPTY, "", None, 0.0))
        return resp


def main():
    rospy.init_node("euroc_observer")
    Observer()
    rospy.loginfo("[observer] ready")
    rospy.spin()
