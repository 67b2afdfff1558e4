"""The kinematic tree of the robot and the camera mast, as data, with forward kinematics.

``RobotModel.from_description(description, offsets=None)`` builds the tree that the URDF
serialises: links (collision primitives, mass, inertia) and joints (type, parent, child,
origin, axis, limits, mimic).  ``offsets`` maps joint names to ``[dx, dy, dz, droll,
dpitch, dyaw]`` applied on top of the described origin (``origin @ T(offset)``, i.e. in
the joint's own frame): the simulator holds its model off by its hidden calibration
errors this way.  Frame names equal link names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import geometry, robot
from .description import JointLimit, TaskDescription
from .errors import DescriptionError
from .poses import invert_transform, make_transform, pose_to_matrix, rpy_to_matrix

GREY_ARM = (0.82, 0.82, 0.82, 1.0)
GREY_DARK = (0.25, 0.25, 0.25, 1.0)
GREY_MID = (0.5, 0.5, 0.5, 1.0)


@dataclass
class Primitive:
    """A collision primitive: ``box`` (size), ``cylinder`` along its z (radius, length) or
    ``sphere`` (radius), placed by ``origin`` (4x4) in its link frame."""

    type: str
    origin: np.ndarray
    size: tuple[float, float, float] | None = None
    radius: float | None = None
    length: float | None = None

    @property
    def volume(self) -> float:
        if self.type == "box":
            return geometry.box_volume(self.size)
        if self.type == "cylinder":
            return geometry.cylinder_volume(self.radius, self.length)
        return geometry.sphere_volume(self.radius)

    def inertia(self, mass: float) -> np.ndarray:
        if self.type == "box":
            return geometry.box_inertia(mass, self.size)
        if self.type == "cylinder":
            return geometry.cylinder_inertia(mass, self.radius, self.length)
        return geometry.sphere_inertia(mass, self.radius)

    def bounds(self, T=None) -> tuple[np.ndarray, np.ndarray]:
        M = self.origin if T is None else np.asarray(T) @ self.origin
        if self.type == "box":
            return geometry.box_bounds(self.size, M)
        if self.type == "cylinder":
            return geometry.cylinder_bounds(self.radius, self.length, M)
        return geometry.sphere_bounds(self.radius, M)


@dataclass
class Link:
    """A link (= a frame).  ``com`` and ``inertia`` (about the COM, link axes) come from
    spreading ``mass`` over the primitives by volume; links without primitives are
    virtual and carry a tiny point-like inertia."""

    name: str
    primitives: tuple[Primitive, ...] = ()
    mass: float = robot.VIRTUAL_MASS
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-6)
    rgba: tuple[float, float, float, float] = GREY_MID


@dataclass
class Joint:
    """``T_parent_child(q) = origin @ motion(q)``; ``axis`` is in the joint frame."""

    name: str
    type: str  # "fixed", "revolute" or "prismatic"
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    limit: JointLimit | None = None
    mimic: tuple[str, float, float] | None = None  # (joint, multiplier, offset)

    def motion(self, value: float) -> np.ndarray:
        if self.type == "fixed":
            return np.eye(4)
        if self.type == "prismatic":
            return make_transform(t=self.axis * value)
        return make_transform(_axis_angle(self.axis, value))


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array(
        [
            [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
        ]
    )


def _make_link(name, primitives=(), mass=robot.VIRTUAL_MASS, rgba=GREY_MID) -> Link:
    primitives = tuple(primitives)
    if not primitives:
        return Link(name, (), mass, np.zeros(3), np.eye(3) * max(mass, 1e-3) * 1e-3, rgba)
    total_volume = sum(p.volume for p in primitives)
    _, com, inertia = geometry.combine_inertias(
        (mass * p.volume / total_volume, p.origin, p.inertia(mass * p.volume / total_volume))
        for p in primitives
    )
    return Link(name, primitives, mass, com, inertia, rgba)


def _box(size, center=(0.0, 0.0, 0.0)) -> Primitive:
    return Primitive("box", make_transform(t=center), size=tuple(float(s) for s in size))


def _cylinder(radius, z0, z1) -> Primitive:
    return Primitive(
        "cylinder", make_transform(t=(0.0, 0.0, (z0 + z1) / 2.0)), radius=radius, length=z1 - z0
    )


def _sphere(radius, z=0.0) -> Primitive:
    return Primitive("sphere", make_transform(t=(0.0, 0.0, z)), radius=radius)


def _capsule(radius, z0, z1) -> list[Primitive]:
    return [_cylinder(radius, z0, z1), _sphere(radius, z0), _sphere(radius, z1)]


def _robot_limit(joint: str) -> JointLimit:
    lo, hi = robot.POSITION_LIMITS[joint]
    return JointLimit(
        lo,
        hi,
        robot.VELOCITY_LIMITS[joint],
        robot.ACCELERATION_LIMITS[joint],
        robot.TORQUE_LIMITS[joint],
    )


FINGER_LIMIT = JointLimit(
    0.0,
    robot.FINGER_STROKE,
    robot.GRIPPER_VELOCITY * robot.FINGER_MIMIC_MULTIPLIER,
    robot.GRIPPER_ACCELERATION * robot.FINGER_MIMIC_MULTIPLIER,
    robot.GRIPPER_MAX_FORCE,
)
OPTICAL_ROTATION = make_transform(rpy_to_matrix(*robot.OPTICAL_RPY))
_X, _Y, _Z = np.eye(3)


def camera_joint_name(parent: str, camera: str) -> str:
    """Name of the fixed joint that places ``camera`` (or an optical frame) on ``parent``."""
    return f"{parent}_to_{camera}"


class RobotModel:
    """Links and joints (parents before children) and forward kinematics."""

    def __init__(self, links: dict[str, Link], joints: list[Joint], root: str = "world"):
        self.root = root
        self.links = dict(links)
        self.joints = {j.name: j for j in joints}
        self._by_child = {j.child: j for j in joints}
        seen = {root}
        for j in joints:
            if j.parent not in seen:
                raise DescriptionError(j.name, f"parent {j.parent!r} not defined before it")
            if j.child in seen:
                raise DescriptionError(j.name, f"child {j.child!r} already has a parent")
            seen.add(j.child)
        if set(self.links) != seen:
            missing = sorted(set(self.links) ^ seen)
            raise DescriptionError("links", f"links and joints disagree on {missing}")
        self._plan = [
            (j.child, j.parent, j.origin, j.type, j.axis, j.mimic, j.name) for j in joints
        ]
        self.movable_joints = tuple(j.name for j in joints if j.type != "fixed")
        self.mimic_joints = tuple(j.name for j in joints if j.mimic is not None)
        self._arm_chain = self._chain_joints("lwr_base", "tcp") if "tcp" in self.links else []

    # --- construction
    @classmethod
    def from_description(cls, description: TaskDescription, offsets=None) -> RobotModel:
        return build_model(description, offsets)

    # --- queries
    @property
    def frames(self) -> tuple[str, ...]:
        return tuple(self.links)

    def parent_joint(self, frame: str) -> Joint | None:
        self._check_frame(frame)
        return self._by_child.get(frame)

    def chain(self, frame: str) -> list[str]:
        """Frames from the root down to ``frame``."""
        self._check_frame(frame)
        out = [frame]
        while out[-1] != self.root:
            out.append(self._by_child[out[-1]].parent)
        return out[::-1]

    def _check_frame(self, frame: str) -> None:
        if frame not in self.links:
            raise DescriptionError(frame, "unknown frame")

    def _chain_joints(self, ancestor: str, frame: str) -> list[Joint]:
        path = self.chain(frame)
        if ancestor not in path:
            raise DescriptionError(frame, f"is not below {ancestor}")
        return [self._by_child[f] for f in path[path.index(ancestor) + 1 :]]

    # --- joint values
    def joint_values(self, q=None) -> dict[str, float]:
        """Every movable joint's value (mimic joints included) from q: an array of 12 in
        ``JOINT_NAMES`` order or a dict {joint: value} (missing joints are 0)."""
        values = dict.fromkeys(robot.JOINT_NAMES, 0.0)
        if q is None:
            pass
        elif isinstance(q, dict):
            for name, v in q.items():
                if name not in values:
                    hint = " (a mimic joint: set gripper)" if name in self.mimic_joints else ""
                    raise DescriptionError(name, f"not an interface joint{hint}")
                values[name] = float(v)
        else:
            arr = np.asarray(q, dtype=float).reshape(-1)
            if arr.size != robot.N_JOINTS:
                raise DescriptionError(
                    "q", f"needs {robot.N_JOINTS} values in JOINT_NAMES order, got {arr.size}"
                )
            values = dict(zip(robot.JOINT_NAMES, arr.tolist(), strict=True))
        for name in self.mimic_joints:
            src, mult, off = self.joints[name].mimic
            values[name] = values[src] * mult + off
        return values

    # --- kinematics
    def forward(self, q=None) -> dict[str, np.ndarray]:
        """World pose (4x4) of every frame for joint values q (see ``joint_values``)."""
        values = self.joint_values(q)
        out = {self.root: np.eye(4)}
        for child, parent, origin, kind, axis, _mimic, name in self._plan:
            T = out[parent] @ origin
            if kind == "revolute":
                M = np.eye(4)
                M[:3, :3] = _axis_angle(axis, values[name])
                T = T @ M
            elif kind == "prismatic":
                T = T.copy()
                T[:3, 3] += T[:3, :3] @ (axis * values[name])
            out[child] = T
        return out

    def transform(self, parent_frame: str, child_frame: str, q=None) -> np.ndarray:
        """T_parent_child: maps coordinates in child_frame to parent_frame."""
        self._check_frame(parent_frame)
        self._check_frame(child_frame)
        F = self.forward(q)
        return invert_transform(F[parent_frame]) @ F[child_frame]

    def arm_fk(self, q7) -> np.ndarray:
        """lwr_base → tcp for the 7 arm joint values (what get_forward_kinematics answers)."""
        q7 = np.asarray(q7, dtype=float).reshape(-1)
        if q7.size != 7:
            raise DescriptionError("q7", f"needs 7 arm joint values, got {q7.size}")
        values = dict(zip(robot.ARM_JOINTS, q7.tolist(), strict=True))
        T = np.eye(4)
        for j in self._arm_chain:
            T = T @ j.origin
            if j.type == "revolute":
                M = np.eye(4)
                M[:3, :3] = _axis_angle(j.axis, values[j.name])
                T = T @ M
        return T

    def arm_jacobian(self, q7) -> np.ndarray:
        """Geometric Jacobian (6x7: linear rows, then angular) of the TCP in lwr_base."""
        q7 = np.asarray(q7, dtype=float).reshape(-1)
        if q7.size != 7:
            raise DescriptionError("q7", f"needs 7 arm joint values, got {q7.size}")
        values = dict(zip(robot.ARM_JOINTS, q7.tolist(), strict=True))
        T = np.eye(4)
        axes, points = [], []
        for j in self._arm_chain:
            T = T @ j.origin
            if j.type == "revolute":
                axes.append(T[:3, :3] @ j.axis)
                points.append(T[:3, 3].copy())
                M = np.eye(4)
                M[:3, :3] = _axis_angle(j.axis, values[j.name])
                T = T @ M
        tip = T[:3, 3]
        J = np.zeros((6, 7))
        for i, (a, p) in enumerate(zip(axes, points, strict=True)):
            J[:3, i] = np.cross(a, tip - p)
            J[3:, i] = a
        return J


def build_model(description: TaskDescription, offsets=None) -> RobotModel:
    """The robot, gripper, mast and camera tree of a scene (see the module docstring).

    Each part is appended in turn, parents before children, so that the links and joints
    come out in the order ``RobotModel`` checks and the URDF lists them."""
    offset_mats = _offset_matrices(offsets)
    tree = _Tree()
    _add_axes(tree, description.robot)
    _add_arm(tree)
    opening_origin = _add_gripper(tree, description.robot, offset_mats)
    _add_fingers(tree, opening_origin)
    _add_mast(tree, description.mast_of_cam)
    _add_pan_tilt(tree)
    _add_cameras(tree, description.sensors)
    _apply_offsets(tree.joints, offset_mats)
    return RobotModel(tree.links, tree.joints)


@dataclass
class _Tree:
    """The links (by name) and joints of a model being built, both in insertion order."""

    links: dict[str, Link] = field(default_factory=dict)
    joints: list[Joint] = field(default_factory=list)

    def add(self, name, kind, parent, child, origin, axis=_Z, limit=None, mimic=None) -> None:
        """Append a joint; ``axis`` may be any 3-sequence."""
        self.joints.append(
            Joint(name, kind, parent, child, origin, np.asarray(axis, float), limit, mimic)
        )


def _offset_matrices(offsets) -> dict[str, np.ndarray]:
    """``offsets`` ({joint: [dx, dy, dz, droll, dpitch, dyaw]}) as 4x4 matrices, parsed
    before the tree is built because the gripper already needs the TCP's offset."""
    offset_mats = {}
    for name, off in dict(offsets or {}).items():
        try:
            offset_mats[name] = pose_to_matrix(off)
        except ValueError as exc:
            raise DescriptionError(f"offsets.{name}", str(exc)) from None
    return offset_mats


