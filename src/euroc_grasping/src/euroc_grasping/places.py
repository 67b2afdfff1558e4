"""Place poses for a held object: on a target zone, or into the puzzle fixture.

The object is held as at the grasp (``T_obj_in_tcp`` = grasp^-1 * object pose), so the
TCP at release is ``T_world_obj_place * T_obj_in_tcp^-1``.

- Target zone: the object's origin, projected, on the zone centre; its orientation the
  held one turned about world z by a yaw (0 first, then +-45°, +-90°, ...: the first that
  is collision-free and reachable wins); its height the resting height (the lowest
  sample point of the object in that orientation on the zone's surface, z of
  ``target_position``) plus ``release_height`` (< 2 cm: the object is let go just above
  where it rests).
- Puzzle: the part's target ``puzzle_fixture.pose * relative_puzzle_part_target_poses[part]``
  (and its equivalents under the part's symmetries), raised by ``release_height``.

Each comes with a pre-place (``pre_place_height`` above, world z) and a retreat (back
along the TCP's -z by ``retreat_distance``, the way the open fingers came in).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from euroc_description.poses import invert_transform, make_transform, pose_to_matrix, rpy_to_matrix
from euroc_grasping.errors import GraspingError
from euroc_grasping.grasps import Obstacles, translation
from euroc_grasping.reach import TRIPLE_LINEAR, ask
from euroc_grasping.solid import GripperModel, ObjectSolid


@dataclass
class PlaceConfig:
    release_height: float = 0.005
    pre_place_height: float = 0.10
    retreat_distance: float = 0.10
    yaw_steps: int = 8
    max_places: int = 3
    table_clearance: float = 0.002
    # m the held object keeps from the map's cells at the pre-place (the motion planner's
    # clearance): place poses that keep it come first, the others after
    object_clearance: float = 0.015


@dataclass
class PlacePose:
    target: str
    T_place: np.ndarray
    T_pre: np.ndarray
    T_retreat: np.ndarray
    T_object: np.ndarray
    release_height: float
    yaw: float


@dataclass
class PlaceTarget:
    """Where a grasp's object is to be set down: ``candidates(grasp)`` gives its
    collision-free place poses, best first, unchecked for reachability;
    ``accepted(candidates, reach)`` keeps the first ``max_places`` reachable ones. The
    grasp planner asks once per grasp and checks all the grasps' poses in one batch."""

    planner: PlacePlanner
    candidates: Callable[[object], list[PlacePose]]

    def accepted(self, candidates, reach=None) -> list[PlacePose]:
        return self.planner.accepted(candidates, reach)


def resting_height(solid: ObjectSolid, R_world_obj) -> float:
    """Height of the object's origin above a plane it rests on, in that orientation."""
    z = solid.points @ np.asarray(R_world_obj, float)[2, :3]
    return float(-z.min())


