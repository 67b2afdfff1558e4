"""A scripted client of the challenge interface (what the demo and the benchmarks drive).

Thin wrappers over the task selector's and the interface node's services that raise
`ClientError` with the host's `error_message`, so that a script reads top to bottom.
"""

from __future__ import annotations

import rospy

from euroc_c2_msgs.msg import CartesianLimits, Configuration
from euroc_c2_msgs.srv import (
    GetForwardKinematics,
    ListScenes,
    MoveAlongJointPath,
    SaveLog,
    SearchIkSolution,
    StartSimulator,
    StopSimulator,
)
from euroc_description import robot

SELECTOR = "/euroc_c2_task_selector"
INTERFACE = "/euroc_interface_node"
ARM = list(robot.ARM_JOINTS)


class ClientError(RuntimeError):
    pass


def _call(name, srv_type, timeout=60.0, **kwargs):
    rospy.wait_for_service(name, timeout=timeout)
    resp = rospy.ServiceProxy(name, srv_type)(**kwargs)
    if resp.error_message:
        raise ClientError(f"{name}: {resp.error_message}")
    return resp


class ChallengeClient:
    def __init__(self, user_id: str = "euroc_eval"):
        self.user_id = user_id

    def list_scenes(self) -> list[str]:
        return [s.name for s in _call(f"{SELECTOR}/list_scenes", ListScenes).scenes]

    def start(self, scene: str) -> str:
        resp = _call(
            f"{SELECTOR}/start_simulator", StartSimulator, user_id=self.user_id, scene_name=scene
        )
        return resp.description_yaml

    def stop(self) -> None:
        _call(f"{SELECTOR}/stop_simulator", StopSimulator)

    def move(self, joints, points, limits=()) -> str:
        resp = _call(
            f"{INTERFACE}/move_along_joint_path",
            MoveAlongJointPath,
            timeout=10.0,
            joint_names=list(joints),
            path=[Configuration(q=list(p)) for p in points],
            joint_limits=list(limits),
            tcp_limits=CartesianLimits(),
        )
        return resp.stop_reason

    def ik(self, start7, pose):
        resp = _call(
            f"{INTERFACE}/search_ik_solution",
            SearchIkSolution,
            timeout=10.0,
            start=Configuration(q=list(start7)),
            tcp_frame=pose,
        )
        return list(resp.solution.q)

    def fk(self, q7):
        return _call(
            f"{INTERFACE}/get_forward_kinematics",
            GetForwardKinematics,
            timeout=10.0,
            configuration=Configuration(q=list(q7)),
        ).ee_frame

    def save_log(self) -> None:
        _call(f"{INTERFACE}/save_log", SaveLog, timeout=10.0)
