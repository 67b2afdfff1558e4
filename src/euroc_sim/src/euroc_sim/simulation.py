"""The challenge interface's behaviour, without ROS.

`Simulation` holds one `World` and answers what the interface node's services ask:
it validates every request (raising `RequestError` with a readable message, which the
node returns in `error_message`), runs joint paths on the trajectory law of
`euroc_sim.trajectory`, keeps the run's state (running, time up, log saved), and
writes the log. The node calls `advance()` from its physics thread and the request
methods from service threads (each through `serve`, which applies the service faults);
one re-entrant lock guards the world. A fault schedule (`euroc_sim.faults`) is stepped
with the physics and asked at every frame and every service call.
"""

from __future__ import annotations

import json
import math
import os
import threading
from dataclasses import dataclass, field
from time import sleep as wall_sleep

import numpy as np

from euroc_description import robot
from euroc_description.poses import matrix_to_pose, pose_to_matrix
from euroc_sim import cameras, forces, kinematics, scoring
from euroc_sim.errors import RequestError
from euroc_sim.faults import REFUSAL, FaultInjector, Schedule
from euroc_sim.trajectory import Trajectory, plan_trajectory
from euroc_sim.world import World

LIMIT_TOLERANCE = 1e-9
MAX_LOAD = 10.0  # kg, what set_object_load accepts
MAX_LOAD_OFFSET = 0.5  # m, centre of gravity from the TCP
STOP_REASON_FINISHED = "path finished"
STOP_REASON_AT_TARGET = "path finished (already at target)"
STOP_REASON_TIME_UP = "time limit reached"
STOP_REASON_SHUTDOWN = "simulator stopped"


@dataclass
class JointLimit:
    lower: float
    upper: float
    velocity: float
    acceleration: float


@dataclass
class ActivePath:
    """A joint path being executed."""

    joints: list[int]
    trajectory: Trajectory
    start_time: float
    done: threading.Event = field(default_factory=threading.Event)
    stop_reason: str = ""


