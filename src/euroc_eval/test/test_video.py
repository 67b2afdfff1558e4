"""Projection of the target zones and the GIF from overview frames."""

import numpy as np
import pytest
import yaml

from euroc_eval import video


def _camera(tmp_path):
    from euroc_sim.evaluation import overview_camera

    model, pose = overview_camera()
    info = {"camera_info": model.camera_info(), "pose_world": pose.tolist(), "period": 1.0}
    (tmp_path / "camera.yaml").write_text(yaml.safe_dump(info))
    return model, pose


def test_projection_matches_the_camera_model(tmp_path):
    from euroc_sim.cameras import optical_pose

    model, pose = _camera(tmp_path)
    K, T = video.load_camera(tmp_path)
    pts = np.array([[0.0, 0.0, 0.0], [0.4, -0.3, 0.1], [-0.5, 0.5, 0.0]])
    uv, front = video.project(pts, K, T)
    assert front.all()
    opt = np.linalg.inv(optical_pose(pose))
    p = pts @ opt[:3, :3].T + opt[:3, 3]
    u, v = model.project(p)
    assert uv[:, 0] == pytest.approx(u) and uv[:, 1] == pytest.approx(v)
    # The camera looks at the origin: it lands at the principal point.
    assert uv[0] == pytest.approx([model.cx, model.cy], abs=1e-6)
    behind = T[:3, 3] + 1.0 * (T[:3, 3] - np.zeros(3))
    assert not video.project([behind], K, T)[1][0]


def test_zone_outlines(tmp_path):
    _camera(tmp_path)
    K, T = video.load_camera(tmp_path)
    zones = {
        "z1": {"target_position": [0.0, 0.0, 0.0], "max_distance": 0.1},
        "z2": {"target_position": [0.4, 0.4, 0.0], "max_distance": 0.05},
        "broken": {"max_distance": 0.1},
    }
    outlines = dict(video.zone_outlines(zones, K, T, n=32))
    assert set(outlines) == {"z1", "z2"}
    ring = outlines["z1"]
    assert ring.shape == (33, 2)
    centre = video.project([[0.0, 0.0, 0.0]], K, T)[0][0]
    assert np.all(np.linalg.norm(ring - centre, axis=1) > 3)  # a circle around the centre
    assert np.linalg.norm(ring.mean(axis=0) - centre) < 5
    assert (np.ptp(outlines["z2"], axis=0) < np.ptp(ring, axis=0)).all()  # smaller zone


def test_make_gif(tmp_path):
    import imageio.v2 as imageio

    model, _ = _camera(tmp_path)
    assert video.make_gif(tmp_path, {}, tmp_path / "none.gif") == 0
    assert not (tmp_path / "none.gif").exists()
    for ms in (2000, 0, 1000, 3000):
        img = np.full((model.height, model.width, 3), 60, np.uint8)
        imageio.imwrite(tmp_path / f"frame_{ms:08d}.png", img)
    (tmp_path / "frame_bad.png").write_bytes(b"")
    assert [t for t, _ in video.frames(tmp_path)] == [0.0, 1.0, 2.0, 3.0]
    zones = {"z": {"target_position": [0.0, 0.0, 0.0], "max_distance": 0.1}}
    n = video.make_gif(tmp_path, zones, tmp_path / "out" / "run.gif", "run", max_frames=3)
    assert n == 3
    frames = imageio.mimread(tmp_path / "out" / "run.gif")
    assert len(frames) == 3 and frames[0].shape[:2] == (model.height, model.width)
    # The zone colour is drawn around the image centre (where the origin projects).
    f = np.asarray(frames[0])[..., :3].astype(int)
    zone = np.all(np.abs(f - np.array(video.ZONE_COLOR)) < 40, axis=-1)
    ys, xs = np.nonzero(zone[20:, :])
    assert len(xs) > 20
    assert abs(xs.mean() - model.cx) < 40
