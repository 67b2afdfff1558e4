"""Scene variants: seeded, validated perturbations of the task 1-4 scenes.

ROS-free. A variant is a self-contained scene file (includes flattened: one YAML with
``public_description`` and ``internal_description``) that ``SceneLibrary([out_dir])``
loads, named ``<scene>_var<seed>`` (``<scene>_identity`` for ``--identity``), with its
``task_name`` and ``log_filename`` renamed so that the logs of variants never collide.
Variants are scenes that nobody tuned for: other positions, turns, sizes and colours in
the same schema, brought in through ``scene_dirs``.

What a variant changes (ranges are the ``Limits`` defaults):

- objects: start x and y shifted by up to ±5 cm each, turned about the vertical by a
  yaw uniform in [-π, π) (turning about world z keeps any roll/pitch, so every object
  keeps resting on the same face); scaled as a whole (box sizes, cylinder radius and
  length, the shape offsets inside a compound) by a factor in [0.9, 1.1], capped so that
  its grippable width (the narrowest box side or cylinder diameter of its shapes) stays
  within the gripper's opening minus 5 mm and its mass (densities kept) within 0.05-0.6 kg;
  the start z follows so that the lowest point is on the table top; the colours are a
  random assignment of distinct palette colours (``euroc_description.colors``), never an
  obstacle's or the table's; the colour word of the object's name and description and
  the "N cm" sizes of its description follow;
- target zones: shifted by up to ±3 cm in x and y, pairing with their objects kept;
- obstacles (task 4): shifted by up to ±2 cm in x and y.

A candidate is rejected and drawn again (at most ``Limits.max_tries`` times, then a
``VariantError``) unless, on footprint circles (each shape's footprint covered by a chain
of circles), objects keep > 3 cm from each other, > 2 cm from every target zone and
≥ 0.25 m from obstacles; every footprint lies on the table (2 cm in from its edge) and
> 0.25 m from the arm base; zones stay on the table, > 0.3 m apart, ≥ 0.25 m from
obstacles; every object can still be set down in its zone at some yaw clear of the
others; with locked axes every start and zone centre is 0.3-0.75 m from the arm base.
Every written file is loaded back with ``load_scene_file`` before it is kept.

Same scene, seed and limits → byte-identical files. Tasks 5 and 6 (puzzle fixture,
conveyor belt) are refused; ``--identity`` flattens any scene.

CLI::

    python -m euroc_eval.variants --scene task1_v1 [--scene ...] --seed N --out DIR \\
        [--count K] [--identity] [--hard] [--scene-dirs D ...]
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import random
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from euroc_description import robot
from euroc_description.colors import NAMED_COLORS, color_name_of, normalize_hex
from euroc_description.poses import pose_to_matrix

# The table's colour in the simulator (euroc_sim.world: rgb 0.55, 0.5, 0.45): not in the
# palette, but excluded all the same should the palette ever grow.
TABLE_COLOR: str = "8c8073"
OUT_OF_SCOPE: dict[str, str] = {
    "puzzle_fixture": "task 5, the puzzle",
    "conveyor_belt": "task 6, the conveyor belt",
}


class VariantError(ValueError):
    """A scene that cannot be varied (out of scope, or no valid draw within the tries)."""


@dataclass(frozen=True)
class Limits:
    """Ranges of the perturbations and the margins of the validation (m, rad, kg)."""

    xy_shift: float = 0.05  # object start x, y: ± this
    yaw_range: float = math.pi  # object yaw: + uniform in [-this, this)
    scale_range: tuple[float, float] = (0.9, 1.1)  # whole-object scale factor
    zone_shift: float = 0.03  # target zone x, y: ± this
    obstacle_shift: float = 0.02  # obstacle x, y: ± this
    grip_margin: float = 0.005  # grippable width <= GRIPPER_MAX_OPENING - this
    mass_range: tuple[float, float] = (0.05, 0.6)  # an object's mass (kg)
    object_gap: float = 0.03  # between two objects' footprints
    zone_gap: float = 0.02  # between an object's footprint and a zone circle
    obstacle_gap: float = 0.25  # between an obstacle and an object footprint or a zone
    place_gap: float = 0.02  # an object set down in its zone vs the others
    table_margin: float = 0.02  # footprints this far inside the table's edge
    base_clearance: float = 0.25  # footprints this far from the arm base
    reach: tuple[float, float] = (0.3, 0.75)  # locked axes: centre distance from the base
    zone_separation: float = 0.3  # between zone centres
    max_tries: int = 2000


DEFAULT_LIMITS = Limits()


# --- geometry ------------------------------------------------------------------------------


def _shape_frame(shape: dict, pose) -> np.ndarray:
    return pose_to_matrix(pose) @ pose_to_matrix(shape.get("pose", [0.0] * 6))


def _half_extents(shape: dict) -> tuple[float, float, float]:
    if shape["type"] == "box":
        return tuple(float(s) / 2.0 for s in shape["size"])
    r = float(shape["radius"])
    return (r, r, float(shape["length"]) / 2.0)


def lowest_z(shapes: list[dict], pose) -> float:
    """The lowest point (world z) of an object's shapes at ``pose``."""
    low = math.inf
    for s in shapes:
        T = _shape_frame(s, pose)
        R, cz = T[:3, :3], float(T[2, 3])
        if s["type"] == "box":
            h = _half_extents(s)
            z = cz - sum(abs(R[2, i]) * h[i] for i in range(3))
        else:
            az = float(R[2, 2])
            z = cz - float(s["length"]) / 2.0 * abs(az)
            z -= float(s["radius"]) * math.sqrt(max(0.0, 1.0 - az * az))
        low = min(low, z)
    return low


