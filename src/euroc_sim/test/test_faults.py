"""The fault schedule: parsing and validation, and each fault's effect in a headless
Simulation of a real scene (euroc_sim.faults)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from sim_helpers import ARM_IDX, down, grasp, move_tcp, read_log, scene

from euroc_description import colors, robot
from euroc_description.poses import invert_transform
from euroc_sim import cameras, faults
from euroc_sim.errors import RequestError

EXAMPLE = Path(__file__).resolve().parent.parent / "faults" / "every_kind.yml"


def schedule(entries, name="task1_v1", seed=None):
    data = {"faults": entries} if seed is None else {"seed": seed, "faults": entries}
    return faults.parse_schedule(data, "test.yml", scene(name))


def write(tmp_path, text: str) -> Path:
    path = tmp_path / "schedule.yml"
    path.write_text(text, encoding="utf-8")
    return path


# --- parsing ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["task2_v1_1", "task1_v1"])
def test_the_example_has_every_kind_and_loads(name):
    s = faults.load_schedule(EXAMPLE, scene(name))
    assert {f.kind for f in s.faults} == set(faults.KINDS)
    assert s.seed == 3 and s.file == str(EXAMPLE)
    dropout = next(f for f in s.faults if f.kind == "camera_dropout")
    assert dropout.streams == ("scene_rgb_cam", "scene_depth_cam")
    late = next(f for f in s.faults if f.kind == "service_late")
    assert late.duration == math.inf and late.delay == 1.5
    # what the task selector hands the interface node through its pipe (JSON) reads the same
    again = faults.parse_schedule(json.loads(json.dumps(s.data)), s.file, scene(name))
    assert again == s


BAD = [
    ("faults: [{kind: slip, duration: 1}\n", "", "malformed YAML at line"),
    ("- {kind: slip}\n", "", "top level must be a mapping"),
    ("", "", "an empty file"),
    ("seeds: 1\nfaults: []\n", "seeds", "unknown key"),
    ("seed: -1\nfaults: []\n", "seed", "non-negative integer"),
    ("faults: {kind: slip}\n", "faults", "must be a list"),
    ("faults: [slip]\n", "faults[0]", "must be a mapping"),
    ("faults: [{kind: wobble}]\n", "faults[0].kind", "unknown kind 'wobble'"),
    ("faults: [{kind: slip, duration: 1, force: 0}]\n", "faults[0].force", "unknown key"),
    ("faults: [{kind: slip}]\n", "faults[0].duration", "missing"),
    ("faults: [{kind: slip, duration: soon}]\n", "faults[0].duration", "must be a number"),
    ("faults: [{kind: slip, duration: true}]\n", "faults[0].duration", "must be a number"),
    ("faults: [{kind: slip, duration: 1e9}]\n", "faults[0].duration", "YAML reads this as text"),
    ("faults: [{kind: slip, duration: .nan}]\n", "faults[0].duration", "got nan"),
    ("faults: [{kind: slip, duration: -0.5}]\n", "faults[0].duration", r"within \[0, inf\]"),
    ("faults: [{kind: slip, after: -1, duration: 1}]\n", "faults[0].after", "within"),
    ("faults: [{kind: slip, after: .inf, duration: 1}]\n", "faults[0].after", "finite"),
    (
        "faults: [{kind: camera_dropout, sensor: kinect, duration: 1}]\n",
        "faults[0].sensor",
        "unknown sensor 'kinect'",
    ),
    (
        "faults: [{kind: push_object, object: pink_cube, distance: 0.04}]\n",
        "faults[0].object",
        "unknown object 'pink_cube'",
    ),
    (
        "faults: [{kind: push_object, object: any, distance: 0}]\n",
        "faults[0].distance",
        "must be > 0",
    ),
    (
        "faults: [{kind: service_error, duration: 1, probability: 0.1, services: [search_ik]}]\n",
        "faults[0].services[0]",
        "unknown service 'search_ik'",
    ),
    (
        "faults: [{kind: service_error, duration: 1, probability: 0.1, services: [save_log]}]\n",
        "faults[0].services[0]",
        "unknown service 'save_log'",
    ),
    (
        "faults: [{kind: service_late, duration: 1, probability: 1.5, delay: 1,"
        " services: [get_forward_kinematics]}]\n",
        "faults[0].probability",
        r"within \[0, 1\]",
    ),
    ("faults: [{kind: new_obstacle, size: [0.1, 0.1]}]\n", "faults[0].size", "3 numbers"),
    (
        "faults: [{kind: new_obstacle, size: [0.1, 0.1, 0.1], on: first_grip, after: 3}]\n",
        "faults[0]",
        "exactly one",
    ),
    (
        "faults: [{kind: new_obstacle, size: [0.1, 0.1, 0.1], on: lunch}]\n",
        "faults[0].on",
        "must be 'first_grip'",
    ),
    ("faults: [{kind: calibration_scale, factor: .inf}]\n", "faults[0].factor", "finite"),
]


@pytest.mark.parametrize(("text", "key", "message"), BAD)
def test_a_bad_schedule_names_its_file_and_key(tmp_path, text, key, message):
    path = write(tmp_path, text)
    with pytest.raises(faults.FaultError, match=message) as err:
        faults.load_schedule(path, scene("task1_v1"))
    assert err.value.file == str(path) and err.value.key == key
    assert str(err.value).startswith(f"{path}{f' [{key}]' if key else ''}: ")


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(faults.FaultError, match="cannot read the file"):
        faults.load_schedule(tmp_path / "none.yml", scene("task1_v1"))


def test_yaml_tags_are_never_executed(tmp_path):
    marker = tmp_path / "executed"
    text = f"faults: !!python/object/apply:os.system ['touch {marker}']\n"
    with pytest.raises(faults.FaultError, match="malformed YAML"):
        faults.load_schedule(write(tmp_path, text), scene("task1_v1"))
    assert not marker.exists()


def test_the_listed_services_are_the_interface_nodes():
    ros_interface = pytest.importorskip("euroc_sim.ros_interface", reason="rospy (source env.sh)")
    from unittest import mock

    table = ros_interface.InterfaceNode._service_table(mock.MagicMock())
    names = {name.lstrip("~") for name, *_ in table}
    assert set(faults.SERVICES) == names - {"save_log"}


# --- each fault in a simulation --------------------------------------------------------------


def test_slip_drops_the_held_object_and_an_obstacle_appears_at_the_first_grip(make_sim):
    sim = make_sim(
        "task1_v1",
        faults=schedule(
            [
                {"kind": "slip", "after": 0.0, "duration": 0.25},
                {"kind": "new_obstacle", "on": "first_grip", "size": [0.06, 0.06, 0.35]},
            ]
        ),
    )
    w = sim.world
    cube = w.objects["red_cube"]
    x, y, z, yaw = grasp(sim, "red_cube", lift=0.0)
    assert cube.held and w.grip_force_scale == 1.0
    (obstacle,) = [o for o in w.obstacles.values() if o.name.startswith("fault_obstacle")]
    move_tcp(sim, down(x, y, z + 0.15, yaw), v_scale=0.2)
    sim.advance(1000)
    # the grip let go while the arm rose; physics dropped the cube onto the table
    assert not cube.held
    assert w.body_pose(cube.uid)[2, 3] == pytest.approx(0.025, abs=2e-3)
    assert w.grip_force_scale == 1.0  # and the grip is back after its 0.25 s
    entries = read_log(sim)["faults"]["entries"]
    slip, obst = entries
    assert slip["fired"] and slip["effect"]["object"] == "red_cube"
    assert slip["effect"]["height"] >= faults.SLIP_MIN_HEIGHT and slip["effect"]["released"]
    assert obst["fired"] and obst["effect"]["object"] == "red_cube"
    assert obst["time"] < slip["time"]
    assert obst["effect"]["name"] == obstacle.name


def _on_segment(point, a, b) -> float:
    a, b, p = np.asarray(a), np.asarray(b), np.asarray(point)
    d = b - a
    return float(abs(d[0] * (p - a)[1] - d[1] * (p - a)[0]) / np.linalg.norm(d))


def test_a_new_obstacle_stands_on_the_way_clear_of_everything_and_is_seen(make_sim):
    sim = make_sim(
        "task1_v1",
        faults=schedule([{"kind": "new_obstacle", "after": 0.1, "size": [0.06, 0.1, 0.3]}]),
    )
    w = sim.world
    sim.advance(50)
    assert not w.obstacles
    sim.advance(60)
    (info,) = w.obstacles.values()
    effect = read_log(sim)["faults"]["entries"][0]["effect"]
    assert w.bodies[info.uid].kind == "obstacle"  # the referee's kind: its contacts count
    start, goal = effect["segment"]
    assert effect["object"] in w.objects
    T = w.body_pose(info.uid)
    assert _on_segment(T[:2, 3], start, goal) < 1e-6
    assert 0.0 <= effect["fraction"] <= 1.0
    assert T[2, 3] == pytest.approx(0.15, abs=1e-6)  # standing on the table
    # clear of every other body and every zone, and of a colour no object has
    for uid, other in w.bodies.items():
        if uid != info.uid and other.kind not in ("table", "floor"):
            assert not w.pb.getClosestPoints(info.uid, uid, faults.OBSTACLE_CLEARANCE / 2)
    assert not w.pb.getClosestPoints(info.uid, w.robot, faults.OBSTACLE_CLEARANCE / 2)
    for z in sim.scene.public["target_zones"].values():
        d = np.linalg.norm(T[:2, 3] - np.asarray(z["target_position"][:2]))
        assert d > z["max_distance"]
    used = {colors.normalize_hex(o.color) for o in sim.description.objects.values()}
    assert effect["color"] not in used
    # the TCP depth camera above it sees its top
    top = np.array([*T[:2, 3], 0.3])
    q = sim.search_ik(np.zeros(7), down(top[0] + 0.05, top[1], 0.7))
    q12 = w.target_position.copy()
    q12[ARM_IDX] = q
    w.set_configuration(q12)
    T_opt = cameras.optical_pose(w.link_pose("tcp_depth_cam"))
    p = invert_transform(T_opt) @ np.append(top, 1.0)
    u, v = sim.camera_models["tcp_depth_cam"].project(p[None, :3])
    depth, _ = sim.render_stream("tcp_depth_cam")
    patch = depth[int(v[0]) - 5 : int(v[0]) + 5, int(u[0]) - 5 : int(u[0]) + 5]
    assert np.nanmedian(patch) == pytest.approx(p[2], abs=0.01)


def test_no_place_on_the_way_skips_the_obstacle_and_says_so(make_sim):
    sim = make_sim(
        "task1_v1",
        faults=schedule([{"kind": "new_obstacle", "after": 0.0, "size": [0.9, 0.9, 0.3]}]),
    )
    sim.advance(5)
    assert not sim.world.obstacles
    entry = read_log(sim)["faults"]["entries"][0]
    assert not entry["fired"] and entry["reason"].startswith("skipped at")


def test_camera_dropout_withholds_both_streams_in_its_window(make_sim):
    sim = make_sim(
        "task1_v1",
        faults=schedule(
            [{"kind": "camera_dropout", "sensor": "scene_cam", "after": 0.105, "duration": 0.2}]
        ),
    )
    seen = {"before": set(), "within": set(), "after": set()}
    for _ in range(40):
        sim.advance(10)
        phase = "before" if sim.time < 0.105 else "within" if sim.time < 0.305 else "after"
        seen[phase] |= {(s, sim.stream_live(s)) for s in robot.CAMERA_NAMES}
    scene_streams = {"scene_rgb_cam", "scene_depth_cam"}
    assert {(s, True) for s in robot.CAMERA_NAMES} == seen["before"] == seen["after"]
    assert seen["within"] == {(s, s not in scene_streams) for s in robot.CAMERA_NAMES}
    entry = read_log(sim)["faults"]["entries"][0]
    assert entry["fired"] and entry["time"] == 0.105 and entry["effect"]["frames"] == 2 * 20


def _depth_error(sim) -> float:
    q12 = sim.world.target_position.copy()
    q12[ARM_IDX] = sim.search_ik(np.zeros(7), down(0.45, -0.1, 0.337))
    sim.world.set_configuration(q12)
    h = sim.world.link_pose("tcp_depth_cam")[2, 3]
    depth, _ = sim.render_stream("tcp_depth_cam")
    return float(np.nanstd(depth[200:280, 280:360] - h))


def test_camera_noise_raises_the_depth_error_in_its_window(make_sim):
    entry = {"kind": "camera_noise", "sensor": "tcp_cam", "after": 0.05, "duration": 0.1}
    sim = make_sim("task1_v1", faults=schedule([{**entry, "depth_sigma": 0.03, "rgb_sigma": 40}]))
    base = _depth_error(sim)
    assert base < 0.005
    sim.advance(60)
    assert _depth_error(sim) == pytest.approx(math.hypot(base, 0.03), rel=0.15)
    rgb, _ = sim.render_stream("tcp_rgb_cam")
    sim.advance(100)
    assert _depth_error(sim) == pytest.approx(base, rel=0.2)
    calm, _ = sim.render_stream("tcp_rgb_cam")
    assert np.std(rgb.astype(float) - calm) > 30


def test_push_moves_the_object_by_the_distance_upright_and_clear(make_sim):
    sim = make_sim(
        "task1_v1",
        faults=schedule(
            [{"kind": "push_object", "after": 0.2, "object": "green_cylinder", "distance": 0.04}]
        ),
    )
    w = sim.world
    uid = w.objects["green_cylinder"].uid
    sim.advance(150)
    before = w.body_pose(uid)
    sim.advance(100)
    after = w.body_pose(uid)
    shift = after[:3, 3] - before[:3, 3]
    assert np.linalg.norm(shift[:2]) == pytest.approx(0.04, abs=1e-3)
    assert abs(shift[2]) < 1e-3
    np.testing.assert_allclose(after[:3, :3], before[:3, :3], atol=1e-3)
    effect = read_log(sim)["faults"]["entries"][0]["effect"]
    assert effect["object"] == "green_cylinder" and effect["distance"] == 0.04
    moved = np.subtract(effect["to"], effect["from"])[:2]
    assert np.linalg.norm(moved) == pytest.approx(0.04, abs=1e-4)


def test_calibration_scale_multiplies_the_hidden_errors(make_sim):
    plain = make_sim("task2_v1_1")
    doubled = make_sim(
        "task2_v1_1", faults=schedule([{"kind": "calibration_scale", "factor": 2.0}], "task2_v1_1")
    )
    assert plain.world.offsets and set(plain.world.offsets) == set(doubled.world.offsets)
    for joint, values in plain.world.offsets.items():
        np.testing.assert_allclose(doubled.world.offsets[joint], 2.0 * np.asarray(values))
    entry = read_log(doubled)["faults"]["entries"][0]
    assert entry["fired"] and entry["time"] == 0.0
    none = make_sim("task1_v1", faults=schedule([{"kind": "calibration_scale", "factor": 2.0}]))
    assert read_log(none)["faults"]["entries"][0]["reason"] == "the scene has no calibration errors"


def _fk(sim):
    return sim.serve("get_forward_kinematics", lambda: sim.forward_kinematics(np.zeros(7)))


def test_service_error_refuses_at_its_rate_as_any_refusal_but_logged_injected(make_sim):
    entry = {"kind": "service_error", "after": 0.0, "duration": 0.5, "probability": 0.3}
    sim = make_sim("task1_v1", faults=schedule([{**entry, "services": ["get_forward_kinematics"]}]))
    refused = 0
    for _ in range(1000):
        try:
            _fk(sim)
        except RequestError as exc:
            assert str(exc) == faults.REFUSAL.format(service="get_forward_kinematics")
            refused += 1
    assert refused == pytest.approx(300, abs=45)
    assert len(sim.refused) == refused and all(r["injected"] for r in sim.refused)
    # other services, and the same one after the window, are answered
    sim.serve("set_object_load", lambda: sim.set_object_load(0.0, [0.0, 0.0, 0.0]))
    sim.advance(600)
    for _ in range(50):
        _fk(sim)
    # a refusal of the host's own is not marked
    with pytest.raises(RequestError):
        sim.serve("set_object_load", lambda: sim.set_object_load(99.0, [0.0, 0.0, 0.0]))
    assert "injected" not in sim.refused[-1]
    log = read_log(sim)
    effect = log["faults"]["entries"][0]["effect"]
    assert effect["calls"] == 1000 and effect["hits"] == refused
    assert sum(1 for r in log["refused_requests"] if r.get("injected")) == refused


def test_service_late_answers_late_by_its_delay(make_sim):
    entry = {"kind": "service_late", "after": 0.0, "duration": math.inf, "delay": 1.5}
    sim = make_sim(
        "task1_v1",
        faults=schedule([{**entry, "probability": 0.5, "services": ["get_forward_kinematics"]}]),
    )
    slept = []
    for _ in range(200):
        T = sim.serve(
            "get_forward_kinematics", lambda: sim.forward_kinematics(np.zeros(7)), slept.append
        )
        assert T.shape == (4, 4)
    assert set(slept) == {1.5} and len(slept) == pytest.approx(100, abs=25)
    # a refusal is late too; an unlisted service never
    with pytest.raises(RequestError):
        for _ in range(50):
            sim.serve(
                "get_forward_kinematics", lambda: sim.forward_kinematics([9.0] * 7), slept.append
            )
    n = len(slept)
    sim.serve("set_object_load", lambda: sim.set_object_load(0.0, [0.0, 0.0, 0.0]), slept.append)
    assert len(slept) == n
    assert not sim.refused or "injected" not in sim.refused[-1]


def _decisions(sim, n=200):
    out = []
    for _ in range(n):
        try:
            _fk(sim)
            out.append(True)
        except RequestError:
            out.append(False)
    return out


def test_the_same_seed_gives_the_same_faults(make_sim):
    entries = [
        {
            "kind": "service_error",
            "duration": 10,
            "probability": 0.5,
            "services": ["get_forward_kinematics"],
        },
        {"kind": "push_object", "after": 0.05, "object": "any", "distance": 0.03},
    ]
    runs = [make_sim("task1_v1", seed=s, faults=schedule(entries)) for s in (4, 4, 5)]
    runs.append(make_sim("task1_v1", seed=9, faults=schedule(entries, seed=4)))  # its own seed
    decisions = [_decisions(sim) for sim in runs]
    for sim in runs:
        sim.advance(100)
    pushes = [read_log(sim)["faults"]["entries"][1]["effect"] for sim in runs]
    assert decisions[0] == decisions[1] == decisions[3] != decisions[2]
    assert pushes[0] == pushes[1] == pushes[3] != pushes[2]


def test_the_log_lists_every_fault_with_why_it_did_not_fire(make_sim):
    s = faults.load_schedule(EXAMPLE, scene("task2_v1_1"))
    sim = make_sim("task2_v1_1", faults=s)
    sim.advance(20)
    section = read_log(sim)["faults"]
    assert section["file"] == str(EXAMPLE) and section["seed"] == 3
    assert [e["kind"] for e in section["entries"]] == [f.kind for f in s.faults]
    by_kind = {e["kind"]: e for e in section["entries"]}
    assert by_kind["calibration_scale"]["fired"]
    assert by_kind["camera_dropout"]["reason"].startswith("the run ended at 0.020 s")
    assert by_kind["slip"]["reason"].startswith("no held object")
    assert by_kind["new_obstacle"]["reason"] == "no object was gripped"
    assert by_kind["service_error"]["reason"].startswith("no call")
    for e in section["entries"]:
        assert e["fired"] == ("effect" in e) != ("reason" in e)


def test_without_a_schedule_the_log_has_an_empty_section(make_sim):
    sim = make_sim("task1_v1")
    assert read_log(sim)["faults"] == {"file": "", "seed": 0, "entries": []}
    assert sim.world.grip_force_scale == 1.0


def test_a_push_stays_on_the_table_and_clear_of_other_bodies():
    lo, hi = np.array([0.9, 0.0, 0.0]), np.array([0.95, 0.05, 0.05])
    half = np.array([1.0, 1.0])
    assert not faults.push_fits(lo, hi, np.array([0.05, 0.0]), [], half)
    assert faults.push_fits(lo, hi, np.array([-0.05, 0.0]), [], half)
    other = (np.array([0.8, 0.0, 0.0]), np.array([0.86, 0.05, 0.05]))
    assert not faults.push_fits(lo, hi, np.array([-0.05, 0.0]), [other], half)


def test_the_search_along_the_segment_starts_in_the_middle():
    assert list(faults.outward(0.04, 0.01)) == pytest.approx([0.5, 0.75, 0.25, 1.0, 0.0])
    room = faults.Room(
        table_half=np.array([1.0, 1.0]),
        boxes=[(np.array([0.45, -0.05, 0.0]), np.array([0.55, 0.05, 0.1]))],
        zones=[],
        base=np.array([0.0, 0.0]),
        base_area=(np.zeros(2), np.zeros(2)),
    )
    centre, yaw, s = faults.spot_on_segment(room, [0.3, 0.0], [0.7, 0.0], [0.04, 0.04, 0.2])
    assert yaw == 0.0 and s != 0.5  # the middle is taken by the box
    assert abs(centre[0] - 0.5) >= 0.05 + 0.02 + faults.OBSTACLE_CLEARANCE - 1e-9
