"""The scheduler: a queue of steps that the outcome of each step rewrites (paper, Alg. 1-2).

The state machine pops the next step, runs it (without blocking: the ROS layer runs it
in a thread or through actionlib), and hands the outcome back to `Scheduler.report`,
which applies the recovery rule of that step and outcome:

| step failed with            | recovery                                                    |
|-----------------------------|-------------------------------------------------------------|
| locate: not found           | scan again from other views, then locate again              |
| grasp planning: no grasp    | locate again at close range, then plan again                |
| move to object: no plan     | the next grasp; when none is left, locate and plan again    |
| grip: not gripped           | locate again at close range and take the next grasp         |
| transport: no plan, held    | look at the zone (the map may not know it yet), try again;  |
|                             | then put the object down where it is and pick it again      |
| transport / place: other    | put the held object down where it is, pick it again (after  |
|                             | a place: unless the cameras see it in its zone already)     |
| transport: object dropped   | locate it again (it fell somewhere) and pick it again       |
| check: not in its zone      | locate and pick it again                                    |
| any motion: stop condition  | repeat the same step relaxed and slower; past the last      |
|                             | relaxation level: home, then the object from locate again   |
| any step: time limit near   | drop what is left, save the log, stop                       |
| a module came back (respawn)| resume it (observer: the held object's grip watched again;  |
|                             | motion: the robot at rest; vision: a map from the mast),    |
|                             | then for vision a scan from round 0 once nothing is held    |

Each object has a budget of attempts; an object that exhausts it is given up (with the
reason) and the next one is taken. When no object is left, each one given up (for any
reason but the time limit) gets one more pass with a fresh budget: the others have moved
out of its way, later views may show it, and a grasp that failed may work from where it
was set down. Budgets are in simulation time. Nothing here talks to
ROS: steps are data, outcomes are data, and the rules are tested with pytest alone.
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass, field, replace
from enum import StrEnum


class Kind(StrEnum):
    SCAN = "scan"
    LOCATE = "locate"
    PLAN_GRASPS = "plan_grasps"
    MOVE_TO_OBJECT = "move_to_object"
    GRIP = "grip"
    MOVE_TO_ZONE = "move_to_zone"
    PLACE = "place"
    CHECK_PLACED = "check_placed"
    LOOK_AT_ZONE = "look_at_zone"  # map the way to an object's zone (scene and TCP cameras)
    PUT_DOWN = "put_down"  # set a held object down where the gripper is, release it
    HOME = "home"
    RESUME = "resume"  # a module that came back as a new process: rebuild what it had
    SAVE_LOG = "save_log"
    STOP = "stop"


class Outcome(StrEnum):
    SUCCESS = "success"
    NOT_FOUND = "not_found"
    NO_GRASP = "no_grasp"
    NO_PLAN = "no_plan"
    STOPPED = "stopped_by_condition"
    NOT_GRIPPED = "not_gripped"
    DROPPED = "dropped"
    NOT_IN_ZONE = "not_in_zone"
    FAILED = "failed"  # anything else (rejected by the simulator, a module down...)


# Why an object was given up, by the last failure of its pick (the causes a suite counts):
# a failure that repeated until the budget ran out names the part of the task that failed.
CAUSES = {
    Outcome.NOT_FOUND: "not found",
    Outcome.NO_GRASP: "no grasp",
    Outcome.NOT_GRIPPED: "no grasp",
    Outcome.NO_PLAN: "no plan",
    Outcome.STOPPED: "contact",
    Outcome.DROPPED: "dropped",
    Outcome.NOT_IN_ZONE: "wrong estimate",  # set down, seen out of its zone, each time
    Outcome.FAILED: "failed step",
}
CAUSE_TIME = "time"  # the time limit ended its pick

# The node prints the summary as one JSON line with this tag; the harness reads it back.
SUMMARY_TAG = "[euroc_state_machine] objects: "


def summary_line(summary: list[dict]) -> str:
    return SUMMARY_TAG + json.dumps(summary, sort_keys=True)


def read_summary_line(text: str) -> list[dict] | None:
    """The last summary line's objects in a node's output (None: no readable line)."""
    for line in reversed(text.splitlines()):
        at = line.find(SUMMARY_TAG)
        if at < 0:
            continue
        try:
            objects = json.loads(line[at + len(SUMMARY_TAG) :])
        except ValueError:
            return None
        return objects if isinstance(objects, list) else None
    return None


# the steps during which an object is in (or between) the fingers: a scan waits for them
HELD_STEPS = frozenset({Kind.GRIP, Kind.MOVE_TO_ZONE, Kind.PLACE, Kind.PUT_DOWN})

# The phase each step belongs to (euroc_msgs/StateMachineStatus).
PHASES = {
    Kind.SCAN: "SCAN",
    Kind.LOCATE: "LOCATE",
    Kind.PLAN_GRASPS: "GRASP_PLANNING",
    Kind.MOVE_TO_OBJECT: "EXECUTION",
    Kind.GRIP: "GRIP",
    Kind.MOVE_TO_ZONE: "EXECUTION",
    Kind.PLACE: "PLACE",
    Kind.CHECK_PLACED: "LOCATE",
    Kind.LOOK_AT_ZONE: "SCAN",
    Kind.PUT_DOWN: "RECOVERY",
    Kind.HOME: "RECOVERY",
    Kind.RESUME: "RECOVERY",
    Kind.SAVE_LOG: "DONE",
    Kind.STOP: "DONE",
}
MOTION_STEPS = {
    Kind.MOVE_TO_OBJECT,
    Kind.GRIP,
    Kind.MOVE_TO_ZONE,
    Kind.PLACE,
    Kind.PUT_DOWN,
    Kind.HOME,
}
PICK_SEQUENCE = (
    Kind.LOCATE,  # from what the scan saw
    Kind.LOCATE,  # at close range with the TCP camera (Alg. 2, line 3)
    Kind.PLAN_GRASPS,
    Kind.MOVE_TO_OBJECT,
    Kind.GRIP,
    Kind.MOVE_TO_ZONE,
    Kind.PLACE,
    Kind.CHECK_PLACED,
)


@dataclass(frozen=True)
class Step:
    kind: Kind
    obj: str = ""
    close_range: bool = False  # locate with the TCP camera (Alg. 2, line 3)
    grasp_index: int = 0
    relaxation: int = 0  # stop-condition relaxation level; also slows the motion
    scan_round: int = 0
    last_resort: bool = False  # put down: let go where it is (nothing else could move)
    # scan: looks at this object's zone first (its grasps had no place: the zone, or the
    # arm's way to it, lies where the map has not seen); the step stays no object's own
    zone_of: str = ""
    module: str = ""  # resume: the module that came back; scan: the one it rebuilds

    def __str__(self) -> str:
        parts = [self.kind.value]
        if self.obj:
            parts.append(self.obj)
        if self.close_range:
            parts.append("close")
        if self.kind in (Kind.MOVE_TO_OBJECT, Kind.GRIP):
            parts.append(f"grasp {self.grasp_index}")
        if self.relaxation:
            parts.append(f"relaxed {self.relaxation}")
        if self.kind == Kind.SCAN:
            parts.append(f"round {self.scan_round}")
            if self.zone_of:
                parts.append(f"(zone of {self.zone_of})")
        if self.module:
            parts.append(self.module if self.kind == Kind.RESUME else f"(for {self.module})")
        if self.last_resort:
            parts.append("last resort")
        return " ".join(parts)


@dataclass
class ObjectRecord:
    name: str
    attempts: int = 0  # pick attempts started (each LOCATE from scratch)
    recoveries: int = 0
    done: bool = False
    given_up: bool = False
    reason: str = ""
    grasps_available: int = 0
    passes: int = 1  # pick passes started (a pass ends when the object is given up)
    timed_out: bool = False  # the time limit ended it: no further pass
    pass_start: int = 0  # recoveries before this pass
    earlier: list[str] = field(default_factory=list)  # why the earlier passes gave up
    last_failure: Outcome | None = None  # of its pick's steps, the latest that failed
    cause: str = ""  # why it was given up, one of CAUSES' values or CAUSE_TIME


@dataclass(frozen=True)
class Limits:
    max_attempts: int = 4  # pick attempts per object
    max_recoveries: int = 12  # recoveries per object, all kinds
    max_relaxation: int = 2  # the observer's last level before abort-and-home
    max_scan_rounds: int = 3
    max_passes: int = 2  # passes per object (see the module doc)
    time_reserve: float = 20.0  # s of simulation time kept for homing and the log


@dataclass
class Transition:
    step: Step
    outcome: Outcome
    reason: str
    next_step: Step | None


@dataclass
class Scheduler:
    """The task sequence of Alg. 1 for a list of objects, and its recovery rules."""

    objects: list[str]
    limits: Limits = field(default_factory=Limits)
    scan_first: bool = True

    def __post_init__(self):
        self.records = {name: ObjectRecord(name) for name in self.objects}
        self.queue: deque[Step] = deque()
        self.history: list[Transition] = []
        self.finishing = False
        self._failure = ""  # the failure being recovered from (for a give-up's reason)
        if self.scan_first:
            self.queue.append(Step(Kind.SCAN))
        self._queue_next_object()

    # --- queue ---------------------------------------------------------------------------
    def _queue_pick(self, obj: str, close_range: bool = False) -> None:
        rec = self.records[obj]
        rec.attempts += 1
        steps = [Step(k, obj) for k in PICK_SEQUENCE]
        steps[1] = Step(Kind.LOCATE, obj, close_range=True)
        if close_range:  # a retry starts at close range from the last estimate
            steps = steps[1:]
        self.queue.extend(steps)

    def _queue_next_object(self) -> None:
        for name in self.objects:
            rec = self.records[name]
            if not rec.done and not rec.given_up:
                self._queue_pick(name)
                return
        for name in self.objects:
            rec = self.records[name]
            if rec.given_up and rec.passes < self.limits.max_passes and not rec.timed_out:
                rec.earlier.append(rec.reason)
                rec.given_up, rec.reason, rec.cause = False, "", ""
                rec.passes += 1
                rec.attempts = 0
                rec.pass_start = rec.recoveries
                self._queue_pick(name)
                return
        self._queue_finish()

    def _queue_finish(self) -> None:
        if not self.finishing:
            self.finishing = True
            self.queue.extend([Step(Kind.HOME), Step(Kind.SAVE_LOG), Step(Kind.STOP)])

    def next_step(self) -> Step | None:
        return self.queue[0] if self.queue else None

    def pending(self) -> list[str]:
        return [str(s) for s in self.queue]

    @property
    def finished(self) -> bool:
        return not self.queue

    # --- outcomes ------------------------------------------------------------------------
    def report(self, step: Step, outcome: Outcome, reason: str = "", **info) -> Transition:
        """Applies the rule for `step` ending with `outcome`; returns the transition.

        `info` carries what the step learnt: `grasps` (how many grasps were planned),
        `no_place` (grasps dropped because no place was collision-free and reachable).
        """
        if not self.queue or self.queue[0] != step:
            raise ValueError(f"report for {step}, but the next step is {self.next_step()}")
        self.queue.popleft()
        rec = self.records.get(step.obj)
        if outcome == Outcome.SUCCESS:
            self._on_success(step, rec, info)
        elif rec is not None and rec.given_up:
            pass  # the put-down of an object given up: reported, nothing more to try
        elif rec is not None:
            rec.last_failure = outcome
            rec.recoveries += 1
            if (
                rec.recoveries - rec.pass_start > self.limits.max_recoveries
                or self._attempts_exhausted(step, outcome, rec)
            ):
                self._give_up(rec, f"{step}: {outcome.value} ({reason})" if reason else str(step))
            else:
                self._recover(step, outcome, rec, info)
        else:
            self._recover_global(step, outcome, info)
        t = Transition(step, outcome, reason, self.next_step())
        self.history.append(t)
        return t

    def time_running_out(self, reason: str = "time limit near") -> None:
        """Drops what is left and finishes (home, save the log, stop)."""
        keep = [s for s in self.queue if s.kind in (Kind.SAVE_LOG, Kind.STOP)]
        self.queue.clear()
        for rec in self.records.values():
            if not rec.done and not rec.given_up:
                rec.given_up, rec.reason, rec.cause = True, reason, CAUSE_TIME
            rec.timed_out = not rec.done
        self.finishing = False
        if keep:
            self.queue.extend(keep)
            self.finishing = True
        else:
            self.queue.extend([Step(Kind.SAVE_LOG), Step(Kind.STOP)])
            self.finishing = True

    def _on_success(self, step: Step, rec: ObjectRecord | None, info: dict) -> None:
        if step.kind == Kind.PLAN_GRASPS and rec is not None:
            rec.grasps_available = int(info.get("grasps", 0))
        if step.kind == Kind.CHECK_PLACED and rec is not None:
            rec.done = True
            self._drop_object_steps(rec.name)  # a check after a put-down: no pick again
            self._queue_next_object()

    def _attempts_exhausted(self, step: Step, outcome: Outcome, rec: ObjectRecord) -> bool:
        restarts = outcome in (Outcome.DROPPED, Outcome.NOT_IN_ZONE) or (
            outcome == Outcome.STOPPED and step.relaxation >= self.limits.max_relaxation
        )
        return restarts and rec.attempts >= self.limits.max_attempts

    def _give_up(self, rec: ObjectRecord, reason: str) -> None:
        rec.given_up, rec.reason = True, reason
        rec.cause = CAUSES.get(rec.last_failure, CAUSES[Outcome.FAILED])
        self._drop_object_steps(rec.name)
        if not any(s.kind == Kind.HOME for s in self.queue):
            self.queue.appendleft(Step(Kind.HOME))
        # if it is still held, it is set down first (the executor does nothing otherwise)
        self.queue.appendleft(Step(Kind.PUT_DOWN, rec.name))
        self._queue_next_object()

    def _drop_object_steps(self, obj: str) -> None:
        self.queue = deque(s for s in self.queue if s.obj != obj)

    def _restart_object(
        self,
        obj: str,
        close_range: bool = False,
        home: bool = False,
        put_down: bool = False,
        check: bool = False,
        survey: int = 0,
    ) -> None:
        """The pick of obj again (from a close look if close_range), after setting it
        down where it is (put_down), checking whether that put it in its zone (check: the
        pick is then dropped), going home (home) and a scan round of that number with a
        look at obj's zone (survey; 0: none). An object whose attempts are spent
        is given up instead, whatever failed (a failure that repeats itself, e.g. a
        transport whose goal collides, set down and picked again, is not retried until
        the recoveries or the time run out)."""
        rec = self.records[obj]
        if rec.attempts >= self.limits.max_attempts:
            self._give_up(rec, f"{rec.attempts} attempts; the last: {self._failure}")
            return
        self._drop_object_steps(obj)
        rest = list(self.queue)
        self.queue.clear()
        if put_down:
            self.queue.append(Step(Kind.PUT_DOWN, obj))
        if check:
            self.queue.append(Step(Kind.CHECK_PLACED, obj))
        if home:
            self.queue.append(Step(Kind.HOME))
        if survey:
            self.queue.append(Step(Kind.SCAN, scan_round=survey, zone_of=obj))
        self._queue_pick(obj, close_range=close_range)
        self.queue.extend(rest)

    def _push_front(self, steps: list[Step]) -> None:
        """Puts `steps` in front of what is left of the queue."""
        self.queue.extendleft(reversed(steps))

    def _next_scan_round(self) -> int:
        rounds = [s.scan_round for t in self.history for s in [t.step] if s.kind == Kind.SCAN]
        return (max(rounds) if rounds else 0) + 1

    def _recover(self, step: Step, outcome: Outcome, rec: ObjectRecord, info=None) -> None:
        k, obj = step.kind, step.obj
        self._failure = f"{step}: {outcome.value}"
        if outcome == Outcome.STOPPED and k in MOTION_STEPS:
            if step.relaxation < self.limits.max_relaxation:
                self._push_front([replace(step, relaxation=step.relaxation + 1)])
            else:
                held = k in (Kind.MOVE_TO_ZONE, Kind.PLACE)
                self._restart_object(
                    obj, close_range=held, home=True, put_down=held, check=k == Kind.PLACE
                )
            return
        if k == Kind.LOCATE and outcome == Outcome.NOT_FOUND:
            scan_round = self._next_scan_round()
            if scan_round > self.limits.max_scan_rounds:
                self._give_up(rec, f"not found after {scan_round - 1} extra scans")
                return
            self._push_front(
                [Step(Kind.SCAN, scan_round=scan_round), replace(step, close_range=False)]
            )
            return
        if k == Kind.PLAN_GRASPS:
            scan_round = self._next_scan_round()
            if (info or {}).get("no_place") and scan_round <= self.limits.max_scan_rounds:
                # grasps without a place: the zone, or the way the arm takes to it, lies
                # where the map has not seen; a scan round (its survey views look where
                # the mast cannot) before the pick again
                self._restart_object(obj, close_range=True)
                self._push_front([Step(Kind.SCAN, scan_round=scan_round, zone_of=obj)])
                return
            self._restart_object(obj, close_range=True)
            return
        if k == Kind.MOVE_TO_OBJECT and outcome in (Outcome.NO_PLAN, Outcome.FAILED):
            if step.grasp_index + 1 < max(rec.grasps_available, 1):
                g = step.grasp_index + 1
                self._drop_steps_of_kind(obj, (Kind.GRIP,))
                self._push_front(
                    [
                        replace(step, grasp_index=g, relaxation=0),
                        Step(Kind.GRIP, obj, grasp_index=g),
                    ]
                )
            else:
                self._restart_object(obj, close_range=True)
            return
        if k == Kind.GRIP and outcome in (Outcome.NOT_GRIPPED, Outcome.NO_PLAN, Outcome.FAILED):
            self._restart_object(obj, close_range=True)
            return
        if outcome in (Outcome.DROPPED, Outcome.NOT_IN_ZONE):
            self._restart_object(obj)
            return
        if k == Kind.MOVE_TO_ZONE and outcome == Outcome.NO_PLAN and not self._looked(obj):
            # the object is held; the way to its zone may lie in space the map has not
            # seen: look there and try again
            self._push_front([Step(Kind.LOOK_AT_ZONE, obj), step])
            return
        if k == Kind.PUT_DOWN:
            if not step.last_resort:
                # no way down: held, nothing else can move; let go where it is (a drop
                # from low above the table), then home and the pick from the start
                self._push_front([replace(step, last_resort=True, relaxation=0)])
                return
            self._restart_object(obj, home=True)
            return
        if k == Kind.MOVE_TO_ZONE and outcome == Outcome.NO_PLAN:
            # no way to the zone after a look there, taken with the object held (the object
            # and the arm shadow part of the way): set it down, a scan round with a look at
            # the zone while the fingers are empty, then the pick again
            scan_round = self._next_scan_round()
            survey = scan_round if scan_round <= self.limits.max_scan_rounds else 0
            self._restart_object(obj, close_range=True, put_down=True, survey=survey)
            return
        # transport or place failed with the object held (or any other failure): set it
        # down where it is, then the pick again from a close look
        if k in (Kind.MOVE_TO_ZONE, Kind.PLACE):
            # set down over its zone, it may lie there already: the cameras tell
            self._restart_object(obj, close_range=True, put_down=True, check=k == Kind.PLACE)
            return
        self._restart_object(obj)

    def _looked(self, obj: str) -> bool:
        """Whether the zone of obj was looked at since its last pick started."""
        for t in reversed(self.history):
            if t.step.obj == obj and t.step.kind == Kind.LOOK_AT_ZONE:
                return True
            if t.step.obj == obj and t.step.kind == Kind.LOCATE and not t.step.close_range:
                return False
        return False

    def _drop_steps_of_kind(self, obj: str, kinds) -> None:
        self.queue = deque(s for s in self.queue if not (s.obj == obj and s.kind in kinds))

    def _recover_global(self, step: Step, outcome: Outcome, info=None) -> None:
        """Steps without an object: scan, home, resume, save log, stop."""
        held = (info or {}).get("object", "")
        if step.kind == Kind.RESUME and outcome == Outcome.DROPPED and held in self.records:
            # a new observer found the held object gone from the fingers
            self._failure = f"{step}: {held} not held any more"
            self.records[held].recoveries += 1
            self._restart_object(held)
            return
        if step.kind == Kind.HOME and outcome == Outcome.STOPPED:
            if step.relaxation < self.limits.max_relaxation:
                self.queue.appendleft(replace(step, relaxation=step.relaxation + 1))
            return
        # a failed scan or home is reported and the sequence goes on; a failed save_log or
        # stop has nothing after it to recover to.

    # --- modules -------------------------------------------------------------------------
    def module_back(self, module: str) -> None:
        """A module came back as a new process (between two steps): resume it first; a
        new vision node has an empty map, which a scan from round 0 (the calibration look
        included) rebuilds as soon as nothing is held (a scan's views would carry the
        object along). When only the finish is left, there is nothing to map for."""
        self._push_front([Step(Kind.RESUME, module=module)])
        if module != "vision" or self.finishing and not any(s.obj for s in self.queue):
            return
        queue = list(self.queue)
        at = next((i for i, s in enumerate(queue) if i and s.kind not in HELD_STEPS), len(queue))
        queue.insert(at, Step(Kind.SCAN, scan_round=0, module=module))
        self.queue = deque(queue)

    # --- summary -------------------------------------------------------------------------
    def summary(self) -> list[dict]:
        return [
            {
                "object": r.name,
                "outcome": "placed" if r.done else ("given up" if r.given_up else "pending"),
                "attempts": r.attempts,
                "recoveries": r.recoveries,
                "passes": r.passes,
                "reason": "; then ".join([*r.earlier, r.reason]) if r.earlier else r.reason,
                "cause": r.cause,
            }
            for r in self.records.values()
        ]

    @property
    def recoveries_used(self) -> int:
        return sum(r.recoveries for r in self.records.values())
