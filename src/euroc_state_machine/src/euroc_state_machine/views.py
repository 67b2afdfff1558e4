"""View poses of the environment scan (paper, Alg. 3), derived from the description.

Nothing here is tuned to a scene: the scene camera's pan/tilt views cover the table on a
grid seen from the mast; the TCP camera's views look straight down from a height above
the table, on a primary set (the target zones, the space behind the shoulder from the
mast, and points around the robot base within its reach) and a secondary set (the rest
of a grid over the table, reachable with the linear axes where they move). Each set is
a list of view points; the executor moves to the first feasible view of a set and moves
on when a view is unreachable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from euroc_description import robot
from euroc_description.model import build_model
from euroc_description.poses import invert_transform

TCP_VIEW_HEIGHT = 0.45  # m above the table top: the TCP cameras see about 0.5 m square
SCENE_GRID = 3  # scene-camera views per table side
TCP_GRID_SPACING = 0.4  # m between TCP views of the secondary set
ARM_COMFORT_RADIUS = (0.3, 0.7)  # m from the arm base: where top-down views are easy
SCENE_VIEW_HEIGHTS = (0.0, 0.5)  # m above the table top of the scene views' targets
CLOSE_RANGE_HEIGHT = 0.3  # m of the TCP above an object's estimate for a close look
CLOSE_RANGE_SIZE = 0.2  # m: longer objects are looked at from higher, by the excess
SURVEY_HEIGHT = 0.85  # m of the TCP above the table top for a survey view
SURVEY_RADIUS = 0.3  # m from the arm base
SURVEY_TILT = 0.5  # rad from straight down, outwards
SURVEY_DIRECTIONS = 8  # around the base (those facing the mast left out)
# m above a zone where the line of sight of a zone look passes: the column the arm stands
# in when it places there, which a tall block can shadow from the mast
ZONE_LOOK_AIM = 0.15
ZONE_LOOK_MAX_TILT = 1.2  # rad from straight down
ARM_SHADOW_WIDTH = 0.35  # m: half-width of the band behind the arm that it hides at home
# m beyond the arm base, away from the mast: the TCP view of the space behind the shoulder,
# which the upper arm hides from the mast wherever the arm stands and where the forearm
# stands in places near the base; top-down views of the ring and the zones do not look there
SHOULDER_SHADOW_VIEW = 0.35
# The arm at home (lwr_joint_1..7): straight up, as at the start; the calibration looks
# lean out from it and the state machine folds back to it.
HOME_ARM = (0.0,) * len(robot.ARM_JOINTS)
# rad of lwr_joint_4 in the calibration look: the forearm leans out by this from the
# vertical, across the mast's line of sight (the wrist 0.33 m out, everything above the
# elbow's height at home, 0.71 m above the arm base)
CALIBRATION_ELBOW = -1.0
# m above the arm base where the first view of the scan aims (the arm at home): the image
# then holds the arm from below its elbow to its top and the space the forearm leans into
# on either side, which the planner must know free before the lean
CALIBRATION_HOME_AIM = 0.9


@dataclass(frozen=True)
class PanTilt:
    pan: float
    tilt: float
    target: tuple[float, float, float]


@dataclass(frozen=True)
class TcpView:
    """The TCP above `target`, looking down (TCP z = -world z), at `height`, turned by
    `yaw` about the vertical; `tilt` (rad) then tips the view from straight down towards
    the world direction `tilt_towards` (rad about z), about the horizontal axis across it
    (a turn of `yaw` stays a turn about the line of sight)."""

    target: tuple[float, float, float]
    height: float = TCP_VIEW_HEIGHT
    yaw: float = 0.0
    tilt: float = 0.0
    tilt_towards: float = 0.0

    def tcp_pose(self) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        T = np.eye(4)
        # x = (c, s, 0), y = (s, -c, 0), z = (0, 0, -1): right-handed, z pointing down
        T[:3, :3] = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
        if self.tilt:
            # about k = (dy, -dx, 0) by +tilt: -z goes to -z cos(tilt) + d sin(tilt)
            dx, dy = math.cos(self.tilt_towards), math.sin(self.tilt_towards)
            K = np.array([[0.0, 0.0, -dx], [0.0, 0.0, -dy], [dx, dy, 0.0]])
            R = np.eye(3) + math.sin(self.tilt) * K + (1 - math.cos(self.tilt)) * K @ K
            T[:3, :3] = R @ T[:3, :3]
        T[:3, 3] = (self.target[0], self.target[1], self.target[2] + self.height)
        return T


def pan_tilt_towards(description, point) -> PanTilt:
    """The pan and tilt that point the scene RGB camera's axis at a world point."""
    model = build_model(description)
    F = model.forward()
    T_head = F["pan_tilt_base"]
    p = invert_transform(T_head) @ np.array([*point, 1.0])
    pan = math.atan2(p[1], p[0])
    tilt = math.atan2(-p[2], math.hypot(p[0], p[1]))  # positive tilt looks down
    lo, hi = robot.POSITION_LIMITS["cam_pan"]
    tlo, thi = robot.POSITION_LIMITS["cam_tilt"]
    return PanTilt(
        float(np.clip(pan, lo, hi)), float(np.clip(tilt, tlo, thi)), tuple(float(v) for v in point)
    )


