"""Killing a framework module's node in the middle of a task, once, by pid.

A kill is given as ``NODE@T``: the node's name and the simulated second at which it is
killed (SIGKILL: no shutdown handler runs, as when a process crashes). The node's pid
comes from the node itself (its XML-RPC ``getPid``, found through the master). The
framework is not told: its launch files respawn the node, and the state machine notices
the new process (euroc_state_machine.module_watch).

    python -m euroc_eval.node_kill /euroc_vision@60     (in a shell with the task's master)
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time
from dataclasses import dataclass

from euroc_common.node_probe import NodeProbeError, node_identity

CALLER = "/euroc_eval_node_kill"
XMLRPC_TIMEOUT = 2.0  # wall s
KILL_SPEC = re.compile(r"^(/[A-Za-z][\w/]*)@([0-9]+(?:\.[0-9]+)?)$")


class KillError(ValueError):
    pass


@dataclass(frozen=True)
class Kill:
    node: str
    at: float  # simulated s

    @classmethod
    def parse(cls, text: str) -> Kill:
        m = KILL_SPEC.match(text.strip())
        if m is None:
            raise KillError(f"kill {text!r}: expected NODE@SECONDS, e.g. /euroc_vision@60")
        return cls(m.group(1), float(m.group(2)))

    def due(self, sim_time: float) -> bool:
        return sim_time >= self.at


def node_pid(node: str, master_uri: str | None = None) -> int:
    """The pid of a running node, from the node itself (KillError if it does not answer)."""
    try:
        return node_identity(node, CALLER, master_uri, XMLRPC_TIMEOUT)[1]
    except NodeProbeError as exc:
        raise KillError(str(exc)) from None


def kill_node(node: str, master_uri: str | None = None) -> int:
    """SIGKILLs the node's process; returns its pid."""
    pid = node_pid(node, master_uri)
    os.kill(pid, signal.SIGKILL)
    return pid


def _sim_time() -> float:
    import rospy

    return rospy.get_time()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("kill", help="NODE@SECONDS (simulated)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="wall s to wait at most")
    args = ap.parse_args(argv)
    try:
        kill = Kill.parse(args.kill)
    except KillError as exc:
        print(exc, file=sys.stderr)
        return 2
    import rospy

    rospy.init_node(CALLER.strip("/"), anonymous=True, disable_signals=True)
    deadline = time.monotonic() + args.timeout
    while not kill.due(_sim_time()):
        if time.monotonic() > deadline or rospy.is_shutdown():
            print(f"{kill.node}: {kill.at} s of simulated time never came", file=sys.stderr)
            return 1
        time.sleep(0.05)
    try:
        pid = kill_node(kill.node)
    except (KillError, OSError) as exc:
        print(exc, file=sys.stderr)
        return 1
    print(f"killed {kill.node} (pid {pid}) at {_sim_time():.1f} s of simulated time")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
