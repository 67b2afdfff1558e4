"""The scoring rule over a snapshot of the world, and the run's JSON-ready log.

The official rule was never published; ours (docs/trajectory_and_scoring.md): an
object counts when the XY of its origin lies within max_distance of its zone, it is
released and at rest, and it was set down, not dropped from more than 2 cm; a puzzle
part counts when it lies within 5 mm and 5 degrees of its target pose. Pure functions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from euroc_description.poses import (
    matrix_to_quaternion,
    pose_to_matrix,
    quaternion_to_matrix,
    rotation_angle,
)

AT_REST_LINEAR = 0.005
AT_REST_ANGULAR = 0.05
MAX_DROP = 0.02
PUZZLE_POS = 0.005
PUZZLE_ANGLE = math.radians(5.0)
TOLERANCE = 1e-9


def as_matrix(pose) -> np.ndarray:
    """A pose as 4x4: from a 4x4, [x, y, z, qx, qy, qz, qw] or [x, y, z, roll, pitch, yaw]."""
    arr = np.asarray(pose, dtype=float)
    if arr.shape == (4, 4):
        return arr.copy()
    flat = arr.reshape(-1)
    if flat.size == 7:
        T = np.eye(4)
        T[:3, :3] = quaternion_to_matrix(flat[3:])
        T[:3, 3] = flat[:3]
        return T
    if flat.size == 6:
        return pose_to_matrix(flat)
    raise ValueError(f"a pose is a 4x4 matrix, 7 or 6 numbers, got shape {arr.shape}")


@dataclass(frozen=True)
class ObjectState:
    """What the world knows of one object at the end of a run.

    ``max_drop``: the largest free-fall height since the object was last released (its
    lowest point above whatever supported it when it lost gripper contact).
    ``template``: for conveyor objects, the template they were made from.
    """

    name: str
    pose: np.ndarray
    linear_speed: float = 0.0
    angular_speed: float = 0.0
    held: bool = False
    max_drop: float = 0.0
    template: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "pose", as_matrix(self.pose))

    @property
    def position(self) -> np.ndarray:
        return self.pose[:3, 3].copy()


@dataclass(frozen=True)
class ZoneSpec:
    """A target zone; ``expected_count`` > 1 for a zone that many objects share (conveyor)."""

    name: str
    expected_object: str
    target_position: np.ndarray
    max_distance: float
    expected_count: int = 1

    def __post_init__(self):
        p = np.asarray(self.target_position, dtype=float).reshape(-1)
        if p.size not in (2, 3):
            raise ValueError(f"zone {self.name}: target_position needs 3 numbers")
        object.__setattr__(self, "target_position", p)

    def expects(self, state: ObjectState) -> bool:
        return self.expected_object in (state.name, state.template)


@dataclass(frozen=True)
class PartSpec:
    """A puzzle part's target pose (world frame) and the symmetries of its shape.

    Each symmetry is a 4x4 (or 3x3, about the origin) transform in the part's frame that
    maps the shape onto itself; the identity and the inverses are always included.
    """

    name: str
    target_pose: np.ndarray
    symmetries: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "target_pose", as_matrix(self.target_pose))


@dataclass(frozen=True)
class ObjectResult:
    name: str
    zone: str | None
    in_zone: bool
    distance: float
    reasons: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class PartResult:
    name: str
    position_error: float
    angle_error: float
    ok: bool
    reasons: list[str] = field(default_factory=list)


def _num(x: float) -> str:
    return f"{x:.3g}"


def score_object(state: ObjectState, zone: ZoneSpec) -> ObjectResult:
    """Whether the object counts in the zone, with every reason why not."""
    offset = state.pose[:2, 3] - zone.target_position[:2]
    distance = float(np.hypot(offset[0], offset[1]))
    reasons = []
    if distance > zone.max_distance + TOLERANCE:
        reasons.append(f"outside zone by {_num(distance - zone.max_distance)} m")
    if state.held:
        reasons.append("not released")
    if (
        state.linear_speed > AT_REST_LINEAR + TOLERANCE
        or state.angular_speed > AT_REST_ANGULAR + TOLERANCE
    ):
        reasons.append(
            f"moving ({_num(state.linear_speed)} m/s, {_num(state.angular_speed)} rad/s)"
        )
    if state.max_drop > MAX_DROP + TOLERANCE:
        reasons.append(f"dropped from {_num(state.max_drop)} m")
    return ObjectResult(state.name, zone.name, not reasons, distance, reasons)


def _symmetry_matrices(symmetries) -> list[np.ndarray]:
    out = [np.eye(4)]
    for S in symmetries:
        S = np.asarray(S, dtype=float)
        if S.shape == (3, 3):
            T = np.eye(4)
            T[:3, :3] = S
            S = T
        S = as_matrix(S)
        out += [S, np.linalg.inv(S)]
    return out


def score_puzzle_part(state: ObjectState, target_pose, symmetries=()) -> PartResult:
    """Position and angle error of a part against its target, the best over symmetries."""
    target = as_matrix(target_pose)
    best = None
    for S in _symmetry_matrices(symmetries):
        T = state.pose @ S
        pos = float(np.linalg.norm(T[:3, 3] - target[:3, 3]))
        ang = rotation_angle(target[:3, :3].T @ T[:3, :3])
        if best is None or (pos / PUZZLE_POS + ang / PUZZLE_ANGLE) < (
            best[0] / PUZZLE_POS + best[1] / PUZZLE_ANGLE
        ):
            best = (pos, ang)
    pos, ang = best
    reasons = []
    if pos > PUZZLE_POS + TOLERANCE:
        reasons.append(f"position off by {_num(pos)} m")
    if ang > PUZZLE_ANGLE + TOLERANCE:
        reasons.append(f"orientation off by {_num(math.degrees(ang))} deg")
    return PartResult(state.name, pos, ang, not reasons, reasons)


def score_objects(
    objects: Iterable[ObjectState], zones: Iterable[ZoneSpec]
) -> tuple[list[ObjectResult], int, int]:
    """Every expected object against its zone(s): results, objects in zone, objects total.

    An object is scored against each zone expecting it (by name or template) and keeps the
    best result; a zone counts at most ``expected_count`` objects. Expected objects that
    do not exist (not yet dropped on the conveyor) count as missing.
    """
    objects = list(objects)
    zones = list(zones)
    results = []
    counted = dict.fromkeys((z.name for z in zones), 0)
    for state in objects:
        candidates = [score_object(state, z) for z in zones if z.expects(state)]
        if not candidates:
            continue
        best = min(candidates, key=lambda r: (not r.in_zone, r.distance))
        if best.in_zone:
            zone = next(z for z in zones if z.name == best.zone)
            if counted[zone.name] >= zone.expected_count:
                best = ObjectResult(
                    best.name, best.zone, False, best.distance, ["zone already full"]
                )
            else:
                counted[zone.name] += 1
        results.append(best)
    for zone in zones:
        present = sum(1 for s in objects if zone.expects(s))
        for i in range(present, zone.expected_count):
            name = zone.expected_object
            if zone.expected_count > 1:
                name = f"{name}#{i}"
            results.append(ObjectResult(name, zone.name, False, math.inf, ["missing"]))
    total = sum(z.expected_count for z in zones)
    return results, sum(counted.values()), total


def _jsonable(value):
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _pose_entry(T: np.ndarray) -> list[float]:
    return [*T[:3, 3].tolist(), *matrix_to_quaternion(T).tolist()]


def _object_entry(state: ObjectState, result) -> dict:
    """An object's line of the log: its state and, when a zone expects it, its score."""
    entry = {
        "name": state.name,
        "pose": _pose_entry(state.pose),
        "linear_speed": state.linear_speed,
        "angular_speed": state.angular_speed,
        "held": state.held,
        "max_drop": state.max_drop,
    }
    if state.template is not None:
        entry["template"] = state.template
    if result is not None:
        entry.update(
            zone=result.zone,
            in_zone=result.in_zone,
            distance=result.distance,
            reasons=result.reasons,
        )
    return entry


