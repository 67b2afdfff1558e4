"""The scene library: finds, reads, merges and validates the scene files.

A scene file is YAML (read with ``yaml.safe_load`` only) with three top-level keys:

- ``includes``: a list of paths, relative to the including file, of shared files that
  carry ``public_description`` and/or ``internal_description`` (and their own
  ``includes``).  Includes are deep-merged in list order (a later include wins over an
  earlier one) and the including file's own keys win over all its includes; mappings
  merge key by key, anything else (lists, numbers, strings) is replaced whole.
- ``public_description``: what ``start_simulator`` returns (validated by
  ``euroc_description.description.TaskDescription``).
- ``internal_description``: what only the simulator knows (true start poses, hidden
  obstacles, noise, calibration errors, axis ranges, physics, conveyor randomness),
  validated here.

The full schema is in ``docs/scene_schema.md``.  Scene files live directly in a scene
directory (``<dir>/<name>.yml``); files below ``<dir>/common/`` (or any sub-directory)
are includes, never scenes.  Of several directories holding the same scene name, the
one given last wins (the built-in directory comes first), so a test or a user can shadow
a built-in scene.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from euroc_description.description import MAX_MAGNITUDE
from euroc_sim.errors import SceneError

BUILTIN_SCENE_DIR: Path = Path(__file__).resolve().parent.parent.parent / "scenes"
SCENE_SUFFIXES: tuple[str, ...] = (".yml", ".yaml")
SCENE_NAME_RE = re.compile(r"^[A-Za-z0-9_]+$")

TOP_LEVEL_KEYS: tuple[str, ...] = ("includes", "public_description", "internal_description")
INTERNAL_KEYS: tuple[str, ...] = (
    "objects",
    "obstacles",
    "two_axes_table",
    "sensors",
    "calibration_errors",
    "physics",
    "conveyor_belt",
)
# Key names that only the internal part may hold; their presence in the public part is
# a leak and refused.
INTERNAL_ONLY_NAMES: frozenset[str] = frozenset(
    {"start_pose", "obstacles", "noise", "calibration_errors", "range", "physics"}
)
RGB_CAMERAS: tuple[str, ...] = ("scene_rgb_cam", "tcp_rgb_cam")
DEPTH_CAMERAS: tuple[str, ...] = ("scene_depth_cam", "tcp_depth_cam")
CAMERAS: tuple[str, ...] = RGB_CAMERAS + DEPTH_CAMERAS
CALIBRATION_KEYS: tuple[str, ...] = ("robot_base", "mast_base", *CAMERAS)
AXIS_RANGE_MAX: float = 0.92
DROP_DISTRIBUTIONS: tuple[str, ...] = ("uniform",)
SPEED_PROFILES: tuple[str, ...] = ("linear",)
FRICTION_KEYS: tuple[str, ...] = ("default", "gripper_finger")
MAX_INCLUDE_DEPTH: int = 16

_Path = tuple  # a key path: tuple of str (mapping keys) and int (list indices)


def dotted(path: _Path) -> str:
    """``("a", "b", 0, "c")`` → ``"a.b[0].c"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


@dataclass(frozen=True)
class Scene:
    """One loaded, validated scene.

    ``public`` and ``internal`` are the merged parts (includes resolved); ``description``
    is the ``TaskDescription`` of the public part; ``public_yaml`` is the text that
    ``start_simulator`` returns (``yaml.safe_dump`` of ``public``).
    """

    name: str
    path: Path
    public: dict
    internal: dict
    description: object = field(repr=False)
    public_yaml: str = field(repr=False)
    files: tuple[Path, ...] = ()  # the scene file and every file it includes

    def start_pose(self, obj: str) -> list[float]:
        """The true start pose of object ``obj`` ([6], world frame)."""
        return list(self.internal["objects"][obj]["start_pose"])


