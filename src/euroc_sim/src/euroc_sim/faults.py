"""Faults the simulator injects on a schedule in simulated time (ROS-free, no pybullet).

A fault schedule is a YAML file (read with ``yaml.safe_load`` only: no tag is ever
executed) of the form ``{seed: <int, optional>, faults: [<entry>, ...]}``; each entry
has a ``kind`` and that kind's keys (`KINDS`; the format and each kind's rule are in
``src/euroc_sim/README.md``, the reasons in ``docs/euroc_sim.md``). `load_schedule`
reads and validates a file against the scene it will run with and returns a `Schedule`
of one frozen dataclass per entry; anything wrong raises `FaultError` naming the file and
the entry's key (``faults[2].sensor``).

`FaultInjector` holds the schedule's run state. `Simulation` asks it, at each physics
step, whether a slip, an obstacle or a push fires (it acts on the world only through
`World`'s methods), and, at each camera frame and each service call, whether the frame is
withheld or noisier and whether the call is refused or answered late. Every random
choice comes from the schedule's seed (the simulator's when it has none), one stream per
entry. `report` is the ``faults`` section of the host's log: each entry, when it fired
and what it did, or why it never fired. Nothing of it reaches a topic or a service of
the challenge interface.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

from euroc_description import colors, robot
from euroc_sim.errors import SceneError
from euroc_sim.scenes import read_text, yaml_problem

# The interface node's services a fault may hit: every one but save_log, whose refusal
# would cost the run its record (the evaluation's, not the framework's, concern).
SERVICES: tuple[str, ...] = (
    "move_along_joint_path",
    "get_timing_along_joint_path",
    "get_forward_kinematics",
    "search_ik_solution",
    "set_stop_conditions",
    "get_estimated_external_force",
    "set_object_load",
    "enable_servo_mode",
    "set_servo_target",
    "set_sensor_update_divisor",
    "request_next_object",
)
# What a refused call answers: a transient failure as a real cell's controller reports
# one; the text says nothing of a fault (only the host's log marks it "injected").
REFUSAL = "{service}: the robot controller did not accept the request (communication error)"
ANY_OBJECT = "any"
FIRST_GRIP = "first_grip"
MAX_DELAY = 60.0  # wall s: a service_late delay (longer would read as a dead node)
MAX_DISTANCE = 0.5  # m: a push_object distance
MAX_SIZE = 1.0  # m: a side of a new_obstacle
MAX_FACTOR = 100.0  # calibration_scale
SEED_STREAM = 7  # the faults' random streams: default_rng([seed, SEED_STREAM, entry index])

# slip: fires when a held object's lowest point is this high above the table top, the
# object over the table, and the TCP moves at least this fast.
SLIP_MIN_HEIGHT = 0.05  # m
SLIP_MIN_TCP_SPEED = 0.02  # m/s
# new_obstacle: the gap it keeps to every body, zone and the table edge; the step of the
# search along the segment; the disc around the arm's base it stays out of; and the reach
# (horizontal, from where the axes can carry the base) it stays within.
OBSTACLE_CLEARANCE = 0.02  # m
OBSTACLE_STEP = 0.01  # m
BASE_KEEP_OUT = 0.25  # m
REACH = robot.LWR_REACH - robot.LWR_BASE_TO_J2  # m, the arm stretched at shoulder height
OBSTACLE_FALLBACK_COLOR = "808080"  # when the scene's objects have all six colours
# push_object: the gap the moved object keeps to every other body; directions tried.
PUSH_CLEARANCE = 0.01  # m
PUSH_TRIES = 32


class FaultError(SceneError):
    """A fault schedule that cannot be used: ``file``, ``key`` (``faults[1].duration``;
    empty when the whole file is at fault) and ``message``, as for a scene file."""


# --- the schedule's entries ----------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Fault:
    """One entry of a schedule: its position in the list, its kind, and the simulated
    time from which it may fire."""

    index: int
    kind: str
    after: float = 0.0

    def spec(self) -> dict:
        """The entry as the schedule gives it (for the log)."""
        out = {k: v for k, v in asdict(self).items() if k not in ("index", "streams")}
        if out.get("on"):
            del out["after"]  # on: first_grip has no time
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items() if v != ""}


@dataclass(frozen=True, kw_only=True)
class Windowed(Fault):
    """A fault that holds from ``after`` for ``duration`` simulated seconds."""

    duration: float

    def holds(self, t: float) -> bool:
        return self.after <= t < self.after + self.duration


@dataclass(frozen=True, kw_only=True)
class Slip(Windowed):
    pass


@dataclass(frozen=True, kw_only=True)
class CameraDropout(Windowed):
    sensor: str
    streams: tuple[str, ...] = ()  # the description's sensors that ``sensor`` names


@dataclass(frozen=True, kw_only=True)
class CameraNoise(Windowed):
    sensor: str
    streams: tuple[str, ...] = ()
    depth_sigma: float = 0.0  # m
    rgb_sigma: float = 0.0  # 0..255 units


@dataclass(frozen=True, kw_only=True)
class NewObstacle(Fault):
    size: tuple[float, float, float]
    on: str = ""  # "first_grip", or "" (then ``after``)


@dataclass(frozen=True, kw_only=True)
class PushObject(Fault):
    object: str
    distance: float


@dataclass(frozen=True, kw_only=True)
class CalibrationScale(Fault):
    factor: float


@dataclass(frozen=True, kw_only=True)
class ServiceError(Windowed):
    probability: float
    services: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class ServiceLate(Windowed):
    probability: float
    delay: float  # wall s
    services: tuple[str, ...]


# kind -> (class, required keys, optional keys)
KINDS: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    "slip": (Slip, ("duration",), ("after",)),
    "camera_dropout": (CameraDropout, ("sensor", "duration"), ("after",)),
    "camera_noise": (
        CameraNoise,
        ("sensor", "duration"),
        ("after", "depth_sigma", "rgb_sigma"),
    ),
    "new_obstacle": (NewObstacle, ("size",), ("on", "after")),
    "push_object": (PushObject, ("object", "distance"), ("after",)),
    "calibration_scale": (CalibrationScale, ("factor",), ()),
    "service_error": (ServiceError, ("duration", "probability", "services"), ("after",)),
    "service_late": (
        ServiceLate,
        ("duration", "probability", "delay", "services"),
        ("after",),
    ),
}


@dataclass(frozen=True)
class Schedule:
    """A validated schedule: its file, its seed (None: the simulator's), its entries and
    the data it was read from (what the task selector hands the interface node)."""

    file: str
    seed: int | None
    faults: tuple[Fault, ...]
    data: dict = field(repr=False, default_factory=dict)


def camera_heads(sensors) -> dict[str, tuple[str, ...]]:
    """Each camera head and its streams: ``scene_cam`` for scene_rgb_cam and
    scene_depth_cam (the sensor names without their ``_rgb`` / ``_depth`` part)."""
    heads: dict[str, list[str]] = {}
    for name in sensors:
        head = name.replace("_rgb_", "_").replace("_depth_", "_")
        if head != name:
            heads.setdefault(head, []).append(name)
    return {h: tuple(s) for h, s in heads.items()}


def load_schedule(path, scene) -> Schedule:
    """Reads and validates the schedule at ``path`` for ``scene``; raises FaultError."""
    path = Path(path).expanduser()
    text = read_text(path, FaultError)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise FaultError(path, "", yaml_problem(err)) from None
    return parse_schedule(data, str(path), scene)


def parse_schedule(data, file: str, scene) -> Schedule:
    """Validates schedule data (as read from ``file``) for ``scene``."""
    return _Parser(file, scene).schedule(data)


def _on_key(entry):
    """An entry with its key ``on`` back: YAML 1.1 reads a bare ``on:`` as true."""
    if not isinstance(entry, dict):
        return entry
    return {("on" if k is True else k): v for k, v in entry.items()}


class _Parser:
    def __init__(self, file: str, scene):
        self.file = file
        description = scene.description
        self.sensors = {name: (name,) for name in description.sensors}
        self.sensors.update(camera_heads(description.sensors))
        self.objects = list(description.objects)

    def fail(self, key: str, message: str):
        raise FaultError(self.file, key, message)

    def schedule(self, data) -> Schedule:
        if not isinstance(data, dict):
            got = "an empty file" if data is None else type(data).__name__
            self.fail("", f"the top level must be a mapping with a 'faults' list, got {got}")
        for key in data:
            if key not in ("seed", "faults"):
                self.fail(str(key), "unknown key; allowed: seed, faults")
        seed = data.get("seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            self.fail("seed", f"must be a non-negative integer, got {seed!r}")
        entries = data.get("faults")
        if not isinstance(entries, list):
            self.fail("faults", f"must be a list of faults, got {type(entries).__name__}")
        entries = [_on_key(e) for e in entries]
        faults = tuple(self.entry(i, e) for i, e in enumerate(entries))
        plain = {"faults": entries} if seed is None else {"seed": seed, "faults": entries}
        return Schedule(file=self.file, seed=seed, faults=faults, data=plain)

    def entry(self, i: int, e) -> Fault:
        where = f"faults[{i}]"
        if not isinstance(e, dict):
            self.fail(where, f"must be a mapping with a 'kind', got {type(e).__name__}")
        kind = e.get("kind")
        if kind not in KINDS:
            self.fail(f"{where}.kind", f"unknown kind {kind!r}; known: {', '.join(KINDS)}")
        cls, required, optional = KINDS[kind]
        for key in e:
            if key != "kind" and key not in required + optional:
                allowed = ", ".join(("kind", *required, *optional))
                self.fail(f"{where}.{key}", f"unknown key for {kind}; allowed: {allowed}")
        for key in required:
            if key not in e:
                self.fail(f"{where}.{key}", f"missing (a {kind} needs {', '.join(required)})")
        values = {k: getattr(self, k)(v, f"{where}.{k}") for k, v in e.items() if k != "kind"}
        if kind == "new_obstacle" and ("on" in e) == ("after" in e):
            self.fail(where, "give exactly one of 'on: first_grip' and 'after: <s>'")
        if "sensor" in values:
            values["streams"] = self.sensors[values["sensor"]]
        return cls(index=i, kind=kind, **values)

    # the readers of the keys, one per key name
    def number(self, v, key: str, lo: float, hi: float, infinite: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            hint = ""
            if isinstance(v, str):
                try:
                    float(v)
                    hint = " (YAML reads this as text: write 1.0e+9, or .inf)"
                except ValueError:
                    pass
            self.fail(key, f"must be a number, got {type(v).__name__} {v!r}{hint}")
        if math.isnan(v) or (math.isinf(v) and not infinite):
            self.fail(key, f"must be {'a number' if infinite else 'finite'}, got {v!r}")
        if not lo <= v <= hi:
            self.fail(key, f"must be within [{lo:g}, {hi:g}], got {v!r}")
        return float(v)

    def after(self, v, key):
        return self.number(v, key, 0.0, math.inf)

    def duration(self, v, key):
        return self.number(v, key, 0.0, math.inf, infinite=True)

    def probability(self, v, key):
        return self.number(v, key, 0.0, 1.0)

    def delay(self, v, key):
        return self.number(v, key, 0.0, MAX_DELAY)

    def depth_sigma(self, v, key):
        return self.number(v, key, 0.0, 1.0)

    def rgb_sigma(self, v, key):
        return self.number(v, key, 0.0, 255.0)

    def distance(self, v, key):
        d = self.number(v, key, 0.0, MAX_DISTANCE)
        if d <= 0.0:
            self.fail(key, "must be > 0")
        return d

    def factor(self, v, key):
        return self.number(v, key, 0.0, MAX_FACTOR)

    def size(self, v, key):
        if not isinstance(v, list) or len(v) != 3:
            self.fail(key, f"must be a list of 3 numbers [x, y, z] (m), got {v!r}")
        sides = tuple(self.number(s, f"{key}[{k}]", 0.0, MAX_SIZE) for k, s in enumerate(v))
        if min(sides) <= 0.0:
            self.fail(key, "every side must be > 0")
        return sides

    def on(self, v, key):
        if v != FIRST_GRIP:
            self.fail(key, f"must be {FIRST_GRIP!r}, got {v!r}")
        return v

    def sensor(self, v, key):
        if v not in self.sensors:
            self.fail(key, f"unknown sensor {v!r}; known: {', '.join(self.sensors)}")
        return v

    def object(self, v, key):
        if v != ANY_OBJECT and v not in self.objects:
            known = ", ".join([*self.objects, ANY_OBJECT])
            self.fail(key, f"unknown object {v!r}; known: {known}")
        return v

    def services(self, v, key):
        if not isinstance(v, list) or not v:
            self.fail(key, f"must be a non-empty list of service names, got {v!r}")
        for k, name in enumerate(v):
            if name not in SERVICES:
                self.fail(f"{key}[{k}]", f"unknown service {name!r}; known: {', '.join(SERVICES)}")
        if len(set(v)) != len(v):
            self.fail(key, "names a service twice")
        return tuple(v)


# --- geometry of the obstacle and the push (plain arrays, no world) ------------------------


def footprint_half(size, yaw: float) -> np.ndarray:
    """Half extents, along world x and y, of a box of ``size`` turned by ``yaw``."""
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    return np.array([c * size[0] + s * size[1], s * size[0] + c * size[1]]) / 2.0


def rect_distance(point, lo, hi) -> float:
    """Distance of a 2D point from an axis-aligned rectangle (0 inside)."""
    gap = np.maximum(np.maximum(np.asarray(lo) - point, np.asarray(point) - hi), 0.0)
    return float(np.linalg.norm(gap))


def boxes_overlap(lo_a, hi_a, lo_b, hi_b, gap: float = 0.0) -> bool:
    """Whether two axis-aligned boxes come closer than ``gap`` along every axis."""
    return bool(np.all(np.asarray(lo_a) - gap < hi_b) and np.all(np.asarray(lo_b) - gap < hi_a))


@dataclass(frozen=True)
class Room:
    """Where a new obstacle may stand: the table's half size (centred on the world's
    origin), the bodies' boxes (lo, hi), the target zones (centre xy, radius), the arm's
    base (xy) and the rectangle the axes can carry it over (lo xy, hi xy)."""

    table_half: np.ndarray
    boxes: list
    zones: list
    base: np.ndarray
    base_area: tuple


def obstacle_fits(room: Room, centre, half, height: float) -> bool:
    """Whether a box footprint of ``half`` extents at ``centre`` (standing on the table,
    ``height`` tall) keeps its clearance to the table's edge, every body and zone, stays
    out of the base's keep-out and within the arm's reach."""
    c = np.asarray(centre, dtype=float)
    lo, hi = c - half, c + half
    if np.any(np.abs(c) + half > room.table_half - OBSTACLE_CLEARANCE):
        return False
    if rect_distance(room.base, lo, hi) < BASE_KEEP_OUT:
        return False
    if rect_distance(c, *room.base_area) > REACH:
        return False
    for zone_centre, radius in room.zones:
        if rect_distance(zone_centre, lo, hi) < radius + OBSTACLE_CLEARANCE:
            return False
    z0, z1 = robot.TABLE_TOP_Z, robot.TABLE_TOP_Z + height
    box_lo, box_hi = np.array([*lo, z0]), np.array([*hi, z1])
    return not any(
        boxes_overlap(box_lo, box_hi, b0, b1, OBSTACLE_CLEARANCE) for b0, b1 in room.boxes
    )


def outward(length: float, step: float):
    """Fractions of a segment from its middle outward, ``step`` apart along it."""
    yield 0.5
    if length <= 0.0:
        return
    for k in range(1, int(0.5 * length / step) + 1):
        yield 0.5 + k * step / length
        yield 0.5 - k * step / length


def spot_on_segment(room: Room, start, goal, size):
    """The first place along start -> goal, from the middle outward, where a box of
    ``size`` turned along the segment fits (`obstacle_fits`): (centre xy, yaw, fraction),
    or None."""
    start, goal = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    d = goal - start
    length = float(np.linalg.norm(d))
    yaw = math.atan2(d[1], d[0]) if length > 0 else 0.0
    half = footprint_half(size, yaw)
    for s in outward(length, OBSTACLE_STEP):
        c = start + s * d
        if obstacle_fits(room, c, half, size[2]):
            return c, yaw, s
    return None


def push_fits(lo, hi, shift, boxes, table_half) -> bool:
    """Whether a body whose box is (lo, hi), moved by ``shift`` (xy), stays on the table
    and clear of every box of ``boxes``."""
    lo, hi = np.asarray(lo, dtype=float).copy(), np.asarray(hi, dtype=float).copy()
    lo[:2] += shift
    hi[:2] += shift
    if np.any(np.maximum(np.abs(lo[:2]), np.abs(hi[:2])) > table_half - PUSH_CLEARANCE):
        return False
    return not any(boxes_overlap(lo, hi, b0, b1, PUSH_CLEARANCE) for b0, b1 in boxes)


# --- the run --------------------------------------------------------------------------------


@dataclass
class _Run:
    """One entry's state in a run."""

    fault: Fault
    rng: np.random.Generator
    fired_at: float | None = None
    effect: dict = field(default_factory=dict)
    reason: str = ""  # why it has not fired (yet), or why it was skipped
    done: bool = False
    calls: int = 0  # service faults: the calls within the window
    hits: list = field(default_factory=list)  # service faults: when a call was hit
    frames: int = 0  # camera faults: the frames withheld or noised


