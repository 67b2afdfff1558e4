"""ROS layer of the state machine: starts the scene, runs the scheduler's steps in a
worker thread, reacts at any time (observer events, the time limit), publishes its
introspection, and ends with a summary of each object's outcome.

The main loop never blocks: a step runs in the worker thread (its motions are actionlib
goals the main loop can cancel); the loop watches the worker, the clock and the
observer, reports each outcome to the scheduler and publishes
`/euroc_state_machine/status` (euroc_msgs/StateMachineStatus) on every transition and
once a second.

The modules' nodes are watched from a thread of their own (``ModuleWatcher``): a module
that goes down is waited for (up to the module time-out) before the next step starts, and
one that comes back as a new process is resumed through the scheduler's `module_back`
once the running step has ended.
"""

from __future__ import annotations

import threading
import time
import traceback

import rospy
from std_msgs.msg import Header

from euroc_common.params import node_params
from euroc_description.description import TaskDescription
from euroc_msgs.msg import ObserverEvent, StateMachineStatus
from euroc_state_machine.executor import Executor, stop_on_loss
from euroc_state_machine.module_watch import ModuleEvent, ModuleWatch
from euroc_state_machine.ros_modules import MODULE_NODES, RosModules, probe_node
from euroc_state_machine.ros_scene_starter import RosSceneStarter
from euroc_state_machine.scheduler import PHASES, Kind, Limits, Outcome, Scheduler, summary_line
from euroc_state_machine.timing import describe

LOG = "euroc_state_machine"
LOOP_PERIOD = 0.05  # s (wall) between two looks of the main loop


ABANDON_AFTER = 3.0  # wall s a step may go on once the time limit is near
WATCH_PERIOD = 0.5  # wall s between two probes of the modules' nodes
NO_MODULES = (Kind.SAVE_LOG, Kind.STOP)  # steps that need no framework module


class ModuleWatcher:
    """Probes the modules' nodes every WATCH_PERIOD in a daemon thread; the main loop
    takes the events (`take`) and asks who is down (`watch.down()`)."""

    def __init__(self):
        self.watch = ModuleWatch(MODULE_NODES, probe_node, time.monotonic)
        self._events: list[ModuleEvent] = []
        self._lock = threading.Lock()
        self.watch.poll()  # who is there as the run starts
        threading.Thread(target=self._run, name="module watch", daemon=True).start()

    def _run(self) -> None:
        while not rospy.is_shutdown():
            events = self.watch.poll()
            if events:
                with self._lock:
                    self._events.extend(events)
            time.sleep(WATCH_PERIOD)

    def take(self) -> list[ModuleEvent]:
        with self._lock:
            events, self._events = self._events, []
        return events