def footprint_circles(shapes: list[dict], pose) -> list[tuple[float, float, float]]:
    """Circles ``(x, y, r)`` that cover the table-plane footprint of the shapes at ``pose``.

    An upright cylinder is its own circle. Any other shape's footprint lies in an oriented
    rectangle (half-length a along the longest projected axis, half-width b), covered by
    ceil(a / b) circles along its length.
    """
    out: list[tuple[float, float, float]] = []
    for s in shapes:
        T = _shape_frame(s, pose)
        R, c = T[:3, :3], T[:2, 3]
        if s["type"] == "cylinder" and abs(R[2, 2]) > 1.0 - 1e-9:
            out.append((float(c[0]), float(c[1]), float(s["radius"])))
            continue
        h = _half_extents(s)
        e = [R[:2, i] * h[i] for i in range(3)]
        longest = max(e, key=lambda v: float(np.hypot(*v)))
        norm = float(np.hypot(*longest))
        if norm < 1e-12:
            out.append((float(c[0]), float(c[1]), 0.0))
            continue
        u = longest / norm
        v = np.array([-u[1], u[0]])
        a = sum(abs(float(ei @ u)) for ei in e)
        b = max(sum(abs(float(ei @ v)) for ei in e), 1e-4)
        n = max(1, math.ceil(a / b - 1e-9))
        r = math.hypot(b, a / n)
        for k in range(n):
            p = c + u * (-a + (2 * k + 1) * a / n)
            out.append((float(p[0]), float(p[1]), r))
    return out


def circles_gap(A, B) -> float:
    """The smallest distance between two sets of circles (negative: they overlap)."""
    return min(math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2] for a in A for b in B)


def grippable_width(shapes: list[dict]) -> float:
    """The narrowest width the gripper can close across: min box side or cylinder diameter."""
    return min(
        min(float(x) for x in s["size"]) if s["type"] == "box" else 2.0 * float(s["radius"])
        for s in shapes
    )


def shapes_mass(shapes: list[dict]) -> float:
    """Mass of the shapes (kg) from their volumes and densities (kg/m³)."""
    total = 0.0
    for s in shapes:
        if s["type"] == "box":
            vol = float(np.prod([float(x) for x in s["size"]]))
        else:
            vol = math.pi * float(s["radius"]) ** 2 * float(s["length"])
        total += vol * float(s.get("density", 1000.0))
    return total


# --- the layout check ----------------------------------------------------------------------


def _axes_locked(public: dict, internal: dict) -> bool:
    rng = (internal.get("two_axes_table") or {}).get("range")
    speed = (public.get("two_axes_table") or {}).get("speed_limit")
    return rng == [0.0, 0.0] or rng == [0, 0] or speed in ([0.0, 0.0], [0, 0])


def _on_table(circles, half_x: float, half_y: float, margin: float) -> bool:
    return all(
        abs(x) + r <= half_x - margin and abs(y) + r <= half_y - margin for x, y, r in circles
    )