MAX_LOGGED_TIMES = 100  # service faults: the hit times the log lists


class FaultInjector:
    """A schedule's run state; `Simulation` steps it and asks it (module docstring)."""

    def __init__(self, schedule: Schedule | None, seed: int):
        self.file = schedule.file if schedule else ""
        own = None if schedule is None else schedule.seed
        self.seed = int(seed if own is None else own)
        faults = schedule.faults if schedule else ()
        self.runs = [
            _Run(f, np.random.default_rng([self.seed, SEED_STREAM, f.index])) for f in faults
        ]
        self._stepped = [
            r for r in self.runs if isinstance(r.fault, Slip | NewObstacle | PushObject)
        ]
        self._slips = [r for r in self._stepped if isinstance(r.fault, Slip)]
        self._gripped = False

    def of(self, kind: type) -> list[_Run]:
        return [r for r in self.runs if isinstance(r.fault, kind)]

    # --- when the world is built -------------------------------------------------------
    def calibration_factor(self) -> float:
        """What the scene's calibration errors are multiplied by (every calibration_scale)."""
        return math.prod(r.fault.factor for r in self.of(CalibrationScale))

    def world_built(self, offsets: dict, enabled: bool) -> None:
        """Records the calibration_scale entries: the offsets now in force."""
        for r in self.of(CalibrationScale):
            r.done = True
            if not enabled:
                r.reason = "the simulator runs without calibration errors (calibration_errors)"
            elif not offsets:
                r.reason = "the scene has no calibration errors"
            else:
                r.fired_at = 0.0
                r.effect = {
                    "factor": r.fault.factor,
                    "offsets": {k: list(v) for k, v in offsets.items()},
                }

    # --- every physics step ------------------------------------------------------------
    def step(self, world) -> None:
        """Fires what is due of slip, new_obstacle and push_object (physics thread)."""
        if not self._stepped:
            return
        held = next((o for o in world.objects.values() if o.held), None)
        first_grip = held is not None and not self._gripped
        self._gripped = self._gripped or held is not None
        for r in self._stepped:
            f = r.fault
            if world.time < f.after:
                continue
            if isinstance(f, Slip):
                self._slip(r, world, held)
            elif isinstance(f, NewObstacle):
                if f.on != FIRST_GRIP or first_grip:
                    self._obstacle(r, world, held)
            else:
                self._push(r, world)
        if self._slips:
            slipping = any(r.fired_at is not None and not r.done for r in self._slips)
            world.grip_force_scale = 0.0 if slipping else 1.0
        self._stepped = [r for r in self._stepped if not r.done]

    def _slip(self, r: _Run, world, held) -> None:
        if r.fired_at is None:
            if held is not None and _slip_ready(world, held):
                r.fired_at = world.time
                r.effect = {
                    "object": held.name,
                    "height": round(world.body_min_z(held.uid) - robot.TABLE_TOP_Z, 4),
                    "until": round(world.time + r.fault.duration, 4),
                }
            return
        if world.time >= r.fired_at + r.fault.duration:
            r.effect["released"] = not world.objects[r.effect["object"]].held
            r.done = True

    def _obstacle(self, r: _Run, world, held) -> None:
        r.done = True
        room = _room(world)
        for obj in _unplaced(world, first=held):
            zone = _zone_of(world, obj.name)
            start = world.body_pose(obj.uid)[:2, 3]
            spot = spot_on_segment(room, start, zone[0], r.fault.size)
            if spot is None:
                continue
            centre, yaw, s = spot
            f = r.fault
            pose = [float(centre[0]), float(centre[1]), robot.TABLE_TOP_Z + f.size[2] / 2]
            pose += [0.0, 0.0, yaw]
            name, color = f"fault_obstacle_{f.index}", _free_color(world)
            shapes = [{"type": "box", "size": list(f.size), "pose": [0.0] * 6}]
            world.add_obstacle(name, shapes, color, pose)
            r.fired_at = world.time
            r.effect = {
                "name": name,
                "pose": [round(v, 5) for v in pose],
                "size": list(f.size),
                "color": color,
                "object": obj.name,
                "segment": [
                    [round(float(v), 5) for v in start],
                    [round(float(v), 5) for v in zone[0]],
                ],
                "fraction": round(s, 4),
            }
            return
        r.reason = (
            f"skipped at {world.time:.3f} s: no free place on the way of any object not yet "
            "placed to its zone"
        )

    def _push(self, r: _Run, world) -> None:
        obj = self._push_target(r, world)
        if obj is None:
            return
        r.done = True
        T = world.body_pose(obj.uid)
        lo, hi = world.aabb(obj.uid)
        boxes = _boxes(world, exclude=obj.uid)
        table_half = np.asarray(world.table_size) / 2.0
        for _ in range(PUSH_TRIES):
            angle = float(r.rng.uniform(-math.pi, math.pi))
            shift = r.fault.distance * np.array([math.cos(angle), math.sin(angle)])
            if push_fits(lo, hi, shift, boxes, table_half):
                moved = T.copy()
                moved[:2, 3] += shift
                world.move_body(obj.uid, moved)
                r.fired_at = world.time
                r.effect = {
                    "object": obj.name,
                    "from": [round(float(v), 5) for v in T[:3, 3]],
                    "to": [round(float(v), 5) for v in moved[:3, 3]],
                    "direction": round(angle, 5),
                    "distance": r.fault.distance,
                }
                return
        r.reason = (
            f"skipped at {world.time:.3f} s: {obj.name} had no clear place "
            f"{r.fault.distance:g} m away in {PUSH_TRIES} seeded directions"
        )

    def _push_target(self, r: _Run, world):
        """The object to push now, or None (then r.reason says why it waits)."""
        name = r.fault.object
        if name != ANY_OBJECT:
            obj = world.objects[name]
            r.reason = f"{name} was held from {r.fault.after:g} s until the run ended"
            return None if obj.held else obj
        candidates = [o for o in _unplaced(world) if not o.held]
        if not candidates:
            r.reason = "from after on, every object was held or in its zone"
            return None
        return candidates[int(r.rng.integers(len(candidates)))]

    # --- cameras and services ----------------------------------------------------------
    def stream_live(self, sensor: str, t: float) -> bool:
        """False while a camera_dropout holds for the stream (the frame is withheld)."""
        live = True
        for r in self.of(CameraDropout):
            if sensor in r.fault.streams and r.fault.holds(t):
                r.frames += 1
                live = False
        return live

    def camera_noise(self, sensor: str, kind: str, t: float):
        """(sigma, generator) of the extra noise of a frame ("rgb" or "depth") of a
        stream while a camera_noise holds for it (the first such entry), else None."""
        for r in self.of(CameraNoise):
            f = r.fault
            sigma = f.depth_sigma if kind == "depth" else f.rgb_sigma
            if sensor in f.streams and f.holds(t) and sigma > 0.0:
                r.frames += 1
                return sigma, r.rng
        return None

    def service_call(self, service: str, t: float) -> tuple[bool, float]:
        """Whether a call of ``service`` now is refused, and how late (wall s) it is
        answered: each service_error / service_late entry whose window holds and which
        lists the service draws once for the call."""
        refuse, delay = False, 0.0
        for r in self.of(ServiceError | ServiceLate):
            f = r.fault
            if service not in f.services or not f.holds(t):
                continue
            r.calls += 1
            if r.rng.random() >= f.probability:
                continue
            r.hits.append(round(t, 4))
            if isinstance(f, ServiceError):
                refuse = True
            else:
                delay += f.delay
        return refuse, delay

    # --- the log -----------------------------------------------------------------------
    def report(self, t: float) -> dict:
        """The ``faults`` section of the log at simulated time ``t``."""
        return {
            "file": self.file,
            "seed": self.seed,
            "entries": [self._entry(r, t) for r in self.runs],
        }

    def _entry(self, r: _Run, t: float) -> dict:
        f = r.fault
        fired_at, effect, reason = r.fired_at, dict(r.effect), r.reason
        if isinstance(f, CameraDropout | CameraNoise):
            effect = {"streams": list(f.streams), "until": f.after + f.duration, "frames": r.frames}
            fired_at = f.after if t >= f.after else None
        elif isinstance(f, ServiceError | ServiceLate):
            effect = {"calls": r.calls, "hits": len(r.hits), "times": r.hits[:MAX_LOGGED_TIMES]}
            fired_at = r.hits[0] if r.hits else None
            if not r.hits and t >= f.after:
                reason = _service_miss(r)
        if fired_at is None and t < f.after:
            reason = f"the run ended at {t:.3f} s, before after = {f.after:g} s"
        elif fired_at is None and not reason:
            reason = _never_reason(f)
        out = {"index": f.index, "kind": f.kind, "spec": f.spec(), "fired": fired_at is not None}
        if fired_at is None:
            return {**out, "time": None, "reason": reason}
        return {**out, "time": round(fired_at, 4), "effect": effect}


