"""ROS layer of `/euroc_interface_node`: wires a `Simulation` to the challenge interface.

The node reads its scene and settings as JSON from standard input (the task selector
writes them), runs the physics in its own thread paced by the real-time factor, and
publishes `/clock`, `telemetry` and `lwr_base_to_tcp`. It keeps its own time: it
publishes `/clock` and so never waits on it. Every service call goes through
`Simulation.serve` (the fault schedule's refusals and late answers) and every camera frame
through `Simulation.stream_live` (its dropouts); nothing of the schedule is published or
logged here: the host's log (save_log) alone records it.
"""

from __future__ import annotations

import functools
import json
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rospy
import yaml
from geometry_msgs.msg import PoseStamped, Vector3, Wrench
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from euroc_c2_msgs.msg import (
    CommandedTelemetry,
    Configuration,
    MeasuredTelemetry,
    Telemetry,
)
from euroc_c2_msgs.srv import (
    EnableServoMode,
    EnableServoModeResponse,
    GetEstimatedExternalForce,
    GetEstimatedExternalForceResponse,
    GetForwardKinematics,
    GetForwardKinematicsResponse,
    GetTimingAlongJointPath,
    GetTimingAlongJointPathResponse,
    MoveAlongJointPath,
    MoveAlongJointPathResponse,
    RequestNextObject,
    RequestNextObjectResponse,
    SaveLog,
    SaveLogResponse,
    SearchIkSolution,
    SearchIkSolutionResponse,
    SetObjectLoad,
    SetObjectLoadResponse,
    SetSensorUpdateDivisor,
    SetSensorUpdateDivisorResponse,
    SetServoTarget,
    SetServoTargetResponse,
    SetStopConditions,
    SetStopConditionsResponse,
)
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_sim import evaluation, faults
from euroc_sim.errors import SimError
from euroc_sim.ros_util import guarded, matrix_to_pose_msg, pose_msg_to_matrix
from euroc_sim.scenes import Scene
from euroc_sim.simulation import STOP_REASON_AT_TARGET, STOP_REASON_FINISHED, Simulation

STEPS_PER_CHUNK = 5  # physics steps between two looks at the clock (5 ms)
CLOCK_PERIOD = 0.005  # s of simulation time between /clock messages
TELEMETRY_PERIOD = 0.01  # s of simulation time between telemetry messages (100 Hz)
IDLE_FACTOR = 1.0  # pace of an idle world when running "as fast as possible"


class Pacer:
    """Keeps simulation time at `factor` x wall time (0: as fast as possible)."""

    def __init__(self, factor: float):
        self.factor = factor
        self._anchor: tuple[float, float, float] | None = None

    def wait(self, sim_time: float, idle: bool) -> None:
        factor = self.factor if self.factor > 0 else (IDLE_FACTOR if idle else 0.0)
        now = time.monotonic()
        if factor <= 0:
            self._anchor = None
            return
        if self._anchor is None or self._anchor[2] != factor:
            self._anchor = (now, sim_time, factor)
            return
        wall0, sim0, _ = self._anchor
        ahead = (sim_time - sim0) / factor - (now - wall0)
        if ahead > 0:
            time.sleep(min(ahead, 0.05))
        elif ahead < -0.5:  # the machine cannot keep up: do not try to catch up later
            self._anchor = (now, sim_time, factor)


