"""Starting and stopping a scene through the task selector, without ROS.

The ROS side is three callables, so that module tests, the ``scene_starter`` node and
the state machine share one behaviour:

- ``start(user_id, scene) -> (description_yaml, error_message)``: the task selector's
  ``start_simulator``;
- ``stop() -> error_message``: its ``stop_simulator``;
- ``publish(description_yaml)``: the latched ``/euroc/description``.

``start`` and ``stop`` raise :class:`TransportError` when the selector cannot be reached;
such calls are retried a bounded number of times. An ``error_message`` from the selector
is an answer, not a transport problem, and is not retried (except once, after a stop,
with ``restart_if_running``).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from euroc_state_machine.errors import SceneStartError, SceneStopError, TransportError


def _default_parse(text: str, source: str):
    from euroc_description.description import TaskDescription

    return TaskDescription.from_yaml(text, source)


class SceneStarter:
    """Starts a scene, validates and publishes its public description, stops it."""

    def __init__(
        self,
        start: Callable[[str, str], tuple[str, str]],
        stop: Callable[[], str],
        publish: Callable[[str], None],
        *,
        parse: Callable[[str, str], object] | None = None,
        retries: int = 2,
        retry_delay: float = 1.0,
        restart_if_running: bool = False,
        sleep: Callable[[float], None] = time.sleep,
        log: Callable[[str], None] | None = None,
    ):
        if retries < 0:
            raise ValueError(f"retries must be >= 0, got {retries}")
        if retry_delay < 0:
            raise ValueError(f"retry_delay must be >= 0, got {retry_delay}")
        self._start = start
        self._stop = stop
        self._publish = publish
        self._parse = parse or _default_parse
        self.retries = int(retries)
        self.retry_delay = float(retry_delay)
        self.restart_if_running = bool(restart_if_running)
        self._sleep = sleep
        self._log = log or (lambda _msg: None)
        self.scene: str | None = None
        self.description_yaml: str | None = None
        self.description = None
        self.running = False

    # ------------------------------------------------------------------ helpers
    def _with_retries(self, what: str, call: Callable[[], object]):
        for attempt in range(self.retries + 1):
            try:
                return call()
            except TransportError as err:
                if attempt == self.retries:
                    raise
                self._log(
                    f"{what}: {err}; retrying in {self.retry_delay:g} s "
                    f"({attempt + 1}/{self.retries})"
                )
                self._sleep(self.retry_delay)
        raise AssertionError("unreachable")

    def _call_start(self, user_id: str, scene: str) -> tuple[str, str]:
        result = self._with_retries("start_simulator", lambda: self._start(user_id, scene))
        try:
            text, error = result
        except (TypeError, ValueError):
            raise SceneStartError(
                scene, f"start returned {result!r}, expected (yaml, error)"
            ) from None
        return text or "", error or ""

    # ------------------------------------------------------------------ API
    def start_scene(self, scene: str, user_id: str = "euroc_repro"):
        """Start ``scene``, publish its description and return it parsed.

        A scene this starter already runs is stopped first. Raises
        :class:`SceneStartError` with the selector's message or the description's fault.
        """
        if not isinstance(scene, str) or not scene.strip():
            raise SceneStartError(str(scene), "the scene name is empty")
        scene = scene.strip()
        if self.running:
            self._log(f"stopping scene '{self.scene}' before starting '{scene}'")
            self.stop_scene()
        try:
            text, error = self._call_start(user_id, scene)
        except TransportError as err:
            raise SceneStartError(scene, f"the task selector is unreachable: {err}") from err
        if error and self.restart_if_running:
            self._log(f"start_simulator refused ({error}); stopping the simulator and retrying")
            try:
                stop_error = self._with_retries("stop_simulator", self._stop)
            except TransportError as err:
                raise SceneStartError(scene, f"{error} (and stop failed: {err})") from err
            if stop_error:
                self._log(f"stop_simulator: {stop_error}")
            try:
                text, error = self._call_start(user_id, scene)
            except TransportError as err:
                raise SceneStartError(scene, f"the task selector is unreachable: {err}") from err
        if error:
            raise SceneStartError(scene, f"the task selector answered: {error}")
        self.running = True
        self.scene = scene
        if not text.strip():
            self._stop_quietly()
            raise SceneStartError(scene, "the task selector returned an empty description")
        try:
            description = self._parse(text, f"start_simulator({scene})")
        except Exception as err:  # DescriptionError, or a YAML error the parser let through
            self._stop_quietly()
            raise SceneStartError(scene, f"the description is invalid: {err}") from err
        self.description_yaml = text
        self.description = description
        self._publish(text)
        return description

    def stop_scene(self, force: bool = False) -> None:
        """Stop the running scene (``force``: ask the selector even if none is known)."""
        if not self.running and not force:
            return
        try:
            error = self._with_retries("stop_simulator", self._stop)
        except TransportError as err:
            raise SceneStopError(f"the task selector is unreachable: {err}") from err
        if error:
            raise SceneStopError(f"the task selector answered: {error}")
        self.running = False

    def _stop_quietly(self) -> None:
        try:
            self.stop_scene()
        except SceneStopError as err:
            self._log(str(err))
