"""The exception family of euroc_sim.

``SimError`` is the root; ``SceneError`` reports a scene file that cannot be used (which
file, which dotted key, what is wrong); ``RequestError`` reports a malformed or
ill-timed request to the interface, which the nodes turn into ``error_message``.
"""

from __future__ import annotations


class SimError(Exception):
    """Root of every error the simulator raises on purpose."""


class SceneError(SimError):
    """A scene file that is malformed, incomplete or inconsistent.

    ``file`` is the path of the file at fault (the scene itself or one of its includes),
    ``key`` the dotted key path inside it (``internal_description.objects.red_cube.start_pose``;
    empty when the whole file is at fault), ``message`` what is wrong.
    """

    def __init__(self, file, key: str, message: str):
        self.file = str(file)
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.file or "<scene>"
        what = f" [{self.key}]" if self.key else ""
        return f"{where}{what}: {self.message}"

    def __reduce__(self):
        return (type(self), (self.file, self.key, self.message))


class RequestError(SimError):
    """A request to the simulator that cannot be served (the text is the error_message)."""

    def __init__(self, message: str):
        self.message = message
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (self.message,))