def _add_axes(tree: _Tree, r) -> None:
    """World, the axes' base at the robot pose, and the x and y carriages (prismatic, one
    on the other).  The carriages have no collision shape but a real mass and the inertia
    of a 0.3 x 0.3 x 0.05 slab, so the axes carry dynamics of their own."""
    tree.links["world"] = _make_link("world")
    tree.links["axes_base"] = _make_link("axes_base")
    tree.add("world_to_axes_base", "fixed", "world", "axes_base", pose_to_matrix(r.pose))
    parent = "axes_base"
    for joint, child, axis in (
        ("axis_x", "axis_x_carriage", _X),
        ("axis_y", "axis_y_carriage", _Y),
    ):
        tree.links[child] = Link(
            child,
            (),
            robot.AXIS_CARRIAGE_MASS,
            np.zeros(3),
            geometry.box_inertia(robot.AXIS_CARRIAGE_MASS, (0.3, 0.3, 0.05)),
        )
        tree.add(joint, "prismatic", parent, child, np.eye(4), axis, _robot_limit(joint))
        parent = child


def _arm_link_primitives(i: int) -> list[Primitive]:
    """Collision shapes of LWR link ``i`` (0-based): links 1-5 are capsules reaching up to
    the next joint, link 6 is the wrist sphere with a short stub of link 7's radius, and
    link 7 is the flange disc just below its frame."""
    radius = robot.LWR_LINK_RADII[i]
    if i < 5:
        return _capsule(radius, 0.0, robot.LWR_JOINT_OFFSETS[i + 1])
    if i == 5:
        return [_sphere(radius), _cylinder(robot.LWR_LINK_RADII[6], 0.0, 0.05)]
    return [_cylinder(radius, -0.03, 0.0)]


