"""What each step of the scheduler does (paper, Alg. 1-3), over the modules' interfaces.

`Executor.run(step)` carries out one step through a `Modules` object — vision, motion,
grasping, observer and the challenge interface behind one duck-typed facade (the ROS
layer implements it in `ros_modules.py`; the tests use a fake) — and returns the
`Outcome` that the scheduler's rules act on, a reason, and what it learnt. Nothing here
imports ROS; every pose is a 4x4 in `world`.

Per task (the strategy): where the linear axes are locked the arm plans alone (7 DOF);
where they move, long moves go in the transport configuration with the axes alone (the
paper's C-space adaptation) and the last approach uses all nine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum

import numpy as np

from euroc_description import robot
from euroc_state_machine import views
from euroc_state_machine.plausible import REST_TOLERANCE, height_above_table, why_impossible
from euroc_state_machine.scheduler import Kind, Outcome, Step

LIFT_HEIGHT = 0.12  # m the object is lifted after the grip, before the check
NEAR_DISTANCE = 0.55  # m: within this XY distance of the arm base the arm plans alone
SPEED_PER_RELAXATION = 0.6  # each relaxation level multiplies the speed by this
OPEN_WIDTH = 0.07
PLACE_RETRIES = 2  # relaxed repeats of a set-down stopped on the way
# m above the place pose within which a stop on the way down is the object on the table:
# it is let go there (at most ~2 cm above its rest, the rules' max_drop), not pushed again
TOUCH_DOWN_BAND = 0.015
# m inside its zone's radius a placed object must read to count as in: a read can be off by
# about a centimetre, so an object nearer the edge is picked again and set on the centre
ZONE_READ_MARGIN = 0.01
# m: a scene-camera estimate this near to lying on the table is set on it (nearer than a
# physically possible estimate must be: the same bound)
TABLE_SNAP = REST_TOLERANCE
# m: let go with its lowest point higher above the table, an object is dropped, not set
# down (it may bounce, tip or roll, and the cell's rule counts it as dropped): it is picked
# again and set down, in its zone or not
DROP_HEIGHT = 0.02
SETTLE_TIME = 0.3  # s (sim) of stillness before a close-range capture
# a placed object read from the retreat with a fit explaining less of its points than this
# was seen in part (the fit may slide along a long object): a close look checks it
PLACED_TRUST_INLIERS = 0.8
# m of TCP travel within which a close view is first tried along a straight line
CLOSE_LINE_REACH = 0.35
# m the TCP must stand above the point looked at for that line: lower, the fingers may be
# round the object (a grip or an approach that failed) and a line would sweep them across
CLOSE_LINE_ABOVE = 0.08
TCP_VIEWS_PER_ROUND = 5  # top-down TCP views taken per scan round
# the planning budget of a second try of a transport whose first ran out of time (the
# motion node caps a budget at its ~max_wall_planning_time, 10 s: twice the default)
TRANSPORT_PATIENCE = 2.0
# m above the table top: where the mast looks, half-way along a transport, before it
WAY_LOOK_HEIGHT = 0.1
SCAN_VIEW_TURNS = (0.0, math.pi / 2, math.pi)  # TCP yaws tried for a scan view, in order
# m: a scene-camera pose this far from the close look's is a second copy of the object in
# the map (see Executor._scene_copy); nearer, the grasp planner's own-cell margin covers it
OWN_COPY_DISTANCE = 0.005
PUT_DOWN_CLEARANCE = 0.005  # m above the pick height where a put-down ends (guarded)
# the last resort's descents, as fractions of the way down a put-down found blocked: the
# lowest one that is free ends where the object is let go, so that it drops as little
# as it can (a long drop may roll it off its spot, or off the table's edge)
LAST_RESORT_DESCENTS = (0.75, 0.5, 0.25)
# kg m²: a held object with more inertia than this about the fingers' closing line is
# carried at sqrt(ref / inertia) of full speed (accelerations at its square): two finger
# pads hold a turn about that line only by friction on a patch of a few mm
TRANSPORT_INERTIA_REF = 0.002


def transport_speed_factor(obj, object_in_tcp) -> float:
    """The share of full speed at which a held object is carried: 1, or
    sqrt(TRANSPORT_INERTIA_REF / I) for an inertia I (about its centre of mass, kg m²)
    about the fingers' closing line (TCP y) above the reference. ``obj``: its
    ObjectDescription; ``object_in_tcp``: its pose in the TCP (None: its axes taken as
    the TCP's)."""
    R = np.eye(3) if object_in_tcp is None else np.asarray(object_in_tcp)[:3, :3]
    axis = R.T @ np.array([0.0, 1.0, 0.0])  # the closing line in the object's axes
    inertia = float(axis @ obj.inertia @ axis)
    if not math.isfinite(inertia) or inertia <= TRANSPORT_INERTIA_REF:
        return 1.0
    return math.sqrt(TRANSPORT_INERTIA_REF / inertia)


class MotionStatus(StrEnum):
    """The outcome of a motion request: the status names of euroc_msgs' MoveToPose,
    MoveToJoints and MoveLinear results, and TIMEOUT when no result came in time."""

    SUCCEEDED = "SUCCEEDED"
    NO_IK = "NO_IK"
    START_IN_COLLISION = "START_IN_COLLISION"
    GOAL_IN_COLLISION = "GOAL_IN_COLLISION"
    NO_PLAN = "NO_PLAN"
    STOPPED_BY_CONDITION = "STOPPED_BY_CONDITION"
    REJECTED_BY_SIMULATOR = "REJECTED_BY_SIMULATOR"
    CANCELLED = "CANCELLED"
    INVALID_REQUEST = "INVALID_REQUEST"
    NO_OBSERVER = "NO_OBSERVER"
    TIMEOUT = "TIMEOUT"


# a motion that found no way there: the scheduler's NO_PLAN
NO_WAY = frozenset(
    {
        MotionStatus.NO_IK,
        MotionStatus.NO_PLAN,
        MotionStatus.START_IN_COLLISION,
        MotionStatus.GOAL_IN_COLLISION,
    }
)
# a free motion refused for its start or goal: near an object, that may be its own cells
OWN_CELLS_STATUSES = frozenset({MotionStatus.START_IN_COLLISION, MotionStatus.GOAL_IN_COLLISION})


@dataclass
class Result:
    ok: bool
    status: str = ""  # a MotionStatus for motions; other modules' status names otherwise
    message: str = ""


@dataclass
class Located:
    found: bool
    pose: np.ndarray | None = None
    message: str = ""
    raw: object = None  # the module's own message, handed back to grasping
    colour_points: int = -1  # points of the object's colour in view; -1: not known
    # not found: the centre (world) of a cluster of its colour and size that did not fit
    near: np.ndarray | None = None
    inliers: float | None = None  # found: the fraction of its points the fit explains


@dataclass
class Grasp:
    """One grasp with the place that goes with it (TCP poses in world)."""

    pre_grasp: np.ndarray
    grasp: np.ndarray
    retreat: np.ndarray
    opening: float  # commanded closing width, m
    open_width: float = 0.07
    object_in_tcp: np.ndarray | None = None
    pre_place: np.ndarray | None = None
    place: np.ndarray | None = None
    post_place: np.ndarray | None = None
    label: str = ""


@dataclass
class ObjectMemory:
    pose: np.ndarray | None = None
    located: Located | None = None
    grasps: list[Grasp] = field(default_factory=list)
    grasp_used: int | None = None
    failed: set[str] = field(default_factory=set)  # labels of grasps that did not hold it
    # where the TCP views of the last scan round saw it (their cloud is cleared by the
    # next close look, so what they saw is kept here)
    seen_by_tcp: Located | None = None
    # where the scene cameras last saw it (the map, mostly theirs, holds it there; a close
    # look sees it where the arm finds it, apart by the arm's calibration error)
    scene_pose: np.ndarray | None = None
    # how high above the table it was last let go in the air (0: set down, or picked since)
    dropped_from: float = 0.0


def motion_outcome(r: Result) -> Outcome:
    if r.ok:
        return Outcome.SUCCESS
    if r.status == MotionStatus.STOPPED_BY_CONDITION:
        return Outcome.STOPPED
    if r.status in NO_WAY:
        return Outcome.NO_PLAN
    return Outcome.FAILED


def stop_on_loss(step: Step, grip_state: str) -> bool:
    """Whether the running motion of `step` is to stop now because the observer reports
    the held object lost: a transport, which would carry empty fingers on to the zone (the
    step then ends as a drop, as after the motion)."""
    return step.kind == Kind.MOVE_TO_ZONE and grip_state == "LOST"


class Executor:
    def __init__(self, modules, description):
        self.modules = modules
        self.description = description
        self.memory = {name: ObjectMemory() for name in description.objects}
        self.primary, self.secondary = views.tcp_view_sets(description)
        self.survey = views.survey_views(description)  # taken once, from scan round 1 on
        self.scene_views = views.scene_views(description)
        self.nine_dof = not description.axes_locked
        self.camera_offset = views.tcp_camera_offset(description)
        self._zone_shadow_seen = False  # look_at_zone captured the arm's shadow once
        self.held = ""  # the object gripped and not yet let go (a new observer's watch)
        self._handlers = self.handlers()

    # --- helpers ---------------------------------------------------------------------
    def speed(self, step: Step) -> float:
        return SPEED_PER_RELAXATION**step.relaxation

    def group_for(self, target: np.ndarray) -> str:
        """The arm alone for a target near where the arm base stands now (it moves with
        the axes, so a target near the description's base may be out of the arm's reach
        once the axes have taken the base elsewhere), else all nine joints."""
        if not self.nine_dof:
            return "arm"
        return self._group_from(self._base_now(), target)

    def _base_now(self) -> np.ndarray:
        """Where the arm base stands now (the modules' tf), else the description's."""
        where = getattr(self.modules, "base_xy", None)
        base = where() if where is not None else None
        return np.asarray(self.description.robot.pose[:2]) if base is None else base

    @staticmethod
    def _group_from(base, target) -> str:
        return "arm" if np.linalg.norm(target[:2, 3] - base) < NEAR_DISTANCE else "all"

    def _move(
        self,
        T,
        step: Step,
        phase: str,
        linear: bool = False,
        obj: str = "",
        object_at=None,
        patience: float = 1.0,
        speed_factor: float = 1.0,
        line_to=None,
    ) -> Result:
        """A motion of the TCP to T: straight lines with the arm; free motions with the
        arm where the axes are locked or the target is near, else through the transport
        configuration with the axes and then all nine joints (C-space adaptation).
        ``line_to``: the straight line that follows a free motion, (TCP pose, the object
        it may touch, where it sets that object down or None: where it lies): the motion
        ends where that line is free."""
        speed = self.speed(step) * speed_factor
        if linear:
            # where the axes move, a straight line may use them too (at a corner of the
            # table the arm alone often runs out of reach half-way down)
            return self.modules.move_linear(
                T,
                phase=phase,
                relaxation=step.relaxation,
                speed=speed,
                allowed_object=obj,
                group="all" if self.nine_dof else "arm",
                object_at=object_at,
            )
        group = self.group_for(T)
        kw = dict(phase=phase, relaxation=step.relaxation, speed=speed, allowed_object=obj)
        if line_to is not None:
            kw.update(line_to=line_to[0], line_object=line_to[1], line_object_at=line_to[2])
        r = self.modules.move_to_pose(
            T, group=group, via_transport=group == "all", patience=patience, **kw
        )
        if not r.ok and r.status == MotionStatus.NO_IK and group == "arm" and self.nine_dof:
            # the arm alone does not reach the pose from where the axes stand: all nine
            r = self.modules.move_to_pose(
                T, group="all", via_transport=False, patience=patience, **kw
            )
        return r

    def target_of(self, obj: str) -> str:
        """Where the object goes: its zone's name, or "puzzle" for a puzzle part."""
        if obj in self.description.relative_puzzle_part_target_poses:
            return "puzzle"
        for name, z in self.description.target_zones.items():
            if z.expected_object == obj:
                return name
        return ""

    # --- steps -----------------------------------------------------------------------
    def handlers(self) -> dict:
        """The step kinds and what runs each: every Kind of the scheduler has one."""
        return {
            Kind.SCAN: self._scan,
            Kind.LOCATE: self._locate,
            Kind.PLAN_GRASPS: self._plan_grasps,
            Kind.MOVE_TO_OBJECT: self._move_to_object,
            Kind.GRIP: self._grip,
            Kind.MOVE_TO_ZONE: self._move_to_zone,
            Kind.PLACE: self._place,
            Kind.CHECK_PLACED: self._check_placed,
            Kind.LOOK_AT_ZONE: self._look_at_zone,
            Kind.PUT_DOWN: self._put_down,
            Kind.HOME: self._home,
            Kind.RESUME: self._resume,
            Kind.SAVE_LOG: self._save_log,
            Kind.STOP: self._stop,
        }

    def run(self, step: Step) -> tuple[Outcome, str, dict]:
        """Runs one step: (its outcome, a note for the log, facts for the scheduler)."""
        return self._handlers[step.kind](step)

    def _scan(self, step: Step):
        """Alg. 3: the scene camera over the table, then TCP views of the primary set and,
        from the second round on, of the secondary set."""
        captured = 0
        note = ""
        if step.scan_round == 0:
            n, note = self._calibration_look()
            captured += n
            scene_views = self.scene_views
        else:
            # later rounds look again at the table top: objects move, and a box cleared
            # before an approach took the object's points with it
            scene_views = [v for v in self.scene_views if v.target[2] == 0.0]
        for v in scene_views:
            if self.modules.move_pan_tilt(v.pan, v.tilt).ok and self.modules.capture("scene").ok:
                captured += 1
        view_set = self.primary if step.scan_round <= 1 else self.secondary
        offset = step.scan_round * 3
        n = max(len(view_set), 1)
        pending = view_set[offset % n :] + view_set[: offset % n]
        if step.scan_round >= 1:
            # a scan again: something was not found, or not reached; first the survey
            # views over what the mast cannot see, each once
            pending = self.survey + pending
            self.survey = []
        looks = self._zone_looks(step)
        skipped: list = []
        shadow_done = step.scan_round > 0
        if not shadow_done and pending:
            # the first TCP view towards the mast: the arm then stands out of the way of
            # the mast's rays to what it hid at home, which are captured again next
            head = views.mast_head_xy(self.description)
            first = min(pending, key=lambda v: math.dist(v.target[:2], head))
            pending.remove(first)
            pending.insert(0, first)
        taken = looked = 0
        for v in looks:
            # besides the round's views: what the step came for
            if self._reach_view(v, step).ok and self.modules.capture("tcp").ok:
                captured += 1
                looked += 1
        no_ik = self._no_ik_turns(pending)
        while pending and taken < TCP_VIEWS_PER_ROUND:
            v = pending.pop(0)
            r = self._reach_view(v, step, no_ik)
            if not r.ok:
                if not shadow_done:
                    skipped.append(v)  # perhaps behind the arm's shadow: once more later
                continue  # an unreachable view: the next one
            if self.modules.capture("tcp").ok:
                captured += 1
                taken += 1
            if not shadow_done:
                # the arm stands away from home now: what it hid from the mast is seen
                for sv in views.shadowed_by_the_arm(self.description, self.scene_views):
                    if (
                        self.modules.move_pan_tilt(sv.pan, sv.tilt).ok
                        and self.modules.capture("scene").ok
                    ):
                        captured += 1
                shadow_done = True
                pending = skipped + pending
                skipped = []
        if captured == 0:
            return Outcome.FAILED, "no view could be captured", {}
        seen = self._remember_tcp_sightings() if taken + looked and step.scan_round >= 1 else 0
        return (
            Outcome.SUCCESS,
            f"{captured} views"
            + (f"; {seen} seen by the TCP views" if seen else "")
            + (f"; {note}" if note else ""),
            {},
        )

    def _calibration_look(self) -> tuple[int, str]:
        """The scan's first views: the scene camera's view correction (of its calibration
        error) comes from the arm and the table it sees. The arm at home first, which also
        gives the first map; then leaned out across the mast's line of sight, where the
        turn about the arm base's vertical shows (views.calibration_looks), refitted from
        the believed camera pose; the arm home again. A lean the planner refuses on one side
        is tried on the other; refused on both, the correction stays without that turn
        (said in the scan's outcome). Returns the views captured and that note."""
        looks = views.calibration_looks(self.description)
        home = views.calibration_home_view(self.description)
        captured = 0
        if self.modules.move_pan_tilt(home.pan, home.tilt).ok:
            captured += int(self.modules.capture("scene").ok)
        leaned = False
        why = []
        for look in looks:
            if not self.modules.move_pan_tilt(look.view.pan, look.view.tilt).ok:
                continue
            r = self.modules.move_joints(robot.ARM_JOINTS, look.arm)
            if not r.ok:
                why.append(f"{r.status}: {r.message}")
                continue
            leaned = True
            captured += int(self.modules.capture("scene", refit=True).ok)
            break
        if leaned:
            self.modules.move_home()
            return captured, ""
        return captured, (
            "no calibration look: the arm could not lean out ("
            + ("; ".join(why) or "the pan-tilt did not move")
            + "); the scene views' correction lacks the turn about the arm base"
        )

    def _zone_looks(self, step: Step) -> list:
        """The view of the zone of ``step.zone_of`` from afar (``views.zone_look``), for a
        scan after grasps without a place; none otherwise."""
        if not step.zone_of:
            return []
        zone = next(
            (
                z
                for z in self.description.target_zones.values()
                if z.expected_object == step.zone_of
            ),
            None,
        )
        if zone is None:
            return []
        v = views.zone_look(self.description, zone)
        return [] if v is None else [v]

    def _remember_tcp_sightings(self) -> int:
        """Each object as the scan's TCP views saw it (their cloud), kept in memory: the
        next close look clears that cloud, and an object the mast cannot see is in it
        only (an object behind a tall block, seen by a survey view alone)."""
        n = 0
        for name, mem in self.memory.items():
            located = self.modules.locate(name, close_range=True)
            mem.seen_by_tcp = located if located.found else None
            n += int(located.found)
        return n

    def _unreachable(self, poses) -> list[bool]:
        """Per TCP pose whether the motion node finds no IK solution at all (one batch
        call; what the map says may change while the scan goes on, the arm's reach does
        not). All False when the modules cannot tell (then every move is tried)."""
        check = getattr(self.modules, "reachability", None)
        if check is None or not poses:
            return [False] * len(poses)
        base = self._base_now() if self.nine_dof else None  # one tf lookup for the batch
        groups = {"arm" if base is None else self._group_from(base, T) for T in poses}
        why = check(poses, group="all" if "all" in groups else "arm")
        if why is None:
            return [False] * len(poses)
        return ["no IK" in w for w in why]

    def _reach_view(self, v, step: Step, no_ik=frozenset()) -> Result:
        """The TCP to a scan view, turned about the vertical when the arm cannot take it
        as it is (no IK, or every IK solution collides: the TCP camera against the
        wrist, often): the view covers about the same square either way. Turns in
        ``no_ik`` (their yaw) are known to have no IK solution and are not tried."""
        r = Result(False, MotionStatus.NO_IK, "no turn of the view within the arm's reach")
        for turn in SCAN_VIEW_TURNS:
            yaw = v.yaw + turn
            if (v.target, round(yaw, 9)) in no_ik:
                continue
            r = self._move(replace(v, yaw=yaw).tcp_pose(), step, "free_motion")
            if r.ok or r.status not in (MotionStatus.NO_IK, MotionStatus.GOAL_IN_COLLISION):
                return r
        return r

    def _no_ik_turns(self, pending) -> frozenset:
        """(target, yaw) of every turn of the pending scan views without an IK solution."""
        keys = [(v.target, round(v.yaw + t, 9)) for v in pending for t in SCAN_VIEW_TURNS]
        poses = [replace(v, yaw=v.yaw + t).tcp_pose() for v in pending for t in SCAN_VIEW_TURNS]
        return frozenset(k for k, bad in zip(keys, self._unreachable(poses), strict=True) if bad)

    def _close_view(self, step: Step, point) -> Result:
        """The TCP cameras over point, still, and a fresh capture: the first close-range
        view as it is (mostly taken); when the arm cannot take it, one batch question
        about the others, of which those without any IK solution are not tried."""
        lo, hi = self.description.objects[step.obj].extents
        size = float(np.max(np.asarray(hi) - np.asarray(lo)))
        r = self._close_view_in_line(step, point, size)
        if r.ok:
            return self._close_capture()
        alternatives = views.close_range_views(point, size=size, camera_offset=self.camera_offset)
        poses = [view.tcp_pose() for view in alternatives]
        r = self._move(poses[0], step, "free_motion")
        if not r.ok and motion_outcome(r) == Outcome.NO_PLAN:
            rest = poses[1:]
            for T, no_ik in zip(rest, self._unreachable(rest), strict=True):
                if no_ik:
                    continue
                r = self._move(T, step, "free_motion")
                if r.ok or motion_outcome(r) != Outcome.NO_PLAN:
                    break
        if not r.ok:
            return Result(False, r.status, f"no close view ({r.status} {r.message})")
        return self._close_capture()

    def _close_view_in_line(self, step: Step, point, size: float) -> Result:
        """The close view turned as the TCP is now, reached by a straight line when it
        lies within CLOSE_LINE_REACH and the TCP stands CLOSE_LINE_ABOVE over the point
        or higher (after a retreat, over the zone): a line is planned in one
        deterministic pass, where a free motion's search has a budget it may run out of
        near a corner of the table. Not ok when not tried or blocked."""
        T = self.modules.tcp_pose()
        yaw = None if T is None else views.tcp_yaw(T)
        if yaw is None:
            return Result(False, "", "the TCP is not turned down")
        view = views.close_range_view(
            point, size=size, camera_offset=self.camera_offset, yaw=yaw
        ).tcp_pose()
        if np.linalg.norm(view[:3, 3] - T[:3, 3]) > CLOSE_LINE_REACH:
            return Result(False, "", "too far for a line")
        if T[2, 3] - float(point[2]) < CLOSE_LINE_ABOVE:
            return Result(False, "", "the fingers may be round the object: no line")
        return self._move(view, step, "free_motion", linear=True)

    def _close_capture(self) -> Result:
        self.modules.wait(SETTLE_TIME)  # the arm still, before the frames are averaged
        c = self.modules.capture("tcp", fresh=True)
        if not c.ok:
            return Result(False, c.status, f"no close capture ({c.message})")
        return Result(True, "", "captured")

    def _locate(self, step: Step):
        mem = self.memory[step.obj]
        if step.close_range and mem.pose is not None:
            r = self._close_view(step, mem.pose[:3, 3])
            if not r.ok:
                return self._keep_estimate(mem, r.message)
        located = self.modules.locate(step.obj, close_range=step.close_range)
        from_scene = located.found and not step.close_range
        if not located.found and not step.close_range:
            # what the scan's TCP views saw since the last close look: an object the mast
            # cannot see (behind something tall) is in their cloud only
            seen = self.modules.locate(step.obj, close_range=True)
            if not seen.found and mem.seen_by_tcp is not None:
                seen, mem.seen_by_tcp = mem.seen_by_tcp, None  # once: the close look checks
            if seen.found:
                located = seen
            elif located.near is not None or seen.near is not None:
                located = self._look_at_cluster(step, located, seen)
        if not located.found:
            if step.close_range and located.colour_points != 0:
                return self._keep_estimate(mem, f"not seen close ({located.message})")
            # a close view of the estimate with nothing of the object's colour in it: the
            # estimate is wrong and the object lies elsewhere (a grip there closes on nothing)
            return Outcome.NOT_FOUND, located.message or "not found", {}
        impossible = why_impossible(self.description, step.obj, located.pose)
        if impossible:
            # a fit of something else (another thing of its colour, a part seen from the
            # side): a close look keeps the scan's estimate, a scan looks again
            why = f"estimate {located.message} rejected: {impossible}"
            if step.close_range:
                return self._keep_estimate(mem, why)
            return Outcome.NOT_FOUND, why, {}
        snapped = 0.0
        if from_scene:
            # only the mast's estimates are set on the table: the TCP cameras see the
            # object where the arm, calibration error and all, will find it. The map holds
            # the object where the mast saw it, so that pose is kept for its own cells.
            mem.scene_pose = located.pose.copy()
            located.pose, snapped = rest_on_table(self.description, step.obj, located.pose)
        mem.pose, mem.located = located.pose, located
        note = f"; set on the table ({snapped * 1000:+.0f} mm)" if snapped else ""
        return Outcome.SUCCESS, f"found {located.message}{note}", {}

    def _look_at_cluster(self, step: Step, scene: Located, tcp: Located) -> Located:
        """A cluster of the object's colour and size that the scene cloud's fit did not
        accept, looked at from close by: the TCP cameras' depth is less noisy than the
        scene camera's. The close estimate, or the scene's answer if it fails too."""
        near = scene.near if scene.near is not None else tcp.near
        r = self._close_view(step, near)
        if not r.ok:
            return scene
        close = self.modules.locate(step.obj, close_range=True)
        if not close.found:
            return scene
        close.message = f"{close.message} (close look at its colour's cluster: {scene.message})"
        return close

    @staticmethod
    def _keep_estimate(mem: ObjectMemory, why: str):
        """A close look that failed keeps the scan's estimate, if there is one."""
        if mem.located is None:
            return Outcome.NOT_FOUND, why, {}
        return Outcome.SUCCESS, f"{why}; the scan's estimate kept", {}

    def _plan_grasps(self, step: Step):
        mem = self.memory[step.obj]
        if mem.located is None:
            return Outcome.NO_GRASP, "no pose to plan from", {}
        own = self._scene_copy(mem)
        grasps, dropped = self.modules.plan_grasps(
            step.obj, mem.located, self.target_of(step.obj), own_poses=own
        )
        # Alg. 2: after a failed grip the next grasp; the planner ranks the same way again,
        # so the grasps that did not hold the object go last
        mem.grasps = sorted(grasps, key=lambda g: g.label in mem.failed)
        if not mem.grasps:
            why = ", ".join(f"{n} {r}" for r, n in sorted(dropped.items()))
            info = {"grasps": 0, "no_place": int(dropped.get("no_place", 0))}
            return Outcome.NO_GRASP, f"no feasible grasp (dropped: {why or 'none'})", info
        return Outcome.SUCCESS, f"{len(mem.grasps)} grasps", {"grasps": len(mem.grasps)}

    @staticmethod
    def _scene_copy(mem: ObjectMemory) -> list[np.ndarray]:
        """The scene cameras' pose of the object when the one grasps are planned from is
        another (a close look's) by more than OWN_COPY_DISTANCE: the map cells there are the
        object's too (the robot base's calibration error can put the close look centimetres
        from where the mast saw it, and the grasps would be dropped for its own copy)."""
        if mem.scene_pose is None or mem.pose is None:
            return []
        if np.linalg.norm(mem.scene_pose[:3, 3] - mem.pose[:3, 3]) <= OWN_COPY_DISTANCE:
            return []
        return [mem.scene_pose]

    def _grasp(self, step: Step) -> Grasp | None:
        grasps = self.memory[step.obj].grasps
        return grasps[step.grasp_index] if step.grasp_index < len(grasps) else None

    def _move_to_object(self, step: Step):
        g = self._grasp(step)
        if g is None:
            return Outcome.NO_PLAN, f"no grasp {step.grasp_index}", {}
        self.modules.gripper(g.open_width)
        # the way to the pre-grasp keeps clear of the object too (the referee counts any
        # touch of it but the fingers' grip); only a pre-grasp or a start among its own
        # map cells takes the planner's leave to touch its box
        line = (g.grasp, step.obj, None)
        r = self._move(g.pre_grasp, step, "free_motion", line_to=line)
        if not r.ok and r.status in OWN_CELLS_STATUSES:
            r = self._move(g.pre_grasp, step, "free_motion", obj=step.obj, line_to=line)
        if not r.ok:
            return motion_outcome(r), f"pre-grasp: {r.status} {r.message}", {}
        self.modules.clear_object(step.obj)
        r = self._move(g.grasp, step, "approach", linear=True, obj=step.obj)
        if not r.ok:
            return motion_outcome(r), f"approach: {r.status} {r.message}", {}
        self.memory[step.obj].grasp_used = step.grasp_index
        return Outcome.SUCCESS, "at the grasp pose", {}

    def _grip(self, step: Step):
        """Alg. 2: close, lift and hold still, check through the observer."""
        g = self._grasp(step)
        if g is None:
            return Outcome.NOT_GRIPPED, "no grasp", {}
        r = self.modules.gripper(g.opening, step.obj)
        if not r.ok and r.status != MotionStatus.STOPPED_BY_CONDITION:
            return Outcome.FAILED, f"gripper: {r.message}", {}
        r = self._move(g.retreat, step, "grasp", linear=True, obj=step.obj)
        if not r.ok:
            return motion_outcome(r), f"lift: {r.status} {r.message}", {}
        check = self.modules.check_grip(step.obj, g)
        if not check.ok:
            self.modules.gripper(OPEN_WIDTH)
            self._release(step.obj)
            if g.label:
                self.memory[step.obj].failed.add(g.label)
            return Outcome.NOT_GRIPPED, check.message, {}
        self.memory[step.obj].scene_pose = None  # it leaves where the mast saw it
        self.memory[step.obj].dropped_from = 0.0
        self.held = step.obj
        return Outcome.SUCCESS, check.message or "gripped", {}

    def _move_to_zone(self, step: Step):
        g = self._grasp(replace_grasp(step, self.memory[step.obj].grasp_used))
        if g is None or g.pre_place is None:
            return Outcome.FAILED, "no place pose for the grasp held", {}
        obj = self.description.objects.get(step.obj)
        factor = transport_speed_factor(obj, g.object_in_tcp) if obj is not None else 1.0
        kw = dict(obj=step.obj, speed_factor=factor)
        if g.place is not None:
            placed = g.place @ g.object_in_tcp if g.object_in_tcp is not None else None
            kw["line_to"] = (g.place, step.obj, placed)
        looked = self._look_at_the_way(g.pre_place)
        r = self._move(g.pre_place, step, "transport", **kw)
        if (
            not r.ok
            and r.status == MotionStatus.NO_PLAN
            and self.modules.grip_state(step.obj) != "LOST"
        ):
            # the planner's budget ran out (no collision at either end): once more with
            # TRANSPORT_PATIENCE times the budget before the recoveries that cost captures
            # or a new pick (a look at the zone, a set-down: 20-60 s of simulated time)
            r = self._move(g.pre_place, step, "transport", patience=TRANSPORT_PATIENCE, **kw)
        if self.modules.grip_state(step.obj) == "LOST":
            return Outcome.DROPPED, "the observer lost the object in transport", {}
        if not r.ok:
            return motion_outcome(r), f"transport: {r.status} {r.message}", {}
        note = "above the zone" + ("" if looked else " (the way not looked at)")
        if factor < 1.0:
            note += f" (carried at {factor:.2f} of full speed)"
        return Outcome.SUCCESS, note, {}

    def _look_at_the_way(self, target: np.ndarray) -> bool:
        """One scene capture towards the middle of the way from the TCP to ``target``: what
        came there since the scan (an obstacle put down, an object pushed) is in the map
        before the planner takes that way. Whether the capture was taken."""
        T = self.modules.tcp_pose()
        start = target[:3, 3] if T is None else T[:3, 3]
        mid = (start + target[:3, 3]) / 2
        mid[2] = WAY_LOOK_HEIGHT
        v = views.pan_tilt_towards(self.description, tuple(float(c) for c in mid))
        return self.modules.move_pan_tilt(v.pan, v.tilt).ok and self.modules.capture("scene").ok

    def _place(self, step: Step):
        g = self._grasp(replace_grasp(step, self.memory[step.obj].grasp_used))
        if g is None or g.place is None:
            return Outcome.FAILED, "no place pose", {}
        placed = g.place @ g.object_in_tcp if g.object_in_tcp is not None else None
        # a stop on the way down near the place pose is the force guard feeling the table:
        # let go there; one higher up is a force the motion itself reads (or something in
        # the way): go on down, relaxed, before letting go (a release in the air is a drop)
        stopped = False
        for extra in range(PLACE_RETRIES + 1):
            tried = replace(step, relaxation=step.relaxation + extra)
            r = self._move(g.place, tried, "place", linear=True, obj=step.obj, object_at=placed)
            if r.ok:
                break
            if motion_outcome(r) != Outcome.STOPPED:
                break
            stopped = True
            if self._touched_down(g.place):
                # pushed harder, a held object slides up in the fingers and tilts
                break
        if not r.ok and not stopped:
            return motion_outcome(r), f"set down: {r.status} {r.message}", {}
        # a stop by the force guard while setting down means the object touched down
        opened = self._let_go(step.obj, g.open_width)
        if not opened.ok:
            return Outcome.FAILED, f"set down, but the gripper did not open: {opened.message}", {}
        up = g.post_place if g.post_place is not None else g.place.copy()
        if g.post_place is None:
            up[2, 3] += LIFT_HEIGHT
        r = self._move(up, step, "free_motion", linear=True, obj=step.obj, object_at=placed)
        if not r.ok:
            return Outcome.SUCCESS, f"released; retreat: {r.status} {r.message}", {}
        return Outcome.SUCCESS, "released", {}

    def _touched_down(self, T_place) -> bool:
        """Whether the TCP stopped within TOUCH_DOWN_BAND above (or below) the place pose;
        no TCP pose: not known, so not."""
        T = self.modules.tcp_pose()
        return T is not None and T[2, 3] - T_place[2, 3] <= TOUCH_DOWN_BAND

    def _check_placed(self, step: Step):
        zone = next(
            (z for z in self.description.target_zones.values() if z.expected_object == step.obj),
            None,
        )
        if zone is None:
            return Outcome.SUCCESS, "no zone to check", {}
        centre = np.asarray(zone.target_position, dtype=float)
        self.modules.capture("tcp", fresh=True)
        located = self.modules.locate(step.obj, close_range=True)
        from_retreat = located.found
        if not located.found:
            # from where the retreat ended the object may lie at the image's edge or too
            # near: a close look at the zone, as before a grip
            located = self._look_closer_at(step, centre)
        if not located.found:
            return Outcome.NOT_IN_ZONE, "not seen after placing (nor from a close look)", {}
        above = height_above_table(self.description, step.obj, located.pose)
        if above > TABLE_SNAP:
            # seen in the air: still in the fingers (a gripper that did not open), not placed
            return Outcome.NOT_IN_ZONE, f"seen {above * 100:.0f} cm above the table", {}
        d = math.dist(located.pose[:2, 3], centre[:2])
        limit = max(zone.max_distance - ZONE_READ_MARGIN, zone.max_distance / 2)
        how = ""
        partial = located.inliers is not None and located.inliers < PLACED_TRUST_INLIERS
        if (d > limit or partial) and from_retreat:
            # a second opinion from a close look centred on the zone before the object is
            # picked again, or counted placed on a partial view: from where the retreat
            # ended a long object is seen in part, and a part fits along it several
            # centimetres off
            again = self._look_closer_at(step, centre)
            if again.found:
                first, located = d, again
                d = math.dist(located.pose[:2, 3], centre[:2])
                how = f"; {first:.3f} m from the retreat, {d:.3f} m from a close look"
        self.memory[step.obj].pose = located.pose
        self.memory[step.obj].located = located
        # set down where the scan saw free space: the map has the top the cameras see, not
        # the sides and inside, and the next motions must keep clear of them
        filled = self.modules.fill_object(step.obj, located.pose)
        if not filled.ok:
            how += f"; its map cells not filled ({filled.message})"
        if d > limit:
            return Outcome.NOT_IN_ZONE, f"{d:.3f} m from the zone centre (> {limit:.3f}){how}", {}
        dropped = self.memory[step.obj].dropped_from
        if dropped > DROP_HEIGHT:
            why = f"in zone ({d:.3f} m{how}), but dropped from {dropped * 100:.0f} cm"
            return Outcome.NOT_IN_ZONE, why + ": to be picked again and set down", {}
        return Outcome.SUCCESS, f"in zone ({d:.3f} m{how})", {}

    def _look_closer_at(self, step: Step, point) -> Located:
        """A close view over point (``_close_view``) and a locate; not found if no view
        could be reached or captured."""
        r = self._close_view(step, point)
        if not r.ok:
            return Located(False, message=r.message or "no close view")
        return self.modules.locate(step.obj, close_range=True)

    def _look_at_zone(self, step: Step):
        """Maps the way to the object's zone: the scene camera at the zone and at the
        space between the arm and the zone (the arm, where it is now, no longer shadows
        what it hid from the mast at home)."""
        zone = next(
            (z for z in self.description.target_zones.values() if z.expected_object == step.obj),
            None,
        )
        if zone is None:
            return Outcome.SUCCESS, "no zone to look at", {}
        base = np.asarray(self.description.robot.pose[:3], dtype=float)
        goal = np.asarray(zone.target_position, dtype=float)
        points = [goal, (goal + base) / 2, goal + np.array([0.0, 0.0, 0.3])]
        captured = 0
        for p in points:
            v = views.pan_tilt_towards(self.description, tuple(float(c) for c in p))
            if self.modules.move_pan_tilt(v.pan, v.tilt).ok and self.modules.capture("scene").ok:
                captured += 1
        if not self._zone_shadow_seen:
            # once per run: the scan saw them with the arm at its first TCP view, and the
            # arm away from home again now; more looks from the same mast add little
            for v in views.shadowed_by_the_arm(self.description, self.scene_views):
                if (
                    self.modules.move_pan_tilt(v.pan, v.tilt).ok
                    and self.modules.capture("scene").ok
                ):
                    captured += 1
                    self._zone_shadow_seen = True
        if captured == 0:
            return Outcome.FAILED, "no view of the zone could be captured", {}
        return Outcome.SUCCESS, f"{captured} views towards the zone", {}

    def _put_down(self, step: Step):
        """Sets a held object down where the gripper is: straight down, with the place
        phase's force guard, to the height at which it was picked, then releases it and
        goes up. Nothing held: nothing to do."""
        if self.modules.grip_state(step.obj) == "EMPTY" and self.held != step.obj:
            # (LOST may still be in the fingers: a load misjudged in motion; and one whose
            # gripper did not open after the observer let it go is held still)
            return Outcome.SUCCESS, "nothing held", {}
        mem = self.memory[step.obj]
        if step.last_resort:
            lowered = self._lower_part_way(step)
            opened = self._let_go(step.obj, OPEN_WIDTH)
            if not opened.ok:
                return Outcome.FAILED, f"the gripper did not open: {opened.message}", {}
            T = self.modules.tcp_pose()
            how = f"let go {lowered}" if lowered else "let go where it was (no way down)"
            if T is not None and mem.grasps and mem.grasp_used is not None:
                g = mem.grasps[mem.grasp_used]
                if g.object_in_tcp is not None:
                    mem.pose = T @ g.object_in_tcp
                    up = height_above_table(self.description, step.obj, mem.pose)
                    if up > DROP_HEIGHT:
                        mem.dropped_from = up
                        how += f", {up * 100:.0f} cm above the table"
            return Outcome.SUCCESS, how, {}
        g = self._grasp(replace_grasp(step, mem.grasp_used))
        T = self.modules.tcp_pose()
        if g is None or T is None:
            return Outcome.FAILED, "no grasp or no TCP pose to set the object down from", {}
        down = T.copy()
        down[2, 3] = g.grasp[2, 3] + PUT_DOWN_CLEARANCE
        at = down @ g.object_in_tcp if g.object_in_tcp is not None else None
        r = self._move(down, step, "place", linear=True, obj=step.obj, object_at=at)
        if not r.ok and motion_outcome(r) != Outcome.STOPPED:
            return motion_outcome(r), f"put down: {r.status} {r.message}", {}
        opened = self._let_go(step.obj, g.open_width)
        if not opened.ok:
            return Outcome.FAILED, f"set down, but the gripper did not open: {opened.message}", {}
        if at is not None:  # where it will be looked for first
            mem.pose = at
        up = down.copy()
        up[2, 3] += LIFT_HEIGHT
        r = self._move(up, step, "free_motion", linear=True, obj=step.obj, object_at=at)
        how = "set down where it was" if r.ok else f"set down; retreat: {r.status}"
        return Outcome.SUCCESS, how, {}

    def _lower_part_way(self, step: Step) -> str:
        """The last resort's descent: the longest part of the put-down's way down whose
        straight line is free (LAST_RESORT_DESCENTS), guarded as a place is; '' when
        none is (the object is let go where it is). Says how far it went."""
        g = self._grasp(replace_grasp(step, self.memory[step.obj].grasp_used))
        T = self.modules.tcp_pose()
        if g is None or T is None:
            return ""
        depth = T[2, 3] - (g.grasp[2, 3] + PUT_DOWN_CLEARANCE)
        if depth < 2 * PUT_DOWN_CLEARANCE:
            return ""
        for fraction in LAST_RESORT_DESCENTS:
            down = T.copy()
            down[2, 3] -= fraction * depth
            at = down @ g.object_in_tcp if g.object_in_tcp is not None else None
            r = self._move(down, step, "place", linear=True, obj=step.obj, object_at=at)
            if r.ok or motion_outcome(r) == Outcome.STOPPED:
                return f"after {fraction * depth * 100:.0f} of {depth * 100:.0f} cm down"
        return ""

    def _release(self, obj: str) -> None:
        self.modules.release(obj)
        self.held = ""

    def _let_go(self, obj: str, width: float) -> Result:
        """The observer told first (so that the opening is not judged a loss of the load),
        then the gripper opened, once more if it did not: a gripper that stays shut holds
        the object still (``held``), and the step that let go fails."""
        self.modules.release(obj)
        r = self.modules.gripper(width, obj)
        if not r.ok:
            r = self.modules.gripper(width, obj)
        if r.ok:
            self.held = ""
        return r

    def _resume(self, step: Step):
        """A module came back as a new process: rebuild what the old one held. The
        observer: the held object's grip is checked again, which arms its loss watch (a
        grip lost meanwhile is then known); motion: the robot at rest first (the path the
        old node sent runs on in the simulator); vision: a map from the mast's views at
        once, the rest from the scan the scheduler queued; grasping holds nothing between
        calls."""
        if step.module == "observer" and self.held:
            used = self.memory[self.held].grasp_used
            g = None if used is None else self._grasp(Step(Kind.GRIP, self.held, grasp_index=used))
            if g is None:
                return Outcome.FAILED, f"{self.held} held, but not with a known grasp", {}
            held, check = self.held, self.modules.check_grip(self.held, g)
            if not check.ok and check.status != "OBSERVER":
                self.held = ""
                return (
                    Outcome.DROPPED,
                    f"{held} not in the fingers: {check.message}",
                    {"object": held},
                )
            return Outcome.SUCCESS, f"{held} checked again: {check.status}", {}
        if step.module == "motion":
            still = self.modules.wait_until_still()
            return Outcome.SUCCESS, "the robot at rest" if still else "the robot still moves", {}
        if step.module == "vision":
            return self._mast_map()
        return Outcome.SUCCESS, f"{step.module}: nothing to rebuild here", {}

    def _mast_map(self):
        """A new vision node's map from the mast alone, before any other step: its first
        capture replaces the planner's map, and the arm (wherever it stands, the object in
        its fingers perhaps) must not move through a map that knows nothing. The mast's
        views need no arm motion; the scan the scheduler queued adds the rest."""
        home = views.calibration_home_view(self.description)
        captured = 0
        for v in [home, *self.scene_views]:
            if self.modules.move_pan_tilt(v.pan, v.tilt).ok and self.modules.capture("scene").ok:
                captured += 1
        if captured == 0:
            return Outcome.FAILED, "no mast view could be captured for the new map", {}
        return Outcome.SUCCESS, f"a new map from {captured} mast views", {}

    def _home(self, step: Step):
        r = self.modules.move_home(relaxation=step.relaxation, speed=self.speed(step))
        return motion_outcome(r), r.message or r.status, {}

    def _save_log(self, step: Step):
        r = self.modules.save_log()
        return (Outcome.SUCCESS if r.ok else Outcome.FAILED), r.message, {}

    def _stop(self, step: Step):
        r = self.modules.stop_scene()
        return (Outcome.SUCCESS if r.ok else Outcome.FAILED), r.message, {}


def rest_on_table(description, obj: str, T: np.ndarray) -> tuple[np.ndarray, float]:
    """An estimate whose lowest point lies within ``TABLE_SNAP`` of the table top is an
    object lying on the table (as every object starts and is set down): its height is
    set so that it does. Returns the pose and the shift (0 when left alone)."""
    gap = height_above_table(description, obj, T)
    if abs(gap) > TABLE_SNAP or abs(gap) < 1e-4:
        return T, 0.0
    out = np.array(T, dtype=float)
    out[2, 3] -= gap
    return out, -gap


def replace_grasp(step: Step, index: int | None) -> Step:
    return replace(step, grasp_index=index if index is not None else step.grasp_index)
