"""The public part of a scene description, typed and validated.

``TaskDescription.from_yaml(text, source)`` parses the YAML that ``start_simulator``
returns (the scene's ``public_description``, includes already resolved) once, checks every
key, type, length and range, and raises :class:`DescriptionError` naming the key path of
the first problem.  Every framework node uses it instead of reading YAML by hand; the
simulator uses it to build its world.  The schema is documented in the package README.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
import yaml

from . import geometry, robot
from .colors import hex_to_rgb, nearest_color_name, normalize_hex
from .errors import DescriptionError
from .poses import pose_to_matrix

Vec = tuple[float, ...]
ZERO_POSE: Vec = (0.0,) * 6
CONVEYOR_WIDTH_DEFAULT = 0.3
SHAPE_TYPES = ("box", "cylinder")
# The largest magnitude of any number: every quantity is in SI units (m, rad, s, kg/m³,
# Hz), the largest of our scenes a density of 2700; a bigger one is a mistake (a box of
# 1e300 m, a zone a thousand kilometres off the table).
MAX_MAGNITUDE = 1e6
MAX_IMAGE_SIDE = 4096  # px: a camera image's width and height (the host renders them)


class _Parser:
    """Typed access to plain YAML data that reports errors by key path."""

    def __init__(self, source: str):
        self.source = source

    def error(self, key: str, message: str) -> DescriptionError:
        return DescriptionError(key, message, self.source)

    def mapping(self, value, key, required=(), optional=()) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"must be a mapping, got {_kind(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.error(key, f"keys must be strings, got {k!r}")
        allowed = set(required) | set(optional)
        if allowed:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.error(
                    _join(key, unknown[0]),
                    f"unknown key (allowed: {', '.join(sorted(allowed))})",
                )
        for k in required:
            if k not in value:
                raise self.error(_join(key, k), "missing")
        return value

    def named_mapping(self, value, key) -> dict:
        if value is None:
            return {}
        return self.mapping(value, key)

    def string(self, value, key, allow_empty=True) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_kind(value)}")
        if not allow_empty and not value.strip():
            raise self.error(key, "must not be empty")
        return value

    def number(self, value, key, low=None, high=None, low_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"must be a number, got {_kind(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.error(key, f"must be finite, got {x}")
        if abs(x) > MAX_MAGNITUDE:
            raise self.error(key, f"must be within ±{MAX_MAGNITUDE:g}, got {x:g}")
        if low is not None and (x < low or (low_open and x <= low)):
            raise self.error(key, f"must be {'>' if low_open else '>='} {low}, got {x}")
        if high is not None and x > high:
            raise self.error(key, f"must be <= {high}, got {x}")
        return x

    def integer(self, value, key, low=None, high=MAX_MAGNITUDE) -> int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"must be an integer, got {_kind(value)}")
        if isinstance(value, float) and not value.is_integer():
            raise self.error(key, f"must be an integer, got {value}")
        n = int(value)
        if low is not None and n < low:
            raise self.error(key, f"must be >= {low}, got {n}")
        if n > high:
            raise self.error(key, f"must be <= {high:g}, got {n:g}")
        return n

    def vector(self, value, key, n, low=None, high=None, low_open=False) -> Vec:
        if not isinstance(value, list | tuple):
            raise self.error(key, f"must be a list of {n} numbers, got {_kind(value)}")
        if len(value) != n:
            raise self.error(key, f"must have {n} entries, got {len(value)}")
        return tuple(
            self.number(v, f"{key}[{i}]", low, high, low_open) for i, v in enumerate(value)
        )

    def pose(self, value, key) -> Vec:
        return self.vector(value, key, 6)

    def color(self, value, key) -> str:
        try:
            return normalize_hex(value)
        except ValueError as exc:
            raise self.error(key, str(exc)) from None


def _kind(value) -> str:
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {value!r}"[:80]


def _join(key: str, sub) -> str:
    return f"{key}.{sub}" if key else str(sub)


def _list(v: Vec) -> list[float]:
    return [float(x) for x in v]


# --- parts ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Shape:
    """One primitive of an object: a box (``size``) or a cylinder along its z (``radius``,
    ``length``), centred at ``pose`` in the object frame, of uniform ``density`` (kg/m³)."""

    type: str
    pose: Vec
    density: float
    size: Vec | None = None
    radius: float | None = None
    length: float | None = None

    @property
    def matrix(self) -> np.ndarray:
        return pose_to_matrix(self.pose)

    @property
    def volume(self) -> float:
        if self.type == "box":
            return geometry.box_volume(self.size)
        return geometry.cylinder_volume(self.radius, self.length)

    @property
    def mass(self) -> float:
        return self.volume * self.density

    @property
    def inertia(self) -> np.ndarray:
        """Inertia about the shape's centre, in the shape's axes."""
        if self.type == "box":
            return geometry.box_inertia(self.mass, self.size)
        return geometry.cylinder_inertia(self.mass, self.radius, self.length)

    @property
    def box_size(self) -> np.ndarray:
        """Edges of the smallest box around the shape, along the shape's own axes."""
        if self.type == "box":
            return np.asarray(self.size, dtype=float)
        return np.array([2 * self.radius, 2 * self.radius, self.length], dtype=float)

    def bounds(self, T=None) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned (lo, hi) of the shape in the object frame (or posed by T @ pose)."""
        M = self.matrix if T is None else np.asarray(T) @ self.matrix
        if self.type == "box":
            return geometry.box_bounds(self.size, M)
        return geometry.cylinder_bounds(self.radius, self.length, M)

    def to_dict(self) -> dict:
        d: dict = {"type": self.type}
        if self.type == "box":
            d["size"] = _list(self.size)
        else:
            d["radius"] = float(self.radius)
            d["length"] = float(self.length)
        d["pose"] = _list(self.pose)
        d["density"] = float(self.density)
        return d


# A log file name: no directory part (the host writes it inside its log folder), not hidden.
LOG_FILENAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")


def _parse_log_filename(p: _Parser, value) -> str:
    name = p.string(value, "log_filename")
    if name and not LOG_FILENAME.fullmatch(name):
        raise p.error(
            "log_filename",
            "must be a plain file name (letters, digits, '.', '_', '-'; no directory, not "
            f"starting with '.'), got {name!r}",
        )
    return name


def _parse_shapes(p: _Parser, value, key, allow_empty=False) -> tuple[Shape, ...]:
    if not isinstance(value, list):
        raise p.error(key, f"must be a list of shapes, got {_kind(value)}")
    if not value and not allow_empty:
        raise p.error(key, "must list at least one shape")
    shapes = []
    for i, s in enumerate(value):
        k = f"{key}[{i}]"
        p.mapping(
            s, k, required=("type",), optional=("size", "radius", "length", "pose", "density")
        )
        kind = s["type"]
        if kind not in SHAPE_TYPES:
            raise p.error(f"{k}.type", f"must be one of {', '.join(SHAPE_TYPES)}, got {kind!r}")
        if "density" not in s:
            raise p.error(f"{k}.density", "missing")
        density = p.number(s["density"], f"{k}.density", 0.0, low_open=True)
        pose = p.pose(s.get("pose", list(ZERO_POSE)), f"{k}.pose")
        if kind == "box":
            for extra in ("radius", "length"):
                if extra in s:
                    raise p.error(f"{k}.{extra}", "not a key of a box (a box has size)")
            if "size" not in s:
                raise p.error(f"{k}.size", "missing")
            size = p.vector(s["size"], f"{k}.size", 3, 0.0, low_open=True)
            shapes.append(Shape("box", pose, density, size=size))
        else:
            if "size" in s:
                raise p.error(f"{k}.size", "not a key of a cylinder (it has radius and length)")
            for req in ("radius", "length"):
                if req not in s:
                    raise p.error(f"{k}.{req}", "missing")
            radius = p.number(s["radius"], f"{k}.radius", 0.0, low_open=True)
            length = p.number(s["length"], f"{k}.length", 0.0, low_open=True)
            shapes.append(Shape("cylinder", pose, density, radius=radius, length=length))
    return tuple(shapes)


def _shapes_mass_properties(shapes) -> tuple[float, np.ndarray, np.ndarray]:
    return geometry.combine_inertias((s.mass, s.matrix, s.inertia) for s in shapes)


def _shapes_bounds(shapes) -> tuple[np.ndarray, np.ndarray]:
    if not shapes:
        return np.zeros(3), np.zeros(3)
    boxes = [s.bounds() for s in shapes]
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


@dataclass(frozen=True)
class ObjectDescription:
    """An object: a colour and a list of shapes in the object's own frame."""

    name: str
    color: str
    shapes: tuple[Shape, ...]
    description: str = ""
    surface_material: str = ""

    @property
    def rgb(self) -> tuple[float, float, float]:
        return hex_to_rgb(self.color)

    @property
    def color_name(self) -> str:
        """The nearest of the six named colours."""
        return nearest_color_name(self.rgb)

    @property
    def mass(self) -> float:
        return sum(s.mass for s in self.shapes)

    @property
    def center_of_mass(self) -> np.ndarray:
        return _shapes_mass_properties(self.shapes)[1]

    @property
    def inertia(self) -> np.ndarray:
        """Inertia about the centre of mass, in the object frame's axes."""
        return _shapes_mass_properties(self.shapes)[2]

    @property
    def extents(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lo, hi) in the object frame."""
        return _shapes_bounds(self.shapes)

    @property
    def size(self) -> np.ndarray:
        lo, hi = self.extents
        return hi - lo

    def to_dict(self) -> dict:
        return {
            "color": self.color,
            "description": self.description,
            "surface_material": self.surface_material,
            "shape": [s.to_dict() for s in self.shapes],
        }


_OBJECT_KEYS = ("color", "description", "surface_material", "shape")


def _parse_object(p: _Parser, name: str, value, key) -> ObjectDescription:
    p.mapping(value, key, required=("color", "shape"), optional=_OBJECT_KEYS)
    return ObjectDescription(
        name=name,
        color=p.color(value["color"], f"{key}.color"),
        shapes=_parse_shapes(p, value["shape"], f"{key}.shape"),
        description=p.string(value.get("description", ""), f"{key}.description"),
        surface_material=p.string(value.get("surface_material", ""), f"{key}.surface_material"),
    )


@dataclass(frozen=True)
class TargetZone:
    name: str
    expected_object: str
    target_position: Vec
    max_distance: float

    def to_dict(self) -> dict:
        return {
            "expected_object": self.expected_object,
            "target_position": _list(self.target_position),
            "max_distance": float(self.max_distance),
        }


@dataclass(frozen=True)
class Mast:
    """The camera mast: world → mast_base (base_pose) → pan_tilt_base; pan and tilt limits."""

    base_pose: Vec
    pan_tilt_base: Vec
    speed_limit: Vec
    acceleration_limit: Vec

    def to_dict(self) -> dict:
        return {
            "base_pose": _list(self.base_pose),
            "pan_tilt_base": _list(self.pan_tilt_base),
            "speed_limit": _list(self.speed_limit),
            "acceleration_limit": _list(self.acceleration_limit),
        }


@dataclass(frozen=True)
class Robot:
    """The arm: world → axes_base (pose); lwr_link_7 → gripper_base → tcp; limits."""

    pose: Vec
    speed_limit: Vec
    acceleration_limit: Vec
    gripper_speed_limit: float
    gripper_acceleration_limit: float
    gripper_pose: Vec
    gripper_tcp: Vec

    def to_dict(self) -> dict:
        return {
            "pose": _list(self.pose),
            "speed_limit": _list(self.speed_limit),
            "acceleration_limit": _list(self.acceleration_limit),
            "gripper_speed_limit": float(self.gripper_speed_limit),
            "gripper_acceleration_limit": float(self.gripper_acceleration_limit),
            "gripper_pose": _list(self.gripper_pose),
            "gripper_tcp": _list(self.gripper_tcp),
        }


@dataclass(frozen=True)
class TwoAxesTable:
    speed_limit: Vec
    acceleration_limit: Vec

    @property
    def locked(self) -> bool:
        return all(v == 0.0 for v in self.speed_limit)

    def to_dict(self) -> dict:
        return {
            "speed_limit": _list(self.speed_limit),
            "acceleration_limit": _list(self.acceleration_limit),
        }


@dataclass(frozen=True)
class Sensor:
    """A camera.  ``pose`` is relative to ``parent_frame``: the camera named by
    ``relative_to`` if set, else its mount (cam_tilt_link or gripper_base).  The camera
    frame is x forward, y left, z up; ``<name>_optical`` is z forward, x right, y down."""

    name: str
    pose: Vec
    relative_to: str | None
    update_rate: float
    horizontal_fov: float
    width: int
    height: int
    clip_near: float = robot.CAMERA_CLIP_NEAR
    clip_far: float = robot.CAMERA_CLIP_FAR

    @property
    def parent_frame(self) -> str:
        return self.relative_to or robot.CAMERA_MOUNTS[self.name]

    @property
    def optical_frame(self) -> str:
        return robot.optical_frame(self.name)

    @property
    def is_depth(self) -> bool:
        return self.name in robot.DEPTH_CAMERAS

    @property
    def focal_length(self) -> float:
        """Focal length in pixels (square pixels) from the horizontal field of view."""
        return self.width / 2.0 / math.tan(self.horizontal_fov / 2.0)

    @property
    def vertical_fov(self) -> float:
        return 2.0 * math.atan(self.height / 2.0 / self.focal_length)

    def to_dict(self) -> dict:
        d: dict = {"update_rate": float(self.update_rate)}
        if self.relative_to:
            d["relative_pose"] = {"from": self.relative_to, "pose": _list(self.pose)}
        else:
            d["pose"] = _list(self.pose)
        d["camera"] = {
            "horizontal_fov": float(self.horizontal_fov),
            "image": {"width": int(self.width), "height": int(self.height)},
            "clip": {"near": float(self.clip_near), "far": float(self.clip_far)},
        }
        return d


@dataclass(frozen=True)
class Table:
    """The table top: centred at the world origin, top at z = 0."""

    size: Vec = robot.TABLE_SIZE_DEFAULT

    def to_dict(self) -> dict:
        return {"size": _list(self.size)}


@dataclass(frozen=True)
class PuzzleFixture:
    pose: Vec
    shapes: tuple[Shape, ...] = ()

    @property
    def extents(self) -> tuple[np.ndarray, np.ndarray]:
        return _shapes_bounds(self.shapes)

    def to_dict(self) -> dict:
        return {"pose": _list(self.pose), "shape": [s.to_dict() for s in self.shapes]}


@dataclass(frozen=True)
class ConveyorBelt:
    """The belt runs from ``drop_center_point`` along ``move_direction_and_length``."""

    move_direction_and_length: Vec
    drop_center_point: Vec
    drop_deviation: Vec
    start_speed: float
    end_speed: float
    n_objects: int
    object_template: ObjectDescription
    width: float = CONVEYOR_WIDTH_DEFAULT

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.move_direction_and_length))

    @property
    def direction(self) -> np.ndarray:
        v = np.asarray(self.move_direction_and_length)
        return v / np.linalg.norm(v)

    def to_dict(self) -> dict:
        return {
            "move_direction_and_length": _list(self.move_direction_and_length),
            "drop_center_point": _list(self.drop_center_point),
            "drop_deviation": _list(self.drop_deviation),
            "start_speed": float(self.start_speed),
            "end_speed": float(self.end_speed),
            "n_objects": int(self.n_objects),
            "object_template": self.object_template.to_dict(),
            "width": float(self.width),
        }


@dataclass(frozen=True)
class JointLimit:
    """Effective limits of one joint: the robot's, lowered by the scene's."""

    lower: float
    upper: float
    velocity: float
    acceleration: float
    effort: float


# --- the description --------------------------------------------------------------------
TOP_LEVEL_KEYS = (
    "task_name",
    "description",
    "log_filename",
    "time_limit",
    "mast_of_cam",
    "objects",
    "target_zones",
    "robot",
    "two_axes_table",
    "sensors",
    "table",
    "puzzle_fixture",
    "relative_puzzle_part_target_poses",
    "conveyor_belt",
)
REQUIRED_KEYS = ("task_name", "robot", "mast_of_cam")


@dataclass(frozen=True)
class TaskDescription:
    """The validated public description of one scene."""

    task_name: str
    robot: Robot
    mast_of_cam: Mast
    two_axes_table: TwoAxesTable
    objects: dict[str, ObjectDescription] = field(default_factory=dict)
    target_zones: dict[str, TargetZone] = field(default_factory=dict)
    sensors: dict[str, Sensor] = field(default_factory=dict)
    table: Table = field(default_factory=Table)
    puzzle_fixture: PuzzleFixture | None = None
    relative_puzzle_part_target_poses: dict[str, Vec] = field(default_factory=dict)
    conveyor_belt: ConveyorBelt | None = None
    description: str = ""
    log_filename: str = ""
    time_limit: float = robot.TIME_LIMIT_DEFAULT
    source: str = field(default="", compare=False)

    # --- construction
    @classmethod
    def from_yaml(cls, text: str, source: str = "") -> TaskDescription:
        """Parse YAML text (``yaml.safe_load``) of the public description."""
        if not isinstance(text, str | bytes):
            raise DescriptionError("", f"YAML text expected, got {_kind(text)}", source)
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise DescriptionError("", f"not valid YAML: {exc}", source) from None
        return cls.from_dict(data, source)

    @classmethod
    def from_dict(cls, data, source: str = "") -> TaskDescription:
        """Validate plain data (as ``yaml.safe_load`` returns it)."""
        p = _Parser(source)
        if isinstance(data, dict) and "public_description" in data:
            raise p.error(
                "public_description",
                "this is a whole scene file; pass its public_description (includes resolved)",
            )
        p.mapping(data, "", required=REQUIRED_KEYS, optional=TOP_LEVEL_KEYS)
        objects = {
            name: _parse_object(p, name, v, f"objects.{name}")
            for name, v in p.named_mapping(data.get("objects"), "objects").items()
        }
        conveyor = _parse_conveyor(p, data.get("conveyor_belt"))
        zones = _parse_zones(p, data.get("target_zones"), objects, conveyor)
        fixture = None
        if data.get("puzzle_fixture") is not None:
            v = p.mapping(
                data["puzzle_fixture"], "puzzle_fixture", required=("pose",), optional=("shape",)
            )
            fixture = PuzzleFixture(
                pose=p.pose(v["pose"], "puzzle_fixture.pose"),
                shapes=_parse_shapes(p, v.get("shape", []), "puzzle_fixture.shape", True),
            )
        part_poses = {}
        key = "relative_puzzle_part_target_poses"
        for name, v in p.named_mapping(data.get(key), key).items():
            if name not in objects:
                raise p.error(f"{key}.{name}", "names no object of the scene")
            part_poses[name] = p.pose(v, f"{key}.{name}")
        if part_poses and fixture is None:
            raise p.error("puzzle_fixture", f"missing (needed by {key})")
        return cls(
            task_name=p.string(data["task_name"], "task_name", allow_empty=False),
            description=p.string(data.get("description", ""), "description"),
            log_filename=_parse_log_filename(p, data.get("log_filename", "")),
            time_limit=p.number(
                data.get("time_limit", robot.TIME_LIMIT_DEFAULT), "time_limit", 0.0, low_open=True
            ),
            robot=_parse_robot(p, data["robot"]),
            mast_of_cam=_parse_mast(p, data["mast_of_cam"]),
            two_axes_table=_parse_axes(p, data.get("two_axes_table")),
            objects=objects,
            target_zones=zones,
            sensors=_parse_sensors(p, data.get("sensors")),
            table=_parse_table(p, data.get("table")),
            puzzle_fixture=fixture,
            relative_puzzle_part_target_poses=part_poses,
            conveyor_belt=conveyor,
            source=source,
        )

    # --- derived
    @property
    def axes_locked(self) -> bool:
        """True when the scene's two_axes_table speed limits are both zero (7-DOF tasks)."""
        return self.two_axes_table.locked

    @property
    def joint_limits(self) -> dict[str, JointLimit]:
        """Per joint (all 12, interface order): position from the robot; velocity and
        acceleration the scene's (which validation keeps at or below the robot's)."""
        vel = dict(zip(robot.AXIS_JOINTS, self.two_axes_table.speed_limit, strict=True))
        acc = dict(zip(robot.AXIS_JOINTS, self.two_axes_table.acceleration_limit, strict=True))
        vel.update(zip(robot.ARM_JOINTS, self.robot.speed_limit, strict=True))
        acc.update(zip(robot.ARM_JOINTS, self.robot.acceleration_limit, strict=True))
        vel[robot.GRIPPER_JOINT] = self.robot.gripper_speed_limit
        acc[robot.GRIPPER_JOINT] = self.robot.gripper_acceleration_limit
        vel.update(zip(robot.CAMERA_JOINTS, self.mast_of_cam.speed_limit, strict=True))
        acc.update(zip(robot.CAMERA_JOINTS, self.mast_of_cam.acceleration_limit, strict=True))
        return {
            j: JointLimit(
                lower=robot.POSITION_LIMITS[j][0],
                upper=robot.POSITION_LIMITS[j][1],
                velocity=vel[j],
                acceleration=acc[j],
                effort=robot.TORQUE_LIMITS[j],
            )
            for j in robot.JOINT_NAMES
        }

    @property
    def locked_joints(self) -> tuple[str, ...]:
        """Joints whose scene speed limit is zero."""
        return tuple(j for j, lim in self.joint_limits.items() if lim.velocity == 0.0)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(self.objects)

    def objects_of_color(self, color_name: str) -> tuple[ObjectDescription, ...]:
        return tuple(o for o in self.objects.values() if o.color_name == color_name)

    # --- serialisation
    def to_dict(self) -> dict:
        """Plain data that ``from_dict`` turns back into an equal description (every
        default written out)."""
        d: dict = {
            "task_name": self.task_name,
            "description": self.description,
            "log_filename": self.log_filename,
            "time_limit": float(self.time_limit),
            "mast_of_cam": self.mast_of_cam.to_dict(),
            "objects": {n: o.to_dict() for n, o in self.objects.items()},
            "target_zones": {n: z.to_dict() for n, z in self.target_zones.items()},
            "robot": self.robot.to_dict(),
            "two_axes_table": self.two_axes_table.to_dict(),
            "sensors": {n: s.to_dict() for n, s in self.sensors.items()},
            "table": self.table.to_dict(),
        }
        if self.puzzle_fixture is not None:
            d["puzzle_fixture"] = self.puzzle_fixture.to_dict()
        if self.relative_puzzle_part_target_poses:
            d["relative_puzzle_part_target_poses"] = {
                n: _list(v) for n, v in self.relative_puzzle_part_target_poses.items()
            }
        if self.conveyor_belt is not None:
            d["conveyor_belt"] = self.conveyor_belt.to_dict()
        return d

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)