def yaw_order(steps: int) -> list[float]:
    """0, +d, -d, +2d, -2d, ... up to pi (d = 2 pi / steps)."""
    steps = max(1, int(steps))
    d = 2 * math.pi / steps
    out = [0.0]
    for k in range(1, steps // 2 + 1):
        out.append(k * d)
        if k * d < math.pi - 1e-9:
            out.append(-k * d)
    return out[:steps]


class PlacePlanner:
    def __init__(self, cfg: PlaceConfig | None = None, gripper: GripperModel | None = None):
        self.cfg = cfg or PlaceConfig()
        self.g = gripper or GripperModel()
        if not 0 <= self.cfg.release_height < 0.02:
            raise GraspingError("release_height must be within [0, 0.02) m")

    def _pose_set(self, target, T_obj, T_obj_in_tcp, width, yaw, surface_z, obstacles):
        cfg = self.cfg
        T_place = T_obj @ invert_transform(T_obj_in_tcp)
        boxes = self.g.boxes(width)
        corners = np.vstack([b.corners() for b in boxes]) @ T_place[:3, :3].T + T_place[:3, 3]
        if corners[:, 2].min() < surface_z + cfg.table_clearance:
            return None
        if obstacles is not None and len(obstacles.centres):
            Q = (obstacles.centres - T_place[:3, 3]) @ T_place[:3, :3]
            Q = Q[np.linalg.norm(Q, axis=1) < 0.5]
            if len(Q):
                d = np.min([b.distance(Q) for b in boxes], axis=0) - obstacles.resolution / 2
                if np.any(d <= 0):
                    return None
        return PlacePose(
            target=target,
            T_place=T_place,
            T_pre=translation(z=cfg.pre_place_height) @ T_place,
            T_retreat=T_place @ translation(z=-cfg.retreat_distance),
            T_object=T_obj,
            release_height=cfg.release_height,
            yaw=yaw,
        )

    def _accept(self, pose, reach):
        if pose is None:
            return False
        return reach is None or all(
            ask(reach, [pose.T_pre, pose.T_place, pose.T_retreat], TRIPLE_LINEAR)
        )

    def accepted(self, candidates, reach=None):
        """The first ``max_places`` of candidates whose three poses reach answers yes."""
        out = []
        for pose in candidates:
            if self._accept(pose, reach):
                out.append(pose)
                if len(out) >= self.cfg.max_places:
                    break
        return out

    def zone_candidates(
        self,
        solid,
        T_obj_in_tcp,
        T_world_obj_held,
        zone_name,
        zone_position,
        width,
        obstacles: Obstacles | None = None,
        held_obstacles: Obstacles | None = None,
    ):
        """Every collision-free place pose on a target zone, in yaw order (unchecked for
        reachability); those whose object keeps clear of ``held_obstacles`` (default
        ``obstacles``) at the pre-place first."""
        out = []
        R_held = np.asarray(T_world_obj_held, float)[:3, :3]
        zx, zy, zz = (float(v) for v in zone_position)
        for yaw in yaw_order(self.cfg.yaw_steps):
            R = rpy_to_matrix(0.0, 0.0, yaw) @ R_held
            h = resting_height(solid, R)
            T_obj = make_transform(R, (zx, zy, zz + h + self.cfg.release_height))
            pose = self._pose_set(zone_name, T_obj, T_obj_in_tcp, width, yaw, zz, obstacles)
            if pose is not None:
                out.append(pose)
        return self._clear_first(
            solid, out, obstacles if held_obstacles is None else held_obstacles
        )

    def _clear_first(self, solid, poses, obstacles):
        """The place poses whose object keeps ``object_clearance`` from the map at the
        pre-place (the transport's goal) first (each group in its order): a long object over a
        zone may reach into what the map holds beside it, where the planner then finds
        every IK solution of the pre-place in collision. Only an order: with the map
        unknown around the zone none may be clear yet. The motion planner counts space
        never observed as taken: the node passes the unknown cells around the zone too."""
        if obstacles is None or not len(obstacles.centres) or not poses:
            return poses
        pts = solid.world_points(np.eye(4))[::3]
        lift = translation(z=self.cfg.pre_place_height)
        clear, rest = [], []
        for pose in poses:
            T = lift @ pose.T_object  # at the place itself it may touch (allowed box)
            ok = obstacles.gap(pts @ T[:3, :3].T + T[:3, 3]) >= self.cfg.object_clearance
            (clear if ok else rest).append(pose)
        return clear + rest

    def zone_target(
        self,
        solid,
        T_world_obj_held,
        zone_name,
        zone_position,
        obstacles=None,
        held_obstacles=None,
    ) -> PlaceTarget:
        """The target zone as a PlaceTarget for the grasp planner (``held_obstacles``: what
        the held object should keep clear of at the pre-place, as in ``zone_candidates``)."""
        return PlaceTarget(
            self,
            lambda gr: self.zone_candidates(
                solid,
                gr.T_obj_in_tcp,
                T_world_obj_held,
                zone_name,
                zone_position,
                gr.width,
                obstacles,
                held_obstacles,
            ),
        )

    def held_space(self, solid, zone_position):
        """The world box (lo, hi) the held object can take at a zone's pre-places."""
        r = float(np.max(np.linalg.norm(solid.points, axis=1)))
        c = np.asarray(zone_position, float)
        top = c[2] + self.cfg.pre_place_height + 2 * r + self.cfg.object_clearance
        pad = r + self.cfg.object_clearance
        return np.array([c[0] - pad, c[1] - pad, c[2]]), np.array([c[0] + pad, c[1] + pad, top])

    def puzzle_target(
        self, solid, part_name, fixture_pose, relative_pose, symmetries=(), obstacles=None
    ) -> PlaceTarget:
        """A puzzle part's fixture target as a PlaceTarget for the grasp planner."""
        return PlaceTarget(
            self,
            lambda gr: self.puzzle_candidates(
                solid,
                gr.T_obj_in_tcp,
                part_name,
                fixture_pose,
                relative_pose,
                gr.width,
                symmetries,
                obstacles,
            ),
        )

    def zone(
        self,
        solid,
        T_obj_in_tcp,
        T_world_obj_held,
        zone_name,
        zone_position,
        width,
        obstacles: Obstacles | None = None,
        reach=None,
    ):
        """Place poses on a target zone (see the module docstring), best first."""
        cands = self.zone_candidates(
            solid, T_obj_in_tcp, T_world_obj_held, zone_name, zone_position, width, obstacles
        )
        return self.accepted(cands, reach)

    def puzzle_candidates(
        self,
        solid,
        T_obj_in_tcp,
        part_name,
        fixture_pose,
        relative_pose,
        width,
        symmetries=(),
        obstacles: Obstacles | None = None,
    ):
        """Every collision-free place pose of a puzzle part into its fixture target (the
        target and its equivalents under the symmetries), unchecked for reachability."""
        T_target = pose_to_matrix(fixture_pose) @ pose_to_matrix(relative_pose)
        out = []
        for S in [np.eye(3), *[np.asarray(s, float) for s in symmetries]]:
            T_obj = T_target.copy()
            T_obj[:3, :3] = T_target[:3, :3] @ S
            T_obj = translation(z=self.cfg.release_height) @ T_obj
            surface = T_target[2, 3] - resting_height(solid, T_obj[:3, :3])
            pose = self._pose_set(part_name, T_obj, T_obj_in_tcp, width, 0.0, surface, obstacles)
            if pose is not None:
                out.append(pose)
        return out

    def puzzle(
        self,
        solid,
        T_obj_in_tcp,
        part_name,
        fixture_pose,
        relative_pose,
        width,
        symmetries=(),
        obstacles: Obstacles | None = None,
        reach=None,
    ):
        """Place poses of a puzzle part into its fixture target, best first."""
        cands = self.puzzle_candidates(
            solid,
            T_obj_in_tcp,
            part_name,
            fixture_pose,
            relative_pose,
            width,
            symmetries,
            obstacles,
        )
        return self.accepted(cands, reach)
