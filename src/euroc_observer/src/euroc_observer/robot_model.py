"""The robot model from the description, and the robot_state_publisher child, without ROS.

:class:`RobotModelUpdater` turns each new description text into a URDF and hands it on;
:class:`ChildProcess` starts and stops one child process with bounded waits.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Callable, Sequence

from euroc_observer.errors import ModelError

# Where Debian 12's ros-robot-state-publisher installs its executable.
DEBIAN_RSP = "/usr/lib/robot_state_publisher/robot_state_publisher"


def urdf_from_description(text: str, source: str = "/euroc/description") -> str:
    """The URDF of the robot that a description's YAML text describes."""
    from euroc_description.description import TaskDescription
    from euroc_description.errors import DescriptionError
    from euroc_description.urdf import generate_urdf

    try:
        return generate_urdf(TaskDescription.from_yaml(text, source))
    except DescriptionError as err:
        raise ModelError(f"no robot model from the description: {err}") from err


class RobotModelUpdater:
    """Regenerates the URDF when the description text changes.

    ``generate(text) -> urdf`` (default :func:`urdf_from_description`) and
    ``apply(urdf)`` (set the parameter, restart the publisher) are the two steps.
    """

    def __init__(
        self,
        apply: Callable[[str], None],
        generate: Callable[[str], str] = urdf_from_description,
    ):
        self._apply = apply
        self._generate = generate
        self.description_text: str | None = None
        self.urdf: str | None = None

    def update(self, text: str) -> bool:
        """Apply the model of ``text``; False if it is the one already applied.

        Raises :class:`ModelError` (and keeps the previous model) if no URDF results.
        """
        if text == self.description_text:
            return False
        urdf = self._generate(text)
        if not isinstance(urdf, str) or "<robot" not in urdf:
            raise ModelError("the URDF generator returned no <robot> document")
        self._apply(urdf)
        self.description_text = text
        self.urdf = urdf
        return True


try:  # loaded here, not in the forked child (no dlopen between fork and exec)
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _PRCTL = None
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """Ask Linux to SIGTERM this child when the thread that started it exits."""
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, int(signal.SIGTERM))


class ChildProcess:
    """One child process, restartable; stops it with SIGINT, then SIGTERM, then SIGKILL.

    Start it from a long-lived thread (the main thread): the child is asked to die when
    that thread ends, so that a killed parent leaves no orphan behind.
    """

    def __init__(self, name: str = "child"):
        self.name = name
        self._proc: subprocess.Popen | None = None
        self.command: list[str] = []

    @property
    def running(self) -> bool:
        return self._proc is not None and self._proc.poll() is None

    @property
    def returncode(self) -> int | None:
        return None if self._proc is None else self._proc.poll()

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    def start(self, command: Sequence[str], env: dict | None = None) -> None:
        """Start ``command`` (stopping a previous child first)."""
        self.stop()
        command = [str(c) for c in command]
        if not command or not os.path.isfile(command[0]) or not os.access(command[0], os.X_OK):
            raise ModelError(f"{self.name}: '{command[0] if command else ''}' is not executable")
        self.command = command
        try:
            self._proc = subprocess.Popen(
                command, env=env, stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent
            )
        except OSError as err:
            raise ModelError(f"{self.name}: cannot start {command[0]}: {err}") from err

    def stop(self, timeout: float = 5.0) -> int | None:
        """Stop the child within about ``2 * timeout`` s; returns its exit code (or None)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return None
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if proc.poll() is not None:
                break
            try:
                proc.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=timeout if sig != signal.SIGKILL else 2.0)
            except subprocess.TimeoutExpired:
                continue
        return proc.poll()


class RestartGuard:
    """Allows a restart at most once per ``min_interval`` seconds of ``clock`` time."""

    def __init__(self, min_interval: float = 2.0, clock: Callable[[], float] = time.monotonic):
        self.min_interval = float(min_interval)
        self._clock = clock
        self._last: float | None = None

    def allow(self) -> bool:
        now = self._clock()
        if self._last is not None and now - self._last < self.min_interval:
            return False
        self._last = now
        return True
