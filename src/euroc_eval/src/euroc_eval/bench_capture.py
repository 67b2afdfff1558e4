"""Capture benchmark: what one `/euroc_vision/capture` costs, in simulated and in wall
seconds, at the host's camera rate and at the rates the state machine may ask for
(`~camera_update_divisor`), for the scene and the TCP cameras.

    python -m euroc_eval.bench capture [--scene task1_v1] [--divisors 6,1] [--views 4]

One ROS session (own master) runs the simulator (real_time_factor 0: the idle world runs
at real time, so the framework's computing costs simulated time as in the challenge),
the robot's tf and the vision node alone (no planner, no grasping, no state machine, so
that nothing else competes for the CPU). For each divisor every camera is set to
update_rate / divisor, the map is reset and the scene camera captures from the same
pan-tilt views as the TCP camera from where the arm stands.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from euroc_eval.report import machine, table, write_section
from euroc_eval.session import RosSession

CAMERAS = ("scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam")
# (pan, tilt) of the scene-camera views: the table centre, the far corners, the near half.
VIEWS = ((0.0, 0.85), (0.42, 0.68), (-0.42, 0.68), (0.3, 1.2), (-0.3, 1.2), (0.0, 1.1))


def _run(args) -> list[dict]:
    import rospy
    from std_msgs.msg import String
    from std_srvs.srv import Trigger

    from euroc_c2_msgs.srv import SetSensorUpdateDivisor
    from euroc_eval.client import INTERFACE, ChallengeClient
    from euroc_eval.session import wait_for_sim_time
    from euroc_msgs.srv import VisionCapture

    if not wait_for_sim_time("/bench_capture"):
        raise RuntimeError("/use_sim_time never set: the durations would be wall time")
    rospy.init_node("bench_capture", anonymous=True, disable_signals=True)
    client = ChallengeClient("bench_capture")
    desc_pub = rospy.Publisher("/euroc/description", String, latch=True, queue_size=1)
    desc_pub.publish(String(data=client.start(args.scene)))
    rospy.wait_for_service("/euroc_vision/capture", timeout=60.0)
    capture = rospy.ServiceProxy("/euroc_vision/capture", VisionCapture)
    reset = rospy.ServiceProxy("/euroc_vision/reset", Trigger)
    divisor = rospy.ServiceProxy(f"{INTERFACE}/set_sensor_update_divisor", SetSensorUpdateDivisor)
    time.sleep(2.0)  # tf and the first telemetry
    rows = []
    for d in args.divisors:
        for cam in CAMERAS:
            err = divisor(sensor_name=cam, update_divisor=d).error_message
            if err:
                raise RuntimeError(f"set_sensor_update_divisor {cam} {d}: {err}")
        reset()
        for sensor in ("scene", "tcp"):
            sims, walls, failed = [], [], 0
            for k in range(args.views):
                if sensor == "scene":
                    client.move(["cam_pan", "cam_tilt"], [list(VIEWS[k % len(VIEWS)])])
                t_sim, t_wall = rospy.get_time(), time.monotonic()
                r = capture(sensor=sensor, frames=0, update_map=True, clear_previous=False)
                sims.append(rospy.get_time() - t_sim)
                walls.append(time.monotonic() - t_wall)
                if not r.success:
                    failed += 1
                    print(f"[bench capture] {sensor} d={d}: {r.error_message}", file=sys.stderr)
            rows.append(
                {
                    "divisor": d,
                    "sensor": sensor,
                    "n": len(sims),
                    "failed": failed,
                    "sim": statistics.median(sims),
                    "wall": statistics.median(walls),
                }
            )
            print(
                f"[bench capture] d={d} {sensor}: sim {rows[-1]['sim']:.2f} s, "
                f"wall {rows[-1]['wall']:.2f} s per capture ({failed} failed)",
                flush=True,
            )
    client.stop()
    return rows


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="task1_v1")
    parser.add_argument("--divisors", default="6,1", help="comma-separated; 6 = the host's 5 Hz")
    parser.add_argument("--views", type=int, default=4, help="captures per sensor and divisor")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--no-write", dest="write", action="store_false", help="do not touch docs/benchmarks.md"
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.divisors = [int(v) for v in args.divisors.split(",") if v.strip()]
    if not args.divisors or min(args.divisors) < 1 or args.views < 1:
        parser.error("divisors must be >= 1 and views >= 1")
    with tempfile.TemporaryDirectory(prefix="bench_capture_") as tmp, RosSession(tmp) as session:
        session.launch(
            "sim.launch", real_time_factor=0, seed=args.seed, log_dir=Path(tmp) / "simlogs"
        )
        session.launch("robot.launch")
        session.launch("vision.launch", seed=args.seed)
        rows = _run(args)
    text = report(args, rows)
    print(text)
    if args.write:
        write_section("capture", "Capture cost by camera rate", text)
    return 0


def report(args: argparse.Namespace, rows: list[dict]) -> str:
    """The section's text: cost per capture by rate and sensor, and the sim time relative
    to that of the first divisor given."""
    base = {r["sensor"]: r for r in rows if r["divisor"] == args.divisors[0]}
    body = table(
        [
            "rate (Hz)",
            "sensor",
            "captures",
            "failed",
            "sim s / capture",
            "wall s / capture",
            f"sim vs divisor {args.divisors[0]}",
        ],
        [
            [
                30.0 / r["divisor"],
                r["sensor"],
                r["n"],
                r["failed"],
                r["sim"],
                r["wall"],
                f"{r['sim'] / base[r['sensor']]['sim']:.2f}×",
            ]
            for r in rows
        ],
    )
    return (
        f"Scene {args.scene}, {args.views} captures per sensor and rate (medians), six frames"
        " each (the node's default), the simulator at real_time_factor 0 with only the"
        " robot's tf and euroc_vision beside it. Sim s is what the challenge's clock"
        " charges.\n\n"
        f"{body}\n\nMachine: {machine()}.\n"
        "Run: `python -m euroc_eval.bench capture`."
    )


if __name__ == "__main__":
    sys.exit(main())