class SceneLibrary:
    """The built-in scenes plus those of ``scene_dirs`` (later directories win)."""

    def __init__(self, scene_dirs=()):
        if isinstance(scene_dirs, str | Path):
            scene_dirs = (scene_dirs,)
        self._dirs: tuple[Path, ...] = (BUILTIN_SCENE_DIR, *(Path(d) for d in scene_dirs))

    @property
    def dirs(self) -> tuple[Path, ...]:
        return self._dirs

    def _index(self) -> dict[str, Path]:
        index: dict[str, Path] = {}
        for d in self._dirs:
            if not d.is_dir():
                continue
            for p in sorted(d.iterdir()):
                if p.is_file() and p.suffix in SCENE_SUFFIXES:
                    index[p.stem] = p
        return index

    def names(self) -> list[str]:
        """The names of all scenes, sorted (files with an invalid name are left out)."""
        return sorted(n for n in self._index() if SCENE_NAME_RE.match(n))

    def path(self, name: str) -> Path:
        index = self._index()
        if name not in index or not SCENE_NAME_RE.match(name):
            known = ", ".join(sorted(n for n in index if SCENE_NAME_RE.match(n)))
            raise SceneError("", "scene_name", f"unknown scene {name!r}; known scenes: {known}")
        return index[name]

    def load(self, name: str) -> Scene:
        """Read, merge and validate scene ``name``; raises SceneError."""
        if not isinstance(name, str) or not name:
            raise SceneError("", "scene_name", "the scene name must be a non-empty string")
        return load_scene_file(self.path(name), name)

    def errors(self) -> list[tuple[str, str]]:
        """(file, message) for every scene file that fails to load."""
        out: list[tuple[str, str]] = []
        for stem, p in sorted(self._index().items()):
            if not SCENE_NAME_RE.match(stem):
                out.append((str(p), f"invalid scene name {stem!r} (letters, digits, _)"))
                continue
            try:
                load_scene_file(p, stem)
            except SceneError as err:
                what = f"{err.key}: " if err.key else ""
                out.append((err.file or str(p), what + err.message))
        return out


# --- reading and merging ------------------------------------------------------------------


class _Tree:
    """Merged content of a file and its includes, with the file each key came from."""

    def __init__(self):
        self.data: dict = {"public_description": {}, "internal_description": {}}
        self.origin: dict[_Path, Path] = {}
        self.files: list[Path] = []

    def merge(self, data: dict, origin: dict[_Path, Path]) -> None:
        _deep_merge(self.data, data)
        self.origin.update(origin)

    def file_of(self, path: _Path, default: Path) -> Path:
        """The file that set the entry at ``path``; ``default`` if there is no such entry
        (a missing key is the fault of the scene that lacks it)."""
        node = self.data
        for part in path:
            try:
                node = node[part]
            except (KeyError, IndexError, TypeError):
                return default
        for n in range(len(path), 0, -1):
            f = self.origin.get(tuple(path[:n]))
            if f is not None:
                return f
        return default


def _deep_merge(dst: dict, src: dict) -> None:
    for key, value in src.items():
        if isinstance(value, dict) and isinstance(dst.get(key), dict):
            _deep_merge(dst[key], value)
        else:
            dst[key] = copy.deepcopy(value)


def _origins(tree, file: Path, prefix: _Path, out: dict) -> None:
    if isinstance(tree, dict):
        for key, value in tree.items():
            path = (*prefix, key)
            out[path] = file
            _origins(value, file, path, out)


