import math

import numpy as np
import pytest

from euroc_description import colors, robot
from euroc_description.errors import DescriptionError
from euroc_description.poses import rpy_to_matrix


def test_joint_order_matches_interface():
    assert robot.JOINT_NAMES == (
        "axis_x", "axis_y",
        "lwr_joint_1", "lwr_joint_2", "lwr_joint_3", "lwr_joint_4",
        "lwr_joint_5", "lwr_joint_6", "lwr_joint_7",
        "gripper", "cam_pan", "cam_tilt",
    )  # fmt: skip
    assert robot.AXIS_JOINTS + robot.ARM_JOINTS + (robot.GRIPPER_JOINT,) + robot.CAMERA_JOINTS == (
        robot.JOINT_NAMES
    )


def test_every_joint_has_every_limit():
    for table in (
        robot.POSITION_LIMITS,
        robot.VELOCITY_LIMITS,
        robot.ACCELERATION_LIMITS,
        robot.TORQUE_LIMITS,
        robot.JOINT_TYPES,
    ):
        assert set(table) == set(robot.JOINT_NAMES)
    for j, (lo, hi) in robot.POSITION_LIMITS.items():
        assert lo < hi, j
        assert robot.VELOCITY_LIMITS[j] > 0 and robot.ACCELERATION_LIMITS[j] > 0


def test_published_values():
    assert robot.POSITION_LIMITS["lwr_joint_1"] == (-2.967, 2.967)
    assert robot.POSITION_LIMITS["lwr_joint_4"] == (-2.094, 2.094)
    assert robot.POSITION_LIMITS["lwr_joint_6"] == (-2.269, 2.269)
    assert robot.VELOCITY_LIMITS["lwr_joint_5"] == 4.712
    assert [robot.TORQUE_LIMITS[j] for j in robot.ARM_JOINTS] == [176, 176, 100, 100, 100, 30, 30]
    assert robot.POSITION_LIMITS["axis_y"] == (-0.92, 0.92)
    assert robot.POSITION_LIMITS["gripper"] == (0.0, 0.07)
    assert robot.ACCELERATION_LIMITS["lwr_joint_3"] == pytest.approx(math.radians(500))
    assert robot.LWR_BASE_TO_J2 == pytest.approx(0.31)
    assert robot.LWR_REACH == pytest.approx(1.1)


def test_finger_geometry_consistent():
    tip = robot.GRIPPER_BODY_SIZE[2] + robot.FINGER_LENGTH
    assert tip == pytest.approx(robot.GRIPPER_TCP_DEFAULT + robot.FINGER_TIP_BEYOND_TCP)
    assert robot.FINGER_STROKE * 2 == robot.GRIPPER_MAX_OPENING


def test_grip_force_law_fits_reference():
    # a 0.05 m cube: about 6 N at command 0.05, 40 N at 0.025, 90 N at 0
    for cmd, ref in ((0.05, 6.0), (0.025, 40.0), (0.0, 90.0)):
        assert robot.grip_force(0.05, cmd) == pytest.approx(ref, abs=7.0)
    assert robot.grip_force(0.05, 0.06) == robot.GRIP_FORCE_CONTACT
    assert robot.grip_force(0.05, 0.0, in_contact=False) == 0.0
    assert robot.grip_force(1.0, 0.0) == robot.GRIPPER_MAX_FORCE


def test_optical_rotation():
    R = rpy_to_matrix(*robot.OPTICAL_RPY)
    # columns: optical x, y, z in the camera frame (x forward, y left, z up)
    assert np.allclose(R[:, 2], [1, 0, 0])
    assert np.allclose(R[:, 0], [0, -1, 0])
    assert np.allclose(R[:, 1], [0, 0, -1])


def test_frames():
    assert len(set(robot.FRAME_NAMES)) == len(robot.FRAME_NAMES)
    assert "scene_depth_cam_optical" in robot.FRAME_NAMES
    assert set(robot.CAMERA_MOUNTS) == set(robot.CAMERA_NAMES)


def test_colors():
    assert set(colors.NAMED_COLORS) == {"red", "green", "blue", "cyan", "magenta", "yellow"}
    assert colors.hex_to_rgb("#FF0000") == (1.0, 0.0, 0.0)
    assert colors.hex_to_rgb("00ffff") == (0.0, 1.0, 1.0)
    assert colors.normalize_hex("0xFFff00") == "ffff00"
    assert colors.rgb_to_hex((1.0, 0.0, 1.0)) == "ff00ff"
    assert colors.nearest_color_name((0.8, 0.1, 0.15)) == "red"
    assert colors.nearest_color_name("e0e020") == "yellow"
    assert colors.color_name_of("#00ff00") == "green"
    assert colors.color_name_of("123456") is None
    for bad in ("ff00", "gg0000", 255, None, "#ff00001"):
        with pytest.raises(ValueError):
            colors.normalize_hex(bad)


def test_description_error_text():
    e = DescriptionError("objects.a.shape[0].size", "must have 3 entries", "scene.yml")
    assert e.key == "objects.a.shape[0].size" and e.source == "scene.yml"
    assert str(e) == "scene.yml: objects.a.shape[0].size: must have 3 entries"
    assert str(DescriptionError("k", "bad")) == "k: bad"
