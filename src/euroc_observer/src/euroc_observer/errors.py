"""The exception family of euroc_observer."""


class ObserverError(Exception):
    """Base of the package's errors."""


class RelayError(ObserverError):
    """A telemetry message that cannot be relayed as joint states."""


class ModelError(ObserverError):
    """A description that gives no robot model, or a robot_state_publisher that fails."""