@dataclass(frozen=True)
class _Layout:
    """A scene's merged parts as the layout rules see them: the objects' start poses, the
    footprints (objects, obstacles, zone circles), the table's half sizes and the arm base."""

    objects: dict
    zones: dict
    starts: dict
    hx: float
    hy: float
    base: list[float]
    locked: bool
    obj_fp: dict
    obs_fp: dict
    zone_fp: dict
    limits: Limits

    @property
    def base_circle(self) -> list[tuple[float, float, float]]:
        return [(self.base[0], self.base[1], 0.0)]

    @classmethod
    def of(cls, public: dict, internal: dict, limits: Limits) -> _Layout:
        objects = public.get("objects") or {}
        zones = public.get("target_zones") or {}
        obstacles = internal.get("obstacles") or {}
        starts = {n: internal["objects"][n]["start_pose"] for n in objects}
        size = (public.get("table") or {}).get("size", robot.TABLE_SIZE_DEFAULT)
        base = [float(v) for v in (public.get("robot") or {}).get("pose", [0.0] * 6)[:2]]
        return cls(
            objects=objects,
            zones=zones,
            starts=starts,
            hx=float(size[0]) / 2.0,
            hy=float(size[1]) / 2.0,
            base=base,
            locked=_axes_locked(public, internal),
            obj_fp={n: footprint_circles(o["shape"], starts[n]) for n, o in objects.items()},
            obs_fp={
                n: footprint_circles(o["shape"], o["start_pose"]) for n, o in obstacles.items()
            },
            zone_fp={
                n: [
                    (
                        float(z["target_position"][0]),
                        float(z["target_position"][1]),
                        z["max_distance"],
                    )
                ]
                for n, z in zones.items()
            },
            limits=limits,
        )