def _service_miss(r: _Run) -> str:
    f = r.fault
    if not r.calls:
        return "no call of the listed services came within the window"
    return (
        f"none of the {r.calls} calls within the window was drawn (probability {f.probability:g})"
    )


def _never_reason(f: Fault) -> str:
    if isinstance(f, Slip):
        return (
            f"no held object was {SLIP_MIN_HEIGHT:g} m above the table while the TCP moved "
            f"after {f.after:g} s"
        )
    if isinstance(f, NewObstacle) and f.on == FIRST_GRIP:
        return "no object was gripped"
    return "its moment did not come"


# --- what the injector reads of the world ----------------------------------------------------


def _slip_ready(world, held) -> bool:
    """The held object is over the table, high enough, and the TCP moves."""
    x, y = world.body_pose(held.uid)[:2, 3]
    hx, hy = world.table_size[0] / 2.0, world.table_size[1] / 2.0
    if abs(x) > hx or abs(y) > hy:
        return False
    if world.body_min_z(held.uid) - robot.TABLE_TOP_Z < SLIP_MIN_HEIGHT:
        return False
    return world.link_speed("tcp") >= SLIP_MIN_TCP_SPEED


def _zones(world) -> dict:
    return world.scene.public.get("target_zones", {}) or {}


def _zone_of(world, name: str):
    """(target xy, max_distance) of the zone that expects object ``name``, or None."""
    for z in _zones(world).values():
        if z["expected_object"] == name:
            return np.asarray(z["target_position"], dtype=float)[:2], float(z["max_distance"])
    return None


