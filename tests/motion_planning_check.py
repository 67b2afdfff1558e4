#!/usr/bin/env python3
"""rostest node: euroc_motion plans and executes a move around an obstacle.

Starts task4_v1_2, publishes its public description on /euroc/description and, in place
of vision, a VoxelGrid built from the scene file's true obstacles and objects (a test may
read scene files; the framework never does) on /euroc_vision/voxels, both latched. Then:
the IK service against the host's get_forward_kinematics, a batch reachability check, a
move to a TCP pose behind the block, a straight line up; the host's log must hold no
collision.
"""

import json
import os
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from check_common import IFACE, proxy
from geometry_msgs.msg import Point, Pose, PoseStamped
from std_msgs.msg import Header, String

from euroc_c2_msgs.msg import Configuration
from euroc_c2_msgs.srv import GetForwardKinematics, SaveLog, StartSimulator, StopSimulator
from euroc_common.conversions import numpy_to_voxelgrid
from euroc_description.poses import matrix_to_position_quaternion, pose_to_matrix
from euroc_motion.maps import boxes_of_shapes, grid_from_boxes
from euroc_msgs.msg import (
    MoveLinearAction,
    MoveLinearGoal,
    MoveToPoseAction,
    MoveToPoseGoal,
    MoveToPoseResult,
    VoxelGrid,
)
from euroc_msgs.srv import CheckReachability, ComputeIK
from euroc_sim.scenes import SceneLibrary

SEL = "/euroc_c2_task_selector"
NODE = "/euroc_motion"
SCENE = "task4_v1_2"


def pose_msg(T):
    p, q = matrix_to_position_quaternion(T)
    m = Pose()
    m.position.x, m.position.y, m.position.z = (float(v) for v in p)
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = (float(v) for v in q)
    return m


def known_boxes(scene):
    boxes = []
    for o in (scene.internal.get("obstacles") or {}).values():
        T = pose_to_matrix(o["start_pose"])
        for s in o["shape"]:
            boxes.append((T @ pose_to_matrix(s.get("pose", [0.0] * 6)), np.asarray(s["size"])))
    for name, obj in scene.description.objects.items():
        start = scene.internal["objects"][name]["start_pose"]
        boxes += boxes_of_shapes(obj.shapes, pose_to_matrix(start))
    return boxes