def check_layout(public: dict, internal: dict, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """Every violation of the layout rules (see the module doc) in a scene's merged parts;
    an empty list when the layout is valid."""
    layout = _Layout.of(public, internal, limits)
    return [
        *_object_violations(layout),
        *_footprint_violations(layout),
        *_spacing_violations(layout),
        *_obstacle_violations(layout),
        *_zone_violations(layout),
    ]


def _object_violations(layout: _Layout) -> list[str]:
    """Each object rests on the table, fits the gripper and weighs within the mass range."""
    bad, limits = [], layout.limits
    for n, o in layout.objects.items():
        z = lowest_z(o["shape"], layout.starts[n])
        if abs(z) > 1e-5:
            bad.append(f"{n}: lowest point at z = {z:.6f}, not on the table")
        width = grippable_width(o["shape"])
        if width > robot.GRIPPER_MAX_OPENING - limits.grip_margin + 1e-9:
            bad.append(f"{n}: grippable width {width:.4f} m too wide for the gripper")
        mass = shapes_mass(o["shape"])
        if not limits.mass_range[0] - 1e-9 <= mass <= limits.mass_range[1] + 1e-9:
            bad.append(f"{n}: mass {mass:.3f} kg outside {limits.mass_range}")
    return bad


def _footprint_violations(layout: _Layout) -> list[str]:
    """Each object's footprint lies on the table, clear of the arm base, and (axes locked)
    its start within the arm's reach."""
    bad, limits = [], layout.limits
    for n, fp in layout.obj_fp.items():
        if not _on_table(fp, layout.hx, layout.hy, limits.table_margin):
            bad.append(f"{n}: leaves the table")
        if circles_gap(fp, layout.base_circle) <= limits.base_clearance:
            bad.append(f"{n}: within {limits.base_clearance} m of the arm base")
        if layout.locked:
            d = math.dist(layout.starts[n][:2], layout.base)
            if not limits.reach[0] <= d <= limits.reach[1]:
                bad.append(f"{n}: {d:.3f} m from the arm base, outside {limits.reach}")
    return bad


def _spacing_violations(layout: _Layout) -> list[str]:
    """Each object keeps its gaps to the other objects, to every zone and to the obstacles."""
    bad, limits, obj_fp = [], layout.limits, layout.obj_fp
    names = list(obj_fp)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            if circles_gap(obj_fp[a], obj_fp[b]) <= limits.object_gap:
                bad.append(f"{a} and {b}: closer than {limits.object_gap} m")
        for zn, zfp in layout.zone_fp.items():
            if circles_gap(obj_fp[a], zfp) <= limits.zone_gap:
                bad.append(f"{a}: closer than {limits.zone_gap} m to {zn}")
        for on, ofp in layout.obs_fp.items():
            if circles_gap(obj_fp[a], ofp) < limits.obstacle_gap:
                bad.append(f"{a}: closer than {limits.obstacle_gap} m to obstacle {on}")
    return bad


def _obstacle_violations(layout: _Layout) -> list[str]:
    """Each obstacle stands on the table and clear of the arm base."""
    bad, limits = [], layout.limits
    for on, ofp in layout.obs_fp.items():
        if not _on_table(ofp, layout.hx, layout.hy, 0.0):
            bad.append(f"obstacle {on}: leaves the table")
        if circles_gap(ofp, layout.base_circle) <= limits.base_clearance:
            bad.append(f"obstacle {on}: within {limits.base_clearance} m of the arm base")
    return bad


def _zone_violations(layout: _Layout) -> list[str]:
    """Each zone lies on the table, clear of the base and the obstacles, (axes locked)
    within reach, apart from the other zones, and its object can be set down in it."""
    bad, limits, zones = [], layout.limits, layout.zones
    znames = list(layout.zone_fp)
    for i, zn in enumerate(znames):
        zfp = layout.zone_fp[zn]
        if not _on_table(zfp, layout.hx, layout.hy, limits.table_margin):
            bad.append(f"{zn}: leaves the table")
        if circles_gap(zfp, layout.base_circle) <= limits.base_clearance:
            bad.append(f"{zn}: within {limits.base_clearance} m of the arm base")
        centre = zones[zn]["target_position"]
        if layout.locked:
            d = math.dist(centre[:2], layout.base)
            if not limits.reach[0] <= d <= limits.reach[1]:
                bad.append(f"{zn}: {d:.3f} m from the arm base, outside {limits.reach}")
        for on, ofp in layout.obs_fp.items():
            if circles_gap(zfp, ofp) < limits.obstacle_gap:
                bad.append(f"{zn}: closer than {limits.obstacle_gap} m to obstacle {on}")
        for other in znames[i + 1 :]:
            d = math.dist(centre[:2], zones[other]["target_position"][:2])
            if d <= limits.zone_separation:
                bad.append(f"{zn} and {other}: centres {d:.3f} m apart")
        obj = zones[zn].get("expected_object")
        if obj not in layout.objects:
            bad.append(f"{zn}: expects {obj!r}, not an object of the scene")
        elif not _placeable(layout, obj, centre):
            bad.append(f"{obj}: cannot be set down in {zn} clear of the others")
    return bad


def _placeable(layout: _Layout, obj: str, centre) -> bool:
    """Whether `obj` set down at `centre` at one of 13 yaws stays on the table and clear of
    the other objects and the obstacles."""
    start = layout.starts[obj]
    others = [fp for n, fp in layout.obj_fp.items() if n != obj] + list(layout.obs_fp.values())
    for k in range(13):
        yaw = math.pi * k / 13.0
        pose = [float(centre[0]), float(centre[1]), start[2], start[3], start[4], yaw]
        fp = footprint_circles(layout.objects[obj]["shape"], pose)
        if not _on_table(fp, layout.hx, layout.hy, 0.0):
            continue
        if all(circles_gap(fp, o) > layout.limits.place_gap for o in others):
            return True
    return False


# --- drawing a variant -----------------------------------------------------------------------


def flatten(scene) -> dict:
    """The merged parts of a loaded ``Scene`` as one self-contained scene document."""
    return {
        "public_description": copy.deepcopy(scene.public),
        "internal_description": copy.deepcopy(scene.internal),
    }


def variant_name(scene: str, seed: int | None, identity: bool = False) -> str:
    return f"{scene}_identity" if identity else f"{scene}_var{int(seed)}"


def check_in_scope(scene) -> None:
    """Raise VariantError for the scenes variants do not cover (tasks 5 and 6)."""
    for key, what in OUT_OF_SCOPE.items():
        if key in scene.public:
            raise VariantError(
                f"{scene.name}: scenes with a {key} ({what}) are out of scope of "
                "euroc_eval.variants: only the pick-and-place scenes of tasks 1-4 are varied "
                "(--identity flattens any scene)"
            )
    if not scene.public.get("objects"):
        raise VariantError(f"{scene.name}: the scene has no objects to vary")


def _r(x: float, nd: int) -> float:
    v = round(float(x), nd)
    return 0.0 if v == 0 else v


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _scaled_shapes(shapes: list[dict], s: float) -> list[dict]:
    out = []
    for shape in shapes:
        new = copy.deepcopy(shape)
        if new["type"] == "box":
            new["size"] = [_r(x * s, 6) for x in new["size"]]
        else:
            new["radius"] = _r(new["radius"] * s, 6)
            new["length"] = _r(new["length"] * s, 6)
        pose = list(new.get("pose", [0.0] * 6))
        new["pose"] = [_r(x * s, 6) for x in pose[:3]] + list(pose[3:])
        out.append(new)
    return out


def _scaled_text(text: str, s: float) -> str:
    def repl(m: re.Match) -> str:
        v = round(float(m.group(1)) * s, 1)
        return (f"{v:.1f}".rstrip("0").rstrip(".")) + " cm"

    return re.sub(r"(\d+(?:\.\d+)?) cm\b", repl, text)


def _recoloured_text(text: str, old: str | None, new: str | None) -> str:
    if not old or not new or old == new:
        return text
    return re.sub(rf"\b{old}\b", new, text)


def _renamed(name: str, old: str | None, new: str | None) -> str:
    if not old or not new:
        return name
    return "_".join(new if t == old else t for t in name.split("_"))


def _scale_cap(shapes: list[dict], limits: Limits) -> tuple[float, float]:
    lo, hi = limits.scale_range
    cap = (robot.GRIPPER_MAX_OPENING - limits.grip_margin) / grippable_width(shapes)
    mass = shapes_mass(shapes)
    cap = min(cap, (limits.mass_range[1] / mass) ** (1.0 / 3.0))
    hi = min(hi, math.floor(cap * 1000.0) / 1000.0)
    lo = max(lo, math.ceil((limits.mass_range[0] / mass) ** (1.0 / 3.0) * 1000.0) / 1000.0)
    return min(lo, hi), hi


def _palette(public: dict, internal: dict) -> list[str]:
    taken = {normalize_hex(o["color"]) for o in (internal.get("obstacles") or {}).values()}
    taken.add(TABLE_COLOR)
    return [hx for hx in NAMED_COLORS.values() if hx not in taken]


@dataclass
class Variant:
    """One drawn (or identity) variant: its scene name, document and file text."""

    name: str
    source: str
    seed: int | None
    data: dict
    notes: list[str] = field(default_factory=list)
    tries: int = 0

    @property
    def text(self) -> str:
        if self.seed is None:
            how = "identity copy (includes flattened, names changed)"
        else:
            how = f"seed {self.seed}, {self.tries} draw(s)"
        head = [
            f"# {self.name}: variant of scene {self.source} by euroc_eval.variants ({how}).",
            "# Generated; do not edit. Schema: docs/scene_schema.md.",
            *(f"#   {n}" for n in self.notes),
        ]
        body = yaml.safe_dump(
            self.data, sort_keys=False, default_flow_style=None, width=100, allow_unicode=True
        )
        return "\n".join(head) + "\n" + body


def _rename_scene(data: dict, name: str) -> None:
    pub = data["public_description"]
    pub["task_name"] = name
    pub["log_filename"] = f"euroc_c2s1_{name}.log"


def identity_variant(scene, keep=()) -> Variant:
    """The flattened scene with only its task_name and log_filename changed; with
    ``keep`` (object names), only those objects and their zones (named
    ``<scene>_only_<objects>``: a short run of the same layout and errors)."""
    data = flatten(scene)
    name = variant_name(scene.name, None, identity=True)
    if keep:
        _keep_objects(scene.name, data, list(keep))
        name = f"{scene.name}_only_{'_'.join(keep)}"
    _rename_scene(data, name)
    return Variant(name=name, source=scene.name, seed=None, data=data)


def _keep_objects(scene: str, data: dict, keep: list[str]) -> None:
    pub, internal = data["public_description"], data["internal_description"]
    objects = pub.get("objects") or {}
    unknown = [k for k in keep if k not in objects]
    if unknown:
        raise VariantError(f"{scene}: no object {unknown[0]!r}; known: {', '.join(objects)}")
    pub["objects"] = {k: v for k, v in objects.items() if k in keep}
    zones = pub.get("target_zones") or {}
    pub["target_zones"] = {k: z for k, z in zones.items() if z.get("expected_object") in keep}
    starts = internal.get("objects") or {}
    internal["objects"] = {k: v for k, v in starts.items() if k in keep}


def make_variant(scene, seed: int, limits: Limits = DEFAULT_LIMITS) -> Variant:
    """Draw the variant ``seed`` of a loaded ``Scene`` (raises VariantError): candidates
    drawn from one seeded generator until one passes ``check_layout``."""
    check_in_scope(scene)
    seed = int(seed)
    rng = random.Random(f"euroc_eval.variants:{scene.name}:{seed}")
    colours, new_names = _colours_and_names(scene, rng)
    caps = {n: _scale_cap(scene.public["objects"][n]["shape"], limits) for n in colours}
    last: list[str] = []
    for attempt in range(1, limits.max_tries + 1):
        pub, internal, notes = _draw(scene, colours, new_names, caps, rng, limits)
        last = check_layout(pub, internal, limits)
        if not last:
            data = {"public_description": pub, "internal_description": internal}
            name = variant_name(scene.name, seed)
            _rename_scene(data, name)
            return Variant(name, scene.name, seed, data, notes, attempt)
    raise VariantError(
        f"{scene.name}, seed {seed}: no valid variant in {limits.max_tries} draws; "
        f"the last one broke: {'; '.join(last[:5])}"
    )


def _colours_and_names(scene, rng: random.Random) -> tuple[dict[str, str], dict[str, str]]:
    """{object: new colour} (distinct palette colours, never an obstacle's or the table's)
    and {object: new name} (its colour word follows, unless two names or an obstacle's
    would then be alike: then the names are kept)."""
    objects = scene.public["objects"]
    names = list(objects)
    palette = _palette(scene.public, scene.internal)
    if len(palette) < len(names):
        raise VariantError(
            f"{scene.name}: {len(names)} objects but only {len(palette)} free palette colours"
        )
    colours = dict(zip(names, rng.sample(palette, len(names)), strict=True))
    new_names = {
        n: _renamed(n, color_name_of(objects[n]["color"]), color_name_of(hx))
        for n, hx in colours.items()
    }
    clash = set(new_names.values()) & set(scene.internal.get("obstacles") or {})
    if len(set(new_names.values())) != len(names) or clash:
        new_names = {n: n for n in names}  # keep the names rather than make two alike
    return colours, new_names


def _draw(scene, colours, new_names, caps, rng, limits) -> tuple[dict, dict, list[str]]:
    """One candidate's public and internal parts and its notes; the generator is drawn in
    a fixed order (objects, zones, obstacles) so that a seed gives one sequence."""
    pub = copy.deepcopy(scene.public)
    internal = copy.deepcopy(scene.internal)
    notes = []
    new_objects, new_starts = {}, {}
    for n, hx in colours.items():
        start = list(scene.internal["objects"][n]["start_pose"])
        spec, pose, note = _draw_object(scene.public["objects"][n], start, hx, caps[n], rng, limits)
        nn = new_names[n]
        new_objects[nn] = spec
        new_starts[nn] = {"start_pose": pose}
        notes.append(f"{n} -> {nn}: {note}")
    pub["objects"] = new_objects
    internal["objects"] = new_starts
    notes += _shift_zones(pub, new_names, rng, limits)
    notes += _shift_obstacles(internal, rng, limits)
    return pub, internal, notes


def _draw_object(source: dict, start: list, hx: str, cap, rng, limits) -> tuple[dict, list, str]:
    """An object recoloured (``hx``), scaled within ``cap``, shifted and turned about the
    vertical, resting on the table: its spec, its start pose and its note."""
    spec = copy.deepcopy(source)
    lo, hi = cap
    s = _r(rng.uniform(lo, hi), 3)
    dx = rng.uniform(-limits.xy_shift, limits.xy_shift)
    dy = rng.uniform(-limits.xy_shift, limits.xy_shift)
    dyaw = rng.uniform(-limits.yaw_range, limits.yaw_range)
    old_colour, new_colour = color_name_of(spec["color"]), color_name_of(hx)
    spec["color"] = hx
    spec["shape"] = _scaled_shapes(spec["shape"], s)
    if "description" in spec:
        text = _scaled_text(spec["description"], s)
        spec["description"] = _recoloured_text(text, old_colour, new_colour)
    pose = [
        _r(start[0] + dx, 4),
        _r(start[1] + dy, 4),
        0.0,
        start[3],
        start[4],
        _r(_wrap(start[5] + dyaw), 4),
    ]
    pose[2] = _r(-lowest_z(spec["shape"], pose), 6)
    note = (
        f"colour {hx}, scale {s:.3f}, start {pose[0]:+.4f} {pose[1]:+.4f} "
        f"(shift {pose[0] - start[0]:+.4f} {pose[1] - start[1]:+.4f}), "
        f"yaw {pose[5]:+.4f}"
    )
    return spec, pose, note


def _shift_zones(pub: dict, new_names: dict, rng, limits) -> list[str]:
    """Shifts every target zone of ``pub`` in place, its expected object renamed; notes."""
    notes = []
    for zn, zone in (pub.get("target_zones") or {}).items():
        dx = rng.uniform(-limits.zone_shift, limits.zone_shift)
        dy = rng.uniform(-limits.zone_shift, limits.zone_shift)
        p = zone["target_position"]
        zone["target_position"] = [_r(p[0] + dx, 4), _r(p[1] + dy, 4), p[2]]
        zone["expected_object"] = new_names.get(zone["expected_object"], zone["expected_object"])
        notes.append(
            f"{zn} ({zone['expected_object']}): at {zone['target_position'][0]:+.4f} "
            f"{zone['target_position'][1]:+.4f}"
        )
    return notes


def _shift_obstacles(internal: dict, rng, limits) -> list[str]:
    """Shifts every obstacle of ``internal`` in place; notes."""
    notes = []
    for on, obs in (internal.get("obstacles") or {}).items():
        dx = rng.uniform(-limits.obstacle_shift, limits.obstacle_shift)
        dy = rng.uniform(-limits.obstacle_shift, limits.obstacle_shift)
        p = list(obs["start_pose"])
        obs["start_pose"] = [_r(p[0] + dx, 4), _r(p[1] + dy, 4), *p[2:]]
        notes.append(f"obstacle {on}: at {obs['start_pose'][0]:+.4f} {obs['start_pose'][1]:+.4f}")
    return notes


# --- files -----------------------------------------------------------------------------------


def write_variant(
    scene_name: str,
    out_dir,
    seed: int | None = 0,
    identity: bool = False,
    scene_dirs=(),
    limits: Limits = DEFAULT_LIMITS,
    keep=(),
    hard: bool = False,
) -> Path:
    """Draw (or copy, ``identity``; with ``keep``, only those objects) a variant of
    ``scene_name`` (``hard``: a hard one, euroc_eval.variants_hard, with its own limits),
    write it to ``out_dir/<name>.yml`` after loading it back with the scene library;
    returns the path. Raises VariantError, or euroc_sim.errors.SceneError for a scene
    that does not load."""
    from euroc_sim.scenes import SceneLibrary, load_scene_file

    scene = SceneLibrary(scene_dirs).load(scene_name)
    if identity or keep:
        variant = identity_variant(scene, keep)
    elif hard:
        from euroc_eval.variants_hard import make_hard_variant

        variant = make_hard_variant(scene, int(seed))
    else:
        variant = make_variant(scene, int(seed), limits)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{variant.name}.yml"
    tmp = out / f".{variant.name}.yml.{os.getpid()}.tmp"
    tmp.write_text(variant.text, encoding="utf-8")
    try:
        load_scene_file(tmp, variant.name)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m euroc_eval.variants",
        description="Write seeded, validated variants of task 1-4 scenes as self-contained "
        "scene files (<scene>_var<seed>.yml) for the simulator's scene_dirs.",
    )
    ap.add_argument("--scene", action="append", required=True, help="source scene (repeatable)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first variant (default 0)")
    ap.add_argument("--count", type=int, default=1, help="variants per scene: seeds N..N+K-1")
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument(
        "--identity", action="store_true", help="flatten the scene unchanged (name: _identity)"
    )
    ap.add_argument("--scene-dirs", nargs="*", default=[], help="extra folders to read from")
    ap.add_argument(
        "--hard",
        action="store_true",
        help="hard variants (<scene>_hard<seed>: objects anywhere, colours that repeat, "
        "calibration errors redrawn; euroc_eval.variants_hard)",
    )
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.count < 1:
        ap.error("--count must be >= 1")
    from euroc_sim.errors import SceneError

    try:
        for scene in args.scene:
            seeds = [None] if args.identity else range(args.seed, args.seed + args.count)
            for seed in seeds:
                path = write_variant(
                    scene, args.out, seed, args.identity, args.scene_dirs, hard=args.hard
                )
                print(path)
    except (VariantError, SceneError) as err:
        print(f"variants: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
