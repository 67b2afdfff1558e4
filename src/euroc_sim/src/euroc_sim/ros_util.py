"""Small pieces the simulator's ROS nodes share: guarded handlers, message conversions."""

from __future__ import annotations

import functools
import traceback

import numpy as np
import rospy
from geometry_msgs.msg import Point, Pose, Quaternion

from euroc_description.poses import matrix_to_position_quaternion, msg_to_matrix
from euroc_sim.errors import SimError


def guarded(handler, response_class):
    """Wraps a service handler: a `SimError` or any other failure becomes error_message.

    The node never dies of a request; unexpected exceptions are logged with their
    traceback and answered as an internal error.
    """

    @functools.wraps(handler)
    def wrapper(req):
        try:
            return handler(req)
        except SimError as exc:
            rospy.logwarn("%s refused: %s", handler.__name__, exc)
            return response_class(error_message=str(exc))
        except Exception as exc:  # noqa: BLE001 - the node must survive any request
            rospy.logerr("%s failed:\n%s", handler.__name__, traceback.format_exc())
            return response_class(error_message=f"internal error: {type(exc).__name__}: {exc}")

    return wrapper


def split_dirs(value) -> list[str]:
    """`scene_dirs` as a list: a YAML list, or a string separated by ':' , ',' or spaces."""
    if isinstance(value, (list, tuple)):
        return [str(v) for v in value if str(v).strip()]
    text = str(value or "")
    for sep in (":", ","):
        text = text.replace(sep, " ")
    return [part for part in text.split() if part]


def matrix_to_pose_msg(T: np.ndarray) -> Pose:
    pos, quat = matrix_to_position_quaternion(T)
    return Pose(position=Point(*pos.tolist()), orientation=Quaternion(*quat.tolist()))


def pose_msg_to_matrix(msg) -> np.ndarray:
    """A geometry_msgs/Pose as a 4x4; raises SimError on NaN or a zero quaternion."""
    values = [
        msg.position.x,
        msg.position.y,
        msg.position.z,
        msg.orientation.x,
        msg.orientation.y,
        msg.orientation.z,
        msg.orientation.w,
    ]
    if not np.all(np.isfinite(values)):
        raise SimError(f"pose has non-finite values: {values}")
    if np.linalg.norm(values[3:]) < 1e-6:
        raise SimError("pose orientation is a zero quaternion")
    return msg_to_matrix(msg)
