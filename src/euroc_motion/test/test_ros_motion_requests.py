"""The motion node's answers to bad requests, offline (no ROS master).

The node is built without its subscribers, servers and services (``MotionNode.__new__``);
what a request needs of the core is stubbed where the request must be refused before.
Each case is one the service fuzzer (tests/fuzz_services_check.py) found.
"""

from __future__ import annotations

import threading
import types

import numpy as np
import pytest

geometry_msgs = pytest.importorskip("geometry_msgs.msg")
srv = pytest.importorskip("euroc_msgs.srv")
ros_motion = pytest.importorskip("euroc_motion.ros_motion")


def node(current=None, input_wait=0.01):
    n = ros_motion.MotionNode.__new__(ros_motion.MotionNode)
    n.log = "euroc_motion"
    n.input_wait, n.map_wait, n.require_map = input_wait, 0.01, True
    n._inputs_arrived, n._map_arrived = threading.Event(), threading.Event()
    n._lock, n._core_lock = threading.Lock(), threading.RLock()
    n._description_yaml = n._map = n._grip = n._q12 = n._core = None
    if current is not None:
        n._current = current
    return n


def idle_core():
    """What a request reaches before the pose is converted: the current q9 and a core
    whose checker takes the touch box."""
    checker = types.SimpleNamespace(set_allowed_touch=lambda *a: None)
    core = types.SimpleNamespace(checker=checker, kin=None)
    return lambda: (core, np.zeros(9))


def pose(x=0.4, y=0.0, z=0.3, qx=0.0, qy=0.0, qz=0.0, qw=1.0):
    return geometry_msgs.Pose(
        position=geometry_msgs.Point(x, y, z), orientation=geometry_msgs.Quaternion(qx, qy, qz, qw)
    )


def test_target_orientation_inf_is_refused():
    # the fuzzer's move_linear(target orientation [inf, 2, -0.52, -3.4e16]): msg_to_matrix
    # raised ValueError past the finite check, answered as "internal error"
    target = geometry_msgs.PoseStamped(pose=pose(1600.0, -1.0, 0.75, np.inf, 2.0, -0.52, -3.4e16))
    n = node(idle_core())
    with pytest.raises(ros_motion.Failure) as info:
        n._target_matrix(None, np.zeros(9), target)
    assert info.value.status == ros_motion.R.INVALID_REQUEST
    assert info.value.message.startswith("target pose: quaternion must be finite")
    resp = n._compute_ik(srv.ComputeIKRequest(target=target, group="arm"))
    assert resp.error_message.startswith("target pose:"), resp.error_message


@pytest.mark.parametrize(
    ("bad", "why"),
    [(pose(qw=0.0), "quaternion has zero norm"), (pose(x=np.nan), "must be finite")],
)
def test_check_reachability_pose_zero_quaternion_or_nan(bad, why):
    resp = node(idle_core())._check_reachability(
        srv.CheckReachabilityRequest(poses=[pose(), bad], group="arm")
    )
    assert resp.error_message.startswith("poses[1]") and why in resp.error_message
    assert "internal error" not in resp.error_message


def test_requests_before_the_inputs_wait_without_the_core_lock():
    # the fuzzer's calls before a scene: compute_ik, check_reachability and a goal at once
    # each waited input_wait in turn, holding the core lock while they waited
    n = node(input_wait=30.0)

    class Gate:
        entered, opened = threading.Event(), threading.Event()

        def wait(self, timeout=None):
            self.entered.set()
            return self.opened.wait(timeout)

        def is_set(self):
            return self.opened.is_set()

    n._inputs_arrived = gate = Gate()
    answer = {}
    waiting = threading.Thread(
        target=lambda: answer.update(r=n._compute_ik(srv.ComputeIKRequest(group="arm")))
    )
    waiting.start()
    assert gate.entered.wait(10.0)
    try:
        assert n._core_lock.acquire(timeout=5.0), "a waiting request holds the core lock"
        n._core_lock.release()
    finally:
        gate.opened.set()
        waiting.join(10.0)
    assert "no task description" in answer["r"].error_message


def test_action_status_published_on_the_wall_clock_after_a_scene_restart():
    # after stop_simulator and start_simulator the simulated clock starts at 0 again:
    # actionlib's status timer (a rospy.Timer) died of it, and a client made afterwards
    # never found the server
    published, stopped = threading.Event(), []
    timer = types.SimpleNamespace(shutdown=lambda: stopped.append(True))
    action_server = types.SimpleNamespace(
        status_timer=timer,
        status_frequency=50.0,
        publish_status_async=lambda event: published.set(),
    )
    ros_motion.status_on_wall_clock(types.SimpleNamespace(action_server=action_server))
    assert stopped == [True]
    assert published.wait(10.0)


def map_node(stamp_s):
    """A node whose latest map is stamped stamp_s (sim s), its clock at 100 s."""
    import genpy

    n = node()
    n.map_after_wait = 0.2
    n._map_newer = threading.Condition()
    n._map = (None, None, None, genpy.Time.from_sec(stamp_s))
    return n, genpy


def test_a_goal_waits_for_the_map_of_the_last_view_new_obstacle_fault(monkeypatch):
    """bench faults new_obstacle, task3_v1: the transport was planned on the map before
    the look along its way (that view's map, a few MB, was still on its way), and the
    base drove into the new post. A goal names the last map (map_after) and the node
    plans only once it has that map or a later one."""
    monkeypatch.setattr(ros_motion.rospy, "get_time", lambda: 100.0)
    n, genpy = map_node(90.0)
    arrived = []

    def publish_later():
        with n._lock:
            n._map = (None, None, None, genpy.Time.from_sec(95.0))
        with n._map_newer:
            n._map_newer.notify_all()
        arrived.append(True)

    timer = threading.Timer(0.05, publish_later)
    timer.start()
    n.map_after_wait = 5.0
    n._await_map_after(genpy.Time.from_sec(95.0))  # returns as the map comes
    timer.join()
    assert arrived and n._map[3] == genpy.Time.from_sec(95.0)
    # that map or a later one is there already: no wait; zero: the latest as it is
    n._await_map_after(genpy.Time.from_sec(94.0))
    n._await_map_after(genpy.Time())


def test_a_map_that_never_comes_is_waited_for_only_so_long(monkeypatch):
    monkeypatch.setattr(ros_motion.rospy, "get_time", lambda: 100.0)
    warned = []
    monkeypatch.setattr(ros_motion.rospy, "logwarn", lambda *a: warned.append(a[0] % a[1:]))
    n, genpy = map_node(90.0)
    n._await_map_after(genpy.Time.from_sec(99.5))
    assert warned and "planned on the latest (90.000)" in warned[0]


def test_a_map_after_from_the_future_is_refused(monkeypatch):
    monkeypatch.setattr(ros_motion.rospy, "get_time", lambda: 100.0)
    n, genpy = map_node(90.0)
    with pytest.raises(ros_motion.Failure) as err:
        n._await_map_after(genpy.Time(2**31))
    assert "later than the clock" in err.value.message
    n._await_map_after(genpy.Time.from_sec(100.5))  # within MAP_AFTER_AHEAD: waited for
