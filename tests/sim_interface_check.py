#!/usr/bin/env python3
"""rostest node: the challenge host's interface (part 1), good and bad requests.

Starts task1_v1 through the task selector, calls every service of part 1 with good
and with malformed requests, checks that the node survives each, saves the log and
stops the scene.
"""

import json
import math
import os
import threading
import unittest

import rospy
import rostest
import yaml
from check_common import ARM, IFACE, proxy
from geometry_msgs.msg import PoseStamped

from euroc_c2_msgs.msg import CartesianLimits, Configuration, Limits, Telemetry
from euroc_c2_msgs.srv import (
    GetForwardKinematics,
    GetTimingAlongJointPath,
    ListScenes,
    MoveAlongJointPath,
    SaveLog,
    SearchIkSolution,
    StartSimulator,
    StopSimulator,
)

SEL = "/euroc_c2_task_selector"
JOINTS = ["axis_x", "axis_y", *ARM, "gripper", "cam_pan", "cam_tilt"]
INTERNAL_WORDS = ("start_pose", "obstacles", "noise", "calibration_errors", "range")


class SimInterfaceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_interface_check")
        cls.list_scenes = proxy(f"{SEL}/list_scenes", ListScenes)
        cls.start = proxy(f"{SEL}/start_simulator", StartSimulator)
        cls.stop = proxy(f"{SEL}/stop_simulator", StopSimulator)

    def wait_telemetry(self):
        return rospy.wait_for_message(f"{IFACE}/telemetry", Telemetry, timeout=30)

    def move(self, joints, points, limits=()):
        return self.move_srv(
            joint_names=joints,
            path=[Configuration(q=list(p)) for p in points],
            joint_limits=list(limits),
            tcp_limits=CartesianLimits(),
        )

    def test_interface(self):
        scenes = self.list_scenes().scenes
        names = {s.name for s in scenes}
        self.assertEqual(len(names), 30, sorted(names))
        for s in scenes:
            for word in INTERNAL_WORDS:
                self.assertNotIn(word, s.description_yaml, f"{s.name} leaks {word}")

        self.assertIn("task9", self.start(user_id="t", scene_name="task9_v1").error_message)
        self.assertNotEqual(self.stop().error_message, "", "stop without a scene must fail")

        resp = self.start(user_id="test", scene_name="task1_v1")
        self.assertEqual(resp.error_message, "")
        public = yaml.safe_load(resp.description_yaml)
        self.assertIn("objects", public)
        self.assertIn("running", self.start(user_id="t", scene_name="task1_v2").error_message)

        self.move_srv = proxy(f"{IFACE}/move_along_joint_path", MoveAlongJointPath)
        timing = proxy(f"{IFACE}/get_timing_along_joint_path", GetTimingAlongJointPath)
        fk = proxy(f"{IFACE}/get_forward_kinematics", GetForwardKinematics)
        ik = proxy(f"{IFACE}/search_ik_solution", SearchIkSolution)
        save = proxy(f"{IFACE}/save_log", SaveLog)

        tel = self.wait_telemetry()
        self.assertEqual(list(tel.joint_names), JOINTS)
        for field in ("position", "torque", "external_torque"):
            self.assertEqual(len(getattr(tel.measured, field)), 12)
        tcp = rospy.wait_for_message(f"{IFACE}/lwr_base_to_tcp", PoseStamped, timeout=10)
        self.assertEqual(tcp.header.frame_id, "lwr_base")

        # forward kinematics and IK
        q = [0.1, 0.6, -0.2, -1.2, 0.1, 0.9, 0.3]
        pose = fk(configuration=Configuration(q=q))
        self.assertEqual(pose.error_message, "")
        self.assertIn("7", fk(configuration=Configuration(q=q[:6])).error_message)
        self.assertNotEqual(fk(configuration=Configuration(q=[math.nan] * 7)).error_message, "")
        sol = ik(
            start=Configuration(q=[0.0, 0.5, 0.0, -1.0, 0.0, 0.8, 0.0]), tcp_frame=pose.ee_frame
        )
        self.assertEqual(sol.error_message, "")
        back = fk(configuration=sol.solution).ee_frame
        self.assertAlmostEqual(back.position.x, pose.ee_frame.position.x, places=4)
        self.assertAlmostEqual(back.position.z, pose.ee_frame.position.z, places=4)
        far = pose.ee_frame
        far.position.x = 5.0
        self.assertNotEqual(ik(start=Configuration(q=q), tcp_frame=far).error_message, "")

        # bad motion requests: each refused, the node keeps serving
        home = list(tel.measured.position[2:9])
        target = [0.2, 0.4, 0.0, -1.0, 0.0, 0.8, 0.0]
        bad = [
            (["lwr_joint_9"], [[0.0]]),
            (["lwr_joint_1", "lwr_joint_1"], [[0.0, 0.1]]),
            (ARM, [target[:6]]),
            (ARM, [[math.nan] * 7]),
            (ARM, [[4.0, 0, 0, 0, 0, 0, 0]]),
            (["axis_x"], [[0.3]]),  # task 1: the axes are locked
            (ARM, []),
        ]
        for joints, points in bad:
            r = self.move(joints, points)
            self.assertNotEqual(r.error_message, "", f"accepted {joints} {points}")
        too_fast = [Limits(max_velocity=10.0, max_acceleration=1.0)] * 7
        self.assertIn("exceeds", self.move(ARM, [target], too_fast).error_message)

        # timing, then the same motion
        t = timing(
            joint_names=ARM,
            start_pose=Configuration(q=home),
            path=[Configuration(q=target), Configuration(q=home), Configuration(q=target)],
            joint_limits=[],
            tcp_limits=CartesianLimits(),
        )
        self.assertEqual(t.error_message, "")
        secs = [x.to_sec() for x in t.time_at_via_point]
        self.assertEqual(len(secs), 3)
        self.assertTrue(0 < secs[0] < secs[1] < secs[2], secs)

        # a second call while a path runs is refused
        results = {}
        runner = threading.Thread(
            target=lambda: results.update(r=self.move(ARM, [target, home, target]))
        )
        runner.start()
        rospy.sleep(0.3)
        self.assertIn("already", self.move(ARM, [home]).error_message)
        runner.join(60)
        self.assertEqual(results["r"].error_message, "")
        self.assertIn("path finished", results["r"].stop_reason)
        tel = self.wait_telemetry()
        for a, b in zip(tel.measured.position[2:9], target, strict=True):
            self.assertAlmostEqual(a, b, delta=0.01)
        self.assertIn("already at target", self.move(ARM, [target]).stop_reason)

        # gripper and pan-tilt
        self.assertIn("path finished", self.move(["gripper"], [[0.02]]).stop_reason)
        self.assertAlmostEqual(self.wait_telemetry().measured.position[9], 0.02, delta=0.002)
        self.assertIn("path finished", self.move(["cam_pan", "cam_tilt"], [[0.3, 0.5]]).stop_reason)

        # the log: once; afterwards motions are refused
        self.assertEqual(save().error_message, "")
        self.assertNotEqual(save().error_message, "")
        self.assertIn("log", self.move(ARM, [home]).error_message)
        log_dir = rospy.get_param(f"{SEL}/log_dir")
        logs = [f for f in os.listdir(log_dir) if f.endswith(".json")]
        self.assertTrue(logs, log_dir)
        with open(os.path.join(log_dir, logs[0])) as f:
            log = json.load(f)
        self.assertEqual(log["scene"], "task1_v1")
        self.assertEqual(log["score"]["objects_total"], 3)
        self.assertGreaterEqual(len(log["refused_requests"]), len(bad))

        self.assertEqual(self.stop().error_message, "")
        with self.assertRaises(rospy.ROSException):
            rospy.wait_for_service(f"{IFACE}/save_log", timeout=3)


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "sim_interface", SimInterfaceTest)
