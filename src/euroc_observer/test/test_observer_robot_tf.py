"""The ROS-free cores of the relay and the robot-model node."""

import sys

import pytest

from euroc_observer.errors import ModelError, RelayError
from euroc_observer.joint_states import joint_state_fields
from euroc_observer.robot_model import ChildProcess, RestartGuard, RobotModelUpdater

NAMES = ["a", "b", "c"]


# --------------------------------------------------------------------------- relay


def test_fields_pass_through_in_the_telemetry_order():
    names, pos, eff = joint_state_fields(["c", "a", "b"], [3, 1, 2], [0.3, 0.1, 0.2], NAMES)
    assert names == ["c", "a", "b"] and pos == [3.0, 1.0, 2.0] and eff == [0.3, 0.1, 0.2]
    assert all(isinstance(v, float) for v in pos + eff)


def test_empty_torque_gives_empty_efforts():
    assert joint_state_fields(NAMES, [0, 0, 0], [], NAMES)[2] == []


@pytest.mark.parametrize(
    ("names", "pos", "tor", "match"),
    [
        (["a", "b"], [0, 0], [], "missing c"),
        (["a", "b", "b", "c"], [0] * 4, [], "more than once"),
        (NAMES, [0, 0], [], "measured.position"),
        (NAMES, [0, 0, 0], [1], "measured.torque"),
    ],
)
def test_bad_telemetry_is_named(names, pos, tor, match):
    with pytest.raises(RelayError, match=match):
        joint_state_fields(names, pos, tor, NAMES)


def test_default_expects_the_interface_joints():
    robot = pytest.importorskip("euroc_description.robot")
    names = list(robot.JOINT_NAMES)
    assert len(joint_state_fields(names, [0.0] * 12, [0.0] * 12)[0]) == 12
    with pytest.raises(RelayError, match="cam_tilt"):
        joint_state_fields(names[:-1], [0.0] * 11, [])


# --------------------------------------------------------------------------- model


def test_updater_applies_each_new_description_once():
    applied = []
    up = RobotModelUpdater(applied.append, generate=lambda t: f"<robot name='{t}'/>")
    assert up.update("one") and not up.update("one") and up.update("two")
    assert applied == ["<robot name='one'/>", "<robot name='two'/>"]


def test_updater_keeps_the_previous_model_on_error():
    def generate(text):
        if text == "bad":
            raise ModelError("no robot model from the description: robot.pose: missing")
        return "<robot/>"

    applied = []
    up = RobotModelUpdater(applied.append, generate=generate)
    up.update("good")
    with pytest.raises(ModelError, match="robot.pose"):
        up.update("bad")
    assert up.description_text == "good" and applied == ["<robot/>"]
    with pytest.raises(ModelError, match="no <robot>"):
        RobotModelUpdater(applied.append, generate=lambda t: "").update("x")


def test_urdf_from_a_real_description_if_available():
    pytest.importorskip("euroc_description.urdf")
    from euroc_observer.robot_model import urdf_from_description

    with pytest.raises(ModelError, match="no robot model"):
        urdf_from_description("objects: [1, 2")


def test_child_process_starts_and_stops_within_bounds():
    child = ChildProcess("sleeper")
    child.start([sys.executable, "-c", "import time; time.sleep(60)"])
    assert child.running and child.pid
    code = child.stop(timeout=2.0)
    assert code is not None and not child.running
    assert child.stop() is None  # idempotent


def test_child_process_that_ignores_sigint_is_terminated():
    prog = "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); time.sleep(60)"
    child = ChildProcess("stubborn")
    child.start([sys.executable, "-c", prog])
    assert child.stop(timeout=0.5) is not None


def test_child_process_reports_a_missing_executable():
    with pytest.raises(ModelError, match="not executable"):
        ChildProcess("rsp").start(["/nonexistent/robot_state_publisher"])


def test_restart_guard():
    now = [0.0]
    guard = RestartGuard(2.0, clock=lambda: now[0])
    assert guard.allow() and not guard.allow()
    now[0] = 2.5
    assert guard.allow()
