"""The joint_state_relay node: the telemetry's measured joints on /joint_states (all 12,
the telemetry's stamp and frame); position = measured.position, effort = measured.torque,
no velocity. A message that `joint_states.joint_state_fields` refuses is dropped with an
error (throttled)."""

import rospy
from sensor_msgs.msg import JointState

from euroc_c2_msgs.msg import Telemetry
from euroc_common.params import node_params
from euroc_description.robot import JOINT_NAMES
from euroc_observer.errors import RelayError
from euroc_observer.joint_states import joint_state_fields


def main():
    rospy.init_node("joint_state_relay")
    topic = node_params("euroc_observer", "joint_state_relay")["telemetry_topic"]
    pub = rospy.Publisher("/joint_states", JointState, queue_size=10, tcp_nodelay=True)

    def on_telemetry(msg):
        try:
            names, position, effort = joint_state_fields(
                msg.joint_names, msg.measured.position, msg.measured.torque, JOINT_NAMES
            )
        except RelayError as err:
            rospy.logerr_throttle(5.0, f"telemetry not relayed: {err}")
            return
        out = JointState(name=names, position=position, effort=effort)
        out.header.stamp = msg.header.stamp
        out.header.frame_id = msg.header.frame_id
        pub.publish(out)

    rospy.Subscriber(topic, Telemetry, on_telemetry, queue_size=10, tcp_nodelay=True)
    rospy.loginfo("relaying %s to /joint_states", topic)
    rospy.spin()
