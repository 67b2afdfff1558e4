"""Every fixed fact of the robot, once: joints, limits, link lengths, gripper, cameras.

The robot is a KUKA LWR on two linear table axes with a Schunk PG70 parallel gripper, and
a camera mast with a pan-tilt head.  Units are SI (m, rad, s, kg, N, Nm).  Values marked
"our choice" were not published for the original challenge.
"""

from __future__ import annotations

import math

# --- joints (the interface order) -------------------------------------------------------
AXIS_JOINTS: tuple[str, ...] = ("axis_x", "axis_y")
ARM_JOINTS: tuple[str, ...] = tuple(f"lwr_joint_{i}" for i in range(1, 8))
GRIPPER_JOINT: str = "gripper"
CAMERA_JOINTS: tuple[str, ...] = ("cam_pan", "cam_tilt")
JOINT_NAMES: tuple[str, ...] = AXIS_JOINTS + ARM_JOINTS + (GRIPPER_JOINT,) + CAMERA_JOINTS
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}
N_JOINTS: int = len(JOINT_NAMES)

FINGER_JOINTS: tuple[str, ...] = ("gripper_finger_left_joint", "gripper_finger_right_joint")
FINGER_MIMIC_MULTIPLIER: float = 0.5

# --- limits -----------------------------------------------------------------------------
_ARM_POS = (2.967, 2.094, 2.967, 2.094, 2.967, 2.269, 2.967)
_ARM_VEL = (1.745, 1.745, 2.793, 2.793, 4.712, 3.665, 3.665)
_ARM_TORQUE = (176.0, 176.0, 100.0, 100.0, 100.0, 30.0, 30.0)
ARM_ACCELERATION: float = math.radians(500.0)

AXIS_RANGE: float = 0.92
AXIS_VELOCITY: float = 0.5
AXIS_ACCELERATION: float = 1.0
AXIS_FORCE: float = 1000.0  # our choice (drive force of a carriage, N)

GRIPPER_MAX_OPENING: float = 0.07
GRIPPER_VELOCITY: float = 0.2  # our choice
GRIPPER_ACCELERATION: float = 0.1
GRIPPER_MAX_FORCE: float = 200.0

CAM_PAN_RANGE: tuple[float, float] = (-3.0, 3.0)  # our choice
CAM_TILT_RANGE: tuple[float, float] = (-1.5, 1.5)  # our choice
CAM_VELOCITY: float = 1.0  # our choice
CAM_ACCELERATION: float = 2.0  # our choice
CAM_TORQUE: float = 10.0  # our choice

POSITION_LIMITS: dict[str, tuple[float, float]] = {
    **{j: (-AXIS_RANGE, AXIS_RANGE) for j in AXIS_JOINTS},
    **{j: (-v, v) for j, v in zip(ARM_JOINTS, _ARM_POS, strict=True)},
    GRIPPER_JOINT: (0.0, GRIPPER_MAX_OPENING),
    "cam_pan": CAM_PAN_RANGE,
    "cam_tilt": CAM_TILT_RANGE,
}
VELOCITY_LIMITS: dict[str, float] = {
    **{j: AXIS_VELOCITY for j in AXIS_JOINTS},
    **dict(zip(ARM_JOINTS, _ARM_VEL, strict=True)),
    GRIPPER_JOINT: GRIPPER_VELOCITY,
    **{j: CAM_VELOCITY for j in CAMERA_JOINTS},
}
ACCELERATION_LIMITS: dict[str, float] = {
    **{j: AXIS_ACCELERATION for j in AXIS_JOINTS},
    **{j: ARM_ACCELERATION for j in ARM_JOINTS},
    GRIPPER_JOINT: GRIPPER_ACCELERATION,
    **{j: CAM_ACCELERATION for j in CAMERA_JOINTS},
}
# Effort limits: Nm for revolute joints, N for the axes and the gripper (grip force).
TORQUE_LIMITS: dict[str, float] = {
    **{j: AXIS_FORCE for j in AXIS_JOINTS},
    **dict(zip(ARM_JOINTS, _ARM_TORQUE, strict=True)),
    GRIPPER_JOINT: GRIPPER_MAX_FORCE,
    **{j: CAM_TORQUE for j in CAMERA_JOINTS},
}
JOINT_TYPES: dict[str, str] = {
    **{j: "prismatic" for j in AXIS_JOINTS},
    **{j: "revolute" for j in ARM_JOINTS},
    GRIPPER_JOINT: "prismatic",
    **{j: "revolute" for j in CAMERA_JOINTS},
}

