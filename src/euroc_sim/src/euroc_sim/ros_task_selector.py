"""ROS layer of `/euroc_c2_task_selector`: lists scenes, starts and stops the simulator.

`start_simulator` spawns `/euroc_interface_node` as a child process and hands it the
scene (public and internal part) and its settings through a pipe, so that nothing of
the internal part reaches the parameter server or a topic; so does the fault schedule of
``~faults`` (read and checked against the scene at each start, refused with its file and
key when it is wrong). `stop_simulator` ends the child. The selector never crashes on a
request: every failure is an `error_message`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

import rosgraph
import rospy

from euroc_c2_msgs.msg import Scene as SceneMsg
from euroc_c2_msgs.srv import (
    ListScenes,
    ListScenesResponse,
    StartSimulator,
    StartSimulatorResponse,
    StopSimulator,
    StopSimulatorResponse,
)
from euroc_common.params import node_params
from euroc_sim import faults
from euroc_sim.errors import SimError
from euroc_sim.ros_util import guarded, split_dirs
from euroc_sim.scenes import SceneLibrary

INTERFACE_NODE = "/euroc_interface_node"
START_TIMEOUT = 60.0  # wall seconds for the interface node to come up
STOP_TIMEOUT = 10.0


class TaskSelector:
    def __init__(self):
        p = node_params("euroc_sim", "task_selector")  # config/task_selector.yaml
        self.scene_dirs = split_dirs(p["scene_dirs"])
        self.settings = {
            "seed": p["seed"],
            "real_time_factor": p["real_time_factor"],
            # empty: $ROS_HOME/euroc_logs
            "log_dir": os.path.expanduser(p["log_dir"] or os.path.join(_ros_home(), "euroc_logs")),
            "calibration_errors": p["calibration_errors"],
            "evaluation": p["evaluation"],
            "record_dir": p["record_dir"],
            "record_period": p["record_period"],
        }
        self.faults = os.path.abspath(os.path.expanduser(p["faults"])) if p["faults"] else ""
        if self.settings["real_time_factor"] < 0:
            raise SystemExit("~real_time_factor must be >= 0 (0 = as fast as possible)")
        self.library = SceneLibrary(self.scene_dirs)
        for path, message in self.library.errors():
            rospy.logwarn("scene file %s is not served: %s", path, message)
        self.lock = threading.Lock()
        self.child: subprocess.Popen | None = None
        self.running_scene: str | None = None
        rospy.Service("~list_scenes", ListScenes, guarded(self.list_scenes, ListScenesResponse))
        rospy.Service(
            "~start_simulator", StartSimulator, guarded(self.start, StartSimulatorResponse)
        )
        rospy.Service("~stop_simulator", StopSimulator, guarded(self.stop, StopSimulatorResponse))
        rospy.on_shutdown(self._kill_child)
        rospy.loginfo(
            "task selector ready: %d scenes (%s), real_time_factor %g, seed %d, logs in %s",
            len(self.library.names()),
            ", ".join(self.scene_dirs) or "built-in only",
            self.settings["real_time_factor"],
            self.settings["seed"],
            self.settings["log_dir"],
        )

    def list_scenes(self, _req):
        scenes = []
        for name in self.library.names():
            try:
                scene = self.library.load(name)
            except SimError as exc:
                rospy.logwarn("scene %s is not listed: %s", name, exc)
                continue
            scenes.append(SceneMsg(name=name, description_yaml=scene.public_yaml))
        return ListScenesResponse(scenes=scenes)

    def start(self, req):
        with self.lock:
            self._reap()
            if self.child is not None:
                raise SimError(
                    f"scene {self.running_scene!r} is running; call stop_simulator first"
                )
            if not req.scene_name:
                raise SimError("scene_name is empty")
            scene = self.library.load(req.scene_name)
            schedule = faults.load_schedule(self.faults, scene) if self.faults else None
            self._spawn(scene, req.user_id, schedule)
            return StartSimulatorResponse(description_yaml=scene.public_yaml)

    def _spawn(self, scene, user_id: str, schedule: faults.Schedule | None) -> None:
        node = os.path.join(os.path.dirname(__file__), "..", "..", "nodes", "interface_node")
        node = os.path.abspath(node)
        payload = {
            "scene": {
                "name": scene.name,
                "path": str(scene.path),
                "public": scene.public,
                "internal": scene.internal,
            },
            "user_id": user_id,
            **self.settings,
        }
        if schedule is not None:
            payload["faults"] = {"file": schedule.file, "data": schedule.data}
        args = [sys.executable, node, f"__name:={INTERFACE_NODE.lstrip('/')}"]
        errors = tempfile.TemporaryFile()  # noqa: SIM115 - the child's stderr, read on failure
        child = subprocess.Popen(
            args, stdin=subprocess.PIPE, stdout=None, stderr=errors, start_new_session=True
        )
        child.stdin.write(json.dumps(payload).encode())
        child.stdin.close()
        deadline = time.monotonic() + START_TIMEOUT
        service = f"{INTERFACE_NODE}/save_log"
        while time.monotonic() < deadline:
            if child.poll() is not None:
                errors.seek(0)
                tail = errors.read().decode(errors="replace").strip().splitlines()[-5:]
                raise SimError(
                    f"the simulator for {scene.name!r} exited (code {child.returncode}): "
                    + " | ".join(tail)
                )
            try:
                rospy.wait_for_service(service, timeout=0.5)
                break
            except rospy.ROSException:
                continue
        else:
            _terminate(child)
            raise SimError(f"the simulator for {scene.name!r} did not come up in {START_TIMEOUT} s")
        self.child = child
        self.running_scene = scene.name
        rospy.loginfo("scene %s started (user %r)", scene.name, user_id)

    def stop(self, _req):
        with self.lock:
            self._reap()
            if self.child is None:
                raise SimError("no scene is running")
            name = self.running_scene
            _terminate(self.child)
            self.child, self.running_scene = None, None
            rospy.loginfo("scene %s stopped", name)
            return StopSimulatorResponse()

    def _reap(self) -> None:
        if self.child is not None and self.child.poll() is not None:
            rospy.logwarn(
                "the simulator of %s had exited (code %s)",
                self.running_scene,
                self.child.returncode,
            )
            self.child, self.running_scene = None, None

    def _kill_child(self) -> None:
        if self.child is not None:
            _terminate(self.child)


def _terminate(child: subprocess.Popen) -> None:
    if child.poll() is not None:
        return
    child.send_signal(signal.SIGINT)
    try:
        child.wait(STOP_TIMEOUT)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()


def _ros_home() -> str:
    return os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")


def main() -> None:
    rospy.init_node("euroc_c2_task_selector")
    if not rosgraph.is_master_online():
        raise SystemExit("no ROS master")
    TaskSelector()
    rospy.spin()
