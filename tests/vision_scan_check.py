#!/usr/bin/env python3
"""rostest node (tests/vision_scan.test): euroc_vision scans task1_v1 and finds its objects.

Three scene-camera views through the pan-tilt, then /euroc_vision/locate for each object of
the description; the truth comes from the evaluation-only service (tests may read it, the
vision node may not). Also: the latched map topics, and status answers to bad requests.
"""

import math
import unittest

import numpy as np
import rospy
import rostest
import yaml

PKG = "euroc_tests"
WAIT = 90.0  # wall seconds for the scene and the node to come up
TOL_POSITION = 0.008  # m, scene cameras at ~1.5 m with 1 cm depth noise
TOL_ANGLE = 5.0  # degrees, modulo the symmetries
VIEWS = ((0.0, 0.85), (0.4, 0.7), (-0.4, 0.7))


def _matrix(pose6=None, msg=None):
    from euroc_common.conversions import quaternion_to_matrix
    from euroc_description.poses import pose_to_matrix

    if pose6 is not None:
        return np.asarray(pose_to_matrix(list(pose6)), dtype=float)
    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(msg.orientation)
    t[:3, 3] = [msg.position.x, msg.position.y, msg.position.z]
    return t


class VisionScan(unittest.TestCase):
    __test__ = False  # run by rostest

    @classmethod
    def setUpClass(cls):
        from std_msgs.msg import String

        from euroc_c2_msgs.srv import MoveAlongJointPath
        from euroc_msgs.srv import LocateObject, VisionCapture
        from euroc_sim.srv import GetWorldState

        rospy.init_node("vision_scan_check")
        cls.description = yaml.safe_load(
            rospy.wait_for_message("/euroc/description", String, timeout=WAIT).data
        )
        for name in (
            "/euroc_vision/capture",
            "/euroc_vision/locate",
            "/euroc_sim_eval/world_state",
        ):
            rospy.wait_for_service(name, timeout=WAIT)
        cls.capture = rospy.ServiceProxy("/euroc_vision/capture", VisionCapture)
        cls.locate = rospy.ServiceProxy("/euroc_vision/locate", LocateObject)
        cls.truth = yaml.safe_load(
            rospy.ServiceProxy("/euroc_sim_eval/world_state", GetWorldState)().world_state_yaml
        )
        move = rospy.ServiceProxy("/euroc_interface_node/move_along_joint_path", MoveAlongJointPath)
        from euroc_c2_msgs.msg import CartesianLimits, Configuration

        rospy.sleep(2.0)  # tf from the relayed telemetry
        cls.captures = []
        for pan, tilt in VIEWS:
            r = move(
                joint_names=["cam_pan", "cam_tilt"],
                path=[Configuration(q=[pan, tilt])],
                joint_limits=[],
                tcp_limits=CartesianLimits(),
            )
            assert not r.error_message, r.error_message
            cls.captures.append(
                cls.capture(
                    sensor="scene", frames=0, update_map=True, clear_previous=False, timeout=0.0
                )
            )

    def test_captures_succeed(self):
        for r in self.captures:
            self.assertTrue(r.success, r.error_message)
            self.assertGreater(r.point_count, 100)

    def test_objects_found_within_tolerance(self):
        from euroc_common.conversions import nearest_equivalent

        names = sorted(self.description["objects"])
        self.assertEqual(len(names), 3)
        for name in names:
            r = self.locate(object_name=name, sensor="scene")
            self.assertEqual(r.error_message, "", name)
            self.assertEqual(r.object.status, r.object.FOUND, f"{name}: {r.message}")
            est = _matrix(msg=r.object.pose.pose)
            true = _matrix(pose6=self.truth["objects"][name]["pose"])
            err = np.linalg.norm(est[:3, 3] - true[:3, 3])
            self.assertLess(err, TOL_POSITION, f"{name}: {err * 1000:.1f} mm")
            disc = [[q.x, q.y, q.z, q.w] for q in r.object.discrete_symmetries]
            a = r.object.continuous_symmetry_axis
            _, angle = nearest_equivalent(est, true, disc, [a.x, a.y, a.z])
            self.assertLess(math.degrees(angle), TOL_ANGLE, name)
            self.assertEqual(r.object.pose.header.frame_id, "world")
            self.assertGreater(r.inlier_ratio, 0.6)

    def test_map_published(self):
        from euroc_common.conversions import voxelgrid_to_numpy
        from euroc_msgs.msg import Octomap, VoxelGrid

        grid, origin, res = voxelgrid_to_numpy(
            rospy.wait_for_message("/euroc_vision/voxels", VoxelGrid, timeout=20.0)
        )
        self.assertAlmostEqual(res, 0.01)
        octo = rospy.wait_for_message("/euroc_vision/octomap", Octomap, timeout=20.0)
        self.assertEqual(octo.id, "OcTree")
        self.assertGreater(len(octo.data), 1000)
        # The red cube's centre cell is occupied or its top is; the space 20 cm above is free.
        p = np.array(self.truth["objects"]["red_cube"]["pose"][:3])
        i = np.floor((p + [0, 0, 0.02] - origin) / res).astype(int)
        self.assertTrue(
            np.any(grid[i[0] - 1 : i[0] + 2, i[1] - 1 : i[1] + 2, i[2] : i[2] + 2] == 1)
        )
        j = np.floor((p + [0, 0, 0.2] - origin) / res).astype(int)
        self.assertEqual(grid[tuple(j)], 0)
        # Below the table top: occupied; far above the table out of view of the cameras: unknown.
        k = np.floor((np.array([0.3, 0.3, -0.02]) - origin) / res).astype(int)
        self.assertEqual(grid[tuple(k)], 1)

    def test_map_cells_for_rviz_are_the_occupied_cells_above_the_table(self):
        from visualization_msgs.msg import Marker, MarkerArray

        from euroc_common.conversions import voxelgrid_to_numpy
        from euroc_msgs.msg import VoxelGrid

        cells = rospy.wait_for_message("/euroc_vision/map_cells", MarkerArray, timeout=20.0)
        grid, origin, res = voxelgrid_to_numpy(
            rospy.wait_for_message("/euroc_vision/voxels", VoxelGrid, timeout=20.0)
        )
        (m,) = cells.markers
        self.assertEqual(m.type, Marker.CUBE_LIST)
        self.assertAlmostEqual(m.scale.x, res)
        pts = np.array([[q.x, q.y, q.z] for q in m.points])
        self.assertGreater(len(pts), 10)
        self.assertTrue(np.all(pts[:, 2] > 0.0))
        idx = np.floor((pts - origin) / res).astype(int)
        self.assertTrue(np.all(grid[idx[:, 0], idx[:, 1], idx[:, 2]] == 1))

    def test_a_sphere_left_out_hides_an_object_of_that_colour_and_no_other(self):
        from geometry_msgs.msg import Point

        x, y, z = self.truth["objects"]["red_cube"]["pose"][:3]
        out = self.locate(
            object_name="red_cube",
            sensor="scene",
            exclude_centres=[Point(x, y, z)],
            exclude_radii=[0.08],
        )
        self.assertEqual(out.error_message, "")
        self.assertEqual(out.object.status, out.object.NOT_FOUND, out.message)
        self.assertEqual(out.colour_points, 0)
        self.assertIn("points in the excluded spheres left out", out.message)
        # the other objects' colours are not in the sphere: another object is found
        kept = self.locate(
            object_name="green_cylinder",
            sensor="scene",
            exclude_centres=[Point(x, y, z)],
            exclude_radii=[0.08],
        )
        self.assertEqual(kept.object.status, kept.object.FOUND, kept.message)

    def test_bad_requests_get_messages(self):
        from geometry_msgs.msg import Point

        self.assertIn("unknown object", self.locate(object_name="no_such", sensor="").error_message)
        r = self.locate(object_name="red_cube", sensor="scene", exclude_centres=[Point()])
        self.assertIn("differ in length", r.error_message)
        r = self.locate(
            object_name="red_cube",
            sensor="scene",
            exclude_centres=[Point(float("nan"), 0, 0)],
            exclude_radii=[0.1],
        )
        self.assertIn("exclude 0", r.error_message)
        r = self.locate(
            object_name="red_cube", sensor="scene", exclude_centres=[Point()], exclude_radii=[5.0]
        )
        self.assertIn("within 0..1 m", r.error_message)
        self.assertIn(
            "unknown sensor", self.locate(object_name="red_cube", sensor="x").error_message
        )
        r = self.capture(sensor="ir", frames=0, update_map=False, clear_previous=False, timeout=0.0)
        self.assertFalse(r.success)
        self.assertIn("unknown sensor", r.error_message)
        from geometry_msgs.msg import PoseStamped, Vector3

        from euroc_msgs.srv import FillMapBoxes

        rospy.wait_for_service("/euroc_vision/fill_boxes", timeout=WAIT)
        fill = rospy.ServiceProxy("/euroc_vision/fill_boxes", FillMapBoxes)
        box = PoseStamped()
        box.pose.orientation.w = 1.0
        r = fill(centers=[box, box], sizes=[Vector3(0.1, 0.1, 0.1)])
        self.assertIn("one of each per box", r.error_message)
        r = fill(centers=[box], sizes=[Vector3(0.1, 0.0, 0.1)])
        self.assertIn("box 0: size must be three finite values > 0", r.error_message)
        box.pose.orientation.w = 0.0
        r = fill(centers=[box], sizes=[Vector3(0.1, 0.1, 0.1)])
        self.assertIn("unit quaternion", r.error_message)
        self.assertEqual(r.filled_cells, 0)

    def test_clear_box_forgets_the_object(self):
        # Runs last (LAST, below): clear_box around the red cube (the object about to be
        # picked) frees its cells and drops its points from the object clouds, so that a
        # later locate cannot find it where it was; the other objects stay.
        from geometry_msgs.msg import PoseStamped, Vector3

        from euroc_msgs.srv import ClearMapBox

        rospy.wait_for_service("/euroc_vision/clear_box", timeout=WAIT)
        clear = rospy.ServiceProxy("/euroc_vision/clear_box", ClearMapBox)
        box = PoseStamped()
        box.header.frame_id = "world"
        x, y, z = self.truth["objects"]["red_cube"]["pose"][:3]
        box.pose.position.x, box.pose.position.y, box.pose.position.z = x, y, z
        box.pose.orientation.w = 1.0
        r = clear(center=box, size=Vector3(0.12, 0.12, 0.12))
        self.assertEqual(r.error_message, "")
        self.assertGreater(r.cleared_cells, 0)
        gone = self.locate(object_name="red_cube", sensor="scene")
        self.assertEqual(gone.object.status, gone.object.NOT_FOUND, gone.message)
        kept = self.locate(object_name="green_cylinder", sensor="scene")
        self.assertEqual(kept.object.status, kept.object.FOUND, kept.message)
        # set down again there: fill_boxes marks its cells occupied, in the published map
        from euroc_common.conversions import voxelgrid_to_numpy
        from euroc_msgs.msg import VoxelGrid
        from euroc_msgs.srv import FillMapBoxes

        fill = rospy.ServiceProxy("/euroc_vision/fill_boxes", FillMapBoxes)
        r = fill(centers=[box], sizes=[Vector3(0.05, 0.05, 0.05)])
        self.assertEqual(r.error_message, "")
        self.assertGreater(r.filled_cells, 0)
        grid, origin, res = voxelgrid_to_numpy(
            rospy.wait_for_message("/euroc_vision/voxels", VoxelGrid, timeout=20.0)
        )
        i = np.floor((np.array([x, y, z]) - origin) / res).astype(int)
        self.assertEqual(grid[tuple(i)], 1)


# The test that changes the node's state runs after the others, which see the scene whole.
LAST = "test_clear_box_forgets_the_object"


def _last_after_the_rest(a: str, b: str) -> int:
    return ((a == LAST) - (b == LAST)) or ((a > b) - (a < b))


if __name__ == "__main__":
    unittest.TestLoader.sortTestMethodsUsing = staticmethod(_last_after_the_rest)
    rostest.rosrun(PKG, "vision_scan", VisionScan)
