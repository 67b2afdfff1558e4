"""Grip check from the external load at the TCP and the gripper's position error.

The PG70 is position controlled: closed on nothing it reaches its command; closed on an
object it stalls at the object's width (measured opening above the command). The load:
``get_estimated_external_force`` gives the wrench the environment exerts on the TCP, in
the TCP frame; turned into world axes, a held mass m reads (0, 0, -m g). After a good grip
the mass is declared with ``set_object_load``, which removes it from the external
torques: if the object then falls, the model subtracts a weight that is no longer there
and the TCP reads about (0, 0, +m g): the load vanished.

Decisions (``classify``):
- gripper not stalled (measured - commanded <= ``stall_margin``): EMPTY, closed on nothing;
- stalled but the mass from the load below ``min_mass``: EMPTY, pinched on something fixed
  (or the object is still on the table);
- otherwise GRIPPED, with the mass = mean vertical force / g.

While GRIPPED, ``LossWatcher`` reports LOST when, for ``samples`` telemetry messages in a
row, the gripper closes past the object (measured opening below the width at the grip
minus ``close_margin``, or down to its command) or the load vanished (world z force above
``vanish_fraction`` of the declared weight, upwards).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from euroc_description import robot

EMPTY, GRIPPED, LOST = 0, 1, 2
STATE_NAMES = {EMPTY: "empty", GRIPPED: "gripped", LOST: "lost"}


@dataclass
class GripConfig:
    stall_margin: float = 0.002  # m: measured above commanded by more = stalled on something
    min_mass: float = 0.03  # kg: less load than this = nothing held
    close_margin: float = 0.004  # m: measured below the grip width by more = closed past it
    vanish_fraction: float = 0.5  # of the declared weight, upwards = the load vanished
    # of the described mass: a load below it = lifted at one end only, the rest of the object
    # still on the table (a handle held at a cube: 0.26 of 0.49 kg; clean grips read
    # within 2 % of the described mass), so it swings and drops in transport
    partial_fraction: float = 0.7
    samples: int = 5  # consecutive telemetry messages that must agree before LOST
    gravity: float = robot.GRAVITY


def world_force(force_tcp, R_world_tcp) -> np.ndarray:
    """The TCP-frame force in world axes."""
    return np.asarray(R_world_tcp, float)[:3, :3] @ np.asarray(force_tcp, float).reshape(3)


def mass_from_forces(forces_world, gravity: float = robot.GRAVITY) -> float:
    """Mass (kg) from world-axis forces at the TCP (a held mass pulls along -z)."""
    f = np.asarray(forces_world, float).reshape(-1, 3)
    if not len(f):
        return 0.0
    return float(-f[:, 2].mean() / gravity)


@dataclass
class GripVerdict:
    state: int
    mass: float
    reason: str


def classify(
    measured_opening: float,
    commanded_opening: float,
    mass: float,
    cfg: GripConfig | None = None,
    expected_mass: float = 0.0,
) -> GripVerdict:
    """``expected_mass`` (kg, 0: unknown): the object's mass from its description."""
    cfg = cfg or GripConfig()
    error = float(measured_opening) - float(commanded_opening)
    if error <= cfg.stall_margin:
        return GripVerdict(
            EMPTY,
            0.0,
            f"gripper reached its command ({measured_opening:.4f} m for {commanded_opening:.4f}"
            " m): closed on nothing",
        )
    if mass < cfg.min_mass:
        return GripVerdict(
            EMPTY,
            0.0,
            f"gripper stalled at {measured_opening:.4f} m (command {commanded_opening:.4f} m) "
            f"but the load is {mass:.3f} kg: pinched on something that is not lifted",
        )
    if expected_mass > 0 and mass < cfg.partial_fraction * expected_mass:
        return GripVerdict(
            EMPTY,
            0.0,
            f"gripper stalled at {measured_opening:.4f} m (command {commanded_opening:.4f} m) "
            f"but the load is {mass:.3f} kg of the {expected_mass:.3f} kg described: lifted "
            "at one end only, the rest still rests on something",
        )
    return GripVerdict(
        GRIPPED,
        float(mass),
        f"gripper stalled at {measured_opening:.4f} m (command {commanded_opening:.4f} m), "
        f"load {mass:.3f} kg",
    )


def tcp_force_from_torques(J_world, tau_ext, R_world_tcp) -> np.ndarray:
    """Force at the TCP (TCP frame) from the arm's external torques: J^T w = -tau."""
    w, *_ = np.linalg.lstsq(np.asarray(J_world, float).T, -np.asarray(tau_ext, float), rcond=1e-6)
    return np.asarray(R_world_tcp, float)[:3, :3].T @ w[:3]


class LossWatcher:
    """Feed telemetry-derived samples while GRIPPED; ``update`` returns a reason when lost."""

    def __init__(self, grip_width: float, mass: float, cfg: GripConfig | None = None):
        self.cfg = cfg or GripConfig()
        self.grip_width = float(grip_width)
        self.mass = float(mass)
        self.count = 0
        self.last_reason = ""

    def update(
        self, measured_opening: float, commanded_opening: float, force_world_z: float | None
    ) -> str | None:
        cfg = self.cfg
        reason = None
        if measured_opening < self.grip_width - cfg.close_margin:
            reason = (
                f"gripper closed past the object ({measured_opening:.4f} m, gripped at "
                f"{self.grip_width:.4f} m)"
            )
        elif (
            measured_opening - commanded_opening
            <= cfg.stall_margin
            < (self.grip_width - commanded_opening)
        ):
            reason = f"gripper reached its command ({measured_opening:.4f} m): nothing between"
        elif (
            force_world_z is not None
            and self.mass > 0
            and (force_world_z > cfg.vanish_fraction * self.mass * cfg.gravity)
        ):
            reason = (
                f"the load vanished (vertical force {force_world_z:+.2f} N with "
                f"{self.mass:.3f} kg declared)"
            )
        if reason is None:
            self.count = 0
            return None
        self.count += 1
        self.last_reason = reason
        return reason if self.count >= cfg.samples else None
