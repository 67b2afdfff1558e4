"""Camera rendering core of the simulator: pinhole model, CameraInfo numbers, images.

ROS-free (numpy + pybullet). A camera frame ``<name>`` is x forward, y left, z up; its
optical frame ``<name>_optical`` is z forward, x right, y down. Images are rendered with
pybullet's tiny renderer, whose pixel ``(u, v)`` samples the scene at the continuous image
point ``(u, v + 1)`` measured from the top-left corner (docs/cameras.md); the intrinsics
below include that offset, so the CameraInfo model projects a point to the pixel where
the image shows it.

Depth images hold metric depth along the optical z axis in metres (float32), NaN where
nothing was seen within the clip range. RGB images are (h, w, 3) uint8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet

KINDS = ("rgb", "depth")

OPTICAL_IN_CAMERA = np.array(
    [
        [0.0, 0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
"""Pose of the optical frame in the camera frame (``T_camera_optical``)."""

_NO_RETURN = np.nextafter(np.float32(1.0), np.float32(0.0))

_GL_IN_CAMERA = np.array(
    [
        [0.0, 0.0, -1.0, 0.0],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


@dataclass(frozen=True)
class CameraModel:
    """Pinhole model of one stream, matched to what the tiny renderer draws."""

    width: int
    height: int
    horizontal_fov: float
    near: float = 0.03
    far: float = 10.0

    def __post_init__(self):
        if int(self.width) != self.width or int(self.height) != self.height:
            raise ValueError(f"image size must be integral, got {self.width}x{self.height}")
        if self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        if not 0.0 < self.horizontal_fov < math.pi:
            raise ValueError(f"horizontal_fov must lie in (0, pi), got {self.horizontal_fov}")
        if not 0.0 < self.near < self.far:
            raise ValueError(f"need 0 < near < far, got near={self.near}, far={self.far}")

    @property
    def fx(self) -> float:
        return self.width / (2.0 * math.tan(self.horizontal_fov / 2.0))

    @property
    def fy(self) -> float:
        return self.fx

    @property
    def cx(self) -> float:
        return self.width / 2.0

    @property
    def cy(self) -> float:
        return self.height / 2.0 - 1.0

    @property
    def vertical_fov(self) -> float:
        """Vertical field of view in radians (pybullet takes it, in degrees)."""
        return 2.0 * math.atan(math.tan(self.horizontal_fov / 2.0) * self.height / self.width)

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the intrinsic matrix's usual name
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def projection_matrix(self) -> tuple[float, ...]:
        """OpenGL projection for pybullet, column-major (as computeProjectionMatrixFOV)."""
        f = 1.0 / math.tan(self.vertical_fov / 2.0)
        n, fa = self.near, self.far
        m = np.array(
            [
                [f * self.height / self.width, 0.0, 0.0, 0.0],
                [0.0, f, 0.0, 0.0],
                [0.0, 0.0, (fa + n) / (n - fa), 2.0 * fa * n / (n - fa)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )
        return tuple(float(x) for x in m.T.ravel())

    def camera_info(self) -> dict:
        """The numbers of a sensor_msgs/CameraInfo (the caller adds the header)."""
        fx, fy, cx, cy = self.fx, self.fy, self.cx, self.cy
        return {
            "width": int(self.width),
            "height": int(self.height),
            "distortion_model": "plumb_bob",
            "D": [0.0] * 5,
            "K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "P": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        }

    def project(self, points_optical) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (u, v) of points (..., 3) given in the optical frame."""
        pts = np.asarray(points_optical, dtype=float)
        z = pts[..., 2]
        return self.fx * pts[..., 0] / z + self.cx, self.fy * pts[..., 1] / z + self.cy

    def deproject(self, u, v, depth) -> np.ndarray:
        """Optical-frame points (..., 3) of pixels (u, v) at the given depths (along z)."""
        u, v, depth = np.broadcast_arrays(
            np.asarray(u, dtype=float), np.asarray(v, dtype=float), np.asarray(depth, float)
        )
        return np.stack(
            [(u - self.cx) / self.fx * depth, (v - self.cy) / self.fy * depth, depth], axis=-1
        )

    def deproject_image(self, depth_image) -> np.ndarray:
        """Optical-frame points (h, w, 3) of a whole depth image (NaN stays NaN)."""
        depth_image = np.asarray(depth_image, dtype=float)
        if depth_image.shape != (self.height, self.width):
            raise ValueError(
                f"depth image is {depth_image.shape}, model is {(self.height, self.width)}"
            )
        v, u = np.mgrid[0 : self.height, 0 : self.width]
        return self.deproject(u, v, depth_image)


