"""A screenshot of RViz watching a task, taken headless (``make rviz-shot``).

Starts a virtual X server (Debian's ``Xvfb``), a ROS master of its own, and
``launch/task.launch`` with ``rviz:=true`` (``launch/euroc.rviz``: the robot, the vision
node's cloud, map cells and located objects, the grasping node's grasps), waits until the
grasping node has answered ``--grasps`` times (each answer is published as markers), gives
RViz a moment to draw, and writes the screen to ``--out`` (PNG). Everything it started is
stopped at the end.

    python -m euroc_eval.rviz_shot --scene task1_v1 --out docs/rviz.png
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from euroc_eval.report import REPO
from euroc_eval.session import RosSession, free_port

SIZE = (1080, 720)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m euroc_eval.rviz_shot", description=__doc__)
    p.add_argument("--scene", default="task1_v1", help="scene to run")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulator and framework")
    p.add_argument("--grasps", type=int, default=2, help="grasp answers to wait for")
    p.add_argument("--timeout", type=float, default=900.0, help="wall s to wait for them")
    p.add_argument("--settle", type=float, default=8.0, help="wall s RViz gets to draw")
    p.add_argument("--width", type=int, default=720, help="width of the written image, px")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "rviz.png")
    return p


def _display() -> str:
    """A display number no X server holds (its lock file is absent)."""
    for n in range(90, 140):
        if not Path(f"/tmp/.X{n}-lock").exists():
            return f":{n}"
    raise RuntimeError("no free X display between :90 and :139")


def _wait_for_grasps(uri: str, count: int, timeout: float) -> int:
    """Waits (wall time) for ``count`` messages on the grasping node's markers; returns how
    many came."""
    import rospy
    from visualization_msgs.msg import MarkerArray

    os.environ["ROS_MASTER_URI"] = uri
    rospy.init_node("euroc_rviz_shot", anonymous=True, disable_signals=True)
    seen = []
    rospy.Subscriber("/euroc_grasping/markers", MarkerArray, lambda m: seen.append(1))
    deadline = time.monotonic() + timeout
    while len(seen) < count and time.monotonic() < deadline and not rospy.is_shutdown():
        time.sleep(0.5)
    return len(seen)


def shoot(args) -> int:
    from PIL import ImageGrab

    if not shutil.which("Xvfb") or not shutil.which("rviz"):
        print(
            "rviz_shot: needs Debian's rviz and xvfb (bash scripts/setup.sh --rviz)",
            file=sys.stderr,
        )
        return 2
    display = _display()
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", f"{SIZE[0]}x{SIZE[1]}x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.environ["DISPLAY"] = display
    try:
        with (
            tempfile.TemporaryDirectory(prefix="euroc_rviz_") as tmp,
            RosSession(tmp, port=free_port()) as session,
        ):
            session.env["DISPLAY"] = display
            session.launch(
                "task.launch",
                scene=args.scene,
                seed=args.seed,
                rviz="true",
                real_time_factor=0,
                log_dir=Path(tmp) / "logs",
            )
            got = _wait_for_grasps(session.uri, args.grasps, args.timeout)
            if got < args.grasps:
                print(
                    f"rviz_shot: {got} of {args.grasps} grasp answers in {args.timeout:.0f} s "
                    f"(logs: {tmp})",
                    file=sys.stderr,
                )
                return 1
            time.sleep(args.settle)
            image = ImageGrab.grab(xdisplay=display)
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
    height = round(image.height * args.width / image.width)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    image.convert("RGB").resize((args.width, height)).save(args.out, optimize=True)
    print(f"rviz_shot: {args.scene} after {args.grasps} grasp answers -> {args.out}")
    return 0


def main(argv=None) -> int:
    return shoot(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
