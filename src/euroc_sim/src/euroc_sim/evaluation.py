"""The true state of the world, for evaluation only (`/euroc_sim_eval/world_state`).

The harness and the benchmarks compare what the framework believes with this; the
framework itself never sees it (the task launch files never offer the service).
"""

from __future__ import annotations

from euroc_description import robot
from euroc_description.poses import matrix_to_pose


def _pose(T) -> list[float]:
    return [round(float(v), 7) for v in matrix_to_pose(T)]


def world_state(sim) -> dict:
    """Every object's and obstacle's true pose and shape, and the true robot frames."""
    with sim.lock:
        world = sim.world
        objects = {
            name: {
                "pose": _pose(world.body_pose(info.uid)),
                "shape": info.shapes,
                "held": info.held,
                "mass": info.mass,
            }
            for name, info in world.objects.items()
        }
        obstacles = {
            name: {"pose": _pose(world.body_pose(info.uid)), "shape": info.shapes}
            for name, info in world.obstacles.items()
        }
        frames = ["axes_base", "lwr_base", "tcp", "gripper_base", "mast_base", "pan_tilt_base"]
        frames += list(robot.CAMERA_NAMES)
        q, _, _ = world.measured()
        return {
            "time": round(sim.time, 6),
            "objects": objects,
            "obstacles": obstacles,
            "robot": {
                "joints": dict(zip(robot.JOINT_NAMES, [float(v) for v in q], strict=True)),
                "frames": {f: _pose(world.link_pose(f)) for f in frames if f in world.link_index},
            },
            "calibration_errors": {k: list(v) for k, v in world.offsets.items()},
        }
