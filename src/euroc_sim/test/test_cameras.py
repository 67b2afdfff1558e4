"""Tests of euroc_sim.cameras against analytic geometry rendered by pybullet's tiny renderer."""

import math

import numpy as np
import pybullet
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from euroc_sim import cameras
from euroc_sim.cameras import CameraModel

HFOV = 1.047
BOX_CENTRE = np.array([1.0, 0.1, 0.1])
BOX_HALF = np.array([0.1, 0.15, 0.1])


def pose(rpy, xyz):
    t = np.eye(4)
    t[:3, :3] = np.reshape(
        pybullet.getMatrixFromQuaternion(pybullet.getQuaternionFromEuler(rpy)), (3, 3)
    )
    t[:3, 3] = xyz
    return t


OBLIQUE_POSE = pose([0.1, 0.35, -0.1], [0.1, 0.0, 0.6])
FRONTAL_POSE = pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.5])
WALL_DISTANCE = 2.0


def add_box(client, centre, half, rgba, yaw=0.0):
    col = pybullet.createCollisionShape(
        pybullet.GEOM_BOX, halfExtents=list(half), physicsClientId=client
    )
    vis = pybullet.createVisualShape(
        pybullet.GEOM_BOX, halfExtents=list(half), rgbaColor=rgba, physicsClientId=client
    )
    quat = pybullet.getQuaternionFromEuler([0.0, 0.0, yaw])
    return pybullet.createMultiBody(0, col, vis, list(centre), quat, physicsClientId=client)


@pytest.fixture(scope="module")
def client():
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(cid)


@pytest.fixture(scope="module")
def box_world(client):
    """A floor plane and a red box: the oblique view renders it once for several tests."""
    pybullet.resetSimulation(physicsClientId=client)
    plane = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=client)
    pybullet.createMultiBody(0, plane, -1, [0, 0, 0], physicsClientId=client)
    add_box(client, BOX_CENTRE, BOX_HALF, [1, 0, 0, 1])
    model = CameraModel(640, 480, HFOV)
    rgb, depth = cameras.render_both(client, OBLIQUE_POSE, model)
    return model, rgb, depth


@pytest.fixture(scope="module")
def wall_client():
    """A wall facing the frontal camera, its edges at fractional pixel positions."""
    cid = pybullet.connect(pybullet.DIRECT)
    half_y = WALL_DISTANCE * math.tan(HFOV / 2) * 0.853
    add_box(cid, [WALL_DISTANCE + 0.05, 0.0, 0.5 - 0.1], [0.05, half_y, 0.6], [0.2, 0.6, 0.2, 1])
    yield cid, half_y
    pybullet.disconnect(cid)


def optical_rays(model, cam_pose):
    """World origin and per-pixel world directions with unit optical z (t = depth)."""
    opt = cameras.optical_pose(cam_pose)
    dirs_opt = model.deproject_image(np.ones((model.height, model.width)))
    return opt[:3, 3], dirs_opt @ opt[:3, :3].T


def ray_box(origin, dirs, centre, half):
    lo, hi = centre - half, centre + half
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - origin) / dirs
        t2 = (hi - origin) / dirs
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    hit = (t_near <= t_far) & (t_far > 0)
    return hit, t_near, np.argmax(np.minimum(t1, t2), axis=-1)


def to_world(model, cam_pose, depth):
    opt = cameras.optical_pose(cam_pose)
    return model.deproject_image(depth) @ opt[:3, :3].T + opt[:3, 3]


def box_edges(centre, half):
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = centre + signs * half
    pairs = [(i, j) for i in range(8) for j in range(i + 1, 8) if np.sum(signs[i] != signs[j]) == 1]
    return corners, pairs


def distance_to_segments(points, a, b):
    ab = b - a
    t = np.clip(np.einsum("psk,sk->ps", points[:, None, :] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
    nearest = a + t[..., None] * ab
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=-1), axis=1)


def projected_pixels(model, cam_pose, world_points):
    inv = np.linalg.inv(cameras.optical_pose(cam_pose))
    pts = world_points @ inv[:3, :3].T + inv[:3, 3]
    return np.stack(model.project(pts), axis=-1)


# --- the model ---------------------------------------------------------------------


def test_intrinsics_from_horizontal_fov():
    m = CameraModel(640, 480, HFOV)
    assert m.fx == pytest.approx(320 / math.tan(HFOV / 2))
    assert m.fy == m.fx
    assert (m.cx, m.cy) == (320.0, 239.0)
    assert m.vertical_fov == pytest.approx(2 * math.atan(math.tan(HFOV / 2) * 480 / 640))
    assert m.height / 2 / math.tan(m.vertical_fov / 2) == pytest.approx(m.fy)