def _add_arm(tree: _Tree) -> None:
    """The LWR: its base fixed on the y carriage, then the seven revolute links, each
    joint ``LWR_JOINT_OFFSETS[i]`` along z above the previous frame."""
    tree.links["lwr_base"] = _make_link(
        "lwr_base",
        [_cylinder(robot.LWR_BASE_RADIUS, 0.0, robot.LWR_BASE_TO_J1)],
        robot.LWR_BASE_MASS,
        GREY_ARM,
    )
    tree.add("axes_to_lwr_base", "fixed", "axis_y_carriage", "lwr_base", np.eye(4))
    parent = "lwr_base"
    for i, (joint, link) in enumerate(zip(robot.ARM_JOINTS, robot.LWR_LINKS, strict=True)):
        tree.links[link] = _make_link(
            link, _arm_link_primitives(i), robot.LWR_LINK_MASSES[i], GREY_ARM
        )
        tree.add(
            joint,
            "revolute",
            parent,
            link,
            make_transform(t=(0.0, 0.0, robot.LWR_JOINT_OFFSETS[i])),
            robot.LWR_JOINT_AXES[i],
            _robot_limit(joint),
        )
        parent = link


def _add_gripper(tree: _Tree, r, offset_mats: dict[str, np.ndarray]) -> np.ndarray:
    """The gripper body on the flange, its TCP, and the ``gripper`` opening joint (along
    y at the TCP).  Returns the origin of the opening joint, which the fingers share: the
    TCP pose with any ``gripper_base_to_tcp`` offset already applied, so the opening and
    the fingers follow the offset TCP."""
    body = robot.GRIPPER_BODY_SIZE
    tree.links["gripper_base"] = _make_link(
        "gripper_base", [_box(body, (0.0, 0.0, body[2] / 2.0))], robot.GRIPPER_MASS, GREY_DARK
    )
    tree.add(
        "lwr_link_7_to_gripper_base",
        "fixed",
        "lwr_link_7",
        "gripper_base",
        pose_to_matrix(r.gripper_pose),
    )
    tree.links["tcp"] = _make_link("tcp")
    tree.add("gripper_base_to_tcp", "fixed", "gripper_base", "tcp", pose_to_matrix(r.gripper_tcp))
    tcp_origin = pose_to_matrix(r.gripper_tcp) @ offset_mats.get("gripper_base_to_tcp", np.eye(4))
    tree.links["gripper_opening"] = _make_link("gripper_opening")
    tree.add(
        "gripper",
        "prismatic",
        "gripper_base",
        "gripper_opening",
        tcp_origin,
        _Y,
        _robot_limit("gripper"),
    )
    return tcp_origin


