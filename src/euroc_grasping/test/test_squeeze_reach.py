"""The closing command from the force law, and the kinematic reachability fallback."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_grasping.errors import GraspingError
from euroc_grasping.reach import KinematicReach
from euroc_grasping.squeeze import (
    TORSION_RADIUS,
    closing_command,
    required_force,
    squeeze_for_force,
    strongest,
    turn_force,
)

DESCRIPTION = """
task_name: t
robot: {pose: [0, 0, 0, 0, 0, 0]}
mast_of_cam: {base_pose: [1.2, 0, -0.75, 0, 0, 3.14159], pan_tilt_base: [0, 0, 2, 0, 0, 0]}
"""


@settings(max_examples=50, deadline=None)
@given(width=st.floats(0.005, 0.065), mass=st.floats(0.0, 2.0))
def test_closing_command_holds_the_weight(width, mass):
    cmd, force = closing_command(width, mass)
    assert 0.0 <= cmd < width
    assert force == pytest.approx(robot.grip_force(width, cmd))
    need = required_force(mass)
    assert force >= need - 1e-3 or cmd == 0.0
    # The friction of two fingers (mu 1) carries the safety factor times the weight.
    if cmd > 0:
        assert 2 * 1.0 * force >= min(4.0 * mass * robot.GRAVITY, 2 * 60.0) - 1e-2
        # and the squeeze is the smallest that does it
        assert robot.grip_force(width, cmd + 1e-4) < need


def test_required_force_bounds_and_errors():
    assert required_force(0.0) == 20.0
    assert required_force(100.0) == 60.0
    assert required_force(2.0) == pytest.approx(4 * 2.0 * robot.GRAVITY / 2)
    with pytest.raises(GraspingError):
        required_force(1.0, friction=0.0)
    with pytest.raises(GraspingError):
        squeeze_for_force(0.0, 10.0)
    assert squeeze_for_force(0.05, 1.0) == 0.0


def test_a_torque_about_the_closing_line_takes_more_force_up_to_what_the_fingers_press():
    # 0.49 kg, 2 cm off the centre of mass: 0.096 N m, held twice by two contact lines
    torque = 0.49 * robot.GRAVITY * 0.02
    need = turn_force(torque, friction=1.0, safety=2.0)
    assert need == pytest.approx(2 * torque / (2 * TORSION_RADIUS))
    close, force = closing_command(0.022, 0.49, hold=need)
    assert force >= need - 1e-6 and close < 0.022
    # more than the fingers press on that width: the most they press, closed fully
    close, force = closing_command(0.022, 0.49, hold=10 * strongest(0.022))
    assert close == 0.0 and force == pytest.approx(strongest(0.022))
    assert closing_command(0.022, 0.49)[1] == pytest.approx(20.0, abs=1e-3)
    with pytest.raises(GraspingError):
        turn_force(-1.0)


def test_kinematic_reach_finds_poses_of_known_configurations():
    model = build_model(TaskDescription.from_yaml(DESCRIPTION))
    reach = KinematicReach(model)
    rng = np.random.default_rng(7)
    print("seed 7")
    ok = 0
    for _ in range(10):
        q = np.array(
            [
                rng.uniform(-2, 2),
                rng.uniform(0.2, 1.2),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-1.8, -0.6),
                rng.uniform(-0.5, 0.5),
                rng.uniform(0.3, 1.5),
                0.0,
            ]
        )
        T = reach.base((0.0, 0.0)) @ model.arm_fk(q)
        found, q9 = reach.check_one(T)
        if found:
            ok += 1
            T2 = reach.base((0.0, 0.0)) @ model.arm_fk(q9[2:])
            assert np.linalg.norm(T2[:3, 3] - T[:3, 3]) < 1.5e-3
    assert ok >= 9
    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.5)
    assert reach.check([far]) == [(False, None)]
    assert math.isfinite(ok)
