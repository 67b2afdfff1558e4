"""The compute_grasps service's answers, offline (no ROS master): a bad request is answered
in error_message by the first check it fails, and a good one with ranked grasps and their
place poses.

The node is built without its subscribers and service (``GraspingNode.__new__``), holding
what its callbacks would for task1_v1 (no map, no joint state); motion's reachability
service is a fixed answer (TCP z pointing down by more than 0.3).
"""

from __future__ import annotations

import threading
import types

import numpy as np
import pytest

from euroc_description.poses import pose_to_matrix, to_pose_msg
from euroc_grasping.grasps import GraspConfig
from euroc_grasping.places import PlaceConfig
from euroc_grasping.solid import ObjectSolid

geometry_msgs = pytest.importorskip("geometry_msgs.msg")
msg = pytest.importorskip("euroc_msgs.msg")
srv = pytest.importorskip("euroc_msgs.srv")
scenes = pytest.importorskip("euroc_sim.scenes")
ros_grasping = pytest.importorskip("euroc_grasping.ros_grasping")

SERVICE = "/motion/check_reachability"
MOTION = f"motion:{SERVICE}"
ZONES = "target_zone_1, target_zone_2, target_zone_3"


@pytest.fixture(scope="module")
def scene():
    return scenes.SceneLibrary().load("task1_v1")


def fixed_reach(poses, linear=()):
    return [(bool(T[2, 2] < -0.3), np.arange(9.0), "") for T in poses]


def node_for(scene, described=True):
    from euroc_description.model import build_model

    n = ros_grasping.GraspingNode.__new__(ros_grasping.GraspingNode)
    n.grasp_cfg, n.place_cfg = GraspConfig(max_reach_checks=12), PlaceConfig()
    n.reach_service, n.reach_timeout = SERVICE, 0.5
    n.touch_margin, n.touch_above, n.description_wait = 0.02, 0.06, 0.01
    n.described, n.lock = threading.Event(), threading.Lock()
    n.description, n.model, n.solids, n.voxels, n.q12 = None, None, {}, None, None
    if described:
        d = scene.description
        n.description, n.model = d, build_model(d)
        n.solids = {k: ObjectSolid.from_description(o, 0.005) for k, o in d.objects.items()}
        n.described.set()
    n._motion_reach = lambda touch: fixed_reach
    n.markers_pub = types.SimpleNamespace(published=[])
    n.markers_pub.publish = n.markers_pub.published.append
    return n


def object_pose(scene, name, frame="world"):
    op = msg.ObjectPose(name=name, status=msg.ObjectPose.FOUND, fitness=1.0)
    op.pose.header.frame_id = frame
    op.pose.pose = to_pose_msg(pose_to_matrix(scene.start_pose(name)), geometry_msgs.Pose)
    return op


def nan_pose():
    p = geometry_msgs.Pose()
    p.orientation.w = float("nan")
    return p


def ask(scene, node=None, **kw):
    kw.setdefault("object_name", "red_cube")
    kw.setdefault("object_pose", object_pose(scene, "red_cube"))
    return (node or node_for(scene))._serve(srv.ComputeGraspsRequest(**kw))


def test_before_a_description_every_request_is_refused(scene):
    r = ask(scene, node_for(scene, described=False))
    assert r.error_message == "no task description received yet on /euroc/description"
    assert r.reachability_source == "none" and not r.grasps


@pytest.mark.parametrize(
    ("request_kw", "says"),
    [
        (
            {"object_name": "nope"},
            "unknown object 'nope' (known: blue_handle, green_cylinder, red_cube)",
        ),
        ({"frame": "tcp"}, "object_pose must be in world, not 'tcp'"),
        ({"pose": nan_pose()}, "object_pose: "),
        ({"own_poses": [nan_pose()]}, "own_poses: "),
        # more than one fault: the first check in order answers
        ({"object_name": "nope", "frame": "tcp"}, "unknown object 'nope'"),
        ({"frame": "tcp", "pose": nan_pose()}, "object_pose must be in world"),
        ({"pose": nan_pose(), "own_poses": [nan_pose()]}, "object_pose: "),
        ({"own_poses": [nan_pose()], "target": "x"}, "own_poses: "),
    ],
)
def test_a_bad_object_or_pose_is_answered_before_any_planning(scene, request_kw, says):
    kw = dict(request_kw)
    op = object_pose(scene, "red_cube", kw.pop("frame", "world"))
    if "pose" in kw:
        op.pose.pose = kw.pop("pose")
    r = ask(scene, object_pose=op, **kw)
    assert r.error_message.startswith(says), r.error_message
    assert r.reachability_source == "none" and not r.grasps and not r.dropped


@pytest.mark.parametrize(
    ("target", "skip", "says", "source"),
    [
        ("x", False, f"unknown target 'x' (zones: {ZONES}, or 'puzzle')", MOTION),
        ("x", True, f"unknown target 'x' (zones: {ZONES}, or 'puzzle')", "none"),
        ("puzzle", False, "no puzzle target for 'red_cube' in the description", MOTION),
    ],
)
def test_a_bad_target_is_answered_with_the_reachability_source_chosen(
    scene, target, skip, says, source
):
    r = ask(scene, target=target, skip_reachability=skip)
    assert r.error_message == says
    assert r.reachability_source == source and not r.grasps and not r.dropped


def test_a_good_request_gets_ranked_reachable_grasps_with_places(scene):
    zone = next(
        z for z, v in scene.description.target_zones.items() if v.expected_object == "red_cube"
    )
    r = ask(scene, target=zone, max_grasps=2)
    assert r.error_message == ""
    assert r.reachability_source == MOTION
    assert 0 < len(r.grasps) <= 2
    assert [g.score for g in r.grasps] == sorted(g.score for g in r.grasps)
    for g in r.grasps:
        assert g.object_name == "red_cube" and g.reachability_checked
        assert list(g.grasp_configuration) == list(np.arange(9.0))
        assert g.places and all(p.target == zone for p in g.places)
    assert r.dropped and all(x.reason for x in r.dropped)


def test_without_reachability_the_grasps_come_unchecked(scene):
    r = ask(scene, object_name="", skip_reachability=True, max_grasps=3)
    assert r.error_message == "" and r.reachability_source == "none"
    assert 0 < len(r.grasps) <= 3
    assert not any(g.reachability_checked or g.grasp_configuration for g in r.grasps)
    assert all(not g.places for g in r.grasps)
