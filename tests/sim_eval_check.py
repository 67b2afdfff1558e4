#!/usr/bin/env python3
"""rostest node: with evaluation:=true the host offers the ground truth, and it is true."""

import unittest

import numpy as np
import rospy
import rostest
import yaml

from euroc_c2_msgs.srv import StartSimulator, StopSimulator
from euroc_sim.scenes import SceneLibrary
from euroc_sim.srv import GetWorldState

SEL = "/euroc_c2_task_selector"


class SimEvalTest(unittest.TestCase):
    def test_world_state(self):
        rospy.init_node("sim_eval_check")
        rospy.wait_for_service(f"{SEL}/start_simulator", timeout=60)
        start = rospy.ServiceProxy(f"{SEL}/start_simulator", StartSimulator)
        self.assertEqual(start(user_id="t", scene_name="task4_v1_1").error_message, "")
        rospy.wait_for_service("/euroc_sim_eval/world_state", timeout=30)
        state = yaml.safe_load(
            rospy.ServiceProxy("/euroc_sim_eval/world_state", GetWorldState)().world_state_yaml
        )
        scene = SceneLibrary().load("task4_v1_1")
        self.assertEqual(set(state["obstacles"]), set(scene.internal["obstacles"]))
        for name, obj in state["objects"].items():
            true = np.array(scene.start_pose(name)[:3])
            self.assertLess(np.linalg.norm(np.array(obj["pose"][:3]) - true), 0.01, name)
        for frame in ("tcp", "lwr_base", "scene_rgb_cam", "tcp_depth_cam"):
            self.assertIn(frame, state["robot"]["frames"])
        self.assertTrue(state["calibration_errors"], "task 4 holds the world off")
        rospy.ServiceProxy(f"{SEL}/stop_simulator", StopSimulator)()


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "sim_eval", SimEvalTest)
