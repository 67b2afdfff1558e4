"""ROS wiring of the grasping module (node `euroc_grasping_node`, script nodes/grasping).

Service ~compute_grasps (euroc_msgs/ComputeGrasps). Reachability: the motion node's
batch service (~reachability_service, euroc_msgs/CheckReachability) when it is there,
else the kinematics alone (`reach.KinematicReach`). See README.md.
"""

from __future__ import annotations

import threading
import time
import traceback

import numpy as np
import rospy
from geometry_msgs.msg import Point, Pose
from std_msgs.msg import String

from euroc_c2_msgs.msg import Telemetry
from euroc_common.conversions import quaternion_to_matrix, voxelgrid_to_numpy
from euroc_common.params import param
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_description.poses import msg_to_matrix, to_pose_msg
from euroc_grasping.grasps import GraspConfig, GraspPlanner
from euroc_grasping.places import PlaceConfig, PlacePlanner
from euroc_grasping.reach import BatchReach, KinematicReach
from euroc_grasping.solid import GripperModel, ObjectSolid
from euroc_msgs.msg import DroppedGrasp, Grasp, PlacePose, VoxelGrid
from euroc_msgs.srv import ComputeGrasps, ComputeGraspsResponse

AXES_IDX = [robot.JOINT_INDEX[j] for j in robot.AXIS_JOINTS]
ARM_IDX = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]


def _pose(T):
    return to_pose_msg(T, Pose)


def _config_from_params(cls, prefix):
    """A config dataclass with each field read from ``<prefix><field>`` as its default's type."""
    cfg = cls()
    for name, default in vars(cls()).items():
        setattr(cfg, name, param(f"{prefix}{name}", default))
    return cfg