# --- section parsers --------------------------------------------------------------------
def _limited(p: _Parser, value, key, joints, table, allow_zero) -> Vec:
    """A per-joint limit vector, each entry within (0 or >0) .. the robot's own limit."""
    vals = p.vector(value, key, len(joints), 0.0, low_open=not allow_zero)
    for i, (j, v) in enumerate(zip(joints, vals, strict=True)):
        cap = table[j]
        if v > cap + 1e-9:
            raise p.error(f"{key}[{i}]", f"{v} exceeds the robot's limit of {j} ({cap})")
    return vals


def _limited_scalar(p: _Parser, value, key, joint, table) -> float:
    v = p.number(value, key, 0.0, low_open=True)
    if v > table[joint] + 1e-9:
        raise p.error(key, f"{v} exceeds the robot's limit of {joint} ({table[joint]})")
    return v


def _default(joints, table) -> list[float]:
    return [table[j] for j in joints]


def _parse_robot(p: _Parser, value) -> Robot:
    keys = (
        "pose",
        "speed_limit",
        "acceleration_limit",
        "gripper_speed_limit",
        "gripper_acceleration_limit",
        "gripper_pose",
        "gripper_tcp",
    )
    v = p.mapping(value, "robot", required=("pose",), optional=keys)
    arm = robot.ARM_JOINTS
    g = robot.GRIPPER_JOINT
    speed = _limited(
        p,
        v.get("speed_limit", _default(arm, robot.VELOCITY_LIMITS)),
        "robot.speed_limit",
        arm,
        robot.VELOCITY_LIMITS,
        False,
    )
    accel = _limited(
        p,
        v.get("acceleration_limit", _default(arm, robot.ACCELERATION_LIMITS)),
        "robot.acceleration_limit",
        arm,
        robot.ACCELERATION_LIMITS,
        False,
    )
    gspeed = _limited_scalar(
        p,
        v.get("gripper_speed_limit", robot.VELOCITY_LIMITS[g]),
        "robot.gripper_speed_limit",
        g,
        robot.VELOCITY_LIMITS,
    )
    gaccel = _limited_scalar(
        p,
        v.get("gripper_acceleration_limit", robot.ACCELERATION_LIMITS[g]),
        "robot.gripper_acceleration_limit",
        g,
        robot.ACCELERATION_LIMITS,
    )
    return Robot(
        pose=p.pose(v["pose"], "robot.pose"),
        speed_limit=speed,
        acceleration_limit=accel,
        gripper_speed_limit=gspeed,
        gripper_acceleration_limit=gaccel,
        gripper_pose=p.pose(v.get("gripper_pose", list(ZERO_POSE)), "robot.gripper_pose"),
        gripper_tcp=p.pose(
            v.get("gripper_tcp", [0.0, 0.0, robot.GRIPPER_TCP_DEFAULT, 0.0, 0.0, 0.0]),
            "robot.gripper_tcp",
        ),
    )


