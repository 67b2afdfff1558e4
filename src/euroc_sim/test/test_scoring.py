"""Tests of the scoring rule and the run log (euroc_sim.scoring)."""

import json
import math

import numpy as np
import pytest

from euroc_description.poses import rpy_to_quaternion
from euroc_sim.scoring import (
    AT_REST_ANGULAR,
    AT_REST_LINEAR,
    MAX_DROP,
    PUZZLE_ANGLE,
    PUZZLE_POS,
    ObjectState,
    PartSpec,
    ZoneSpec,
    as_matrix,
    build_log,
    score_object,
    score_objects,
    score_puzzle_part,
)

ZONE = ZoneSpec("target_zone_1", "red_cube", [0.5, -0.3, 0.0], 0.05)


def at(x, y, z=0.025, yaw=0.0, **kw):
    q = rpy_to_quaternion(0.0, 0.0, yaw)
    return ObjectState(kw.pop("name", "red_cube"), [x, y, z, *q], **kw)


def test_centred_resting_released_object_counts():
    r = score_object(at(0.5, -0.3), ZONE)
    assert r.in_zone and r.reasons == [] and r.distance == pytest.approx(0.0)
    assert r.zone == "target_zone_1"


@pytest.mark.parametrize(
    "offset, inside", [(0.0499, True), (0.05, True), (0.0501, False), (0.062, False)]
)
def test_zone_border(offset, inside):
    r = score_object(at(0.5 + offset, -0.3), ZONE)
    assert r.in_zone is inside
    assert r.distance == pytest.approx(offset)
    if not inside:
        assert r.reasons == [f"outside zone by {offset - 0.05:.3g} m"]


def test_only_xy_counts():
    r = score_object(at(0.5 + 0.03, -0.3 - 0.03, z=0.4), ZONE)
    assert r.in_zone
    assert r.distance == pytest.approx(math.hypot(0.03, 0.03))


@pytest.mark.parametrize("drop, ok", [(0.019, True), (MAX_DROP, True), (0.021, False)])
def test_drop_height(drop, ok):
    r = score_object(at(0.5, -0.3, max_drop=drop), ZONE)
    assert r.in_zone is ok
    if not ok:
        assert r.reasons == ["dropped from 0.021 m"]


def test_held_object_does_not_count():
    r = score_object(at(0.5, -0.3, held=True), ZONE)
    assert not r.in_zone and r.reasons == ["not released"]


@pytest.mark.parametrize(
    "lin, ang, ok",
    [
        (AT_REST_LINEAR, AT_REST_ANGULAR, True),
        (AT_REST_LINEAR * 1.01, 0.0, False),
        (0.0, AT_REST_ANGULAR * 1.01, False),
    ],
)
def test_moving_object_does_not_count(lin, ang, ok):
    r = score_object(at(0.5, -0.3, linear_speed=lin, angular_speed=ang), ZONE)
    assert r.in_zone is ok
    if not ok:
        assert r.reasons[0].startswith("moving")


def test_all_reasons_are_reported():
    r = score_object(at(0.7, -0.3, held=True, linear_speed=0.2, max_drop=0.05), ZONE)
    assert not r.in_zone
    assert r.reasons == [
        "outside zone by 0.15 m",
        "not released",
        "moving (0.2 m/s, 0 rad/s)",
        "dropped from 0.05 m",
    ]


def test_pose_forms_agree():
    T = as_matrix([0.1, 0.2, 0.3, 0.1, -0.2, 0.3])
    q = rpy_to_quaternion(0.1, -0.2, 0.3)
    np.testing.assert_allclose(as_matrix([0.1, 0.2, 0.3, *q]), T, atol=1e-12)
    np.testing.assert_allclose(ObjectState("a", T).pose, T)
    with pytest.raises(ValueError):
        as_matrix([1.0, 2.0])


TARGET = as_matrix([0.2, 0.1, 0.0245, 0.0, 0.0, 0.3])


def part_at(dx=0.0, dy=0.0, dz=0.0, yaw=0.3, roll=0.0):
    return ObjectState("puzzle_part_a", [0.2 + dx, 0.1 + dy, 0.0245 + dz, roll, 0.0, yaw])


@pytest.mark.parametrize("err, ok", [(0.0049, True), (0.0051, False)])
def test_puzzle_position_threshold(err, ok):
    r = score_puzzle_part(part_at(dx=err * 0.6, dz=err * 0.8), TARGET)
    assert r.ok is ok
    assert r.position_error == pytest.approx(err)
    assert r.angle_error == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("deg, ok", [(4.9, True), (5.1, False)])
