"""The executor's geometric helpers, without ROS."""

import math
from pathlib import Path

import numpy as np
import pytest

from euroc_description.poses import pose_to_matrix
from euroc_sim.scenes import SceneLibrary
from euroc_state_machine import views
from euroc_state_machine.executor import TABLE_SNAP, MotionStatus, rest_on_table

D = SceneLibrary().load("task1_v1").description


@pytest.mark.parametrize("dz", [-0.02, -0.005, 0.012, 0.025])
def test_an_estimate_near_the_table_is_set_on_it(dz):
    T = pose_to_matrix([0.4, 0.1, 0.025 + dz, 0.0, 0.0, 0.7])  # the 5 cm cube
    out, shift = rest_on_table(D, "red_cube", T)
    assert out[2, 3] == pytest.approx(0.025)
    assert shift == pytest.approx(-dz)
    assert np.allclose(out[:2], T[:2]) and np.allclose(out[:3, :3], T[:3, :3])


def test_an_estimate_far_from_the_table_is_left_alone():
    T = pose_to_matrix([0.4, 0.1, 0.025 + TABLE_SNAP + 0.05, 0.0, 0.0, 0.0])  # held, lifted
    out, shift = rest_on_table(D, "red_cube", T)
    assert shift == 0.0 and np.array_equal(out, T)


def test_a_lying_handle_rests_on_its_lowest_point():
    T = pose_to_matrix([0.0, 0.5, 0.01, 0.0, 0.0, 0.2])
    out, _ = rest_on_table(D, "blue_handle", T)
    assert out[2, 3] == pytest.approx(0.025)  # its end cubes are 5 cm


def test_close_range_alternatives_keep_the_cameras_over_the_object():
    offset = views.tcp_camera_offset(D)
    obj = (0.3, 0.3, 0.025)
    alternatives = views.close_range_views(obj, camera_offset=offset)
    assert len(alternatives) == 8
    yaws = {round(v.yaw, 6) for v in alternatives}
    assert len(yaws) == 4 and round(math.pi / 2, 6) in yaws
    for v in alternatives:
        cam = v.tcp_pose() @ np.array([*offset, 1.0])
        assert np.allclose(cam[:2], obj[:2], atol=1e-9)


def test_motion_status_names_every_result_of_the_motion_actions():
    actions = Path(__file__).resolve().parents[2] / "euroc_msgs" / "action"
    for name in ("MoveToPose", "MoveToJoints", "MoveLinear"):
        result = (actions / f"{name}.action").read_text().split("---")[1]
        codes = [ln.split()[1].split("=") for ln in result.splitlines() if "=" in ln]
        assert [c for c, _ in codes] == [m.value for m in MotionStatus][: len(codes)], name
        assert [int(v) for _, v in codes] == list(range(len(codes))), name
    assert MotionStatus.TIMEOUT == "TIMEOUT" and f"{MotionStatus.NO_PLAN}" == "NO_PLAN"