def _parse_mast(p: _Parser, value) -> Mast:
    cams = robot.CAMERA_JOINTS
    v = p.mapping(
        value,
        "mast_of_cam",
        required=("base_pose", "pan_tilt_base"),
        optional=("speed_limit", "acceleration_limit"),
    )
    return Mast(
        base_pose=p.pose(v["base_pose"], "mast_of_cam.base_pose"),
        pan_tilt_base=p.pose(v["pan_tilt_base"], "mast_of_cam.pan_tilt_base"),
        speed_limit=_limited(
            p,
            v.get("speed_limit", _default(cams, robot.VELOCITY_LIMITS)),
            "mast_of_cam.speed_limit",
            cams,
            robot.VELOCITY_LIMITS,
            True,
        ),
        acceleration_limit=_limited(
            p,
            v.get("acceleration_limit", _default(cams, robot.ACCELERATION_LIMITS)),
            "mast_of_cam.acceleration_limit",
            cams,
            robot.ACCELERATION_LIMITS,
            False,
        ),
    )


def _parse_axes(p: _Parser, value) -> TwoAxesTable:
    axes = robot.AXIS_JOINTS
    v = p.mapping(
        {} if value is None else value,
        "two_axes_table",
        optional=("speed_limit", "acceleration_limit"),
    )
    return TwoAxesTable(
        speed_limit=_limited(
            p,
            v.get("speed_limit", _default(axes, robot.VELOCITY_LIMITS)),
            "two_axes_table.speed_limit",
            axes,
            robot.VELOCITY_LIMITS,
            True,
        ),
        acceleration_limit=_limited(
            p,
            v.get("acceleration_limit", _default(axes, robot.ACCELERATION_LIMITS)),
            "two_axes_table.acceleration_limit",
            axes,
            robot.ACCELERATION_LIMITS,
            False,
        ),
    )


