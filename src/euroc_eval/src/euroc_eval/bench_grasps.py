"""Grasp-planning benchmark: one ``GraspPlanner.plan`` per object of a scene, as the
grasping node calls it, with the reachability of the motion core (no ROS).

The case: the scene's objects at their true start poses (from the scene file: a benchmark,
not the framework) on a map at 1 cm over the vision node's bounds (the table ± 0.1 m, z
from -0.05 to 1.5 m; the table's cells below z = 0 and each object's bounding boxes
occupied), the symmetries the vision node finds (the cube's rotations that map the object
onto itself), the object's target zone. Reachability: a ``MotionCore`` of the description
with that map, behind ``reach.BatchReach``, each batch as the motion node's
check_reachability serves it (allowed-touch box of the object set, ``reachability`` from
the transport configuration, box reset); the map is set once beforehand (as when it
arrives), the touch fields it keeps are forgotten before each plan. Times: the median of
`--repeat` calls, wall and CPU seconds of this process (CPU: less sensitive to other load
on the machine); "reachability" is the part spent in the batches (the motion node's work),
"grasp side" the rest (the grasping node's).
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from euroc_eval.report import REPO, machine, table, write_section

GRASPING_CONFIG = REPO / "src" / "euroc_grasping" / "config" / "grasping.yaml"


def scene_case(scene_name: str, resolution: float = 0.01):
    """(description, (grid, origin, resolution), true object poses)."""
    from euroc_description.poses import pose_to_matrix
    from euroc_motion.maps import boxes_of_shapes, table_grid
    from euroc_sim.scenes import SceneLibrary

    scene = SceneLibrary().load(scene_name)
    d = scene.description
    r = resolution
    poses, boxes = {}, []
    for name, obj in d.objects.items():
        poses[name] = pose_to_matrix(scene.start_pose(name))
        boxes += boxes_of_shapes(obj.shapes, poses[name])
    grid, origin, r = table_grid(d.table.size, boxes, r)
    return d, (grid, origin, r), poses


def motion_check(core, seed9, touch, spent):
    """The motion node's check_reachability on the core: the answers (ok, q9) of a batch."""
    from euroc_motion.core import REACH_TIME_PER_POSE

    def check(poses):
        w, c = time.perf_counter(), time.process_time()
        core.checker.set_allowed_touch(*touch)
        try:
            ans = core.reachability(poses, seed9, "all", time_per_pose=REACH_TIME_PER_POSE)
        finally:
            core.checker.set_allowed_touch(None)
        spent[0] += time.perf_counter() - w
        spent[1] += time.process_time() - c
        return [(a.reachable, a.q9) for a in ans]

    return check


def plan_once(d, core, voxels, T_wo, name):
    from euroc_common.params import load_defaults
    from euroc_grasping.grasps import GraspConfig, GraspPlanner, config_from_params
    from euroc_grasping.places import PlaceConfig, PlacePlanner
    from euroc_grasping.reach import BatchReach
    from euroc_grasping.solid import GripperModel, ObjectSolid
    from euroc_motion.core import TRANSPORT_ARM
    from euroc_state_machine.ros_modules import MAX_GRASPS

    # the grasping node's configuration and the state machine's max_grasps
    params = load_defaults(GRASPING_CONFIG)
    touch_margin, touch_above = params["touch_margin"], params["touch_above"]
    cfg = replace(config_from_params(GraspConfig, params), max_grasps=MAX_GRASPS)
    gripper = GripperModel(d.robot.gripper_tcp)
    planner = GraspPlanner(cfg, gripper)
    solid = ObjectSolid.from_description(d.objects[name], cfg.point_spacing)
    syms = solid.cube_symmetries()
    obstacles = planner.obstacles(solid, T_wo, *voxels)
    pts = solid.world_points(T_wo)
    lo, hi = pts.min(axis=0) - touch_margin, pts.max(axis=0) + touch_margin
    hi[2] = pts.max(axis=0)[2] + touch_above
    seed9 = np.concatenate([[0.0, 0.0], TRANSPORT_ARM])
    spent = [0.0, 0.0]
    reach = BatchReach(motion_check(core, seed9, (lo, hi), spent))
    zone = next((z for z, v in d.target_zones.items() if v.expected_object == name), None)
    target = None
    if zone is not None:
        target = PlacePlanner(
            config_from_params(PlaceConfig, params, "place_"), gripper
        ).zone_target(solid, T_wo, zone, d.target_zones[zone].target_position, obstacles)
    cache = getattr(core.checker, "_touch_cache", None)
    if cache is not None:
        cache.clear()  # each plan as the first with its object's box
    w, c = time.perf_counter(), time.process_time()
    grasps, dropped = planner.plan(solid, T_wo, syms, obstacles, reach, target)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    return dict(
        syms=len(syms),
        grasps=len(grasps),
        dropped=len(dropped),
        calls=reach.calls,
        poses=reach.checked,
        wall=wall,
        cpu=cpu,
        reach_wall=spent[0],
        reach_cpu=spent[1],
        labels=[g.label for g in grasps],
    )


def run(scene_name: str, repeat: int) -> list[list]:
    from euroc_description import robot
    from euroc_motion.core import MotionCore

    d, voxels, poses = scene_case(scene_name)
    core = MotionCore(d)
    core.set_map(*voxels)
    core.set_gripper_opening(robot.GRIPPER_MAX_OPENING)
    rows = []
    for name in sorted(d.objects):
        runs = [plan_once(d, core, voxels, poses[name], name) for _ in range(repeat)]
        med = {k: statistics.median(r[k] for r in runs) for k in ("wall", "cpu")}
        med.update({k: statistics.median(r[k] for r in runs) for k in ("reach_wall", "reach_cpu")})
        r0 = runs[0]
        rows.append(
            [
                name,
                r0["syms"],
                r0["grasps"],
                r0["dropped"],
                f"{r0['calls']} / {r0['poses']}",
                med["wall"],
                med["cpu"],
                med["reach_cpu"],
                med["cpu"] - med["reach_cpu"],
            ]
        )
        print(
            f"{name}: {r0['grasps']} grasps, {r0['dropped']} dropped, plan {med['wall']:.2f} s "
            f"wall ({med['reach_wall']:.2f} s reachability), {med['cpu']:.2f} s CPU",
            flush=True,
        )
    return rows


HEADERS = [
    "object",
    "symmetries",
    "grasps",
    "dropped",
    "reach calls / poses",
    "plan wall s",
    "plan CPU s",
    "reachability CPU s",
    "grasp side CPU s",
]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m euroc_eval.bench grasps", description=__doc__)
    ap.add_argument("--scene", default="task1_v1")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-write", action="store_true")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    load0 = Path("/proc/loadavg").read_text().split()[0]
    rows = run(args.scene, max(1, args.repeat))
    load1 = Path("/proc/loadavg").read_text().split()[0]
    body = table(HEADERS, rows)
    text = (
        f"Machine: {machine()}. `python -m euroc_eval.bench grasps`: one "
        f"`GraspPlanner.plan` per object of {args.scene} as the grasping node calls it "
        "(max_grasps 4, max_reach_checks 24, zone target), reachability by the motion core "
        "on a 1 cm map (220×220×155) of the table and the objects, each batch with its "
        f"allowed-touch box as the motion node serves it; median of {max(1, args.repeat)} "
        f"calls, load average {load0} at the start, {load1} at the end.\n\n{body}\n"
    )
    print(body)
    if not args.no_write:
        write_section("grasps", "Grasp planning (euroc_grasping)", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
