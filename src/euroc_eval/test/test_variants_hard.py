"""Hard scene variants (euroc_eval.variants_hard); no ROS."""

from __future__ import annotations

import math

import pytest

from euroc_description.colors import normalize_hex
from euroc_eval.variants import check_layout, write_variant
from euroc_eval.variants_hard import (
    HARD_LIMITS,
    blocking_violations,
    colour_repeats,
    hard_name,
    make_hard_variant,
)
from euroc_sim.scenes import SceneLibrary

SCENES = ["task1_v1", "task2_v1_3", "task3_v1", "task4_v1_1", "task4_v2_2", "task4_v3_3"]
SEEDS = range(6)


@pytest.fixture(scope="module")
def drawn():
    lib = SceneLibrary()
    out = {}
    for name in SCENES:
        scene = lib.load(name)
        out[name] = (scene, [make_hard_variant(scene, k) for k in SEEDS])
    return out


def parts(v):
    return v.data["public_description"], v.data["internal_description"]


def test_every_hard_variant_keeps_the_layout_rules_and_its_obstacles_in_the_way(drawn):
    for name, (_, vs) in drawn.items():
        for v in vs:
            pub, internal = parts(v)
            assert check_layout(pub, internal, HARD_LIMITS) == [], (name, v.seed)
            assert blocking_violations(pub, internal) == [], (name, v.seed)
            assert v.name == hard_name(name, v.seed) == pub["task_name"]


def test_objects_are_placed_anew_not_shifted(drawn):
    """Light variants move an object by at most 5 cm; a hard one anywhere on the table."""
    moved = []
    for _, (scene, vs) in drawn.items():
        for v in vs:
            for n, spec in parts(v)[1]["objects"].items():
                a, b = scene.internal["objects"][n]["start_pose"], spec["start_pose"]
                moved.append(math.dist(a[:2], b[:2]))
                assert b[3:5] == a[3:5]  # the same resting face
    assert max(moved) > 0.5 and sum(d > 0.1 for d in moved) > len(moved) / 2


def test_colours_repeat_among_objects_and_obstacles(drawn):
    repeats = [colour_repeats(*parts(v)) for _, (_, vs) in drawn.items() for v in vs]
    assert sum(repeats) > 0
    task4 = [v for n, (_, vs) in drawn.items() if n.startswith("task4") for v in vs]
    shared = 0
    for v in task4:
        pub, internal = parts(v)
        obst = {normalize_hex(o["color"]) for o in internal["obstacles"].values()}
        shared += any(normalize_hex(o["color"]) in obst for o in pub["objects"].values())
    assert shared > 0  # some object has an obstacle's colour


def test_zones_move_by_up_to_ten_centimetres(drawn):
    shifts = []
    for _, (scene, vs) in drawn.items():
        for v in vs:
            for zn, z in parts(v)[0]["target_zones"].items():
                p = scene.public["target_zones"][zn]["target_position"]
                d = [abs(a - b) for a, b in zip(z["target_position"][:2], p[:2], strict=True)]
                assert max(d) <= HARD_LIMITS.zone_shift + 1e-9
                shifts.append(max(d))
    assert max(shifts) > 0.05


def test_calibration_errors_keep_their_magnitudes_with_random_signs(drawn):
    flipped = 0
    for _, (scene, vs) in drawn.items():
        source = scene.internal.get("calibration_errors") or {}
        for v in vs:
            errs = parts(v)[1].get("calibration_errors") or {}
            assert set(errs) == set(source)
            for frame, e in errs.items():
                assert [abs(x) for x in e] == pytest.approx([abs(x) for x in source[frame]])
                flipped += sum(
                    (x < 0) != (y < 0) for x, y in zip(e, source[frame], strict=True) if y
                )
    assert flipped > 0


def test_obstacles_move_and_turn_and_one_out_of_the_way_is_refused(drawn):
    scene, vs = drawn["task4_v1_1"]
    turned = [v for v in vs if parts(v)[1]["obstacles"]["wall"]["start_pose"][5] != 0.0]
    assert turned
    pub, internal = parts(vs[0])
    wall = internal["obstacles"]["wall"]
    wall["start_pose"] = [0.9, -0.9, *wall["start_pose"][2:]]  # in a corner, in no one's way
    why = blocking_violations(pub, internal)
    assert why == ["obstacle wall: in the way of no object to its zone"]


def test_a_hard_variant_is_repeatable_and_loads_as_a_scene(tmp_path, drawn):
    scene, vs = drawn["task4_v2_2"]
    assert make_hard_variant(scene, 3).text == vs[3].text
    path = write_variant("task4_v2_2", tmp_path, 3, hard=True)
    assert path.name == "task4_v2_2_hard3.yml"
    assert path.read_text() == vs[3].text
    loaded = SceneLibrary([tmp_path]).load("task4_v2_2_hard3")
    assert set(loaded.description.objects) == set(scene.description.objects)