# --- KUKA LWR kinematics ----------------------------------------------------------------
# Distances along the straight arm (all joints zero = arm along lwr_base z).
LWR_BASE_TO_J1: float = 0.11
LWR_J1_TO_J2: float = 0.20
LWR_BASE_TO_J2: float = LWR_BASE_TO_J1 + LWR_J1_TO_J2  # 0.31
LWR_J2_TO_J3: float = 0.20
LWR_J3_TO_J4: float = 0.20
LWR_J4_TO_J5: float = 0.20
LWR_J5_TO_J6: float = 0.19
LWR_J6_TO_FLANGE: float = 0.08  # J6 to the lwr_link_7 frame (the flange)
# Offset of each arm joint's origin from the previous link frame, along z.
LWR_JOINT_OFFSETS: tuple[float, ...] = (
    LWR_BASE_TO_J1,
    LWR_J1_TO_J2,
    LWR_J2_TO_J3,
    LWR_J3_TO_J4,
    LWR_J4_TO_J5,
    LWR_J5_TO_J6,
    LWR_J6_TO_FLANGE,
)
# Rotation axis of each arm joint in its own frame: J1 z, J2 y, J3 z, J4 -y, J5 z, J6 y, J7 z.
LWR_JOINT_AXES: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 1.0),
    (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
    (0.0, -1.0, 0.0),
    (0.0, 0.0, 1.0),
    (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0),
)
LWR_REACH: float = LWR_BASE_TO_J2 + LWR_J2_TO_J3 + LWR_J3_TO_J4 + LWR_J4_TO_J5 + LWR_J5_TO_J6

# --- Schunk PG70 gripper (geometry in the gripper_base frame, z along the approach) -------
# Link pairs of the model, beyond parent and child, whose collision shapes overlap by
# construction and which never collide: the pair, and why. The host's referee neither
# simulates nor counts them, and the motion planner does not check them.
SELF_CONTACT_EXEMPT: dict[frozenset, str] = {
    frozenset(("lwr_link_5", "lwr_link_7")): "both enclose the spherical wrist's housing "
    "around joint 6 (the model's capsule and flange overlap by 11 mm); the real wrist turns "
    "inside it and cannot collide",
}

GRIPPER_TCP_DEFAULT: float = 0.093  # default of robot.gripper_tcp: [0, 0, 0.093, 0, 0, 0]
GRIPPER_BODY_SIZE: tuple[float, float, float] = (0.06, 0.10, 0.06)  # x, y, z; z from 0 up
FINGER_TIP_BEYOND_TCP: float = 0.02
FINGER_THICKNESS: float = 0.01  # along y, outward from the inner face
FINGER_WIDTH: float = 0.02  # along x
FINGER_LENGTH: float = GRIPPER_TCP_DEFAULT + FINGER_TIP_BEYOND_TCP - GRIPPER_BODY_SIZE[2]
FINGER_STROKE: float = GRIPPER_MAX_OPENING / 2.0  # per finger

# Grip force law (the clamping force each finger presses with, N), fitted to the original:
# a 0.05 m cube gave about 6 N at command 0.05, 40 N at 0.025 and 90 N at 0.
#   F = min(GRIPPER_MAX_FORCE, GRIP_FORCE_CONTACT + GRIP_FORCE_STIFFNESS * squeeze)
#   squeeze = max(0, width_measured - width_commanded), F = 0 without contact.
# This law gives 6, 46 and 86 N at those three points.
GRIP_FORCE_CONTACT: float = 6.0
GRIP_FORCE_STIFFNESS: float = 1600.0


