"""The scripted runner: a stand-in for the framework that exercises the harness alone.

    python -m euroc_eval.scripted --scene task1_v1 [--mode motion|sleep]

Run by the harness as a child process against the job's ROS master. `motion` starts
the scene through the task selector, moves the arm over the table and back, closes and
opens the gripper, saves the log and stops the scene (it places nothing, so the score
is 0 of n); as the state machine does, it publishes euroc_msgs/StateMachineStatus on
/euroc_state_machine/status at each step (phases motion planning, execution, grip,
done), so that the harness's phase columns are tested without the framework. `sleep`
(for the harness's tests of hung runs) starts the scene and then waits forever. Only
the challenge interface is used (never /euroc_sim_eval/*).
Exit code 0 when the run went through, 1 with the reason on stderr otherwise.
"""

from __future__ import annotations

import argparse
import sys
import time

MODES = ("motion", "sleep")


class _Status:
    """Publishes the scripted run's phase as the state machine's introspection does."""

    def __init__(self):
        import rospy

        self.state = ""
        self.pub = None
        try:
            from euroc_msgs.msg import StateMachineStatus
        except ImportError as exc:  # the run goes on without phases
            print(f"[scripted] no status published: {exc}", file=sys.stderr, flush=True)
            return
        self.msg_type = StateMachineStatus
        self.pub = rospy.Publisher(
            "/euroc_state_machine/status", StateMachineStatus, queue_size=10, latch=True
        )

    def __call__(self, phase_name: str, state: str) -> None:
        import rospy

        if self.pub is None:
            return
        msg = self.msg_type(state=state, phase=getattr(self.msg_type, phase_name))
        msg.header.stamp = rospy.get_rostime()
        msg.last_transition_from, msg.last_transition_to = self.state, state
        msg.last_transition_reason = "scripted"
        self.state = state
        self.pub.publish(msg)


def motion(client, status) -> None:
    from euroc_eval.client import ARM

    # the arm bent over the table, turned across it: clear of the table, the mast and itself
    status("MOTION_PLANNING", "a path over the table")
    path = [[j1, 0.6, 0.0, -1.2, 0.0, 1.0, 0.0] for j1 in (-0.5, 0.0, 0.5)]
    status("EXECUTION", "move over the table")
    print(f"[scripted] arm over the table: {client.move(ARM, path)}", flush=True)
    status("GRIP", "close and open the gripper")
    print(f"[scripted] gripper closed: {client.move(['gripper'], [[0.0]])}", flush=True)
    print(f"[scripted] gripper opened: {client.move(['gripper'], [[0.07]])}", flush=True)
    status("EXECUTION", "move home")
    print(f"[scripted] arm back home: {client.move(ARM, [path[1], [0.0] * 7])}", flush=True)
    status("DONE", "done")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", required=True)
    parser.add_argument("--mode", choices=MODES, default="motion")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)

    import rospy

    from euroc_eval.client import ChallengeClient, ClientError
    from euroc_eval.session import wait_for_sim_time

    # /use_sim_time comes from sim.launch, started just before this runner
    wait_for_sim_time("/euroc_scripted_runner")
    rospy.init_node("euroc_scripted_runner", anonymous=True, disable_signals=True)
    client = ChallengeClient("euroc_eval_scripted")
    try:
        print(f"[scripted] starting {args.scene}", flush=True)
        client.start(args.scene)
        if args.mode == "sleep":
            print("[scripted] sleeping (never finishes)", flush=True)
            while True:
                time.sleep(1.0)
        motion(client, _Status())
        client.save_log()
        client.stop()
    except (ClientError, rospy.ROSException) as exc:
        print(f"[scripted] failed: {exc}", file=sys.stderr, flush=True)
        return 1
    print("[scripted] done", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
