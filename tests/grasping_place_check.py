#!/usr/bin/env python3
"""rostest node: euroc_grasping on task1_v1 (kinematic reachability, no motion node).

Bad requests are answered with error_message; for each object with its target zone the
service returns ranked, reachable grasps whose place poses put the object's origin on the
zone centre; then the cube is picked and placed with the interface's IK (approach from
above) and the evaluation-only world state (tests may read it) shows it in its zone,
resting on the table.
"""

import unittest

import numpy as np
import rospy
import rostest
import yaml
from check_common import ARM, IFACE, SLOW, proxy
from geometry_msgs.msg import Pose
from std_msgs.msg import String

from euroc_c2_msgs.msg import CartesianLimits, Configuration, Telemetry
from euroc_c2_msgs.srv import MoveAlongJointPath, SearchIkSolution
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_description.poses import invert_transform, msg_to_matrix, pose_to_matrix, to_pose_msg
from euroc_msgs.msg import ObjectPose
from euroc_msgs.srv import ComputeGrasps
from euroc_sim.scenes import SceneLibrary
from euroc_sim.srv import GetWorldState

LIMITS = np.array([robot.POSITION_LIMITS[j][1] for j in robot.ARM_JOINTS]) - 1e-6


class GraspingPlaceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("grasping_place_check")
        cls.d = TaskDescription.from_yaml(
            rospy.wait_for_message("/euroc/description", String, timeout=120).data
        )
        cls.model = build_model(cls.d)
        cls.scene = SceneLibrary().load("task1_v1")
        cls.compute = proxy("/euroc_grasping/compute_grasps", ComputeGrasps)
        cls.move_srv = proxy(f"{IFACE}/move_along_joint_path", MoveAlongJointPath)
        cls.ik = proxy(f"{IFACE}/search_ik_solution", SearchIkSolution)
        cls.world = proxy("/euroc_sim_eval/world_state", GetWorldState)
        # the node may not have the description yet: wait until it answers otherwise
        deadline = rospy.get_time() + 60.0
        while rospy.get_time() < deadline:
            r = cls.compute(object_name="nope", object_pose=ObjectPose())
            if "no task description" not in r.error_message:
                break
            rospy.sleep(0.2)

    def object_pose(self, name, T=None):
        if T is None:
            T = pose_to_matrix(self.scene.internal["objects"][name]["start_pose"])
        op = ObjectPose(name=name, status=ObjectPose.FOUND, fitness=1.0)
        op.pose.header.frame_id = "world"
        op.pose.pose = to_pose_msg(T, Pose)
        return op

    def move(self, joints, q, limits=()):
        r = self.move_srv(
            joint_names=joints,
            path=[Configuration(q=[float(v) for v in q])],
            joint_limits=list(limits),
            tcp_limits=CartesianLimits(),
        )
        self.assertEqual(r.error_message, "")
        self.assertIn("path finished", r.stop_reason)

    def go(self, pose_msg, limits=()):
        t = rospy.wait_for_message(f"{IFACE}/telemetry", Telemetry, timeout=30)
        q = np.asarray(t.measured.position)
        T = invert_transform(self.model.forward(q)["lwr_base"]) @ msg_to_matrix(pose_msg)
        start = np.clip(q[2:9], -LIMITS, LIMITS)  # measured may sit a hair past a limit
        r = self.ik(start=Configuration(q=list(start)), tcp_frame=to_pose_msg(T, Pose))
        self.assertEqual(r.error_message, "")
        self.move(ARM, r.solution.q, limits)

    def test_bad_requests(self):
        op = self.object_pose("red_cube")
        self.assertIn(
            "unknown object", self.compute(object_name="nope", object_pose=op).error_message
        )
        self.assertIn(
            "unknown target",
            self.compute(object_name="red_cube", object_pose=op, target="x").error_message,
        )
        self.assertIn(
            "puzzle",
            self.compute(object_name="red_cube", object_pose=op, target="puzzle").error_message,
        )
        op.pose.header.frame_id = "tcp"
        self.assertIn("world", self.compute(object_name="red_cube", object_pose=op).error_message)
        op = self.object_pose("red_cube")
        op.pose.pose.orientation.w = float("nan")
        self.assertNotEqual(self.compute(object_name="red_cube", object_pose=op).error_message, "")

    def test_grasps_and_places_then_pick_and_place_the_cube(self):
        zones = {z.expected_object: (n, z) for n, z in self.d.target_zones.items()}
        for name in ("red_cube", "green_cylinder", "blue_handle"):
            zone_name, zone = zones[name]
            r = self.compute(
                object_name=name, object_pose=self.object_pose(name), target=zone_name, max_grasps=3
            )
            self.assertEqual(r.error_message, "")
            self.assertEqual(r.reachability_source, "kinematics")
            self.assertTrue(r.grasps, f"{name}: {sorted({d.reason for d in r.dropped})}")
            self.assertTrue(all(d.reason for d in r.dropped))
            scores = [g.score for g in r.grasps]
            self.assertEqual(scores, sorted(scores))
            for g in r.grasps:
                self.assertTrue(g.reachability_checked)
                self.assertTrue(g.places)
                for p in g.places:
                    xy = np.array([p.object_pose.position.x, p.object_pose.position.y])
                    self.assertLess(np.linalg.norm(xy - zone.target_position[:2]), 1e-6)
            rospy.loginfo(
                "%s: best %s (%s), %d dropped",
                name,
                r.grasps[0].label,
                r.grasps[0].family,
                len(r.dropped),
            )

        zone_name, zone = zones["red_cube"]
        r = self.compute(
            object_name="red_cube",
            object_pose=self.object_pose("red_cube"),
            target=zone_name,
            max_grasps=1,
        )
        g = r.grasps[0]
        p = g.places[0]
        self.move(["gripper"], [g.open_width])
        self.go(g.pre_grasp)
        self.go(g.grasp, SLOW)
        self.move(["gripper"], [g.close_width])
        self.go(g.retreat, SLOW)
        self.go(p.pre_place)
        self.go(p.place, SLOW)
        self.move(["gripper"], [g.open_width])
        self.go(p.retreat, SLOW)
        rospy.sleep(0.5)
        state = yaml.safe_load(self.world().world_state_yaml)
        cube = np.array(state["objects"]["red_cube"]["pose"][:3])
        rospy.loginfo("cube placed at %s (zone %s)", cube, zone.target_position)
        self.assertLess(np.linalg.norm(cube[:2] - zone.target_position[:2]), zone.max_distance)
        self.assertAlmostEqual(cube[2], 0.025, delta=0.005)


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "grasping_place", GraspingPlaceTest)
