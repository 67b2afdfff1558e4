import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.errors import DescriptionError

FIXTURES = Path(__file__).parent / "fixtures"
SCENES = Path(__file__).resolve().parents[2] / "euroc_sim" / "scenes"


def base() -> dict:
    return yaml.safe_load((FIXTURES / "task1_like.yml").read_text())


def test_fixtures_parse_and_round_trip(any_description):
    d = any_description
    again = TaskDescription.from_dict(d.to_dict(), "again")
    assert again == d
    assert TaskDescription.from_yaml(d.to_yaml()) == d
    assert again.to_dict() == d.to_dict()


def test_task1_content(task1):
    assert task1.task_name == "task1_fixture"
    assert task1.axes_locked
    assert task1.locked_joints == ("axis_x", "axis_y")
    assert task1.time_limit == 600.0
    cube = task1.objects["red_cube"]
    assert cube.color == "ff0000" and cube.color_name == "red" and cube.rgb == (1.0, 0.0, 0.0)
    assert cube.mass == pytest.approx(0.125)
    assert np.allclose(cube.center_of_mass, 0.0)
    assert np.allclose(cube.size, [0.05, 0.05, 0.05])
    assert np.allclose(cube.inertia, np.eye(3) * 0.125 * 0.005 / 12)
    assert task1.objects["green_cylinder"].color_name == "green"
    assert task1.objects["cyan_handle"].color == "00ffff"
    assert task1.target_zones["target_zone_2"].expected_object == "green_cylinder"
    assert task1.robot.gripper_tcp == (0.0, 0.0, 0.093, 0.0, 0.0, 0.0)
    assert task1.objects_of_color("cyan") == (task1.objects["cyan_handle"],)
    assert task1.table.size == robot.TABLE_SIZE_DEFAULT


def test_handle_derived(task1):
    h = task1.objects["cyan_handle"]
    lo, hi = h.extents
    assert np.allclose(lo, [-0.175, -0.025, -0.025])
    assert np.allclose(hi, [0.175, 0.025, 0.025])
    bar = math.pi * 0.01**2 * 0.25
    assert h.mass == pytest.approx(2700 * (2 * 0.05**3 + bar))
    assert np.allclose(h.center_of_mass, 0.0, atol=1e-12)
    assert h.inertia[2, 2] > h.inertia[0, 0]


def test_cylinder_bounds_rotated():
    d = base()
    d["objects"]["green_cylinder"]["shape"][0]["pose"] = [0.1, 0, 0, math.pi / 2, 0, 0]
    o = TaskDescription.from_dict(d).objects["green_cylinder"]
    lo, hi = o.extents
    assert np.allclose(lo, [0.08, -0.05, -0.02]) and np.allclose(hi, [0.12, 0.05, 0.02])
    assert np.allclose(o.center_of_mass, [0.1, 0, 0])


def test_joint_limits_merged(task1, task5):
    lim = task1.joint_limits
    assert list(lim) == list(robot.JOINT_NAMES)
    assert lim["axis_x"].velocity == 0.0
    assert lim["gripper"].velocity == 0.1
    assert lim["lwr_joint_1"].acceleration == robot.ACCELERATION_LIMITS["lwr_joint_1"]
    assert (lim["lwr_joint_6"].lower, lim["lwr_joint_6"].upper) == (-2.269, 2.269)
    assert lim["lwr_joint_1"].effort == 176.0
    lim5 = task5.joint_limits
    assert not task5.axes_locked
    assert lim5["axis_y"].velocity == 0.3 and lim5["axis_y"].acceleration == 0.5
    assert lim5["lwr_joint_3"].velocity == 1.5 and lim5["lwr_joint_3"].acceleration == 5.0
    assert lim5["gripper"].acceleration == 0.05
    assert lim5["cam_pan"].velocity == 0.8 and lim5["cam_tilt"].acceleration == 1.5


def test_defaults_filled():
    d = TaskDescription.from_dict(
        {
            "task_name": "minimal",
            "robot": {"pose": [0, 0, 0, 0, 0, 0]},
            "mast_of_cam": {"base_pose": [1, 1, 0, 0, 0, 0], "pan_tilt_base": [0, 0, 1, 0, 0, 0]},
        }
    )
    assert d.objects == {} and d.sensors == {} and d.conveyor_belt is None
    assert not d.axes_locked
    assert d.joint_limits["lwr_joint_5"].velocity == 4.712
    assert d.robot.gripper_tcp[2] == robot.GRIPPER_TCP_DEFAULT
    assert d.robot.gripper_speed_limit == robot.GRIPPER_VELOCITY