def _finite(values, what: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise RequestError(f"{what}: not a list of numbers") from exc
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise RequestError(f"{what}: entry {int(bad[0])} is {arr[bad[0]]} (must be finite)")
    return arr


class Simulation:
    """The interface's state and requests over one world (see the module docstring)."""

    def __init__(
        self,
        scene,
        seed: int = 0,
        calibration_errors: bool = True,
        log_dir: str = ".",
        faults: Schedule | None = None,
    ):
        self.scene = scene
        self.seed = int(seed)
        self.description = scene.description
        self.log_dir = os.path.abspath(log_dir)
        self.faults = FaultInjector(faults, self.seed)
        self.world = World(
            scene,
            seed=seed,
            calibration_errors=calibration_errors,
            calibration_scale=self.faults.calibration_factor(),
        )
        self.faults.world_built(self.world.offsets, calibration_errors)
        self.lock = threading.RLock()
        self.limits = self._joint_limits()
        self.time_limit = float(self.scene.public.get("time_limit", robot.TIME_LIMIT_DEFAULT))
        self.path: ActivePath | None = None
        self.log_saved = False
        self.log_path: str | None = None
        self.refused: list[dict] = []
        self.last_score: dict = {}
        self.commanded_acceleration = np.zeros(robot.N_JOINTS)
        self.conditions: list[forces.StopCondition] = []
        self._conditions_read_force = False  # some condition reads the tool force
        self.last_stop: dict = {}  # what the last condition to fire saw (the node logs it)
        self.load_mass = 0.0
        self.load_cog = np.zeros(3)
        self._arm = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]
        self.servo_active = False
        self.servo_target: np.ndarray | None = None
        self.servo_velocity = np.zeros(robot.N_JOINTS)
        self.camera_rng = np.random.default_rng([self.seed, 1])
        if self.world.conveyor is not None:
            self.world.conveyor.drop_next()  # the first drops by itself
        self.divisors = {name: robot.CAMERA_UPDATE_DIVISOR for name in self.description.sensors}
        self.camera_models = {
            name: cameras.CameraModel(
                s.width, s.height, s.horizontal_fov, near=s.clip_near, far=s.clip_far
            )
            for name, s in self.description.sensors.items()
        }

    # --- limits ------------------------------------------------------------------------
    def _joint_limits(self) -> dict[str, JointLimit]:
        merged = self.description.joint_limits
        limits = {}
        for name in robot.JOINT_NAMES:
            lim = merged[name]
            limits[name] = JointLimit(lim.lower, lim.upper, lim.velocity, lim.acceleration)
        axis_range = (self.scene.internal.get("two_axes_table", {}) or {}).get("range")
        if axis_range is not None:
            for name, r in zip(robot.AXIS_JOINTS, axis_range, strict=True):
                limits[name].lower = max(limits[name].lower, -float(r))
                limits[name].upper = min(limits[name].upper, float(r))
        return limits

    # --- time --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.world.time

    @property
    def time_up(self) -> bool:
        return self.world.time >= self.time_limit

    def is_idle(self) -> bool:
        """Nothing commanded moves (the pacer then runs at real time at most)."""
        return self.path is None and not self.servo_active

    def advance(self, steps: int = 1) -> None:
        """Steps the physics, feeding the active path's targets (physics thread)."""
        with self.lock:
            for _ in range(steps):
                self._feed_path()
                if self.servo_active:
                    self._feed_servo()
                self.world.activity = (
                    "path" if self.path is not None else "servo" if self.servo_active else "idle"
                )
                self.world.step()
                self.faults.step(self.world)
                if self.path is None:
                    continue
                if self.time_up:
                    self._stop_path(STOP_REASON_TIME_UP)
                elif self.conditions and self.world.time >= self.path.start_time:
                    self._check_conditions()

    def _check_conditions(self) -> None:
        # the wrench (kinematics, Jacobian, a 6x6 solve: as much time as a physics step)
        # only when a condition reads the tool force
        tau_ext, wrench = self.external(wrench=self._conditions_read_force)
        ext = dict(zip(robot.ARM_JOINTS, tau_ext, strict=True))
        fired = forces.first_holding(self.conditions, ext, wrench[:3])
        if fired is not None:
            q, qd, _ = self.world.measured()
            self.last_stop = {
                "time": round(self.time, 4),
                "condition": int(fired),
                "external_torque": [round(float(v), 3) for v in tau_ext],
                "tcp_force": [round(float(v), 3) for v in wrench[:3]],
                "velocity": [round(float(v), 4) for v in qd],
                "position": [round(float(v), 4) for v in q],
                "dof_acceleration": [round(float(v), 2) for v in self.world.dof_acceleration],
                "target": [round(float(v), 4) for v in self.world.target_position],
                "time_on_path": round(self.time - self.path.start_time, 4),
            }
            self._stop_path(f"stop_condition {fired}")

    def external(self, wrench: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """External torques of the 7 arm joints and the wrench at the TCP (TCP frame);
        wrench=False: the wrench is not computed (zeros), the torques are the same."""
        q, _, tau = self.world.measured()
        model = self.world.model_torques()
        if not wrench and self.load_mass <= 0:
            return tau[self._arm] - model, np.zeros(6)
        F = self.world.model.forward(q)
        T_tcp = F["tcp"]
        R_base = F["lwr_base"][:3, :3]
        J = self.world.model.arm_jacobian(q[self._arm])
        J_world = np.vstack([R_base @ J[:3], R_base @ J[3:]])
        if self.load_mass > 0:
            r = T_tcp[:3, :3] @ self.load_cog
            J_point = J_world[:3] + np.cross(J_world[3:].T, r).T  # v + w x r
            model = model + forces.load_torques(J_point, self.load_mass, self.world.gravity)
        tau_ext = tau[self._arm] - model
        if not wrench:
            return tau_ext, np.zeros(6)
        return tau_ext, forces.tcp_wrench(J_world, tau_ext, T_tcp)

    def _feed_path(self) -> None:
        path = self.path
        # The target of a step is the trajectory at the step's end, so that telemetry
        # stamped with the simulation time carries the commanded state of that time.
        t_end = self.world.time + self.world.time_step
        if path is None or t_end <= path.start_time:
            return
        t = t_end - path.start_time
        q, qd, qdd = path.trajectory.sample(t)
        target = self.world.target_position.copy()
        velocity = np.zeros(robot.N_JOINTS)
        acceleration = np.zeros(robot.N_JOINTS)
        target[path.joints] = q
        velocity[path.joints] = qd
        acceleration[path.joints] = qdd
        self.world.set_targets(target, velocity)
        self.commanded_acceleration = acceleration
        if t >= path.trajectory.duration:
            self.world.set_targets(target, np.zeros(robot.N_JOINTS))
            self.commanded_acceleration = np.zeros(robot.N_JOINTS)
            self._finish(STOP_REASON_FINISHED)

    def _feed_servo(self) -> None:
        """Moves the commanded position towards the servo target within the limits."""
        if self.servo_target is None:
            return
        dt = self.world.time_step
        q = self.world.target_position.copy()
        v = self.servo_velocity
        error = self.servo_target - q
        vmax = np.array([self.limits[j].velocity for j in robot.JOINT_NAMES])
        amax = np.array([self.limits[j].acceleration for j in robot.JOINT_NAMES])
        v_stop = np.sign(error) * np.minimum(vmax, np.sqrt(2.0 * amax * np.abs(error)))
        v_new = np.clip(v_stop, v - amax * dt, v + amax * dt)
        step = v_new * dt
        overshoot = np.abs(step) >= np.abs(error)
        step[overshoot] = error[overshoot]
        v_new[overshoot] = 0.0
        self.commanded_acceleration = (v_new - v) / dt
        self.servo_velocity = v_new
        self.world.set_targets(q + step, v_new)

    def _finish(self, reason: str) -> None:
        path, self.path = self.path, None
        if path is not None:
            path.stop_reason = reason
            path.done.set()

    def _stop_path(self, reason: str) -> None:
        """Stops the path's joints where they are (they hold the measured configuration);
        the others keep their command (a gripper that squeezes an object goes on)."""
        q, _, _ = self.world.measured()
        target = self.world.target_position.copy()
        if self.path is not None:
            target[self.path.joints] = q[self.path.joints]
        self.world.set_targets(target, np.zeros(robot.N_JOINTS))
        self.commanded_acceleration = np.zeros(robot.N_JOINTS)
        self._finish(reason)

    # --- request checks ----------------------------------------------------------------
    def _refuse(self, service: str, message: str, injected: bool = False):
        entry = {"time": round(self.time, 4), "service": service, "reason": message}
        if injected:
            entry["injected"] = True
        self.refused.append(entry)
        raise RequestError(message)

    def serve(self, service: str, handler, sleep=wall_sleep):
        """Answers a call of the interface's ``service`` with ``handler()``, unless a
        service_error fault refuses it (as any refusal, but marked injected in the log);
        a service_late fault answers it, refused or not, ``delay`` wall seconds late."""
        with self.lock:
            refuse, delay = self.faults.service_call(service, self.time)
        try:
            if refuse:
                with self.lock:
                    self._refuse(service, REFUSAL.format(service=service), injected=True)
            return handler()
        finally:
            if delay > 0:
                sleep(delay)

    def _check_running(self, service: str, motion: bool = False) -> None:
        if self.log_saved:
            self._refuse(service, "the log was saved: the run is over")
        if motion and self.time_up:
            self._refuse(service, f"the time limit of {self.time_limit:g} s has run out")
        if motion and self.path is not None:
            self._refuse(service, "a path is already running")
        if motion and service == "move_along_joint_path" and self.servo_active:
            self._refuse(service, "servo mode is active; disable it first")

    def _check_joints(self, service: str, joint_names) -> list[int]:
        names = list(joint_names)
        if not names:
            self._refuse(service, "joint_names is empty")
        seen = set()
        for name in names:
            if name not in robot.JOINT_INDEX:
                self._refuse(
                    service, f"unknown joint {name!r} (known: {', '.join(robot.JOINT_NAMES)})"
                )
            if name in seen:
                self._refuse(service, f"joint {name!r} is named twice")
            seen.add(name)
        return [robot.JOINT_INDEX[n] for n in names]

    def _check_configuration(self, service: str, names, q, what: str) -> np.ndarray:
        try:
            arr = _finite(q, what)
        except RequestError as exc:
            self._refuse(service, str(exc))
        if arr.size != len(names):
            self._refuse(service, f"{what} has {arr.size} values for {len(names)} joints")
        for name, value in zip(names, arr, strict=True):
            lim = self.limits[name]
            if not (lim.lower - LIMIT_TOLERANCE <= value <= lim.upper + LIMIT_TOLERANCE):
                self._refuse(
                    service,
                    f"{what}: {name} = {value:.6g} is beyond its limits "
                    f"[{lim.lower:.6g}, {lim.upper:.6g}]",
                )
        return arr

    def _check_limits(self, service: str, names, joint_limits) -> tuple[np.ndarray, np.ndarray]:
        if len(joint_limits) == 0:
            vmax = np.array([self.limits[n].velocity for n in names])
            amax = np.array([self.limits[n].acceleration for n in names])
            return vmax, amax
        if len(joint_limits) != len(names):
            self._refuse(
                service, f"joint_limits has {len(joint_limits)} entries for {len(names)} joints"
            )
        vmax, amax = [], []
        for name, lim in zip(names, joint_limits, strict=True):
            v, a = float(lim.max_velocity), float(lim.max_acceleration)
            scene = self.limits[name]
            for label, value, top in (
                ("max_velocity", v, scene.velocity),
                ("max_acceleration", a, scene.acceleration),
            ):
                # 0 is allowed: the joint may be listed but must not move (a locked axis).
                if not math.isfinite(value) or value < 0:
                    self._refuse(service, f"{name}: {label} must be >= 0 and finite, not {value}")
                if value > top + LIMIT_TOLERANCE:
                    self._refuse(
                        service, f"{name}: {label} {value:.6g} exceeds the scene's {top:.6g}"
                    )
            vmax.append(v)
            amax.append(a)
        return np.array(vmax), np.array(amax)

    def _check_tcp_limits(self, service: str, tcp_limits):
        if tcp_limits is None:
            return None
        values = [
            tcp_limits.translational.max_velocity,
            tcp_limits.translational.max_acceleration,
            tcp_limits.rotational.max_velocity,
            tcp_limits.rotational.max_acceleration,
        ]
        for label, v in zip(
            (
                "translational velocity",
                "translational acceleration",
                "rotational velocity",
                "rotational acceleration",
            ),
            values,
            strict=True,
        ):
            if not math.isfinite(v) or v < 0:
                self._refuse(service, f"tcp_limits {label} must be >= 0 and finite, not {v}")
        if not any(values):
            return None
        return values

    def _plan(self, service, joint_names, start, path, joint_limits, tcp_limits):
        idx = self._check_joints(service, joint_names)
        names = [robot.JOINT_NAMES[i] for i in idx]
        if len(path) == 0:
            self._refuse(service, "path is empty")
        points = [
            self._check_configuration(service, names, cfg.q, f"path[{k}]")
            for k, cfg in enumerate(path)
        ]
        vmax, amax = self._check_limits(service, names, joint_limits)
        tcp = self._check_tcp_limits(service, tcp_limits)
        tcp_spec = None
        if tcp is not None:
            tcp_spec = kinematics.tcp_limit_spec(self.world, idx, self.world.target_position, tcp)
        moving = np.ptp(np.vstack([start, *points]), axis=0) > 1e-12
        for name, moves, v in zip(names, moving, vmax, strict=True):
            if moves and v <= 0:
                self._refuse(service, f"{name} cannot move: its velocity limit is 0")
        try:
            traj = plan_trajectory(
                start, np.vstack(points), vmax, amax, tcp=tcp_spec, joint_names=names
            )
            return idx, traj
        except RequestError as exc:
            self._refuse(service, str(exc))

    # --- services ----------------------------------------------------------------------
    def start_path(self, joint_names, path, start_sim_time, joint_limits, tcp_limits) -> ActivePath:
        """Validates and starts a path; the caller waits on `ActivePath.done`."""
        service = "move_along_joint_path"
        with self.lock:
            self._check_running(service, motion=True)
            idx = self._check_joints(service, joint_names)
            start = self.world.target_position[idx].copy()
            idx, traj = self._plan(service, joint_names, start, path, joint_limits, tcp_limits)
            begin = max(self.time, float(start_sim_time or 0.0))
            if not math.isfinite(begin) or begin >= self.time_limit:
                # a path that could not start within the scene's time would hold every
                # other motion off until the time runs out (one that starts in time and
                # runs past it is stopped at the limit)
                self._refuse(
                    service,
                    f"start_sim_time {begin:.3f} s is not before the time limit of "
                    f"{self.time_limit:g} s",
                )
            active = ActivePath(idx, traj, begin)
            if traj.duration <= 0.0:
                active.stop_reason = STOP_REASON_AT_TARGET
                active.done.set()
                return active
            self.path = active
            return active

    def timing(self, joint_names, start_pose, path, joint_limits, tcp_limits) -> list[float]:
        service = "get_timing_along_joint_path"
        with self.lock:
            self._check_running(service)
            idx = self._check_joints(service, joint_names)
            names = [robot.JOINT_NAMES[i] for i in idx]
            start = self._check_configuration(service, names, start_pose.q, "start_pose")
            _, traj = self._plan(service, joint_names, start, path, joint_limits, tcp_limits)
            return [float(t) for t in traj.via_times]

    def cancel_path(self, reason: str) -> None:
        with self.lock:
            if self.path is not None:
                self._stop_path(reason)

    def forward_kinematics(self, q7) -> np.ndarray:
        service = "get_forward_kinematics"
        with self.lock:
            q = self._check_configuration(service, robot.ARM_JOINTS, q7, "configuration")
            return kinematics.arm_fk(self.world, q)

    def search_ik(self, start7, T_lwr_tcp: np.ndarray) -> np.ndarray:
        service = "search_ik_solution"
        with self.lock:
            start = self._check_configuration(service, robot.ARM_JOINTS, start7, "start")
        solution = kinematics.search_ik(self.world, start, T_lwr_tcp, self.limits)
        if solution is None:
            with self.lock:
                self._refuse(service, "no IK solution within the joint limits for that pose")
        return solution

    def set_stop_conditions(self, msgs) -> None:
        service = "set_stop_conditions"
        with self.lock:
            self._check_running(service)
            try:
                self.conditions = forces.parse_conditions(msgs)
                self._conditions_read_force = any(
                    c.kind != "joint_ext_torque_threshold" for c in self.conditions
                )
            except RequestError as exc:
                self._refuse(service, str(exc))
            if self.path is not None and self.conditions:
                self._check_conditions()

    def estimated_external_force(self) -> np.ndarray:
        with self.lock:
            self._check_running("get_estimated_external_force")
            return self.external()[1]

    def set_object_load(self, mass: float, cog) -> None:
        service = "set_object_load"
        with self.lock:
            self._check_running(service)
            m = float(mass)
            c = _finite(cog, "center_of_gravity") if np.all(np.isfinite(cog)) else None
            if c is None:
                self._refuse(service, f"center_of_gravity must be finite, not {list(cog)}")
            if not math.isfinite(m) or m < 0 or m > MAX_LOAD:
                self._refuse(service, f"mass must be within [0, {MAX_LOAD:g}] kg, not {m}")
            if np.linalg.norm(c) > MAX_LOAD_OFFSET:
                self._refuse(
                    service,
                    f"center_of_gravity is {np.linalg.norm(c):.3g} m from the TCP "
                    f"(at most {MAX_LOAD_OFFSET:g})",
                )
            self.load_mass, self.load_cog = m, c

    def enable_servo_mode(self, active: bool) -> None:
        service = "enable_servo_mode"
        with self.lock:
            self._check_running(service)
            if active and self.path is not None:
                self._refuse(service, "a path is running; servo mode cannot start now")
            if active and not self.servo_active:
                self.servo_target = None
                self.servo_velocity = np.zeros(robot.N_JOINTS)
            if not active and self.servo_active:
                q = self.world.target_position.copy()
                self.world.set_targets(q, np.zeros(robot.N_JOINTS))
                self.commanded_acceleration = np.zeros(robot.N_JOINTS)
            self.servo_active = bool(active)

    def set_servo_target(self, joint_names, target) -> None:
        service = "set_servo_target"
        with self.lock:
            self._check_running(service, motion=True)
            if not self.servo_active:
                self._refuse(service, "servo mode is not active (enable_servo_mode first)")
            idx = self._check_joints(service, joint_names)
            names = [robot.JOINT_NAMES[i] for i in idx]
            q = self._check_configuration(service, names, target.q, "target")
            for name, i, value in zip(names, idx, q, strict=True):
                if (
                    self.limits[name].velocity <= 0
                    and abs(value - self.world.target_position[i]) > 0
                ):
                    self._refuse(service, f"{name} cannot move: its velocity limit is 0")
            goal = (
                self.servo_target.copy()
                if self.servo_target is not None
                else self.world.target_position.copy()
            )
            goal[idx] = q
            self.servo_target = goal

    def request_next_object(self) -> str:
        service = "request_next_object"
        with self.lock:
            self._check_running(service)
            conveyor = self.world.conveyor
            if conveyor is None:
                self._refuse(service, "this scene has no conveyor belt")
            if conveyor.dropped >= conveyor.spec.n_objects:
                self._refuse(service, f"all {conveyor.spec.n_objects} objects were dropped")
            return conveyor.drop_next()

    def set_sensor_update_divisor(self, sensor: str, divisor: int) -> None:
        service = "set_sensor_update_divisor"
        with self.lock:
            self._check_running(service)
            if sensor not in self.divisors:
                self._refuse(
                    service,
                    f"unknown sensor {sensor!r} (known: {', '.join(sorted(self.divisors))})",
                )
            if int(divisor) < 1:
                self._refuse(service, "update_divisor must be at least 1")
            self.divisors[sensor] = int(divisor)

    def stream_live(self, sensor: str) -> bool:
        """Whether the stream sends its frame now (a camera_dropout fault withholds it)."""
        with self.lock:
            return self.faults.stream_live(sensor, self.time)

    def stream_rate(self, sensor: str) -> float:
        return self.description.sensors[sensor].update_rate / self.divisors[sensor]

    def render_stream(self, sensor: str) -> tuple[np.ndarray, float]:
        """One image of a stream (rgb8 or depth in metres, with noise) and its time."""
        with self.lock:
            if sensor not in self.camera_models:
                raise RequestError(f"unknown sensor {sensor!r}")
            spec = self.description.sensors[sensor]
            noise = ((self.scene.internal.get("sensors", {}) or {}).get(sensor, {}) or {}).get(
                "noise", {}
            ) or {}
            kind = "depth" if spec.is_depth else "rgb"
            sigma = float(noise.get(kind, 0.0))
            image = cameras.render(
                self.world.cid,
                self.world.link_pose(sensor),
                self.camera_models[sensor],
                kind,
                rng=self.camera_rng,
                noise_sigma=sigma,
            )
            extra = self.faults.camera_noise(sensor, kind, self.time)
            if extra is not None and kind == "depth":
                image = cameras.add_depth_noise(
                    image, extra[1], extra[0], self.camera_models[sensor]
                )
            elif extra is not None:
                image = cameras.add_rgb_noise(image, extra[1], extra[0])
            return image, self.time

    # --- telemetry ---------------------------------------------------------------------
    def telemetry(self) -> dict[str, np.ndarray]:
        with self.lock:
            q, _, tau = self.world.measured()
            torque = np.zeros(robot.N_JOINTS)
            arm = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]
            g = robot.JOINT_INDEX[robot.GRIPPER_JOINT]
            torque[arm] = tau[arm]
            torque[g] = tau[g]
            external = np.zeros(robot.N_JOINTS)
            external[arm] = self.external(wrench=False)[0]
            external[g] = torque[g]
            return {
                "time": self.time,
                "commanded_position": self.world.target_position.copy(),
                "commanded_velocity": self.world.target_velocity.copy(),
                "commanded_acceleration": self.commanded_acceleration.copy(),
                "position": q,
                "torque": torque,
                "external_torque": external,
            }

    def tcp_in_lwr_base(self) -> np.ndarray:
        with self.lock:
            q, _, _ = self.world.measured()
            arm = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]
            return kinematics.arm_fk(self.world, q[arm])

    # --- log ---------------------------------------------------------------------------
    def log_filename(self) -> str:
        return log_file_name(self.scene.public.get("log_filename", ""), self.scene.name)

    def snapshot(self) -> dict:
        """The scored state of the world (also what the log holds)."""
        with self.lock:
            return scoring_snapshot(self)

    def save_log(self) -> str:
        service = "save_log"
        with self.lock:
            if self.log_saved:
                self._refuse(service, "the log was already saved")
            if self.path is not None:
                self._stop_path("log saved")
            log = scoring_snapshot(self)
            os.makedirs(self.log_dir, exist_ok=True)
            path = os.path.join(self.log_dir, self.log_filename())
            with open(path, "w", encoding="utf-8") as f:
                json.dump(log, f, indent=2)
            self.log_saved = True
            self.log_path = path
            self.last_score = log["score"]
            return path

    def close(self) -> None:
        with self.lock:
            if self.path is not None:
                self._finish(STOP_REASON_SHUTDOWN)
            self.world.close()


