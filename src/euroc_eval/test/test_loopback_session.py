"""Nothing of a running task listens beyond loopback (needs ROS: runs inside `make test`).

A harness session (RosSession: roscore, its master and rosout) runs task1_v1 with the
simulator, the framework and the state machine (launch/task.launch). Once every node is
registered and answers on its XML-RPC server, the listening TCP and UDP sockets of every
process below roscore and roslaunch (the interface node the task selector starts
included) are read from /proc: all must be on loopback. rosout and euroc_vision, roscpp
nodes whose XML-RPC servers bind every interface unless preloaded, and every other node
must be among the processes seen, each with its XML-RPC port, so that an empty or partial
listing fails (src/euroc_common/test/test_loopback.py shows that the listing does see a
socket open beyond loopback).
"""

from __future__ import annotations

import shutil
import time
import xmlrpc.client
from urllib.parse import urlparse

import pytest

from euroc_common import loopback
from euroc_eval.session import RosSession

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (env.sh)"),
    pytest.mark.skipif(not loopback.LIBRARY.is_file(), reason="preload not built (make build)"),
]

WAIT = 90.0  # wall s for the task's nodes to come up
NODES = {
    "/rosout",
    "/euroc_c2_task_selector",
    "/euroc_interface_node",
    "/robot_model",
    "/robot_state_publisher",  # started by robot_model once the description is out
    "/joint_state_relay",
    "/euroc_observer",
    "/euroc_vision",
    "/euroc_motion",
    "/euroc_grasping",
    "/euroc_state_machine",
}


def _nodes_up(uri: str) -> dict[str, tuple[int, int]]:
    """{node: (pid, XML-RPC port)} of the master's nodes that answer getPid."""
    import rosgraph
    import rosnode

    master = rosgraph.Master("/loopback_test", master_uri=uri)
    names = set(rosnode.get_node_names()) | NODES
    up = {}
    for name in sorted(names):
        try:
            api = master.lookupNode(name)
            code, _msg, pid = xmlrpc.client.ServerProxy(api).getPid("/loopback_test")
        except (OSError, rosgraph.MasterError, xmlrpc.client.Error):
            continue
        if code == 1:
            up[name] = (pid, urlparse(api).port)
    return up if set(up) >= names else {}


def test_a_running_task_listens_on_loopback_only(tmp_path):
    with RosSession(tmp_path) as session:
        assert session.env.get(loopback.FLAG) == "1"
        session.launch(
            "task.launch",
            scene="task1_v1",
            exit_when_done="false",
            log_dir=str(tmp_path / "logs"),
        )
        deadline = time.monotonic() + WAIT
        up = _nodes_up(session.uri)
        while not up and time.monotonic() < deadline:
            time.sleep(1.0)
            up = _nodes_up(session.uri)
        assert up, f"the task's nodes were not all up after {WAIT:.0f} s"

        tree = sorted({p for _n, proc, _o in session.procs for p in loopback.descendants(proc.pid)})
        found = loopback.listening(tree)
        print(f"nodes: {sorted(up)}")
        print(f"listening sockets of {len(tree)} processes:", *found, sep="\n  ")
        assert loopback.beyond_loopback(found) == []
        ports = {}
        for lst in found:
            ports.setdefault(lst.pid, set()).add(lst.port)
        for name, (pid, xmlrpc_port) in sorted(up.items()):
            assert pid in tree, f"{name} is not a process of the session"
            assert xmlrpc_port in ports.get(pid, ()), f"{name}'s XML-RPC port is not listed"
        for name in ("/rosout", "/euroc_vision"):  # roscpp's XML-RPC and TCPROS servers
            assert len(ports[up[name][0]]) >= 2, name