def test_projection_matrix_matches_pybullet(client):
    m = CameraModel(640, 480, HFOV)
    ref = pybullet.computeProjectionMatrixFOV(
        math.degrees(m.vertical_fov), 640 / 480, m.near, m.far, physicsClientId=client
    )
    np.testing.assert_allclose(m.projection_matrix, ref, rtol=1e-6, atol=1e-7)


def test_view_matrix_matches_pybullet(client):
    t = OBLIQUE_POSE
    ref = pybullet.computeViewMatrix(
        list(t[:3, 3]), list(t[:3, 3] + t[:3, 0]), list(t[:3, 2]), physicsClientId=client
    )
    np.testing.assert_allclose(cameras.view_matrix(t), ref, atol=1e-6)


def test_optical_frame_axes():
    opt = cameras.optical_pose(OBLIQUE_POSE)
    np.testing.assert_allclose(opt[:3, 2], OBLIQUE_POSE[:3, 0])
    np.testing.assert_allclose(opt[:3, 0], -OBLIQUE_POSE[:3, 1])
    np.testing.assert_allclose(opt[:3, 1], -OBLIQUE_POSE[:3, 2])
    np.testing.assert_allclose(opt[:3, 3], OBLIQUE_POSE[:3, 3])


def test_camera_info_fields():
    m = CameraModel(320, 240, 1.2)
    info = m.camera_info()
    assert (info["width"], info["height"], info["distortion_model"]) == (320, 240, "plumb_bob")
    assert info["D"] == [0.0] * 5
    assert info["R"] == [1, 0, 0, 0, 1, 0, 0, 0, 1]
    np.testing.assert_allclose(np.reshape(info["K"], (3, 3)), m.K)
    np.testing.assert_allclose(np.reshape(info["P"], (3, 4)), np.hstack([m.K, np.zeros((3, 1))]))
    assert all(isinstance(x, float) for x in info["K"] + info["P"])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"width": 0, "height": 480, "horizontal_fov": 1.0},
        {"width": 640.5, "height": 480, "horizontal_fov": 1.0},
        {"width": 640, "height": 480, "horizontal_fov": 3.2},
        {"width": 640, "height": 480, "horizontal_fov": 1.0, "near": 0.5, "far": 0.1},
    ],
)
def test_model_rejects_bad_parameters(kwargs):
    with pytest.raises(ValueError):
        CameraModel(**kwargs)


@settings(max_examples=50, deadline=None)
@given(
    st.integers(16, 1280),
    st.integers(16, 960),
    st.floats(0.2, 2.5),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(0.05, 9.0),
)
def test_project_inverts_deproject(w, h, hfov, a, b, depth):
    m = CameraModel(w, h, hfov)
    u, v = m.cx + a * w, m.cy + b * h
    pu, pv = m.project(m.deproject(u, v, depth))
    assert pu == pytest.approx(u, abs=1e-9)
    assert pv == pytest.approx(v, abs=1e-9)


def test_render_rejects_bad_requests(client):
    m = CameraModel(32, 24, HFOV)
    with pytest.raises(ValueError):
        cameras.render(client, FRONTAL_POSE, m, "ir")
    with pytest.raises(ValueError):
        cameras.render(client, FRONTAL_POSE, m, "depth", np.random.default_rng(0), -0.1)
    with pytest.raises(ValueError):
        cameras.render(client, FRONTAL_POSE, m, "depth", None, 0.01)
    with pytest.raises(ValueError):
        cameras.render(client, np.eye(3), m, "rgb")


# --- geometry of rendered images ------------------------------------------------------


def test_depth_of_box_face_centre_is_true_distance(box_world):
    model, _, depth = box_world
    face_centre = BOX_CENTRE - [BOX_HALF[0], 0, 0]
    ((u, v),) = projected_pixels(model, OBLIQUE_POSE, face_centre[None])
    iu, iv = int(round(u)), int(round(v))
    origin, dirs = optical_rays(model, OBLIQUE_POSE)
    true_depth = (face_centre[0] - origin[0]) / dirs[iv, iu, 0]
    assert depth[iv, iu] == pytest.approx(true_depth, abs=1e-3)
    opt = cameras.optical_pose(OBLIQUE_POSE)
    centre_depth = (face_centre - opt[:3, 3]) @ opt[:3, 2]
    assert abs(depth[iv, iu] - centre_depth) < 0.01