def scene_views(description, grid: int = SCENE_GRID, heights=SCENE_VIEW_HEIGHTS) -> list[PanTilt]:
    """Pan/tilt views on a grid over the table at the table top, then the far row of the
    grid (seen from the mast) again at points above it: the rays of the raised views cross
    the space the arm moves through above the far side of the table (and end on the floor
    beyond), which the table-top views never cross; space never observed is not free for
    the planner. Above the near rows the table-top views' own rays already pass (each view
    costs seconds of simulated time, which the task's time limit counts)."""
    sx, sy = description.table.size
    xs = np.linspace(-sx / 2 * 0.7, sx / 2 * 0.7, grid)
    ys = np.linspace(-sy / 2 * 0.7, sy / 2 * 0.7, grid)
    targets = [(float(x), float(y)) for x in xs for y in ys]
    head = mast_head_xy(description)
    axis = -head / max(float(np.linalg.norm(head)), 1e-9)  # from the head over the centre
    along = [float((np.asarray(t) - head) @ axis) for t in targets]
    far = max(along) - 1e-6
    out = []
    for h in heights:
        for t, a in zip(targets, along, strict=True):
            if h == 0.0 or a >= far:
                out.append(pan_tilt_towards(description, (t[0], t[1], float(h))))
    return out


def mast_head_xy(description) -> np.ndarray:
    """Where the pan-tilt head of the scene cameras stands (world x, y)."""
    return np.asarray(build_model(description).forward()["pan_tilt_base"][:2, 3], dtype=float)


def away_from_the_mast(description) -> tuple[np.ndarray, float] | None:
    """The unit vector (world x, y) from the pan-tilt head through the arm base, and the
    head's distance to the base; None when the head stands above the base."""
    axis = _arm_base_xy(description) - mast_head_xy(description)
    length = float(np.linalg.norm(axis))
    return None if length < 1e-6 else (axis / length, length)


def shadowed_by_the_arm(description, views, width: float = ARM_SHADOW_WIDTH) -> list[PanTilt]:
    """The scene-camera views whose target lies in the shadow of the arm at home (the
    column above the arm base), seen from the pan-tilt head: beyond the base from the
    head, within `width` of the line head → base. Captured again once the arm stands
    elsewhere, they map what the arm hid."""
    away = away_from_the_mast(description)
    if away is None:
        return []
    axis, length = away
    head = mast_head_xy(description)
    out = []
    for v in views:
        d = np.asarray(v.target[:2]) - head
        along = float(d @ axis)
        across = abs(float(d[0] * axis[1] - d[1] * axis[0]))
        if along > length - width and across < width:
            out.append(v)
    return out


@dataclass(frozen=True)
class CalibrationLook:
    """The arm leaned out (lwr_joint_1..7) and the scene cameras' view of it."""

    arm: tuple[float, ...]
    view: PanTilt


