"""What the rostest check nodes of this folder share: the interface node's namespace,
the arm's joint names (from euroc_description.robot), slow approach limits and a
service proxy that first waits for its service. Imported by the check scripts, which
run with this folder on sys.path."""

import rospy

from euroc_c2_msgs.msg import Limits
from euroc_description import robot

IFACE = "/euroc_interface_node"
ARM = list(robot.ARM_JOINTS)
# approach, lift and probe moves near objects: slow and smooth
SLOW = [Limits(max_velocity=0.3, max_acceleration=1.0)] * len(ARM)


def proxy(name, srv, timeout=60):
    """A ServiceProxy for ``name`` once the service is there (rospy.ROSException after
    ``timeout`` s)."""
    rospy.wait_for_service(name, timeout=timeout)
    return rospy.ServiceProxy(name, srv)
