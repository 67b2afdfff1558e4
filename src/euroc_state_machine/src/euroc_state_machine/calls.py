"""A bound on calls that have none of their own.

A rospy service call waits for its answer without limit: a module that hangs would hold
the state machine's worker until the scene's time runs out. `within` runs such a call in a
daemon thread and gives up on it after a bound in wall time; the caller then reports the
module as not answering, and a late answer is dropped. Nothing here talks to ROS.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


class NoAnswer(Exception):
    """The call did not end within its bound."""


def within(fn: Callable[[], T], timeout: float, name: str = "call") -> T:
    """fn()'s value if it ends within timeout seconds of wall time; its exception if it
    raises; NoAnswer otherwise (fn goes on in its thread, and what it returns is dropped)."""
    box: dict[str, object] = {}
    done = threading.Event()

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=run, name=f"bounded {name}", daemon=True).start()
    if not done.wait(max(0.0, float(timeout))):
        raise NoAnswer(f"{name}: no answer within {timeout:g} s")
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["value"]  # type: ignore[return-value]