def test_puzzle_angle_threshold(deg, ok):
    r = score_puzzle_part(part_at(yaw=0.3 + math.radians(deg)), TARGET)
    assert r.ok is ok
    assert math.degrees(r.angle_error) == pytest.approx(deg, abs=1e-6)
    r = score_puzzle_part(part_at(roll=math.radians(-deg)), TARGET)
    assert r.ok is ok


def test_puzzle_symmetry():
    turned = part_at(yaw=0.3 + math.pi / 2)
    assert not score_puzzle_part(turned, TARGET).ok
    quarter = as_matrix([0, 0, 0, 0, 0, math.pi / 2])
    r = score_puzzle_part(turned, TARGET, symmetries=[quarter[:3, :3]])
    assert r.ok and r.angle_error == pytest.approx(0.0, abs=1e-7)


def test_thresholds():
    assert PUZZLE_POS == 0.005
    assert PUZZLE_ANGLE == pytest.approx(math.radians(5))
    assert MAX_DROP == 0.02


def conveyor_zone(count=10):
    return ZoneSpec("conveyor_zone", "red_cube", [0.0, 0.9, 0.0], 0.4, expected_count=count)


def test_conveyor_zone_counts_every_cube_of_the_template():
    cubes = [at(0.1 * i, 0.9, name=f"red_cube_{i}", template="red_cube") for i in range(3)] + [
        at(0.0, 0.2, name="red_cube_3", template="red_cube")
    ]
    results, in_zone, total = score_objects(cubes, [conveyor_zone()])
    assert (in_zone, total) == (3, 10)
    missing = [r for r in results if r.reasons == ["missing"]]
    assert len(missing) == 6


def test_each_zone_takes_its_own_object():
    zones = [
        ZoneSpec("zone_a", "red_cube", [0.5, 0.5, 0.0], 0.05),
        ZoneSpec("zone_b", "green_cylinder", [-0.5, 0.5, 0.0], 0.05),
    ]
    objects = [at(-0.5, 0.5, name="red_cube"), at(-0.5, 0.5, name="green_cylinder")]
    results, in_zone, total = score_objects(objects, zones)
    assert (in_zone, total) == (1, 2)
    by_name = {r.name: r for r in results}
    assert not by_name["red_cube"].in_zone and by_name["green_cylinder"].in_zone


def test_zone_capacity():
    zone = conveyor_zone(count=1)
    cubes = [at(0.0, 0.9, name=f"c{i}", template="red_cube") for i in range(2)]
    results, in_zone, total = score_objects(cubes, [zone])
    assert (in_zone, total) == (1, 1)
    assert results[1].reasons == ["zone already full"]


def test_build_log_is_json_ready():
    zones = {"target_zone_1": ZONE, "zone_b": ZoneSpec("zone_b", "blue_handle", [0, 0, 0], 0.05)}
    objects = [
        at(0.5, -0.3),
        at(0.3, 0.0, name="blue_handle", held=True),
        ObjectState("puzzle_part_a", TARGET),
    ]
    parts = [PartSpec("puzzle_part_a", TARGET), PartSpec("puzzle_part_b", TARGET)]
    log = build_log(
        "task1_v1",
        42,
        np.float64(123.4),
        600.0,
        objects,
        zones,
        parts,
        collisions=[{"a": "lwr_link_5", "b": "table", "time": np.float32(3.5)}],
        refused_requests=[{"service": "move_along_joint_path", "error": "joint 3"}],
        extra={"trace": np.arange(3), "nan": math.nan},
    )
    text = json.dumps(log, allow_nan=False)
    back = json.loads(text)
    assert back["score"] == {
        "objects_in_zone": 1,
        "objects_total": 2,
        "puzzle_parts_ok": 1,
        "puzzle_parts_total": 2,
    }
    assert back["scene"] == "task1_v1" and back["seed"] == 42 and not back["timed_out"]
    assert back["collision_count"] == 1 and back["refused_request_count"] == 1
    assert back["extra"] == {"trace": [0, 1, 2], "nan": None}
    handle = next(o for o in back["objects"] if o["name"] == "blue_handle")
    assert handle["reasons"][-1] == "not released" and handle["in_zone"] is False
    parts_by_name = {p["name"]: p for p in back["puzzle_parts"]}
    assert parts_by_name["puzzle_part_b"]["reasons"] == ["missing"]
    assert len(back["objects"][0]["pose"]) == 7


def test_build_log_without_parts_has_no_puzzle_score():
    log = build_log("task6_v1", None, 600.0, 600.0, [], [conveyor_zone()])
    assert log["score"] == {"objects_in_zone": 0, "objects_total": 10}
    assert log["timed_out"]
    assert len(log["missing_objects"]) == 10
