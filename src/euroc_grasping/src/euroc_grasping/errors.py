"""The exception family of euroc_grasping (misuse; expected failures are results)."""


class GraspingError(ValueError):
    """A request the grasping core cannot work with; the message says which part."""
