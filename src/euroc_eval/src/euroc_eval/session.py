"""A ROS master of its own and launch files on it: one isolated run on loopback.

`RosSession` picks a free port, starts `roscore` there, and runs `roslaunch` files
against it; every process it starts is stopped when the session closes. Harness jobs
each use their own session, so that runs never see each other. Its processes get
ROS_IP=127.0.0.1 and the loopback preload (euroc_common.loopback.preload_env), so that
none of them listens beyond loopback.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from pathlib import Path

from euroc_common.loopback import preload_env

REPO = Path(__file__).resolve().parents[4]
LAUNCH = REPO / "launch"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop_group(proc: subprocess.Popen, steps) -> None:
    """Stops a process started with its own session: each (signal, grace in s) of
    ``steps`` is sent to its process group in turn until it has ended."""
    for sig, grace in steps:
        if proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(grace)
            return
        except subprocess.TimeoutExpired:
            continue


def wait_for_sim_time(caller: str, timeout: float = 30.0) -> bool:
    """Waits until /use_sim_time is set on the master (sim.launch sets it): a node that
    starts before keeps wall time, and its stamps and durations are then not simulated
    time. True if it is set."""
    import rosgraph

    master = rosgraph.Master(caller)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if master.hasParam("/use_sim_time"):
                return True
        except OSError:
            pass
        time.sleep(0.1)
    return False


class RosSession:
    def __init__(self, log_dir: str | os.PathLike, port: int | None = None, quiet: bool = True):
        self.port = port or free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.quiet = quiet
        env = dict(
            os.environ,
            ROS_MASTER_URI=self.uri,
            ROS_IP="127.0.0.1",
            ROS_HOME=str(self.log_dir / "ros_home"),
        )
        env.pop("ROS_HOSTNAME", None)
        # loopback: with the preload even roscpp's XML-RPC servers listen there, whatever
        # the caller's environment held (a Ray worker's has EUROC_LOOPBACK_ONLY=0)
        self.env = preload_env(env)
        self.procs: list[tuple[str, subprocess.Popen, object]] = []

    def __enter__(self) -> RosSession:
        os.environ.update(ROS_MASTER_URI=self.uri, ROS_IP="127.0.0.1")
        self._spawn("roscore", ["roscore", "-p", str(self.port)])
        self.wait_for_master()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _spawn(self, name: str, cmd: list[str]) -> subprocess.Popen:
        out = open(self.log_dir / f"{name}.log", "w", encoding="utf-8")  # noqa: SIM115
        proc = subprocess.Popen(
            cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
        )
        self.procs.append((name, proc, out))
        return proc

    def wait_for_master(self, timeout: float = 30.0) -> None:
        import rosgraph

        deadline = time.monotonic() + timeout
        master = rosgraph.Master("/euroc_eval", master_uri=self.uri)
        while time.monotonic() < deadline:
            try:
                master.getPid()
                return
            except OSError:
                time.sleep(0.1)
        raise RuntimeError(f"no ROS master came up on {self.uri} in {timeout:.0f} s")

    def launch(self, launch_file: str, name: str | None = None, **args) -> subprocess.Popen:
        """roslaunch a file of launch/ (or a path) with name:=value arguments."""
        path = Path(launch_file)
        if not path.is_absolute() and not path.exists():
            path = LAUNCH / launch_file
        cmd = ["roslaunch", "--wait", str(path)] + [f"{k}:={v}" for k, v in args.items()]
        return self._spawn(name or path.stem, cmd)

    def alive(self, proc: subprocess.Popen) -> bool:
        return proc.poll() is None

    def close(self) -> None:
        for _name, proc, _out in reversed(self.procs):
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    continue
        deadline = time.monotonic() + 15.0
        for _name, proc, out in reversed(self.procs):
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                proc.wait()
            out.close()
        self.procs.clear()
