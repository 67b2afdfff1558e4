"""The vision benchmark's close looks at a scene's objects (CloseRange, no ROS): where each
look aims, the TCP scan once per scene when a view is out of reach, and the mount-offset
pair on the first object found."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from euroc_eval import bench_vision
from euroc_eval.bench_vision import TILT, CloseRange


class FakeRunner:
    """The Runner's moves, captures and services as set answers; `calls` records them."""

    def __init__(self, reach=None, survey=None, message=""):
        self.args = SimpleNamespace(close_view="camera", mount_pair=True, tilt=True)
        self.calls = []
        self.reach_answer = reach or (lambda yaw, tilt: [0.1] * 7)
        self.survey_answer = survey
        self.message = message

    def _aim(self, name, t_at, by_estimate):
        self.calls.append(("aim", name, by_estimate, tuple(t_at[:3, 3])))
        return t_at

    def _reach(self, desc, name, shapes, seed, t_at, by_estimate, yaw=0.0, tilt=0.0):
        self.calls.append(("reach", name, yaw, tilt))
        return self.reach_answer(yaw, tilt)

    def _map_scan(self, scene, desc, seed):
        self.calls.append(("map_scan",))
        return [0.2] * 7

    def _survey(self, scene, desc, name, seed):
        self.calls.append(("survey", name))
        return self.survey_answer, seed

    def capture(self, sensor, update_map, clear, refit=False):
        self.calls.append(("capture", sensor))
        return SimpleNamespace(success=True)

    def locate(self, name, sensor):
        self.calls.append(("locate", name))
        return SimpleNamespace(object=SimpleNamespace(status=1), message=self.message)

    def world_state(self):
        pose = [0.0] * 6
        return {
            "objects": {"a": {"pose": pose}, "b": {"pose": pose}},
            "robot": {"frames": {"tcp": pose}},
        }

    def believed(self, frame, state=None):
        return np.eye(4)

    def _evaluate(self, scene, mode, name, obj, public, calib, belief, true, viewpoint, state=None):
        self.calls.append(("evaluate", name, mode))
        return {"object": name, "status": "found"}


PUBLIC = {"objects": {"a": {"shape": []}, "b": {"shape": []}}}


def at(x, y):
    t = np.eye(4)
    t[:3, 3] = [x, y, 0.03]
    return t


@pytest.fixture(autouse=True)
def no_sleep(monkeypatch):
    monkeypatch.setattr(bench_vision, "time", SimpleNamespace(sleep=lambda s: None))


def close_range(runner, scan, clusters=None):
    return CloseRange(runner, "sc", None, PUBLIC, False, scan, clusters or {})


def test_an_object_the_scan_missed_is_looked_at_where_its_colour_was_rejected(capsys):
    runner = FakeRunner()
    row = close_range(runner, {"a": None}, {"a": np.array([0.3, 0.1, 0.02])}).look("a")
    assert row["status"] == "found"
    assert runner.calls[0] == ("aim", "a", True, (0.3, 0.1, 0.02))
    assert ("survey", "a") not in runner.calls
    assert "sc a: a close look at the rejected cluster" in capsys.readouterr().out


def test_an_object_found_neither_by_the_scan_nor_by_the_survey_is_not_found():
    runner = FakeRunner(survey=None)
    row = close_range(runner, {}).look("a")
    assert row == {
        "scene": "sc",
        "mode": "tcp",
        "object": "a",
        "calib": False,
        "status": "not found",
        "message": "not found by the scan nor by the TCP survey",
    }
    assert runner.calls == [("survey", "a")]


def test_a_view_out_of_reach_maps_the_tcp_views_once_per_scene():
    runner = FakeRunner(reach=lambda yaw, tilt: None)
    looks = close_range(runner, {"a": at(0.3, 0.1), "b": at(-0.3, 0.1)})
    assert looks.look("a")["status"] == "unreachable"
    assert [c[0] for c in runner.calls] == ["aim", "reach", "map_scan", "aim", "reach"]
    runner.calls.clear()
    assert looks.look("b")["status"] == "unreachable"
    assert [c[0] for c in runner.calls] == ["aim", "reach"]


def test_the_first_object_found_pairs_the_mount_offset_then_no_other_does():
    # the tilt to one side out of reach: the other side is taken
    runner = FakeRunner(reach=lambda yaw, tilt: None if tilt > 0 else [0.1] * 7)
    runner.message = "mount offset 1.0 0.5 mm"
    looks = close_range(runner, {"a": at(0.3, 0.1), "b": at(-0.3, 0.1)})
    assert looks.look("a")["status"] == "found"
    reaches = [c[2:] for c in runner.calls if c[0] == "reach"]
    assert reaches == [(0.0, 0.0), (math.pi, 0.0), (0.0, TILT), (0.0, -TILT), (0.0, 0.0)]
    assert [c[0] for c in runner.calls].count("capture") == 4  # view, turned, tilted, again
    assert looks.paired
    runner.calls.clear()
    assert looks.look("b")["status"] == "found"
    assert [c[0] for c in runner.calls] == ["aim", "reach", "capture", "evaluate"]


def test_without_an_offset_in_the_answers_the_next_object_pairs_again():
    runner = FakeRunner(message="fit")
    looks = close_range(runner, {"a": at(0.3, 0.1), "b": at(-0.3, 0.1)})
    looks.look("a")
    assert not looks.paired
    runner.calls.clear()
    looks.look("b")
    assert ("reach", "b", math.pi, 0.0) in runner.calls