class MotionPlanningTest(unittest.TestCase):
    def test_plan_and_execute_around_the_block(self):
        rospy.init_node("motion_planning_check")
        scene = SceneLibrary().load(SCENE)
        resp = proxy(f"{SEL}/start_simulator", StartSimulator)(user_id="t", scene_name=SCENE)
        self.assertEqual(resp.error_message, "")
        desc_pub = rospy.Publisher("/euroc/description", String, queue_size=1, latch=True)
        desc_pub.publish(String(data=resp.description_yaml))
        grid, origin, res = grid_from_boxes(known_boxes(scene), resolution=0.02)
        vox_pub = rospy.Publisher("/euroc_vision/voxels", VoxelGrid, queue_size=1, latch=True)
        header = Header(frame_id="world", stamp=rospy.Time.now())
        vox_pub.publish(numpy_to_voxelgrid(grid, origin, res, header, VoxelGrid))

        # IK service agrees with the host's forward kinematics
        fk = proxy(f"{IFACE}/get_forward_kinematics", GetForwardKinematics)
        ik = proxy(f"{NODE}/compute_ik", ComputeIK)
        q7 = [0.2, 0.6, -0.1, -1.1, 0.1, 1.0, 0.3]
        ee = fk(configuration=Configuration(q=q7)).ee_frame
        target = PoseStamped(header=Header(frame_id="lwr_base"), pose=ee)
        for _ in range(50):  # wait for the node to have description + telemetry + map
            r = ik(target=target, group="arm", seed=[], n_solutions=2, check_collision=False)
            if not r.error_message:
                break
            rospy.sleep(0.2)
        self.assertEqual(r.error_message, "")
        self.assertGreaterEqual(r.n_solutions, 1)
        q = np.array(r.solutions[:9])
        back = fk(configuration=Configuration(q=list(q[2:]))).ee_frame
        err = np.linalg.norm(
            [
                back.position.x - ee.position.x,
                back.position.y - ee.position.y,
                back.position.z - ee.position.z,
            ]
        )
        self.assertLess(err, 1e-4)  # 0.1 mm
        bad = ik(target=target, group="legs", seed=[], n_solutions=1, check_collision=False)
        self.assertNotEqual(bad.error_message, "")

        down = np.diag([1.0, -1.0, -1.0])
        goal_T = np.eye(4)
        goal_T[:3, :3] = down
        goal_T[:3, 3] = [-0.3, 0.7, 0.1]
        inside = goal_T.copy()
        inside[:3, 3] = [-0.25, 0.35, 0.3]  # within the block
        reach = proxy(f"{NODE}/check_reachability", CheckReachability)(
            header=Header(frame_id="world"),
            poses=[pose_msg(goal_T), pose_msg(inside)],
            group="all",
            seed=[],
            allowed_touch_min=Point(),
            allowed_touch_max=Point(),
        )
        self.assertEqual(reach.error_message, "")
        self.assertEqual(list(reach.reachable), [True, False], list(reach.reasons))
        self.assertIn("collides", reach.reasons[1])
        self.assertEqual(len(reach.solutions), 18)
        # one batch: a far pose is rejected without IK; bad requests answer in error_message
        far = goal_T.copy()
        far[:3, 3] = [0.0, 0.0, 2.5]
        check = proxy(f"{NODE}/check_reachability", CheckReachability)
        r = check(header=Header(frame_id="world"), poses=[pose_msg(far), pose_msg(goal_T)])
        self.assertEqual(r.error_message, "")
        self.assertEqual(list(r.reachable), [False, True], list(r.reasons))
        self.assertIn("reach", r.reasons[0])
        nan = pose_msg(goal_T)
        nan.position.x = float("nan")
        for bad in (
            dict(poses=[nan]),
            dict(poses=[pose_msg(goal_T)], group="legs"),
            dict(poses=[pose_msg(goal_T)], seed=[0.0] * 3),
            dict(poses=[pose_msg(goal_T)], header=Header(frame_id="moon")),
        ):
            r = check(**bad)
            self.assertNotEqual(r.error_message, "", bad)

        client = actionlib.SimpleActionClient(f"{NODE}/move_to_pose", MoveToPoseAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30)))
        # the server's first feedback (planning) goes out at once: the feedback topic must
        # be connected before the goal, which wait_for_server does not wait for
        sub = client.action_client.feedback_sub
        deadline = time.monotonic() + 10.0
        while sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertGreater(sub.get_num_connections(), 0, "feedback topic not connected")
        feedback = []
        goal = MoveToPoseGoal(
            target=PoseStamped(header=Header(frame_id="world"), pose=pose_msg(goal_T)),
            group="all",
            planning_time=20.0,
            speed_scale=1.0,
        )
        client.send_goal(goal, feedback_cb=lambda f: feedback.append(f.phase))
        self.assertTrue(client.wait_for_result(rospy.Duration(150)))
        result = client.get_result()
        self.assertEqual(result.status, MoveToPoseResult.SUCCEEDED, result.message)
        self.assertIn("path finished", result.stop_reason)
        self.assertIn("planning", feedback)
        self.assertIn("executing", feedback)
        self.assertEqual(len(result.final_configuration), 9)

        line = actionlib.SimpleActionClient(f"{NODE}/move_linear", MoveLinearAction)
        self.assertTrue(line.wait_for_server(rospy.Duration(10)))
        up = goal_T.copy()
        up[2, 3] += 0.1
        line.send_goal(
            MoveLinearGoal(
                target=PoseStamped(header=Header(frame_id="world"), pose=pose_msg(up)),
                group="arm",
                speed_scale=0.5,
            )
        )
        self.assertTrue(line.wait_for_result(rospy.Duration(60)))
        lres = line.get_result()
        self.assertEqual(lres.status, MoveToPoseResult.SUCCEEDED, lres.message)
        self.assertIn("path finished", lres.stop_reason)

        self.assertEqual(proxy(f"{IFACE}/save_log", SaveLog)().error_message, "")
        log_dir = rospy.get_param(f"{SEL}/log_dir")
        with open(os.path.join(log_dir, "euroc_c2s1_task4_v1_2.json"), encoding="utf-8") as f:
            log = json.load(f)
        self.assertEqual(log["collisions"], [], log["collisions"])
        proxy(f"{SEL}/stop_simulator", StopSimulator)()


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "motion_planning_check", MotionPlanningTest)
