"""The robot_model node: the robot model from /euroc/description as /robot_description,
and robot_state_publisher run beside it.

On each new description (latched std_msgs/String, YAML) it generates the URDF with
euroc_description, sets it as /robot_description and
(re)starts Debian's robot_state_publisher as a child process, which turns /joint_states
into tf (sim time, as /use_sim_time says). The child is stopped on shutdown and
restarted (at most every 2 s) if it dies.

Parameters: ~description_topic (/euroc/description), ~rsp_executable (found via
rospkg, else Debian's path), ~rsp_name (robot_state_publisher), ~publish_frequency (50 Hz).
"""

from __future__ import annotations

import os
import queue
import threading
import traceback

import rospy
from std_msgs.msg import String

from euroc_common.params import node_params
from euroc_observer.errors import ModelError
from euroc_observer.robot_model import DEBIAN_RSP, ChildProcess, RestartGuard, RobotModelUpdater


def find_rsp():
    """The robot_state_publisher executable: rosrun's lookup, else Debian's path."""
    try:
        import roslib.packages

        found = roslib.packages.find_node("robot_state_publisher", "robot_state_publisher")
        if found:
            return found[0]
    except Exception as err:  # noqa: BLE001 - rospkg's errors: the package is not on the path
        rospy.logdebug("find_node(robot_state_publisher): %s", err)
    return DEBIAN_RSP


ROBOT_DESCRIPTION = "/robot_description"


def main():
    """The robot_model node (nodes/robot_model)."""
    rospy.init_node("robot_model")
    p = node_params("euroc_observer", "robot_model")
    topic, rsp_name, frequency = p["description_topic"], p["rsp_name"], p["publish_frequency"]
    exe = p["rsp_executable"] or find_rsp()
    rsp = ChildProcess("robot_state_publisher")
    guard = RestartGuard(2.0)
    command = [
        exe,
        f"__name:={rsp_name}",
        f"_publish_frequency:={frequency}",
        f"__ns:={rospy.get_namespace()}",
    ]
    lock = threading.RLock()  # re-entrant: the signal handler runs on this thread
    stopping = threading.Event()

    def apply(urdf):
        with lock:
            if stopping.is_set():
                return
            rsp.stop()
            rospy.set_param(ROBOT_DESCRIPTION, urdf)
            rsp.start(command, env=dict(os.environ))
        rospy.loginfo(
            "%s set (%d chars); %s started (pid %s)", ROBOT_DESCRIPTION, len(urdf), exe, rsp.pid
        )

    def on_shutdown():
        stopping.set()
        with lock:
            rsp.stop()

    updater = RobotModelUpdater(apply)
    inbox = queue.Queue()
    rospy.Subscriber(topic, String, lambda msg: inbox.put(msg.data), queue_size=2)
    rospy.on_shutdown(on_shutdown)
    rospy.loginfo("waiting for the description on %s", topic)

    # The child is started from this (main) thread: see ChildProcess.
    while not rospy.is_shutdown():
        try:
            text = inbox.get(timeout=0.2)
        except queue.Empty:
            text = None
        if text is not None:
            try:
                if updater.update(text):
                    guard.allow()
            except ModelError as err:
                rospy.logerr("%s; keeping the previous model", err)
            except Exception:  # noqa: BLE001 - a bug in the generator must not take tf down
                rospy.logerr(
                    "generating the robot model failed; keeping the previous model:\n%s",
                    traceback.format_exc(),
                )
        elif updater.urdf is not None and not rsp.running and guard.allow():
            with lock:
                if stopping.is_set():
                    break
                rospy.logerr("robot_state_publisher exited (code %s); restarting", rsp.returncode)
                try:
                    rsp.start(command, env=dict(os.environ))
                except ModelError as err:
                    rospy.logerr(str(err))
    on_shutdown()
