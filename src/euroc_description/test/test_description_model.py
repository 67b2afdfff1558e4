import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.errors import DescriptionError
from euroc_description.model import RobotModel, build_model, camera_joint_name
from euroc_description.poses import invert_transform, pose_to_matrix

rng = np.random.default_rng(7)


def _tilted_model() -> RobotModel:
    d = yaml.safe_load((Path(__file__).parent / "fixtures" / "task1_like.yml").read_text())
    d["robot"]["pose"] = [0.1, -0.2, 0.05, 0.1, -0.05, 0.7]
    d["robot"]["gripper_pose"] = [0.0, 0.0, 0.01, 0.0, 0.0, 0.785]
    return build_model(TaskDescription.from_dict(d))


TILTED_MODEL = _tilted_model()


def random_q(gen=rng) -> np.ndarray:
    lo = np.array([robot.POSITION_LIMITS[j][0] for j in robot.JOINT_NAMES])
    hi = np.array([robot.POSITION_LIMITS[j][1] for j in robot.JOINT_NAMES])
    return gen.uniform(lo, hi)


def test_frames_and_joint_names(task1):
    m = build_model(task1)
    assert set(m.frames) == set(robot.FRAME_NAMES)
    assert m.root == "world"
    assert m.movable_joints == (
        "axis_x", "axis_y", *robot.ARM_JOINTS, "gripper", *robot.FINGER_JOINTS,
        "cam_pan", "cam_tilt",
    )  # fmt: skip
    fixed = {n for n, j in m.joints.items() if j.type == "fixed"}
    assert {
        "world_to_axes_base",
        "axes_to_lwr_base",
        "lwr_link_7_to_gripper_base",
        "gripper_base_to_tcp",
        "world_to_mast_base",
        "mast_base_to_pan_tilt_base",
        "cam_tilt_link_to_scene_rgb_cam",
        "scene_rgb_cam_to_scene_depth_cam",
        "gripper_base_to_tcp_rgb_cam",
        "tcp_rgb_cam_to_tcp_depth_cam",
        "scene_rgb_cam_to_scene_rgb_cam_optical",
        "tcp_depth_cam_to_tcp_depth_cam_optical",
    } <= fixed
    assert m.chain("tcp") == [
        "world", "axes_base", "axis_x_carriage", "axis_y_carriage", "lwr_base",
        *robot.LWR_LINKS, "gripper_base", "tcp",
    ]  # fmt: skip
    assert m.chain("scene_depth_cam_optical")[-4:] == [
        "cam_tilt_link", "scene_rgb_cam", "scene_depth_cam", "scene_depth_cam_optical",
    ]  # fmt: skip
    assert camera_joint_name("gripper_base", "tcp_rgb_cam") == "gripper_base_to_tcp_rgb_cam"


def test_partial_sensors(task5):
    m = build_model(task5)
    assert "tcp_rgb_cam" not in m.links and "scene_depth_cam_optical" in m.links


def test_straight_arm(task1):
    F = build_model(task1).forward()
    total = 0.31 + 0.2 + 0.2 + 0.2 + 0.19 + 0.08
    assert np.allclose(F["lwr_link_2"][:3, 3], [0, 0, 0.31])
    assert np.allclose(F["lwr_link_7"][:3, 3], [0, 0, total])
    assert np.allclose(F["tcp"], pose_to_matrix([0, 0, total + 0.093, 0, 0, 0]))


def test_joint_axes(task1):
    m = build_model(task1)
    base = m.forward()
    # J2 about +y tips the arm towards +x; J4 about -y tips the forearm towards -x
    F = m.forward({"lwr_joint_2": math.pi / 2})
    assert F["tcp"][0, 3] == pytest.approx(0.2 + 0.2 + 0.2 + 0.19 + 0.08 + 0.093)
    F = m.forward({"lwr_joint_4": math.pi / 2})
    assert F["tcp"][0, 3] == pytest.approx(-(0.2 + 0.19 + 0.08 + 0.093))
    F = m.forward({"axis_x": 0.3, "axis_y": -0.2})
    assert np.allclose(F["lwr_base"][:3, 3], [0.3, -0.2, 0.0])
    F = m.forward({"lwr_joint_1": 0.5, "lwr_joint_7": 0.4})
    assert np.allclose(F["tcp"][:3, 3], base["tcp"][:3, 3])
    assert np.allclose(F["tcp"][:3, :3], pose_to_matrix([0, 0, 0, 0, 0, 0.9])[:3, :3])


def test_fingers_follow_opening(task1):
    m = build_model(task1)
    F = m.forward({"gripper": 0.05})
    tcp = F["tcp"]
    left = invert_transform(tcp) @ F["gripper_finger_left"]
    right = invert_transform(tcp) @ F["gripper_finger_right"]
    assert np.allclose(left[:3, 3], [0, 0.025, 0]) and np.allclose(right[:3, 3], [0, -0.025, 0])
    assert m.joint_values({"gripper": 0.05})["gripper_finger_right_joint"] == 0.025
    with pytest.raises(DescriptionError, match="mimic"):
        m.forward({"gripper_finger_left_joint": 0.01})
    # inner faces of the finger boxes at +-opening/2, tips 0.02 beyond the TCP
    for name, sign in (("gripper_finger_left", 1), ("gripper_finger_right", -1)):
        (prim,) = m.links[name].primitives
        lo, hi = prim.bounds(invert_transform(tcp) @ F[name])
        inner = lo[1] if sign > 0 else hi[1]
        assert inner == pytest.approx(sign * 0.025)
        assert hi[2] == pytest.approx(robot.FINGER_TIP_BEYOND_TCP)


