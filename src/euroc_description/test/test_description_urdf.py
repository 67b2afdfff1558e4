import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

import euroc_description.robot as robot
from euroc_description.model import build_model
from euroc_description.poses import pose_to_matrix, position_quaternion_to_matrix
from euroc_description.urdf import generate_urdf

OFFSETS = {
    "world_to_axes_base": [0.004, -0.003, 0.002, 0.0035, -0.003, 0.0085],
    "world_to_mast_base": [0.008, 0.006, -0.004, 0.006, -0.012, 0.016],
    "cam_tilt_link_to_scene_rgb_cam": [0.003, -0.002, 0.002, 0.004, -0.003, 0.005],
    "gripper_base_to_tcp": [0.0, 0.001, 0.002, 0.0, 0.01, 0.0],
}


def _parse(text):
    root = ET.fromstring(text)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    return root, links, joints


def _origin(el):
    o = el.find("origin")
    xyz = [float(v) for v in o.get("xyz").split()]
    rpy = [float(v) for v in o.get("rpy").split()]
    return pose_to_matrix(xyz + rpy)


def test_urdf_structure(any_description):
    text = generate_urdf(any_description)
    model = build_model(any_description)
    root, links, joints = _parse(text)
    assert root.tag == "robot"
    assert set(links) == set(model.links)
    assert set(joints) == set(model.joints)
    children = {el.find("child").get("link") for el in joints.values()}
    assert set(links) - children == {"world"}
    for name in robot.JOINT_NAMES:
        el = joints[name]
        lim = el.find("limit")
        lo, hi = robot.POSITION_LIMITS[name]
        assert float(lim.get("lower")) == lo and float(lim.get("upper")) == hi
        assert float(lim.get("velocity")) == robot.VELOCITY_LIMITS[name]
        assert float(lim.get("effort")) == robot.TORQUE_LIMITS[name]
        assert el.get("type") == robot.JOINT_TYPES[name]
    for name in robot.FINGER_JOINTS:
        mimic = joints[name].find("mimic")
        assert mimic.get("joint") == "gripper" and float(mimic.get("multiplier")) == 0.5
    assert links["world"].find("inertial") is None  # KDL refuses an inertial on the root
    for name, el in links.items():
        if name == "world":
            continue
        inertial = el.find("inertial")
        assert inertial is not None and float(inertial.find("mass").get("value")) > 0
        for geom in el.iter("geometry"):
            assert {c.tag for c in geom} <= {"box", "cylinder", "sphere"}


def test_urdf_chain_matches_model(task1):
    """Forward kinematics recomputed from the URDF text alone agrees with the model."""
    text = generate_urdf(task1, OFFSETS)
    model = build_model(task1, OFFSETS)
    _, _, joints = _parse(text)
    q = np.random.default_rng(3).uniform(-0.5, 0.5, 12)
    q[9] = 0.04
    values = model.joint_values(q)
    by_child = {el.find("child").get("link"): el for el in joints.values()}
    expected = model.forward(q)

    def world(link):
        if link == "world":
            return np.eye(4)
        el = by_child[link]
        T = world(el.find("parent").get("link")) @ _origin(el)
        if el.get("type") != "fixed":
            axis = np.array([float(v) for v in el.find("axis").get("xyz").split()])
            v = values[el.get("name")]
            if el.get("type") == "prismatic":
                T = T @ pose_to_matrix([*(axis * v), 0, 0, 0])
            else:
                T = T @ pose_to_matrix([0, 0, 0, *(axis * v)])  # principal axes only
        return T

    for link, T in expected.items():
        assert np.allclose(world(link), T, atol=1e-9), link


@pytest.fixture
def bullet():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


@pytest.mark.parametrize("offsets", [None, OFFSETS], ids=["described", "offsets"])
def test_kinematics_against_pybullet(task1, tmp_path, bullet, offsets):
    path = tmp_path / "robot.urdf"
    path.write_text(generate_urdf(task1, offsets))
    body = p.loadURDF(str(path), useFixedBase=True, physicsClientId=bullet)
    model = build_model(task1, offsets)
    n = p.getNumJoints(body, physicsClientId=bullet)
    info = [p.getJointInfo(body, i, physicsClientId=bullet) for i in range(n)]
    index = {i[12].decode(): i[0] for i in info}
    joint_index = {i[1].decode(): i[0] for i in info}
    assert set(index) | {"world"} == set(model.links)
    rng = np.random.default_rng(11)
    lo = np.array([robot.POSITION_LIMITS[j][0] for j in robot.JOINT_NAMES])
    hi = np.array([robot.POSITION_LIMITS[j][1] for j in robot.JOINT_NAMES])
    for _ in range(25):
        q = rng.uniform(lo, hi)
        for name, v in model.joint_values(q).items():
            p.resetJointState(body, joint_index[name], v, physicsClientId=bullet)
        expected = model.forward(q)
        for link, li in index.items():
            state = p.getLinkState(body, li, computeForwardKinematics=True, physicsClientId=bullet)
            got = position_quaternion_to_matrix(state[4], state[5])
            assert np.allclose(got, expected[link], atol=1e-6), link
