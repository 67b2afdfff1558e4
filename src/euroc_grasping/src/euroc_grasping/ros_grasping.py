"""ROS wiring of the grasping module (node `euroc_grasping`, script nodes/grasping).

Service ~compute_grasps (euroc_msgs/ComputeGrasps). Reachability: the motion node's
batch service (~reachability_service, euroc_msgs/CheckReachability) when it is there,
else the kinematics alone (`reach.KinematicReach`). See README.md.
"""

from __future__ import annotations

import threading
import time
import traceback
from dataclasses import dataclass

import numpy as np
import rospy
from geometry_msgs.msg import Point, Pose
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from euroc_c2_msgs.msg import Telemetry
from euroc_common.conversions import quaternion_to_matrix, voxelgrid_to_numpy
from euroc_common.params import node_params
from euroc_description import robot
from euroc_description.description import TaskDescription
from euroc_description.model import build_model
from euroc_description.poses import msg_to_matrix, to_pose_msg
from euroc_grasping.grasps import GraspConfig, GraspPlanner, config_from_params
from euroc_grasping.places import PlaceConfig, PlacePlanner
from euroc_grasping.reach import BatchReach, KinematicReach
from euroc_grasping.solid import GripperModel, ObjectSolid
from euroc_msgs.msg import DroppedGrasp, Grasp, PlacePose, VoxelGrid
from euroc_msgs.srv import ComputeGrasps, ComputeGraspsResponse

AXES_IDX = [robot.JOINT_INDEX[j] for j in robot.AXIS_JOINTS]
ARM_IDX = [robot.JOINT_INDEX[j] for j in robot.ARM_JOINTS]


def _pose(T):
    return to_pose_msg(T, Pose)


class _BadRequest(Exception):
    """A request the service answers with this error_message (and no grasps)."""


@dataclass
class _Request:
    """A checked request: the object's name and solid, its pose (world) and symmetry
    rotations, and the other poses whose map cells are its own."""

    name: str
    solid: ObjectSolid
    T_wo: np.ndarray
    syms: list
    own: list


