#!/usr/bin/env python3
"""rostest node (tests/common_ground.test): the robot as tf on task1_v1.

With the scene started by the scene starter (no calibration errors), checks that
/robot_description is set, /joint_states relays all 12 joints, the TCP in tf matches
the interface's lwr_base_to_tcp within 0.1 mm, every camera frame sits where the model
and the description put it, and the optical frames are rotated as the conventions say.
Not a pytest module: rostest runs it (it needs the launch file's nodes).
"""

import math
import sys
import unittest

import numpy as np

PKG = "euroc_tests"
TOL_POSITION = 1e-4  # m (0.1 mm)
TOL_ANGLE = 1e-4  # rad (0.1 mm at a lever of 1 m)
WAIT = 90.0  # wall seconds for the scene to come up
# Camera frame (x forward, y left, z up) -> optical frame (z forward, x right, y down):
# the optical axes expressed in the camera frame, as columns.
OPTICAL_ROTATION = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _angle(r_a, r_b):
    c = (np.trace(np.asarray(r_a).T @ np.asarray(r_b)) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, c)))


def _pose_msg_matrix(position, orientation):
    from euroc_common.conversions import quaternion_to_matrix

    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(orientation)
    t[:3, 3] = [position.x, position.y, position.z]
    return t


class CommonGround(unittest.TestCase):
    """The framework's common ground against the running simulator."""

    __test__ = False  # collected by rostest, not by pytest

    @classmethod
    def setUpClass(cls):
        import rospy
        import tf2_ros
        from std_msgs.msg import String

        from euroc_c2_msgs.msg import Telemetry
        from euroc_description.description import TaskDescription
        from euroc_description.model import RobotModel

        cls.rospy = rospy
        rospy.init_node("common_ground_check", anonymous=True)
        cls.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        try:
            text = rospy.wait_for_message("/euroc/description", String, timeout=WAIT).data
            cls.telemetry = rospy.wait_for_message(
                "/euroc_interface_node/telemetry", Telemetry, timeout=WAIT
            )
        except rospy.ROSException as err:
            raise AssertionError(f"the scene did not come up within {WAIT:g} s: {err}") from err
        cls.description = TaskDescription.from_yaml(text, "/euroc/description")
        cls.model = RobotModel.from_description(cls.description)

    # ------------------------------------------------------------------ helpers
    def lookup(self, parent, child, stamp=None, timeout=10.0):
        """T_parent_child (4x4) from tf at ``stamp`` (latest if None), bounded wait."""
        rospy = self.rospy
        when = rospy.Time(0) if stamp is None else stamp
        try:
            tf = self.buffer.lookup_transform(parent, child, when, rospy.Duration(timeout))
        except Exception as err:  # noqa: BLE001 - tf2's lookup, connectivity, extrapolation errors
            self.fail(f"tf {parent} -> {child} at {when.to_sec():.3f}: {err}")
        t = tf.transform
        return _pose_msg_matrix(t.translation, t.rotation)

    def assertPose(self, actual, expected, what):  # noqa: N802 - unittest's naming
        dist = float(np.linalg.norm(actual[:3, 3] - expected[:3, 3]))
        angle = _angle(actual[:3, :3], expected[:3, :3])
        self.rospy.loginfo("%s: %.2e m, %.2e rad", what, dist, angle)
        self.assertLess(dist, TOL_POSITION, f"{what}: position off by {dist * 1e3:.4f} mm")
        self.assertLess(angle, TOL_ANGLE, f"{what}: rotation off by {angle:.2e} rad")

    def joint_values(self, telemetry):
        return dict(zip(telemetry.joint_names, telemetry.measured.position, strict=True))

    # ------------------------------------------------------------------ tests
    def test_robot_description_is_set(self):
        from euroc_description.robot import FRAME_NAMES

        urdf = self.rospy.get_param("/robot_description", "")
        self.assertIn("<robot", urdf, "/robot_description is not a URDF")
        for frame in FRAME_NAMES:
            self.assertIn(f'<link name="{frame}"', urdf, f"link {frame} missing from the URDF")

    def test_joint_states_carry_all_twelve_joints(self):
        from sensor_msgs.msg import JointState

        from euroc_description.robot import JOINT_NAMES

        msg = self.rospy.wait_for_message("/joint_states", JointState, timeout=20.0)
        self.assertEqual(sorted(msg.name), sorted(JOINT_NAMES))
        self.assertEqual(len(msg.position), 12)
        self.assertEqual(len(msg.effort), 12)

    def test_tcp_matches_lwr_base_to_tcp(self):
        from geometry_msgs.msg import PoseStamped

        msg = self.rospy.wait_for_message(
            "/euroc_interface_node/lwr_base_to_tcp", PoseStamped, timeout=20.0
        )
        self.assertEqual(msg.header.frame_id.lstrip("/"), "lwr_base")
        interface = _pose_msg_matrix(msg.pose.position, msg.pose.orientation)
        tf_tcp = self.lookup("lwr_base", "tcp", msg.header.stamp)
        self.assertPose(tf_tcp, interface, "tf lwr_base -> tcp vs lwr_base_to_tcp")

    def test_tcp_and_gripper_frames_as_described(self):
        from euroc_description.poses import pose_to_matrix

        r = self.description.robot
        self.assertPose(
            self.lookup("gripper_base", "tcp"), pose_to_matrix(r.gripper_tcp), "gripper_tcp"
        )
        self.assertPose(
            self.lookup("lwr_link_7", "gripper_base"), pose_to_matrix(r.gripper_pose), "gripper"
        )
        self.assertPose(self.lookup("world", "axes_base"), pose_to_matrix(r.pose), "robot.pose")

    def test_camera_frames_match_the_model(self):
        from euroc_c2_msgs.msg import Telemetry
        from euroc_description.robot import CAMERA_NAMES

        tel = self.rospy.wait_for_message(
            "/euroc_interface_node/telemetry", Telemetry, timeout=20.0
        )
        expected = self.model.forward(self.joint_values(tel))
        for cam in CAMERA_NAMES:
            with self.subTest(camera=cam):
                actual = self.lookup("world", cam, tel.header.stamp)
                self.assertPose(actual, expected[cam], f"world -> {cam}")

    def test_camera_frames_as_described(self):
        from euroc_description.poses import pose_to_matrix
        from euroc_description.robot import CAMERA_MOUNTS

        for name, sensor in self.description.sensors.items():
            with self.subTest(camera=name):
                parent = sensor.relative_to or CAMERA_MOUNTS[name]
                actual = self.lookup(parent, name)
                self.assertPose(actual, pose_to_matrix(sensor.pose), f"{parent} -> {name}")

    def test_optical_frames_follow_the_convention(self):
        from euroc_description.robot import CAMERA_NAMES

        for cam in CAMERA_NAMES:
            with self.subTest(camera=cam):
                t = self.lookup(cam, f"{cam}_optical")
                self.assertLess(float(np.linalg.norm(t[:3, 3])), 1e-9, f"{cam}_optical moved")
                self.assertLess(
                    _angle(t[:3, :3], OPTICAL_ROTATION),
                    1e-6,
                    f"{cam}_optical is not z forward, x right, y down:\n{t[:3, :3]}",
                )


if __name__ == "__main__":
    import rostest

    rostest.rosrun(PKG, "common_ground", CommonGround, sys.argv)
