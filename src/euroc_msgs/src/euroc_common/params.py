"""Node parameters read with the type of their default.

`coerce` (ROS-free) checks a value read from the parameter server against its default's
type: a bool wants true/false (or the strings "true"/"false"), an integer an integer (or a
float with no fraction), a number a finite int or float, a string a string (or a number:
roslaunch reads value="123" as one), a tuple a list of finite numbers. `param`
reads a parameter with it and, as the vision node does, names a value of the wrong type in
a warning and uses the default instead of converting it silently (``bool("false")`` is True).
"""

from __future__ import annotations

import math
from numbers import Integral, Real

from euroc_common.errors import ConversionError

_WANTS = {bool: "true or false", int: "an integer", float: "a finite number", str: "a string"}


def coerce(name: str, value, default):
    """``value`` as the type of ``default``; ConversionError (naming ``name``) if it is not
    one. A ``None`` default takes any value."""
    if default is None:
        return value
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"
    elif isinstance(default, int):
        if isinstance(value, Integral) and not isinstance(value, bool):
            return int(value)
        if isinstance(value, float) and math.isfinite(value) and value == int(value):
            return int(value)
    elif isinstance(default, float):
        if isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value):
            return float(value)
    elif isinstance(default, str):
        if isinstance(value, str):
            return value
        if isinstance(value, Real) and not isinstance(value, bool):
            return str(value)  # roslaunch reads value="123" as a number
    elif isinstance(default, tuple):
        if isinstance(value, (list, tuple)) and all(
            isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v) for v in value
        ):
            return tuple(float(v) for v in value)
        raise ConversionError(name, f"wants a list of finite numbers, got {value!r}")
    else:
        return value
    wants = _WANTS.get(type(default), type(default).__name__)
    raise ConversionError(name, f"wants {wants}, got {value!r} ({type(value).__name__})")


def param(name: str, default, warn=None):
    """The parameter ``name`` (rospy.get_param) as the type of ``default``; the default,
    with a warning through ``warn`` (rospy.logwarn), when it is set with another type."""
    import rospy

    value = rospy.get_param(name, default)
    try:
        return coerce(rospy.resolve_name(name), value, default)
    except ConversionError as exc:
        (warn or rospy.logwarn)("parameter %s: its default %r is used", exc, default)
        return default