class GraspingNode:
    def __init__(self):
        p = node_params("euroc_grasping", "grasping")  # config/grasping.yaml
        self.grasp_cfg = config_from_params(GraspConfig, p)
        self.place_cfg = config_from_params(PlaceConfig, p, "place_")
        self.reach_service = p["reachability_service"]
        self.reach_timeout = p["reachability_timeout"]
        self.touch_margin = p["touch_margin"]
        self.touch_above = p["touch_above"]
        # A request right after a scene start may come while the description is still
        # being parsed: it waits up to this long for one (then "no task description").
        self.description_wait = p["description_wait"]
        self.described = threading.Event()
        self.lock = threading.Lock()
        self.description = None
        self.model = None
        self.solids = {}
        self.voxels = None
        self.q12 = None
        rospy.Subscriber(
            p["description_topic"],
            String,
            self._on_description,
            queue_size=1,
        )
        rospy.Subscriber("/euroc_vision/voxels", VoxelGrid, self._on_voxels, queue_size=1)
        rospy.Subscriber(
            "/euroc_interface_node/telemetry", Telemetry, self._on_telemetry, queue_size=1
        )
        self.markers_pub = rospy.Publisher("~markers", MarkerArray, queue_size=1, latch=True)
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
        d, model, solids, voxels, q12 = self._state()
        try:
            r = self._check_request(req, d, solids)
            planner, places = self._planners(req, d, model)
            obstacles = None
            if voxels is not None:
                obstacles = planner.obstacles(r.solid, r.T_wo, *voxels, also=r.own)
            reach = None
            if not req.skip_reachability:
                reach, resp.reachability_source = self._reach(r, model, d, q12)
            # the target is checked once the reachability source is set: its error answer
            # names that source
            place_target = self._place_target(req.target, r, d, planner, places, voxels, obstacles)
        except _BadRequest as exc:
            resp.error_message = str(exc)
            return resp

        t0 = time.perf_counter()
        grasps, dropped = planner.plan(r.solid, r.T_wo, r.syms, obstacles, reach, place_target)
        elapsed = time.perf_counter() - t0
        resp.grasps = [_grasp_msg(r.name, g) for g in grasps]
        resp.dropped = [_dropped_msg(x) for x in dropped]
        self.markers_pub.publish(grasp_markers(resp.grasps, rospy.Time()))  # 0: the latest tf
        rospy.loginfo(
            "[grasping] %s: %d grasps, %d dropped in %.2f s (reachability: %s, %d calls, %d poses)",
            r.name,
            len(resp.grasps),
            len(resp.dropped),
            elapsed,
            resp.reachability_source,
            0 if reach is None else reach.calls,
            0 if reach is None else reach.checked,
        )
        return resp

    def _state(self):
        """(description, model, solids, voxels, q12) as last received, after waiting up to
        description_wait for a description."""
        self.described.wait(self.description_wait)
        with self.lock:
            return self.description, self.model, self.solids, self.voxels, self.q12

    @staticmethod
    def _check_request(req, d, solids) -> _Request:
        """The request's object and poses, checked in this order: a description received,
        a known object, a pose in world, the pose and symmetries readable, the pose
        finite, the own poses readable and finite. The first that fails raises
        _BadRequest with the answer's error_message."""
        if d is None:
            raise _BadRequest("no task description received yet on /euroc/description")
        name = req.object_name or req.object_pose.name
        if name not in solids:
            raise _BadRequest(f"unknown object {name!r} (known: {', '.join(sorted(solids))})")
        frame = req.object_pose.pose.header.frame_id
        if frame not in ("", "world", "/world"):
            raise _BadRequest(f"object_pose must be in world, not {frame!r}")
        try:
            T_wo = msg_to_matrix(req.object_pose.pose.pose)
            syms = [quaternion_to_matrix(q) for q in req.object_pose.discrete_symmetries]
        except Exception as exc:  # whatever makes a pose unreadable is answered
            raise _BadRequest(f"object_pose: {exc}") from exc
        if not np.all(np.isfinite(T_wo)):
            raise _BadRequest("object_pose is not finite")
        try:
            own = [msg_to_matrix(p) for p in req.own_poses]
        except Exception as exc:  # whatever makes a pose unreadable is answered
            raise _BadRequest(f"own_poses: {exc}") from exc
        if not all(np.all(np.isfinite(T)) for T in own):
            raise _BadRequest("own_poses must be finite")
        return _Request(name, solids[name], T_wo, syms, own)

    def _planners(self, req, d, model):
        """The grasp planner (the node's config, with the request's max_grasps when it
        gives one) and the place planner, for the description's gripper."""
        cfg = GraspConfig(**vars(self.grasp_cfg))
        if req.max_grasps:
            cfg.max_grasps = int(req.max_grasps)
        gripper = GripperModel.from_description(d, model)
        return GraspPlanner(cfg, gripper), PlacePlanner(self.place_cfg, gripper)

    def _reach(self, r: _Request, model, d, q12):
        """The reachability check for the request and its reachability_source: motion's
        batch service when it is there, else the kinematics alone."""
        pts = r.solid.world_points(r.T_wo)
        # The box the fingers may touch: the object, a margin around it, and the space just
        # above it that depth noise on its top face speckles with cells (a top grasp's
        # gripper body sits there).
        lo = pts.min(axis=0) - self.touch_margin
        hi = pts.max(axis=0) + self.touch_margin
        hi[2] = pts.max(axis=0)[2] + self.touch_above
        check = self._motion_reach((lo, hi))
        if check is not None:
            return BatchReach(check, takes_linear=True), f"motion:{self.reach_service}"
        return BatchReach(self._kinematic_reach(model, d, q12)), "kinematics"

    @staticmethod
    def _place_target(target, r: _Request, d, planner, places, voxels, obstacles):
        """The place target named by the request: None for none, the puzzle fixture for
        "puzzle", else a target zone; an unknown zone, or a puzzle target the description
        lacks for the object, raises _BadRequest."""
        if target == "puzzle":
            if d.puzzle_fixture is None or r.name not in d.relative_puzzle_part_target_poses:
                raise _BadRequest(f"no puzzle target for {r.name!r} in the description")
            return places.puzzle_target(
                r.solid,
                r.name,
                d.puzzle_fixture.pose,
                d.relative_puzzle_part_target_poses[r.name],
                r.syms,
                obstacles,
            )
        if not target:
            return None
        if target not in d.target_zones:
            raise _BadRequest(
                f"unknown target {target!r} (zones: "
                f"{', '.join(sorted(d.target_zones))}, or 'puzzle')"
            )
        zone = d.target_zones[target].target_position
        held = None
        if voxels is not None:
            # what the motion planner counts as taken around the zone, unknown included
            box = places.held_space(r.solid, zone)
            held = planner.obstacles(r.solid, r.T_wo, *voxels, unknown=True, within=box, also=r.own)
        return places.zone_target(r.solid, r.T_wo, target, zone, obstacles, held)


def grasp_markers(grasps, stamp, frame="world") -> MarkerArray:
    """The answer's grasps for RViz: an arrow from each pre-grasp to its grasp (the TCP's
    approach), the best first in green, the others grey and thinner; the earlier answer's
    arrows deleted."""
    out = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
    for i, g in enumerate(grasps):
        m = Marker(type=Marker.ARROW, action=Marker.ADD, id=i, ns=g.object_name)
        m.header.frame_id = frame
        m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        m.points = [g.pre_grasp.position, g.grasp.position]
        width = 0.008 if i == 0 else 0.003
        m.scale.x, m.scale.y, m.scale.z = width, 2 * width, 0.02
        m.color = ColorRGBA(0.1, 0.9, 0.2, 1.0) if i == 0 else ColorRGBA(0.6, 0.6, 0.6, 0.6)
        out.markers.append(m)
    return out


def _grasp_msg(name, g) -> Grasp:
    """The message of one grasp of object ``name``, with its place poses."""
    return Grasp(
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
        places=[_place_msg(p) for p in g.places],
    )


def _place_msg(p) -> PlacePose:
    return PlacePose(
        target=p.target,
        pre_place=_pose(p.T_pre),
        place=_pose(p.T_place),
        retreat=_pose(p.T_retreat),
        object_pose=_pose(p.T_object),
        release_height=p.release_height,
        yaw=p.yaw,
    )


def _dropped_msg(x) -> DroppedGrasp:
    """The message of one dropped candidate (its grasp pose the identity when it has none)."""
    m = DroppedGrasp(label=x.label, family=x.family, reason=x.reason, detail=x.detail)
    m.grasp = _pose(x.T_grasp if x.T_grasp is not None else np.eye(4))
    return m


def main():
    rospy.init_node("euroc_grasping")
    GraspingNode()
    rospy.loginfo("[grasping] ready")
    rospy.spin()
