#!/usr/bin/env python3
"""End to end: a task launch runs a staged scene to its end with no input.

The scene file was written into ``~scene_dir`` by ``stage_scene.py`` when the launch
was parsed; this check deletes that directory as soon as the simulator has loaded the
scene (the description is on ``/euroc/description``), so that the framework solves a
scene whose file no longer exists. Then it waits for the state machine to finish (the
run ended by itself) and reads the simulator's log (the test may; the framework never
does): the whole task must be solved by the harness's success rule
(``euroc_eval.results.judge``: every object in its zone, before the time limit, no
collision at all, no refused request but those a fault schedule injected). The
evaluation-only service must not exist.

With ``~kill`` (``NODE@SECONDS``) the check kills that framework node once, by pid, at
that simulated second, and in the end the node must answer again as a new process (its
launch file respawned it). With ``~all_faults_fire`` every entry of the simulator's fault
schedule must have fired: a fault that never came tests nothing.
"""

from __future__ import annotations

import json
import shutil
import sys
import threading
import time
import unittest
from pathlib import Path

import rospy
import rostest
from std_msgs.msg import String

from euroc_eval.node_kill import Kill, KillError, kill_node, node_pid
from euroc_eval.results import judge
from euroc_msgs.msg import StateMachineStatus

EVAL_SERVICE = "/euroc_sim_eval/world_state"


class EndToEnd(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("end_to_end_check", anonymous=True)
        cls.scene_dir = Path(rospy.get_param("~scene_dir"))
        cls.log_dir = Path(rospy.get_param("~log_dir"))
        cls.expected_scene = rospy.get_param("~expected_scene", "")
        cls.run_timeout = float(rospy.get_param("~run_timeout", 1500.0))  # wall s
        kill = rospy.get_param("~kill", "")
        cls.kill = Kill.parse(kill) if kill else None
        cls.kill_pending = cls.kill
        cls.killed_pid = None
        cls.all_faults_fire = bool(rospy.get_param("~all_faults_fire", False))
        cls.lock = threading.Lock()
        cls.description = None
        cls.status = None
        rospy.Subscriber("/euroc/description", String, cls._on_description, queue_size=1)
        rospy.Subscriber(
            "/euroc_state_machine/status", StateMachineStatus, cls._on_status, queue_size=10
        )

    @classmethod
    def _on_description(cls, msg):
        with cls.lock:
            cls.description = msg.data

    @classmethod
    def _on_status(cls, msg):
        with cls.lock:
            cls.status = msg

    def wait_for(self, what, predicate, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.2)
        self.fail(f"no {what} within {timeout:.0f} s")

    def test_runs_a_scene_whose_file_is_gone(self):
        self.assertTrue(self.scene_dir.is_dir(), f"no staged scene dir {self.scene_dir}")
        staged = rospy.get_param("/end_to_end/staged_scene", "")
        self.assertEqual(staged, self.expected_scene, "stage_scene.py staged another scene")
        self.assertTrue((self.scene_dir / f"{staged}.yml").is_file())
        self.wait_for("description on /euroc/description", lambda: self.description, 180.0)
        shutil.rmtree(self.scene_dir)
        self.assertFalse(self.scene_dir.exists())
        rospy.loginfo("end_to_end: the scene started; %s deleted", self.scene_dir)

        last = [None]

        def done():
            s = self.status
            if s is not None and s.state != last[0]:
                last[0] = s.state
                rospy.loginfo("end_to_end: state machine at %s", s.state)
            return s is not None and s.phase == StateMachineStatus.DONE

        def done_or_kill():
            if self.kill_pending is not None and self.kill_pending.due(rospy.get_time()):
                self._kill_now()
            return done()

        self.wait_for("end of the run (status DONE)", done_or_kill, self.run_timeout)
        self.assertFalse(
            any(name == EVAL_SERVICE for name in _services()),
            "the evaluation-only service runs in a task launch",
        )
        logs = []
        deadline = time.monotonic() + 120.0
        while not logs and time.monotonic() < deadline:
            logs = sorted(self.log_dir.glob("*.json"))
            time.sleep(0.5)
        self.assertTrue(logs, f"no log in {self.log_dir}")
        log = json.loads(logs[-1].read_text())
        lines = [f"end_to_end: {log['scene']}: {log['score']}"]
        for o in log["objects"]:
            lines.append(
                f"  {o['name']}: in_zone={o['in_zone']} distance={o.get('distance')} "
                f"reasons={o.get('reasons')}"
            )
        for c in log.get("collisions") or []:
            lines.append(f"  collision: {json.dumps(c, sort_keys=True)}")
        rospy.loginfo("\n".join(lines))
        print("\n".join(lines), file=sys.stderr)
        success, problems = judge(log)  # status DONE: the run ended by itself
        if log.get("touches"):
            rospy.loginfo("end_to_end: touches (not collisions): %s", log["touches"])
        self.assertTrue(success, "; ".join(problems) + "\n" + "\n".join(lines))
        if self.all_faults_fire:
            entries = (log.get("faults") or {}).get("entries") or []
            self.assertTrue(entries, "no fault schedule in the log")
            silent = [f"{e['kind']}: {e.get('reason')}" for e in entries if not e.get("fired")]
            self.assertEqual(silent, [], "faults that never fired")
        if self.kill is not None:
            self.assertIsNotNone(self.killed_pid, f"{self.kill.node} was never killed")
            pid = node_pid(self.kill.node)
            self.assertNotEqual(pid, self.killed_pid, f"{self.kill.node} was not respawned")

    def _kill_now(self):
        """Kills the node of ~kill (once; called with the lock held)."""
        kill, self.__class__.kill_pending = self.kill_pending, None
        try:
            self.__class__.killed_pid = kill_node(kill.node)
        except (KillError, OSError) as exc:
            rospy.logerr("end_to_end: %s not killed: %s", kill.node, exc)
            return
        rospy.logwarn("end_to_end: killed %s (pid %d)", kill.node, self.killed_pid)


def _services():
    try:
        import rosservice

        return rosservice.get_service_list()
    except Exception:  # noqa: BLE001 - the master is gone: nothing runs
        return []


if __name__ == "__main__":
    rostest.rosrun("euroc_tests", "end_to_end", EndToEnd)