def read_text(path: Path, error=SceneError) -> str:
    """A YAML file's text; ``error`` (a SceneError kind) naming the file if it cannot be
    read as UTF-8 text (the scene files and the fault schedules alike)."""
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise error(path, "", f"cannot read the file: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise error(path, "", f"the file is not UTF-8 text: {err.reason}") from None


def yaml_problem(err: yaml.YAMLError) -> str:
    """What safe_load said, as "malformed YAML at line L, column C: problem"."""
    mark = getattr(err, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    return f"malformed YAML{where}: {problem}"


def _read_yaml(path: Path):
    text = read_text(path)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        key = dotted(_yaml_key_at(text, getattr(err, "problem_mark", None)))
        raise SceneError(path, key, yaml_problem(err)) from None


def _yaml_key_at(text: str, mark) -> _Path:
    """The key path of the last node that starts before ``mark`` (where the YAML broke
    off, or the node it cannot construct, such as a ``!!python/...`` tag), from the
    parser's events alone: nothing is constructed."""
    stack: list[list] = []  # per open collection: [kind, its current key or index, key next]
    found: _Path = ()

    def here() -> _Path:
        return tuple(k for kind, k, _ in stack if kind != "skip" and k is not None)

    def before(ev) -> bool:
        return mark is None or (ev.start_mark.line, ev.start_mark.column) <= (
            mark.line,
            mark.column,
        )

    try:
        for ev in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(ev, yaml.CollectionEndEvent):
                kind = stack.pop()[0]
                if stack and stack[-1][0] == "map" and kind != "skip":
                    stack[-1][2] = True  # the mapping's value ended: a key comes next
                continue
            if not isinstance(ev, yaml.NodeEvent) or not before(ev):
                if isinstance(ev, yaml.NodeEvent):
                    break
                continue
            parent = stack[-1] if stack else None
            collection = isinstance(ev, yaml.CollectionStartEvent)
            if parent is not None and parent[0] == "map" and parent[2]:
                parent[1] = ev.value if isinstance(ev, yaml.ScalarEvent) else "?"
                parent[2] = False
                found = here()
                if collection:  # a key that is a collection: not followed inside
                    stack.append(["skip", None, False])
                continue
            if parent is not None and parent[0] == "seq":
                parent[1] = 0 if parent[1] is None else parent[1] + 1
            found = here()
            if isinstance(ev, yaml.MappingStartEvent):
                stack.append(["map", None, True])
            elif isinstance(ev, yaml.SequenceStartEvent):
                stack.append(["seq", None, False])
            elif parent is not None and parent[0] == "map":
                parent[2] = True
    except yaml.YAMLError:
        pass  # the parse broke off: where it got to is the answer
    return found


def _read_tree(path: Path, stack: tuple[Path, ...]) -> _Tree:
    raw = _read_yaml(path)
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise SceneError(path, "", f"the top level must be a mapping, got {type(raw).__name__}")
    for key in raw:
        if key not in TOP_LEVEL_KEYS:
            raise SceneError(
                path, str(key), f"unknown top-level key; allowed: {', '.join(TOP_LEVEL_KEYS)}"
            )
    tree = _Tree()
    tree.files.append(path)
    includes = raw.get("includes")
    if includes is None:
        includes = []
    if not isinstance(includes, list):
        raise SceneError(path, "includes", "must be a list of relative file paths")
    for i, inc in enumerate(includes):
        key = f"includes[{i}]"
        if not isinstance(inc, str) or not inc.strip():
            raise SceneError(path, key, f"must be a relative file path, got {inc!r}")
        if Path(inc).is_absolute():
            raise SceneError(path, key, f"include {inc!r} must be relative to the including file")
        target = (path.parent / inc).resolve()
        if target in stack or target == path:
            chain = " -> ".join(p.name for p in (*stack, path, target))
            raise SceneError(path, key, f"include cycle: {chain}")
        if len(stack) >= MAX_INCLUDE_DEPTH:
            raise SceneError(path, key, f"includes nested deeper than {MAX_INCLUDE_DEPTH}")
        if not target.is_file():
            raise SceneError(path, key, f"included file {inc!r} not found (looked for {target})")
        sub = _read_tree(target, (*stack, path))
        tree.merge(sub.data, sub.origin)
        tree.files.extend(f for f in sub.files if f not in tree.files)
    own: dict = {}
    for part in ("public_description", "internal_description"):
        value = raw.get(part)
        if value is None:
            continue
        if not isinstance(value, dict):
            raise SceneError(path, part, f"must be a mapping, got {type(value).__name__}")
        own[part] = value
    origin: dict[_Path, Path] = {}
    _origins(own, path, (), origin)
    tree.merge(own, origin)
    return tree


def load_scene_file(path, name: str | None = None) -> Scene:
    """Load and validate one scene file (``name`` defaults to the file's stem)."""
    path = Path(path).resolve()
    name = name or path.stem
    tree = _read_tree(path, ())
    checker = _Checker(path, tree)
    public = tree.data["public_description"]
    internal = tree.data["internal_description"]
    if not public:
        raise SceneError(path, "public_description", "the scene has no public description")
    checker.no_leak(public, ("public_description",))
    description = _describe(public, path, tree)
    checker.internal(internal, public)
    public_yaml = yaml.safe_dump(public, sort_keys=False, default_flow_style=None)
    return Scene(
        name=name,
        path=path,
        public=public,
        internal=internal,
        description=description,
        public_yaml=public_yaml,
        files=tuple(tree.files),
    )


def _describe(public: dict, path: Path, tree: _Tree):
    """The TaskDescription of the public part (None while that module does not exist)."""
    try:
        from euroc_description.description import TaskDescription
    except ModuleNotFoundError as err:  # pragma: no cover - until the module lands
        if err.name in ("euroc_description", "euroc_description.description"):
            return None
        raise
    from euroc_description.errors import DescriptionError

    try:
        return TaskDescription.from_dict(copy.deepcopy(public), str(path))
    except DescriptionError as err:
        key_path = _parse_key(err.key)
        full = ("public_description", *key_path)
        file = tree.file_of(full, path)
        raise SceneError(file, dotted(full), err.message) from None


def _parse_key(key: str) -> _Path:
    out: list = []
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key or ""):
        out.append(int(part[1:-1]) if part.startswith("[") else part)
    return tuple(out)


# --- validation of the internal part ---------------------------------------------------------


class _Checker:
    def __init__(self, path: Path, tree: _Tree):
        self.path = path
        self.tree = tree

    def fail(self, key: _Path, message: str):
        raise SceneError(self.tree.file_of(key, self.path), dotted(key), message)

    # scalars and vectors
    def number(self, v, key, lo=None, hi=None, lo_open=False) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            self.fail(key, f"must be a number, got {type(v).__name__} {v!r}")
        if not math.isfinite(v):
            self.fail(key, f"must be finite, got {v!r}")
        if abs(v) > MAX_MAGNITUDE:
            self.fail(key, f"must be within ±{MAX_MAGNITUDE:g}, got {v!r}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            self.fail(key, f"must be {'>' if lo_open else '>='} {lo}, got {v!r}")
        if hi is not None and v > hi:
            self.fail(key, f"must be <= {hi}, got {v!r}")
        return float(v)

    def vector(self, v, n: int, key, lo=None, hi=None) -> list[float]:
        if not isinstance(v, list) or len(v) != n:
            got = f"{len(v)} entries" if isinstance(v, list) else type(v).__name__
            self.fail(key, f"must be a list of {n} numbers, got {got}")
        return [self.number(x, (*key, i), lo, hi) for i, x in enumerate(v)]

    def mapping(self, v, key, allowed=None, required=()) -> dict:
        if not isinstance(v, dict):
            self.fail(key, f"must be a mapping, got {type(v).__name__}")
        for k in v:
            if not isinstance(k, str):
                self.fail(key, f"keys must be strings, got {k!r}")
            if allowed is not None and k not in allowed:
                self.fail((*key, k), f"unknown key; allowed: {', '.join(allowed)}")
        for k in required:
            if k not in v:
                self.fail((*key, k), "missing")
        return v

    def string(self, v, key) -> str:
        if not isinstance(v, str) or not v.strip():
            self.fail(key, f"must be a non-empty string, got {v!r}")
        return v

    def color(self, v, key) -> str:
        if not isinstance(v, str) or not re.fullmatch(r"(#|0x)?[0-9a-fA-F]{6}", v.strip()):
            self.fail(key, f"must be a hex colour string like 'ff0000', got {v!r}")
        return v

    # structure
    def no_leak(self, tree, key) -> None:
        if isinstance(tree, dict):
            for k, v in tree.items():
                if k in INTERNAL_ONLY_NAMES:
                    self.fail((*key, k), "internal key in the public part")
                self.no_leak(v, (*key, k))
        elif isinstance(tree, list):
            for i, v in enumerate(tree):
                self.no_leak(v, (*key, i))

    def shapes(self, v, key) -> None:
        if not isinstance(v, list) or not v:
            self.fail(key, "must be a non-empty list of shapes")
        for i, s in enumerate(v):
            k = (*key, i)
            self.mapping(s, k)
            kind = s.get("type")
            if kind == "box":
                self.mapping(s, k, ("type", "size", "pose", "density"), ("size", "pose"))
                self.vector(s["size"], 3, (*k, "size"), lo=0.0)
                if min(s["size"]) <= 0.0:
                    self.fail((*k, "size"), "every side must be > 0")
            elif kind == "cylinder":
                self.mapping(
                    s, k, ("type", "radius", "length", "pose", "density"), ("radius", "length")
                )
                self.number(s["radius"], (*k, "radius"), lo=0.0, lo_open=True)
                self.number(s["length"], (*k, "length"), lo=0.0, lo_open=True)
            else:
                self.fail((*k, "type"), f"must be 'box' or 'cylinder', got {kind!r}")
            self.vector(s.get("pose"), 6, (*k, "pose"))
            if "density" in s:
                self.number(s["density"], (*k, "density"), lo=0.0, lo_open=True)

    def internal(self, internal: dict, public: dict) -> None:
        root = ("internal_description",)
        self.mapping(internal, root, INTERNAL_KEYS)
        names = (
            set(public.get("objects") or {}) if isinstance(public.get("objects"), dict) else set()
        )

        objects = internal.get("objects") or {}
        self.mapping(objects, (*root, "objects"))
        for obj in sorted(names):
            if obj not in objects:
                self.fail((*root, "objects", obj, "start_pose"), "every public object needs one")
        for obj, spec in objects.items():
            k = (*root, "objects", obj)
            if obj not in names:
                self.fail(k, "no public object of that name")
            self.mapping(spec, k, ("start_pose",), ("start_pose",))
            self.vector(spec["start_pose"], 6, (*k, "start_pose"))

        obstacles = internal.get("obstacles") or {}
        self.mapping(obstacles, (*root, "obstacles"))
        for obs, spec in obstacles.items():
            k = (*root, "obstacles", obs)
            if obs in names:
                self.fail(k, "an obstacle must not share its name with an object")
            allowed = ("color", "description", "surface_material", "shape", "start_pose")
            self.mapping(spec, k, allowed, ("color", "shape", "start_pose"))
            self.color(spec["color"], (*k, "color"))
            for text in ("description", "surface_material"):
                if text in spec:
                    self.string(spec[text], (*k, text))
            self.shapes(spec["shape"], (*k, "shape"))
            self.vector(spec["start_pose"], 6, (*k, "start_pose"))

        self._axes(internal, public, root)
        self._sensors(internal, root)

        errors = internal.get("calibration_errors")
        if errors is not None:
            self.mapping(errors, (*root, "calibration_errors"), CALIBRATION_KEYS)
            for name, value in errors.items():
                self.vector(value, 6, (*root, "calibration_errors", name))

        physics = internal.get("physics")
        if physics is not None:
            k = (*root, "physics")
            self.mapping(physics, k, ("time_step", "gravity", "friction"))
            if "time_step" in physics:
                self.number(physics["time_step"], (*k, "time_step"), 0.0, 0.01, lo_open=True)
            if "gravity" in physics:
                self.number(physics["gravity"], (*k, "gravity"), 0.0, 100.0, lo_open=True)
            if "friction" in physics:
                self.mapping(physics["friction"], (*k, "friction"), FRICTION_KEYS)
                for mat, mu in physics["friction"].items():
                    self.number(mu, (*k, "friction", mat), 0.0, 10.0)

        self._conveyor(internal, public, root)

    def _axes(self, internal, public, root) -> None:
        axes = internal.get("two_axes_table")
        if axes is None:
            return
        k = (*root, "two_axes_table")
        self.mapping(axes, k, ("range",))
        if "range" not in axes:
            return
        rng = self.vector(axes["range"], 2, (*k, "range"), 0.0, AXIS_RANGE_MAX)
        speed = (public.get("two_axes_table") or {}).get("speed_limit")
        if isinstance(speed, list) and len(speed) == 2:
            for i, (r, s) in enumerate(zip(rng, speed, strict=True)):
                if isinstance(s, int | float) and (r == 0.0) != (s == 0.0):
                    self.fail(
                        (*k, "range", i),
                        f"an axis is locked by range 0 together with public speed_limit 0 "
                        f"(range {r}, speed_limit {s})",
                    )

    def _sensors(self, internal, root) -> None:
        sensors = internal.get("sensors")
        if sensors is None:
            return
        self.mapping(sensors, (*root, "sensors"), CAMERAS)
        for cam, spec in sensors.items():
            k = (*root, "sensors", cam)
            self.mapping(spec, k, ("noise",))
            noise = spec.get("noise")
            if noise is None:
                continue
            kind = "depth" if cam in DEPTH_CAMERAS else "rgb"
            self.mapping(noise, (*k, "noise"), (kind,))
            if kind in noise:
                hi = 1.0 if kind == "depth" else 255.0
                self.number(noise[kind], (*k, "noise", kind), 0.0, hi)

    def _conveyor(self, internal, public, root) -> None:
        belt = internal.get("conveyor_belt")
        if belt is None:
            return
        k = (*root, "conveyor_belt")
        if "conveyor_belt" not in public:
            self.fail(k, "the public part has no conveyor_belt")
        allowed = (
            "friction",
            "drop_seed",
            "drop_distribution",
            "drop_yaw_deviation",
            "drop_height",
            "upstream_length",
            "speed_profile",
        )
        self.mapping(belt, k, allowed)
        for name, hi in (
            ("friction", 10.0),
            ("drop_yaw_deviation", math.pi),
            ("drop_height", 1.0),
            ("upstream_length", 1.0),
        ):
            if name in belt:
                self.number(belt[name], (*k, name), 0.0, hi)
        seed = belt.get("drop_seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            self.fail((*k, "drop_seed"), f"must be a non-negative integer or null, got {seed!r}")
        for name, choices in (
            ("drop_distribution", DROP_DISTRIBUTIONS),
            ("speed_profile", SPEED_PROFILES),
        ):
            if name in belt and belt[name] not in choices:
                self.fail((*k, name), f"must be one of {', '.join(choices)}, got {belt[name]!r}")
