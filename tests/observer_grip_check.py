#!/usr/bin/env python3
"""rostest node: the observer and grasping in the simulator on task1_v1.

For the cube, the cylinder and the handle (true poses read from the scene file, which
only a test may do): grasps from /euroc_grasping/compute_grasps, the arm driven with
the interface's search_ik_solution + move_along_joint_path (approach from above, close,
lift); then the observer's grip check must say GRIPPED (the cube's mass within 20 % of
its shapes x density), opening the gripper while transporting must give LOST on
/euroc_observer/grip, and closing on nothing must give EMPTY. Then: driven down into the
table with the approach conditions armed, the motion stops by a condition whose event
(with its meaning) reaches a listener on /euroc_observer/events; and stop_now halts a
running motion, after which the next motion runs normally.
"""

import math
import threading
import unittest

import numpy as np
import rospy
import rostest
from check_common import ARM, IFACE, SLOW, proxy
from geometry_msgs.msg import Pose
from std_msgs.msg import String

from euroc_c2_msgs.msg import CartesianLimits, Configuration, Limits, Telemetry
from euroc_c2_msgs.srv import MoveAlongJointPath, SearchIkSolution
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_description.poses import invert_transform, msg_to_matrix, pose_to_matrix, to_pose_msg
from euroc_msgs.msg import GripState, ObjectPose, ObserverEvent
from euroc_msgs.srv import (
    ArmStopConditions,
    CheckGrip,
    ComputeGrasps,
    GetObserverState,
    ReleaseObject,
    StopNow,
)
from euroc_sim.scenes import SceneLibrary

OBS = "/euroc_observer"
SCENE = "task1_v1"


class ObserverGripTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("observer_grip_check")
        text = rospy.wait_for_message("/euroc/description", String, timeout=120).data
        cls.d = TaskDescription.from_yaml(text)
        cls.model = build_model(cls.d)
        cls.scene = SceneLibrary().load(SCENE)  # ground truth: the test only
        cls.move_srv = proxy(f"{IFACE}/move_along_joint_path", MoveAlongJointPath)
        cls.ik = proxy(f"{IFACE}/search_ik_solution", SearchIkSolution)
        cls.grasps = proxy("/euroc_grasping/compute_grasps", ComputeGrasps)
        cls.arm = proxy(f"{OBS}/arm_stop_conditions", ArmStopConditions)
        cls.stop_now = proxy(f"{OBS}/stop_now", StopNow)
        cls.check = proxy(f"{OBS}/check_grip", CheckGrip)
        cls.release = proxy(f"{OBS}/release_object", ReleaseObject)
        cls.state = proxy(f"{OBS}/get_state", GetObserverState)
        cls.events, cls.grips = [], []
        cls.lock = threading.Lock()
        rospy.Subscriber("/euroc_observer/events", ObserverEvent, cls._on_event)
        rospy.Subscriber("/euroc_observer/grip", GripState, cls._on_grip)

    @classmethod
    def _on_event(cls, msg):
        with cls.lock:
            cls.events.append(msg)

    @classmethod
    def _on_grip(cls, msg):
        with cls.lock:
            cls.grips.append(msg)

    # ---------------------------------------------------------------- helpers
    def q12(self):
        t = rospy.wait_for_message(f"{IFACE}/telemetry", Telemetry, timeout=30)
        return np.asarray(t.measured.position, float), t

    def move(self, joints, q, limits=()):
        r = self.move_srv(
            joint_names=joints,
            path=[Configuration(q=[float(v) for v in q])],
            joint_limits=list(limits),
            tcp_limits=CartesianLimits(),
        )
        self.assertEqual(r.error_message, "", r.error_message)
        return r.stop_reason

    def gripper(self, width):
        return self.move(["gripper"], [width])

    def ik_to(self, T_world_tcp, start7):
        q, _ = self.q12()
        T_base = self.model.forward(q)["lwr_base"]
        T = invert_transform(T_base) @ T_world_tcp
        lim = np.array([robot.POSITION_LIMITS[j][1] for j in robot.ARM_JOINTS]) - 1e-6
        start = np.clip(np.asarray(start7, float), -lim, lim)  # measured may pass a limit
        r = self.ik(
            start=Configuration(q=[float(v) for v in start]), tcp_frame=to_pose_msg(T, Pose)
        )
        self.assertEqual(r.error_message, "", f"IK: {r.error_message}")
        return list(r.solution.q)

    def arm_phase(self, phase, level=0):
        r = self.arm(phase=phase, relaxation_level=level)
        self.assertEqual(r.error_message, "", r.error_message)
        self.assertFalse(r.abort_recommended)
        return r

    def true_pose(self, name):
        return pose_to_matrix(self.scene.internal["objects"][name]["start_pose"])

    def wait_grip(self, state, timeout=5.0):
        deadline = rospy.get_time() + timeout
        while rospy.get_time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if self.grips and self.grips[-1].state == state:
                    return self.grips[-1]
            rospy.sleep(0.02)
        return None

    def pick(self, name):
        T = self.true_pose(name)
        op = ObjectPose(name=name, status=ObjectPose.FOUND, fitness=1.0)
        op.pose.header.frame_id = "world"
        op.pose.pose = to_pose_msg(T, Pose)
        r = self.grasps(object_name=name, object_pose=op, target="", max_grasps=3)
        self.assertEqual(r.error_message, "", r.error_message)
        self.assertTrue(r.grasps, f"no grasp for {name}: {[d.reason for d in r.dropped][:20]}")
        g = r.grasps[0]
        rospy.loginfo(
            "%s: grasp %s (%s), width %.4f, close %.4f",
            name,
            g.label,
            g.family,
            g.object_width,
            g.close_width,
        )
        self.arm_phase("free_motion")
        self.gripper(g.open_width)
        q, _ = self.q12()
        q_pre = self.ik_to(msg_to_matrix(g.pre_grasp), q[2:9])
        self.assertIn("path finished", self.move(ARM, q_pre))
        self.arm_phase("approach")
        q_grasp = self.ik_to(msg_to_matrix(g.grasp), q_pre)
        self.assertIn("path finished", self.move(ARM, q_grasp, SLOW))
        self.arm_phase("grasp")
        self.gripper(g.close_width)
        q_up = self.ik_to(msg_to_matrix(g.retreat), q_grasp)
        self.assertIn("path finished", self.move(ARM, q_up, SLOW))
        rospy.sleep(0.3)
        return g

    # ---------------------------------------------------------------- the test
    def test_grip_check_stop_condition_and_stop_now(self):
        for name in ("red_cube", "green_cylinder", "blue_handle"):
            g = self.pick(name)
            r = self.check(object_name=name, object_in_tcp=g.object_in_tcp, samples=0)
            self.assertEqual(r.error_message, "", r.error_message)
            rospy.loginfo(
                "%s: check -> %d, %.3f kg (true %.3f): %s",
                name,
                r.state,
                r.estimated_mass,
                r.expected_mass,
                r.reason,
            )
            self.assertEqual(r.state, GripState.GRIPPED, f"{name}: {r.reason}")
            if name == "red_cube":
                true_mass = sum(s.mass for s in self.d.objects[name].shapes)
                self.assertLess(
                    abs(r.estimated_mass - true_mass),
                    0.2 * true_mass,
                    f"estimated {r.estimated_mass:.3f} kg, true {true_mass:.3f} kg",
                )
            got = self.wait_grip(GripState.GRIPPED)
            self.assertIsNotNone(got)
            self.assertEqual(got.object_name, name)
            self.assertEqual(self.state().grip.state, GripState.GRIPPED)
            # carried, then dropped: LOST
            self.arm_phase("transport")
            self.gripper(0.07)
            lost = self.wait_grip(GripState.LOST, timeout=5.0)
            self.assertIsNotNone(lost, f"{name}: no LOST after dropping it")
            self.assertEqual(lost.object_name, name)
            # closed on nothing: EMPTY
            self.gripper(0.0)
            r = self.check(object_name=name, object_in_tcp=g.object_in_tcp, samples=0)
            self.assertEqual(r.state, GripState.EMPTY, f"{name}: {r.reason}")
            self.assertEqual(self.release().error_message, "")
            self.assertIsNotNone(self.wait_grip(GripState.EMPTY))

        # stop a long slow motion now
        self.arm_phase("free_motion")
        q, _ = self.q12()
        down = np.diag([1.0, -1.0, -1.0])
        above = np.eye(4)
        above[:3, :3] = down
        above[:3, 3] = (0.55, 0.02, 0.12)
        self.assertIn("path finished", self.move(ARM, self.ik_to(above, q[2:9])))
        q0 = self.q12()[0][2:9]
        target = list(q0)
        target[0] += 1.2
        result = {}
        crawl = [Limits(max_velocity=0.2, max_acceleration=1.0)] * 7
        worker = threading.Thread(target=lambda: result.update(r=self.move(ARM, target, crawl)))
        t0 = rospy.get_time()
        worker.start()
        rospy.sleep(1.0)
        with self.lock:
            n_before = len(self.events)
        self.assertEqual(self.stop_now(reason="test wants it").error_message, "")
        worker.join(30.0)
        self.assertFalse(worker.is_alive())
        self.assertIn("stop_condition", result["r"])
        q_now = self.q12()[0][2:9]
        self.assertGreater(abs(target[0] - q_now[0]), 0.3, "the motion was not halted")
        self.assertLess(rospy.get_time() - t0, 6.0)
        with self.lock:
            stops = [e for e in self.events[n_before:] if e.phase == "stop_now"]
        self.assertTrue(stops and "test wants it" in stops[0].meaning)
        # the armed phase is back: the next motion runs to its end
        self.assertEqual(self.state().armed_phase, "free_motion")
        self.assertIn("path finished", self.move(ARM, q0))
        # driven down into the table with the approach conditions armed
        self.arm_phase("free_motion")
        self.assertIn("path finished", self.move(ARM, self.ik_to(above, self.q12()[0][2:9])))
        into = above.copy()
        into[2, 3] = -0.04
        q_into = self.ik_to(into, self.q12()[0][2:9])
        armed = self.arm_phase("approach")
        with self.lock:
            n_before = len(self.events)
        reason = self.move(ARM, q_into, SLOW)
        self.assertIn("stop_condition", reason)
        index = int(reason.split("stop_condition")[1].split()[0])
        self.assertLess(index, len(armed.armed))
        rospy.loginfo("armed: %s", armed.armed)
        deadline = rospy.get_time() + 3.0
        event = None
        while event is None and rospy.get_time() < deadline:
            with self.lock:
                for e in self.events[n_before:]:
                    if e.condition_index == index:
                        event = e
            rospy.sleep(0.02)
        self.assertIsNotNone(event, f"no event for {reason}")
        self.assertEqual(event.phase, "approach")
        self.assertTrue(event.meaning)
        rospy.loginfo(
            "table contact: %s -> %s (value %.2f, threshold %.2f)",
            reason,
            event.meaning,
            event.value,
            event.threshold,
        )

        # out of the contact: the joints that press are not watched, the others at 90 %
        self.arm_phase("free_motion")
        self.assertIn("path finished", self.move(ARM, self.ik_to(above, self.q12()[0][2:9]), SLOW))
        self.assertTrue(math.isfinite(event.value))


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "observer_grip", ObserverGripTest)