def calibration_looks(description) -> list[CalibrationLook]:
    """The scan's calibration look, to the right of the mast's line of sight (as the mast
    looks at the arm), then to its left: the second where something stands in the first.

    The scene views' correction (euroc_vision's fitViewCorrection) puts the map where tf
    puts the robot; the arm at home stands straight up, a body of revolution about the
    vertical through its base, which leaves the turn about that vertical unseen (task 4:
    0.46 deg, 7 mm at a block 0.9 m out). With the forearm leaned out across the line of
    sight, the turn moves its points along the line of sight, where depth sees them. The
    forearm and the hand stay above the elbow's height at home (0.71 m above the arm
    base). The view aims at the wrist's column at the elbow's height: the whole forearm,
    the upper arm and the table behind them in one image."""
    model = build_model(description)
    home = model.forward(dict(zip(robot.ARM_JOINTS, HOME_ARM, strict=True)))
    T_base = home["lwr_base"]
    away = away_from_the_mast(description)
    sight = away[0] if away is not None else np.array([-1.0, 0.0])
    out = []
    for side in (1.0, -1.0):
        d_world = side * np.array([sight[1], -sight[0], 0.0])  # across the line of sight
        d = T_base[:3, :3].T @ d_world
        q1 = math.atan2(float(d[1]), float(d[0]))
        arm = (q1, 0.0, 0.0, CALIBRATION_ELBOW, 0.0, 0.0, 0.0)
        F = model.forward(dict(zip(robot.ARM_JOINTS, arm, strict=True)))
        wrist, elbow = F["lwr_link_6"][:3, 3], F["lwr_link_4"][:3, 3]
        aim = (float(wrist[0]), float(wrist[1]), float(elbow[2]))
        view = pan_tilt_towards(description, aim)
        out.append(CalibrationLook(tuple(float(v) for v in arm), view))
    return out


def calibration_home_view(description) -> PanTilt:
    """The scan's first view: the arm at home and the space of both calibration looks'
    leans (calibration_looks) around it."""
    base = build_model(description).forward()["lwr_base"][:3, 3]
    return pan_tilt_towards(description, (base[0], base[1], base[2] + CALIBRATION_HOME_AIM))


def _arm_base_xy(description) -> np.ndarray:
    return np.asarray(description.robot.pose[:2], dtype=float)


def reachable_xy(description, xy, margin: float = 0.0) -> bool:
    """Whether a top-down view above xy is within the arm's comfortable ring, moving the
    axes where the scene lets them move."""
    base = _arm_base_xy(description)
    d = np.asarray(xy, dtype=float) - base
    if not description.axes_locked:
        d = np.sign(d) * np.maximum(np.abs(d) - robot.AXIS_RANGE, 0.0)
        return bool(np.linalg.norm(d) <= ARM_COMFORT_RADIUS[1] - margin)
    r = float(np.linalg.norm(d))
    return ARM_COMFORT_RADIUS[0] + margin <= r <= ARM_COMFORT_RADIUS[1] - margin


def tcp_view_sets(description) -> tuple[list[TcpView], list[TcpView]]:
    """Primary set: the target zones, the space behind the shoulder from the mast, and a
    ring around the arm base; secondary: a grid."""
    base = _arm_base_xy(description)
    r = sum(ARM_COMFORT_RADIUS) / 2
    ring = [
        (base[0] + r * math.cos(a), base[1] + r * math.sin(a))
        for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
    ]
    zones = [tuple(z.target_position[:2]) for z in description.target_zones.values()]
    away = away_from_the_mast(description)
    shoulder = [] if away is None else [tuple(base + SHOULDER_SHADOW_VIEW * away[0])]
    # the zones first: the arm goes there with every object; then behind the shoulder
    primary = [
        TcpView((float(x), float(y), 0.0))
        for x, y in zones + shoulder + ring
        if reachable_xy(description, (x, y))
    ]
    sx, sy = description.table.size
    xs = np.arange(-sx / 2 + 0.2, sx / 2 - 0.2 + 1e-9, TCP_GRID_SPACING)
    ys = np.arange(-sy / 2 + 0.2, sy / 2 - 0.2 + 1e-9, TCP_GRID_SPACING)
    secondary = [
        TcpView((float(x), float(y), 0.0))
        for x in xs
        for y in ys
        if reachable_xy(description, (x, y))
        and all(math.dist((x, y), v.target[:2]) > 0.2 for v in primary)
    ]
    return primary, secondary


def survey_views(description) -> list[TcpView]:
    """High TCP views near the arm base, tilted outwards, towards the directions away
    from the mast first (those the mast sees least: what stands on the table shadows
    the space beyond it, and the arm, even with the axes, does not go where the map is
    unknown to look there: a tall block can hide a quadrant with an object and a zone).
    From SURVEY_HEIGHT a view covers about a metre of table; the arm alone
    reaches them from home. Those that point back at the mast are left out."""
    base = _arm_base_xy(description)
    away = away_from_the_mast(description)
    ahead = away[0] if away is not None else np.array([1.0, 0.0])
    z0 = robot.TABLE_TOP_Z
    out = []
    for k in range(SURVEY_DIRECTIONS):
        a = math.atan2(ahead[1], ahead[0]) + 2 * math.pi * k / SURVEY_DIRECTIONS
        d = np.array([math.cos(a), math.sin(a)])
        if float(d @ ahead) < -0.1:
            continue
        x, y = base + SURVEY_RADIUS * d
        out.append(
            TcpView(
                (float(x), float(y), z0),
                height=SURVEY_HEIGHT,
                yaw=a,
                tilt=SURVEY_TILT,
                tilt_towards=a,
            )
        )
    return sorted(out, key=lambda v: -float((np.array(v.target[:2]) - base) @ ahead))


