"""The motion clients keep a goal whose status arrives before send_goal returns
(actionlib issue #206), without a ROS master: the action client below answers from
another thread while the goal is being sent."""

import threading

import pytest

actionlib = pytest.importorskip("actionlib")
from actionlib.action_client import CommState  # noqa: E402
from actionlib.simple_action_client import SimpleGoalState  # noqa: E402

from euroc_state_machine.ros_modules import TrackingClient  # noqa: E402


class Handle:
    def __init__(self, state):
        self.state = state

    def get_comm_state(self):
        return self.state

    def get_goal_status(self):
        return 3

    def get_result(self):
        return "result"


class FastServer:
    """send_goal's status comes back (ACTIVE, then DONE) before send_goal returns, as far
    as the client's lock lets it."""

    ns = "/motion/move"

    def __init__(self):
        self.thread = None

    def send_goal(self, goal, transition_cb, feedback_cb):
        gh = Handle(CommState.ACTIVE)

        def answer():
            transition_cb(gh)
            gh.state = CommState.DONE
            transition_cb(gh)

        self.thread = threading.Thread(target=answer)
        self.thread.start()
        self.thread.join(0.2)  # the answer may run now, before the handle is returned
        return gh


def client():
    c = TrackingClient.__new__(TrackingClient)  # no ROS: only what send_goal needs
    c._handle_lock = threading.RLock()
    c.action_client = FastServer()
    c.gh = None
    c.simple_state = SimpleGoalState.DONE
    c.done_condition = threading.Condition()
    return c


def test_a_goal_answered_while_it_is_sent_ends_done():
    c = client()
    done = []
    c.send_goal("goal", done_cb=lambda status, result: done.append((status, result)))
    c.action_client.thread.join(5.0)
    assert not c.action_client.thread.is_alive()
    assert c.simple_state == SimpleGoalState.DONE
    assert done == [(3, "result")]


def test_a_stale_handle_is_still_ignored():
    c = client()
    c.send_goal("goal")
    c.action_client.thread.join(5.0)
    old = c.gh
    c.send_goal("next")
    c.action_client.thread.join(5.0)
    old.state = CommState.ACTIVE
    c._handle_transition(old)  # the old goal's late status: logged and ignored
    assert c.simple_state == SimpleGoalState.DONE
    assert c.gh is not old


class LosingClient:
    """The first goal is never acknowledged (published to a node that had just died);
    the second ends at once."""

    class action_client:  # noqa: N801 - the attribute of SimpleActionClient
        ns = "/euroc_motion/move_to_joints"

    def __init__(self):
        self.sent, self.gh, self.waited_for_server = 0, None, 0

    def send_goal(self, goal):
        self.sent += 1
        self.gh = Handle(CommState.WAITING_FOR_GOAL_ACK if self.sent == 1 else CommState.DONE)

    def wait_for_result(self, timeout):
        import time

        time.sleep(0.01)
        return self.sent > 1

    def wait_for_server(self, timeout):
        self.waited_for_server += 1
        return True

    def cancel_goal(self):
        pass

    def get_result(self):
        class R:
            status, message, condition_meaning = 0, "", ""

        return R()


def test_a_goal_no_motion_node_took_is_sent_again_once_it_is_back(monkeypatch):
    import time

    from euroc_state_machine import ros_modules
    from euroc_state_machine.timing import CallTimes

    monkeypatch.setattr(ros_modules, "ACK_TIMEOUT", 0.05)
    m = ros_modules.RosModules.__new__(ros_modules.RosModules)
    m.timeout, m.watch, m.log_saved, m._active = 60.0, None, False, None
    m.lock, m.times = threading.Lock(), CallTimes(time.monotonic)
    client = LosingClient()
    r = m._run_action(client, object())
    assert client.sent == 2 and client.waited_for_server == 1
    assert r.status == ros_modules.MOTION_STATUS.get(0, "0")
