"""Scene variants (euroc_eval.variants) and tests/stage_scene.py; no ROS.

The constraint checks here do not reuse the module's footprint circles: they sample each
shape's footprint densely (points inside the shape, projected onto the table) and measure
point-to-point distances, and they take the resting height from the TaskDescription's
shape bounds.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from euroc_description import robot
from euroc_description.colors import NAMED_COLORS, color_name_of
from euroc_description.poses import pose_to_matrix
from euroc_eval import variants
from euroc_eval.variants import Limits, VariantError, make_variant, write_variant
from euroc_sim.scenes import SceneLibrary, load_scene_file

REPO = Path(__file__).resolve().parents[3]
STAGE = REPO / "tests" / "stage_scene.py"
PALETTE = set(NAMED_COLORS.values())
VARIED = [f"task1_v{v}" for v in (1, 2, 3)] + [
    "task2_v1_3",
    "task2_v2_3",
    "task2_v3_3",
    "task3_v1",
    "task3_v2",
    "task4_v1_1",
    "task4_v2_2",
    "task4_v3_3",
]
SEEDS = (0, 1, 7)


@pytest.fixture(scope="module")
def library():
    return SceneLibrary()


@pytest.fixture(scope="module")
def written(tmp_path_factory, library):
    """{(scene, seed): loaded variant} for the scenes of VARIED and SEEDS."""
    out = tmp_path_factory.mktemp("variants")
    paths = {(s, k): write_variant(s, out, k) for s in VARIED for k in SEEDS}
    lib = SceneLibrary([out])
    return {key: lib.load(p.stem) for key, p in paths.items()}


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    return env


# --- sampled footprints (independent of the module's circles) -------------------------------


def _shape_points(shape, pose, step=0.004):
    T = pose_to_matrix(pose) @ pose_to_matrix(shape.pose)
    if shape.type == "box":
        h = np.asarray(shape.size, dtype=float) / 2.0
    else:
        h = np.array([shape.radius, shape.radius, shape.length / 2.0])
    axes = [np.linspace(-hi, hi, max(2, int(math.ceil(2 * hi / step)) + 1)) for hi in h]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    if shape.type == "cylinder":
        grid = grid[np.hypot(grid[:, 0], grid[:, 1]) <= shape.radius + 1e-12]
    pts = (grid @ T[:3, :3].T + T[:3, 3])[:, :2]
    # the points of one vertical line project onto one: keep one per half-step cell
    _, keep = np.unique(np.round(pts / (step / 2.0)), axis=0, return_index=True)
    return pts[np.sort(keep)]


def _footprint(obj, pose):
    return np.concatenate([_shape_points(s, pose) for s in obj.shapes])


def _gap(a, b) -> float:
    d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
    return float(d.min())


def _zmin(obj, pose) -> float:
    T = pose_to_matrix(pose)
    return min(float(s.bounds(T)[0][2]) for s in obj.shapes)


# --- tests -----------------------------------------------------------------------------------


def test_variants_load_back_self_contained(written):
    for (scene, seed), var in written.items():
        name = f"{scene}_var{seed}"
        assert var.name == name
        assert var.public["task_name"] == name
        assert var.public["log_filename"] == f"euroc_c2s1_{name}.log"
        raw = yaml.safe_load(var.path.read_text())
        assert set(raw) == {"public_description", "internal_description"}, name
        assert var.files == (var.path,), "no includes"
        assert var.description is not None


def test_same_seed_byte_identical_across_processes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out, hashseed in ((a, "1"), (b, "2")):
        env = {**_env(), "PYTHONHASHSEED": hashseed}
        cmd = [sys.executable, "-m", "euroc_eval.variants", "--scene", "task2_v3_3"]
        cmd += ["--scene", "task4_v2_2", "--seed", "11", "--count", "2", "--out", str(out)]
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        assert len(res.stdout.split()) == 4
    names = sorted(p.name for p in a.glob("*.yml"))
    assert names == [
        "task2_v3_3_var11.yml",
        "task2_v3_3_var12.yml",
        "task4_v2_2_var11.yml",
        "task4_v2_2_var12.yml",
    ]
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    again = write_variant("task2_v3_3", tmp_path / "c", 11)
    assert again.read_bytes() == (a / "task2_v3_3_var11.yml").read_bytes()


def test_different_seeds_differ(written):
    for scene in VARIED:
        starts = [
            sorted(tuple(o["start_pose"]) for o in written[(scene, k)].internal["objects"].values())
            for k in SEEDS
        ]
        for x, y in itertools.combinations(starts, 2):
            assert x != y, scene
        texts = {written[(scene, k)].path.read_text().split("\n", 1)[1] for k in SEEDS}
        assert len(texts) == len(SEEDS), scene


def test_perturbations_within_their_ranges(written, library):
    lim = variants.DEFAULT_LIMITS
    for (scene, seed), var in written.items():
        src = library.load(scene)
        kinds = {n.rsplit("_", 1)[-1]: n for n in src.public["objects"]}
        assert len(kinds) == len(src.public["objects"])
        for name in var.public["objects"]:
            old = kinds[name.rsplit("_", 1)[-1]]
            a, b = src.start_pose(old), var.start_pose(name)
            assert abs(a[0] - b[0]) <= lim.xy_shift + 1e-4, (scene, seed, name)
            assert abs(a[1] - b[1]) <= lim.xy_shift + 1e-4, (scene, seed, name)
            assert a[3:5] == b[3:5], "roll and pitch kept"
            s0, s1 = src.description.objects[old], var.description.objects[name]
            scale = s1.mass / s0.mass
            assert 0.9**3 - 1e-3 <= scale <= 1.1**3 + 1e-3, (scene, seed, name)
            assert [s.density for s in s0.shapes] == [s.density for s in s1.shapes]
        for zn, zone in var.public["target_zones"].items():
            z0 = src.public["target_zones"][zn]
            d = np.subtract(zone["target_position"], z0["target_position"])
            assert np.all(np.abs(d) <= lim.zone_shift + 1e-4), (scene, seed, zn)
            assert zone["max_distance"] == z0["max_distance"]
        for on, obs in (var.internal.get("obstacles") or {}).items():
            o0 = src.internal["obstacles"][on]
            d = np.subtract(obs["start_pose"], o0["start_pose"])
            assert np.all(np.abs(d[:2]) <= lim.obstacle_shift + 1e-4) and not d[2:].any()
            assert obs["shape"] == o0["shape"] and obs["color"] == o0["color"]


def test_zone_object_pairing_kept(written, library):
    for (scene, _), var in written.items():
        src = library.load(scene)
        assert sorted(var.public["target_zones"]) == sorted(src.public["target_zones"])
        for zn, zone in var.public["target_zones"].items():
            old = src.public["target_zones"][zn]["expected_object"]
            new = zone["expected_object"]
            assert new in var.public["objects"]
            assert new.rsplit("_", 1)[-1] == old.rsplit("_", 1)[-1], (scene, zn)


def test_colours_distinct_from_palette_and_words_follow(written):
    for (scene, seed), var in written.items():
        colours = [o["color"] for o in var.public["objects"].values()]
        obstacles = [o["color"] for o in (var.internal.get("obstacles") or {}).values()]
        assert set(colours) <= PALETTE, (scene, seed)
        assert len(set(colours)) == len(colours), (scene, seed)
        assert not set(colours) & set(obstacles), (scene, seed)
        assert variants.TABLE_COLOR not in colours
        for name, spec in var.public["objects"].items():
            word = color_name_of(spec["color"])
            assert name.split("_")[0] == word, (scene, seed, name)
            others = set(NAMED_COLORS) - {word}
            text = spec["description"]
            assert word in text and not any(o in text.split() for o in others), text


def test_objects_rest_on_the_table_and_fit_the_gripper(written):
    opening = robot.GRIPPER_MAX_OPENING - variants.DEFAULT_LIMITS.grip_margin
    for (scene, seed), var in written.items():
        for name, obj in var.description.objects.items():
            assert abs(_zmin(obj, var.start_pose(name))) < 1e-5, (scene, seed, name)
            widths = [min(s.size) if s.type == "box" else 2 * s.radius for s in obj.shapes]
            assert min(widths) <= opening + 1e-9, (scene, seed, name, widths)
            assert 0.05 <= obj.mass <= 0.6, (scene, seed, name)


def test_no_overlaps_on_the_table_and_in_reach(written):
    for (scene, seed), var in written.items():
        objs = var.description.objects
        fp = {n: _footprint(o, var.start_pose(n)) for n, o in objs.items()}
        obs = {n: _obstacle_points(o) for n, o in (var.internal.get("obstacles") or {}).items()}
        key = (scene, seed)
        for n, pts in fp.items():
            assert np.all(np.abs(pts) <= 1.0 - 0.02), (key, n, "off the table")
            assert np.hypot(pts[:, 0], pts[:, 1]).min() > 0.25, (key, n, "on the arm base")
        for a, b in itertools.combinations(fp, 2):
            assert _gap(fp[a], fp[b]) > 0.03, (key, a, b)
        for zn, zone in var.public["target_zones"].items():
            c = np.asarray(zone["target_position"][:2])
            r = zone["max_distance"]
            assert np.all(np.abs(c) + r <= 1.0), (key, zn)
            for n, pts in fp.items():
                assert np.hypot(*(pts - c).T).min() > r + 0.02, (key, zn, n)
            for n, pts in obs.items():
                assert np.hypot(*(pts - c).T).min() >= r + 0.25 - 1e-9, (key, zn, n)
        for n, pts in fp.items():
            for o, opts in obs.items():
                assert _gap(pts, opts) >= 0.25 - 1e-9, (key, n, o)
        if var.internal["two_axes_table"]["range"] == [0.0, 0.0]:
            centres = [var.start_pose(n)[:2] for n in objs]
            centres += [z["target_position"][:2] for z in var.public["target_zones"].values()]
            for c in centres:
                assert 0.3 <= math.hypot(*c) <= 0.75, (key, c)
        assert variants.check_layout(var.public, var.internal) == []


def _obstacle_points(spec):
    from euroc_description.description import Shape

    pts = []
    for s in spec["shape"]:
        shape = Shape(
            type=s["type"],
            pose=s["pose"],
            density=s.get("density", 1.0),
            size=s.get("size"),
            radius=s.get("radius"),
            length=s.get("length"),
        )
        pts.append(_shape_points(shape, spec["start_pose"], step=0.01))
    return np.concatenate(pts)


def test_grip_cap_for_wide_objects(library):
    # task1_v2's cube is 6 cm and its lying cylinder 6 cm across: at most 6.5 cm, ever.
    scene = library.load("task1_v2")
    for seed in range(40):
        var = make_variant(scene, seed)
        for spec in var.data["public_description"]["objects"].values():
            assert variants.grippable_width(spec["shape"]) <= 0.065 + 1e-9


def test_only_one_object_keeps_its_zone_layout_and_errors(tmp_path, library):
    path = write_variant("task2_v1_1", tmp_path, keep=["red_cube"])
    assert path.stem == "task2_v1_1_only_red_cube"
    var, src = SceneLibrary([tmp_path]).load(path.stem), library.load("task2_v1_1")
    assert list(var.public["objects"]) == ["red_cube"]
    assert [z["expected_object"] for z in var.public["target_zones"].values()] == ["red_cube"]
    assert list(var.internal["objects"]) == ["red_cube"]
    assert var.internal["calibration_errors"] == src.internal["calibration_errors"]
    with pytest.raises(VariantError, match="no object 'nope'"):
        write_variant("task2_v1_1", tmp_path, keep=["nope"])


def test_identity_equals_the_merged_source(tmp_path, library):
    for scene in ("task1_v1", "task2_v3_3", "task4_v2_2", "task5_v1", "task6_v2"):
        path = write_variant(scene, tmp_path, identity=True)
        assert path.name == f"{scene}_identity.yml"
        var = SceneLibrary([tmp_path]).load(path.stem)
        src = library.load(scene)
        assert var.internal == src.internal
        pub = dict(var.public)
        assert pub.pop("task_name") == f"{scene}_identity"
        assert pub.pop("log_filename") == f"euroc_c2s1_{scene}_identity.log"
        ref = dict(src.public)
        ref.pop("task_name"), ref.pop("log_filename")
        assert pub == ref
        assert list(var.public) == list(src.public), "key order kept"


@pytest.mark.parametrize("scene", ["task5_v1", "task6_v3"])
def test_tasks_5_and_6_refused(tmp_path, library, scene):
    with pytest.raises(VariantError, match="out of scope"):
        make_variant(library.load(scene), 0)
    with pytest.raises(VariantError, match=scene):
        write_variant(scene, tmp_path, 3)
    assert not list(tmp_path.glob("*.yml"))
    cmd = [sys.executable, "-m", "euroc_eval.variants", "--scene", scene, "--out", str(tmp_path)]
    res = subprocess.run(cmd, env=_env(), capture_output=True, text=True)
    assert res.returncode == 1 and res.stdout == ""
    assert "out of scope" in res.stderr


def test_bounded_tries_then_a_clear_error(library):
    scene = library.load("task2_v1_3")
    with pytest.raises(VariantError, match="no valid variant in 5 draws.*closer than"):
        make_variant(scene, 0, Limits(object_gap=0.5, max_tries=5))


def test_check_layout_sees_overlaps_and_the_table_edge(library):
    scene = library.load("task1_v1")
    public, internal = variants.flatten(scene).values()
    assert variants.check_layout(public, internal) == []
    objs = internal["objects"]
    names = list(objs)
    objs[names[1]]["start_pose"][:2] = objs[names[0]]["start_pose"][:2]
    bad = variants.check_layout(public, internal)
    assert any("closer than" in b for b in bad)
    objs[names[1]]["start_pose"][:2] = [0.99, 0.0]
    bad = variants.check_layout(public, internal)
    assert any("leaves the table" in b for b in bad) and any("outside" in b for b in bad)


def test_written_file_passes_the_scene_library(tmp_path):
    path = write_variant("task3_v3", tmp_path, 42)
    assert load_scene_file(path).name == "task3_v3_var42"
    assert not [p for p in tmp_path.iterdir() if p.suffix != ".yml"], "no temp files left"


def test_stage_scene_prints_only_the_name(tmp_path):
    out = tmp_path / "staged" / "deep"
    res = subprocess.run(
        [sys.executable, str(STAGE), "task1_v1", str(out)],
        env=_env(),
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout == "task1_v1_identity"
    assert (out / "task1_v1_identity.yml").is_file()
    res = subprocess.run(
        [sys.executable, str(STAGE), "task3_v1", str(out), "--seed", "4"],
        env=_env(),
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0 and res.stdout == "task3_v1_var4"
    assert SceneLibrary([out]).load("task3_v1_var4").public["task_name"] == "task3_v1_var4"
    for bad in (["task6_v1", str(out), "--seed", "1"], ["no_such_scene", str(out)]):
        res = subprocess.run(
            [sys.executable, str(STAGE), *bad], env=_env(), capture_output=True, text=True
        )
        assert res.returncode == 1 and res.stdout == "", bad
        assert res.stderr.startswith("stage_scene: ")
    assert os.access(STAGE, os.X_OK)
    assert STAGE.read_text().startswith("#!/usr/bin/env python3\n")


# sha256 of Variant.text: a seed's draw must not change unnoticed (the suite runs the
# variants of seed 5). Update a digest only when the draw or its source scene changes on
# purpose.
PINNED = {
    ("task1_v1", 5): "893b818d53b3f2b2858339c7f486f4ff93f3c695f8c65b1e24e69fccc4a835fd",
    ("task2_v2_1", 5): "f90421da0b1232da8249c655835c67210059aced7570ded91ac4299295d0282e",
    ("task3_v1", 5): "94f3431234a1e07cc1def9cdd637de7ea341b3adad2b82e9eb4fdbab280d537a",
    ("task4_v1_1", 5): "a9da58c5ee0ef96e7d643142c9be77b9593372353a6e2c006a8c0af012e9fa9c",
    ("task4_v3_3", 11): "5ab47e01557593b7282023f7e71c66356a64c7a07fe32f444604638560bdddb7",
}


@pytest.mark.parametrize(("scene", "seed"), sorted(PINNED))
def test_the_draw_of_a_seed_is_pinned(library, scene, seed):
    text = make_variant(library.load(scene), seed).text
    assert hashlib.sha256(text.encode()).hexdigest() == PINNED[(scene, seed)], text


def test_check_layout_names_every_violation_in_order(library):
    public, internal = variants.flatten(library.load("task4_v1_1")).values()
    internal["two_axes_table"]["range"] = [0.0, 0.0]  # axes locked: the reach counts
    objs, zones = internal["objects"], public["target_zones"]
    objs["yellow_cube"]["start_pose"][2] += 0.01
    objs["cyan_cylinder"]["start_pose"][:2] = [-0.2, 0.45]
    objs["red_handle"]["start_pose"][:2] = [0.99, 0.0]
    zones["target_zone_3"]["target_position"][:2] = [-0.8, -0.7]
    zones["target_zone_1"]["expected_object"] = "blue_cube"
    internal["obstacles"]["wall"]["start_pose"][1] = 0.2
    assert variants.check_layout(public, internal) == [
        "yellow_cube: lowest point at z = 0.010000, not on the table",
        "red_handle: leaves the table",
        "red_handle: 0.990 m from the arm base, outside (0.3, 0.75)",
        "cyan_cylinder: closer than 0.25 m to obstacle wall",
        "obstacle wall: within 0.25 m of the arm base",
        "target_zone_1: 1.202 m from the arm base, outside (0.3, 0.75)",
        "target_zone_1: expects 'blue_cube', not an object of the scene",
        "target_zone_2: 1.202 m from the arm base, outside (0.3, 0.75)",
        "target_zone_2 and target_zone_3: centres 0.158 m apart",
        "target_zone_3: 1.063 m from the arm base, outside (0.3, 0.75)",
    ]
