import threading

import pytest

from euroc_state_machine.calls import NoAnswer, within


def test_an_answer_within_the_bound_is_returned():
    assert within(lambda: 42, timeout=5.0) == 42


def test_the_call_s_own_error_reaches_the_caller():
    def broken():
        raise ValueError("bad request")

    with pytest.raises(ValueError, match="bad request"):
        within(broken, timeout=5.0)


def test_a_hung_call_is_given_up_and_its_late_answer_dropped():
    release, finished = threading.Event(), threading.Event()

    def hung():
        release.wait(10.0)
        finished.set()
        return "late"

    with pytest.raises(NoAnswer, match="vision/capture: no answer within 0.05 s"):
        within(hung, timeout=0.05, name="vision/capture")
    release.set()
    assert finished.wait(5.0)  # the abandoned call ended by itself, nobody waited for it