def _unplaced(world, first=None) -> list:
    """The objects with a zone of their own that lie outside it (``first`` first)."""
    out = []
    for obj in world.objects.values():
        zone = _zone_of(world, obj.name)
        if zone is None:
            continue
        distance = np.linalg.norm(world.body_pose(obj.uid)[:2, 3] - zone[0])
        if obj is first or distance > zone[1]:
            out.append(obj)
    return sorted(out, key=lambda o: o is not first)


def _boxes(world, exclude: int | None = None) -> list:
    """The boxes (lo, hi) of every body but the table, the floor and ``exclude``, and of
    every robot link."""
    boxes = [
        world.aabb(uid)
        for uid, info in world.bodies.items()
        if info.kind not in ("table", "floor") and uid != exclude
    ]
    return boxes + world.robot_aabbs()


def _room(world) -> Room:
    internal = world.scene.internal.get("two_axes_table", {}) or {}
    ranges = np.asarray(internal.get("range", (robot.AXIS_RANGE, robot.AXIS_RANGE)), dtype=float)
    axes = world.link_pose("axes_base")[:2, 3]
    return Room(
        table_half=np.asarray(world.table_size, dtype=float) / 2.0,
        boxes=_boxes(world),
        zones=[
            (np.asarray(z["target_position"], dtype=float)[:2], float(z["max_distance"]))
            for z in _zones(world).values()
        ],
        base=world.link_pose("lwr_base")[:2, 3],
        base_area=(axes - ranges, axes + ranges),
    )


def _free_color(world) -> str:
    """The first of the six named colours that no object of the scene has."""
    used = {colors.normalize_hex(o.color) for o in world.scene.description.objects.values()}
    free = [hx for hx in colors.NAMED_COLORS.values() if hx not in used]
    return free[0] if free else OBSTACLE_FALLBACK_COLOR