def test_deprojected_depth_lies_on_box_and_floor(box_world):
    model, _, depth = box_world
    origin, dirs = optical_rays(model, OBLIQUE_POSE)
    hit, t_near, axis = ray_box(origin, dirs, BOX_CENTRE, BOX_HALF)
    world = to_world(model, OBLIQUE_POSE, depth)
    face = hit & (axis == 0) & np.isfinite(depth)
    assert face.sum() > 5000
    assert np.max(np.abs(world[face][:, 0] - (BOX_CENTRE[0] - BOX_HALF[0]))) < 1e-3
    top = hit & (axis == 2) & np.isfinite(depth)
    assert top.sum() > 2000
    assert np.max(np.abs(world[top][:, 2] - 2 * BOX_HALF[2])) < 1e-3
    floor = ~hit & (dirs[..., 2] < 0) & np.isfinite(depth) & (depth < 5.0)
    assert floor.sum() > 50000
    assert np.max(np.abs(world[floor][:, 2])) < 1e-3
    inside = hit & np.isfinite(depth)
    assert np.percentile(np.abs(depth[inside] - t_near[inside]), 99) < 1e-3


def test_box_outline_matches_projected_edges(box_world):
    """Pixels where the image and the CameraInfo model disagree on the box all lie
    within half a pixel of a projected box edge (the pixel-offset check)."""
    model, rgb, depth = box_world
    origin, dirs = optical_rays(model, OBLIQUE_POSE)
    expected, _, _ = ray_box(origin, dirs, BOX_CENTRE, BOX_HALF)
    red = (rgb[..., 0] > 100) & (rgb[..., 1] < 60) & (rgb[..., 2] < 60)
    world = to_world(model, OBLIQUE_POSE, depth)
    with np.errstate(invalid="ignore"):
        in_box = np.all(np.abs(world - BOX_CENTRE) <= BOX_HALF + 1e-3, axis=-1)
    corners, pairs = box_edges(BOX_CENTRE, BOX_HALF)
    px = projected_pixels(model, OBLIQUE_POSE, corners)
    a = np.array([px[i] for i, _ in pairs])
    b = np.array([px[j] for _, j in pairs])
    for seen in (red, in_box):
        assert expected.sum() > 10000
        rows, cols = np.nonzero(seen != expected)
        assert len(rows) < 0.01 * expected.sum()
        if len(rows):
            dist = distance_to_segments(np.stack([cols, rows], axis=1).astype(float), a, b)
            assert dist.max() <= 0.5


def test_wall_edges_and_horizontal_fov(wall_client):
    cid, half_y = wall_client
    model = CameraModel(640, 480, HFOV)
    depth = cameras.render(cid, FRONTAL_POSE, model, "depth")
    wall = np.isfinite(depth)
    corners = np.array([[WALL_DISTANCE, half_y, 1.0], [WALL_DISTANCE, -half_y, -0.2]])
    (u_left, v_top), (u_right, v_bottom) = projected_pixels(model, FRONTAL_POSE, corners)
    cols = np.nonzero(wall.any(axis=0))[0]
    rows = np.nonzero(wall.any(axis=1))[0]
    assert abs((cols[0] - 0.5) - u_left) <= 0.5
    assert abs((cols[-1] + 0.5) - u_right) <= 0.5
    assert abs((rows[0] - 0.5) - v_top) <= 0.5
    assert abs((rows[-1] + 0.5) - v_bottom) <= 0.5
    seen_width = (cols[-1] - cols[0] + 1) / model.fx * WALL_DISTANCE
    assert seen_width == pytest.approx(2 * half_y, abs=WALL_DISTANCE / model.fx)
    hfov_seen = 2 * math.atan(half_y / WALL_DISTANCE * model.width / (cols[-1] - cols[0] + 1))
    assert hfov_seen == pytest.approx(HFOV, rel=3e-3)
    assert np.max(np.abs(depth[wall] - WALL_DISTANCE)) < 1e-3


def test_markers_appear_where_the_model_projects_them():
    """Small spheres at known points: their pixel centroids against three centre choices."""
    cid = pybullet.connect(pybullet.DIRECT)
    try:
        model = CameraModel(640, 480, HFOV)
        cam = pose([0.2, 0.15, 0.3], [0.0, 0.0, 0.0])
        opt = cameras.optical_pose(cam)
        grid = [(x, y) for x in (-0.35, 0.0, 0.35) for y in (-0.25, 0.0, 0.25)]
        markers = np.array([opt[:3, :3] @ [x, y, 1.2] + opt[:3, 3] for x, y in grid])
        for i, m in enumerate(markers):
            vis = pybullet.createVisualShape(
                pybullet.GEOM_SPHERE,
                radius=0.015,
                rgbaColor=[i / 9, 1 - i / 9, 0.5, 1],
                physicsClientId=cid,
            )
            pybullet.createMultiBody(0, -1, vis, list(m), physicsClientId=cid)
        depth = cameras.render(cid, cam, model, "depth")
        expected = projected_pixels(model, cam, markers)
        vv, uu = np.mgrid[0:480, 0:640]
        errors = []
        for u, v in expected:
            window = (np.abs(uu - u) < 30) & (np.abs(vv - v) < 30) & np.isfinite(depth)
            assert window.sum() > 100
            errors.append([uu[window].mean() - u, vv[window].mean() - v])
        errors = np.array(errors)
        assert np.max(np.abs(errors)) < 0.15
        # The usual pixel-centre convention (W/2 - 0.5, H/2 - 0.5) would be off by
        # +0.5 px in u and -0.5 px in v.
        naive = errors + [model.cx - (model.width / 2 - 0.5), model.cy - (model.height / 2 - 0.5)]
        assert np.all(np.abs(naive) > 0.35)
    finally:
        pybullet.disconnect(cid)


