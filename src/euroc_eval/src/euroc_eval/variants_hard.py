"""Hard scene variants: the task 1-4 scenes redrawn as a cell in a factory may see them.

ROS-free. A hard variant (``<scene>_hard<seed>``) is written, loaded back and validated as a
light one (``euroc_eval.variants``), with every layout rule of ``check_layout`` (objects
apart, on the table, reachable, clear of the obstacles and the zones, each one placeable
in its zone), and draws more:

- objects: placed anew anywhere on the table (with locked axes: within the arm's reach),
  turned freely about the vertical, scaled as a whole by a factor in [0.7, 1.3] capped by
  the gripper's opening and the mass range;
- colours: drawn from the whole palette with repetition: two objects may share a colour,
  and an object may have an obstacle's; an object's name keeps its colour word then
  (names stay unique);
- target zones: shifted by up to ±10 cm in x and y;
- calibration errors: drawn anew with the scene's magnitudes per frame and component and
  random signs;
- obstacles (task 4): shifted by up to ±10 cm and turned by up to ±0.3 rad, and kept only
  where each still blocks the straight way of at least one object to its zone (its
  footprint crosses the segment from the object's start to the zone's centre), as the
  scene's obstacles are meant to.

Same scene, seed and limits → byte-identical files.
"""

from __future__ import annotations

import copy
import math
import random
import re
from dataclasses import dataclass

from euroc_description import robot
from euroc_description.colors import NAMED_COLORS, normalize_hex
from euroc_eval import variants as light
from euroc_eval.variants import (
    TABLE_COLOR,
    Limits,
    Variant,
    VariantError,
    check_in_scope,
    check_layout,
    footprint_circles,
)


@dataclass(frozen=True)
class HardLimits(Limits):
    """The light variants' limits, widened (see the module doc)."""

    scale_range: tuple[float, float] = (0.7, 1.3)
    zone_shift: float = 0.10
    obstacle_shift: float = 0.10
    obstacle_turn: float = 0.3  # rad, about the vertical
    max_tries: int = 5000


HARD_LIMITS = HardLimits()


def hard_name(scene: str, seed: int) -> str:
    return f"{scene}_hard{int(seed)}"


def make_hard_variant(scene, seed: int, limits: HardLimits = HARD_LIMITS) -> Variant:
    """Draw the hard variant ``seed`` of a loaded ``Scene`` (raises VariantError):
    candidates from one seeded generator until one passes check_layout and keeps every
    obstacle in the way."""
    check_in_scope(scene)
    seed = int(seed)
    rng = random.Random(f"euroc_eval.variants_hard:{scene.name}:{seed}")
    palette = [hx for hx in NAMED_COLORS.values() if hx != TABLE_COLOR]
    caps = {n: light._scale_cap(o["shape"], limits) for n, o in scene.public["objects"].items()}
    last: list[str] = []
    for attempt in range(1, limits.max_tries + 1):
        pub, internal, notes = _draw(scene, palette, caps, rng, limits)
        last = check_layout(pub, internal, limits) + blocking_violations(pub, internal)
        if not last:
            data = {"public_description": pub, "internal_description": internal}
            name = hard_name(scene.name, seed)
            light._rename_scene(data, name)
            return Variant(name, scene.name, seed, data, notes, attempt)
    raise VariantError(
        f"{scene.name}, hard seed {seed}: no valid variant in {limits.max_tries} draws; "
        f"the last one broke: {'; '.join(last[:5])}"
    )


def _draw(scene, palette, caps, rng, limits) -> tuple[dict, dict, list[str]]:
    """One candidate (drawn in a fixed order: objects, zones, obstacles, calibration)."""
    pub = copy.deepcopy(scene.public)
    internal = copy.deepcopy(scene.internal)
    notes = []
    for n, spec in pub["objects"].items():
        hx = rng.choice(palette)
        own = scene.internal["objects"][n]["start_pose"]  # its resting face: roll, pitch
        start = [*_anywhere(pub, internal, rng, limits), 0.0, own[3], own[4], own[5]]
        new, pose, note = light._draw_object(spec, start, hx, caps[n], rng, _no_shift(limits))
        pub["objects"][n] = new
        internal["objects"][n] = {"start_pose": pose}
        notes.append(f"{n}: {re.sub(r' [(]shift [^)]*[)]', '', note)}")  # drawn anew
    notes += light._shift_zones(pub, {}, rng, limits)
    notes += _move_obstacles(internal, rng, limits)
    notes += _redraw_calibration(internal, rng)
    return pub, internal, notes


