"""The exception family of euroc_state_machine."""


class StateMachineError(Exception):
    """Base of the package's errors."""


class SceneStartError(StateMachineError):
    """A scene could not be started (or its description was unusable)."""

    def __init__(self, scene: str, message: str):
        self.scene = scene
        self.message = message
        super().__init__(f"starting scene '{scene}': {message}")


class SceneStopError(StateMachineError):
    """The running scene could not be stopped."""

    def __init__(self, message: str):
        self.message = message
        super().__init__(f"stopping the scene: {message}")


class TransportError(StateMachineError):
    """The task selector could not be reached (raised by the callables; retried)."""