def _add_fingers(tree: _Tree, tcp_origin: np.ndarray) -> None:
    """The two fingers: boxes whose tips reach ``FINGER_TIP_BEYOND_TCP`` past the TCP,
    each on a prismatic joint at ``tcp_origin`` moving along +y / -y and mimicking the
    ``gripper`` joint."""
    t, w, length = robot.FINGER_THICKNESS, robot.FINGER_WIDTH, robot.FINGER_LENGTH
    zc = robot.FINGER_TIP_BEYOND_TCP - length / 2.0
    for joint, link, sign in (
        (robot.FINGER_JOINTS[0], robot.FINGER_LINKS[0], 1.0),
        (robot.FINGER_JOINTS[1], robot.FINGER_LINKS[1], -1.0),
    ):
        tree.links[link] = _make_link(
            link, [_box((w, t, length), (0.0, sign * t / 2.0, zc))], robot.FINGER_MASS, GREY_DARK
        )
        tree.add(
            joint,
            "prismatic",
            "gripper_base",
            link,
            tcp_origin,
            sign * _Y,
            FINGER_LIMIT,
            (robot.GRIPPER_JOINT, robot.FINGER_MIMIC_MULTIPLIER, 0.0),
        )


def _add_mast(tree: _Tree, m) -> None:
    """The camera mast at its base pose and the pan-tilt housing on top of it.  The mast
    column runs up to the underside of the 0.04 m housing; when the pan-tilt base is no
    more than 0.05 m above the mast base there is no column and ``mast_base`` is
    virtual."""
    height = m.pan_tilt_base[2]
    if height > 0.05:
        tree.links["mast_base"] = _make_link(
            "mast_base",
            [_cylinder(robot.MAST_RADIUS, 0.0, height - 0.04)],
            robot.MAST_MASS,
            GREY_MID,
        )
    else:
        tree.links["mast_base"] = _make_link("mast_base")
    tree.add("world_to_mast_base", "fixed", "world", "mast_base", pose_to_matrix(m.base_pose))
    tree.links["pan_tilt_base"] = _make_link(
        "pan_tilt_base",
        [_box((0.08, 0.08, 0.04), (0.0, 0.0, -0.02))],
        robot.PAN_TILT_MASS,
        GREY_DARK,
    )
    tree.add(
        "mast_base_to_pan_tilt_base",
        "fixed",
        "mast_base",
        "pan_tilt_base",
        pose_to_matrix(m.pan_tilt_base),
    )