def _no_shift(limits: HardLimits) -> Limits:
    """The limits light._draw_object draws with: the start is drawn here, the yaw free."""
    return Limits(xy_shift=0.0, yaw_range=math.pi, scale_range=limits.scale_range)


def _anywhere(pub: dict, internal: dict, rng, limits: HardLimits) -> tuple[float, float]:
    """A start (x, y) drawn on the table (locked axes: within the arm's reach ring around
    its base)."""
    size = (pub.get("table") or {}).get("size", robot.TABLE_SIZE_DEFAULT)
    hx, hy = float(size[0]) / 2.0, float(size[1]) / 2.0
    if light._axes_locked(pub, internal):
        base = (pub.get("robot") or {}).get("pose", [0.0] * 6)
        r = rng.uniform(*limits.reach)
        a = rng.uniform(-math.pi, math.pi)
        x, y = base[0] + r * math.cos(a), base[1] + r * math.sin(a)
    else:
        x, y = rng.uniform(-hx, hx), rng.uniform(-hy, hy)
    return x, y


def _move_obstacles(internal: dict, rng, limits: HardLimits) -> list[str]:
    notes = []
    for on, obs in (internal.get("obstacles") or {}).items():
        dx = rng.uniform(-limits.obstacle_shift, limits.obstacle_shift)
        dy = rng.uniform(-limits.obstacle_shift, limits.obstacle_shift)
        dyaw = rng.uniform(-limits.obstacle_turn, limits.obstacle_turn)
        p = list(obs["start_pose"])
        p[0], p[1] = light._r(p[0] + dx, 4), light._r(p[1] + dy, 4)
        p[5] = light._r(light._wrap(p[5] + dyaw), 4)
        obs["start_pose"] = p
        notes.append(f"obstacle {on}: at {p[0]:+.4f} {p[1]:+.4f}, yaw {p[5]:+.4f}")
    return notes


def _redraw_calibration(internal: dict, rng) -> list[str]:
    """Every calibration error component with its magnitude kept and a random sign."""
    notes = []
    for frame, err in (internal.get("calibration_errors") or {}).items():
        new = [light._r(abs(float(v)) * rng.choice((-1.0, 1.0)), 6) for v in err]
        internal["calibration_errors"][frame] = new
        notes.append(f"calibration {frame}: {' '.join(f'{v:+g}' for v in new)}")
    return notes


def _segment_circle_gap(a, b, c) -> float:
    """Distance from circle c = (x, y, r) to the segment a-b (negative: they cross)."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((c[0] - ax) * dx + (c[1] - ay) * dy) / L2))
    return math.hypot(ax + t * dx - c[0], ay + t * dy - c[1]) - c[2]


def blocking_violations(pub: dict, internal: dict) -> list[str]:
    """Each obstacle that blocks no object's straight way to its zone."""
    ways = []
    for zone in (pub.get("target_zones") or {}).values():
        start = internal["objects"][zone["expected_object"]]["start_pose"]
        ways.append((start[:2], zone["target_position"][:2]))
    bad = []
    for on, obs in (internal.get("obstacles") or {}).items():
        fp = footprint_circles(obs["shape"], obs["start_pose"])
        if not any(_segment_circle_gap(a, b, c) < 0.0 for a, b in ways for c in fp):
            bad.append(f"obstacle {on}: in the way of no object to its zone")
    return bad


def colour_repeats(pub: dict, internal: dict) -> int:
    """How many objects share a colour with another object or with an obstacle."""
    objs = [normalize_hex(o["color"]) for o in (pub.get("objects") or {}).values()]
    obst = {normalize_hex(o["color"]) for o in (internal.get("obstacles") or {}).values()}
    return sum(1 for c in objs if objs.count(c) > 1 or c in obst)