def test_sensors(task1, task5):
    s = task1.sensors
    assert s["scene_rgb_cam"].parent_frame == "cam_tilt_link"
    assert s["scene_depth_cam"].parent_frame == "scene_rgb_cam"
    assert s["tcp_rgb_cam"].parent_frame == "gripper_base"
    assert s["tcp_depth_cam"].is_depth and not s["tcp_rgb_cam"].is_depth
    assert s["tcp_depth_cam"].optical_frame == "tcp_depth_cam_optical"
    cam = s["scene_rgb_cam"]
    assert cam.focal_length == pytest.approx(320 / math.tan(1.047 / 2))
    assert (cam.clip_near, cam.clip_far) == (0.03, 10.0)
    assert task5.sensors["scene_rgb_cam"].width == robot.CAMERA_WIDTH


def test_puzzle_and_conveyor(task5):
    f = task5.puzzle_fixture
    assert f.pose[5] == 0.3 and len(f.shapes) == 2
    assert set(task5.relative_puzzle_part_target_poses) == {"blue_single", "yellow_l"}
    assert task5.objects["yellow_l"].mass == pytest.approx(4 * 600 * 0.049**3)
    assert task5.table.size == (2.2, 2.0)
    c = TaskDescription.from_yaml((FIXTURES / "task6_like.yml").read_text()).conveyor_belt
    assert c.n_objects == 10 and c.length == pytest.approx(2.0)
    assert np.allclose(c.direction, [0, -1, 0])
    assert c.object_template.color_name == "red" and c.width == 0.35


