"""Headless tests of the simulation core (`euroc_sim.simulation.Simulation` over its
pybullet `World`): kinematics against physics, executed trajectories, grasping,
scoring and the log, request validation, determinism, torques and forces, stop
conditions, servo mode, the conveyor, calibration errors and the cameras.

No ROS: requests are the generated `euroc_c2_msgs` messages (plain Python classes) or
plain objects. Every test builds its own `Simulation` and steps it with
`sim.advance(n)` (1 ms physics steps); nothing asserts wall-clock time.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from sim_helpers import (
    ARM,
    ARM_IDX,
    DT,
    Limits,
    arm_q,
    cfg,
    condition,
    down,
    grasp,
    limits,
    move_tcp,
    read_log,
    run,
    scene,
    set_gripper,
    tmp_scene,
    world_force,
)

from euroc_description import robot
from euroc_description.model import build_model
from euroc_description.poses import invert_transform, pose_to_matrix
from euroc_sim import cameras
from euroc_sim.errors import RequestError, SceneError

# --- 1. kinematics against physics --------------------------------------------------------


def random_configuration(sim, rng) -> np.ndarray:
    lo = np.array([sim.limits[j].lower for j in robot.JOINT_NAMES])
    hi = np.array([sim.limits[j].upper for j in robot.JOINT_NAMES])
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("scene_name", ["task1_v1", "task2_v1_1", "task3_v1"])
def test_forward_kinematics_equals_pybullet(make_sim, scene_name):
    sim = make_sim(scene_name)
    w = sim.world
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = random_configuration(sim, rng)
        w.set_configuration(q)
        T_pb = invert_transform(w.link_pose("lwr_base")) @ w.link_pose("tcp")
        np.testing.assert_allclose(sim.forward_kinematics(q[ARM_IDX]), T_pb, atol=1e-6)


def test_ik_round_trip_and_unreachable(make_sim):
    sim = make_sim("task1_v1")
    rng = np.random.default_rng(11)
    lo = np.array([sim.limits[j].lower for j in ARM])
    hi = np.array([sim.limits[j].upper for j in ARM])
    for _ in range(5):
        target = sim.forward_kinematics(rng.uniform(0.8 * lo, 0.8 * hi))
        start = rng.uniform(0.8 * lo, 0.8 * hi)
        q = sim.search_ik(start, target)
        assert q.shape == (7,)
        assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
        np.testing.assert_allclose(sim.forward_kinematics(q), target, atol=1e-4)
    # A solution nearest the start: asking from the solution returns (about) it.
    q2 = sim.search_ik(q, target)
    assert np.linalg.norm(q2 - q) < 1e-3

    far = down(2.0, 0.0, 0.5)
    n = len(sim.refused)
    with pytest.raises(RequestError, match="no IK solution"):
        sim.search_ik(np.zeros(7), far)
    assert sim.refused[n]["service"] == "search_ik_solution"
    with pytest.raises(RequestError, match="7 joints"):
        sim.forward_kinematics([0.0] * 6)
    with pytest.raises(RequestError, match="lwr_joint_2"):
        sim.forward_kinematics([0.0, 3.0, 0, 0, 0, 0, 0])
    # still answers afterwards
    np.testing.assert_allclose(
        sim.forward_kinematics(np.zeros(7))[:3, 3],
        [0, 0, sum(robot.LWR_JOINT_OFFSETS) + robot.GRIPPER_TCP_DEFAULT],
        atol=1e-9,
    )


# --- 2. trajectories in physics -----------------------------------------------------------


def test_multi_via_point_path_in_physics(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    points = [
        [0.3, 0.5, -0.2, -1.0, 0.2, 0.8, 0.1],
        [0.6, 0.3, 0.1, -1.3, -0.2, 0.5, -0.3],
        [0.2, 0.7, 0.0, -0.8, 0.0, 0.9, 0.4],
    ]
    lims = limits(sim, ARM, v_scale=0.5, acc=3.0)
    vmax = np.array([lim.max_velocity for lim in lims])
    via = sim.timing(ARM, cfg(w.target_position[ARM_IDX]), [cfg(p) for p in points], lims, None)
    assert len(via) == 3 and all(b > a for a, b in zip([0.0, *via], via, strict=False))

    t0 = sim.time
    rec_t, rec_q, rec_v, rec_a = [], [], [], []

    def record(s):
        tel = s.telemetry()
        rec_t.append(tel["time"] - t0)
        rec_q.append(tel["commanded_position"][ARM_IDX])
        rec_v.append(tel["commanded_velocity"][ARM_IDX])
        rec_a.append(tel["commanded_acceleration"][ARM_IDX])

    a = run(sim, ARM, points, lims, record=record)
    assert a.stop_reason == "path finished"
    np.testing.assert_allclose(a.trajectory.via_times, via, rtol=0, atol=1e-12)
    # the motion took its planned time (it ends at the first step reaching it)
    assert via[-1] <= rec_t[-1] < via[-1] + 2 * DT

    rec_t, rec_q = np.array(rec_t), np.array(rec_q)
    rec_v, rec_a = np.abs(rec_v), np.abs(rec_a)
    assert np.all(rec_v <= vmax * (1 + 1e-6)), (rec_v.max(axis=0), vmax)
    assert np.all(rec_a <= 3.0 * (1 + 1e-6))
    assert np.all(rec_v.max(axis=0) > 0.3 * vmax), "the path should use its limits"

    # Via points: the commanded position at the via times (linear interpolation between
    # 1 ms samples; the acceleration limit bounds its error to a dt^2 / 8 < 1e-6).
    for k, (tv, p) in enumerate(zip(via, points, strict=True)):
        q_at = [np.interp(tv, rec_t, rec_q[:, j]) for j in range(7)]
        np.testing.assert_allclose(q_at, p, atol=1e-5, err_msg=f"via point {k}")
    np.testing.assert_array_equal(rec_q[-1], points[-1])

    err_end = np.abs(arm_q(sim) - points[-1]).max()
    assert err_end < 1e-3
    sim.advance(300)
    assert np.abs(arm_q(sim) - points[-1]).max() < 1e-3
    # the same path again: already at the target
    b = run(sim, ARM, [points[-1]])
    assert b.stop_reason == "path finished (already at target)"


def test_path_starts_at_start_sim_time(make_sim):
    sim = make_sim("task1_v1")
    begin = sim.time + 0.2
    a = sim.start_path(["lwr_joint_1"], [cfg([0.3])], begin, [], None)
    sim.advance(199)
    assert sim.telemetry()["commanded_position"][robot.JOINT_INDEX["lwr_joint_1"]] == 0.0
    while not a.done.is_set():
        sim.advance(1)
    assert a.stop_reason == "path finished"
    assert sim.time == pytest.approx(begin + a.trajectory.duration, abs=2 * DT)


def test_a_path_that_would_start_after_the_time_limit_is_refused_start_sim_time_4294967295(
    make_sim,
):
    """The fuzzer's start_sim_time of 2^32 - 1 s: accepted, the path would have waited
    until the time ran out and held every other motion off."""
    sim = make_sim("task1_v1")
    with pytest.raises(RequestError, match="not before the time limit"):
        sim.start_path(["gripper"], [cfg([0.03])], 4294967295.0, [], None)
    assert sim.path is None and sim.refused[-1]["service"] == "move_along_joint_path"
    a = sim.start_path(["lwr_joint_1"], [cfg([0.3])], sim.time, [], None)
    assert sim.path is a


# --- 3. grasping through physics ----------------------------------------------------------


def test_grip_lift_drop_and_set_down(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    cube = w.objects["red_cube"]
    start = scene("task1_v1").internal["objects"]["red_cube"]["start_pose"]
    np.testing.assert_allclose(w.body_pose(cube.uid)[:3, 3], start[:3], atol=1e-3)
    assert not cube.held

    x, y, z, yaw = grasp(sim, "red_cube", lift=0.0)
    assert cube.held
    assert 0.045 < w.gripper_width() < 0.0505  # the fingers rest on the 5 cm cube
    z_cube0 = w.body_pose(cube.uid)[2, 3]
    z_tcp0 = w.link_pose("tcp")[2, 3]
    move_tcp(sim, down(x, y, z + 0.10, yaw), v_scale=0.2)
    sim.advance(200)
    assert cube.held
    dz_cube = w.body_pose(cube.uid)[2, 3] - z_cube0
    dz_tcp = w.link_pose("tcp")[2, 3] - z_tcp0
    assert dz_tcp == pytest.approx(0.10, abs=2e-3)
    assert dz_cube == pytest.approx(dz_tcp, abs=3e-3)

    # open: it falls about 10 cm, and the drop is recorded once it rests
    set_gripper(sim, robot.GRIPPER_MAX_OPENING)
    sim.advance(1000)
    assert not cube.held
    assert w.body_pose(cube.uid)[2, 3] == pytest.approx(0.025, abs=2e-3)
    assert cube.max_drop > 0.02
    assert cube.max_drop == pytest.approx(0.10, abs=0.02)

    # Picked again and set down slowly: the earlier drop no longer counts.
    move_tcp(sim, down(x, y, z + 0.12, yaw))
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.05)
    assert cube.held
    move_tcp(sim, down(x, y, z + 0.002, yaw), v_scale=0.05)
    set_gripper(sim, robot.GRIPPER_MAX_OPENING)
    sim.advance(500)
    assert not cube.held
    assert cube.max_drop < 0.02
    log = read_log(sim)
    entry = next(o for o in log["objects"] if o["name"] == "red_cube")
    assert entry["max_drop"] < 0.02 and entry["held"] is False


# --- 4. scoring through the simulation ----------------------------------------------------


def test_objects_in_zone_count_in_the_log(make_sim, tmp_path):
    sim = make_sim("task1_v1")
    w = sim.world
    zones = scene("task1_v1").public["target_zones"]
    zone = next(z for z in zones.values() if z["expected_object"] == "red_cube")
    tx, ty, _ = zone["target_position"]
    w.set_body_pose(w.objects["red_cube"].uid, pose_to_matrix([tx + 0.01, ty, 0.025, 0, 0, 0.5]))
    # the cylinder just outside its zone
    zc = next(z for z in zones.values() if z["expected_object"] == "green_cylinder")
    cx, cy, _ = zc["target_position"]
    off = zc["max_distance"] + 0.01
    w.set_body_pose(w.objects["green_cylinder"].uid, pose_to_matrix([cx + off, cy, 0.05, 0, 0, 0]))
    sim.advance(300)
    log = read_log(sim)
    assert log["score"]["objects_in_zone"] == 1
    assert log["score"]["objects_total"] == 3
    by_name = {o["name"]: o for o in log["objects"]}
    assert by_name["red_cube"]["in_zone"] is True
    assert by_name["green_cylinder"]["in_zone"] is False
    assert any("outside zone" in r for r in by_name["green_cylinder"]["reasons"])
    assert by_name["blue_handle"]["in_zone"] is False

    # the file: named after log_filename, inside log_dir
    log_dir = Path(sim.log_dir)
    assert Path(sim.log_path).parent == log_dir
    stem = Path(scene("task1_v1").public["log_filename"]).stem
    assert Path(sim.log_path).name == f"{stem}.json"


@pytest.mark.parametrize("bad", ["../../x", "/tmp/../../x", "..\\..\\x", "sub/x.log", ".hidden"])
def test_a_log_filename_that_is_not_a_plain_file_name_is_refused(tmp_path, bad):
    """The log goes inside the host's log folder under the name the description gives; a
    name with a directory (or hidden) is refused when the scene loads, not rewritten."""
    with pytest.raises(SceneError, match=r"log_filename\]: must be a plain file name"):
        tmp_scene(tmp_path, "evil_log", {"log_filename": bad})


def test_the_log_is_written_inside_log_dir_as_json(make_sim, tmp_path):
    sc = tmp_scene(tmp_path, "named_log", {"log_filename": "run-1.2_a.log"})
    log_dir = tmp_path / "a" / "b" / "logs"
    path = Path(make_sim(sc, log_dir=str(log_dir)).save_log())
    assert path == log_dir / "run-1.2_a.json"
    assert json.loads(path.read_text())["scene"] == "named_log"


# --- 5. request validation ----------------------------------------------------------------


def test_request_validation(make_sim):
    sim = make_sim("task1_v1")
    q7 = [0.1] * 7
    L = limits(sim, ARM)

    def path(names, points, lims=()):
        return lambda: sim.start_path(names, [cfg(p) for p in points], 0.0, list(lims), None)

    too_fast = limits(sim, ARM)
    too_fast[3] = Limits(
        max_velocity=robot.VELOCITY_LIMITS["lwr_joint_4"] * 1.5, max_acceleration=1
    )
    too_hard = limits(sim, ARM)
    too_hard[0] = Limits(max_velocity=1.0, max_acceleration=100.0)
    cases = [
        (path(ARM[:6] + ["lwr_joint_8"], [q7]), "unknown joint 'lwr_joint_8'"),
        (path(ARM[:6] + ["lwr_joint_1"], [q7]), "'lwr_joint_1' is named twice"),
        (path(ARM, [[0.1] * 6]), r"path\[0\] has 6 values for 7 joints"),
        (path(ARM, [q7, [0.1, 0.2, math.nan, 0, 0, 0, 0]]), r"path\[1\]: entry 2 is nan"),
        (path(ARM, [[0, 0, 0, 0, 0, 0, 3.0]]), "lwr_joint_7 = 3 is beyond its limits"),
        (path(ARM, [q7], L[:3]), "joint_limits has 3 entries for 7 joints"),
        (path(ARM, [q7], too_fast), "lwr_joint_4: max_velocity .* exceeds the scene's"),
        (path(ARM, [q7], too_hard), "lwr_joint_1: max_acceleration .* exceeds the scene's"),
        (path(ARM, [q7], [Limits(max_velocity=-1.0, max_acceleration=1.0)] * 7), "max_velocity"),
        (path(ARM, []), "path is empty"),
        (path([], [[]]), "joint_names is empty"),
        (path(["axis_x"], [[0.1]]), "axis_x = 0.1 is beyond its limits"),
        (
            lambda: sim.timing(["gripper"], cfg([0.09]), [cfg([0.0])], [], None),
            r"start_pose: gripper = 0.09 is beyond",
        ),
        (
            lambda: sim.set_servo_target(ARM, cfg(q7)),
            "servo mode is not active",
        ),
        (lambda: sim.set_object_load(-1.0, [0, 0, 0]), "mass must be within"),
        (lambda: sim.set_object_load(1.0, [0, 0, math.nan]), "center_of_gravity"),
        (lambda: sim.set_object_load(1.0, [0, 0, 0.8]), "center_of_gravity is 0.8 m"),
        (lambda: sim.request_next_object(), "no conveyor belt"),
    ]
    for k, (call, pattern) in enumerate(cases):
        n = len(sim.refused)
        with pytest.raises(RequestError, match=pattern):
            call()
        assert len(sim.refused) == n + 1, f"case {k} was not recorded"
        assert sim.is_idle(), f"case {k} left something running"

    # Listing the locked axes is fine (they do not move), with their scene limits or 0.
    a = run(sim, ["axis_x", "axis_y", *ARM], [[0.0, 0.0, *q7]])
    assert a.stop_reason == "path finished"
    zero = [Limits(max_velocity=0.0, max_acceleration=0.0)] * 2
    a = run(sim, ["axis_x", "axis_y", *ARM], [[0.0, 0.0, *[0.2] * 7]], zero + limits(sim, ARM))
    assert a.stop_reason == "path finished"

    # a second path while one runs
    first = sim.start_path(ARM, [cfg([0.3] * 7)], 0.0, [], None)
    sim.advance(50)
    n = len(sim.refused)
    with pytest.raises(RequestError, match="already running"):
        sim.start_path(["lwr_joint_1"], [cfg([0.0])], 0.0, [], None)
    assert len(sim.refused) == n + 1
    assert not first.done.is_set()
    while not first.done.is_set():
        sim.advance(1)
    assert first.stop_reason == "path finished"

    refused = list(sim.refused)
    log = read_log(sim)
    assert log["refused_requests"] == refused
    assert log["refused_request_count"] == len(refused) == len(cases) + 1
    services = {r["service"] for r in refused}
    assert {"move_along_joint_path", "get_timing_along_joint_path", "set_object_load"} <= services

    # after save_log
    for call, pattern in [
        (path(ARM, [q7]), "log was saved"),
        (lambda: sim.set_stop_conditions([]), "log was saved"),
        (lambda: sim.estimated_external_force(), "log was saved"),
        (lambda: sim.save_log(), "already saved"),
    ]:
        with pytest.raises(RequestError, match=pattern):
            call()
    assert sim.refused[-1]["service"] == "save_log"
    # the physics still runs
    sim.advance(10)


def test_time_limit(make_sim, tmp_path):
    sc = tmp_scene(tmp_path, "short_run", {"time_limit": 0.5})
    sim = make_sim(sc)
    assert sim.time_limit == 0.5
    a = sim.start_path(ARM, [cfg([1.0] * 7)], 0.0, limits(sim, ARM, 0.2), None)
    while not a.done.is_set():
        sim.advance(1)
    assert a.stop_reason == "time limit reached"
    assert sim.time == pytest.approx(0.5, abs=2 * DT)
    sim.advance(100)
    assert np.all(np.abs(sim.telemetry()["commanded_velocity"]) == 0)
    with pytest.raises(RequestError, match="time limit of 0.5 s has run out"):
        sim.start_path(ARM, [cfg([0.0] * 7)], 0.0, [], None)
    # queries still work; the log says timed out and holds the refusal
    assert sim.forward_kinematics(np.zeros(7)).shape == (4, 4)
    log = read_log(sim)
    assert log["timed_out"] is True
    assert log["refused_requests"][-1]["service"] == "move_along_joint_path"
    assert "time limit" in log["refused_requests"][-1]["reason"]


# --- 6. determinism -----------------------------------------------------------------------


def _scripted_run(sim):
    grasp(sim, "red_cube", lift=0.05)
    run(sim, ARM, [arm_q(sim) + 0.2], limits(sim, ARM, 0.3))
    sim.advance(100)
    w = sim.world
    poses = {n: w.body_pose(o.uid) for n, o in w.objects.items()}
    return poses, sim.telemetry()


def test_determinism(make_sim):
    a = make_sim("task1_v1", seed=5)
    b = make_sim("task1_v1", seed=5)
    c = make_sim("task1_v1", seed=6)
    for o in c.world.objects.values():  # another seed: the same scene
        np.testing.assert_array_equal(c.world.body_pose(o.uid), a.world.body_pose(o.uid))
    pa, ta = _scripted_run(a)
    pb_, tb = _scripted_run(b)
    for name in pa:
        np.testing.assert_array_equal(pa[name], pb_[name])
    for key in ta:
        np.testing.assert_array_equal(ta[key], tb[key], err_msg=key)
    assert a.world.objects["red_cube"].held  # the run did something

    # another seed: other torque noise
    c.advance(10)
    a2 = make_sim("task1_v1", seed=5)
    a2.advance(10)
    ea, ec = a2.telemetry()["torque"][ARM_IDX], c.telemetry()["torque"][ARM_IDX]
    assert not np.array_equal(ea, ec)
    assert np.abs(ea - ec).max() < 0.2  # noise, not another robot


# --- 7. torques and forces ----------------------------------------------------------------


def test_free_arm_reads_no_external_torque(make_sim):
    sim = make_sim("task1_v1")
    move_tcp(sim, down(0.45, 0.1, 0.15))
    sim.advance(300)
    ext, tau = [], []
    for _ in range(100):
        sim.advance(1)
        tel = sim.telemetry()
        ext.append(tel["external_torque"][ARM_IDX])
        tau.append(tel["torque"][ARM_IDX])
    ext, tau = np.array(ext), np.array(tau)
    assert np.abs(tau.mean(axis=0)).max() > 5.0  # gravity loads the arm
    assert np.abs(ext.mean(axis=0)).max() < 0.1
    assert np.abs(ext).max() < 0.15  # single readings: the 0.02 Nm noise only
    assert 0.005 < ext.std(axis=0).mean() < 0.05
    assert np.linalg.norm(world_force(sim)) < 1.0


def test_arm_at_its_joint_limits_reads_no_external_torque(make_sim):
    """A configuration at the interface's limits does not rest on the mechanical stops."""
    sim = make_sim("task1_v1", calibration_errors=False)
    # an IK solution that the host's search_ik_solution returned (lwr_joint_3 at its limit;
    # gravity presses it on)
    q = np.array([0.7133, 0.7788, 0.0, 1.6337, 0.181, -0.745, -1.4161])
    q[2] = sim.limits["lwr_joint_3"].upper
    a = run(sim, ARM, [q], limits(sim, ARM, 1.0))
    assert a.stop_reason == "path finished"
    peak = 0.0
    for _ in range(300):
        sim.advance(1)
        peak = max(peak, float(np.abs(sim.external()[0]).max()))
    assert abs(arm_q(sim)[2] - q[2]) < 1e-3
    assert peak < 0.5