def _part_entry(spec: PartSpec, state: ObjectState | None) -> dict:
    """A puzzle part's line of the log; a part whose object is missing fails."""
    if state is None:
        return {"name": spec.name, "ok": False, "reasons": ["missing"]}
    r = score_puzzle_part(state, spec.target_pose, spec.symmetries)
    return {
        "name": r.name,
        "position_error": r.position_error,
        "angle_error": r.angle_error,
        "angle_error_deg": math.degrees(r.angle_error),
        "ok": r.ok,
        "reasons": r.reasons,
    }


def build_log(
    scene_name: str,
    seed: int | None,
    sim_time: float,
    time_limit: float | None,
    objects: Sequence[ObjectState] | Mapping[str, ObjectState],
    zones: Sequence[ZoneSpec] | Mapping[str, ZoneSpec],
    parts: Sequence[PartSpec] | Mapping[str, PartSpec] = (),
    collisions: Sequence = (),
    refused_requests: Sequence = (),
    extra: Mapping | None = None,
    touches: Sequence = (),
    faults: Mapping | None = None,
) -> dict:
    """The run's log as plain JSON types, with its ``score`` summary and the ``faults``
    section of the fault injector (``euroc_sim.faults``; none given: no schedule).

    ``parts`` name objects of ``objects``; a part whose object is missing fails.
    Non-finite numbers become null.
    """
    objects = list(objects.values()) if isinstance(objects, Mapping) else list(objects)
    zones = list(zones.values()) if isinstance(zones, Mapping) else list(zones)
    parts = list(parts.values()) if isinstance(parts, Mapping) else list(parts)
    by_name = {s.name: s for s in objects}

    results, in_zone, total = score_objects(objects, zones)
    result_by_name = {r.name: r for r in results}
    object_entries = [_object_entry(state, result_by_name.get(state.name)) for state in objects]
    missing = [
        {"name": r.name, "zone": r.zone, "in_zone": False, "reasons": r.reasons}
        for r in results
        if r.name not in by_name
    ]
    part_entries = [_part_entry(spec, by_name.get(spec.name)) for spec in parts]
    parts_ok = sum(bool(e["ok"]) for e in part_entries)

    score = {"objects_in_zone": in_zone, "objects_total": total}
    if parts:
        score.update(puzzle_parts_ok=parts_ok, puzzle_parts_total=len(parts))
    log = {
        "scene": scene_name,
        "seed": seed,
        "sim_time": sim_time,
        "time_limit": time_limit,
        "timed_out": time_limit is not None and sim_time >= time_limit,
        "score": score,
        "rules": {
            "at_rest_linear": AT_REST_LINEAR,
            "at_rest_angular": AT_REST_ANGULAR,
            "max_drop": MAX_DROP,
            "puzzle_position": PUZZLE_POS,
            "puzzle_angle": PUZZLE_ANGLE,
        },
        "zones": [
            {
                "name": z.name,
                "expected_object": z.expected_object,
                "expected_count": z.expected_count,
                "target_position": z.target_position,
                "max_distance": z.max_distance,
            }
            for z in zones
        ],
        "objects": object_entries,
        "missing_objects": missing,
        "puzzle_parts": part_entries,
        "collisions": list(collisions),
        "collision_count": len(collisions),
        "touches": list(touches),
        "refused_requests": list(refused_requests),
        "refused_request_count": len(refused_requests),
        "faults": dict(faults or {"file": "", "seed": seed, "entries": []}),
        "extra": dict(extra or {}),
    }
    return _jsonable(log)
