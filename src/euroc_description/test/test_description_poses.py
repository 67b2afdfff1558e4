import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_description import poses

angle = st.floats(-math.pi, math.pi, allow_nan=False)
coord = st.floats(-10, 10, allow_nan=False)
pose6 = st.tuples(coord, coord, coord, angle, st.floats(-1.5, 1.5), angle)
quat = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)


def _is_rotation(R):
    return np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)


def test_rpy_convention_is_urdf():
    r, p, y = 0.3, -0.4, 1.1

    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    assert np.allclose(poses.rpy_to_matrix(r, p, y), rz(y) @ ry(p) @ rx(r))


@settings(max_examples=300)
@given(pose6)
def test_pose_matrix_round_trip(p):
    T = poses.pose_to_matrix(p)
    assert _is_rotation(T[:3, :3])
    back = poses.matrix_to_pose(T)
    assert np.allclose(poses.pose_to_matrix(back), T, atol=1e-9)
    assert np.allclose(back, p, atol=1e-7)


@given(angle, angle)
def test_gimbal_lock(r, y):
    for pitch in (math.pi / 2, -math.pi / 2):
        T = poses.pose_to_matrix([0, 0, 0, r, pitch, y])
        assert np.allclose(poses.pose_to_matrix(poses.matrix_to_pose(T)), T, atol=1e-9)


@settings(max_examples=300)
@given(quat)
def test_quaternion_round_trip(q):
    q = np.asarray(q) / np.linalg.norm(q)
    R = poses.quaternion_to_matrix(q)
    assert _is_rotation(R)
    q2 = poses.matrix_to_quaternion(R)
    assert q2[3] >= 0
    assert np.allclose(q2, q if q[3] >= 0 else -q, atol=1e-9) or np.isclose(q[3], 0)
    assert np.allclose(poses.quaternion_to_matrix(q2), R, atol=1e-9)
    assert np.allclose(poses.rpy_to_matrix(*poses.quaternion_to_rpy(q)), R, atol=1e-9)


@given(angle, st.floats(-1.5, 1.5), angle)
def test_rpy_quaternion_agree(r, p, y):
    q = poses.rpy_to_quaternion(r, p, y)
    assert np.allclose(poses.quaternion_to_matrix(q), poses.rpy_to_matrix(r, p, y), atol=1e-12)


@given(quat, quat)
def test_quaternion_multiply(a, b):
    Ra, Rb = poses.quaternion_to_matrix(a), poses.quaternion_to_matrix(b)
    ab = poses.quaternion_multiply(poses.quaternion_normalize(a), poses.quaternion_normalize(b))
    assert np.allclose(poses.quaternion_to_matrix(ab), Ra @ Rb, atol=1e-9)
    qa = poses.quaternion_normalize(a)
    ident = poses.quaternion_multiply(qa, poses.quaternion_conjugate(qa))
    assert np.allclose(ident, [0, 0, 0, 1], atol=1e-12)
    assert poses.quaternion_angle(qa, qa) == pytest.approx(0.0, abs=1e-6)


@given(pose6)
def test_inverse(p):
    T = poses.pose_to_matrix(p)
    assert np.allclose(poses.invert_transform(T) @ T, np.eye(4), atol=1e-9)
    assert np.allclose(poses.invert_transform(T), np.linalg.inv(T), atol=1e-9)


@given(pose6, pose6)
def test_compose(a, b):
    c = poses.compose_poses(a, b)
    assert np.allclose(
        poses.pose_to_matrix(c), poses.pose_to_matrix(a) @ poses.pose_to_matrix(b), atol=1e-9
    )


class FakePoint:
    def __init__(self):
        self.x = self.y = self.z = 0.0


class FakeQuaternion:
    def __init__(self):
        self.x = self.y = self.z = 0.0
        self.w = 1.0


class FakePose:
    """Shaped like geometry_msgs/Pose."""

    def __init__(self):
        self.position = FakePoint()
        self.orientation = FakeQuaternion()


@given(pose6)
def test_msg_round_trip(p):
    msg = poses.to_pose_msg(p, FakePose)
    assert isinstance(msg, FakePose)
    assert isinstance(msg.position.x, float)
    assert np.allclose(poses.msg_to_matrix(msg), poses.pose_to_matrix(p), atol=1e-9)
    plain = poses.to_pose_msg(poses.pose_to_matrix(p))
    # compared as matrices: rpy is not unique at roll = +-pi or at gimbal lock
    assert np.allclose(
        poses.pose_to_matrix(poses.msg_to_pose(plain)), poses.pose_to_matrix(p), atol=1e-9
    )


def test_transform_like_msg_and_errors():
    tf = SimpleNamespace(
        translation=SimpleNamespace(x=1.0, y=2.0, z=3.0),
        rotation=SimpleNamespace(x=0.0, y=0.0, z=math.sin(0.5), w=math.cos(0.5)),
    )
    assert np.allclose(poses.msg_to_pose(tf), [1, 2, 3, 0, 0, 1.0])
    with pytest.raises(TypeError):
        poses.msg_to_matrix(object())
    with pytest.raises(ValueError, match="6 numbers"):
        poses.pose_to_matrix([1, 2, 3])
    with pytest.raises(ValueError, match="finite"):
        poses.pose_to_matrix([0, 0, float("nan"), 0, 0, 0])
    with pytest.raises(ValueError, match="zero norm"):
        poses.quaternion_to_matrix([0, 0, 0, 0])
