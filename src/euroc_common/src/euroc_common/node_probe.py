"""A ROS node's identity asked of the master and of the node itself, over XML-RPC with a
bound (ROS-free: only the standard library).

A node killed outright stays registered with the master until a new process takes its
name, so the master's answer alone does not tell a dead node from a live one: the node's
own ``getPid`` does. The identity, (XML-RPC URI, pid), changes when a node is restarted.
"""

from __future__ import annotations

import os
import xmlrpc.client

TIMEOUT = 2.0  # wall s for each of the two answers


class NodeProbeError(RuntimeError):
    """The node is not known to the master, or did not answer; the message says which."""


class TimeoutTransport(xmlrpc.client.Transport):
    """An XML-RPC transport whose connections time out (the stock one waits forever)."""

    def __init__(self, timeout: float):
        super().__init__()
        self.timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self.timeout
        return conn


def node_identity(node: str, caller: str, master_uri: str | None = None, timeout=TIMEOUT):
    """(the node's XML-RPC URI, its pid); NodeProbeError when there is none."""
    uri = master_uri or os.environ.get("ROS_MASTER_URI", "http://127.0.0.1:11311")
    try:
        master = xmlrpc.client.ServerProxy(uri, transport=TimeoutTransport(timeout))
        code, msg, node_uri = master.lookupNode(caller, node)
        if code != 1:
            raise NodeProbeError(f"{node}: not known to the master ({msg})")
        proxy = xmlrpc.client.ServerProxy(node_uri, transport=TimeoutTransport(timeout))
        code, msg, pid = proxy.getPid(caller)
    except (OSError, xmlrpc.client.Error) as exc:
        raise NodeProbeError(f"{node}: no answer ({exc})") from exc
    if code != 1:
        raise NodeProbeError(f"{node}: no pid ({msg})")
    return node_uri, int(pid)
