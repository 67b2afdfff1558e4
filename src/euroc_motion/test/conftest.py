"""Shared fixtures: a task 4 description and its true obstacles as boxes (tests may read
scene files; the framework never does)."""

from __future__ import annotations

import numpy as np
import pytest

from euroc_description.description import TaskDescription
from euroc_description.poses import pose_to_matrix


def _scene(name):
    euroc_sim_scenes = pytest.importorskip("euroc_sim.scenes")
    return euroc_sim_scenes.SceneLibrary().load(name)


def obstacle_boxes(scene):
    boxes = []
    for o in (scene.internal.get("obstacles") or {}).values():
        T = pose_to_matrix(o["start_pose"])
        for s in o["shape"]:
            boxes.append((T @ pose_to_matrix(s.get("pose", [0.0] * 6)), np.asarray(s["size"])))
    return boxes


@pytest.fixture(scope="session")
def task4():
    scene = _scene("task4_v1_2")
    return TaskDescription.from_yaml(scene.public_yaml, "task4_v1_2"), obstacle_boxes(scene)


@pytest.fixture(scope="session")
def task1():
    scene = _scene("task1_v1")
    return TaskDescription.from_yaml(scene.public_yaml, "task1_v1")
