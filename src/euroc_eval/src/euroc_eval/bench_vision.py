"""Vision benchmark: every object of every scene of tasks 1-5, located by euroc_vision from
scene-camera views and from close-range TCP views, against the simulator's ground truth
(evaluation-only service), beside Open3D's FPFH + RANSAC + ICP on the same clouds; and the
OctoMap of each scene against the true bodies.

    python -m euroc_eval.bench vision [--scenes task1_v1,task4_v1_1] [--no-open3d]

One ROS session (own master) runs the simulator (evaluation:=true, real_time_factor 0)
and framework.launch (which includes vision.launch); the benchmark starts each scene,
publishes its public description, drives the pan-tilt and the arm through the challenge interface
(search_ik_solution, move_along_joint_path) and calls /euroc_vision/capture and /locate.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from euroc_eval.client import ARM
from euroc_eval.report import machine, table, write_section
from euroc_eval.session import RosSession

TASKS = ("task1", "task2", "task3", "task4", "task5")
# (pan, tilt) of the scene-camera views: the table centre, the far corners, the near half.
SCENE_VIEWS = ((0.0, 0.85), (0.42, 0.68), (-0.42, 0.68), (0.3, 1.2), (-0.3, 1.2))
SM_TCP_HEIGHT = 0.3  # m, the state machine's close-range view (views.close_range_view)
TCP_DISTANCE = 0.28  # m from the TCP depth camera to the object's top (more for long ones)
# The TCP depth camera relative to the TCP, in the TCP frame (description defaults).
CAM_IN_TCP = np.array([-0.055 + 0.0, 0.02 - 0.04, 0.03 - 0.093])
DOWN = (1.0, 0.0, 0.0, 0.0)  # TCP z pointing down (x, y, z, w)
SEED7 = [0.0, 0.6, 0.0, -1.2, 0.0, 1.0, 0.0]
HOME7 = [0.0, 0.0, 0.0, -1.6, 0.0, 0.0, 0.0]
TILT = math.radians(30.0)  # the third look at the first object: the TCP tilted by this
REACHED_TOLERANCE = 0.02  # m between a view's TCP and where the measured joints put it


# --------------------------------------------------------------------------- geometry
def pose6_to_matrix(p):
    from euroc_description.poses import pose_to_matrix

    return np.asarray(pose_to_matrix(list(p)), dtype=float)


def msg_to_matrix(pose):
    from euroc_common.conversions import quaternion_to_matrix

    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(pose.orientation)
    t[:3, 3] = [pose.position.x, pose.position.y, pose.position.z]
    return t


def errors(t_est, t_true, discrete, axis):
    """Position error (mm) and orientation error (deg) modulo the shape's symmetries."""
    from euroc_common.conversions import nearest_equivalent

    _, angle = nearest_equivalent(t_est, t_true, discrete, axis)
    return float(np.linalg.norm(t_est[:3, 3] - t_true[:3, 3]) * 1000.0), math.degrees(angle)


def judge_pose(t_est, t_true, discrete, axis, t_tcp_belief=None, t_tcp_true=None):
    """pos_mm, ang_deg and, with the TCP pair, rel_pos_mm, rel_ang_deg: the estimate relative
    to the TCP in tf against the truth relative to the true TCP (what a grasp needs)."""
    out = dict(zip(("pos_mm", "ang_deg"), errors(t_est, t_true, discrete, axis), strict=True))
    if t_tcp_true is not None:
        rel_est = np.linalg.inv(t_tcp_belief) @ t_est
        rel_true = np.linalg.inv(t_tcp_true) @ t_true
        out["rel_pos_mm"], out["rel_ang_deg"] = errors(rel_est, rel_true, discrete, axis)
    return out


def _shape_sdf(shape, t_world_shape, pts):
    """Signed distance of world points to one primitive (box/cylinder/sphere)."""
    inv = np.linalg.inv(t_world_shape)
    q = pts @ inv[:3, :3].T + inv[:3, 3]
    kind = shape["type"]
    if kind == "box":
        h = np.asarray(shape["size"], dtype=float) / 2
        d = np.abs(q) - h
        return np.linalg.norm(np.maximum(d, 0), axis=1) + np.minimum(d.max(axis=1), 0)
    if kind == "cylinder":
        r, half = float(shape["radius"]), float(shape["length"]) / 2
        d = np.stack([np.linalg.norm(q[:, :2], axis=1) - r, np.abs(q[:, 2]) - half], axis=1)
        return np.linalg.norm(np.maximum(d, 0), axis=1) + np.minimum(d.max(axis=1), 0)
    return np.linalg.norm(q, axis=1) - float(shape["radius"])


def body_distance(bodies, pts):
    """Distance of world points to the nearest of the bodies [(T_world_body, shapes)]."""
    d = np.full(len(pts), np.inf)
    for t_body, shapes in bodies:
        for s in shapes:
            d = np.minimum(
                d, np.maximum(_shape_sdf(s, t_body @ pose6_to_matrix(s["pose"]), pts), 0)
            )
    return d


def sample_surface(shapes, spacing):
    """Points and outward normals on the shapes' surfaces, object frame (for Open3D)."""
    pts, nrm = [], []
    for s in shapes:
        t = pose6_to_matrix(s["pose"])
        p, n = [], []
        if s["type"] == "box":
            size = np.asarray(s["size"], dtype=float)
            for ax in range(3):
                a, b = (ax + 1) % 3, (ax + 2) % 3
                ua = np.linspace(-size[a] / 2, size[a] / 2, max(2, int(size[a] / spacing) + 1))
                ub = np.linspace(-size[b] / 2, size[b] / 2, max(2, int(size[b] / spacing) + 1))
                ga, gb = np.meshgrid(ua, ub)
                for sign in (-1.0, 1.0):
                    q = np.zeros((ga.size, 3))
                    q[:, ax] = sign * size[ax] / 2
                    q[:, a], q[:, b] = ga.ravel(), gb.ravel()
                    m = np.zeros_like(q)
                    m[:, ax] = sign
                    p.append(q)
                    n.append(m)
        elif s["type"] == "cylinder":
            r, length = float(s["radius"]), float(s["length"])
            k = max(8, int(2 * math.pi * r / spacing))
            ang = np.linspace(0, 2 * math.pi, k, endpoint=False)
            zs = np.linspace(-length / 2, length / 2, max(2, int(length / spacing) + 1))
            ga, gz = np.meshgrid(ang, zs)
            p.append(np.stack([r * np.cos(ga.ravel()), r * np.sin(ga.ravel()), gz.ravel()], 1))
            n.append(np.stack([np.cos(ga.ravel()), np.sin(ga.ravel()), 0 * gz.ravel()], 1))
            for sign in (-1.0, 1.0):
                for rr in np.arange(spacing / 2, r, spacing):
                    kk = max(4, int(2 * math.pi * rr / spacing))
                    aa = np.linspace(0, 2 * math.pi, kk, endpoint=False)
                    p.append(
                        np.stack([rr * np.cos(aa), rr * np.sin(aa), sign * length / 2 + 0 * aa], 1)
                    )
                    n.append(np.tile([0.0, 0.0, sign], (kk, 1)))
        else:
            continue
        q, m = np.concatenate(p), np.concatenate(n)
        pts.append(q @ t[:3, :3].T + t[:3, 3])
        nrm.append(m @ t[:3, :3].T)
    return np.concatenate(pts), np.concatenate(nrm)


