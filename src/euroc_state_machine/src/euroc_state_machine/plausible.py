"""Whether an object's estimated pose is one it can physically have (ROS-free).

A fit can explain a cluster that is not the object (another thing of its colour, a part of
the object seen from the side) and land anywhere. An object of tasks 1-4 lies on the
table, so an estimate is accepted only when:
- its centre is over the table top (a centre beyond the edge would fall off it);
- its lowest point lies on the table top, within REST_TOLERANCE either way (the
  calibration errors of the cameras and the robot, and the fit's own error).

An object in the fingers is not judged here: the place check reads "in the air" itself.

Colours need not be unique: `same_colour_spheres` gives where the other objects of an
object's colour lie once set down, for its locate to leave out.
"""

from __future__ import annotations

import numpy as np

from euroc_description import robot
from euroc_description.colors import normalize_hex

# m: how far the lowest point of an estimate may lie from the table top. The scene
# cameras' estimates within it are set on the table (the executor's TABLE_SNAP is the same
# bound); beyond it an estimate is a wrong fit or the object does not lie on the table.
REST_TOLERANCE = 0.03


def extent_corners(extents) -> np.ndarray:
    """The 8 corners (object frame) of an object's (lo, hi) extents."""
    lo, hi = (np.asarray(v, dtype=float) for v in extents)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def height_above_table(description, obj: str, T: np.ndarray) -> float:
    """How far the object's lowest point lies above the table top at pose T (m)."""
    corners = extent_corners(description.objects[obj].extents)
    return float((corners @ T[:3, :3].T + T[:3, 3])[:, 2].min()) - robot.TABLE_TOP_Z


def why_impossible(description, obj: str, T: np.ndarray) -> str:
    """'' when pose T (4x4, world) of obj is physically possible on the table, else why
    not, in words and numbers."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return "not a finite pose"
    half = np.asarray(description.table.size, dtype=float) / 2.0
    x, y = float(T[0, 3]), float(T[1, 3])
    if abs(x) > half[0] or abs(y) > half[1]:
        return f"its centre ({x:.2f}, {y:.2f}) is off the table (±{half[0]:.2f} × ±{half[1]:.2f} m)"
    gap = height_above_table(description, obj, T)
    if gap < -REST_TOLERANCE:
        return f"its lowest point is {-gap * 100:.1f} cm inside the table"
    if gap > REST_TOLERANCE:
        return f"its lowest point is {gap * 100:.1f} cm above the table, resting on nothing"
    return ""


# m beyond a set-down object's bounding sphere that a locate of another object leaves out
EXCLUDE_MARGIN = 0.01


def same_colour_spheres(description, obj: str, set_down: dict) -> list[tuple[np.ndarray, float]]:
    """(centre, radius) in world of each other object of obj's colour in `set_down` (name ->
    its pose as the check after setting it down saw it): its extents' bounding sphere,
    EXCLUDE_MARGIN wider. Two objects cannot share space, so obj is not inside one."""
    colour = normalize_hex(description.objects[obj].color)
    out = []
    for other, T in set_down.items():
        o = description.objects.get(other)
        if other == obj or o is None or normalize_hex(o.color) != colour:
            continue
        lo, hi = (np.asarray(v, dtype=float) for v in o.extents)
        centre = T[:3, :3] @ ((lo + hi) / 2) + T[:3, 3]
        out.append((centre, float(np.linalg.norm(hi - lo) / 2 + EXCLUDE_MARGIN)))
    return out
