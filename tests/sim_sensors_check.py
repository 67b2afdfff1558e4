#!/usr/bin/env python3
"""rostest node: the challenge host's sensors and actuators (cameras, forces, stops, servo,
conveyor, evaluation service), with good and bad requests; the node survives each.
sim_interface_check.py covers the rest of the interface."""

import math
import threading
import unittest

import numpy as np
import rospy
import rostest
from check_common import ARM, IFACE, proxy
from geometry_msgs.msg import Vector3
from sensor_msgs.msg import CameraInfo, Image

from euroc_c2_msgs.msg import CartesianLimits, Configuration, StopCondition
from euroc_c2_msgs.srv import (
    EnableServoMode,
    GetEstimatedExternalForce,
    MoveAlongJointPath,
    RequestNextObject,
    SetObjectLoad,
    SetSensorUpdateDivisor,
    SetServoTarget,
    SetStopConditions,
    StartSimulator,
    StopSimulator,
)

SEL = "/euroc_c2_task_selector"
STREAMS = ("scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam")


class SimSensorsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_sensors_check")
        cls.start = proxy(f"{SEL}/start_simulator", StartSimulator)
        cls.stop = proxy(f"{SEL}/stop_simulator", StopSimulator)

    def services(self):
        self.move_srv = proxy(f"{IFACE}/move_along_joint_path", MoveAlongJointPath)
        self.stops = proxy(f"{IFACE}/set_stop_conditions", SetStopConditions)
        self.force = proxy(f"{IFACE}/get_estimated_external_force", GetEstimatedExternalForce)
        self.load = proxy(f"{IFACE}/set_object_load", SetObjectLoad)
        self.servo = proxy(f"{IFACE}/enable_servo_mode", EnableServoMode)
        self.servo_target = proxy(f"{IFACE}/set_servo_target", SetServoTarget)
        self.divisor = proxy(f"{IFACE}/set_sensor_update_divisor", SetSensorUpdateDivisor)
        self.next_object = proxy(f"{IFACE}/request_next_object", RequestNextObject)

    def move(self, joints, points):
        return self.move_srv(
            joint_names=joints,
            path=[Configuration(q=list(p)) for p in points],
            joint_limits=[],
            tcp_limits=CartesianLimits(),
        )

    def test_sensors_forces_stops_servo_and_conveyor(self):
        self.assertEqual(self.start(user_id="t", scene_name="task1_v1").error_message, "")
        self.services()

        # one image of each stream, with its CameraInfo, in the optical frame
        self.assertEqual(
            self.divisor(sensor_name="scene_rgb_cam", update_divisor=3).error_message, ""
        )
        self.assertNotEqual(
            self.divisor(sensor_name="nose_cam", update_divisor=1).error_message, ""
        )
        self.assertNotEqual(
            self.divisor(sensor_name="tcp_rgb_cam", update_divisor=0).error_message, ""
        )
        for name in STREAMS:
            info = rospy.wait_for_message(f"{IFACE}/cameras/{name}/camera_info", CameraInfo, 30)
            img = rospy.wait_for_message(f"{IFACE}/cameras/{name}", Image, timeout=60)
            self.assertEqual(img.header.frame_id, f"{name}_optical")
            self.assertEqual((img.width, img.height), (info.width, info.height))
            self.assertEqual(img.encoding, "32FC1" if "depth" in name else "rgb8")
            if "depth" in name:
                depth = np.frombuffer(img.data, dtype="<f4")
                self.assertTrue(np.isfinite(depth).any() or name.startswith("tcp"), name)
            self.assertGreater(info.K[0], 100.0)

        # external force: the free arm at rest reads little
        f = self.force()
        self.assertEqual(f.error_message, "")
        self.assertLess(math.hypot(f.external_force.force.x, f.external_force.force.z), 2.0)

        # object load: validated
        self.assertEqual(
            self.load(mass=0.2, center_of_gravity=Vector3(0, 0, 0.02)).error_message, ""
        )
        self.assertNotEqual(self.load(mass=-1.0, center_of_gravity=Vector3()).error_message, "")
        self.assertNotEqual(
            self.load(mass=0.1, center_of_gravity=Vector3(math.nan, 0, 0)).error_message, ""
        )
        self.assertEqual(self.load(mass=0.0, center_of_gravity=Vector3()).error_message, "")

        # stop conditions: bad ones refused; one that holds at once cancels a running path
        bad = [
            StopCondition(condition_type="magic", condition_operator=">", threshold=1.0),
            StopCondition(
                condition_type="joint_ext_torque_threshold",
                joint_name="axis_x",
                condition_operator=">",
                threshold=1.0,
            ),
            StopCondition(
                condition_type="tool_force_threshold", condition_operator="~", threshold=1.0
            ),
            StopCondition(
                condition_type="tool_force_threshold", condition_operator=">", threshold=math.nan
            ),
        ]
        for c in bad:
            self.assertNotEqual(self.stops(conditions=[c]).error_message, "", str(c))
        target = [0.8, 0.6, 0.0, -1.0, 0.0, 0.8, 0.0]
        result = {}
        runner = threading.Thread(target=lambda: result.update(r=self.move(ARM, [target, [0] * 7])))
        runner.start()
        rospy.sleep(0.5)
        always = StopCondition(
            condition_type="joint_ext_torque_threshold",
            joint_name="lwr_joint_2",
            condition_operator="|>",
            threshold=0.0,
        )
        harmless = StopCondition(
            condition_type="tool_force_threshold", condition_operator="|>", threshold=1e6
        )
        self.assertEqual(self.stops(conditions=[harmless, always]).error_message, "")
        runner.join(60)
        self.assertEqual(result["r"].stop_reason, "stop_condition 1")
        self.assertEqual(self.stops(conditions=[]).error_message, "")
        self.assertIn("path finished", self.move(ARM, [[0] * 7]).stop_reason)

        # servo mode
        self.assertNotEqual(
            self.servo_target(
                joint_names=["lwr_joint_1"], target=Configuration(q=[0.2])
            ).error_message,
            "",
        )
        self.assertEqual(self.servo(servo_mode_active=True).error_message, "")
        self.assertIn("servo", self.move(ARM, [target]).error_message)
        self.assertNotEqual(
            self.servo_target(
                joint_names=["lwr_joint_1"], target=Configuration(q=[9.0])
            ).error_message,
            "",
        )
        self.assertEqual(
            self.servo_target(
                joint_names=["lwr_joint_1"], target=Configuration(q=[0.2])
            ).error_message,
            "",
        )
        rospy.sleep(2.0)
        self.assertEqual(self.servo(servo_mode_active=False).error_message, "")
        self.assertIn("path finished", self.move(["lwr_joint_1"], [[0.0]]).stop_reason)

        # no conveyor in task 1; no ground truth without evaluation:=true
        self.assertIn("conveyor", self.next_object().error_message)
        with self.assertRaises(rospy.ROSException):
            rospy.wait_for_service("/euroc_sim_eval/world_state", timeout=1)
        self.assertEqual(self.stop().error_message, "")

        # the conveyor: the next object drops on request, until n_objects
        self.assertEqual(self.start(user_id="t", scene_name="task6_v1").error_message, "")
        self.services()
        dropped = 1
        for _ in range(9):
            self.assertEqual(self.next_object().error_message, "")
            dropped += 1
        self.assertEqual(dropped, 10)
        self.assertIn("all 10", self.next_object().error_message)
        self.assertEqual(self.stop().error_message, "")


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "sim_sensors", SimSensorsTest)
