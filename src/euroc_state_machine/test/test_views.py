"""Scan views (Alg. 3) derived from the description, for every built-in scene."""

import math
from dataclasses import replace

import numpy as np
import pytest

from euroc_description.model import build_model
from euroc_sim.scenes import SceneLibrary
from euroc_state_machine import views

LIB = SceneLibrary()


@pytest.mark.parametrize("name", ["task1_v1", "task2_v3_2", "task3_v2", "task4_v1_3", "task5_v1"])
def test_scene_views_point_the_camera_at_their_targets(name):
    d = LIB.load(name).description
    model = build_model(d)
    for v in views.scene_views(d):
        q = {"cam_pan": v.pan, "cam_tilt": v.tilt}
        T = model.forward(q)["scene_rgb_cam"]
        to_target = np.asarray(v.target) - T[:3, 3]
        angle = math.acos(np.dot(T[:3, 0], to_target) / np.linalg.norm(to_target))
        assert angle < math.radians(5), (v, math.degrees(angle))


def test_tcp_views_look_down_and_stay_on_the_table():
    for name in ("task1_v1", "task3_v1", "task4_v2_1"):
        d = LIB.load(name).description
        primary, secondary = views.tcp_view_sets(d)
        assert primary, name
        sx, sy = d.table.size
        for v in primary + secondary:
            T = v.tcp_pose()
            assert np.allclose(T[:3, 2], [0, 0, -1])
            assert abs(np.linalg.det(T[:3, :3]) - 1) < 1e-9
            assert abs(v.target[0]) <= sx / 2 and abs(v.target[1]) <= sy / 2


def test_axes_widen_the_reachable_views():
    locked = LIB.load("task1_v1").description
    moving = LIB.load("task3_v1").description
    assert not views.reachable_xy(locked, (0.9, 0.9))
    assert views.reachable_xy(moving, (0.9, 0.9))
    assert len(views.tcp_view_sets(moving)[1]) > len(views.tcp_view_sets(locked)[1])


def test_the_views_shadowed_by_the_arm_lie_behind_its_base_from_the_mast():
    d = LIB.load("task1_v1").description
    all_views = views.scene_views(d)
    shadow = views.shadowed_by_the_arm(d, all_views)
    assert shadow and len(shadow) < len(all_views)
    head = build_model(d).forward()["pan_tilt_base"][:2, 3]
    base = np.asarray(d.robot.pose[:2])
    for v in shadow:
        t = np.asarray(v.target[:2])
        # not nearer to the head than the base is, less the band's width
        assert np.linalg.norm(t - head) > np.linalg.norm(base - head) - views.ARM_SHADOW_WIDTH
    for v in all_views:
        if v not in shadow:
            t = np.asarray(v.target[:2])
            axis = (base - head) / np.linalg.norm(base - head)
            along = (t - head) @ axis
            across = abs((t - head)[0] * axis[1] - (t - head)[1] * axis[0])
            assert along <= np.linalg.norm(base - head) - views.ARM_SHADOW_WIDTH or across >= 0.35


def test_primary_tcp_views_begin_with_the_target_zones():
    d = LIB.load("task1_v1").description
    primary, _ = views.tcp_view_sets(d)
    zones = [tuple(z.target_position[:2]) for z in d.target_zones.values()]
    assert [tuple(v.target[:2]) for v in primary[: len(zones)]] == zones


def test_close_range_view_centres_the_tcp_cameras_over_the_object():
    d = LIB.load("task1_v1").description
    offset = views.tcp_camera_offset(d)
    assert np.linalg.norm(offset[:2]) > 0.03  # the cameras sit beside the TCP
    obj = (0.4, -0.2, 0.025)
    T = views.close_range_view(obj, camera_offset=offset).tcp_pose()
    cam = T @ np.array([*offset, 1.0])
    assert np.allclose(cam[:2], obj[:2], atol=1e-9)
    assert cam[2] > obj[2] + views.CLOSE_RANGE_HEIGHT  # the cameras above the TCP
    tall = views.close_range_view(obj, size=0.35, camera_offset=offset).tcp_pose()
    assert tall[2, 3] == pytest.approx(T[2, 3] + 0.15)


def test_the_raised_scene_views_are_the_far_row_from_the_mast():
    d = LIB.load("task1_v1").description
    vs = views.scene_views(d)
    level = [v for v in vs if v.target[2] == 0.0]
    raised = [v for v in vs if v.target[2] > 0.0]
    assert len(level) == views.SCENE_GRID**2 and len(raised) == views.SCENE_GRID
    head = views.mast_head_xy(d)
    near = min(np.linalg.norm(np.asarray(v.target[:2]) - head) for v in raised)
    # every raised target lies beyond the table centre from the head, the farthest row
    assert near > np.linalg.norm(head)
    assert all(abs(v.target[0] - raised[0].target[0]) < 1e-9 for v in raised)


def test_a_primary_tcp_view_looks_behind_the_shoulder_from_the_mast():
    """The space the upper arm hides from the mast wherever the arm stands: right after the
    zones, a view beyond the base on the line from the mast's head through it."""
    for name in ("task1_v1", "task4_v1_1"):
        d = LIB.load(name).description
        primary, _ = views.tcp_view_sets(d)
        v = primary[len(d.target_zones)]
        head = views.mast_head_xy(d)
        base = np.asarray(d.robot.pose[:2])
        t = np.asarray(v.target[:2])
        assert np.linalg.norm(t - base) == pytest.approx(views.SHOULDER_SHADOW_VIEW)
        axis = (base - head) / np.linalg.norm(base - head)
        assert (t - base) @ axis == pytest.approx(views.SHOULDER_SHADOW_VIEW)