def test_red_box_reads_red(box_world):
    model, rgb, _ = box_world
    assert rgb.shape == (480, 640, 3) and rgb.dtype == np.uint8
    ((u, v),) = projected_pixels(model, OBLIQUE_POSE, (BOX_CENTRE - [BOX_HALF[0], 0, 0])[None])
    r, g, b = rgb[int(round(v)), int(round(u))].astype(int)
    assert r > 150 and g < 40 and b < 40


def test_no_return_is_nan(box_world, wall_client):
    model, _, depth = box_world
    assert depth.dtype == np.float32
    _, dirs = optical_rays(model, OBLIQUE_POSE)
    sky = dirs[..., 2] > 0.01
    assert sky.sum() > 1000
    assert np.all(np.isnan(depth[sky]))
    cid, _ = wall_client
    short = CameraModel(160, 120, HFOV, near=0.03, far=1.5)
    assert np.all(np.isnan(cameras.render(cid, FRONTAL_POSE, short, "depth")))
    reach = CameraModel(160, 120, HFOV, near=0.03, far=2.5)
    assert np.isfinite(cameras.render(cid, FRONTAL_POSE, reach, "depth")).mean() > 0.5


# --- noise --------------------------------------------------------------------------


@pytest.mark.parametrize("sigma", [0.01, 0.0025])
def test_depth_noise_has_the_given_sigma(wall_client, sigma):
    cid, _ = wall_client
    model = CameraModel(320, 240, HFOV)
    clean = cameras.render(cid, FRONTAL_POSE, model, "depth")
    noisy = cameras.render(cid, FRONTAL_POSE, model, "depth", np.random.default_rng(3), sigma)
    valid = np.isfinite(clean)
    assert valid.sum() > 40000
    assert np.array_equal(np.isfinite(noisy), valid)
    diff = noisy[valid].astype(float) - clean[valid]
    assert np.std(diff) == pytest.approx(sigma, rel=0.05)
    assert abs(np.mean(diff)) < 0.02 * sigma


def test_depth_noise_clips_to_the_range():
    model = CameraModel(8, 8, HFOV, near=0.03, far=10.0)
    depth = np.full((8, 8), 0.031, np.float32)
    depth[0, 0] = np.nan
    noisy = cameras.add_depth_noise(depth, np.random.default_rng(0), 0.01, model)
    assert np.isnan(noisy[0, 0])
    finite = noisy[np.isfinite(noisy)]
    assert 0 < finite.size < 63 and finite.min() >= model.near


def test_rgb_noise_has_the_given_sigma(wall_client):
    cid, _ = wall_client
    model = CameraModel(320, 240, HFOV)
    clean = cameras.render(cid, FRONTAL_POSE, model, "rgb")
    noisy = cameras.render(cid, FRONTAL_POSE, model, "rgb", np.random.default_rng(5), 4.0)
    assert noisy.dtype == np.uint8 and noisy.shape == (240, 320, 3)
    unclipped = (clean > 20) & (clean < 235)
    assert unclipped.sum() > 100000
    diff = noisy[unclipped].astype(float) - clean[unclipped]
    assert np.std(diff) == pytest.approx(math.sqrt(16 + 1 / 12), rel=0.05)
    assert abs(np.mean(diff)) < 0.05


def test_same_seed_same_images(wall_client):
    cid, _ = wall_client
    model = CameraModel(160, 120, HFOV)

    def shot(seed):
        rng = np.random.default_rng(seed)
        return cameras.render_both(cid, FRONTAL_POSE, model, rng, rgb_sigma=3.0, depth_sigma=0.01)

    (rgb_a, d_a), (rgb_b, d_b), (rgb_c, d_c) = shot(11), shot(11), shot(12)
    assert np.array_equal(rgb_a, rgb_b)
    np.testing.assert_array_equal(d_a, d_b)
    assert not np.array_equal(rgb_a, rgb_c)
    assert not np.allclose(d_a, d_c, equal_nan=True)


def test_render_both_matches_single_streams(wall_client):
    cid, _ = wall_client
    model = CameraModel(160, 120, HFOV)
    rgb, depth = cameras.render_both(cid, FRONTAL_POSE, model)
    assert np.array_equal(rgb, cameras.render(cid, FRONTAL_POSE, model, "rgb"))
    np.testing.assert_array_equal(depth, cameras.render(cid, FRONTAL_POSE, model, "depth"))
