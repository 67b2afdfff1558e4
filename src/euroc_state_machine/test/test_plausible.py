"""Estimates an object can physically have, and what the executor does with the others."""

import math

import numpy as np
from executor_fakes import task1

from euroc_state_machine.executor import Executor, Located, ObjectMemory, Result
from euroc_state_machine.plausible import (
    EXCLUDE_MARGIN,
    REST_TOLERANCE,
    extent_corners,
    height_above_table,
    same_colour_spheres,
    why_impossible,
)
from euroc_state_machine.scheduler import Kind, Outcome, Step


def pose(x, y, z, yaw=0.0, roll=0.0):
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    c, s = math.cos(roll), math.sin(roll)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Rx
    T[:3, 3] = [x, y, z]
    return T


def resting(d, obj, x, y, **kw):
    """obj at (x, y), turned as kw says, with its lowest point on the table top."""
    T = pose(x, y, 0.0, **kw)
    T[2, 3] -= height_above_table(d, obj, T)
    return T


def test_an_object_resting_on_the_table_is_possible_turned_or_tipped():
    d, obj = task1()
    for kw in ({}, {"yaw": 0.7}, {"roll": math.pi / 2}, {"yaw": 2.0, "roll": 0.3}):
        assert why_impossible(d, obj, resting(d, obj, 0.3, -0.4, **kw)) == "", kw
    # within the calibration tolerance either way
    for dz in (-0.9 * REST_TOLERANCE, 0.9 * REST_TOLERANCE):
        T = resting(d, obj, 0.3, -0.4)
        T[2, 3] += dz
        assert why_impossible(d, obj, T) == ""


def test_an_estimate_far_below_and_beyond_the_table_is_rejected_issue_29():
    """A hidden obstacle of the object's colour: a fit put the object at (-0.99, 2.50,
    -0.75), 1.5 m beyond the table's edge and 0.75 m below its top."""
    d, obj = task1()
    why = why_impossible(d, obj, pose(-0.99, 2.50, -0.75))
    assert "(-0.99, 2.50) is off the table" in why


def test_an_estimate_sunk_into_the_table_or_resting_on_nothing_is_rejected():
    d, obj = task1()
    T = resting(d, obj, 0.3, -0.4)
    T[2, 3] -= 0.05
    assert "5.0 cm inside the table" in why_impossible(d, obj, T)
    T[2, 3] += 0.15
    assert "10.0 cm above the table, resting on nothing" in why_impossible(d, obj, T)
    half = d.table.size[0] / 2
    assert "off the table" in why_impossible(d, obj, resting(d, obj, half + 0.01, 0.0))
    assert why_impossible(d, obj, np.full((4, 4), np.nan)) == "not a finite pose"


class Locating:
    """Vision answers each locate with the next of its poses."""

    def __init__(self, *poses):
        self.poses = list(poses)
        self.moves = 0

    def locate(self, obj, close_range):
        return Located(True, self.poses.pop(0), "at (fit)", inliers=0.9)

    def move_to_pose(self, T, **kw):
        self.moves += 1
        return Result(True, "SUCCEEDED")

    def tcp_pose(self):
        return None

    def wait(self, seconds):
        pass

    def capture(self, sensor, fresh=False):
        return Result(True)


def test_a_scan_estimate_that_is_impossible_is_not_found_and_a_scan_looks_again():
    d, obj = task1()
    ex = Executor(Locating(pose(-0.99, 2.50, -0.75)), d)
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj))
    assert outcome == Outcome.NOT_FOUND and "rejected: its centre" in reason
    assert ex.memory[obj].located is None  # nothing to plan grasps from


def test_a_close_estimate_that_is_impossible_keeps_the_scans_estimate():
    d, obj = task1()
    good = resting(d, obj, 0.3, -0.4)
    sunk = good.copy()
    sunk[2, 3] -= 0.08
    ex = Executor(Locating(good, sunk), d)
    assert ex.run(Step(Kind.LOCATE, obj))[0] == Outcome.SUCCESS
    outcome, reason, _ = ex.run(Step(Kind.LOCATE, obj, close_range=True))
    assert outcome == Outcome.SUCCESS and "inside the table" in reason
    assert "the scan's estimate kept" in reason
    mem: ObjectMemory = ex.memory[obj]
    assert np.allclose(mem.pose, good)


def test_a_locate_leaves_out_the_other_objects_of_its_colour_set_down(tmp_path):
    from euroc_eval.variants import write_variant
    from euroc_sim.scenes import SceneLibrary

    # the hard variant 10 of task1_v1: the cube and the handle are both yellow
    write_variant("task1_v1", tmp_path, 10, hard=True)
    d = SceneLibrary([str(tmp_path)]).load("task1_v1_hard10").description
    assert d.objects["red_cube"].color == d.objects["blue_handle"].color
    assert d.objects["green_cylinder"].color != d.objects["red_cube"].color
    handle = resting(d, "blue_handle", -0.4, 0.3, yaw=0.5)
    set_down = {"blue_handle": handle, "green_cylinder": resting(d, "green_cylinder", 0.2, 0.2)}
    (sphere,) = same_colour_spheres(d, "red_cube", set_down)
    centre, radius = sphere
    lo, hi = (np.asarray(v) for v in d.objects["blue_handle"].extents)
    assert np.allclose(centre, handle[:3, :3] @ ((lo + hi) / 2) + handle[:3, 3])
    assert radius == np.linalg.norm(hi - lo) / 2 + EXCLUDE_MARGIN
    # every corner of the handle inside it; the object itself and other colours never
    world = extent_corners(d.objects["blue_handle"].extents) @ handle[:3, :3].T + handle[:3, 3]
    assert (np.linalg.norm(world - centre, axis=1) <= radius).all()
    assert same_colour_spheres(d, "blue_handle", set_down) == []
    assert same_colour_spheres(d, "green_cylinder", {"red_cube": handle}) == []
