"""The observer's stop-condition tables, bookkeeping and grip decisions (no ROS)."""

import numpy as np
import pytest

from euroc_description import robot
from euroc_observer import grip_check as gc
from euroc_observer import stop_conditions as sc


@pytest.mark.parametrize("phase", sc.PHASES)
def test_levels_relax_monotonically_up_to_ninety_percent(phase):
    top = sc.max_level(phase)
    assert top >= 1
    previous = None
    for level in range(top + 1):
        conds = sc.phase_conditions(phase, level)
        has_force = phase in (sc.APPROACH, sc.GRASP, sc.PLACE)
        assert len(conds) == len(robot.ARM_JOINTS) + int(has_force)
        if has_force:
            assert conds[0].condition_type == sc.TOOL_FORCE
        for c, j in zip(conds[int(has_force) :], robot.ARM_JOINTS, strict=True):
            assert c.joint_name == j and c.operator == "|>"
            assert 0.5 * robot.TORQUE_LIMITS[j] - 1e-9 <= c.threshold
            assert c.threshold <= 0.9 * robot.TORQUE_LIMITS[j] + 1e-9
            assert phase in c.meaning
        if previous is not None:
            assert all(a.threshold > b.threshold for a, b in zip(conds, previous, strict=True))
        previous = conds
    with pytest.raises(sc.ConditionError):
        sc.phase_conditions(phase, top + 1)


def test_unknown_phase_is_an_error():
    with pytest.raises(sc.ConditionError):
        sc.phase_conditions("dance", 0)


def test_stop_now_index_stays_explainable_and_armed_indices_keep_their_meaning():
    book = sc.ConditionBook()
    armed = book.arm(sc.APPROACH, 1)
    sent = book.stop_now("cancelled by motion")
    assert sent[: len(armed)] == armed
    extra = sent[-1]
    # The extra condition holds for any torque the simulator can measure.
    assert extra.operator == "|<" and extra.threshold > 1e6
    cond, phase, _ = book.explain(len(armed))
    assert phase == sc.STOP_NOW and "cancelled by motion" in cond.meaning
    cond, phase, level = book.explain(2)
    assert cond == armed[2] and phase == sc.APPROACH and level == 1
    assert book.explain(99) is None
    book.arm(sc.PLACE, 0)
    assert book.explain(len(armed)) is None  # a new arming forgets the stop


def test_parse_stop_reason():
    assert sc.parse_stop_reason("stop_condition 3") == 3
    assert sc.parse_stop_reason("stopped: stop_condition 12 (x)") == 12
    assert sc.parse_stop_reason("path finished") is None
    assert sc.parse_stop_reason("stop_condition x") is None


def test_parse_stop_reason_stop_condition_superscript_two():
    # the fuzzer's explain_stop(stop_reason="stop_condition ²"): '²'.isdigit() holds, and
    # int('²') raised out of the service handler
    assert sc.parse_stop_reason("stop_condition ²") is None
    assert sc.parse_stop_reason("stop_condition 1²") == 1
    assert sc.parse_stop_reason("stop_condition \u0663") is None  # an Arabic-Indic 3


def test_grip_decisions():
    cfg = gc.GripConfig()
    assert gc.classify(0.0005, 0.0, 0.0, cfg).state == gc.EMPTY  # closed on nothing
    assert gc.classify(0.05, 0.041, 0.0, cfg).state == gc.EMPTY  # stalled, no load
    # lifted at one end: half the described mass
    partial = gc.classify(0.05, 0.041, 0.26, cfg, expected_mass=0.49)
    assert partial.state == gc.EMPTY and "one end" in partial.reason
    assert gc.classify(0.05, 0.041, 0.245, cfg, expected_mass=0.25).state == gc.GRIPPED
    v = gc.classify(0.05, 0.041, 0.25, cfg)
    assert v.state == gc.GRIPPED and v.mass == pytest.approx(0.25)


def test_mass_from_a_turned_wrench():
    m = 0.3
    # TCP pointing down (z down): a weight along world -z reads +z in the TCP frame.
    R = np.diag([1.0, -1.0, -1.0])
    f_tcp = R.T @ np.array([0.0, 0.0, -m * robot.GRAVITY])
    rng = np.random.default_rng(3)
    forces = [gc.world_force(f_tcp + rng.normal(0, 0.02, 3), R) for _ in range(20)]
    assert gc.mass_from_forces(forces) == pytest.approx(m, rel=0.02)


def test_tcp_force_from_torques_inverts_the_jacobian():
    rng = np.random.default_rng(5)
    J = rng.normal(size=(6, 7))
    w = np.array([1.0, -2.0, 3.0, 0.1, 0.0, -0.2])
    tau = -J.T @ w
    f = gc.tcp_force_from_torques(J, tau, np.eye(3))
    assert np.allclose(f, w[:3])


def test_loss_watcher_needs_consecutive_evidence():
    cfg = gc.GripConfig(samples=3)
    w = gc.LossWatcher(grip_width=0.05, mass=0.25, cfg=cfg)
    assert w.update(0.05, 0.041, 0.0) is None
    assert w.update(0.03, 0.041, 0.0) is None  # one sample is not enough
    assert w.update(0.05, 0.041, 0.0) is None  # and the count resets
    for _ in range(2):
        assert w.update(0.041, 0.041, 0.0) is None
    assert "closed past" in w.update(0.041, 0.041, 0.0)
    w2 = gc.LossWatcher(grip_width=0.05, mass=0.25, cfg=cfg)
    weight = 0.25 * robot.GRAVITY
    for _ in range(2):
        assert w2.update(0.05, 0.041, +weight) is None
    assert "vanished" in w2.update(0.05, 0.041, +weight)
    # Holding steady (the declared load compensates the weight) is not a loss.
    w3 = gc.LossWatcher(grip_width=0.05, mass=0.25, cfg=cfg)
    assert all(w3.update(0.05, 0.041, 0.1) is None for _ in range(10))


def test_conditions_that_hold_already_are_not_watched_until_the_next_arming():
    plain = sc.phase_conditions(sc.FREE_MOTION, 0)
    present = [0.0] * len(plain)
    present[1] = -120.0  # lwr_joint_2 pressing (threshold 88 Nm)
    book = sc.ConditionBook()
    conds = book.arm(sc.FREE_MOTION, 0, present=present)
    assert conds[1].threshold >= 1e9 and "not watched" in conds[1].meaning
    for c in conds[:1] + conds[2:]:
        assert c.threshold == pytest.approx(0.9 * robot.TORQUE_LIMITS[c.joint_name])
    assert book.explain(1)[0] == conds[1]
    assert book.arm(sc.FREE_MOTION, 0, present=[0.0] * len(plain)) == plain