def _set(d, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[int(k)] if isinstance(d, list) else d[k]
    last = keys[-1]
    if value is DELETE:
        del d[last]
    else:
        d[int(last) if isinstance(d, list) else last] = value


DELETE = object()
BAD = [
    ("objects.red_cube.shape.0.size", [0.05, 0.05], "objects.red_cube.shape[0].size"),
    ("objects.red_cube.shape.0.size", [0.05, -1, 0.05], "objects.red_cube.shape[0].size[1]"),
    ("objects.red_cube.shape.0.size", [0.05, "x", 0.05], "objects.red_cube.shape[0].size[1]"),
    ("objects.red_cube.shape.0.size", [0.05, float("nan"), 0.05],
     "objects.red_cube.shape[0].size[1]"),
    ("objects.red_cube.shape.0.type", "sphere", "objects.red_cube.shape[0].type"),
    ("objects.red_cube.shape.0.density", DELETE, "objects.red_cube.shape[0].density"),
    ("objects.red_cube.shape.0.density", 0, "objects.red_cube.shape[0].density"),
    ("objects.red_cube.shape.0.radius", 0.1, "objects.red_cube.shape[0].radius"),
    ("objects.red_cube.shape.0.pose", [0, 0, 0], "objects.red_cube.shape[0].pose"),
    ("objects.red_cube.shape.0.colour", "red", "objects.red_cube.shape[0].colour"),
    ("objects.red_cube.shape", [], "objects.red_cube.shape"),
    ("objects.red_cube.color", 255, "objects.red_cube.color"),
    ("objects.red_cube.color", "red", "objects.red_cube.color"),
    ("objects.green_cylinder.shape.0.length", DELETE, "objects.green_cylinder.shape[0].length"),
    ("objects.green_cylinder.shape.0.size", [1, 1, 1], "objects.green_cylinder.shape[0].size"),
    ("objects.red_cube", "cube", "objects.red_cube"),
    ("target_zones.target_zone_1.expected_object", "blue_cube",
     "target_zones.target_zone_1.expected_object"),
    ("target_zones.target_zone_1.target_position", [0, 0],
     "target_zones.target_zone_1.target_position"),
    ("target_zones.target_zone_1.max_distance", -0.1, "target_zones.target_zone_1.max_distance"),
    ("robot.speed_limit", [1, 1, 1, 1, 1, 1], "robot.speed_limit"),
    ("robot.speed_limit", [1, 1, 1, 1, 1, 1, 9.0], "robot.speed_limit[6]"),
    ("robot.speed_limit", [1, 1, 1, 1, 0, 1, 1], "robot.speed_limit[4]"),
    ("robot.gripper_speed_limit", 0.5, "robot.gripper_speed_limit"),
    ("robot.gripper_speed_limit", [0.1], "robot.gripper_speed_limit"),
    ("robot.gripper_tcp", [0, 0, 0.093, 0, 0, True], "robot.gripper_tcp[5]"),
    ("robot.pose", DELETE, "robot.pose"),
    ("robot.acceleration_limit", [100] * 7, "robot.acceleration_limit[0]"),
    ("two_axes_table.speed_limit", [0.6, 0], "two_axes_table.speed_limit[0]"),
    ("two_axes_table.range", [0, 0], "two_axes_table.range"),
    ("mast_of_cam.speed_limit", [1.0, 1.5], "mast_of_cam.speed_limit[1]"),
    ("mast_of_cam.base_pose", None, "mast_of_cam.base_pose"),
    ("sensors.scene_depth_cam.relative_pose.from", "nowhere_cam",
     "sensors.scene_depth_cam.relative_pose.from"),
    ("sensors.scene_depth_cam.relative_pose.from", "tcp_rgb_cam",
     "sensors.scene_depth_cam.relative_pose.from"),
    ("sensors.scene_rgb_cam.relative_pose", {"from": "scene_depth_cam", "pose": [0] * 6},
     "sensors.scene_rgb_cam"),
    ("sensors.kinect", {"pose": [0] * 6}, "sensors.kinect"),
    ("sensors.tcp_rgb_cam.camera.image.width", 640.5, "sensors.tcp_rgb_cam.camera.image.width"),
    ("sensors.tcp_rgb_cam.camera.horizontal_fov", 4.0, "sensors.tcp_rgb_cam.camera.horizontal_fov"),
    # huge values (the scene fuzzer's, src/euroc_sim/test/test_scenes.py): a box 1e300 m
    # long, a zone 2000 km away, a 100 000 px wide image were accepted
    ("objects.red_cube.shape.0.size", [1e300, 0.05, 0.05], "objects.red_cube.shape[0].size[0]"),
    ("target_zones.target_zone_1.target_position", [0.4, 2e6, 0.0],
     "target_zones.target_zone_1.target_position[1]"),
    ("time_limit", 1e300, "time_limit"),
    ("sensors.tcp_rgb_cam.camera.image.width", 100_000, "sensors.tcp_rgb_cam.camera.image.width"),
    ("time_limit", "ten minutes", "time_limit"),
    ("task_name", "", "task_name"),
    ("obstacles", {}, "obstacles"),
    ("relative_puzzle_part_target_poses", {"red_cube": [0] * 6}, "puzzle_fixture"),
    ("relative_puzzle_part_target_poses", {"no_such": [0] * 6},
     "relative_puzzle_part_target_poses.no_such"),
    ("conveyor_belt", {"n_objects": 3}, "conveyor_belt.move_direction_and_length"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("path", "value", "key"), BAD, ids=[b[2] + "|" + repr(b[1])[:20] for b in BAD]
)
def test_malformed_names_key(path, value, key):
    d = base()
    _set(d, path, value)
    with pytest.raises(DescriptionError) as info:
        TaskDescription.from_dict(d, "bad.yml")
    assert info.value.key == key, str(info.value)
    assert info.value.source == "bad.yml"
    assert key in str(info.value)


def test_sensor_cycle():
    d = base()
    d["sensors"]["scene_rgb_cam"] = {"relative_pose": {"from": "scene_depth_cam", "pose": [0] * 6}}
    with pytest.raises(DescriptionError, match="cycle"):
        TaskDescription.from_dict(d)


def test_scene_file_and_yaml_errors():
    with pytest.raises(DescriptionError, match="public_description"):
        TaskDescription.from_dict({"public_description": base()})
    with pytest.raises(DescriptionError, match="not valid YAML"):
        TaskDescription.from_yaml("a: [1, 2", "broken.yml")
    with pytest.raises(DescriptionError, match="must be a mapping"):
        TaskDescription.from_yaml("- 1\n- 2\n")
    with pytest.raises(DescriptionError) as info:
        TaskDescription.from_yaml("task_name: x\nrobot: {pose: [0,0,0,0,0,0]}\n", "m.yml")
    assert info.value.key == "mast_of_cam" and "missing" in str(info.value)


def test_unsafe_yaml_refused():
    text = "task_name: !!python/object/apply:os.system ['true']\n"
    with pytest.raises(DescriptionError, match="not valid YAML"):
        TaskDescription.from_yaml(text)


def test_descriptions_are_immutable(task1):
    with pytest.raises(AttributeError):
        task1.task_name = "other"


# --- the simulator's scene library (written elsewhere; skipped where we cannot resolve it) --
def _merge(base_: dict, over: dict) -> dict:
    out = copy.deepcopy(base_)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _public_of(path: Path):
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict) or "public_description" not in data:
        return None
    public: dict = {}
    for inc in data.get("includes") or []:
        inc_path = (path.parent / str(inc)).resolve()
        if not inc_path.is_file():
            return None
        inc_data = yaml.safe_load(inc_path.read_text())
        if not isinstance(inc_data, dict):
            return None
        public = _merge(public, inc_data.get("public_description", {}) or {})
    return _merge(public, data["public_description"] or {})


SCENE_FILES = (
    sorted(p for ext in ("*.yml", "*.yaml") for p in SCENES.rglob(ext)) if SCENES.is_dir() else []
)


@pytest.mark.skipif(not SCENE_FILES, reason="no scene files in euroc_sim/scenes yet")
@pytest.mark.parametrize("path", SCENE_FILES, ids=[p.name for p in SCENE_FILES])
def test_simulator_scene_parses(path):
    public = _public_of(path)
    if public is None:
        pytest.skip(f"{path.name}: not a scene with a public_description, or includes unresolved")
    if "task_name" not in public:
        if not {"robot", "mast_of_cam"} <= set(public):
            pytest.skip(f"{path.name}: a fragment for includes (no task_name)")
        public["task_name"] = path.stem
    d = TaskDescription.from_dict(public, str(path))
    assert TaskDescription.from_dict(d.to_dict()) == d
