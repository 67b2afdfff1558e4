"""Loopback only (ROS-free, Linux): the preload that keeps every server on loopback, and
the listening sockets of a process tree read from /proc.

roscpp's XML-RPC server (xmlrpcpp) binds every interface whatever ROS_IP says;
`libeuroc_loopback_bind.so` (src/loopback_bind.c), preloaded with EUROC_LOOPBACK_ONLY=1,
turns such a bind() into one to loopback. env.sh applies the rule to its shell;
`preload_env` applies the same rule to an environment built for a child process.

- `preload_env(env)`: a copy of ``env`` with EUROC_LOOPBACK_ONLY=1 and the library first in
  LD_PRELOAD (once) when its ROS_HOSTNAME, or else its ROS_IP, names loopback and the
  library is built; otherwise with neither.
- `descendants(pid)`: ``pid`` and every process below it.
- `listening(pids)`: the TCP sockets in LISTEN and the bound, unconnected UDP sockets of
  those processes, as `Listener`s; `beyond_loopback(listeners)` those not on loopback.
"""

from __future__ import annotations

import ipaddress
import os
import re
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import NamedTuple

LIBRARY = Path(os.path.abspath(__file__)).parents[4] / "devel" / "lib" / "libeuroc_loopback_bind.so"
FLAG = "EUROC_LOOPBACK_ONLY"
TCP_LISTEN = "0A"  # /proc/net/tcp's st of a listening socket
UDP_UNCONNECTED = "07"  # /proc/net/udp's st of a socket with no peer


def is_loopback_host(host: str) -> bool:
    """Whether a ROS_IP or ROS_HOSTNAME value names this machine's loopback: localhost,
    127.x.x.x or ::1 (ROS's own test, rosgraph.network.get_bind_address)."""
    return host in ("localhost", "::1") or host.startswith("127.")


def preload_env(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` with env.sh's loopback rule applied (see the module's docstring)."""
    out = dict(env)
    ours = os.path.realpath(LIBRARY)
    rest = [
        p
        for p in re.split(r"[: ]+", out.get("LD_PRELOAD", ""))
        if p and os.path.realpath(p) != ours
    ]
    host = out.get("ROS_HOSTNAME") or out.get("ROS_IP") or ""
    if is_loopback_host(host) and LIBRARY.is_file():
        out[FLAG] = "1"
        out["LD_PRELOAD"] = ":".join([str(LIBRARY), *rest])
        return out
    out.pop(FLAG, None)
    if rest:
        out["LD_PRELOAD"] = ":".join(rest)
    else:
        out.pop("LD_PRELOAD", None)
    return out


def _parent(pid: str) -> int | None:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # "pid (comm) state ppid ...": comm may hold spaces and parentheses
    return int(stat.rsplit(")", 1)[1].split()[1])


def descendants(pid: int) -> list[int]:
    """``pid`` and every process below it (children of children, ...), read from the
    parent of every process in /proc; ``pid`` first, the others sorted."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            ppid = _parent(entry)
            if ppid is not None:
                children.setdefault(ppid, []).append(int(entry))
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        found.append(p)
        todo.extend(children.get(p, ()))
    return [pid, *sorted(found[1:])]


class Listener(NamedTuple):
    pid: int
    name: str  # the process's comm
    proto: str  # tcp, tcp6, udp, udp6
    address: str
    port: int

    def __str__(self) -> str:
        host = f"[{self.address}]" if ":" in self.address else self.address
        return f"{self.name}[{self.pid}] {self.proto} {host}:{self.port}"


def _address(hex_addr: str) -> str:
    """/proc/net/*'s address (32-bit words of the host's byte order) as text."""
    words = [int(hex_addr[i : i + 8], 16) for i in range(0, len(hex_addr), 8)]
    raw = b"".join(w.to_bytes(4, sys.byteorder) for w in words)
    return str(ipaddress.ip_address(raw))


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return inodes
    for fd in fds:
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def _table(pid: int, proto: str) -> dict[str, tuple[str, int]]:
    """{inode: (address, port)} of the sockets of /proc/<pid>/net/<proto> (the process's
    network namespace) that listen: TCP in LISTEN, UDP bound to a port with no peer."""
    state = TCP_LISTEN if proto.startswith("tcp") else UDP_UNCONNECTED
    rows = {}
    try:
        lines = Path(f"/proc/{pid}/net/{proto}").read_text().splitlines()[1:]
    except OSError:
        return rows
    for line in lines:
        f = line.split()
        local, st, inode = f[1], f[3], f[9]
        hex_addr, hex_port = local.split(":")
        port = int(hex_port, 16)
        if st == state and port != 0:
            rows[inode] = (_address(hex_addr), port)
    return rows


def listening(pids: Iterable[int]) -> list[Listener]:
    """The listening sockets of these processes (see `_table`), in pid order; a process
    that has ended or cannot be read contributes none."""
    found = []
    for pid in pids:
        inodes = _socket_inodes(pid)
        if not inodes:
            continue
        try:
            name = Path(f"/proc/{pid}/comm").read_text().strip()
        except OSError:
            continue
        for proto in ("tcp", "tcp6", "udp", "udp6"):
            for inode, (address, port) in sorted(_table(pid, proto).items()):
                if inode in inodes:
                    found.append(Listener(pid, name, proto, address, port))
    return found


def beyond_loopback(listeners: Iterable[Listener]) -> list[Listener]:
    """The listeners reachable from another machine: not on 127.x.x.x, ::1 or an
    IPv4-mapped loopback address."""
    out = []
    for lst in listeners:
        ip = ipaddress.ip_address(lst.address)
        mapped = getattr(ip, "ipv4_mapped", None)
        if not (ip.is_loopback or (mapped is not None and mapped.is_loopback)):
            out.append(lst)
    return out