def _add_pan_tilt(tree: _Tree) -> None:
    """The pan (about z) and tilt (about y) joints, both at the pan-tilt base's origin;
    the two shapeless links share the pan-tilt unit's mass."""
    tree.links["cam_pan_link"] = _make_link("cam_pan_link", (), robot.PAN_TILT_MASS / 2.0)
    tree.add(
        "cam_pan",
        "revolute",
        "pan_tilt_base",
        "cam_pan_link",
        np.eye(4),
        _Z,
        _robot_limit("cam_pan"),
    )
    tree.links["cam_tilt_link"] = _make_link("cam_tilt_link", (), robot.PAN_TILT_MASS / 2.0)
    tree.add(
        "cam_tilt",
        "revolute",
        "cam_pan_link",
        "cam_tilt_link",
        np.eye(4),
        _Y,
        _robot_limit("cam_tilt"),
    )


def _add_cameras(tree: _Tree, sensors) -> None:
    """Every camera on its parent frame.  A camera may be placed relative to another
    camera, so the sensors are swept in their described order, each sweep adding those
    whose parent exists, until all are placed; a sweep that places none means a chain
    with no mount."""
    pending = dict(sensors)
    while pending:
        progressed = False
        for name, s in list(pending.items()):
            if s.parent_frame not in tree.links:
                continue
            _add_camera(tree, name, s)
            del pending[name]
            progressed = True
        if not progressed:
            raise DescriptionError(f"sensors.{next(iter(pending))}", "camera chain has no mount")