def test_a_held_object_stays_centred_between_the_fingers_when_carried_sideways(make_sim):
    """The PG70's jaws move in step: carried to and fro along the closing line, a gripped
    cube keeps its place between the fingers (two fingers pressing each on its own let it
    slide to one of them by half the squeeze: 25 mm for this cube)."""
    sim = make_sim("task1_v1")
    w = sim.world
    cube = w.objects["red_cube"]
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.10)
    assert cube.held

    def offset():
        T = invert_transform(w.model.forward(w.measured()[0])["tcp"]) @ w.body_pose(cube.uid)
        return T[:3, 3]

    assert abs(offset()[1]) < 0.002
    worst = [0.0]
    closing = np.array([-math.sin(yaw), math.cos(yaw)])  # the TCP's y (closing) line
    for d in (0.12, -0.12, 0.12, 0.0):
        px, py = np.array([x, y]) + d * closing
        T = down(px, py, z + 0.10, yaw)
        q = sim.search_ik(arm_q(sim), T)
        run(sim, ARM, [q], limits(sim, ARM), record=lambda s: worst.append(abs(offset()[1])))
    assert cube.held
    assert max(worst) < 0.002


def test_held_cube_weight_and_object_load(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    cube = w.objects["red_cube"]
    grasp(sim, "red_cube", lift=0.10)
    assert cube.held
    mg = cube.mass * w.gravity
    assert mg == pytest.approx(0.05**3 * 2000 * 9.8)
    f = world_force(sim)
    assert f[2] == pytest.approx(-mg, rel=0.10)
    assert np.linalg.norm(f[:2]) < 0.1 * mg

    T_tcp = w.model.forward(w.measured()[0])["tcp"]
    com = w.body_pose(cube.uid)[:3, 3]  # a uniform cube: origin = centre of mass
    cog = (invert_transform(T_tcp) @ np.array([*com, 1.0]))[:3]
    sim.set_object_load(cube.mass, cog)
    f = world_force(sim)
    assert np.linalg.norm(f) < 0.1 * mg
    tel = sim.telemetry()
    assert np.abs(tel["external_torque"][ARM_IDX]).max() < 0.15
    sim.set_object_load(0.0, [0, 0, 0])
    assert world_force(sim)[2] == pytest.approx(-mg, rel=0.10)
    # without the wrench (no tool-force condition armed) the torques are the same, with
    # the load taken out or not
    for mass in (0.0, cube.mass):
        sim.set_object_load(mass, cog)
        tau_ext, wrench = sim.external(wrench=False)
        assert np.allclose(tau_ext, sim.external()[0])
        assert not wrench.any()


# --- 8. stop conditions -------------------------------------------------------------------


NEVER = ("joint_ext_torque_threshold", ">", 1000.0, "lwr_joint_7")


@pytest.mark.parametrize(
    "firing",
    [
        ("tool_force_threshold", "|>", 15.0, ""),
        ("tool_force_threshold", "<", -10.0, "", (0.0, 0.0, 1.0)),  # pushing along -z_tcp
        ("joint_ext_torque_threshold", "|>", 4.0, "lwr_joint_2"),
    ],
)
def test_stop_condition_on_contact_with_the_table(make_sim, firing):
    sim = make_sim("task1_v1")
    w = sim.world
    q_above = move_tcp(sim, down(0.45, 0.0, 0.06))
    q_below = sim.search_ik(q_above, down(0.45, 0.0, -0.10))
    sim.advance(200)
    sim.set_stop_conditions([condition(*NEVER), condition(*firing)])
    a = sim.start_path(ARM, [cfg(q_below)], 0.0, limits(sim, ARM, 0.1, acc=2.0), None)
    t0 = sim.time
    while not a.done.is_set():
        sim.advance(1)
        assert sim.time - t0 < 10
    assert a.stop_reason == "stop_condition 1"
    elapsed = sim.time - t0
    assert elapsed < 0.8 * a.trajectory.duration  # well before the commanded end
    # the fingertips (2 cm below the TCP) met the table top (z = 0)
    tip = w.link_pose("tcp")[2, 3] - robot.FINGER_TIP_BEYOND_TCP
    assert -0.005 < tip < 0.005
    sim.advance(100)
    assert np.abs(w.measured()[1][ARM_IDX]).max() < 0.01
    assert np.all(sim.telemetry()["commanded_velocity"] == 0)
    # it stays there
    z = w.link_pose("tcp")[2, 3]
    sim.advance(300)
    assert w.link_pose("tcp")[2, 3] == pytest.approx(z, abs=1e-3)
    # and moves away again (the conditions are cleared first)
    sim.set_stop_conditions([])
    a = run(sim, ARM, [q_above])
    assert a.stop_reason == "path finished"


def test_stop_condition_against_a_hidden_obstacle(make_sim):
    sc = scene("task4_v1_1")
    wall = sc.internal["obstacles"]["wall"]
    x, y, z = wall["start_pose"][:3]
    top = z + wall["shape"][0]["size"][2] / 2
    sim = make_sim(sc, calibration_errors=False)
    base = sim.world.link_pose("lwr_base")
    # above the wall, at x = 0.3 (relative to the arm base)
    p = invert_transform(base) @ np.array([0.3, y, top + 0.08, 1.0])
    q_above = move_tcp(sim, down(*p[:3]))
    q_below = sim.search_ik(q_above, down(p[0], p[1], p[2] - 0.15))
    sim.set_stop_conditions([condition("tool_force_threshold", "|>", 20.0)])
    a = run(sim, ARM, [q_below], limits(sim, ARM, 0.1, acc=2.0))
    assert a.stop_reason == "stop_condition 0"
    tip = sim.world.link_pose("tcp")[2, 3] - robot.FINGER_TIP_BEYOND_TCP
    assert tip == pytest.approx(top, abs=0.005)


def test_a_stop_leaves_a_squeezing_gripper_squeezing(make_sim):
    sim = make_sim("task1_v1")
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.05)
    q = sim.search_ik(arm_q(sim), down(x, y, z - 0.05, yaw))  # into the table
    sim.set_stop_conditions([condition("tool_force_threshold", "|>", 15.0)])
    a = run(sim, ARM, [q], limits(sim, ARM, 0.1, acc=2.0))
    assert a.stop_reason == "stop_condition 0"
    assert sim.world.target_position[robot.JOINT_INDEX[robot.GRIPPER_JOINT]] == 0.0  # closing
    sim.set_stop_conditions([])
    sim.advance(500)
    assert sim.world.objects["red_cube"].held
    assert sim.world.referee.collisions == []


