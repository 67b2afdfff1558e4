"""libeuroc_loopback_bind.so and euroc_common.loopback, without ROS: a process that binds
"any address" is seen listening on 0.0.0.0 without the preload (so the socket listing
that src/euroc_eval/test/test_loopback_session.py relies on does see an open socket) and
on loopback with it; what the preload leaves alone; env.sh's and preload_env's rule."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from euroc_common import loopback

REPO = Path(__file__).resolve().parents[3]
needs_library = pytest.mark.skipif(
    not loopback.LIBRARY.is_file(), reason="libeuroc_loopback_bind.so not built (make build)"
)
# binds argv[1] (host), argv[2] (tcp/udp), argv[3] (4/6) to port 0, then waits on stdin
BINDER = """
import socket, sys
family = socket.AF_INET6 if sys.argv[3] == "6" else socket.AF_INET
kind = socket.SOCK_STREAM if sys.argv[2] == "tcp" else socket.SOCK_DGRAM
s = socket.socket(family, kind)
s.bind((sys.argv[1], 0))
if kind == socket.SOCK_STREAM:
    s.listen()
print(s.getsockname()[0], flush=True)
sys.stdin.read()
"""


def _plain_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", loopback.FLAG)}


def _preloaded_env(flag: str | None = "1") -> dict[str, str]:
    env = dict(_plain_env(), LD_PRELOAD=str(loopback.LIBRARY))
    if flag is not None:
        env[loopback.FLAG] = flag
    return env


def _bind(env, host="", kind="tcp", family="4") -> tuple[str, list[loopback.Listener]]:
    """What the binder says it bound and what the listing of its process shows."""
    proc = subprocess.Popen(
        [sys.executable, "-c", BINDER, host, kind, family],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        bound = proc.stdout.readline().strip()
        assert bound, "the binder did not bind"
        return bound, loopback.listening(loopback.descendants(proc.pid))
    finally:
        proc.stdin.close()
        proc.wait(10)


def _has_ipv6() -> bool:
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


def test_without_the_preload_any_address_is_seen_beyond_loopback():
    bound, found = _bind(_plain_env())
    assert bound == "0.0.0.0"
    assert [(f.proto, f.address) for f in found] == [("tcp", "0.0.0.0")]
    assert loopback.beyond_loopback(found) == found


@needs_library
@pytest.mark.parametrize("kind", ["tcp", "udp"])
def test_with_the_preload_any_address_binds_loopback(kind):
    bound, found = _bind(_preloaded_env(), kind=kind)
    assert bound == "127.0.0.1"
    assert [(f.proto, f.address) for f in found] == [(kind, "127.0.0.1")]
    assert loopback.beyond_loopback(found) == []


@needs_library
@pytest.mark.skipif(not _has_ipv6(), reason="no IPv6 here")
def test_with_the_preload_ipv6_any_address_binds_ipv6_loopback():
    bound, found = _bind(_preloaded_env(), host="::", family="6")
    assert bound == "::1"
    assert [(f.proto, f.address) for f in found] == [("tcp6", "::1")]
    assert loopback.beyond_loopback(found) == []


@needs_library
@pytest.mark.parametrize("flag", [None, "0", ""])
def test_the_preload_without_the_flag_changes_nothing(flag):
    bound, found = _bind(_preloaded_env(flag))
    assert bound == "0.0.0.0"
    assert loopback.beyond_loopback(found) == found != []


@needs_library
def test_the_preload_leaves_a_given_address_alone():
    assert _bind(_preloaded_env(), host="127.0.0.2")[0] == "127.0.0.2"


def test_descendants_reach_grandchildren():
    proc = subprocess.Popen(
        ["sh", "-c", "sleep 30 & echo $!; wait"], stdout=subprocess.PIPE, text=True
    )
    try:
        grandchild = int(proc.stdout.readline())
        tree = loopback.descendants(os.getpid())
        assert tree[0] == os.getpid() and proc.pid in tree and grandchild in tree
    finally:
        os.kill(grandchild, signal.SIGKILL)
        proc.wait(10)


def test_loopback_hosts():
    for host in ("127.0.0.1", "127.1.2.3", "::1", "localhost"):
        assert loopback.is_loopback_host(host), host
    for host in ("", "0.0.0.0", "192.0.2.7", "box.lan", "::", "localhostx"):
        assert not loopback.is_loopback_host(host), host


@needs_library
def test_preload_env_follows_ros_ip_and_adds_the_library_once():
    lib = str(loopback.LIBRARY)
    env = loopback.preload_env({"ROS_IP": "127.0.0.1", "LD_PRELOAD": "/x/other.so"})
    assert env[loopback.FLAG] == "1" and env["LD_PRELOAD"] == f"{lib}:/x/other.so"
    assert loopback.preload_env(env) == env
    # ROS_HOSTNAME comes first, as for ROS; another address: neither, the rest kept
    away = loopback.preload_env(dict(env, ROS_HOSTNAME="box.lan"))
    assert loopback.FLAG not in away and away["LD_PRELOAD"] == "/x/other.so"
    away = loopback.preload_env({"ROS_IP": "192.0.2.7", "LD_PRELOAD": lib, loopback.FLAG: "1"})
    assert loopback.FLAG not in away and "LD_PRELOAD" not in away
    assert loopback.preload_env({"ROS_HOSTNAME": "localhost"})["LD_PRELOAD"] == lib


def _sourced(env: dict[str, str]) -> tuple[str, str]:
    """EUROC_LOOPBACK_ONLY and LD_PRELOAD after sourcing env.sh twice in ``env``."""
    out = subprocess.run(
        [
            "bash",
            "-c",
            'source env.sh && source env.sh && echo "${EUROC_LOOPBACK_ONLY-}|${LD_PRELOAD-}"',
        ],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    flag, preload = out.stdout.strip().splitlines()[-1].split("|")
    return flag, preload


@needs_library
def test_env_sh_preloads_on_loopback_only():
    env = {k: v for k, v in _plain_env().items() if k not in ("ROS_IP", "ROS_HOSTNAME")}
    flag, preload = _sourced(env)
    assert flag == "1"
    assert [os.path.realpath(p) for p in preload.split(":")] == [os.path.realpath(loopback.LIBRARY)]
    assert _sourced(dict(env, ROS_IP="192.0.2.7")) == ("", "")
    assert _sourced(dict(env, ROS_HOSTNAME="box.lan")) == ("", "")
