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


# The fixed overview camera of the recordings (world frame; x forward, z up).
OVERVIEW_EYE = (1.9, -1.9, 1.8)
OVERVIEW_TARGET = (0.0, 0.0, 0.0)
OVERVIEW_SIZE = (320, 240)
OVERVIEW_HFOV = 1.1


def overview_camera():
    """The overview camera's model and world pose (`<cam>` convention: x forward)."""
    import numpy as np

    from euroc_sim.cameras import CameraModel

    eye = np.asarray(OVERVIEW_EYE, dtype=float)
    forward = np.asarray(OVERVIEW_TARGET, dtype=float) - eye
    forward /= np.linalg.norm(forward)
    left = np.cross([0.0, 0.0, 1.0], forward)
    left /= np.linalg.norm(left)
    up = np.cross(forward, left)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = forward, left, up, eye
    return CameraModel(OVERVIEW_SIZE[0], OVERVIEW_SIZE[1], OVERVIEW_HFOV), T


class Recorder:
    """Writes an overview frame every `period` s of simulation time into `folder`
    (frame_<ms>.png) and the camera it used (camera.yaml), for the harness's videos."""

    def __init__(self, sim, folder: str, period: float = 1.0):
        import os

        import yaml

        self.sim = sim
        self.folder = folder
        self.period = float(period)
        self.next_time = 0.0
        self.model, self.pose = overview_camera()
        os.makedirs(folder, exist_ok=True)
        info = {
            "camera_info": self.model.camera_info(),
            "pose_world": self.pose.tolist(),
            "period": self.period,
        }
        with open(os.path.join(folder, "camera.yaml"), "w", encoding="utf-8") as f:
            yaml.safe_dump(info, f)

    def maybe_record(self) -> None:
        import os

        import imageio.v2 as imageio

        from euroc_sim.cameras import render

        if self.sim.time < self.next_time:
            return
        self.next_time = self.sim.time + self.period
        with self.sim.lock:
            image = render(self.sim.world.cid, self.pose, self.model, "rgb")
        name = os.path.join(self.folder, f"frame_{int(round(self.sim.time * 1000)):08d}.png")
        imageio.imwrite(name, image)