def test_condition_that_holds_stops_at_once_and_invalid_conditions(make_sim):
    sim = make_sim("task1_v1")
    a = sim.start_path(ARM, [cfg([0.5] * 7)], 0.0, limits(sim, ARM, 0.3), None)
    sim.advance(300)
    assert not a.done.is_set()
    sim.set_stop_conditions([condition("tool_force_threshold", "|>", 0.0)])
    assert a.done.is_set() and a.stop_reason == "stop_condition 0"
    assert sim.is_idle()
    sim.advance(300)
    assert np.abs(sim.world.measured()[1][ARM_IDX]).max() < 0.01
    # held before the path starts: it stops on its first step
    b = sim.start_path(ARM, [cfg([0.0] * 7)], 0.0, [], None)
    sim.advance(1)
    assert b.done.is_set() and b.stop_reason == "stop_condition 0"
    sim.set_stop_conditions([])
    assert run(sim, ARM, [[0.0] * 7]).stop_reason == "path finished"

    bad = [
        (condition("joint_torque", "|>", 1.0, "lwr_joint_1"), "condition_type 'joint_torque'"),
        (condition("tool_force_threshold", ">=", 1.0), "condition_operator '>='"),
        (condition("tool_force_threshold", ">", math.nan), "threshold must be finite"),
        (condition("joint_ext_torque_threshold", ">", 1.0, "gripper"), "'gripper' is not an arm"),
        (condition("joint_ext_torque_threshold", ">", 1.0, "axis_x"), "'axis_x' is not an arm"),
        (condition("tool_force_threshold", ">", 1.0, "", (math.inf, 0, 0)), "force_direction"),
    ]
    for c, pattern in bad:
        n = len(sim.refused)
        with pytest.raises(RequestError, match=pattern):
            sim.set_stop_conditions([condition(*NEVER), c])
        assert "conditions[1]" in sim.refused[n]["reason"] or "force_direction" in pattern
        assert sim.refused[n]["service"] == "set_stop_conditions"
    assert run(sim, ARM, [[0.1] * 7]).stop_reason == "path finished"


