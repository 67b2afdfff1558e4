"""The observer's services' answers to bad requests, offline (no ROS master).

The node is built without its publishers, subscribers and services
(``Observer.__new__``), holding task1_v1's description as its callback would; what
would call the interface fails the test.
"""

from __future__ import annotations

import threading

import pytest

srv = pytest.importorskip("euroc_msgs.srv")
scenes = pytest.importorskip("euroc_sim.scenes")
ros_observer = pytest.importorskip("euroc_observer.ros_observer")


def observer():
    o = ros_observer.Observer.__new__(ros_observer.Observer)
    o.samples, o.description_wait = 10, 0.01
    o.lock, o.described = threading.Lock(), threading.Event()
    o.description = scenes.SceneLibrary().load("task1_v1").description
    o.described.set()

    def no_interface(*_args, **_kw):
        raise AssertionError("the request should have been refused before any sampling")

    o._sample_forces = no_interface
    return o


@pytest.mark.parametrize("samples", [ros_observer.MAX_GRIP_SAMPLES + 1, 252270, 2**32 - 1])
def test_check_grip_samples_beyond_the_most(samples):
    # the fuzzer's check_grip(blue_handle, samples=252270): 252270 samples 0.02 s apart,
    # an answer after 84 simulated minutes
    resp = observer()._check_grip(srv.CheckGripRequest(object_name="blue_handle", samples=samples))
    assert "samples" in resp.error_message and str(samples) in resp.error_message


def test_check_grip_unknown_object_still_refused_first_by_name():
    resp = observer()._check_grip(srv.CheckGripRequest(object_name="nope", samples=3))
    assert "unknown object" in resp.error_message