def test_cameras(task1):
    m = build_model(task1)
    F = m.forward({"cam_tilt": 0.3})
    rgb, depth = F["scene_rgb_cam"], F["scene_depth_cam"]
    assert np.allclose(invert_transform(rgb) @ depth, pose_to_matrix([0, -0.04, 0, 0, 0, 0]))
    opt = invert_transform(rgb) @ F["scene_rgb_cam_optical"]
    assert np.allclose(opt[:3, 2], [1, 0, 0]) and np.allclose(opt[:3, 1], [0, 0, -1])
    tilt = F["cam_tilt_link"]
    assert np.allclose(invert_transform(tilt) @ rgb, pose_to_matrix([0.05, 0, 0, 0, 0, 0]))
    # the TCP camera looks along the approach (TCP z)
    tcp_opt = m.forward()["tcp_rgb_cam_optical"]
    assert np.allclose(tcp_opt[:3, 2], m.forward()["tcp"][:3, 2])


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_forward_transform_and_arm_fk_agree(seed):
    m = TILTED_MODEL
    q = random_q(np.random.default_rng(seed))
    F = m.forward(q)
    T = m.transform("lwr_base", "tcp", q)
    assert np.allclose(T, invert_transform(F["lwr_base"]) @ F["tcp"])
    assert np.allclose(m.arm_fk(q[2:9]), T, atol=1e-12)
    as_dict = m.forward(dict(zip(robot.JOINT_NAMES, q, strict=True)))
    assert all(np.allclose(as_dict[k], F[k]) for k in F)


def test_jacobian_numeric(task1):
    m = build_model(task1)
    q = random_q()[2:9]
    J = m.arm_jacobian(q)
    eps = 1e-6
    T0 = m.arm_fk(q)
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = eps
        T1 = m.arm_fk(q + dq)
        assert np.allclose((T1[:3, 3] - T0[:3, 3]) / eps, J[:3, i], atol=1e-5)
        dR = T1[:3, :3] @ T0[:3, :3].T
        w = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2 * eps)
        assert np.allclose(w, J[3:, i], atol=1e-5)


def test_offsets(task1):
    off = [0.004, -0.003, 0.002, 0.0035, -0.003, 0.0085]
    plain = build_model(task1)
    held = build_model(
        task1, {"world_to_axes_base": off, "gripper_base_to_tcp": [0, 0, 0.01, 0, 0, 0]}
    )
    q = random_q()
    P, H = plain.forward(q), held.forward(q)
    assert np.allclose(H["axes_base"], P["axes_base"] @ pose_to_matrix(off))
    assert np.allclose(
        H["tcp"][:3, 3], (H["gripper_base"] @ pose_to_matrix([0, 0, 0.103, 0, 0, 0]))[:3, 3]
    )
    # the fingers move with the true TCP
    assert np.allclose(
        invert_transform(H["tcp"]) @ H["gripper_finger_left"],
        invert_transform(P["tcp"]) @ P["gripper_finger_left"],
    )
    assert np.allclose(H["mast_base"], P["mast_base"])
    with pytest.raises(DescriptionError) as info:
        build_model(task1, {"no_such_joint": [0] * 6})
    assert info.value.key == "offsets.no_such_joint"
    with pytest.raises(DescriptionError) as info:
        build_model(task1, {"world_to_mast_base": [0, 0]})
    assert info.value.key == "offsets.world_to_mast_base"


def test_mass_properties(task1):
    m = build_model(task1)
    for link in m.links.values():
        assert link.mass > 0
        eig = np.linalg.eigvalsh(link.inertia)
        assert np.all(eig > 0), link.name
        assert np.allclose(link.inertia, link.inertia.T)
        a, b, c = sorted(eig)
        assert c <= a + b + 1e-12, link.name  # triangle inequality of principal moments
    assert m.links["gripper_base"].mass == robot.GRIPPER_MASS
    assert 2.0 <= m.links["lwr_link_2"].mass <= 4.0
    types = {p.type for link in m.links.values() for p in link.primitives}
    assert types <= {"box", "cylinder", "sphere"}


def test_bad_q(task1):
    m = build_model(task1)
    with pytest.raises(DescriptionError, match="12 values"):
        m.forward([0.0] * 9)
    with pytest.raises(DescriptionError) as info:
        m.forward({"lwr_joint_8": 0.0})
    assert info.value.key == "lwr_joint_8"
    with pytest.raises(DescriptionError):
        m.transform("world", "nowhere")
    with pytest.raises(DescriptionError):
        m.arm_fk([0.0] * 6)


def test_from_description_alias(task1):
    assert isinstance(RobotModel.from_description(task1), RobotModel)
