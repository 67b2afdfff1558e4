"""No grasp holds its object against the palm, the TCP cameras or the flange: the host
counts any contact of a held object with the robot but the fingers'."""

from __future__ import annotations

import math

import numpy as np
import pytest

from euroc_description.poses import pose_to_matrix, rpy_to_matrix
from euroc_grasping.grasps import COLLISION, Grasp, GraspConfig, GraspPlanner, Proposal
from euroc_grasping.solid import GripperModel, ObjectSolid
from euroc_motion.convex import Convex, gap

LEAST = GraspConfig().body_clearance - 1e-6


def _scene(name):
    scenes = pytest.importorskip("euroc_sim.scenes")
    return scenes.SceneLibrary().load(name)


def _poses(solid, T_start):
    """The start pose, and the object laid on its side and on end, resting on the table."""
    out = []
    for R in (np.eye(3), rpy_to_matrix(math.pi / 2, 0, 0), rpy_to_matrix(0, math.pi / 2, 0.4)):
        T = T_start.copy()
        T[:3, :3] = T_start[:3, :3] @ R
        T[2, 3] -= solid.world_points(T)[:, 2].min()
        out.append(T)
    return out


def _every_gap(gripper, solid, T_tcp_obj) -> dict[str, float]:
    """The exact gap of the object to each body fixed to the TCP, every pair by GJK."""
    out = {}
    for frame, body in gripper.rigid:
        for p in solid.primitives:
            g = gap(Convex(p.kind, T_tcp_obj @ p.T, tuple(p.dims)), body)
            out[frame] = min(out.get(frame, math.inf), g)
    return out


def _grasps(planner, solid, T):
    props = planner.candidates(solid, T, solid.cube_symmetries())
    pts = solid.world_points(T)
    return [planner.evaluate(solid, T, p, pts) for p in props]


@pytest.mark.parametrize(
    ("scene", "names"),
    [
        ("task1_v1", ("red_cube", "green_cylinder", "blue_handle")),
        ("task5_v1", ("puzzle_part_4", "puzzle_part_6")),
    ],
)
def test_grasps_keep_the_body_clearance_from_every_body_fixed_to_the_tcp(scene, names):
    """Cubes, cylinders, the handle and puzzle parts, standing, lying and on end: every
    grasp keeps body_clearance (exactly, between the primitives) from the gripper body,
    the TCP camera and the flange."""
    sc = _scene(scene)
    d = sc.description
    planner = GraspPlanner(gripper=GripperModel.from_description(d))
    assert {f for f, _ in planner.g.rigid} == {"gripper_base", "tcp_rgb_cam", "lwr_link_7"}
    for name in names:
        solid = ObjectSolid.from_description(d.objects[name])
        for T in _poses(solid, pose_to_matrix(sc.start_pose(name))):
            grasps = [g for g in _grasps(planner, solid, T) if isinstance(g, Grasp)]
            assert grasps, name
            for g in grasps:
                gaps = _every_gap(planner.g, solid, g.T_obj_in_tcp)
                assert min(gaps.values()) >= LEAST, (name, g.label, gaps)


def test_without_the_cameras_puzzle_parts_would_be_gripped_into_one():
    """The check is what keeps the clearance: a gripper of the body alone grips puzzle
    parts with a cube in the TCP camera; the full gripper drops those as collisions."""
    sc = _scene("task5_v1")
    d = sc.description
    full = GripperModel.from_description(d)
    body_only = GraspPlanner(gripper=GripperModel(d.robot.gripper_tcp))
    planner = GraspPlanner(gripper=full)
    into_camera = 0
    for name in ("puzzle_part_4", "puzzle_part_6"):
        solid = ObjectSolid.from_description(d.objects[name])
        T = pose_to_matrix(sc.start_pose(name))
        for g in _grasps(body_only, solid, T):
            if not isinstance(g, Grasp):
                continue
            if _every_gap(full, solid, g.T_obj_in_tcp)["tcp_rgb_cam"] < LEAST:
                into_camera += 1
                again = planner.evaluate(solid, T, Proposal(g.T_grasp, g.label, 0))
                assert again.reason == COLLISION and "from tcp_rgb_cam" in again.detail
    assert into_camera > 0


def test_a_grasp_deep_enough_to_touch_the_palm_is_dropped():
    """A cube pushed 3 mm nearer the palm than the clearance allows: dropped as a
    collision with the gripper body, the gap said; at the clearance, kept."""
    solid = ObjectSolid.from_description(_scene("task1_v1").description.objects["red_cube"])
    planner = GraspPlanner()
    T_wo = np.eye(4)
    T_wo[2, 3] = 0.025
    g = next(x for x in _grasps(planner, solid, T_wo) if isinstance(x, Grasp) and x.family == "top")
    palm_gap = _every_gap(planner.g, solid, g.T_obj_in_tcp)["gripper_base"]
    assert palm_gap >= LEAST
    deeper = g.T_grasp.copy()
    deeper[:3, 3] += deeper[:3, 2] * (palm_gap - LEAST + 0.003)
    got = planner.evaluate(solid, T_wo, Proposal(deeper, g.label, 0))
    assert got.reason == COLLISION and "from gripper_base" in got.detail, got
    gap_mm = float(got.detail.split("object ")[1].split(" mm")[0])
    assert abs(gap_mm - (LEAST - 0.003) * 1000) < 0.1