def zone_look(description, zone) -> TcpView | None:
    """A TCP view of a target zone from afar: from SURVEY_HEIGHT above the point
    SURVEY_RADIUS from the arm base towards the zone (where a survey view stands, which
    the arm reaches from home), tilted so that its line of sight passes ZONE_LOOK_AIM
    above the zone's centre and then on over the table. A top-down view over a zone the
    mast cannot see puts the arm where the map is unknown; this one looks there from the
    known space near the base, and its rays map the column above the zone. None for a
    zone within SURVEY_RADIUS of the base (the top-down views see it)."""
    base = _arm_base_xy(description)
    goal = np.asarray(zone.target_position[:2], dtype=float)
    d = goal - base
    dist = float(np.linalg.norm(d))
    if dist <= SURVEY_RADIUS:
        return None
    a = math.atan2(d[1], d[0])
    x, y = base + SURVEY_RADIUS * d / dist
    z0 = robot.TABLE_TOP_Z
    aim = float(zone.target_position[2]) + ZONE_LOOK_AIM - z0
    tilt = math.atan2(dist - SURVEY_RADIUS, SURVEY_HEIGHT - aim)
    return TcpView(
        (float(x), float(y), z0),
        height=SURVEY_HEIGHT,
        yaw=a,
        tilt=min(tilt, ZONE_LOOK_MAX_TILT),
        tilt_towards=a,
    )


def tcp_camera_offset(description) -> np.ndarray:
    """Where the TCP cameras sit in the TCP frame (the middle of RGB and depth), from the
    model of the description."""
    F = build_model(description).forward()
    inv = invert_transform(F["tcp"])
    cams = [inv @ F[name] for name in ("tcp_rgb_cam", "tcp_depth_cam") if name in F]
    if not cams:
        return np.zeros(3)
    return np.mean([T[:3, 3] for T in cams], axis=0)


def close_range_views(position, size: float = 0.0, camera_offset=None) -> list[TcpView]:
    """The close look and its alternatives, in order: the TCP turned about the vertical
    (0, 180, 90, -90 degrees), then from 10 cm higher: when the arm cannot take one (no
    IK, or the map not known around it) the next may do."""
    out = []
    for extra in (0.0, 0.1):
        for yaw in (0.0, math.pi, math.pi / 2, -math.pi / 2):
            out.append(
                close_range_view(
                    position,
                    height=CLOSE_RANGE_HEIGHT + extra,
                    size=size,
                    camera_offset=camera_offset,
                    yaw=yaw,
                )
            )
    return out


def tcp_yaw(T, max_tilt: float = math.radians(30.0)) -> float | None:
    """The yaw of a TCP pose as TcpView counts it (TCP x = (cos, sin, 0)), or None when the
    TCP points further than max_tilt from straight down (no view of the same turn)."""
    R = np.asarray(T, dtype=float)[:3, :3]
    if -R[2, 2] < math.cos(max_tilt):
        return None
    return math.atan2(R[1, 0], R[0, 0])


def close_range_view(
    position,
    height: float = CLOSE_RANGE_HEIGHT,
    size: float = 0.0,
    camera_offset=None,
    yaw: float = 0.0,
) -> TcpView:
    """A view straight down onto an object's estimated position (Alg. 2, line 3): the TCP
    cameras (``camera_offset`` in the TCP frame) centred over it, higher for an object
    longer than ``CLOSE_RANGE_SIZE`` so that all of it is in the picture."""
    x, y, z = (float(v) for v in position)
    h = height + max(0.0, float(size) - CLOSE_RANGE_SIZE)
    if camera_offset is not None:
        cx, cy = float(camera_offset[0]), float(camera_offset[1])
        c, s = math.cos(yaw), math.sin(yaw)
        # TCP x = (c, s, 0), TCP y = (s, -c, 0) in world (see TcpView.tcp_pose)
        x -= cx * c + cy * s
        y -= cx * s - cy * c
    return TcpView((x, y, z), height=h, yaw=yaw)