def _parse_zones(p: _Parser, value, objects, conveyor) -> dict[str, TargetZone]:
    zones = {}
    for name, v in p.named_mapping(value, "target_zones").items():
        k = f"target_zones.{name}"
        p.mapping(v, k, required=("expected_object", "target_position", "max_distance"))
        expected = p.string(v["expected_object"], f"{k}.expected_object", allow_empty=False)
        if expected not in objects and conveyor is None:
            raise p.error(f"{k}.expected_object", f"names no object of the scene: {expected!r}")
        zones[name] = TargetZone(
            name=name,
            expected_object=expected,
            target_position=p.vector(v["target_position"], f"{k}.target_position", 3),
            max_distance=p.number(v["max_distance"], f"{k}.max_distance", 0.0, low_open=True),
        )
    return zones


def _parse_sensors(p: _Parser, value) -> dict[str, Sensor]:
    raw = p.named_mapping(value, "sensors")
    sensors = {}
    for name, v in raw.items():
        k = f"sensors.{name}"
        if name not in robot.CAMERA_MOUNTS:
            raise p.error(k, f"unknown camera (known: {', '.join(robot.CAMERA_NAMES)})")
        p.mapping(v, k, optional=("update_rate", "pose", "relative_pose", "camera"))
        if ("pose" in v) == ("relative_pose" in v):
            raise p.error(k, "needs exactly one of pose and relative_pose")
        relative_to = None
        if "pose" in v:
            pose = p.pose(v["pose"], f"{k}.pose")
        else:
            rel = p.mapping(v["relative_pose"], f"{k}.relative_pose", required=("from", "pose"))
            relative_to = p.string(rel["from"], f"{k}.relative_pose.from", allow_empty=False)
            if relative_to not in raw or relative_to == name:
                raise p.error(f"{k}.relative_pose.from", f"names no other camera: {relative_to!r}")
            pose = p.pose(rel["pose"], f"{k}.relative_pose.pose")
        cam = p.mapping(
            v.get("camera", {}), f"{k}.camera", optional=("horizontal_fov", "image", "clip")
        )
        image = p.mapping(cam.get("image", {}), f"{k}.camera.image", optional=("width", "height"))
        clip = p.mapping(cam.get("clip", {}), f"{k}.camera.clip", optional=("near", "far"))
        near = p.number(
            clip.get("near", robot.CAMERA_CLIP_NEAR), f"{k}.camera.clip.near", 0.0, low_open=True
        )
        far = p.number(
            clip.get("far", robot.CAMERA_CLIP_FAR), f"{k}.camera.clip.far", near, low_open=True
        )
        sensors[name] = Sensor(
            name=name,
            pose=pose,
            relative_to=relative_to,
            update_rate=p.number(
                v.get("update_rate", robot.CAMERA_UPDATE_RATE),
                f"{k}.update_rate",
                0.0,
                low_open=True,
            ),
            horizontal_fov=p.number(
                cam.get("horizontal_fov", robot.CAMERA_HFOV),
                f"{k}.camera.horizontal_fov",
                0.0,
                math.pi,
                low_open=True,
            ),
            width=p.integer(
                image.get("width", robot.CAMERA_WIDTH),
                f"{k}.camera.image.width",
                1,
                MAX_IMAGE_SIDE,
            ),
            height=p.integer(
                image.get("height", robot.CAMERA_HEIGHT),
                f"{k}.camera.image.height",
                1,
                MAX_IMAGE_SIDE,
            ),
            clip_near=near,
            clip_far=far,
        )
    for name, s in sensors.items():
        seen = [name]
        while sensors[seen[-1]].relative_to:
            nxt = sensors[seen[-1]].relative_to
            if nxt in seen:
                raise p.error(
                    f"sensors.{name}.relative_pose.from", f"cycle: {' -> '.join(seen + [nxt])}"
                )
            seen.append(nxt)
        if s.relative_to and robot.CAMERA_MOUNTS[seen[-1]] != robot.CAMERA_MOUNTS[name]:
            raise p.error(
                f"sensors.{name}.relative_pose.from",
                f"{s.relative_to} is not on the same mount ({robot.CAMERA_MOUNTS[name]})",
            )
    return sensors


