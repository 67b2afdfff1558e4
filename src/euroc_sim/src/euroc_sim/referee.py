"""The referee: which contacts of a physics step are collisions, touches or grip contacts.

`World` hands the referee every contact point of every physics step that involves the
robot or an object the fingers hold, with the host's state; the referee keeps the events
the log reports. Nothing here imports pybullet, so the rules are tested on plain data.

The rules (a "robot link" is any link of the robot body: the axes, the arm, the gripper,
the TCP cameras and the camera mast with its pan-tilt unit):

- robot link with robot link: a collision, but for the pairs of `self_exemptions` (which
  are not simulated either);
- a link of `STANDING_LINKS` with the table or the floor: nothing (they stand on it);
- a finger with an object while the gripper closes (its commanded opening shrinks) or
  squeezes (commanded opening below the measured one), or with an object it gripped
  (until no finger touches it with the gripper at rest: while the opening widens after a
  grip, the release may slide and bounce the object along the fingers): a grip contact;
- any other finger contact, and any other robot link with anything: a collision;
- a held object with the table, the belt or the floor: a touch (a set-down), recorded;
- a held object with an obstacle, the fixture or another object: a collision (with a robot
  link other than the fingers it is counted from the robot's side).

An object is held while both fingers touch it as grip contacts. A contact is a point with
a negative distance (penetration); Bullet also reports points within its margin, which
touch nothing yet.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from euroc_description import robot

ROBOT = "robot"
# Robot links that stand on the table (or on the floor beside it) and slide on it.
STANDING_LINKS = frozenset(
    {"axes_base", "axis_x_carriage", "axis_y_carriage", "lwr_base", "mast_base"}
)
FINGER_LINKS = frozenset(robot.FINGER_LINKS)
# Self-contact pairs beyond parent-child, one rigid body and finger-finger that never
# count, with why (test_referee shows that no other pair touches at rest).
EXEMPT_SELF_PAIRS: dict[frozenset, str] = robot.SELF_CONTACT_EXEMPT
TOUCH_KINDS = frozenset({"table", "belt", "floor"})  # what a held object may be set down on
SQUEEZE = 5e-4  # m: commanded opening this far below the measured one = squeezing


@dataclass(frozen=True)
class Contact:
    """One contact point: body a (and its link) against body b; `kind_b` says what b is
    (robot, object, obstacle, fixture, belt, table, floor)."""

    a: str
    link_a: str
    b: str
    link_b: str
    kind_b: str
    depth: float  # m of penetration, > 0


@dataclass
class Event:
    """A stretch of consecutive physics steps in which a pair kept touching."""

    body_a: str
    link_a: str
    body_b: str
    link_b: str
    kind: str
    start: float
    end: float
    max_depth: float
    activity: str  # what the host was doing when it began: path, servo or idle
    held: str  # the object the fingers held when it began ("" if none)

    def to_log(self) -> dict:
        return {
            "start": round(self.start, 4),
            "end": round(self.end, 4),
            "body_a": self.body_a,
            "link_a": self.link_a,
            "body_b": self.body_b,
            "link_b": self.link_b,
            "kind": self.kind,
            "max_depth": round(self.max_depth, 5),
            "activity": self.activity,
            "held": self.held,
        }


def self_exemptions(joints, solid) -> set[frozenset]:
    """The self-contact pairs that never count, from the model's joints as (parent, child,
    type) triples and the links that have collision geometry: parent-child, where the
    parent is the nearest ancestor with geometry (a pan-tilt unit and the camera it turns
    through two links without any); two links of one rigid body (only fixed joints
    between them: they cannot move against each other); finger-finger; EXEMPT_SELF_PAIRS."""
    joints = list(joints)
    parent_of = {c: p for p, c, _ in joints}
    pairs = set()
    for _, c, _ in joints:
        p = parent_of[c]
        while p not in solid and p in parent_of:
            p = parent_of[p]
        pairs.add(frozenset((p, c)))
    root = {c: p for p, c, kind in joints if kind == "fixed"}

    def body(link: str) -> str:
        while link in root:
            link = root[link]
        return link

    links = {c for _, c, _ in joints} | {p for p, _, _ in joints}
    by_body: dict[str, list[str]] = {}
    for link in links:
        by_body.setdefault(body(link), []).append(link)
    for group in by_body.values():
        pairs |= {frozenset((a, b)) for a in group for b in group if a < b}
    return pairs | {FINGER_LINKS} | set(EXEMPT_SELF_PAIRS)


def classify(c: Contact, squeezing: bool, gripped: set[str], exempt: set[frozenset]) -> str:
    """ "collision", "touch", "grip" or "" (nothing) for one contact point whose body a
    is the robot or a held object (see the module docstring for the table of rules)."""
    if c.a == ROBOT:
        if c.kind_b == "robot":
            return "" if frozenset((c.link_a, c.link_b)) in exempt else "collision"
        if c.link_a in STANDING_LINKS and c.kind_b in ("table", "floor"):
            return ""
        if c.link_a in FINGER_LINKS and c.kind_b == "object":
            return "grip" if squeezing or c.b in gripped else "collision"
        return "collision"
    # a held object: its contacts with the robot are counted from the robot's side
    if c.kind_b == "robot":
        return ""
    return "touch" if c.kind_b in TOUCH_KINDS else "collision"


@dataclass
class Referee:
    """Keeps the collision and touch events over the physics steps of a run."""

    exempt: set[frozenset]  # self-contact pairs that never count (self_exemptions)
    collisions: list[Event] = field(default_factory=list)
    touches: list[Event] = field(default_factory=list)
    gripped: set[str] = field(default_factory=set)  # objects the fingers grip
    _open: dict[tuple, Event] = field(default_factory=dict)

    def held(self, finger_touches: dict[str, set[str]]) -> set[str]:
        """Objects both fingers grip (finger_touches: object -> finger links on it)."""
        return {
            o for o, links in finger_touches.items() if o in self.gripped and links >= FINGER_LINKS
        }

    def step(self, time, contacts, squeezing, activity, held, opening=False) -> None:
        """One physics step's contacts (a list of `Contact`); `opening`: the commanded
        opening widens."""
        finger_on = {c.b for c in contacts if c.a == ROBOT and c.link_a in FINGER_LINKS}
        seen: dict[tuple, tuple[str, Contact]] = {}
        for c in contacts:
            verdict = classify(c, squeezing, self.gripped, self.exempt)
            if verdict == "grip":
                self.gripped.add(c.b)
            if verdict not in ("collision", "touch"):
                continue
            key = (c.a, c.link_a, c.b, c.link_b, verdict)
            prev = seen.get(key)
            if prev is None or c.depth > prev[1].depth:
                seen[key] = (verdict, c)
        if not opening:
            self.gripped &= finger_on
        for key, (verdict, c) in seen.items():
            event = self._open.get(key)
            if event is None:
                event = Event(
                    c.a, c.link_a, c.b, c.link_b, c.kind_b, time, time, c.depth, activity, held
                )
                self._open[key] = event
                (self.collisions if verdict == "collision" else self.touches).append(event)
            event.end = time
            event.max_depth = max(event.max_depth, c.depth)
        for key in [k for k in self._open if k not in seen]:
            del self._open[key]
