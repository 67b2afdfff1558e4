"""FK against pybullet's link poses of the generated URDF, IK round trips."""

from __future__ import annotations

import numpy as np
import pytest

from euroc_description import robot
from euroc_description.urdf import generate_urdf
from euroc_motion.errors import MotionError
from euroc_motion.kinematics import PLAN_JOINTS, Kinematics

SEED = 20240611


def test_fk_matches_pybullet(task4, tmp_path):
    pb = pytest.importorskip("pybullet")
    desc, _ = task4
    kin = Kinematics(desc)
    path = tmp_path / "robot.urdf"
    path.write_text(generate_urdf(desc))
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
        index = {}
        for j in range(pb.getNumJoints(body, physicsClientId=cid)):
            info = pb.getJointInfo(body, j, physicsClientId=cid)
            index[info[1].decode()] = j
            index["link:" + info[12].decode()] = j
        rng = np.random.default_rng(SEED)
        print("seed", SEED)
        worst = 0.0
        for _ in range(25):
            q = rng.uniform(kin.lower, kin.upper)
            for name, v in zip(PLAN_JOINTS, q, strict=True):
                pb.resetJointState(body, index[name], float(v), physicsClientId=cid)
            state = pb.getLinkState(
                body, index["link:tcp"], computeForwardKinematics=True, physicsClientId=cid
            )
            pos, quat = np.array(state[4]), np.array(state[5])
            T = kin.tcp_one(q)
            worst = max(worst, float(np.linalg.norm(T[:3, 3] - pos)))
            R = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
            assert np.allclose(T[:3, :3], R, atol=1e-5)
        assert worst < 1e-4  # 0.1 mm
    finally:
        pb.disconnect(cid)


def test_arm_fk_is_the_description_model(task4):
    desc, _ = task4
    kin = Kinematics(desc)
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(kin.lower, kin.upper)
        assert np.allclose(kin.arm_fk(q[2:]), kin.model.arm_fk(q[2:]), atol=1e-9)


def test_jacobian_matches_finite_differences(task4):
    desc, _ = task4
    kin = Kinematics(desc)
    q = np.array([0.1, -0.2, 0.3, 0.5, -0.4, -1.1, 0.2, 0.8, -0.3])
    T, J = kin.jacobian(q)
    eps = 1e-6
    for i in range(9):
        dq = q.copy()
        dq[i] += eps
        v = (kin.tcp_one(dq)[:3, 3] - T[0][:3, 3]) / eps
        assert np.allclose(J[0, :3, i], v, atol=1e-4)


@pytest.mark.parametrize("group", ["arm", "all"])
def test_ik_round_trip_within_limits(task4, group):
    desc, _ = task4
    kin = Kinematics(desc)
    rng = np.random.default_rng(SEED)
    solved = 0
    for i in range(12):
        q = rng.uniform(kin.lower, kin.upper)
        T = kin.tcp_one(q)
        seed = q + rng.normal(0.0, 0.3, 9)
        seed = np.clip(seed, kin.lower, kin.upper)
        if group == "arm":
            seed[:2] = q[:2]
        sols = kin.ik(T, seed, group, n_solutions=3, seed=i)
        if not sols:
            continue
        solved += 1
        for s in sols:
            dp, da = kin.pose_error(s, T)
            assert dp < 1e-4 and da < 1e-3
            assert np.all(s >= kin.lower - 1e-12) and np.all(s <= kin.upper + 1e-12)
        if group == "arm":
            assert all(np.allclose(s[:2], seed[:2]) for s in sols)
        dist = [np.max(np.abs(s - seed)) for s in sols]
        assert dist == sorted(dist)
        for a in range(len(sols)):
            for b in range(a):
                assert np.max(np.abs(sols[a] - sols[b])) > 0.2
    assert solved >= 11


def test_ik_several_distinct_solutions(task4):
    desc, _ = task4
    kin = Kinematics(desc)
    q = np.array([0.0, 0.0, 0.3, 0.6, -0.2, -1.2, 0.1, 0.9, 0.2])
    sols = kin.ik(kin.tcp_one(q), q, "arm", n_solutions=4, seed=3, restarts=48)
    assert len(sols) >= 3
    assert np.max(np.abs(sols[0] - q)) < 1e-3  # the seed itself is the nearest solution


def test_ik_unreachable_and_bad_input(task4):
    desc, _ = task4
    kin = Kinematics(desc)
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]
    assert kin.ik(T, np.zeros(9), "all", seed=0) == []
    with pytest.raises(MotionError):
        kin.ik(T, np.zeros(8), "arm")
    with pytest.raises(MotionError):
        kin.ik(T, np.zeros(9), "legs")
    with pytest.raises(MotionError):
        kin.ik(np.full((4, 4), np.nan), np.zeros(9), "arm")


def test_locked_axes_keep_the_axes(task1):
    kin = Kinematics(task1)
    assert kin.axes_locked
    q = np.array([0.0, 0.0, 0.2, 0.5, 0.0, -1.0, 0.0, 0.9, 0.0])
    sols = kin.ik(kin.tcp_one(q), np.zeros(9), "all", seed=1)
    assert sols and np.allclose(sols[0][:2], 0.0)
    with pytest.raises(MotionError):
        kin.ik(kin.tcp_one(q), np.zeros(9), "axes")
    assert robot.ARM_JOINTS == PLAN_JOINTS[2:]
