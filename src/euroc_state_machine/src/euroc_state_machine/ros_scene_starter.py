"""The scene starter wired to ROS: the task selector's services and /euroc/description.

Reusable by any node (the ``scene_starter`` node, the state machine, module tests):
``RosSceneStarter(...).start_scene("task1_v1")``. Needs ``rospy.init_node`` first.
``main`` is the ``scene_starter`` node (nodes/scene_starter).
"""

from __future__ import annotations

import sys

import rospy
from std_msgs.msg import String
from std_srvs.srv import Trigger, TriggerResponse

from euroc_c2_msgs.srv import ListScenes, StartSimulator, StopSimulator
from euroc_common.params import node_params
from euroc_state_machine import calls
from euroc_state_machine.errors import SceneStartError, SceneStopError, TransportError
from euroc_state_machine.scene_starter import SceneStarter

TASK_SELECTOR = "/euroc_c2_task_selector"
DESCRIPTION_TOPIC = "/euroc/description"


class RosSceneStarter(SceneStarter):
    """A :class:`SceneStarter` over the task selector's services."""

    def __init__(
        self,
        task_selector: str = TASK_SELECTOR,
        description_topic: str = DESCRIPTION_TOPIC,
        service_timeout: float = 30.0,
        **kwargs,
    ):
        self.task_selector = task_selector.rstrip("/")
        self.service_timeout = float(service_timeout)
        self._start_name = f"{self.task_selector}/start_simulator"
        self._stop_name = f"{self.task_selector}/stop_simulator"
        self._list_name = f"{self.task_selector}/list_scenes"
        self._start_proxy = rospy.ServiceProxy(self._start_name, StartSimulator)
        self._stop_proxy = rospy.ServiceProxy(self._stop_name, StopSimulator)
        self._list_proxy = rospy.ServiceProxy(self._list_name, ListScenes)
        self._pub = rospy.Publisher(description_topic, String, queue_size=1, latch=True)
        kwargs.setdefault("log", rospy.logwarn)
        super().__init__(self._call_start_srv, self._call_stop_srv, self._publish_yaml, **kwargs)

    def wait_for_task_selector(self, timeout: float | None = None) -> None:
        """Wait (wall time, bounded) for start_simulator; raise TransportError if absent."""
        timeout = self.service_timeout if timeout is None else float(timeout)
        rospy.loginfo("waiting up to %.0f s for %s", timeout, self._start_name)
        try:
            rospy.wait_for_service(self._start_name, timeout=timeout)
        except rospy.ROSException as err:
            raise TransportError(
                f"{self._start_name} did not appear within {timeout:g} s; is the simulator "
                f"(launch/sim.launch) running? ({err})",
            ) from None

    def list_scenes(self) -> list[str]:
        """Names of the scenes the task selector offers."""
        try:
            resp = calls.within(self._list_proxy, self.service_timeout, self._list_name)
        except (rospy.ServiceException, OSError, calls.NoAnswer) as err:
            raise TransportError(f"{self._list_name}: {err}") from err
        if resp.error_message:
            raise TransportError(f"{self._list_name}: {resp.error_message}")
        return [s.name for s in resp.scenes]

    # -- the three callables of SceneStarter
    def _call_start_srv(self, user_id: str, scene: str) -> tuple[str, str]:
        try:
            resp = calls.within(
                lambda: self._start_proxy(user_id=user_id, scene_name=scene),
                self.service_timeout,
                self._start_name,
            )
        except (rospy.ServiceException, OSError, calls.NoAnswer) as err:
            raise TransportError(f"{self._start_name}: {err}") from err
        return resp.description_yaml, resp.error_message

    def _call_stop_srv(self) -> str:
        try:
            resp = calls.within(self._stop_proxy, self.service_timeout, self._stop_name)
        except (rospy.ServiceException, OSError, calls.NoAnswer) as err:
            raise TransportError(f"{self._stop_name}: {err}") from err
        return resp.error_message

    def _publish_yaml(self, text: str) -> None:
        self._pub.publish(String(data=text))


def main() -> None:
    """The scene_starter node: starts ~scene, publishes its public description latched,
    stops it on ~stop or at shutdown (~stop_on_shutdown). Exits 1 when the scene does not
    start."""
    rospy.init_node("scene_starter")
    p = node_params("euroc_state_machine", "scene_starter")  # config/scene_starter.yaml
    starter = RosSceneStarter(
        service_timeout=p["service_timeout"],
        retries=p["retries"],
        restart_if_running=p["restart_if_running"],
    )

    def handle_stop(_req):
        if not starter.running:
            return TriggerResponse(success=True, message="no scene running")
        try:
            starter.stop_scene()
        except SceneStopError as err:
            rospy.logerr(str(err))
            return TriggerResponse(success=False, message=str(err))
        rospy.loginfo("scene '%s' stopped", starter.scene)
        return TriggerResponse(success=True, message=f"scene '{starter.scene}' stopped")

    def on_shutdown():
        if p["stop_on_shutdown"] and starter.running:
            try:
                starter.stop_scene()
                rospy.loginfo("scene '%s' stopped on shutdown", starter.scene)
            except SceneStopError as err:
                rospy.logwarn("on shutdown: %s", err)

    try:
        starter.wait_for_task_selector()
        starter.start_scene(p["scene"], p["user_id"])
    except (SceneStartError, TransportError) as err:
        rospy.logfatal(str(err))
        sys.exit(1)
    rospy.on_shutdown(on_shutdown)
    rospy.Service("~stop", Trigger, handle_stop)
    rospy.loginfo("scene '%s' started; description published on %s", p["scene"], DESCRIPTION_TOPIC)
    rospy.spin()
