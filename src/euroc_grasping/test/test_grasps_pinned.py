"""The grasp planner's answer on a fixed offline case, pinned to a recorded list.

The case (``offline_case``): task1_v1's three objects at their start poses on a 1 cm map
of 220x220x155 cells (the vision node's bounds: the table's cells below z = 0 and each
object's bounding boxes occupied), with the symmetries the vision node gives them (the
cube's rotations that map the object onto itself), a zone target each, and a fixed
reachability answer (TCP z pointing down by more than 0.3; no motion core, no clock).
The recorded list (``fixtures/pinned_grasps.json``) is what the planner answers;
``python test_grasps_pinned.py --record`` writes it anew (after a deliberate change of the
results only: a speed-up must leave it as it is). The grasps must come in the same order with the
same poses, scores, widths and place poses; the dropped candidates as the same set.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

FIXTURE = Path(__file__).parent / "fixtures" / "pinned_grasps.json"


def offline_case():
    from euroc_description.poses import pose_to_matrix
    from euroc_motion.maps import boxes_of_shapes, table_grid
    from euroc_sim.scenes import SceneLibrary

    scene = SceneLibrary().load("task1_v1")
    d = scene.description
    res = 0.01
    poses, boxes = {}, []
    for name, obj in d.objects.items():
        poses[name] = pose_to_matrix(scene.start_pose(name))
        boxes += boxes_of_shapes(obj.shapes, poses[name])
    grid, origin, res = table_grid(d.table.size, boxes, res)
    return d, (grid, origin, res), poses


def fixed_reach(poses):
    return [(bool(T[2, 2] < -0.3), np.zeros(9)) for T in poses]


def plan_all():
    from euroc_grasping.grasps import GraspConfig, GraspPlanner
    from euroc_grasping.places import PlaceConfig, PlacePlanner
    from euroc_grasping.reach import BatchReach
    from euroc_grasping.solid import GripperModel, ObjectSolid

    d, voxels, poses = offline_case()
    out = {}
    for name in sorted(d.objects):
        cfg = GraspConfig(max_grasps=4, max_reach_checks=24)
        gripper = GripperModel.from_description(d)
        planner = GraspPlanner(cfg, gripper)
        solid = ObjectSolid.from_description(d.objects[name], cfg.point_spacing)
        T = poses[name]
        obstacles = planner.obstacles(solid, T, *voxels)
        zone = next(z for z, v in d.target_zones.items() if v.expected_object == name)
        target = PlacePlanner(PlaceConfig(), gripper).zone_target(
            solid, T, zone, d.target_zones[zone].target_position, obstacles
        )
        grasps, dropped = planner.plan(
            solid, T, solid.cube_symmetries(), obstacles, BatchReach(fixed_reach), target
        )
        out[name] = {
            "grasps": [
                {
                    "label": g.label,
                    "family": g.family,
                    "T_grasp": np.round(g.T_grasp, 9).tolist(),
                    "score": round(float(g.score), 9),
                    "width": round(float(g.width), 9),
                    "places": [np.round(p.T_place, 9).tolist() for p in g.places],
                }
                for g in grasps
            ],
            "dropped": [[x.label, x.reason] for x in dropped],
        }
    return out


def test_offline_case_gives_the_recorded_grasps():
    pytest.importorskip("euroc_sim.scenes")
    expected = json.loads(FIXTURE.read_text())
    got = plan_all()
    assert sorted(got) == sorted(expected)
    for name in expected:
        e, g = expected[name], got[name]
        assert [x["label"] for x in g["grasps"]] == [x["label"] for x in e["grasps"]], name
        for a, b in zip(g["grasps"], e["grasps"], strict=True):
            assert a["family"] == b["family"]
            assert np.allclose(a["T_grasp"], b["T_grasp"], atol=1e-8), a["label"]
            assert abs(a["score"] - b["score"]) < 1e-8, a["label"]
            assert abs(a["width"] - b["width"]) < 1e-8, a["label"]
            assert np.allclose(a["places"], b["places"], atol=1e-8), a["label"]
        # the dropped as a set: the not-checked candidates of equal score (the handle's two
        # end cubes) come in either order once the raised top grasps are measured anew
        assert sorted(g["dropped"]) == sorted(e["dropped"]), name


if __name__ == "__main__":
    if "--record" in sys.argv:
        FIXTURE.parent.mkdir(exist_ok=True)
        FIXTURE.write_text(json.dumps(plan_all(), indent=1) + "\n")
        print(f"wrote {FIXTURE}")
