"""Node parameters read with the type of their default.

`coerce` (ROS-free) checks a value read from the parameter server against its default's
type: a bool wants true/false (or the strings "true"/"false"), an integer an integer (or a
float with no fraction), a number a finite int or float, a string a string (or a number:
roslaunch reads value="123" as one), a tuple a list of finite numbers. `param`
reads a parameter with it and, as the vision node does, names a value of the wrong type in
a warning and uses the default instead of converting it silently (``bool("false")`` is True).

Every node's parameters and their defaults live in one file, ``<package>/config/<node>.yaml``:
its launch file loads it, `load_defaults` reads it (ROS-free) and `node_params` reads each of
its parameters from the node's private namespace with the file's value as the default, so
the code holds no default of its own. A nested mapping names parameters with ``/``
(``scene: {leaf: 0.005}`` is ``~scene/leaf``).
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from pathlib import Path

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


def load_defaults(path) -> dict:
    """The parameters of a node's config file as ``{name: default}``; nested mappings are
    flattened with ``/``; lists become tuples (as `coerce` wants them). ValueError naming the
    file when it is missing, not YAML, not a mapping, or holds a value that is no scalar or
    list of numbers."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"{path}: cannot read the node's parameters: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: wants a mapping of parameter names to defaults")
    out: dict = {}
    _flatten(path, data, "", out)
    return out


def _flatten(path: Path, data: dict, prefix: str, out: dict) -> None:
    for key, value in data.items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"{path}: parameter name {key!r} is not a string")
        name = prefix + key
        if isinstance(value, dict):
            _flatten(path, value, name + "/", out)
        elif isinstance(value, list):
            out[name] = coerce(f"{path}: {name}", value, ())
        elif value is None or isinstance(value, (bool, int, float, str)):
            out[name] = value
        else:
            raise ValueError(f"{path}: {name}: {value!r} is not a parameter value")


def config_path(package: str, node: str) -> Path:
    """``<package>/config/<node>.yaml`` of a ROS package on ROS_PACKAGE_PATH."""
    import rospkg

    return Path(rospkg.RosPack().get_path(package)) / "config" / f"{node}.yaml"


def node_params(package: str, node: str, warn=None) -> dict:
    """Every parameter of ``<package>/config/<node>.yaml`` read from the node's private
    namespace as its default's type (`param`); a private parameter the file does not name
    is reported through ``warn`` (rospy.logwarn) as unknown and ignored."""
    import rospy

    warn = warn or rospy.logwarn
    path = config_path(package, node)
    defaults = load_defaults(path)
    values = {name: param(f"~{name}", default, warn) for name, default in defaults.items()}
    private = rospy.get_name().rstrip("/") + "/"
    for full in rospy.get_param_names():
        name = full[len(private) :] if full.startswith(private) else None
        if name is not None and name not in defaults:
            warn("parameter ~%s is not one of %s's and is ignored", name, path.name)
    return values