def _parse_table(p: _Parser, value) -> Table:
    if value is None:
        return Table()
    v = p.mapping(value, "table", optional=("size",))
    return Table(
        size=p.vector(
            v.get("size", list(robot.TABLE_SIZE_DEFAULT)), "table.size", 2, 0.0, low_open=True
        )
    )


def _parse_conveyor(p: _Parser, value) -> ConveyorBelt | None:
    if value is None:
        return None
    k = "conveyor_belt"
    req = (
        "move_direction_and_length",
        "drop_center_point",
        "drop_deviation",
        "start_speed",
        "end_speed",
        "n_objects",
        "object_template",
    )
    v = p.mapping(value, k, required=req, optional=("width",))
    move = p.vector(v["move_direction_and_length"], f"{k}.move_direction_and_length", 3)
    if math.hypot(*move) < 1e-9:
        raise p.error(f"{k}.move_direction_and_length", "must not be zero")
    return ConveyorBelt(
        move_direction_and_length=move,
        drop_center_point=p.vector(v["drop_center_point"], f"{k}.drop_center_point", 3),
        drop_deviation=p.vector(v["drop_deviation"], f"{k}.drop_deviation", 3, 0.0),
        start_speed=p.number(v["start_speed"], f"{k}.start_speed", 0.0),
        end_speed=p.number(v["end_speed"], f"{k}.end_speed", 0.0),
        n_objects=p.integer(v["n_objects"], f"{k}.n_objects", 0),
        object_template=_parse_object(
            p, "object_template", v["object_template"], f"{k}.object_template"
        ),
        width=p.number(v.get("width", CONVEYOR_WIDTH_DEFAULT), f"{k}.width", 0.0, low_open=True),
    )