def optical_pose(cam_pose_world) -> np.ndarray:
    """World pose of the optical frame from the world pose of the camera frame."""
    return _check_pose(cam_pose_world) @ OPTICAL_IN_CAMERA


def view_matrix(cam_pose_world) -> tuple[float, ...]:
    """pybullet view matrix (column-major) of a camera frame looking along its x axis."""
    world_to_gl = np.linalg.inv(_check_pose(cam_pose_world) @ _GL_IN_CAMERA)
    return tuple(float(x) for x in world_to_gl.T.ravel())


def depth_from_buffer(buffer, model: CameraModel) -> np.ndarray:
    """Metric depth (float32, NaN where nothing was hit) from pybullet's depth buffer.

    The tiny renderer clears its buffer to the largest float32 below 1, so returns
    within ~0.2 mm of the far plane cannot be told from none and are dropped too.
    """
    d = np.asarray(buffer, dtype=np.float64).reshape(model.height, model.width)
    near, far = model.near, model.far
    with np.errstate(divide="ignore"):
        z = far * near / (far - (far - near) * d)
    z[d >= _NO_RETURN] = np.nan
    return z.astype(np.float32)


def add_depth_noise(depth, rng: np.random.Generator, sigma: float, model: CameraModel):
    """Depth plus Gaussian noise of sigma metres; values pushed out of the clip range
    become NaN, NaN stays NaN."""
    if sigma <= 0.0:
        return depth
    noisy = depth.astype(np.float32) + np.float32(sigma) * rng.standard_normal(
        depth.shape, dtype=np.float32
    )
    with np.errstate(invalid="ignore"):
        noisy[(noisy < model.near) | (noisy > model.far)] = np.nan
    return noisy


def add_rgb_noise(rgb, rng: np.random.Generator, sigma: float):
    """RGB plus Gaussian noise of sigma in 0..255 units, rounded and clipped to uint8."""
    if sigma <= 0.0:
        return rgb
    noisy = np.float32(sigma) * rng.standard_normal(rgb.shape, dtype=np.float32)
    noisy += rgb
    np.rint(noisy, out=noisy)
    return np.clip(noisy, 0, 255, out=noisy).astype(np.uint8)


def render_both(
    client_id: int,
    cam_pose_world,
    model: CameraModel,
    rng: np.random.Generator | None = None,
    rgb_sigma: float = 0.0,
    depth_sigma: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """RGB (h, w, 3) uint8 and depth (h, w) float32 of one camera pose, from one render."""
    _check_sigma(rgb_sigma, rng)
    _check_sigma(depth_sigma, rng)
    rgba, buffer = _render(client_id, cam_pose_world, model)
    rgb = np.ascontiguousarray(rgba[..., :3])
    depth = depth_from_buffer(buffer, model)
    if rgb_sigma > 0.0:
        rgb = add_rgb_noise(rgb, rng, rgb_sigma)
    if depth_sigma > 0.0:
        depth = add_depth_noise(depth, rng, depth_sigma, model)
    return rgb, depth


def render(
    client_id: int,
    cam_pose_world,
    model: CameraModel,
    kind: str,
    rng: np.random.Generator | None = None,
    noise_sigma: float = 0.0,
) -> np.ndarray:
    """One image of a stream: kind "rgb" -> (h, w, 3) uint8, "depth" -> (h, w) float32 m.

    noise_sigma is in 0..255 units for "rgb" and in metres for "depth"; rng is required
    when it is positive.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if kind == "rgb":
        return render_both(client_id, cam_pose_world, model, rng, rgb_sigma=noise_sigma)[0]
    return render_both(client_id, cam_pose_world, model, rng, depth_sigma=noise_sigma)[1]


def _render(client_id, cam_pose_world, model):
    _, _, rgba, buffer, _ = pybullet.getCameraImage(
        int(model.width),
        int(model.height),
        viewMatrix=view_matrix(cam_pose_world),
        projectionMatrix=model.projection_matrix,
        renderer=pybullet.ER_TINY_RENDERER,
        flags=pybullet.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client_id,
    )
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(model.height, model.width, 4)
    return rgba, buffer


def _check_pose(pose) -> np.ndarray:
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise ValueError(f"camera pose must be a finite 4x4 matrix, got shape {pose.shape}")
    return pose


def _check_sigma(sigma, rng):
    if not sigma >= 0.0:
        raise ValueError(f"noise sigma must be >= 0, got {sigma}")
    if sigma > 0.0 and rng is None:
        raise ValueError("a numpy Generator is needed for noise")