# --------------------------------------------------------------------------- Open3D
def open3d_locate(points, shapes, viewpoint, leaf, seed):
    """Open3D's FPFH + RANSAC + point-to-plane ICP of the model onto the cluster; returns
    (T_world_obj or None, seconds)."""
    import open3d as o3d

    start = time.perf_counter()
    o3d.utility.random.seed(seed)
    scene = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if len(points) > 10:
        labels = np.asarray(scene.cluster_dbscan(eps=3 * leaf, min_points=5))
        if labels.size and labels.max() >= 0:
            biggest = np.bincount(labels[labels >= 0]).argmax()
            scene = scene.select_by_index(np.flatnonzero(labels == biggest))
    if len(scene.points) < 10:
        return None, time.perf_counter() - start
    fs = max(leaf, 0.004)
    scene_d = scene.voxel_down_sample(fs)
    scene_d.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=4 * fs, max_nn=30))
    scene_d.orient_normals_towards_camera_location(np.asarray(viewpoint, dtype=float))
    mp, mn = sample_surface(shapes, fs)
    model = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(mp))
    model.normals = o3d.utility.Vector3dVector(mn)
    param = o3d.geometry.KDTreeSearchParamHybrid(radius=5 * fs, max_nn=100)
    f_model = o3d.pipelines.registration.compute_fpfh_feature(model, param)
    f_scene = o3d.pipelines.registration.compute_fpfh_feature(scene_d, param)
    reg = o3d.pipelines.registration
    coarse = reg.registration_ransac_based_on_feature_matching(
        model,
        scene_d,
        f_model,
        f_scene,
        True,
        2 * fs,
        reg.TransformationEstimationPointToPoint(False),
        3,
        [
            reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
            reg.CorrespondenceCheckerBasedOnDistance(2 * fs),
        ],
        reg.RANSACConvergenceCriteria(100000, 0.999),
    )
    fine = reg.registration_icp(
        model, scene_d, 2 * fs, coarse.transformation, reg.TransformationEstimationPointToPlane()
    )
    return np.asarray(fine.transformation), time.perf_counter() - start


