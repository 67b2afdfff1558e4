"""A node's identity over XML-RPC with a bound (euroc_common.node_probe)."""

import threading
from xmlrpc.server import SimpleXMLRPCServer

import pytest

from euroc_common.node_probe import NodeProbeError, node_identity


def _serve(functions):
    server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)
    for name, fn in functions.items():
        server.register_function(fn, name)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def test_the_identity_is_the_masters_uri_and_the_nodes_own_pid():
    node, node_uri = _serve({"getPid": lambda caller: [1, "", 4242]})
    master, master_uri = _serve(
        {"lookupNode": lambda caller, name: [1, "", node_uri] if name == "/v" else [-1, "no", ""]}
    )
    try:
        assert node_identity("/v", "/me", master_uri) == (node_uri, 4242)
        with pytest.raises(NodeProbeError, match="not known to the master"):
            node_identity("/w", "/me", master_uri)
    finally:
        node.shutdown(), master.shutdown()


def test_a_registered_node_that_is_gone_does_not_answer():
    master, master_uri = _serve({"lookupNode": lambda c, n: [1, "", "http://127.0.0.1:9/"]})
    try:
        with pytest.raises(NodeProbeError, match="no answer"):
            node_identity("/v", "/me", master_uri, timeout=1.0)
    finally:
        master.shutdown()