class InterfaceNode:
    def __init__(self, config: dict):
        scene_cfg = config["scene"]
        public = scene_cfg["public"]
        self.scene = Scene(
            name=scene_cfg["name"],
            path=Path(scene_cfg["path"]),
            public=public,
            internal=scene_cfg["internal"],
            description=TaskDescription.from_dict(public, scene_cfg["name"]),
            public_yaml="",
        )
        schedule = config.get("faults")
        if schedule:
            schedule = faults.parse_schedule(schedule["data"], schedule["file"], self.scene)
        self.sim = Simulation(
            self.scene,
            seed=config.get("seed", 0),
            calibration_errors=config.get("calibration_errors", True),
            log_dir=config.get("log_dir", "."),
            faults=schedule or None,
        )
        self.pacer = Pacer(float(config.get("real_time_factor", 1.0)))
        self._stop = threading.Event()
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
        self.telemetry_pub = rospy.Publisher("~telemetry", Telemetry, queue_size=10)
        self.tcp_pub = rospy.Publisher("~lwr_base_to_tcp", PoseStamped, queue_size=10)
        self._services = [
            rospy.Service(name, srv, guarded(self._served(name, handler), response))
            for name, srv, handler, response in self._service_table()
        ]
        self.streams = {
            name: (
                rospy.Publisher(f"~cameras/{name}", Image, queue_size=2),
                rospy.Publisher(f"~cameras/{name}/camera_info", CameraInfo, queue_size=2),
            )
            for name in self.sim.camera_models
        }
        self.next_frame = dict.fromkeys(self.streams, 0.0)
        if config.get("evaluation", False):
            from euroc_sim.srv import GetWorldState, GetWorldStateResponse

            self._services.append(
                rospy.Service(
                    "/euroc_sim_eval/world_state",
                    GetWorldState,
                    guarded(self.world_state, GetWorldStateResponse),
                )
            )
            rospy.logwarn("evaluation mode: /euroc_sim_eval/world_state offers the ground truth")
        self.recorder = None
        if config.get("evaluation", False) and config.get("record_dir"):
            self.recorder = evaluation.Recorder(
                self.sim, config["record_dir"], config.get("record_period", 1.0)
            )
        self.thread = threading.Thread(target=self._run, name="physics", daemon=True)

    def _service_table(self) -> list[tuple]:
        """(name, service type, handler, response type) of every interface service."""
        return [
            (
                "~move_along_joint_path",
                MoveAlongJointPath,
                self.move_along_joint_path,
                MoveAlongJointPathResponse,
            ),
            (
                "~get_timing_along_joint_path",
                GetTimingAlongJointPath,
                self.get_timing,
                GetTimingAlongJointPathResponse,
            ),
            (
                "~get_forward_kinematics",
                GetForwardKinematics,
                self.get_fk,
                GetForwardKinematicsResponse,
            ),
            ("~search_ik_solution", SearchIkSolution, self.search_ik, SearchIkSolutionResponse),
            ("~save_log", SaveLog, self.save_log, SaveLogResponse),
            (
                "~set_stop_conditions",
                SetStopConditions,
                self.set_stop_conditions,
                SetStopConditionsResponse,
            ),
            (
                "~get_estimated_external_force",
                GetEstimatedExternalForce,
                self.get_external_force,
                GetEstimatedExternalForceResponse,
            ),
            ("~set_object_load", SetObjectLoad, self.set_object_load, SetObjectLoadResponse),
            (
                "~enable_servo_mode",
                EnableServoMode,
                self.enable_servo_mode,
                EnableServoModeResponse,
            ),
            ("~set_servo_target", SetServoTarget, self.set_servo_target, SetServoTargetResponse),
            (
                "~set_sensor_update_divisor",
                SetSensorUpdateDivisor,
                self.set_divisor,
                SetSensorUpdateDivisorResponse,
            ),
            (
                "~request_next_object",
                RequestNextObject,
                self.request_next_object,
                RequestNextObjectResponse,
            ),
        ]

    def _served(self, name: str, handler):
        """The handler of service ``name`` through `Simulation.serve`."""
        service = name.lstrip("~")

        @functools.wraps(handler)
        def wrapper(req):
            return self.sim.serve(service, lambda: handler(req))

        return wrapper

    # --- physics loop ------------------------------------------------------------------
    def start(self) -> None:
        self.thread.start()

    def _run(self) -> None:
        next_clock = 0.0
        next_telemetry = 0.0
        try:
            while not self._stop.is_set() and not rospy.is_shutdown():
                self.sim.advance(STEPS_PER_CHUNK)
                now = self.sim.time
                if now >= next_clock:
                    self.clock_pub.publish(Clock(clock=rospy.Time.from_sec(now)))
                    next_clock = now + CLOCK_PERIOD - 1e-9
                if now >= next_telemetry:
                    self._publish_telemetry()
                    next_telemetry = now + TELEMETRY_PERIOD - 1e-9
                self._publish_cameras(now)
                if self.recorder is not None:
                    self.recorder.maybe_record()
                self.pacer.wait(now, self.sim.is_idle())
        except Exception:  # noqa: BLE001 - log why the physics stopped, then stop the node
            rospy.logfatal("physics loop failed", exc_info=True)
            rospy.signal_shutdown("physics loop failed")

    def _publish_telemetry(self) -> None:
        t = self.sim.telemetry()
        stamp = rospy.Time.from_sec(t["time"])
        msg = Telemetry(
            header=Header(stamp=stamp, frame_id=""),
            joint_names=list(robot.JOINT_NAMES),
            commanded=CommandedTelemetry(
                position=t["commanded_position"].tolist(),
                velocity=t["commanded_velocity"].tolist(),
                acceleration=t["commanded_acceleration"].tolist(),
            ),
            measured=MeasuredTelemetry(
                position=t["position"].tolist(),
                torque=t["torque"].tolist(),
                external_torque=t["external_torque"].tolist(),
            ),
        )
        self.telemetry_pub.publish(msg)
        pose = PoseStamped(header=Header(stamp=stamp, frame_id="lwr_base"))
        pose.pose = matrix_to_pose_msg(self.sim.tcp_in_lwr_base())
        self.tcp_pub.publish(pose)

    def _publish_cameras(self, now: float) -> None:
        """Renders each stream someone listens to, at update_rate / divisor."""
        for name, (image_pub, info_pub) in self.streams.items():
            wants_image = image_pub.get_num_connections() > 0
            if not wants_image and info_pub.get_num_connections() == 0:
                self.next_frame[name] = now
                continue
            if now < self.next_frame[name]:
                continue
            self.next_frame[name] = now + 1.0 / self.sim.stream_rate(name) - 1e-9
            if not self.sim.stream_live(name):
                continue  # a dropout: neither the image nor its camera_info
            header = Header(stamp=rospy.Time.from_sec(now), frame_id=f"{name}_optical")
            info = self.sim.camera_models[name].camera_info()
            info_pub.publish(
                CameraInfo(
                    header=header,
                    width=info["width"],
                    height=info["height"],
                    distortion_model=info["distortion_model"],
                    D=list(info["D"]),
                    K=list(info["K"]),
                    R=list(info["R"]),
                    P=list(info["P"]),
                )
            )
            if wants_image:
                image, _ = self.sim.render_stream(name)
                image_pub.publish(_image_msg(image, header))

    # --- services ----------------------------------------------------------------------
    def world_state(self, _req):
        from euroc_sim.srv import GetWorldStateResponse

        state = evaluation.world_state(self.sim)
        return GetWorldStateResponse(world_state_yaml=yaml.safe_dump(state, sort_keys=False))

    def set_stop_conditions(self, req):
        self.sim.set_stop_conditions(req.conditions)
        return SetStopConditionsResponse()

    def get_external_force(self, _req):
        w = self.sim.estimated_external_force()
        return GetEstimatedExternalForceResponse(
            external_force=Wrench(force=Vector3(*w[:3].tolist()), torque=Vector3(*w[3:].tolist()))
        )

    def set_object_load(self, req):
        c = req.center_of_gravity
        self.sim.set_object_load(req.mass, [c.x, c.y, c.z])
        return SetObjectLoadResponse()

    def enable_servo_mode(self, req):
        self.sim.enable_servo_mode(req.servo_mode_active)
        return EnableServoModeResponse()

    def set_servo_target(self, req):
        self.sim.set_servo_target(req.joint_names, req.target)
        return SetServoTargetResponse()

    def set_divisor(self, req):
        self.sim.set_sensor_update_divisor(req.sensor_name, req.update_divisor)
        return SetSensorUpdateDivisorResponse()

    def request_next_object(self, _req):
        self.sim.request_next_object()
        return RequestNextObjectResponse()

    def move_along_joint_path(self, req):
        active = self.sim.start_path(
            req.joint_names,
            req.path,
            req.start_sim_time.to_sec(),
            req.joint_limits,
            req.tcp_limits,
        )
        while not active.done.wait(0.05):
            if rospy.is_shutdown() or self._stop.is_set():
                self.sim.cancel_path("simulator stopped")
        reason = active.stop_reason
        if reason.startswith("stop_condition"):
            rospy.loginfo("%s: %s", reason, json.dumps(self.sim.last_stop))
        ok = reason in (STOP_REASON_FINISHED, STOP_REASON_AT_TARGET) or reason.startswith(
            "stop_condition"
        )
        return MoveAlongJointPathResponse(stop_reason=reason, error_message="" if ok else reason)

    def get_timing(self, req):
        times = self.sim.timing(
            req.joint_names, req.start_pose, req.path, req.joint_limits, req.tcp_limits
        )
        return GetTimingAlongJointPathResponse(
            time_at_via_point=[rospy.Time.from_sec(t) for t in times]
        )

    def get_fk(self, req):
        T = self.sim.forward_kinematics(req.configuration.q)
        return GetForwardKinematicsResponse(ee_frame=matrix_to_pose_msg(T))

    def search_ik(self, req):
        try:
            T = pose_msg_to_matrix(req.tcp_frame)
        except SimError as exc:
            raise SimError(f"tcp_frame: {exc}") from exc
        q = self.sim.search_ik(req.start.q, T)
        return SearchIkSolutionResponse(solution=Configuration(q=np.asarray(q).tolist()))

    def save_log(self, _req):
        path = self.sim.save_log()
        rospy.loginfo("log saved to %s: %s", path, json.dumps(self.sim.last_score))
        return SaveLogResponse()

    def shutdown(self) -> None:
        self._stop.set()
        self.sim.cancel_path("simulator stopped")
        if self.thread.is_alive():
            self.thread.join(2.0)
        self.sim.close()


def _image_msg(image: np.ndarray, header: Header) -> Image:
    if image.dtype == np.uint8:
        h, w = image.shape[:2]
        return Image(
            header=header,
            height=h,
            width=w,
            encoding=robot.RGB_ENCODING,
            is_bigendian=0,
            step=3 * w,
            data=image.tobytes(),
        )
    h, w = image.shape
    data = np.ascontiguousarray(image, dtype="<f4")
    return Image(
        header=header,
        height=h,
        width=w,
        encoding=robot.DEPTH_ENCODING,
        is_bigendian=0,
        step=4 * w,
        data=data.tobytes(),
    )


def main() -> None:
    config = json.loads(sys.stdin.read())
    rospy.init_node("euroc_interface_node")
    node = InterfaceNode(config)
    rospy.on_shutdown(node.shutdown)
    node.start()
    rospy.loginfo(
        "scene %s running (seed %d, real_time_factor %g)",
        node.scene.name,
        node.sim.seed,
        node.pacer.factor,
    )
    rospy.spin()
