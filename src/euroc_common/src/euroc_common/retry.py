"""Requests to the challenge's interface, sent again when it refuses them.

A cell's controller refuses a request now and then for reasons of its own (busy, a
transient fault), and then it has not carried it out: the same request may be sent again.
A request that is refused every time is refused for what it asks, and the caller reports
the last answer. ROS-free: the call, the pause and the log are the caller's.
"""

from __future__ import annotations

import time
from collections.abc import Callable

ATTEMPTS = 3  # tries of one request in all
PAUSE = 0.2  # wall s between two tries


def refused(answer) -> str:
    """The refusal in an answer: its ``error_message`` ('' when it was carried out)."""
    return str(getattr(answer, "error_message", "") or "")


def send_again_if_refused(
    call: Callable[[], object],
    what: str,
    attempts: int = ATTEMPTS,
    pause: float = PAUSE,
    log: Callable[[str], None] | None = None,
    errors: tuple[type[BaseException], ...] = (OSError,),
    sleep: Callable[[float], None] = time.sleep,
):
    """``call()`` up to ``attempts`` times while its answer is a refusal or it raises one
    of ``errors``; the first answer carried out, else the last refusal (or the last
    exception, raised again). Each try but the first is logged with why it was needed."""
    attempts = max(int(attempts), 1)
    for i in range(attempts):
        try:
            answer = call()
        except errors as exc:
            if i + 1 == attempts:
                raise
            why = f"{type(exc).__name__}: {exc}"
        else:
            why = refused(answer)
            if not why or i + 1 == attempts:
                return answer
        if log is not None:
            log(f"{what} refused ({why}); sending it again ({i + 2} of {attempts})")
        sleep(pause)
    raise AssertionError("unreachable")
