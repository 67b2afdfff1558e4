"""A GIF of one run from the simulator's overview frames, with the target zones drawn.

The simulator (launched with evaluation:=true and record_dir) writes `frame_<ms>.png`
every record_period simulated seconds and `camera.yaml` (CameraInfo numbers and
`pose_world`, the camera frame's 4x4 world pose: x forward, y left, z up). A zone is a
circle of `max_distance` around `target_position` in the horizontal plane at the zone's
height; it is projected through the optical frame (z forward, x right, y down).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

OPTICAL_IN_CAMERA = np.array(
    [[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
_FRAME_RE = re.compile(r"^frame_(\d+)\.png$")
ZONE_COLOR = (255, 200, 0)


def load_camera(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(K 3x3, pose_world 4x4) of the overview camera of a record folder."""
    import yaml

    info = yaml.safe_load((Path(folder) / "camera.yaml").read_text(encoding="utf-8"))
    K = np.asarray(info["camera_info"]["K"], dtype=float).reshape(3, 3)
    return K, np.asarray(info["pose_world"], dtype=float).reshape(4, 4)


def project(points_world, K, pose_world) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (N, 2) of world points (N, 3) and a mask of those in front."""
    pts = np.atleast_2d(np.asarray(points_world, dtype=float))
    world_to_optical = np.linalg.inv(np.asarray(pose_world) @ OPTICAL_IN_CAMERA)
    p = pts @ world_to_optical[:3, :3].T + world_to_optical[:3, 3]
    front = p[:, 2] > 1e-6
    z = np.where(front, p[:, 2], 1.0)
    uv = np.stack([K[0, 0] * p[:, 0] / z + K[0, 2], K[1, 1] * p[:, 1] / z + K[1, 2]], axis=1)
    return uv, front


def zone_outlines(zones: dict, K, pose_world, n: int = 48) -> list[tuple[str, np.ndarray]]:
    """(zone name, polyline (m, 2) in pixels) per zone of a public description's
    `target_zones` (only the points in front of the camera)."""
    out = []
    a = np.linspace(0.0, 2.0 * np.pi, n + 1)
    for name, zone in sorted((zones or {}).items()):
        try:
            c = np.asarray(zone["target_position"], dtype=float)[:3]
            r = float(zone["max_distance"])
        except (KeyError, TypeError, ValueError):
            continue
        ring = np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a), np.full_like(a, c[2])], 1)
        uv, front = project(ring, K, pose_world)
        if front.any():
            out.append((name, uv[front]))
    return out


def frames(folder: Path) -> list[tuple[float, Path]]:
    """(simulation time in s, path) of every overview frame in a folder, in time order."""
    found = []
    for p in Path(folder).glob("frame_*.png"):
        m = _FRAME_RE.match(p.name)
        if m:
            found.append((int(m.group(1)) / 1000.0, p))
    return sorted(found)


def annotate(image: np.ndarray, outlines, caption: str) -> np.ndarray:
    """The image with the zone outlines, their names and a caption drawn on it."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(np.asarray(image)[..., :3].astype(np.uint8))
    draw = ImageDraw.Draw(img)
    for name, uv in outlines:
        pts = [(float(u), float(v)) for u, v in uv]
        if len(pts) > 1:
            draw.line(pts, fill=ZONE_COLOR, width=2)
        u, v = uv.mean(axis=0)
        draw.text((float(u) + 6, float(v) - 6), name.replace("target_", ""), fill=ZONE_COLOR)
    draw.rectangle([0, 0, img.width, 12], fill=(0, 0, 0))
    draw.text((3, 0), caption, fill=(255, 255, 255))
    return np.asarray(img)


def make_gif(
    folder: Path,
    zones: dict,
    out: Path,
    title: str = "",
    fps: float = 8.0,
    max_frames: int = 150,
) -> int:
    """Writes the GIF `out` from the frames of `folder`; returns the number of frames
    (0, and nothing written, when the folder holds no frame)."""
    import imageio.v2 as imageio

    found = frames(folder)
    if not found:
        return 0
    if len(found) > max_frames:
        idx = np.unique(np.linspace(0, len(found) - 1, max_frames).round().astype(int))
        found = [found[i] for i in idx]
    K, pose = load_camera(folder)
    outlines = zone_outlines(zones, K, pose)
    images = [
        annotate(imageio.imread(p), outlines, f"{title}  t = {t:6.1f} s".strip()) for t, p in found
    ]
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(out, images, duration=1000.0 / fps, loop=0)
    return len(images)
