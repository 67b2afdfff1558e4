"""Requests sent again when the interface refuses them (euroc_common.retry)."""

from types import SimpleNamespace

import pytest

from euroc_common.retry import send_again_if_refused


def answers(*messages):
    it = iter(messages)

    def call():
        m = next(it)
        if isinstance(m, BaseException):
            raise m
        return SimpleNamespace(error_message=m)

    return call


def test_a_refusal_once_is_sent_again_and_the_answer_carried_out_returned():
    logged = []
    a = send_again_if_refused(answers("busy", ""), "move", log=logged.append, sleep=lambda s: None)
    assert a.error_message == ""
    assert logged == ["move refused (busy); sending it again (2 of 3)"]


def test_a_request_refused_every_time_returns_the_last_refusal():
    calls = answers("bad joint", "bad joint", "bad joint", "never asked")
    a = send_again_if_refused(calls, "move", sleep=lambda s: None)
    assert a.error_message == "bad joint"


def test_a_transport_error_is_retried_then_raised():
    a = send_again_if_refused(answers(OSError("reset"), ""), "x", sleep=lambda s: None)
    assert a.error_message == ""
    with pytest.raises(OSError, match="gone"):
        send_again_if_refused(answers(*[OSError("gone")] * 3), "x", sleep=lambda s: None)


def test_one_attempt_is_one_call():
    a = send_again_if_refused(answers("no", ""), "x", attempts=1, sleep=lambda s: None)
    assert a.error_message == "no"
