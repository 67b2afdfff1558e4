"""Stand-in modules and scene helpers shared by the executor's tests (no ROS)."""

import numpy as np

from euroc_sim.scenes import SceneLibrary
from euroc_state_machine.executor import Located, Result


def task1():
    """task1_v1's description and its first object."""
    d = SceneLibrary().load("task1_v1").description
    return d, next(iter(d.objects))


def _zone(d, obj):
    return next(z for z in d.target_zones.values() if z.expected_object == obj)


class ViewModules:
    """The first yaw of every TCP view collides; turned, it is reachable."""

    def __init__(self):
        self.poses = []

    def capture(self, sensor, fresh=False, refit=False):
        return Result(True)

    def move_pan_tilt(self, pan, tilt):
        return Result(True)

    def move_joints(self, names, positions, **kw):
        return Result(True, "SUCCEEDED")

    def move_home(self, **kw):
        return Result(True, "SUCCEEDED")

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        if len(self.poses) % 2 == 1:
            return Result(False, "GOAL_IN_COLLISION", "every IK solution collides")
        return Result(True, "SUCCEEDED")

    def wait(self, seconds):
        pass

    def tcp_pose(self):
        return None

    def grip_state(self, obj=""):
        return "GRIPPED"

    def fill_object(self, obj, T):
        return Result(True, "", "0 cells")


class CallLog(ViewModules):
    """Every move reachable; records the order of pan-tilt moves and captures."""

    def __init__(self):
        super().__init__()
        self.calls = []

    def capture(self, sensor, fresh=False, refit=False):
        self.calls.append(f"capture {sensor}" + (" refit" if refit else ""))
        return Result(True)

    def move_pan_tilt(self, pan, tilt):
        self.calls.append("pan_tilt")
        return Result(True)

    def move_joints(self, names, positions, **kw):
        self.calls.append("move_joints")
        return Result(True, "SUCCEEDED")

    def move_home(self, **kw):
        self.calls.append("home")
        return Result(True, "SUCCEEDED")

    def move_to_pose(self, T, **kw):
        self.calls.append("move_to_pose")
        return Result(True, "SUCCEEDED")


class GripModules(CallLog):
    """Two grasps; the first never holds the object."""

    def __init__(self):
        super().__init__()
        from euroc_state_machine.executor import Grasp

        T = np.eye(4)
        self.grasps = [Grasp(T, T, T, 0.04, label="a"), Grasp(T, T, T, 0.02, label="b")]

    def plan_grasps(self, obj, located, target, own_poses=()):
        self.own_poses = list(own_poses)
        return list(self.grasps), {"collision": 3}

    def gripper(self, opening, obj=""):
        return Result(True)

    def move_linear(self, T, **kw):
        return Result(True, "SUCCEEDED")

    def check_grip(self, obj, g):
        return Result(g.label != "a", "", "lifted at one end only" if g.label == "a" else "")

    def release(self, obj):
        return Result(True)


class PoseLog(CallLog):
    """Every move reachable; keeps the TCP poses asked for."""

    def __init__(self):
        super().__init__()
        self.poses = []

    def move_to_pose(self, T, **kw):
        self.poses.append(T)
        return Result(True, "SUCCEEDED")

    def locate(self, obj, close_range):
        return Located(False, message="no points", colour_points=0)