# --------------------------------------------------------------------------- the run
class Runner:
    def __init__(self, args):
        import rospy
        import tf2_ros

        from euroc_eval.client import ChallengeClient

        self.args = args
        self.rospy = rospy
        rospy.init_node("bench_vision", anonymous=True, disable_signals=True)
        self.client = ChallengeClient("bench_vision")
        self.tf = tf2_ros.Buffer(cache_time=rospy.Duration(60.0))
        self.listener = tf2_ros.TransformListener(self.tf)
        from std_msgs.msg import String

        self.desc_pub = rospy.Publisher("/euroc/description", String, latch=True, queue_size=1)
        self.cloud_msg = None
        self.motion = None  # euroc_motion's move_to_pose client, made when first needed
        self.joints_client = None  # ... and its move_to_joints client
        self.planned_last = False  # the arm stands at a view that the planner reached
        from sensor_msgs.msg import PointCloud2

        rospy.Subscriber("/euroc_vision/cloud", PointCloud2, self._on_cloud, queue_size=1)

    def _on_cloud(self, msg):
        self.cloud_msg = msg

    def srv(self, name, kind):
        self.rospy.wait_for_service(name, timeout=60.0)
        return self.rospy.ServiceProxy(name, kind)

    def world_state(self):
        import yaml

        from euroc_sim.srv import GetWorldState

        return yaml.safe_load(
            self.srv("/euroc_sim_eval/world_state", GetWorldState)().world_state_yaml
        )

    def lookup(self, parent, child, timeout=5.0, stamp=None):
        rospy = self.rospy
        when = rospy.Time(0) if stamp is None else stamp
        t = self.tf.lookup_transform(parent, child, when, rospy.Duration(timeout)).transform
        from types import SimpleNamespace

        return msg_to_matrix(SimpleNamespace(position=t.translation, orientation=t.rotation))

    def believed(self, frame, state=None):
        """A frame as the framework believes it: the description's model at the measured
        joints (what robot_state_publisher puts into tf), without a listener's lag."""
        state = state or self.world_state()
        return np.asarray(self.model.forward(state["robot"]["joints"])[frame], dtype=float)

    def wait_tf(self, timeout=60.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                self.lookup("world", "tcp_depth_cam_optical", 1.0)
                self.lookup("world", "scene_depth_cam_optical", 1.0)
                return True
            except Exception:  # noqa: BLE001 - tf not there yet
                time.sleep(0.5)
        return False

    def capture(self, sensor, update_map, clear, refit=False):
        from euroc_msgs.srv import VisionCapture

        self.cloud_msg = None
        r = self.srv("/euroc_vision/capture", VisionCapture)(
            sensor=sensor,
            frames=0,
            update_map=update_map,
            clear_previous=clear,
            timeout=0.0,
            refit_correction=refit,
        )
        return r

    def _calibration_look(self, scene, desc):
        """The state machine's first scan views (Executor._calibration_look): the scene
        camera at the calibration look, a capture with the arm at home (straight up, as at
        the start), then one with the arm leaned out across the mast's line of sight that
        refits the view correction (the turn about the arm base), the arm home again. The
        lean is a straight joint path high above the table (no planner here)."""
        from euroc_state_machine import views

        looks = views.calibration_looks(desc)
        home = views.calibration_home_view(desc)
        self.client.move(["cam_pan", "cam_tilt"], [[home.pan, home.tilt]])
        r = self.capture("scene", True, False)
        if not r.success:
            print(f"[bench vision] {scene}: capture failed: {r.error_message}", file=sys.stderr)
        for look in looks:
            self.client.move(["cam_pan", "cam_tilt"], [[look.view.pan, look.view.tilt]])
            reason = self.client.move(ARM, [list(look.arm)])
            if "finish" not in reason and reason != "":
                print(f"[bench vision] {scene}: no lean to {look.arm[0]:.2f}: {reason}")
                self.client.move(ARM, [list(views.HOME_ARM)])
                continue
            r = self.capture("scene", True, False, refit=True)
            if not r.success:
                print(f"[bench vision] {scene}: capture failed: {r.error_message}", file=sys.stderr)
            break
        self.client.move(ARM, [list(views.HOME_ARM)])

    def locate(self, name, sensor):
        from euroc_msgs.srv import LocateObject

        return self.srv("/euroc_vision/locate", LocateObject)(object_name=name, sensor=sensor)

    def colour_points(self, rgb):
        """Points of the latest published object cloud whose hue is the object's."""
        import colorsys

        from sensor_msgs import point_cloud2

        deadline = time.monotonic() + 5.0
        while self.cloud_msg is None and time.monotonic() < deadline:
            time.sleep(0.05)
        if self.cloud_msg is None:
            return np.zeros((0, 3))
        pts = np.array(
            list(point_cloud2.read_points(self.cloud_msg, ("x", "y", "z", "rgb"))), dtype=float
        )
        if pts.size == 0:
            return np.zeros((0, 3))
        packed = pts[:, 3].astype(np.float32).view(np.uint32)
        cols = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], 1) / 255.0
        h0 = colorsys.rgb_to_hsv(*[c / 255.0 for c in rgb])[0] * 360
        hue = np.array([colorsys.rgb_to_hsv(*c)[0] * 360 for c in cols])
        dh = np.abs((hue - h0 + 180) % 360 - 180)
        return pts[dh < 25, :3]

    # ------------------------------------------------------------------ one scene
    def run_scene(self, scene):
        """One scene: the scene camera's views merged and each object located in them, the
        map against the true bodies, then a close look at each object (CloseRange);
        returns (rows, maps)."""
        from std_srvs.srv import Trigger

        rows, maps = [], []
        self.planned_last = False
        desc_yaml, desc = self._start_scene(scene)
        if not self.wait_tf():
            print(f"[bench vision] {scene}: no tf", file=sys.stderr)
            self.client.stop()
            return rows, maps
        self.srv("/euroc_vision/reset", Trigger)()
        truth = self.world_state()
        calib = bool(truth.get("calibration_errors"))
        public = __import__("yaml").safe_load(desc_yaml)
        # 1. scene camera views, merged
        self._scene_views(scene, desc)
        truth, scene_rows, scan, clusters = self._scene_rows(scene, public, calib)
        rows += scene_rows
        maps.append(self._map_stats(scene, truth, public))
        # 2. close range, above each object
        close = CloseRange(self, scene, desc, public, calib, scan, clusters)
        for name in truth["objects"] if self.args.close_range else ():
            rows.append(close.look(name))
        self._home()
        self.client.stop()
        return rows, maps

    def _start_scene(self, scene):
        """Starts `scene`, builds the robot model that `believed` uses, publishes the
        description (and saves it with --dump); returns (its YAML, the TaskDescription)."""
        from std_msgs.msg import String

        from euroc_description.description import TaskDescription
        from euroc_description.model import build_model

        desc_yaml = self.client.start(scene)
        desc = TaskDescription.from_yaml(desc_yaml, scene)
        self.model = build_model(desc)
        self.desc_pub.publish(String(data=desc_yaml))
        if self.args.dump:
            Path(self.args.dump).mkdir(parents=True, exist_ok=True)
            (Path(self.args.dump) / f"{scene}.yaml").write_text(desc_yaml, encoding="utf-8")
        time.sleep(1.0)
        return desc_yaml, desc

    def _scene_capture(self, scene):
        """A scene camera capture into the map; a failure is reported and the run goes on."""
        r = self.capture("scene", True, False)
        if not r.success:
            print(f"[bench vision] {scene}: capture failed: {r.error_message}", file=sys.stderr)

    def _scene_views(self, scene, desc):
        """The scene camera's views into the map: the calibration look (unless
        --no-calibration-look), SCENE_VIEWS, then the views that the arm at home hid."""
        if self.args.calibration_look:
            self._calibration_look(scene, desc)
        for pan, tilt in SCENE_VIEWS:
            self.client.move(["cam_pan", "cam_tilt"], [[pan, tilt]])
            self._scene_capture(scene)
        self._shadowed_views(scene, desc)

    def _shadowed_views(self, scene, desc):
        """What the arm hid at home (an object right behind it, seen from the mast): the
        state machine's scan moves the arm away for its first TCP view (the one nearest
        the mast) and captures the scene views in the arm's shadow again; so here."""
        from euroc_state_machine import views

        shadowed = views.shadowed_by_the_arm(desc, views.scene_views(desc))
        if not shadowed:
            return
        head = views.mast_head_xy(desc)
        primary = views.tcp_view_sets(desc)[0]
        # The nearest one that the arm reaches (a hidden block may hold it back).
        nearest = sorted(primary, key=lambda v: math.dist(v.target[:2], head))[:3]
        if any(self._go(desc, v.tcp_pose(), list(SEED7)) is not None for v in nearest):
            for v in shadowed:
                self.client.move(["cam_pan", "cam_tilt"], [[v.pan, v.tilt]])
                self._scene_capture(scene)
            self._home()

    def _scene_rows(self, scene, public, calib):
        """Each object located in the merged scene views and judged against the truth as it
        is now (objects may have rolled since the start); returns (that truth, the rows,
        {object: the estimate or None}, {object: the centre of the cluster of its colour
        that the fit rejected})."""
        view_origin = self.lookup("world", "scene_depth_cam_optical")[:3, 3]
        truth = self.world_state()
        rows, scan, clusters = [], {}, {}
        for name, obj in truth["objects"].items():
            rows.append(
                self._evaluate(scene, "scene", name, obj, public, calib, None, None, view_origin)
            )
            scan[name] = rows[-1].pop("_t_est", None)
            cluster = rows[-1].pop("_cluster", None)
            if scan[name] is None and cluster is not None:
                clusters[name] = cluster
        return truth, rows, scan, clusters

    def _aim(self, name, t_at, by_estimate):
        """Where the close look at `name` aims: the estimate, or the truth as it is now (an
        arm held back by a hidden block may have pushed the object)."""
        if by_estimate:
            return t_at
        return pose6_to_matrix(self.world_state()["objects"][name]["pose"])

    def _map_scan(self, scene, desc, seed):
        """The state machine's primary TCP views (target zones, behind the shoulder, a ring
        around the arm base) captured into the map; returns the last arm configuration."""
        from euroc_state_machine import views

        done = 0
        for view in views.tcp_view_sets(desc)[0]:
            q = self._go(desc, view.tcp_pose(), seed)
            if q is None:
                continue
            seed = q
            time.sleep(0.3)
            done += int(self.capture("tcp", True, True).success)
        print(f"[bench vision] {scene}: {done} TCP views mapped", flush=True)
        return seed

    def _survey(self, scene, desc, name, seed):
        """The state machine's TCP scan views (euroc_state_machine.views.tcp_view_sets:
        the target zones and a ring around the arm base, then a grid over the rest of the
        table), one after the other into one TCP cloud, until `name` is found in it;
        returns (its pose in world or None, the arm configuration)."""
        from euroc_state_machine import views

        primary, secondary = views.tcp_view_sets(desc)
        fresh = True
        for i, view in enumerate(primary + secondary):
            q = self._go(desc, view.tcp_pose(), seed)
            if q is None:
                continue
            seed = q
            time.sleep(0.3)
            if not self.capture("tcp", False, fresh).success:
                continue
            fresh = False
            r = self.locate(name, "tcp")
            if r.object.status:
                print(
                    f"[bench vision] {scene} {name}: found by the TCP survey at view {i + 1} "
                    f"above {tuple(round(float(v), 2) for v in view.target[:2])}",
                    flush=True,
                )
                return msg_to_matrix(r.object.pose.pose), seed
        print(f"[bench vision] {scene} {name}: not found by the TCP survey", flush=True)
        return None, seed

    def _reach(self, desc, name, shapes, seed, t_at, by_estimate, yaw=0.0, tilt=0.0):
        """Moves the arm (and the axes if enabled) for the close look at `t_at` (the truth,
        or an estimate: `by_estimate`); returns the arm configuration or None. At the truth
        (--close-view camera): the TCP depth camera looks down at the object from
        TCP_DISTANCE. At an estimate: the state machine's close-range view
        (euroc_state_machine.views.close_range_view: the TCP cameras centred over the
        estimate of the object's origin, the TCP SM_TCP_HEIGHT above it, higher by the
        object's size beyond 0.2 m). `tilt` (rad): that view turned about the TCP's x axis
        through the point looked at."""
        look_at = t_at[:3, 3].copy()
        if by_estimate:
            from euroc_state_machine import views

            lo, hi = desc.objects[name].extents
            size = float(np.max(np.asarray(hi) - np.asarray(lo)))
            view = views.close_range_view(
                t_at[:3, 3], size=size, camera_offset=views.tcp_camera_offset(desc), yaw=yaw
            )
            t_tcp = view.tcp_pose()
        else:
            extent = max(float(np.ptp(sample_surface(shapes, 0.01)[0], axis=0).max()), 0.05)
            dist = TCP_DISTANCE + max(0.0, extent - 0.1) * 0.6
            top = t_at[2, 3] + 0.03
            cam_target = np.array([t_at[0, 3], t_at[1, 3], top + dist])
            look_at[2] = top
            c, s = math.cos(yaw), math.sin(yaw)
            r_turned = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])  # yaw 0: r_down
            t_tcp = np.eye(4)
            t_tcp[:3, :3] = r_turned
            t_tcp[:3, 3] = cam_target - r_turned @ CAM_IN_TCP
        if tilt:
            k = t_tcp[:3, 0] / np.linalg.norm(t_tcp[:3, 0])
            cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
            r_tilt = np.eye(3) + math.sin(tilt) * cross + (1 - math.cos(tilt)) * cross @ cross
            t_tcp[:3, :3] = r_tilt @ t_tcp[:3, :3]
            t_tcp[:3, 3] = look_at + r_tilt @ (t_tcp[:3, 3] - look_at)
        return self._go(desc, t_tcp, seed)

    def _go(self, desc, t_tcp, seed):
        """Moves the TCP to t_tcp (world, pointing down): the arm folds home first, the
        axes (where they move) go below the view, then the arm unfolds into the IK
        solution. There is no planner here: folding first keeps the arm out of what stands
        on the table between two views (a direct joint-space path from one view to the
        next swept through task4_v2_2's hidden block). Returns the arm configuration or
        None."""
        from geometry_msgs.msg import Point, Pose, Quaternion

        from euroc_description.poses import matrix_to_quaternion

        tcp_pos = t_tcp[:3, 3]
        self._home()
        if not desc.axes_locked:
            xy = tcp_pos[:2]
            reach = np.linalg.norm(xy)
            target = xy * max(0.0, reach - 0.45) / reach if reach > 0 else xy
            target = np.clip(target, -0.9, 0.9)
            self.client.move(["axis_x", "axis_y"], [list(target)])
            time.sleep(0.2)
        t_base = self.believed("lwr_base")
        p_base = np.linalg.inv(t_base) @ np.append(tcp_pos, 1.0)
        r_base = t_base[:3, :3].T @ t_tcp[:3, :3]
        qx, qy, qz, qw = matrix_to_quaternion(
            np.block([[r_base, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
        )
        pose = Pose(Point(*p_base[:3]), Quaternion(qx, qy, qz, qw))
        reasons = []
        for start in (
            seed,
            SEED7,
            [0.5, 0.6, 0.0, -1.2, 0.0, 1.0, 0.0],
            [-0.5, 0.6, 0.0, -1.2, 0.0, 1.0, 0.0],
        ):
            try:
                q = self.client.ik(start, pose)
            except Exception:  # noqa: BLE001 - no solution from this start
                continue
            reason = self.client.move(ARM, [q])
            if "finish" in reason or reason == "":
                # The path's end is the commanded one; where the arm stands is what the
                # measured joints say (an arm held back by what stands in its way).
                off = self._off(t_tcp)
                if off <= REACHED_TOLERANCE:
                    return q
                reason = f"path finished {off * 1000:.0f} mm from the view"
            reasons.append(reason)
            self.client.move(ARM, [HOME7])
        # What stands between home and the view (task 4's hidden blocks hold the arm back):
        # the framework's planner, around what the scene views mapped.
        q = self._planned(t_tcp, desc.axes_locked)
        if q is not None:
            return q
        reasons.append("the planner did not reach it either")
        print(f"[bench vision] the arm did not reach a view: {reasons}", flush=True)
        return None

    def _off(self, t_tcp):
        """How far (m) the TCP stands from t_tcp's position by the measured joints."""
        return float(np.linalg.norm(self.believed("tcp")[:3, 3] - t_tcp[:3, 3]))

    def _home(self):
        """The arm folds home: the way back from a planned view is planned too (a straight
        joint path from there may sweep through what the planner went around)."""
        if self.planned_last:
            import actionlib

            from euroc_msgs.msg import MoveToJointsAction, MoveToJointsGoal

            if self.joints_client is None:
                self.joints_client = actionlib.SimpleActionClient(
                    "/euroc_motion/move_to_joints", MoveToJointsAction
                )
            client = self.joints_client
            if client.wait_for_server(self.rospy.Duration(30.0)):
                client.send_goal(MoveToJointsGoal(joint_names=ARM, positions=HOME7))
                if not client.wait_for_result(self.rospy.Duration(180.0)):
                    client.cancel_goal()
            self.planned_last = False
        self.client.move(ARM, [HOME7])

    def _planned(self, t_tcp, axes_locked):
        """euroc_motion's move_to_pose to t_tcp (world); the arm configuration or None."""
        import actionlib
        from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion

        from euroc_description.poses import matrix_to_quaternion
        from euroc_msgs.msg import MoveToPoseAction, MoveToPoseGoal

        if self.motion is None:
            self.motion = actionlib.SimpleActionClient(
                "/euroc_motion/move_to_pose", MoveToPoseAction
            )
            if not self.motion.wait_for_server(self.rospy.Duration(30.0)):
                print("[bench vision] no motion node: no planned views", flush=True)
                return None
        goal = MoveToPoseGoal()
        goal.target = PoseStamped()
        goal.target.header.frame_id = "world"
        goal.target.pose = Pose(Point(*t_tcp[:3, 3]), Quaternion(*matrix_to_quaternion(t_tcp)))
        goal.group = "arm" if axes_locked else "all"
        goal.planning_time = 5.0
        self.motion.send_goal(goal)
        if not self.motion.wait_for_result(self.rospy.Duration(180.0)):
            self.motion.cancel_goal()
            print("[bench vision] planned view: no result within 180 s", flush=True)
            return None
        r = self.motion.get_result()
        off = self._off(t_tcp)
        if r is None or r.status != r.SUCCEEDED or off > REACHED_TOLERANCE:
            msg = r.message if r is not None else "no result"
            print(f"[bench vision] planned view: {msg} ({off * 1000:.0f} mm from it)", flush=True)
            return None
        print(f"[bench vision] a view reached by the planner: {r.message}", flush=True)
        self.planned_last = True
        return list(r.final_configuration[2:9])

    def _dump(
        self,
        scene,
        mode,
        name,
        viewpoint,
        t_true,
        extra,
        decision_threshold=None,
        calib=None,
        support=None,
    ):
        """The sensor's object cloud (ASCII PCD, x y z rgb) and what the estimate is judged
        against, for offline runs of the node's library (euroc_vision's locate_offline,
        python -m euroc_eval.offline_vision); decision_threshold: the node's (m); calib:
        whether the scene has calibration errors; support: the table plane [a, b, c, d] the
        node's view saw."""
        from sensor_msgs import point_cloud2

        out = Path(self.args.dump)
        out.mkdir(parents=True, exist_ok=True)
        pts, bits = [], []
        deadline = time.monotonic() + 5.0
        while self.cloud_msg is None and time.monotonic() < deadline:
            time.sleep(0.05)
        if self.cloud_msg is not None:
            pts = list(point_cloud2.read_points(self.cloud_msg, ("x", "y", "z", "rgb")))
            # The packed colour's bits (as a float they are often a NaN, whose payload
            # does not survive the text): straight from the message's bytes.
            msg = self.cloud_msg
            off = next(f.offset for f in msg.fields if f.name == "rgb")
            raw = np.frombuffer(bytes(msg.data), dtype=np.uint8).reshape(-1, msg.point_step)
            bits = raw[:, off : off + 4].copy().view("<u4").ravel()[: len(pts)]
        stem = f"{scene}__{mode}__{name}"
        with open(out / f"{stem}.pcd", "w", encoding="utf-8") as f:
            f.write("VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n")
            f.write(f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n")
            f.write(f"POINTS {len(pts)}\nDATA ascii\n")
            for (x, y, z, _), packed in zip(pts, bits, strict=True):
                f.write(f"{x:.6f} {y:.6f} {z:.6f} {int(packed)}\n")
        meta = {
            "scene": scene,
            "mode": mode,
            "object": name,
            "viewpoint": list(map(float, viewpoint)),
            "truth": np.asarray(t_true).tolist(),
            "decision_threshold": decision_threshold,
            "calib": calib,
            "support": support,
            **{k: np.asarray(v).tolist() for k, v in extra.items() if v is not None},
        }
        (out / f"{stem}.json").write_text(json.dumps(meta), encoding="utf-8")

    def _evaluate(
        self, scene, mode, name, obj, public, calib, t_tcp_belief, t_tcp_true, viewpoint, state=None
    ):
        r = self.locate(name, mode)
        if self.args.dump:
            self._dump(
                scene,
                mode,
                name,
                viewpoint,
                pose6_to_matrix(obj["pose"]),
                {"tcp_belief": t_tcp_belief, "tcp_true": t_tcp_true},
                r.inlier_threshold if not r.error_message else None,
                calib,
                list(r.table_plane) if any(r.table_plane) else None,
            )
        row = {"scene": scene, "mode": mode, "object": name, "calib": calib, "time": r.duration}
        status = {0: "not found", 1: "found", 2: "ambiguous"}.get(r.object.status, "?")
        row["status"] = status if not r.error_message else "error"
        if not r.error_message:
            row["inliers"] = r.inlier_ratio
            row["within_mm"] = r.inlier_threshold * 1000.0
        if r.message or r.error_message:
            row["message"] = r.message or r.error_message
        t_true = pose6_to_matrix(obj["pose"])
        disc = [np.array([q.x, q.y, q.z, q.w]) for q in r.object.discrete_symmetries]
        ax = r.object.continuous_symmetry_axis
        axis = np.array([ax.x, ax.y, ax.z])
        if not r.object.status and r.candidates > 0:
            c = r.cluster_centre  # where the fit rejected a cluster of the object's colour
            row["_cluster"] = np.array([c.x, c.y, c.z])
        if r.object.status:
            t_est = msg_to_matrix(r.object.pose.pose)
            row["_t_est"] = t_est
            row.update(judge_pose(t_est, t_true, disc, axis, t_tcp_belief, t_tcp_true))
        if self.args.open3d and r.object.status:
            rgb = [int(public["objects"][name]["color"][i : i + 2], 16) for i in (0, 2, 4)]
            pts = self.colour_points(rgb)
            t_o3d, secs = open3d_locate(
                pts,
                public["objects"][name]["shape"],
                viewpoint,
                0.003 if mode == "tcp" else 0.005,
                0,
            )
            row["o3d_time"] = secs
            if t_o3d is not None:
                row["o3d_pos_mm"], row["o3d_ang_deg"] = errors(t_o3d, t_true, disc, axis)
        print(
            f"[bench vision] {scene} {mode} {name}: "
            + ", ".join(
                f"{k}={v:.2f}" if isinstance(v, float) else f"{k}={v}"
                for k, v in row.items()
                if k not in ("scene", "mode", "object") and not k.startswith("_")
            ),
            flush=True,
        )
        return row

    def _map_stats(self, scene, truth, public):
        """The map against the true bodies, twice: in the world, and relative to the robot
        (the bodies moved by the planar part of believed-robot-from-true-robot: what the
        robot base's hidden calibration error makes of them for a planner that puts the
        robot where tf says). The node corrects each scene view by the believed robot (x,
        y, yaw) and the table (z, roll, pitch), so its map stands in the second frame."""
        from euroc_common.conversions import voxelgrid_to_numpy
        from euroc_msgs.msg import VoxelGrid

        msg = self.rospy.wait_for_message("/euroc_vision/voxels", VoxelGrid, timeout=20.0)
        grid, origin, res = voxelgrid_to_numpy(msg)
        bodies, hidden = true_bodies(truth, public)
        t_cam = self.lookup("world", "scene_depth_cam")
        cam = self.lookup("world", "scene_depth_cam_optical")[:3, 3]
        t_true = pose6_to_matrix(truth["robot"]["frames"]["lwr_base"])
        to_robot = planar(self.believed("lwr_base", truth) @ np.linalg.inv(t_true))
        # The view correction that would put the scene camera's points into that frame
        # (compare with the node's "view correction" in its capture log).
        c = to_robot @ pose6_to_matrix(truth["robot"]["frames"]["scene_depth_cam"])
        c = c @ np.linalg.inv(t_cam)
        print(
            f"[bench vision] {scene} the scene camera's correction into the robot frame: x y z "
            f"{' '.join(f'{v * 1000:.1f}' for v in c[:3, 3])} mm, yaw "
            f"{math.degrees(math.atan2(c[1, 0], c[0, 0])):.3f} deg",
            flush=True,
        )
        if self.args.dump:
            self._dump_map(scene, grid, origin, res, cam, to_robot, bodies, hidden)
        world = map_quality(grid, origin, res, bodies, hidden, cam, np.eye(4))
        robot = map_quality(grid, origin, res, bodies, hidden, cam, to_robot)
        for label, q in (("world", world), ("robot", robot)):
            if q["far_bins"]:
                print(f"[bench vision] {scene} far cells ({label}) near: {q['far_bins']}")
            if q["lost"]:
                print(f"[bench vision] {scene} hidden missing ({label}): {q['lost']}")
        stats = {
            "scene": scene,
            "occupied": world["occupied"],
            "far": world["far"],
            "far_pct": 100.0 * world["far"] / max(1, world["occupied"]),
            "hidden_seen": world["seen"],
            "hidden_missing": world["missing"],
            "robot_far_pct": 100.0 * robot["far"] / max(1, robot["occupied"]),
            "robot_hidden_missing": robot["missing"],
            "unknown_pct": 100.0 * float(np.mean(grid == 2)),
        }
        print(f"[bench vision] {scene} map: {stats}", flush=True)
        return stats

    def _dump_map(self, scene, grid, origin, res, cam, to_robot, bodies, hidden):
        """The map saved with what map_quality needs to judge it again (offline)."""
        bodies_json = json.dumps(
            {
                "bodies": [(t.tolist(), shapes) for t, shapes in bodies],
                "hidden": [(t.tolist(), shapes) for t, shapes in hidden],
            }
        )
        np.savez_compressed(
            Path(self.args.dump) / f"{scene}__map.npz",
            grid=grid,
            origin=origin,
            res=res,
            cam=cam,
            to_robot=to_robot,
            bodies_json=bodies_json,
        )


def true_bodies(truth, public):
    """(bodies, hidden) as (pose in world, shapes): the objects, the table top and the puzzle
    fixture, and the hidden obstacles, from the world state and the public description."""
    bodies = [(pose6_to_matrix(o["pose"]), o["shape"]) for o in truth["objects"].values()]
    size = public.get("table", {}).get("size", [2.0, 2.0])
    table_shape = {"type": "box", "size": [size[0], size[1], 0.05], "pose": [0, 0, 0, 0, 0, 0]}
    bodies.append((pose6_to_matrix([0, 0, -0.025, 0, 0, 0]), [table_shape]))
    hidden = [(pose6_to_matrix(o["pose"]), o["shape"]) for o in truth.get("obstacles", {}).values()]
    fixture = public.get("puzzle_fixture")
    if fixture:
        bodies.append((pose6_to_matrix(fixture["pose"]), fixture["shape"]))
    return bodies, hidden


class CloseRange:
    """The close looks at one scene's objects, from above (step 2 of Runner.run_scene).

    Aimed at the truth (--close-view camera) or at the scan's estimate (--close-view tcp);
    an object that the scan did not find is first searched for as the state machine's scan
    does (TCP views over the target zones, around the arm base, then over the rest of the
    table), and the close look is aimed at that estimate: the truth never aims a camera at
    an object the framework has not found. Before that survey, as the state machine does, a
    close look at the cluster of the object's colour that the scan's fit rejected
    (LocateObject's cluster_centre: the noisy scene depth of the _3 scenes spreads a
    handle's points). From one object to the next it carries the arm configuration to
    start from, whether the mount offset was paired and whether the TCP scan mapped."""

    def __init__(self, runner, scene, desc, public, calib, scan, clusters):
        self.runner = runner
        self.scene, self.desc, self.public, self.calib = scene, desc, public, calib
        self.scan, self.clusters = scan, clusters
        self.seed = list(SEED7)
        self.paired = False
        self.mapped_by_tcp = False

    def row(self, name, status, **extra):
        """The row of a close look that was not judged, with its status."""
        return {
            "scene": self.scene,
            "mode": "tcp",
            "object": name,
            "calib": self.calib,
            "status": status,
            **extra,
        }

    def look(self, name):
        """The close look at `name`: aimed, reached, captured (the first object found also
        turned and tilted for the mount offset) and judged; its row."""
        run = self.runner
        shapes = self.public["objects"][name]["shape"]
        t_at, by_estimate = self.target(name)
        if t_at is None:
            return self.row(
                name, "not found", message="not found by the scan nor by the TCP survey"
            )
        t_at, q = self.reach(name, shapes, t_at, by_estimate)
        if q is None:
            return self.row(name, "unreachable")
        self.seed = q
        time.sleep(0.3)
        r = run.capture("tcp", False, True)
        if (
            r.success
            and run.args.mount_pair
            and not self.paired
            and run.locate(name, "tcp").object.status
        ):
            again = self.pair_mount(name, shapes, t_at, by_estimate)
            if again is not None:
                r = again
        if not r.success:
            return self.row(name, "no capture")
        return self.judge(name)

    def target(self, name):
        """Where the close look at `name` aims, (pose or None, whether an estimate): the
        scan's estimate (or the truth), the rejected cluster, or the TCP survey's find."""
        run = self.runner
        t_at, by_estimate = self.scan.get(name), run.args.close_view == "tcp"
        if t_at is None and name in self.clusters:
            t_at, by_estimate = np.eye(4), True
            t_at[:3, 3] = self.clusters[name]
            print(f"[bench vision] {self.scene} {name}: a close look at the rejected cluster")
        if t_at is None:
            t_at, self.seed = run._survey(self.scene, self.desc, name, self.seed)
            by_estimate = True
        return t_at, by_estimate

    def reach(self, name, shapes, t_at, by_estimate):
        """The arm at the close view of `t_at`; returns (the aim, the arm configuration or
        None). The planner refuses what the scene views left unknown (behind the
        shoulder): the state machine's TCP scan maps it once per scene, then again."""
        run = self.runner
        t_at = run._aim(name, t_at, by_estimate)
        q = run._reach(self.desc, name, shapes, self.seed, t_at, by_estimate)
        if q is None and not self.mapped_by_tcp:
            self.mapped_by_tcp = True
            self.seed = run._map_scan(self.scene, self.desc, self.seed)
            t_at = run._aim(name, t_at, by_estimate)
            q = run._reach(self.desc, name, shapes, self.seed, t_at, by_estimate)
        return t_at, q

    def pair_mount(self, name, shapes, t_at, by_estimate):
        """The TCP cameras' mount offset: the first object found at close range once more
        with the TCP turned by half a turn, and tilted (the part of the offset along the
        look, which turns about the vertical leave unobserved) to whichever side the arm
        reaches; the node estimates the offset from the sightings and takes it out of the
        views after them. Returns the capture of the close view again, or None when the
        turned view is out of reach."""
        run, scene = self.runner, self.scene
        if run._reach(self.desc, name, shapes, self.seed, t_at, by_estimate, math.pi) is None:
            return None
        time.sleep(0.3)
        if run.capture("tcp", False, True).success:
            turned = run.locate(name, "tcp")
            self.paired = "mount offset" in turned.message
            print(f"[bench vision] {scene} {name} turned: {turned.message}", flush=True)
        for tilt in (TILT, -TILT) if run.args.tilt else ():
            if run._reach(self.desc, name, shapes, self.seed, t_at, by_estimate, 0.0, tilt):
                time.sleep(0.3)
                if run.capture("tcp", False, True).success:
                    tilted = run.locate(name, "tcp")
                    self.paired = self.paired or "mount offset" in tilted.message
                    print(f"[bench vision] {scene} {name} tilted: {tilted.message}", flush=True)
                break
        run._reach(self.desc, name, shapes, self.seed, t_at, by_estimate)
        time.sleep(0.3)
        return run.capture("tcp", False, True)

    def judge(self, name):
        """The TCP capture's estimate of `name` judged against the truth, relative to the
        TCP as tf believes it and as it truly stands."""
        run = self.runner
        state = run.world_state()
        t_tcp_true = pose6_to_matrix(state["robot"]["frames"]["tcp"])
        t_tcp_belief = run.believed("tcp", state)
        origin = run.believed("tcp_depth_cam_optical", state)[:3, 3]
        return run._evaluate(
            self.scene,
            "tcp",
            name,
            state["objects"][name],
            self.public,
            self.calib,
            t_tcp_belief,
            t_tcp_true,
            origin,
            state,
        )


def planar(t):
    """The part of a small rigid motion that a view correction by the robot takes over:
    the turn about the vertical and the horizontal shift (height, roll and pitch come
    from the table top, which stands in the world)."""
    yaw = math.atan2(t[1, 0] - t[0, 1], t[0, 0] + t[1, 1])
    out = np.eye(4)
    out[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    out[:2, 3] = t[:2, 3]
    return out


def map_quality(grid, origin, res, bodies, hidden, cam, t_move):
    """Occupied cells far from every body, and cells of the hidden obstacles' faces in view
    that the map misses, with the bodies (and the camera) moved by `t_move`.

    far: occupied cells above z = 0 more than one cell (centre distance > 1.87 cells) from
    every body. seen: points (res / 2 apart) on the faces of hidden obstacles that face the
    camera, whose cell one and a half cells towards the camera is free in the map (in view);
    missing: of those, the ones with no occupied cell within one cell."""

    def moved(items):
        return [(t_move @ t, shapes) for t, shapes in items]

    bodies, hidden = moved(bodies), moved(hidden)  # the camera (tf's) stays: the map's frame
    centres, far_mask = _far_cells(grid, origin, res, bodies + hidden)
    seen, lost, on_edge = _missing_faces(grid, origin, res, hidden, cam)
    return {
        "occupied": int(len(centres)),
        "far": int(np.sum(far_mask)),
        "far_bins": _bins(centres[far_mask]) if np.any(far_mask) else "",
        "seen": seen,
        "missing": len(lost),
        "lost": _lost_text(lost, on_edge, res),
        "lost_points": [p.tolist() for p, _ in lost],
    }


def _far_cells(grid, origin, res, bodies):
    """The centres of the map's occupied cells above z = 0, and which of them lie more than
    one cell (centre distance > 1.87 cells) from every body."""
    idx = np.argwhere(grid == 1)
    centres = origin + (idx + 0.5) * res
    centres = centres[centres[:, 2] > 0.0]
    d = body_distance(bodies, centres) if len(centres) else np.zeros(0)
    return centres, d > res * (1.0 + math.sqrt(3) / 2)


def _bins(points):
    """Where points gather: the eight fullest 0.1 m bins, as "[x, y, z]xcount; ..."."""
    cells, counts = np.unique(np.round(points, 1), axis=0, return_counts=True)
    top = np.argsort(-counts)[:8]
    return "; ".join(f"{cells[i].tolist()}x{counts[i]}" for i in top)


def _missing_faces(grid, origin, res, hidden, cam):
    """Points (res / 2 apart) on the hidden bodies' faces that face the camera: how many are
    in view (the cell one and a half cells towards the camera free), the (point, state of
    its cell) of those in view with no occupied cell within one cell, and how many of those
    lie on an edge of their body."""
    seen, lost, on_edge = 0, [], 0
    for t_body, shapes in hidden:
        pts, rays = _faces_towards(shapes, t_body, cam, res)
        for p, v in zip(pts, rays, strict=True):
            cell = np.floor((p - origin) / res).astype(int)
            front = np.floor((p + 1.5 * res * v - origin) / res).astype(int)
            if (
                np.any(cell < 0)
                or np.any(cell >= grid.shape)
                or np.any(front < 0)
                or np.any(front >= grid.shape)
            ):
                continue
            if grid[tuple(front)] != 0:
                continue  # not in view
            seen += 1
            if _occupied_near(grid, cell):
                continue
            lost.append((p, grid[tuple(cell)]))
            on_edge += _on_an_edge(p, t_body, shapes, res)
    return seen, lost, on_edge


def _faces_towards(shapes, t_body, cam, res):
    """The surface points (res / 2 apart) of a body at `t_body` whose face turns towards the
    camera, and the unit rays from them to it."""
    pts, nrm = sample_surface(shapes, res / 2)
    pts = pts @ t_body[:3, :3].T + t_body[:3, 3]
    nrm = nrm @ t_body[:3, :3].T
    ray = cam - pts
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    face = np.sum(nrm * ray, axis=1) > 0.2
    return pts[face], ray[face]


def _occupied_near(grid, cell):
    """The cell or a neighbour occupied (a surface on a cell boundary counts for both)."""
    if grid[tuple(cell)] == 1:
        return True
    lo, hi = np.maximum(cell - 1, 0), np.minimum(cell + 2, grid.shape)
    return bool(np.any(grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] == 1))


def _on_an_edge(p, t_body, shapes, res):
    """1 when `p` lies within a cell of two faces of the body's box that holds it, else 0."""
    for sh in shapes:
        if sh["type"] != "box":
            continue
        t_s = t_body @ pose6_to_matrix(sh["pose"])
        q = np.linalg.inv(t_s) @ np.append(p, 1.0)
        near = np.abs(q[:3]) > np.asarray(sh["size"], dtype=float) / 2 - res
        if np.all(np.abs(q[:3]) <= np.asarray(sh["size"]) / 2 + 1e-6):
            return int(np.sum(near) >= 2)
    return 0


def _lost_text(lost, on_edge, res):
    """The missing points summed up: the states of their cells, how many lie on an edge,
    their count by z cell and where they gather; "" when none is missing."""
    if not lost:
        return ""
    pts = np.array([p for p, _ in lost])
    states = np.array([c for _, c in lost])
    zs, zc = np.unique(np.floor(pts[:, 2] / res).astype(int), return_counts=True)
    return (
        f"free {int(np.sum(states == 0))}, unknown {int(np.sum(states == 2))}, "
        f"on an edge {on_edge}; by z cell: "
        + ", ".join(f"{z}:{c}" for z, c in zip(zs, zc, strict=True))
        + "; near (0.1 m bins): "
        + _bins(pts)
    )


def _summary(rows, mode, calib, key_pos, key_ang):
    sel = [r for r in rows if r["mode"] == mode and r["calib"] == calib]
    found = [r for r in sel if r.get("status") in ("found", "ambiguous")]
    pos = [r[key_pos] for r in found if key_pos in r]
    ang = [r[key_ang] for r in found if key_ang in r]
    times = [r["time"] for r in found if "time" in r]

    def med(v):
        return statistics.median(v) if v else float("nan")

    return [
        mode,
        "yes" if calib else "no",
        f"{len(found)}/{len(sel)}",
        med(pos),
        max(pos) if pos else float("nan"),
        med(ang),
        max(ang) if ang else float("nan"),
        med(times),
        max(times) if times else float("nan"),
    ]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", default="", help="comma-separated scenes (default: tasks 1-5)")
    parser.add_argument("--no-open3d", dest="open3d", action="store_false")
    parser.add_argument(
        "--no-write", dest="write", action="store_false", help="do not touch docs/benchmarks.md"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--close-view",
        choices=("camera", "tcp"),
        default="camera",
        help="camera: the TCP camera above the true object; tcp: the state machine's view",
    )
    parser.add_argument(
        "--no-close-range",
        dest="close_range",
        action="store_false",
        help="the scene views and the map only (diagnosis of the map)",
    )
    parser.add_argument(
        "--no-mount-pair",
        dest="mount_pair",
        action="store_false",
        help="no second look (TCP turned by half a turn) at a scene's first object",
    )
    parser.add_argument(
        "--no-tilt",
        dest="tilt",
        action="store_false",
        help="no third look (TCP tilted) at a scene's first object: the mount offset along "
        "the look stays unobserved",
    )
    parser.add_argument(
        "--no-calibration-look",
        dest="calibration_look",
        action="store_false",
        help="no calibration look first (the arm leaned out): the scene views' correction "
        "then lacks the turn about the arm base",
    )
    parser.add_argument("--dump", default="", help="save each located cloud + truth here")
    parser.add_argument(
        "--vision-param",
        action="append",
        default=[],
        help="NAME=VALUE: a private parameter of euroc_vision (e.g. scene/correct_view=false)",
    )
    parser.add_argument(
        "--no-calibration-errors",
        dest="calibration_errors",
        action="store_false",
        help="the simulator without its hidden calibration errors (diagnosis)",
    )
    return parser


def scene_names(names: str) -> list[str]:
    """The scenes of ``--scenes`` (comma-separated), by default every scene of tasks 1-5."""
    from euroc_sim.scenes import SceneLibrary

    if names:
        return [s.strip() for s in names.split(",") if s.strip()]
    return [s for s in SceneLibrary().names() if s.split("_")[0] in TASKS]


def run_scenes(runner: Runner, scenes: list[str]) -> tuple[list[dict], list[dict]]:
    """The rows (one per look at an object) and the maps of every scene; a scene that
    fails is one error row, and the next scene runs."""
    rows, maps = [], []
    for scene in scenes:
        try:
            r, m = runner.run_scene(scene)
        except Exception as exc:  # noqa: BLE001 - one scene's failure is a row, not the end
            print(f"[bench vision] {scene} failed: {exc}", file=sys.stderr)
            try:
                runner.client.stop()
            except Exception:  # noqa: BLE001
                pass
            rows.append(
                {
                    "scene": scene,
                    "mode": "scene",
                    "object": "?",
                    "calib": True,
                    "status": "error",
                }
            )
            continue
        rows += r
        maps += m
    return rows, maps


def vision_log(folder) -> tuple[str, list[str], int, int]:
    """The node's own account of its captures in the session's `folder`: its lines of
    rosout's log (the nodes' stdout is buffered and may be cut off at the end), those that
    say frames were dropped because the camera moved, the number of captures, and of those
    that failed because the camera never stood still."""
    logs = sorted(Path(folder).glob("ros_home/log/**/rosout*.log*"))
    text = "".join(p.read_text(encoding="utf-8", errors="replace") for p in logs)
    text = "\n".join(ln for ln in text.splitlines() if "euroc_vision" in ln)
    moved = [ln for ln in text.splitlines() if "the camera moved" in ln]
    captures = len(re.findall(r"capture (?:scene|tcp): \d+ points,", text))
    failed_still = sum(1 for ln in text.splitlines() if "kept moving" in ln)
    return text, moved, captures, failed_still


def vision_overrides(pairs: list[str]) -> str:
    """``NAME=VALUE`` pairs (``scene/correct_view=false``) as the YAML text of a parameter
    file: each value read as YAML (so ``false`` is a bool), names nested by ``/``."""
    tree: dict = {}
    for kv in pairs:
        name, sep, value = kv.partition("=")
        if not sep or not name:
            raise SystemExit(f"--vision-param wants NAME=VALUE, got {kv!r}")
        *path, leaf = name.strip("/").split("/")
        node = tree
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = yaml.safe_load(value)
    return yaml.safe_dump(tree)


def measure(args: argparse.Namespace, scenes: list[str]) -> tuple[list, list, tuple]:
    """Runs `scenes` in one ROS session (simulator, framework.launch and the benchmark's
    Runner): the rows and maps of `run_scenes`, and the capture counts of `vision_log`
    (captures, with frames dropped, failed)."""
    with tempfile.TemporaryDirectory(prefix="bench_vision_") as tmp, RosSession(tmp) as session:
        session.launch(
            "sim.launch",
            real_time_factor=0,
            evaluation="true",
            calibration_errors="true" if args.calibration_errors else "false",
            seed=args.seed,
            log_dir=Path(tmp) / "simlogs",
        )
        extra = {}
        if args.vision_param:  # loaded after config/vision.yaml by vision.launch
            extra["vision_overrides"] = Path(tmp) / "vision_overrides.yaml"
            extra["vision_overrides"].write_text(vision_overrides(args.vision_param), "utf-8")
        session.launch("framework.launch", seed=args.seed, **extra)
        runner = Runner(args)
        rows, maps = run_scenes(runner, scenes)
        text, moved, captures, failed_still = vision_log(tmp)
        for ln in moved:
            print(f"[bench vision] {ln.strip()}", flush=True)
        if args.dump:
            (Path(args.dump) / "vision.log").write_text(text, encoding="utf-8")
    return rows, maps, (captures, len(moved), failed_still)


HEAD = [
    "view",
    "calib. errors",
    "found",
    "pos. median mm",
    "pos. max mm",
    "ang. median °",
    "ang. max °",
    "time median s",
    "time max s",
]

MAP_HEAD = [
    "scene",
    "occupied cells",
    "far %",
    "hidden seen",
    "hidden missing",
    "far % (robot)",
    "hidden missing (robot)",
    "unknown %",
]
DETAIL_HEAD = [
    "scene",
    "view",
    "object",
    "status",
    "pos mm",
    "ang °",
    "rel. pos mm",
    "rel. ang °",
    "time s",
    "inliers",
    "within mm",
    "o3d pos mm",
    "o3d ang °",
]


def accuracy_rows(rows: list[dict], open3d: bool) -> tuple[list, list, list]:
    """The summary rows of euroc_vision's estimates (by view and calibration errors), of
    their pose relative to the TCP, and of Open3D's (empty without ``open3d``)."""
    body_rows = []
    for mode in ("scene", "tcp"):
        for calib in (False, True):
            if any(r["mode"] == mode and r["calib"] == calib for r in rows):
                body_rows.append(_summary(rows, mode, calib, "pos_mm", "ang_deg"))
    rel_rows = (
        [_summary(rows, "tcp", True, "rel_pos_mm", "rel_ang_deg")[:7]]
        if any(r["mode"] == "tcp" and r["calib"] for r in rows)
        else []
    )
    o3d_rows = []
    if open3d:
        for mode in ("scene", "tcp"):
            for calib in (False, True):
                sel = [
                    r for r in rows if r["mode"] == mode and r["calib"] == calib and "o3d_time" in r
                ]
                if sel:
                    s = _summary(
                        [
                            dict(
                                r,
                                time=r["o3d_time"],
                                status="found" if "o3d_pos_mm" in r else "not found",
                            )
                            for r in sel
                        ],
                        mode,
                        calib,
                        "o3d_pos_mm",
                        "o3d_ang_deg",
                    )
                    o3d_rows.append(s)
    return body_rows, rel_rows, o3d_rows


def detail_rows(rows: list[dict]) -> list[list]:
    """One row per estimate ("nan" where a value is missing)."""
    return [
        [
            r["scene"],
            r["mode"],
            r["object"],
            r.get("status", "?"),
            r.get("pos_mm", float("nan")),
            r.get("ang_deg", float("nan")),
            r.get("rel_pos_mm", float("nan")),
            r.get("rel_ang_deg", float("nan")),
            r.get("time", float("nan")),
            r.get("inliers", float("nan")),
            r.get("within_mm", float("nan")),
            r.get("o3d_pos_mm", float("nan")),
            r.get("o3d_ang_deg", float("nan")),
        ]
        for r in rows
    ]


def map_rows_of(maps: list[dict]) -> list[list]:
    """One row per scene's OctoMap."""
    return [
        [
            m["scene"],
            m["occupied"],
            m["far_pct"],
            m["hidden_seen"],
            m["hidden_missing"],
            m.get("robot_far_pct", float("nan")),
            m.get("robot_hidden_missing", float("nan")),
            m["unknown_pct"],
        ]
        for m in maps
    ]


def report(
    args: argparse.Namespace, scenes: list[str], wall: float, rows: list, maps: list, counts
) -> str:
    """The section's text; `counts` are the capture counts of `measure`."""
    captures, n_moved, failed_still = counts
    body_rows, rel_rows, o3d_rows = accuracy_rows(rows, args.open3d)
    detail = detail_rows(rows)
    map_rows = map_rows_of(maps)
    views = list(SCENE_VIEWS)
    close_view = (
        f"the state machine's view: the TCP cameras centred {SM_TCP_HEIGHT} m above the scan's"
        " estimate, higher by the object's size beyond 0.2 m"
        if args.close_view == "tcp"
        else f"the depth camera ~{TCP_DISTANCE} m above the true object"
    )
    body = f"""Machine: {machine()}. Scenes: {", ".join(scenes)} ({wall:.0f} s wall).
`python -m euroc_eval.bench vision [--scenes a,b]`: the simulator with evaluation:=true
(calibration errors as the scene says), five merged scene-camera views (pan, tilt) {views}
(and, with the arm moved to the state machine's first TCP view, the state machine's scene views
of what the arm hid at home),
then for each object a close-range view from the TCP cameras ({close_view})
(6 averaged depth frames); an object that the scene views did not find is first searched for
with the state machine's TCP scan views (target zones, a ring around the arm base, a grid),
and its close look is aimed at that estimate. Between two TCP views the arm folds home; a view
that the straight joint path does not reach (the measured joints put the TCP more than
{REACHED_TOLERANCE * 1000:.0f} mm from it: a hidden block held the arm back) is planned with
euroc_motion's move_to_pose around the map, after the state machine's primary TCP views were
captured into the map if the planner refused it. The first object found at close range is also
seen with the TCP turned by half a turn and tilted by {math.degrees(TILT):.0f}°, from which the node
estimates the TCP cameras' mount offset and takes it out of the later views (--no-mount-pair,
--no-tilt: not).
Errors against /euroc_sim_eval/world_state; angles modulo the symmetries that the node reports.
Time: wall seconds per locate call (the capture is not included), on the shared machine.
Captures: {captures}; with frames dropped because the camera still moved: {n_moved}; failed
because it never stood still: {failed_still}.

### euroc_vision (FPFH + SampleConsensusPrerejective + ICP)
{table(HEAD, body_rows)}

With calibration errors, the object's pose relative to the TCP (estimate relative to the TCP in tf,
truth relative to the true TCP), close range:
{table(HEAD[:7], rel_rows) if rel_rows else "(no scene with calibration errors in this run)"}

### Open3D 0.20 FPFH + RANSAC + ICP on the same clouds (baseline)
{table(HEAD, o3d_rows) if o3d_rows else "(not run)"}

### OctoMap (1 cm) after the scene views
"far" = occupied cells above z = 0 more than one cell (centre distance > 1.87 cells) from every
true body (objects, hidden obstacles, fixture, table); "hidden seen/missing" = cells on the faces
of hidden obstacles that face the scene camera with a free cell in front (in view), and of
those the ones with no occupied cell within one cell. "(robot)": the same with the true bodies
moved by the turn about the vertical and the horizontal shift of believed-robot-from-true-robot
(the robot base's hidden calibration error), the frame in which a planner that puts the robot
where tf says meets them: the node corrects each scene view by the believed robot (x, y, yaw)
and the table top (z, roll, pitch), so its map stands there where the correction was accepted.
{table(MAP_HEAD, map_rows)}

<details><summary>Every estimate</summary>

"inliers", "within mm": the node's inlier ratio of the estimate and the distance it used (the
sensor's inlier_threshold, or inlier_noise_factor times the depth noise it measured on the table
of the same views, when larger).

{table(DETAIL_HEAD, detail)}
</details>
"""
    return body


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.open3d:
        try:
            import open3d  # noqa: F401
        except ImportError:
            print("[bench vision] open3d not installed: no baseline", file=sys.stderr)
            args.open3d = False
    scenes = scene_names(args.scenes)
    started = time.monotonic()
    rows, maps, counts = measure(args, scenes)
    wall = time.monotonic() - started
    body = report(args, scenes, wall, rows, maps, counts)
    print(body)
    if args.write:
        write_section("vision", "Vision (euroc_vision)", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