def log_file_name(log_filename: str, scene: str) -> str:
    """The file the host writes the log to, inside its log folder: the description's
    log_filename (a plain file name: the scene's parser refuses any other) with the
    extension .json; the scene's name when it has none."""
    return f"{os.path.splitext(log_filename or scene)[0] or scene}.json"


def scoring_snapshot(sim: Simulation) -> dict:
    """Builds the log dictionary from the world's state with `euroc_sim.scoring`."""
    world = sim.world
    objects = {}
    conveyor = world.conveyor
    template = conveyor.base_name if conveyor is not None else None
    for name, info in world.objects.items():
        lin, ang = world.body_velocity(info.uid)
        objects[name] = scoring.ObjectState(
            name=name,
            pose=world.body_pose(info.uid),
            linear_speed=float(np.linalg.norm(lin)),
            angular_speed=float(np.linalg.norm(ang)),
            held=info.held,
            max_drop=max(info.max_drop, 0.0),
            template=template if conveyor is not None and name in conveyor.names else None,
        )
    zones = {
        zname: scoring.ZoneSpec(
            name=zname,
            expected_object=z["expected_object"],
            target_position=np.asarray(z["target_position"], dtype=float),
            max_distance=float(z["max_distance"]),
            expected_count=(
                conveyor.spec.n_objects
                if conveyor is not None and z["expected_object"] == template
                else 1
            ),
        )
        for zname, z in (sim.scene.public.get("target_zones", {}) or {}).items()
    }
    parts = {}
    fixture = sim.scene.public.get("puzzle_fixture")
    rel = sim.scene.public.get("relative_puzzle_part_target_poses", {}) or {}
    if fixture:
        T_fixture = pose_to_matrix(fixture["pose"])
        parts = {
            name: scoring.PartSpec(name=name, target_pose=T_fixture @ pose_to_matrix(p))
            for name, p in rel.items()
        }
    collisions = [e.to_log() for e in world.referee.collisions]
    touches = [e.to_log() for e in world.referee.touches]
    extra = {
        "robot_final_configuration": dict(
            zip(robot.JOINT_NAMES, world.measured()[0].round(5).tolist(), strict=True)
        ),
        "calibration_errors": {k: list(v) for k, v in world.offsets.items()},
        "final_object_poses": {
            name: matrix_to_pose(world.body_pose(info.uid)).round(5).tolist()
            for name, info in world.objects.items()
        },
    }
    return scoring.build_log(
        scene_name=sim.scene.name,
        seed=sim.seed,
        sim_time=sim.time,
        time_limit=sim.time_limit,
        objects=objects,
        zones=zones,
        parts=parts,
        collisions=collisions,
        touches=touches,
        refused_requests=list(sim.refused),
        faults=sim.faults.report(sim.time),
        extra=extra,
    )