@pytest.mark.parametrize("name", ["task1_v1", "task4_v2_2"])
def test_survey_views_look_out_over_what_the_mast_sees_least(name):
    """High views near the base, tilted outwards: none looks back at the mast, the first
    looks straight away from it, each line of sight meets the table beyond its target,
    and a turn about the vertical keeps the line of sight; the arm alone reaches them
    from home (IK, joint limits)."""
    from euroc_motion.kinematics import Kinematics

    d = LIB.load(name).description
    survey = views.survey_views(d)
    away, _ = views.away_from_the_mast(d)
    base = np.asarray(d.robot.pose[:2])
    assert len(survey) == 5
    k = Kinematics(d)
    for i, v in enumerate(survey):
        T = v.tcp_pose()
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
        out = (np.asarray(v.target[:2]) - base) / views.SURVEY_RADIUS
        assert out @ away > -0.1 and (i > 0 or out @ away > 0.99)
        z = T[:3, 2]
        assert math.acos(-z[2]) == pytest.approx(views.SURVEY_TILT)
        ground = T[:3, 3] + z * (-T[2, 3] / z[2])
        assert (ground[:2] - base) @ out > views.SURVEY_RADIUS + 0.3  # beyond the target
        turned = replace(v, yaw=v.yaw + math.pi / 2).tcp_pose()
        assert np.allclose(turned[:3, 2], z) and np.allclose(turned[:3, 3], T[:3, 3])
        assert k.ik(T, np.zeros(9), group="arm"), v


def test_a_zone_look_sees_the_column_above_a_far_zone_from_where_the_arm_reaches():
    """task4_v1_3's far corner zone: the view stands SURVEY_RADIUS from the base towards
    the zone at SURVEY_HEIGHT, its line of sight passes ZONE_LOOK_AIM above the zone's
    centre, and the arm reaches it from home (some turn about the line of sight); a zone
    near the base gets none."""
    from euroc_motion.kinematics import Kinematics

    d = LIB.load("task4_v1_3").description
    k = Kinematics(d)
    base = np.asarray(d.robot.pose[:2])
    for zone in d.target_zones.values():
        v = views.zone_look(d, zone)
        goal = np.asarray(zone.target_position, dtype=float)
        assert np.linalg.norm(np.asarray(v.target[:2]) - base) == pytest.approx(views.SURVEY_RADIUS)
        T = v.tcp_pose()
        z = T[:3, 2]
        # the point of the line of sight nearest the aim lies on it
        aim = goal + [0.0, 0.0, views.ZONE_LOOK_AIM]
        s = float((aim - T[:3, 3]) @ z)
        assert s > 0 and np.linalg.norm(T[:3, 3] + s * z - aim) < 1e-6
        turns = [replace(v, yaw=v.yaw + t).tcp_pose() for t in (0.0, math.pi, math.pi / 2)]
        assert any(k.ik(P, np.zeros(9), group="all") for P in turns), zone
    near = replace(next(iter(d.target_zones.values())), target_position=(0.1, 0.1, 0.0))
    assert views.zone_look(d, near) is None


@pytest.mark.parametrize("name", ["task1_v1", "task3_v2", "task4_v3_3", "task5_v1"])
def test_the_calibration_look_leans_the_forearm_across_the_line_of_sight_in_view(name):
    """Leaned out across the mast's line of sight (where a turn about the arm base moves it
    along the line of sight), above the elbow's height at home, to both sides, and the
    scene depth camera's image holds the elbow, the wrist and the TCP."""
    d = LIB.load(name).description
    model = build_model(d)
    looks = views.calibration_looks(d)
    assert len(looks) == 2
    home = model.forward()
    base, elbow_home = home["lwr_base"][:3, 3], home["lwr_link_4"][:3, 3]
    home_tcp = home["tcp"][:3, 3]
    sight, _ = views.away_from_the_mast(d)
    sensor = d.sensors["scene_depth_cam"]
    half_h = sensor.horizontal_fov / 2
    half_v = math.atan(math.tan(half_h) * sensor.height / sensor.width)
    sides = []
    for look in looks:
        q = dict(zip(views.robot.ARM_JOINTS, look.arm, strict=True))
        q.update(cam_pan=look.view.pan, cam_tilt=look.view.tilt)
        F = model.forward(q)
        out = F["lwr_link_6"][:3, 3] - base
        assert abs(float(out[:2] @ sight)) < 1e-6
        sides.append(float(out[0] * sight[1] - out[1] * sight[0]))
        assert abs(sides[-1]) > 0.3
        cam = F["scene_depth_cam"]
        for frame in ("lwr_link_4", "lwr_link_5", "lwr_link_6", "lwr_link_7", "tcp"):
            p = F[frame][:3, 3]
            assert p[2] >= elbow_home[2] - 1e-9, frame
            c = np.linalg.inv(cam) @ np.append(p, 1.0)  # x forward, y left, z up
            assert c[0] > 0
            assert abs(math.atan2(c[1], c[0])) < half_h, (frame, c)
            assert abs(math.atan2(c[2], c[0])) < half_v, (frame, c)
    assert sides[0] * sides[1] < 0
    # the first view (the arm at home) holds the arm above its elbow and both leans
    first = views.calibration_home_view(d)
    cam = model.forward({"cam_pan": first.pan, "cam_tilt": first.tilt})["scene_depth_cam"]
    for look in looks:
        F = model.forward(dict(zip(views.robot.ARM_JOINTS, look.arm, strict=True)))
        for p in [F[f][:3, 3] for f in ("lwr_link_4", "lwr_link_6", "tcp")] + [home_tcp]:
            c = np.linalg.inv(cam) @ np.append(p, 1.0)
            assert abs(math.atan2(c[1], c[0])) < half_h and abs(math.atan2(c[2], c[0])) < half_v