class GraspingNode:
    def __init__(self):
        self.grasp_cfg = _config_from_params(GraspConfig, "~")
        self.place_cfg = _config_from_params(PlaceConfig, "~place_")
        self.reach_service = param("~reachability_service", "/euroc_motion_node/check_reachability")
        self.reach_timeout = param("~reachability_timeout", 0.5)
        self.touch_margin = param("~touch_margin", 0.02)
        self.touch_above = param("~touch_above", 0.06)
        # A request right after a scene start may come while the description is still
        # being parsed: it waits up to this long for one (then "no task description").
        self.description_wait = param("~description_wait", 10.0)
        self.described = threading.Event()
        self.lock = threading.Lock()
        self.description = None
        self.model = None
        self.solids = {}
        self.voxels = None
        self.q12 = None
        rospy.Subscriber(
            param("~description_topic", "/euroc/description"),
            String,
            self._on_description,
            queue_size=1,
        )
        rospy.Subscriber("/euroc_vision/voxels", VoxelGrid, self._on_voxels, queue_size=1)
        rospy.Subscriber(
            "/euroc_interface_node/telemetry", Telemetry, self._on_telemetry, queue_size=1
        )
        self.server = rospy.Service("~compute_grasps", ComputeGrasps, self._serve)

    # ------------------------------------------------------------------ callbacks
    def _on_description(self, msg):
        try:
            d = TaskDescription.from_yaml(msg.data, source="/euroc/description")
            model = build_model(d)
            spacing = self.grasp_cfg.point_spacing
            solids = {n: ObjectSolid.from_description(o, spacing) for n, o in d.objects.items()}
        except Exception as exc:  # noqa: BLE001 - a bad description must not end the node
            rospy.logerr("[grasping] description not usable: %s", exc)
            return
        with self.lock:
            self.description, self.model, self.solids = d, model, solids
        self.described.set()

    def _on_voxels(self, msg):
        try:
            grid = voxelgrid_to_numpy(msg)
        except ValueError as exc:
            rospy.logwarn_throttle(10.0, f"[grasping] voxel grid ignored: {exc}")
            return
        with self.lock:
            self.voxels = grid

    def _on_telemetry(self, msg):
        if len(msg.measured.position) == robot.N_JOINTS:
            with self.lock:
                self.q12 = np.asarray(msg.measured.position, float)

    # ------------------------------------------------------------------ reachability
    def _motion_reach(self, touch_box):
        """A batch checker through motion's service (one call for many poses, answers
        ``(reachable, q9 or None)``), or None when the service is absent."""
        try:
            rospy.wait_for_service(self.reach_service, timeout=self.reach_timeout)
            from euroc_msgs.srv import CheckReachability
        except (rospy.ROSException, ImportError):
            return None
        proxy = rospy.ServiceProxy(self.reach_service, CheckReachability)
        lo, hi = touch_box

        def check(poses, linear=()):
            req_poses = [_pose(T) for T in poses]
            try:
                r = proxy(
                    poses=req_poses,
                    group="all",
                    seed=[],
                    allowed_touch_min=Point(*lo),
                    allowed_touch_max=Point(*hi),
                    linear=[bool(x) for x in linear],
                )
            except rospy.ServiceException as exc:
                rospy.logwarn_throttle(5.0, f"[grasping] reachability call failed: {exc}")
                return [False] * len(poses)
            if r.error_message or len(r.reachable) != len(poses):
                rospy.logwarn_throttle(5.0, f"[grasping] reachability: {r.error_message}")
                return [False] * len(poses)
            q = np.asarray(r.solutions, float)
            q = q.reshape(len(poses), 9) if q.size == 9 * len(poses) else None
            reasons = list(r.reasons) if len(r.reasons) == len(poses) else [""] * len(poses)
            return [
                (bool(x), q[i] if (x and q is not None) else None, reasons[i])
                for i, x in enumerate(r.reachable)
            ]

        return check

    def _kinematic_reach(self, model, d, q12):
        axes = (0.0, 0.0) if q12 is None else tuple(q12[AXES_IDX])
        kin = KinematicReach(model, axes=axes, axes_locked=d.axes_locked)
        seed = None if q12 is None else q12[ARM_IDX]

        def check(poses):
            out, s = [], seed
            for T in poses:
                ok, q = kin.check_one(T, s)
                out.append((ok, q))
                if ok:
                    s = q[2:]
            return out

        return check

    # ------------------------------------------------------------------ the service
    def _serve(self, req):
        try:
            return self._compute(req)
        except Exception:  # noqa: BLE001 - the node must answer, whatever went wrong inside
            rospy.logerr("[grasping] compute_grasps failed:\n%s", traceback.format_exc())
            return ComputeGraspsResponse(error_message="internal error (see the node's log)")

    def _compute(self, req):
        resp = ComputeGraspsResponse(reachability_source="none")
        self.described.wait(self.description_wait)
        with self.lock:
            d, model, solids, voxels, q12 = (
                self.description,
                self.model,
                self.solids,
                self.voxels,
                self.q12,
            )
        if d is None:
            resp.error_message = "no task description received yet on /euroc/description"
            return resp
        name = req.object_name or req.object_pose.name
        if name not in solids:
            resp.error_message = f"unknown object {name!r} (known: {', '.join(sorted(solids))})"
            return resp
        frame = req.object_pose.pose.header.frame_id
        if frame not in ("", "world", "/world"):
            resp.error_message = f"object_pose must be in world, not {frame!r}"
            return resp
        try:
            T_wo = msg_to_matrix(req.object_pose.pose.pose)
            syms = [quaternion_to_matrix(q) for q in req.object_pose.discrete_symmetries]
        except Exception as exc:  # noqa: BLE001 - a malformed pose is answered, not raised
            resp.error_message = f"object_pose: {exc}"
            return resp
        if not np.all(np.isfinite(T_wo)):
            resp.error_message = "object_pose is not finite"
            return resp
        try:
            own = [msg_to_matrix(p) for p in req.own_poses]
        except Exception as exc:  # noqa: BLE001 - a malformed pose is answered, not raised
            resp.error_message = f"own_poses: {exc}"
            return resp
        if not all(np.all(np.isfinite(T)) for T in own):
            resp.error_message = "own_poses must be finite"
            return resp
        solid = solids[name]
        cfg = GraspConfig(**vars(self.grasp_cfg))
        if req.max_grasps:
            cfg.max_grasps = int(req.max_grasps)
        gripper = GripperModel.from_description(d, model)
        planner = GraspPlanner(cfg, gripper)
        places = PlacePlanner(self.place_cfg, gripper)
        obstacles = None
        if voxels is not None:
            obstacles = planner.obstacles(solid, T_wo, *voxels, also=own)

        pts = solid.world_points(T_wo)
        # The box the fingers may touch: the object, a margin around it, and the space just
        # above it that depth noise on its top face speckles with cells (a top grasp's
        # gripper body sits there).
        lo = pts.min(axis=0) - self.touch_margin
        hi = pts.max(axis=0) + self.touch_margin
        hi[2] = pts.max(axis=0)[2] + self.touch_above
        touch = (lo, hi)
        reach = None
        if not req.skip_reachability:
            reach = self._motion_reach(touch)
            if reach is not None:
                resp.reachability_source = f"motion:{self.reach_service}"
                reach = BatchReach(reach, takes_linear=True)
            else:
                reach = BatchReach(self._kinematic_reach(model, d, q12))
                resp.reachability_source = "kinematics"

        place_target = None
        target = req.target
        if target == "puzzle":
            if d.puzzle_fixture is None or name not in d.relative_puzzle_part_target_poses:
                resp.error_message = f"no puzzle target for {name!r} in the description"
                return resp
            place_target = places.puzzle_target(
                solid,
                name,
                d.puzzle_fixture.pose,
                d.relative_puzzle_part_target_poses[name],
                syms,
                obstacles,
            )
        elif target:
            if target not in d.target_zones:
                resp.error_message = (
                    f"unknown target {target!r} (zones: "
                    f"{', '.join(sorted(d.target_zones))}, or 'puzzle')"
                )
                return resp
            zone = d.target_zones[target].target_position
            held = None
            if voxels is not None:
                # what the motion planner counts as taken around the zone, unknown included
                box = places.held_space(solid, zone)
                held = planner.obstacles(solid, T_wo, *voxels, unknown=True, within=box, also=own)
            place_target = places.zone_target(solid, T_wo, target, zone, obstacles, held)

        t0 = time.perf_counter()
        grasps, dropped = planner.plan(solid, T_wo, syms, obstacles, reach, place_target)
        elapsed = time.perf_counter() - t0
        for g in grasps:
            m = Grasp(
                object_name=name,
                label=g.label,
                family=g.family,
                pre_grasp=_pose(g.T_pre),
                grasp=_pose(g.T_grasp),
                retreat=_pose(g.T_retreat),
                object_in_tcp=_pose(g.T_obj_in_tcp),
                object_width=g.width,
                open_width=g.open_width,
                close_width=g.close_width,
                grip_force=g.grip_force,
                score=g.score,
                com_distance=g.com_distance,
                approach_angle=g.approach_angle,
                clearance=g.clearance,
                reachability_checked=bool(g.reachable),
                pre_grasp_configuration=[] if g.q_pre is None else [float(v) for v in g.q_pre],
                grasp_configuration=[] if g.q_grasp is None else [float(v) for v in g.q_grasp],
            )
            for p in g.places:
                m.places.append(
                    PlacePose(
                        target=p.target,
                        pre_place=_pose(p.T_pre),
                        place=_pose(p.T_place),
                        retreat=_pose(p.T_retreat),
                        object_pose=_pose(p.T_object),
                        release_height=p.release_height,
                        yaw=p.yaw,
                    )
                )
            resp.grasps.append(m)
        for x in dropped:
            m = DroppedGrasp(label=x.label, family=x.family, reason=x.reason, detail=x.detail)
            m.grasp = _pose(x.T_grasp if x.T_grasp is not None else np.eye(4))
            resp.dropped.append(m)
        rospy.loginfo(
            "[grasping] %s: %d grasps, %d dropped in %.2f s (reachability: %s, %d calls, %d poses)",
            name,
            len(resp.grasps),
            len(resp.dropped),
            elapsed,
            resp.reachability_source,
            0 if reach is None else reach.calls,
            0 if reach is None else reach.checked,
        )
        return resp


def main():
    rospy.init_node("euroc_grasping_node")
    GraspingNode()
    rospy.loginfo("[grasping] ready")
    rospy.spin()
