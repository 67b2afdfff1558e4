"""The pybullet world of one scene: table, robot, objects, obstacles and their contacts.

One `World` owns one pybullet client in DIRECT mode (no global state), built from a
`Scene` (public and internal part), a seed and flags. It steps the physics at 1 kHz,
drives the joints with position control towards the targets it is given, applies the
PG70's squeeze-force law to the fingers, and keeps what the log needs: which object is
held, how far an object fell when it was released, and, through `euroc_sim.referee`, the
collisions and touches of every physics step. While the scene runs, the fault injector
(`euroc_sim.faults`) adds obstacles, moves bodies and scales the grip force through its
methods (`add_obstacle`, `move_body`, `grip_force_scale`).

Friction comes from the scene's `physics.friction`: Bullet multiplies the coefficients of
the two bodies in contact, so every body gets sqrt(default) and the fingers
gripper_finger / sqrt(default). Any pair then has `default`, a finger on an object
`gripper_finger`, and so has a finger on anything else (the table, an obstacle).

This module and `euroc_sim.cameras` are the only ones that import pybullet.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb
from pybullet_utils import bullet_client

from euroc_description import colors, robot
from euroc_description.model import build_model
from euroc_description.poses import (
    invert_transform,
    matrix_to_position_quaternion,
    pose_to_matrix,
    position_quaternion_to_matrix,
)
from euroc_description.urdf import model_to_urdf
from euroc_sim.bodies import body_urdf
from euroc_sim.referee import (
    FINGER_LINKS,
    ROBOT,
    SQUEEZE,
    STANDING_LINKS,
    Contact,
    Referee,
    self_exemptions,
)

TIME_STEP = 0.001
TABLE_THICKNESS = 0.05
TABLE_HEIGHT = 0.75  # the table top above the floor
FRICTION_DEFAULT = 0.6  # any pair (docs/scene_schema.md, physics.friction)
FRICTION_FINGER = 1.0  # a finger on an object (aluminium)
ROLLING_FRICTION = 0.002  # m: a lying cylinder stays put instead of rolling off on jitter
REST_SPEED = 0.005  # m/s: below this an object counts as at rest
TORQUE_NOISE = 0.02  # Nm, Gaussian, on each measured arm joint torque
ARM_POSITION_GAIN = 0.1
ARM_VELOCITY_GAIN = 1.0
# The PG70's jaws are driven by one spindle and move in step: a gear constraint keeps the
# two finger joints equal, with up to this force (N) and this error reduction, so that a
# held object stays centred (two fingers each pressing on its own let it slide to one of
# them, by half the squeeze, at every sideways acceleration, and it turns in the grip
# while it slides).
FINGER_COUPLING_FORCE = 50.0
FINGER_COUPLING_ERP = 0.1

# Hidden calibration errors: the scene's key -> the frame whose fixed parent joint they
# offset (the model applies offsets by joint name; see euroc_description.model).
CALIBRATION_FRAMES = {
    "robot_base": "axes_base",
    "mast_base": "mast_base",
    "scene_rgb_cam": "scene_rgb_cam",
    "scene_depth_cam": "scene_depth_cam",
    "tcp_rgb_cam": "tcp_rgb_cam",
    "tcp_depth_cam": "tcp_depth_cam",
}

# How far beyond the interface's joint limits the mechanical stops lie (rad, m).
MECHANICAL_STOP_MARGIN = (0.05, 0.02)

# The robot's configuration when a scene starts (our choice: arm upright, gripper open).
START_CONFIGURATION = {
    **{j: 0.0 for j in robot.JOINT_NAMES},
    robot.GRIPPER_JOINT: robot.GRIPPER_MAX_OPENING,
}


@dataclass
class BodyInfo:
    """A dynamic or static body of the scene other than the robot."""

    name: str
    kind: str  # object | obstacle | fixture | belt | table | floor
    uid: int
    shapes: list = field(default_factory=list)
    local_inertial: np.ndarray = field(default_factory=lambda: np.eye(4))
    held: bool = False
    falling_from: float | None = None  # lowest point's height when it was released
    max_drop: float = 0.0
    mass: float = 0.0


class World:
    """The physics of one scene (see the module docstring)."""

    def __init__(
        self, scene, seed: int = 0, calibration_errors: bool = True, calibration_scale: float = 1.0
    ):
        self.scene = scene
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.time = 0.0
        self.steps = 0
        self.pb = bullet_client.BulletClient(connection_mode=pb.DIRECT)
        self.cid = self.pb._client  # for callers that pass a client id (cameras, tests)
        self._tmpdir = tempfile.TemporaryDirectory(prefix="euroc_sim_")
        internal = scene.internal or {}
        physics = internal.get("physics", {}) or {}
        self.time_step = float(physics.get("time_step", TIME_STEP))
        self.gravity = float(physics.get("gravity", robot.GRAVITY))
        self.pb.setGravity(0, 0, -self.gravity)
        self.pb.setTimeStep(self.time_step)
        self.pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSolverIterations=50)
        friction = physics.get("friction", {}) or {}
        default = float(friction.get("default", FRICTION_DEFAULT))
        self.friction_body = float(np.sqrt(default))
        self.friction_finger = float(friction.get("gripper_finger", FRICTION_FINGER)) / max(
            self.friction_body, 1e-6
        )
        self.activity = "idle"  # what the host does: path, servo or idle (for the log)
        self.offsets = (
            self._calibration_offsets(internal, calibration_scale) if calibration_errors else {}
        )
        self.grip_force_scale = 1.0  # the PG70 law's force times this (a slip fault: 0)
        self.bodies: dict[int, BodyInfo] = {}
        self._build_static()
        self._build_robot()
        self._build_objects()
        self.conveyor = Conveyor(self) if scene.description.conveyor_belt is not None else None
        self.referee = Referee(exempt=self._self_exemptions)
        self.target_position = np.array([START_CONFIGURATION[j] for j in robot.JOINT_NAMES])
        self.target_velocity = np.zeros(robot.N_JOINTS)
        self.torque_noise = np.zeros(len(robot.ARM_JOINTS))
        self._dof_velocity = np.zeros(len(self.dofs))
        self.dof_acceleration = np.zeros(len(self.dofs))
        self.set_configuration(self.target_position)

    # --- construction ------------------------------------------------------------------
    def _calibration_offsets(self, internal: dict, scale: float) -> dict[str, list[float]]:
        """The scene's calibration errors, times ``scale``, as offsets of the model's fixed
        joints."""
        errors = internal.get("calibration_errors", {}) or {}
        nominal = build_model(self.scene.description)
        offsets = {}
        for key, pose in errors.items():
            values = [float(v) * scale for v in pose]
            if key in CALIBRATION_FRAMES and any(abs(v) > 0 for v in values):
                offsets[nominal.parent_joint(CALIBRATION_FRAMES[key]).name] = values
        return offsets

    def _write(self, name: str, text: str) -> str:
        path = os.path.join(self._tmpdir.name, f"{name}.urdf")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return path

    def _load_body(self, name, kind, shapes, rgba, pose, static, friction=None) -> BodyInfo:
        path = self._write(f"{kind}_{name}", body_urdf(name, shapes, rgba, static=static))
        uid = self.pb.loadURDF(path, useFixedBase=static, flags=pb.URDF_USE_INERTIA_FROM_FILE)
        info = BodyInfo(name=name, kind=kind, uid=uid, shapes=list(shapes))
        dyn = self.pb.getDynamicsInfo(uid, -1)
        info.mass = float(dyn[0])
        info.local_inertial = position_quaternion_to_matrix(dyn[3], dyn[4])
        self.pb.changeDynamics(
            uid,
            -1,
            lateralFriction=self.friction_body if friction is None else friction,
            spinningFriction=0.001,
            rollingFriction=ROLLING_FRICTION,
        )
        self.bodies[uid] = info
        self.set_body_pose(uid, pose_to_matrix(pose))
        return info

    def _build_static(self) -> None:
        size = self.scene.public.get("table", {}).get("size", robot.TABLE_SIZE_DEFAULT)
        self.table_size = (float(size[0]), float(size[1]))
        table_shape = [
            {"type": "box", "size": [*self.table_size, TABLE_THICKNESS], "pose": [0] * 6}
        ]
        pose = [0, 0, robot.TABLE_TOP_Z - TABLE_THICKNESS / 2, 0, 0, 0]
        grey = (0.55, 0.5, 0.45, 1.0)
        self.table = self._load_body("table", "table", table_shape, grey, pose, True)
        floor_shape = [{"type": "box", "size": [10.0, 10.0, 0.1], "pose": [0] * 6}]
        floor_pose = [0, 0, robot.TABLE_TOP_Z - TABLE_HEIGHT - 0.05, 0, 0, 0]
        self.floor = self._load_body(
            "floor", "floor", floor_shape, (0.3, 0.3, 0.3, 1), floor_pose, True
        )
        fixture = self.scene.public.get("puzzle_fixture")
        self.fixture = None
        if fixture and fixture.get("shape"):
            self.fixture = self._load_body(
                "puzzle_fixture",
                "fixture",
                fixture["shape"],
                (0.7, 0.7, 0.7, 1),
                fixture["pose"],
                True,
            )
        self.obstacles: dict[str, BodyInfo] = {}
        for name, spec in (self.scene.internal.get("obstacles", {}) or {}).items():
            rgba = (*colors.hex_to_rgb(spec.get("color", "808080")), 1.0)
            self.obstacles[name] = self._load_body(
                name, "obstacle", spec["shape"], rgba, spec["start_pose"], True
            )

    def _build_robot(self) -> None:
        self.model = build_model(self.scene.description, offsets=self.offsets)
        urdf = model_to_urdf(self.model)
        path = self._write("robot", urdf)
        self.robot = self.pb.loadURDF(
            path,
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE
            | pb.URDF_USE_SELF_COLLISION
            | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT,
        )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        self.link_name: dict[int, str] = {-1: "world"}
        for i in range(self.pb.getNumJoints(self.robot)):
            info = self.pb.getJointInfo(self.robot, i)
            jname, lname = info[1].decode(), info[12].decode()
            self.joint_index[jname] = i
            self.link_index[lname] = i
            self.link_name[i] = lname
            self.pb.changeDynamics(
                self.robot,
                i,
                lateralFriction=self.friction_body,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
            )
        self.dofs = [
            i
            for i in range(self.pb.getNumJoints(self.robot))
            if self.pb.getJointInfo(self.robot, i)[2] != pb.JOINT_FIXED
        ]
        self.arm_idx = [self.joint_index[j] for j in robot.ARM_JOINTS]
        # The mechanical stops lie a little beyond the limits that the interface enforces
        # (as on the real LWR): a configuration at a limit must not rest against pybullet's
        # joint-limit constraint, whose force no motor torque shows and which would read
        # as an external torque of tens of Nm.
        for name in (*robot.ARM_JOINTS, *robot.AXIS_JOINTS):
            i = self.joint_index[name]
            info = self.pb.getJointInfo(self.robot, i)
            margin = MECHANICAL_STOP_MARGIN[info[2] == pb.JOINT_PRISMATIC]
            self.pb.changeDynamics(
                self.robot, i, jointLowerLimit=info[8] - margin, jointUpperLimit=info[9] + margin
            )
        self.fingers = [self.joint_index[j] for j in robot.FINGER_JOINTS]
        self.finger_links = set(self.fingers)  # a joint's child link has the joint's index
        for i in self.fingers:
            self.pb.changeDynamics(self.robot, i, lateralFriction=self.friction_finger)
        self._couple_fingers()
        # Joints driven by position control, in the interface order (the gripper joint
        # itself is virtual: its fingers carry the opening).
        self.driven = list(robot.JOINT_NAMES)
        self.driven_idx = [self.joint_index[j] for j in self.driven]
        self.driven_force = [robot.TORQUE_LIMITS[j] for j in self.driven]
        self._gripper_col = robot.JOINT_NAMES.index(robot.GRIPPER_JOINT)
        # Carriages and the mast base never touch the table in this model: no drag.
        for i, lname in self.link_name.items():
            if lname in STANDING_LINKS:
                for body in (self.table.uid, self.floor.uid):
                    self.pb.setCollisionFilterPair(self.robot, body, i, -1, 0)
        # the self-contacts the referee exempts are not simulated either
        joints = [(j.parent, j.child, j.type) for j in self.model.joints.values()]
        solid = {name for name, link in self.model.links.items() if link.primitives}
        self._self_exemptions = self_exemptions(joints, solid)
        for pair in self._self_exemptions:
            a, b = sorted(pair)
            if a in self.link_index and b in self.link_index:
                ia, ib = self.link_index[a], self.link_index[b]
                self.pb.setCollisionFilterPair(self.robot, self.robot, ia, ib, 0)

    def _build_objects(self) -> None:
        self.objects: dict[str, BodyInfo] = {}
        internal_objects = self.scene.internal.get("objects", {}) or {}
        for name, spec in (self.scene.public.get("objects", {}) or {}).items():
            rgba = (*colors.hex_to_rgb(spec["color"]), 1.0)
            start = internal_objects[name]["start_pose"]
            self.objects[name] = self._load_body(name, "object", spec["shape"], rgba, start, False)

    def add_object(self, name: str, shapes, color: str, pose) -> BodyInfo:
        """Adds a dynamic object while the scene runs (the conveyor's cubes)."""
        rgba = (*colors.hex_to_rgb(color), 1.0)
        info = self._load_body(name, "object", shapes, rgba, pose, False)
        self.objects[name] = info
        return info

    def add_obstacle(self, name: str, shapes, color: str, pose) -> BodyInfo:
        """Adds a static obstacle while the scene runs (a new_obstacle fault)."""
        rgba = (*colors.hex_to_rgb(color), 1.0)
        info = self._load_body(name, "obstacle", shapes, rgba, pose, True)
        self.obstacles[name] = info
        return info

    # --- state -------------------------------------------------------------------------
    def set_body_pose(self, uid: int, T_world_origin: np.ndarray) -> None:
        info = self.bodies[uid]
        pos, quat = matrix_to_position_quaternion(T_world_origin @ info.local_inertial)
        self.pb.resetBasePositionAndOrientation(uid, pos, quat)

    def body_pose(self, uid: int) -> np.ndarray:
        """The 4x4 world pose of a body's own origin (not its centre of mass)."""
        pos, quat = self.pb.getBasePositionAndOrientation(uid)
        T = position_quaternion_to_matrix(pos, quat)
        return T @ invert_transform(self.bodies[uid].local_inertial)

    def body_velocity(self, uid: int) -> tuple[np.ndarray, np.ndarray]:
        lin, ang = self.pb.getBaseVelocity(uid)
        return np.asarray(lin), np.asarray(ang)

    def body_min_z(self, uid: int) -> float:
        return float(self.pb.getAABB(uid, -1)[0][2])

    def aabb(self, uid: int) -> tuple[np.ndarray, np.ndarray]:
        """The world-axis-aligned box (lo, hi) around a body of the scene."""
        lo, hi = self.pb.getAABB(uid, -1)
        return np.asarray(lo), np.asarray(hi)

    def robot_aabbs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The box (lo, hi) around each robot link that has a collision shape."""
        out = []
        for i in self.link_name:
            if i >= 0 and self.pb.getCollisionShapeData(self.robot, i):
                lo, hi = self.pb.getAABB(self.robot, i)
                out.append((np.asarray(lo), np.asarray(hi)))
        return out

    def move_body(self, uid: int, T_world_origin: np.ndarray) -> None:
        """Puts a body at a pose at rest (a push_object fault's kinematic reset)."""
        self.set_body_pose(uid, T_world_origin)
        self.pb.resetBaseVelocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])

    def set_configuration(self, q12) -> None:
        """Teleports the robot to q (interface order) at rest; targets follow."""
        q12 = np.asarray(q12, dtype=float)
        for name, value in zip(robot.JOINT_NAMES, q12, strict=True):
            if name == robot.GRIPPER_JOINT:
                for i in self.fingers:
                    self.pb.resetJointState(self.robot, i, value / 2.0, 0.0)
            self.pb.resetJointState(self.robot, self.joint_index[name], value, 0.0)
        self.target_position = q12.copy()
        self.target_velocity = np.zeros(robot.N_JOINTS)

    def set_targets(self, q12, qd12) -> None:
        self.target_position = np.asarray(q12, dtype=float)
        self.target_velocity = np.asarray(qd12, dtype=float)

    def measured(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and motor efforts of the 12 joints (interface order)."""
        states = self.pb.getJointStates(self.robot, self.driven_idx)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        tau = np.array([s[3] for s in states])
        fingers = self.pb.getJointStates(self.robot, self.fingers)
        g = self._gripper_col
        q[g] = sum(s[0] for s in fingers)
        qd[g] = sum(s[1] for s in fingers)
        tau[g] = 0.5 * sum(abs(s[3]) for s in fingers)
        tau[[robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]] += self.torque_noise
        return q, qd, tau

    def model_torques(self) -> np.ndarray:
        """The arm's 7 joint torques the robot's own model needs for its present motion:
        measured positions and velocities, and the acceleration measured over the last
        step (the robot's own inertia, so that only what acts from outside remains)."""
        states = self.pb.getJointStates(self.robot, self.dofs)
        pos = [s[0] for s in states]
        vel = [s[1] for s in states]
        acc = self.dof_acceleration.tolist()
        tau = self.pb.calculateInverseDynamics(self.robot, pos, vel, acc)
        return np.array([tau[self.dofs.index(i)] for i in self.arm_idx])

    def _measure_acceleration(self) -> None:
        states = self.pb.getJointStates(self.robot, self.dofs)
        vel = np.array([s[1] for s in states])
        self.dof_acceleration = (vel - self._dof_velocity) / self.time_step
        self._dof_velocity = vel

    def link_speed(self, link: str) -> float:
        """The linear speed (m/s) of a robot link's frame."""
        idx = self.link_index[link]
        state = self.pb.getLinkState(self.robot, idx, computeLinkVelocity=1)
        return float(np.linalg.norm(state[6]))

    def gripper_width(self) -> float:
        fingers = self.pb.getJointStates(self.robot, self.fingers)
        return float(sum(s[0] for s in fingers))

    def link_pose(self, link: str) -> np.ndarray:
        """World pose of a robot link frame (the URDF frame, not the centre of mass)."""
        idx = self.link_index[link]
        state = self.pb.getLinkState(self.robot, idx, computeForwardKinematics=True)
        return position_quaternion_to_matrix(state[4], state[5])

    def _couple_fingers(self) -> None:
        """The fingers' joints held equal (gear ratio -1 between the two mirrored
        prismatic joints: both open with a positive value)."""
        c = self.pb.createConstraint(
            self.robot,
            self.fingers[0],
            self.robot,
            self.fingers[1],
            jointType=pb.JOINT_GEAR,
            jointAxis=[1, 0, 0],
            parentFramePosition=[0, 0, 0],
            childFramePosition=[0, 0, 0],
        )
        self.pb.changeConstraint(
            c, gearRatio=-1, erp=FINGER_COUPLING_ERP, maxForce=FINGER_COUPLING_FORCE
        )

    # --- stepping ----------------------------------------------------------------------
    def _apply_controls(self) -> None:
        q = self.target_position
        qd = self.target_velocity
        self.pb.setJointMotorControlArray(
            self.robot,
            self.driven_idx,
            pb.POSITION_CONTROL,
            targetPositions=q.tolist(),
            targetVelocities=qd.tolist(),
            forces=self.driven_force,
            positionGains=[ARM_POSITION_GAIN] * len(self.driven_idx),
            velocityGains=[ARM_VELOCITY_GAIN] * len(self.driven_idx),
        )
        width_cmd = float(q[self._gripper_col])
        force = robot.grip_force(self.gripper_width(), width_cmd) * self.grip_force_scale
        self.pb.setJointMotorControlArray(
            self.robot,
            self.fingers,
            pb.POSITION_CONTROL,
            targetPositions=[width_cmd / 2.0] * 2,
            targetVelocities=[float(qd[self._gripper_col]) / 2.0] * 2,
            forces=[force] * 2,
        )

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self._apply_controls()
            if self.conveyor is not None:
                self.conveyor.drive()
            self.pb.stepSimulation()
            self._measure_acceleration()
            self.torque_noise = self.rng.normal(0.0, TORQUE_NOISE, len(robot.ARM_JOINTS))
            self.steps += 1
            self.time = self.steps * self.time_step
            self._update_contacts()

    # --- contacts ----------------------------------------------------------------------
    def _update_contacts(self) -> None:
        """This step's contacts of the robot and of the held objects, to the referee; then
        which objects the fingers hold and how far a released one fell."""
        points = list(self.pb.getContactPoints(bodyA=self.robot))
        for info in self.objects.values():
            if info.held:
                points += self.pb.getContactPoints(bodyA=info.uid)
        contacts, fingers_on = [], {}
        for c in points:
            if c[8] >= 0.0:
                continue
            a, b = self._contact_side(c[1], c[3]), self._contact_side(c[2], c[4])
            if a is None or b is None or (a[0] == ROBOT and b[0] == ROBOT and c[3] > c[4]):
                continue  # unknown bodies; each self-contact once
            contacts.append(Contact(a[0], a[1], b[0], b[1], b[2], -float(c[8])))
            if a[0] == ROBOT and a[1] in FINGER_LINKS and b[2] == "object":
                fingers_on.setdefault(b[0], set()).add(a[1])
        g = self._gripper_col
        closing, opening = self.target_velocity[g] < 0.0, self.target_velocity[g] > 0.0
        squeezing = closing or self.target_position[g] < self.gripper_width() - SQUEEZE
        held_now = next((o.name for o in self.objects.values() if o.held), "")
        self.referee.step(self.time, contacts, squeezing, self.activity, held_now, opening)
        held = self.referee.held(fingers_on)
        for info in self.objects.values():
            self._track_drop(info, info.name in held)

    def _contact_side(self, uid: int, link: int) -> tuple[str, str, str] | None:
        """(body name, link name, kind) of one side of a contact point."""
        if uid == self.robot:
            return ROBOT, self.link_name.get(link, str(link)), "robot"
        info = self.bodies.get(uid)
        return None if info is None else (info.name, "", info.kind)

    def _track_drop(self, info: BodyInfo, held: bool) -> None:
        """Held or not; the drop of a released object is measured once it rests."""
        if info.held and not held:
            info.falling_from = self.body_min_z(info.uid)
        info.held = held
        if info.falling_from is not None and not held:
            lin, ang = self.body_velocity(info.uid)
            if np.linalg.norm(lin) < REST_SPEED and np.linalg.norm(ang) < 0.05:
                drop = info.falling_from - self.body_min_z(info.uid)
                info.max_drop = max(info.max_drop, drop)
                info.falling_from = None
        elif held:
            info.falling_from = None
            info.max_drop = 0.0  # the drop counts from the last release on

    def close(self) -> None:
        if self.cid is not None and self.pb.isConnected():
            self.pb.disconnect()
        self.cid = None
        self._tmpdir.cleanup()


class Conveyor:
    """The belt of task 6: a box on the table whose surface carries what lies on it.

    Bullet has no moving surfaces, so the belt is a static box without friction and its
    pull is modelled as Coulomb friction (coefficient `friction`, 0.3 for leather)
    towards the belt's velocity, applied to every object touching it. The belt starts
    `upstream_length` before the drop point and runs `length` along its direction; its
    top is at the drop point's height. Cube i (from 0) is dropped from `drop_height`
    above the belt at the drop point plus a uniform deviation, and sets the belt speed
    to start + (end - start) * i / (n - 1).
    """

    RELAX_TIME = 0.02  # s: how fast friction brings an object to the belt's speed

    def __init__(self, world: World):
        self.world = world
        belt = world.scene.description.conveyor_belt
        internal = world.scene.internal.get("conveyor_belt", {}) or {}
        self.spec = belt
        self.friction = float(internal.get("friction", 0.3))
        self.drop_height = float(internal.get("drop_height", 0.02))
        self.yaw_deviation = float(internal.get("drop_yaw_deviation", 0.0))
        upstream = float(internal.get("upstream_length", 0.1))
        seed = internal.get("drop_seed")
        self.rng = np.random.default_rng([world.seed if seed is None else int(seed), 2])
        d = belt.direction
        drop = np.asarray(belt.drop_center_point, dtype=float)
        centre = drop + d * (belt.length / 2.0 - upstream)
        centre[2] = drop[2] / 2.0
        yaw = float(np.arctan2(d[1], d[0]))
        shape = [{"type": "box", "size": [belt.length, belt.width, drop[2]], "pose": [0] * 6}]
        self.body = world._load_body(
            "conveyor_belt",
            "belt",
            shape,
            (0.15, 0.15, 0.15, 1.0),
            [*centre.tolist(), 0.0, 0.0, yaw],
            True,
            0.0,
        )
        self.velocity = np.zeros(3)
        self.dropped = 0
        objects = world.scene.description.objects
        zones = world.scene.description.target_zones.values()
        self.base_name = next(
            (z.expected_object for z in zones if z.expected_object not in objects), "conveyor_cube"
        )
        self.names: list[str] = []

    def speed_for(self, i: int) -> float:
        n = max(1, self.spec.n_objects - 1)
        return self.spec.start_speed + (self.spec.end_speed - self.spec.start_speed) * i / n

    def drop_next(self) -> str:
        if self.dropped >= self.spec.n_objects:
            raise ValueError(f"all {self.spec.n_objects} objects were dropped")
        i = self.dropped
        template = self.spec.object_template
        dev = np.asarray(self.spec.drop_deviation, dtype=float)
        pos = np.asarray(self.spec.drop_center_point, dtype=float) + self.rng.uniform(-dev, dev)
        lo, _hi = template.extents
        pos[2] = self.spec.drop_center_point[2] + self.drop_height - lo[2]
        yaw = self.rng.uniform(-self.yaw_deviation, self.yaw_deviation)
        name = f"{self.base_name}_{i + 1}"
        self.names.append(name)
        shapes = [sh.to_dict() for sh in template.shapes]
        self.world.add_object(name, shapes, template.color, [*pos.tolist(), 0.0, 0.0, yaw])
        self.velocity = self.spec.direction * self.speed_for(i)
        self.dropped += 1
        return name

    def drive(self) -> None:
        w = self.world
        touching = {c[2] for c in w.pb.getContactPoints(bodyA=self.body.uid)}
        g = w.gravity
        for uid in touching:
            info = w.bodies.get(uid)
            if info is None or info.kind != "object":
                continue
            lin, _ = w.body_velocity(uid)
            rel = self.velocity - lin
            rel[2] = 0.0
            force = info.mass * rel / self.RELAX_TIME
            cap = self.friction * info.mass * g
            norm = float(np.linalg.norm(force))
            if norm > cap:
                force *= cap / norm
            pos, _ = w.pb.getBasePositionAndOrientation(uid)
            w.pb.applyExternalForce(uid, -1, force.tolist(), pos, pb.WORLD_FRAME)