def grip_force(width_measured: float, width_commanded: float, in_contact: bool = True) -> float:
    """Clamping force of the PG70 for a measured and a commanded opening (see above)."""
    if not in_contact:
        return 0.0
    squeeze = max(0.0, float(width_measured) - float(width_commanded))
    return min(GRIPPER_MAX_FORCE, GRIP_FORCE_CONTACT + GRIP_FORCE_STIFFNESS * squeeze)


# --- masses (kg), our choice ------------------------------------------------------------
AXIS_CARRIAGE_MASS: float = 10.0
LWR_BASE_MASS: float = 5.0
LWR_LINK_MASSES: tuple[float, ...] = (3.5, 3.5, 3.0, 2.7, 2.0, 2.0, 0.4)
LWR_LINK_RADII: tuple[float, ...] = (0.07, 0.07, 0.065, 0.065, 0.06, 0.055, 0.045)
LWR_BASE_RADIUS: float = 0.08
GRIPPER_MASS: float = 1.4
FINGER_MASS: float = 0.05
VIRTUAL_MASS: float = 1e-3
MAST_RADIUS: float = 0.04
MAST_MASS: float = 5.0
PAN_TILT_MASS: float = 0.5

# --- frames -----------------------------------------------------------------------------
CAMERA_NAMES: tuple[str, ...] = ("scene_rgb_cam", "scene_depth_cam", "tcp_rgb_cam", "tcp_depth_cam")
# The frame a camera's `pose` is relative to (a `relative_pose` names another camera).
CAMERA_MOUNTS: dict[str, str] = {
    "scene_rgb_cam": "cam_tilt_link",
    "scene_depth_cam": "cam_tilt_link",
    "tcp_rgb_cam": "gripper_base",
    "tcp_depth_cam": "gripper_base",
}
DEPTH_CAMERAS: tuple[str, ...] = ("scene_depth_cam", "tcp_depth_cam")
LWR_LINKS: tuple[str, ...] = tuple(f"lwr_link_{i}" for i in range(1, 8))
FINGER_LINKS: tuple[str, ...] = ("gripper_finger_left", "gripper_finger_right")
ROBOT_FRAMES: tuple[str, ...] = (
    "world",
    "axes_base",
    "axis_x_carriage",
    "axis_y_carriage",
    "lwr_base",
    *LWR_LINKS,
    "gripper_base",
    "tcp",
    "gripper_opening",
    *FINGER_LINKS,
    "mast_base",
    "pan_tilt_base",
    "cam_pan_link",
    "cam_tilt_link",
)


def optical_frame(camera: str) -> str:
    """The optical frame of a camera (z forward, x right, y down)."""
    return f"{camera}_optical"


FRAME_NAMES: tuple[str, ...] = ROBOT_FRAMES + tuple(
    f for c in CAMERA_NAMES for f in (c, optical_frame(c))
)

# --- cameras (defaults; a scene's sensors block overrides width, height, fov, rate) ------
CAMERA_WIDTH: int = 640
CAMERA_HEIGHT: int = 480
CAMERA_HFOV: float = 1.047
CAMERA_CLIP_NEAR: float = 0.03
CAMERA_CLIP_FAR: float = 10.0
CAMERA_UPDATE_RATE: float = 30.0
CAMERA_UPDATE_DIVISOR: int = 6
RGB_ENCODING: str = "rgb8"
DEPTH_ENCODING: str = "32FC1"
# Rotation from a camera frame (x forward, y left, z up) to its optical frame, as rpy.
OPTICAL_RPY: tuple[float, float, float] = (-math.pi / 2.0, 0.0, -math.pi / 2.0)

# --- world ------------------------------------------------------------------------------
TABLE_SIZE_DEFAULT: tuple[float, float] = (2.0, 2.0)
TABLE_TOP_Z: float = 0.0  # the table top in world (challenge interface: "the table top is z = 0")
TIME_LIMIT_DEFAULT: float = 600.0
GRAVITY: float = 9.8
