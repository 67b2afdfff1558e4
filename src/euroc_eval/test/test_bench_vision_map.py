"""The vision benchmark's judgement of a map (no ROS): the true bodies it is judged against,
far cells and hidden cells missing, in the world and with the bodies moved (the frame
relative to the robot)."""

import math

import numpy as np
import pytest

from euroc_eval.bench_vision import map_quality, planar, pose6_to_matrix, true_bodies

RES = 0.01
ORIGIN = np.array([-0.5, -0.5, -0.05])
BLOCK = [{"type": "box", "size": [0.1, 0.2, 0.3], "pose": [0, 0, 0, 0, 0, 0]}]
CAM = np.array([1.0, 0.0, 1.0])  # looks at the block's +x face and its top


def grid_of(t_block):
    """A 1 m x 1 m x 0.5 m map: free, with the cells of the block (at t_block) occupied."""
    grid = np.zeros((100, 100, 55), dtype=np.uint8)
    idx = np.argwhere(grid == 0)
    centres = ORIGIN + (idx + 0.5) * RES
    local = (centres - t_block[:3, 3]) @ t_block[:3, :3]
    inside = np.all(np.abs(local) <= np.array([0.05, 0.1, 0.15]) + 1e-9, axis=1)
    grid[tuple(idx[inside].T)] = 1
    return grid


def test_a_map_of_the_block_where_it_stands_misses_nothing_and_has_nothing_far():
    t_block = pose6_to_matrix([0.0, 0.0, 0.15, 0, 0, 0])
    q = map_quality(grid_of(t_block), ORIGIN, RES, [], [(t_block, BLOCK)], CAM, np.eye(4))
    assert q["occupied"] > 0 and q["far"] == 0
    assert q["seen"] > 0 and q["missing"] == 0


def test_a_map_shifted_by_three_cells_misses_the_faces_and_is_far_until_moved_alike():
    t_block = pose6_to_matrix([0.0, 0.0, 0.15, 0, 0, 0])
    shift = pose6_to_matrix([0.03, 0.0, 0.0, 0, 0, 0])
    grid = grid_of(shift @ t_block)  # the map stands 3 cm off in x
    world = map_quality(grid, ORIGIN, RES, [], [(t_block, BLOCK)], CAM, np.eye(4))
    assert world["far"] > 0 and world["missing"] > 0
    assert "free" in world["lost"] and world["far_bins"]
    # one lost point per missing one, each on the true block's surface, on a face the camera
    # sees (+x or the top)
    lost = np.array(world["lost_points"])
    assert len(lost) == world["missing"]
    local = lost - t_block[:3, 3]
    on_x = np.isclose(local[:, 0], 0.05, atol=1e-6)
    on_top = np.isclose(local[:, 2], 0.15, atol=1e-6)
    assert np.all(on_x | on_top)
    assert np.all(np.abs(local) <= np.array([0.05, 0.1, 0.15]) + 1e-6)
    moved = map_quality(grid, ORIGIN, RES, [], [(t_block, BLOCK)], CAM, shift)
    assert moved["far"] == 0 and moved["missing"] == 0 and moved["lost_points"] == []


def test_the_planar_part_keeps_yaw_and_horizontal_shift_and_drops_the_rest():
    c, s = math.cos(0.02), math.sin(0.02)
    tilt = pose6_to_matrix([0.004, -0.003, 0.005, 0.01, -0.012, 0.0])
    yaw = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    p = planar(yaw @ tilt)
    assert math.atan2(p[1, 0], p[0, 0]) == pytest.approx(0.02, abs=2e-4)
    assert p[2, 3] == 0.0 and np.allclose(p[2, :3], [0, 0, 1]) and np.allclose(p[:3, 2], [0, 0, 1])
    assert p[:2, 3] == pytest.approx((yaw @ tilt)[:2, 3])
    assert np.allclose(p[:3, :3] @ p[:3, :3].T, np.eye(3))


def test_the_true_bodies_are_the_objects_the_table_top_and_the_fixture_with_obstacles_hidden():
    cube = [{"type": "box", "size": [0.05] * 3, "pose": [0, 0, 0, 0, 0, 0]}]
    truth = {
        "objects": {"red_cube": {"pose": [0.3, 0.1, 0.025, 0, 0, 0.5], "shape": cube}},
        "obstacles": {"wall": {"pose": [0.0, 0.4, 0.05, 0, 0, 0], "shape": BLOCK}},
    }
    fixture = {"pose": [-0.4, 0.2, 0.0, 0, 0, 0], "shape": cube}
    bodies, hidden = true_bodies(truth, {"table": {"size": [1.2, 0.8]}, "puzzle_fixture": fixture})
    (t_cube, s_cube), (t_table, s_table), (t_fixture, s_fixture) = bodies
    assert np.allclose(t_cube, pose6_to_matrix([0.3, 0.1, 0.025, 0, 0, 0.5])) and s_cube is cube
    assert s_table == [{"type": "box", "size": [1.2, 0.8, 0.05], "pose": [0, 0, 0, 0, 0, 0]}]
    assert np.allclose(t_table[:3, 3], [0, 0, -0.025])  # its top at z = 0
    assert np.allclose(t_fixture[:3, 3], [-0.4, 0.2, 0.0]) and s_fixture is cube
    ((t_wall, s_wall),) = hidden
    assert np.allclose(t_wall[:3, 3], [0.0, 0.4, 0.05]) and s_wall is BLOCK
    # without a table size: the 2 m x 2 m default; without obstacles: nothing hidden
    bodies, hidden = true_bodies({"objects": {}}, {})
    assert bodies[0][1][0]["size"] == [2.0, 2.0, 0.05] and hidden == []


def test_vision_params_become_a_nested_parameter_file_of_typed_values():
    import yaml

    from euroc_eval.bench_vision import vision_overrides

    text = vision_overrides(["scene/correct_view=false", "hue_tolerance=30.5", "tcp/leaf=0.004"])
    assert yaml.safe_load(text) == {
        "hue_tolerance": 30.5,
        "scene": {"correct_view": False},
        "tcp": {"leaf": 0.004},
    }
