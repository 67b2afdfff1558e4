"""The exception family of euroc_motion (misuse; expected failures are status results)."""


class MotionError(Exception):
    """A request or a call that is malformed (wrong sizes, unknown group, bad numbers)."""
