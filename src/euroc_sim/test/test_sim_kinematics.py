"""The host's IK search (search_ik_solution) on the simulator's model, without pybullet."""

from __future__ import annotations

import types

import numpy as np
import pytest

from euroc_description import robot
from euroc_description.model import build_model
from euroc_description.poses import position_quaternion_to_matrix
from euroc_sim import kinematics
from euroc_sim.scenes import SceneLibrary


@pytest.fixture(scope="module")
def world():
    return types.SimpleNamespace(model=build_model(SceneLibrary().load("task1_v1").description))


def limits():
    return {
        j: types.SimpleNamespace(lower=b[0], upper=b[1]) for j, b in robot.POSITION_LIMITS.items()
    }


def test_arm_reach_is_the_straight_arm(world):
    shoulder, reach = kinematics.arm_reach(world.model)
    straight = world.model.arm_fk(np.zeros(7))[:3, 3]
    assert np.allclose(shoulder, [0.0, 0.0, 0.31])
    assert reach == pytest.approx(np.linalg.norm(straight - shoulder))


@pytest.mark.parametrize("position", [[5.0, 0.0, 0.0], [0.0, 0.0, 1.3], [1e300, 0.0, 0.0]])
def test_search_ik_tcp_frame_beyond_reach(world, monkeypatch, position):
    # the fuzzer's search_ik_solution for an unreachable tcp_frame: 41 restarts of 150
    # iterations each (> 10 s on the loaded machine) before the refusal
    def no_iterations(*_args):
        raise AssertionError("a target out of reach needs no iteration")

    monkeypatch.setattr(kinematics, "_solve_from", no_iterations)
    target = np.eye(4)
    target[:3, 3] = position
    assert kinematics.search_ik(world, np.zeros(7), target, limits()) is None


def test_search_ik_still_finds_a_reachable_pose(world):
    q = np.array([0.1, 0.6, -0.2, -1.2, 0.1, 0.9, 0.3])
    target = world.model.arm_fk(q)
    solution = kinematics.search_ik(world, np.zeros(7), target, limits())
    assert solution is not None
    assert np.allclose(world.model.arm_fk(solution)[:3, 3], target[:3, 3], atol=1e-4)


def test_search_ik_tcp_frame_unreachable_within_reach_gives_up_stalled_starts(world):
    # the fuzzer's search_ik_solution (start [-2.51, -0.16, -0.91, -0.69, 0.92, 1.15, 0],
    # tcp_frame (0.093, 0, 0.677) turned about x by about 180 degrees): within reach, yet
    # every start stalls in a local minimum; all 41 ran their 150 iterations (> 20 s on
    # the loaded machine) before the refusal
    target = position_quaternion_to_matrix(
        [0.09310453563897458, 0.0, 0.6769986096080965],
        [0.009337842736241027, -0.6220241533503349, -0.7829423716607963, 0.0],
    )
    start = np.array([-2.5074, -0.15523, -0.91339, -0.69418, 0.9196, 1.15328, 0.0])
    calls = []
    model = world.model
    counting = types.SimpleNamespace(
        forward=model.forward,
        arm_jacobian=model.arm_jacobian,
        arm_fk=lambda q: calls.append(1) or model.arm_fk(q),
    )
    found = kinematics.search_ik(types.SimpleNamespace(model=counting), start, target, limits())
    assert found is None
    starts = 1 + kinematics.IK_RESTARTS
    assert len(calls) < starts * kinematics.IK_ITERATIONS / 2, len(calls)