# --- 9. servo mode ------------------------------------------------------------------------


def test_servo_mode(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    sim.enable_servo_mode(True)
    with pytest.raises(RequestError, match="servo mode is active"):
        sim.start_path(ARM, [cfg([0.1] * 7)], 0.0, [], None)
    with pytest.raises(RequestError, match="unknown joint"):
        sim.set_servo_target(["lwr_joint_9"], cfg([0.1]))
    with pytest.raises(RequestError, match="beyond its limits"):
        sim.set_servo_target(["lwr_joint_2"], cfg([2.5]))
    target = {"lwr_joint_2": 0.5, "lwr_joint_4": -0.8, "gripper": 0.03}
    sim.set_servo_target(list(target), cfg(list(target.values())))
    idx = [robot.JOINT_INDEX[j] for j in target]
    vmax = np.array([sim.limits[j].velocity for j in target])
    prev = w.target_position[idx].copy()
    peak = np.zeros(3)
    for _ in range(2500):
        sim.advance(1)
        tel = sim.telemetry()
        q = tel["commanded_position"][idx]
        v = np.abs(tel["commanded_velocity"][idx])
        assert np.all(v <= vmax * (1 + 1e-9))
        assert np.all(np.abs(q - prev) <= vmax * DT * (1 + 1e-9))
        peak = np.maximum(peak, v)
        prev = q
    np.testing.assert_array_equal(tel["commanded_position"][idx], list(target.values()))
    np.testing.assert_allclose(tel["position"][idx], list(target.values()), atol=1e-3)
    assert peak[0] > 0.9 * vmax[0]  # it moved at (about) full speed
    others = [i for i in ARM_IDX if i not in idx]
    assert np.all(tel["commanded_position"][others] == 0)
    # a new target for one joint keeps the others
    sim.set_servo_target(["lwr_joint_1"], cfg([-0.2]))
    sim.advance(1000)
    assert sim.telemetry()["commanded_position"][robot.JOINT_INDEX["lwr_joint_1"]] == -0.2
    assert sim.telemetry()["commanded_position"][idx[0]] == 0.5

    sim.enable_servo_mode(False)
    a = run(sim, ARM, [[0.1] * 7])
    assert a.stop_reason == "path finished"
    with pytest.raises(RequestError, match="servo mode is not active"):
        sim.set_servo_target(["lwr_joint_1"], cfg([0.0]))
    # servo mode cannot start while a path runs
    p = sim.start_path(ARM, [cfg([0.0] * 7)], 0.0, [], None)
    with pytest.raises(RequestError, match="a path is running"):
        sim.enable_servo_mode(True)
    while not p.done.is_set():
        sim.advance(1)


# --- 10. conveyor -------------------------------------------------------------------------


def _belt_speed(sim, name, settle=0.5, span=1.0) -> tuple[float, np.ndarray]:
    w = sim.world
    uid = w.objects[name].uid
    sim.advance(int(settle / DT))
    p0 = w.body_pose(uid)[:3, 3].copy()
    sim.advance(int(span / DT))
    d = (w.body_pose(uid)[:3, 3] - p0) / span
    return float(np.linalg.norm(d)), d


def test_conveyor(make_sim):
    sim = make_sim("task6_v1")
    w = sim.world
    belt = scene("task6_v1").description.conveyor_belt
    direction = np.asarray(belt.direction)
    names = [n for n in w.objects]
    assert len(names) == 1  # the first dropped by itself
    first = names[0]
    speed, d = _belt_speed(sim, first)
    assert speed == pytest.approx(belt.start_speed, rel=0.10)
    assert np.dot(d / np.linalg.norm(d), direction) > 0.99
    z = w.body_pose(w.objects[first].uid)[2, 3]
    assert z == pytest.approx(belt.drop_center_point[2] + 0.025, abs=2e-3)  # on the belt

    dropped = [first]
    for i in range(1, belt.n_objects):
        # clear the belt (onto the floor, spread out) before the next drop
        prev = w.objects[dropped[-1]].uid
        w.set_body_pose(prev, pose_to_matrix([-1.5, -1.0 + 0.2 * i, -0.72, 0, 0, 0]))
        name = sim.request_next_object()
        assert name not in dropped and name in w.objects
        dropped.append(name)
        if i == 1:
            expected = belt.start_speed + (belt.end_speed - belt.start_speed) / (belt.n_objects - 1)
            speed, d = _belt_speed(sim, name)
            assert speed == pytest.approx(expected, rel=0.10)
            assert np.dot(d / np.linalg.norm(d), direction) > 0.99
        else:
            sim.advance(300)
    assert len(dropped) == belt.n_objects
    # the last one at the end speed
    speed, _ = _belt_speed(sim, dropped[-1], settle=0.2, span=0.5)
    assert speed == pytest.approx(belt.end_speed, rel=0.10)
    with pytest.raises(RequestError, match=f"all {belt.n_objects} objects"):
        sim.request_next_object()
    assert sim.refused[-1]["service"] == "request_next_object"
    log = read_log(sim)
    assert log["score"]["objects_total"] == belt.n_objects


def test_no_conveyor_in_other_scenes(make_sim):
    sim = make_sim("task3_v1")
    with pytest.raises(RequestError, match="no conveyor"):
        sim.request_next_object()


# --- 11. calibration errors ---------------------------------------------------------------


def _look_at_table(sim):
    q = sim.world.target_position.copy()
    q[robot.JOINT_INDEX["cam_tilt"]] = 0.85
    sim.world.set_configuration(q)


def test_calibration_errors_move_the_true_frames_only(make_sim):
    sc = scene("task2_v1_1")
    errors = sc.internal["calibration_errors"]
    on = make_sim(sc, seed=3, calibration_errors=True)
    off = make_sim(sc, seed=3, calibration_errors=False)
    for sim in (on, off):
        _look_at_table(sim)
    q = on.world.target_position
    F = build_model(sc.description).forward(q)  # the described (nominal) model
    T_off = off.world.link_pose("scene_rgb_cam")
    T_on = on.world.link_pose("scene_rgb_cam")
    np.testing.assert_allclose(T_off, F["scene_rgb_cam"], atol=1e-6)
    # true = mast (with its error) -> described chain to the camera -> the camera's error
    rel = invert_transform(F["mast_base"]) @ F["scene_rgb_cam"]
    expected = (
        F["mast_base"]
        @ pose_to_matrix(errors["mast_base"])
        @ rel
        @ pose_to_matrix(errors["scene_rgb_cam"])
    )
    np.testing.assert_allclose(T_on, expected, atol=1e-6)
    assert np.linalg.norm(T_on[:3, 3] - T_off[:3, 3]) > 0.005
    # the robot base too
    np.testing.assert_allclose(
        on.world.link_pose("axes_base"),
        F["axes_base"] @ pose_to_matrix(errors["robot_base"]),
        atol=1e-6,
    )
    # what the contestant sees is the same
    assert on.description.to_dict() == off.description.to_dict()
    assert "calibration_errors" not in sc.public_yaml
    # the images differ (the same seed: the same noise)
    img_on, _ = on.render_stream("scene_rgb_cam")
    img_off, _ = off.render_stream("scene_rgb_cam")
    assert img_on.shape == img_off.shape
    assert np.mean(np.any(img_on != img_off, axis=2)) > 0.01


def test_task1_has_no_calibration_errors(make_sim):
    on = make_sim("task1_v1", seed=3, calibration_errors=True)
    off = make_sim("task1_v1", seed=3, calibration_errors=False)
    assert on.world.offsets == {}
    for sim in (on, off):
        _look_at_table(sim)
    for frame in ("scene_rgb_cam", "tcp_depth_cam", "axes_base"):
        np.testing.assert_array_equal(on.world.link_pose(frame), off.world.link_pose(frame))
    img_on, _ = on.render_stream("scene_rgb_cam")
    img_off, _ = off.render_stream("scene_rgb_cam")
    np.testing.assert_array_equal(img_on, img_off)


# --- 12. cameras --------------------------------------------------------------------------


def test_sensor_update_divisor(make_sim):
    sim = make_sim("task1_v1")
    for name in robot.CAMERA_NAMES:
        assert sim.stream_rate(name) == pytest.approx(30.0 / robot.CAMERA_UPDATE_DIVISOR)
    sim.set_sensor_update_divisor("tcp_depth_cam", 3)
    assert sim.stream_rate("tcp_depth_cam") == pytest.approx(10.0)
    assert sim.stream_rate("tcp_rgb_cam") == pytest.approx(5.0)
    with pytest.raises(RequestError, match="unknown sensor 'tcp_cam'"):
        sim.set_sensor_update_divisor("tcp_cam", 2)
    with pytest.raises(RequestError, match="at least 1"):
        sim.set_sensor_update_divisor("tcp_rgb_cam", 0)
    assert sim.stream_rate("tcp_rgb_cam") == pytest.approx(5.0)
    assert [r["service"] for r in sim.refused] == ["set_sensor_update_divisor"] * 2


def test_tcp_cameras_see_the_table_and_a_cube(make_sim):
    sim = make_sim("task1_v1")
    w = sim.world
    q = sim.search_ik(np.zeros(7), down(0.45, 0.0, 0.337))
    q12 = w.target_position.copy()
    q12[ARM_IDX] = q
    w.set_configuration(q12)
    T_cam = w.link_pose("tcp_depth_cam")
    assert T_cam[2, 0] == pytest.approx(-1.0, abs=1e-6)  # looks straight down
    h = T_cam[2, 3]
    assert h == pytest.approx(0.40, abs=0.001)

    rgb, t = sim.render_stream("tcp_rgb_cam")
    assert rgb.dtype == np.uint8 and rgb.shape == (480, 640, 3) and t == sim.time
    depth, _ = sim.render_stream("tcp_depth_cam")
    assert depth.dtype == np.float32 and depth.shape == (480, 640)
    centre = depth[200:280, 280:360]
    assert np.nanmedian(centre) == pytest.approx(h, abs=0.002)
    sigma = scene("task1_v1").internal["sensors"]["tcp_depth_cam"]["noise"]["depth"]
    assert np.nanstd(centre) == pytest.approx(sigma, rel=0.2)

    # Deprojected through CameraInfo and the camera's pose: the table top is z = 0.
    model = cameras.CameraModel(640, 480, 1.047)
    np.testing.assert_allclose(model.K, sim.camera_models["tcp_depth_cam"].K)
    T_opt = cameras.optical_pose(T_cam)
    pts = model.deproject_image(depth).reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(axis=1)]
    world_z = pts @ T_opt[2, :3] + T_opt[2, 3]
    assert abs(np.median(world_z)) < 0.001

    # a cube teleported under the optical axis: its top 5 cm nearer
    axis_pt = T_opt @ np.array([0.0, 0.0, h, 1.0])
    cube = w.objects["red_cube"]
    w.set_body_pose(cube.uid, pose_to_matrix([axis_pt[0], axis_pt[1], 0.025, 0, 0, 0]))
    depth, _ = sim.render_stream("tcp_depth_cam")
    u, v = model.project(np.array([[0.0, 0.0, h - 0.05]]))
    u, v = int(round(u[0])), int(round(v[0]))
    patch = depth[v - 10 : v + 10, u - 10 : u + 10]
    assert np.nanmedian(patch) == pytest.approx(h - 0.05, abs=0.002)
    # and red in the RGB image near the centre (the RGB camera is 4 cm beside it)
    rgb, _ = sim.render_stream("tcp_rgb_cam")
    T_rgb = cameras.optical_pose(w.link_pose("tcp_rgb_cam"))
    p = invert_transform(T_rgb) @ np.array([axis_pt[0], axis_pt[1], 0.05, 1.0])
    u, v = model.project(p[None, :3])
    r, g, b = rgb[int(round(v[0])), int(round(u[0]))].astype(int)
    assert r > 150 and g < 100 and b < 100
