"""The grasping node's RViz markers: the answer's grasps as approach arrows, best first."""

import rospy
from visualization_msgs.msg import Marker

from euroc_grasping.ros_grasping import grasp_markers
from euroc_msgs.msg import Grasp


def test_each_grasp_is_an_arrow_from_its_pre_grasp_and_the_best_is_green():
    grasps = [Grasp(object_name="red_cube") for _ in range(3)]
    for i, g in enumerate(grasps):
        g.pre_grasp.position.z, g.grasp.position.z, g.grasp.position.x = 0.2, 0.1, 0.01 * i
    out = grasp_markers(grasps, rospy.Time(5)).markers
    assert out[0].action == Marker.DELETEALL
    arrows = out[1:]
    assert [m.id for m in arrows] == [0, 1, 2]
    assert all(m.type == Marker.ARROW and m.header.frame_id == "world" for m in arrows)
    assert [(p.x, p.z) for p in arrows[2].points] == [(0.0, 0.2), (0.02, 0.1)]
    assert arrows[0].color.g > 0.8 and arrows[1].color.g < 0.8
    assert arrows[0].scale.x > arrows[1].scale.x