class Worker:
    """Runs one step at a time in a thread; the main loop polls `result`."""

    def __init__(self):
        self.thread: threading.Thread | None = None
        self.step = None
        self.result = None
        self.started = 0.0
        self.calls_before: dict = {}  # the module call times when the step started
        self.stopped_on_loss = False  # its motion was cancelled for a lost object

    @property
    def busy(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    def start(self, executor: Executor, step, calls_before: dict) -> None:
        self.step, self.result, self.started = step, None, rospy.get_time()
        self.calls_before = calls_before
        self.stopped_on_loss = False

        def run():
            try:
                self.result = executor.run(step)
            except Exception as exc:  # noqa: BLE001 - a failed step is an outcome, not a crash
                rospy.logerr("%s failed:\n%s", step, traceback.format_exc())
                self.result = (Outcome.FAILED, f"{type(exc).__name__}: {exc}", {})

        self.thread = threading.Thread(target=run, name=f"step {step}", daemon=True)
        self.thread.start()


class StateMachineNode:
    def __init__(self):
        p = node_params("euroc_state_machine", "state_machine")  # config/state_machine.yaml
        self.scene = p["scene"]
        self.user_id = p["user_id"]
        self.time_reserve = p["time_reserve"]
        self.module_timeout = p["module_timeout"]
        self.planning_time = p["planning_time"]
        # 0: the host's rate (5 Hz). 1 (30 Hz): a capture's six frames take 0.2 s of
        # simulated time, not 1.2 s (docs/euroc_state_machine.md, Cameras at 30 Hz)
        self.camera_divisor = p["camera_update_divisor"]
        self.status_pub = rospy.Publisher(
            "/euroc_state_machine/status", StateMachineStatus, queue_size=10, latch=True
        )
        rospy.Subscriber("/euroc_observer/events", ObserverEvent, self._on_event, queue_size=20)
        self.starter = RosSceneStarter(service_timeout=self.module_timeout)
        self.last = ("", "", "")
        self.scheduler: Scheduler | None = None
        self.watcher: ModuleWatcher | None = None
        self.comebacks: list[str] = []  # modules back as new processes, to resume
        self._waited_for: list[str] = []

    def _on_event(self, ev: ObserverEvent) -> None:
        rospy.logwarn(
            "[%s] observer: condition %d (%s %s) fired in %s at level %d: %s",
            LOG,
            ev.condition_index,
            ev.condition_type,
            ev.joint_name,
            ev.phase,
            ev.relaxation_level,
            ev.meaning,
        )

    def publish(self, step=None) -> None:
        s = self.scheduler
        msg = StateMachineStatus(header=Header(stamp=rospy.Time.now()))
        if step is not None:
            msg.state = str(step)
            msg.phase = getattr(StateMachineStatus, PHASES[step.kind], StateMachineStatus.IDLE)
            msg.current_object = step.obj
        else:
            msg.state = "done" if s is not None and s.finished else "idle"
            msg.phase = StateMachineStatus.DONE if s is not None and s.finished else 0
        if s is not None:
            msg.pending = s.pending()
            msg.recoveries_used = s.recoveries_used
        msg.last_transition_from, msg.last_transition_to, msg.last_transition_reason = self.last
        self.status_pub.publish(msg)

    def run(self) -> int:
        self.starter.wait_for_task_selector()
        # every module ready before the scene's clock starts: what does not depend on the
        # scene (nodes up, compiled kernels, loaded models) costs none of its time
        missing, ready = RosModules.wait_modules(self.module_timeout)
        rospy.loginfo(
            "[%s] modules ready before the scene starts (wall s of waiting): %s",
            LOG,
            ", ".join(f"{m} {s:.1f}" for m, s in ready.items()),
        )
        if missing:
            rospy.logerr("[%s] not offered before the scene starts: %s", LOG, ", ".join(missing))
        description: TaskDescription = self.starter.start_scene(self.scene, user_id=self.user_id)
        rospy.loginfo("[%s] scene %s started: %s", LOG, self.scene, description.description)
        modules = RosModules(description, self.module_timeout, self.planning_time)
        missing = modules.wait_ready(self.module_timeout)
        if missing:
            rospy.logerr("[%s] modules missing: %s", LOG, ", ".join(missing))
        if self.camera_divisor > 0:
            errors = modules.set_camera_divisor(self.camera_divisor)
            if errors:
                rospy.logwarn("[%s] camera rate not set: %s", LOG, "; ".join(errors))
            else:
                rospy.loginfo("[%s] cameras at update_rate / %d", LOG, self.camera_divisor)
        executor = Executor(modules, description)
        limits = Limits(time_reserve=self.time_reserve)
        self.scheduler = sched = Scheduler(list(description.objects), limits=limits)
        self.watcher = ModuleWatcher()
        modules.watch = self.watcher.watch
        worker = Worker()
        last_status = 0.0
        finishing_since = None  # wall time at which the time limit came near
        while not rospy.is_shutdown():
            self._module_events()
            now = rospy.get_time()
            remaining = description.time_limit - now
            if remaining < limits.time_reserve and finishing_since is None:
                finishing_since = time.monotonic()
                rospy.logwarn("[%s] %.0f s left: finishing (save the log, stop)", LOG, remaining)
                modules.cancel()
                sched.time_running_out(f"time limit near ({remaining:.0f} s left)")
            if (
                worker.busy
                and finishing_since is not None
                and worker.step is not None
                and worker.step.kind not in (Kind.SAVE_LOG, Kind.STOP)
                and time.monotonic() - finishing_since > ABANDON_AFTER
            ):
                # a call that cannot be cancelled (grasp planning, a locate) must not cost
                # the log: its result is dropped, and the log saved from a fresh worker
                rospy.logwarn("[%s] %s abandoned: the time is up", LOG, worker.step)
                worker = Worker()
            if worker.busy:
                self._stop_on_loss(worker, modules)
                if time.monotonic() - last_status > 1.0:
                    self.publish(worker.step)
                    last_status = time.monotonic()
                # wall time: once the scene is stopped /clock stands still
                time.sleep(LOOP_PERIOD)
                continue
            if worker.step is not None and worker.result is not None:
                self._report(sched, worker, describe(modules.times.since(worker.calls_before)))
            for module in self.comebacks:
                sched.module_back(module)
                rospy.logwarn("[%s] %s came back: %s", LOG, module, "; ".join(sched.pending()[:3]))
            self.comebacks = []
            step = sched.next_step()
            if step is None:
                break
            if step.kind not in NO_MODULES and self._waiting_for_modules():
                time.sleep(LOOP_PERIOD)
                continue
            rospy.loginfo("[%s] -> %s", LOG, step)
            self.publish(step)
            worker.start(executor, step, modules.times.snapshot())
        self.publish(None)
        self._summary(sched)
        return 0

    def _module_events(self) -> None:
        """Logs the watcher's events; a module that came back is resumed between steps."""
        for ev in self.watcher.take():
            if ev.kind == "down":
                rospy.logwarn(
                    "[%s] %s went down (node %s)", LOG, ev.module, MODULE_NODES[ev.module]
                )
            elif ev.kind == "back":
                rospy.logwarn("[%s] %s came back as a new process %s", LOG, ev.module, ev.identity)
                if ev.module not in self.comebacks:
                    self.comebacks.append(ev.module)
            else:
                rospy.loginfo("[%s] %s answers again", LOG, ev.module)

    def _waiting_for_modules(self) -> bool:
        """Whether the next step waits: a module is down, for less than the module
        time-out (past it the run goes on without it, and its steps fail)."""
        down = [
            m
            for m in self.watcher.watch.down()
            if self.watcher.watch.down_for(m) < self.module_timeout
        ]
        if down and down != self._waited_for:
            rospy.logwarn("[%s] waiting for %s to come back", LOG, ", ".join(down))
        self._waited_for = down
        return bool(down)

    def _stop_on_loss(self, worker: Worker, modules: RosModules) -> None:
        """Cancels a transport once, as soon as the observer reports its object lost."""
        step = worker.step
        if step is None or worker.stopped_on_loss:
            return
        if stop_on_loss(step, modules.grip_state(step.obj)):
            worker.stopped_on_loss = True
            rospy.logwarn("[%s] %s: the observer lost %s; motion stopped", LOG, step, step.obj)
            modules.cancel()

    def _report(self, sched: Scheduler, worker: Worker, spent: str = "") -> None:
        step = worker.step
        outcome, reason, info = worker.result
        worker.step, worker.result = None, None
        took = rospy.get_time() - worker.started
        if sched.next_step() != step:
            rospy.loginfo("[%s] %s ended (%s) after the plan changed", LOG, step, outcome.value)
            return
        t = sched.report(step, outcome, reason, **info)
        nxt = str(t.next_step) if t.next_step is not None else "end"
        self.last = (str(step), nxt, f"{outcome.value}: {reason}")
        log = rospy.loginfo if outcome == Outcome.SUCCESS else rospy.logwarn
        log(
            "[%s] %s -> %s (%.1f s): %s; next: %s; time: %s",
            LOG,
            step,
            outcome.value,
            took,
            reason,
            nxt,
            spent,
        )

    def _summary(self, sched: Scheduler) -> None:
        lines = [f"[{LOG}] summary of {self.scene}:"]
        for r in sched.summary():
            reason = f" — {r['reason']}" if r["reason"] else ""
            lines.append(
                f"  {r['object']}: {r['outcome']} after {r['attempts']} attempt(s) in "
                f"{r['passes']} pass(es), {r['recoveries']} recoveries{reason}"
            )
        restarts = self.watcher.watch.restarts() if self.watcher is not None else {}
        if any(restarts.values()):
            lines.append(
                "  modules restarted: " + ", ".join(f"{m} {n}x" for m, n in restarts.items() if n)
            )
        rospy.loginfo("\n".join(lines))
        print("\n".join(lines), flush=True)
        print(summary_line(sched.summary()), flush=True)


def main() -> None:
    rospy.init_node("euroc_state_machine")
    node = StateMachineNode()
    try:
        code = node.run()
    except Exception as exc:  # noqa: BLE001 - say why the run could not go on, then end
        rospy.logfatal("[%s] the run failed: %s\n%s", LOG, exc, traceback.format_exc())
        code = 1
    rospy.signal_shutdown("state machine finished")
    raise SystemExit(code)