def _add_camera(tree: _Tree, name: str, s) -> None:
    """One camera frame on ``s.parent_frame`` and its optical frame.  RGB cameras get a
    small 0.1 kg housing box behind the frame; depth cameras are virtual frames."""
    body_prims = [] if s.is_depth else [_box((0.03, 0.06, 0.03), (-0.02, 0.0, 0.0))]
    tree.links[name] = _make_link(
        name, body_prims, 0.1 if body_prims else robot.VIRTUAL_MASS, GREY_DARK
    )
    tree.add(
        camera_joint_name(s.parent_frame, name),
        "fixed",
        s.parent_frame,
        name,
        pose_to_matrix(s.pose),
    )
    optical = robot.optical_frame(name)
    tree.links[optical] = _make_link(optical)
    tree.add(camera_joint_name(name, optical), "fixed", name, optical, OPTICAL_ROTATION.copy())


def _apply_offsets(joints: list[Joint], offset_mats: dict[str, np.ndarray]) -> None:
    """Post-multiply each offset joint's origin by its offset (in the joint's own frame);
    an offset naming no joint of the model is an error."""
    names = {j.name for j in joints}
    for name in offset_mats:
        if name not in names:
            raise DescriptionError(f"offsets.{name}", "names no joint of the model")
    for j in joints:
        if j.name in offset_mats:
            j.origin = j.origin @ offset_mats[j.name]
