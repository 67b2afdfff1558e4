"""Helpers of the simulation tests: scenes, requests, paths, TCP moves, a grasp, the log."""

from __future__ import annotations

import json
import math
import os
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from euroc_description import robot
from euroc_description.poses import pose_to_matrix
from euroc_sim.scenes import BUILTIN_SCENE_DIR, SceneLibrary

msg = pytest.importorskip("euroc_c2_msgs.msg", reason="generated messages (source env.sh)")
Configuration, Limits, StopCondition = msg.Configuration, msg.Limits, msg.StopCondition

ARM = list(robot.ARM_JOINTS)
ARM_IDX = [robot.JOINT_INDEX[j] for j in ARM]
G = robot.JOINT_INDEX[robot.GRIPPER_JOINT]
DT = 0.001


# --- helpers ------------------------------------------------------------------------------


@cache
def scene(name: str):
    return SceneLibrary().load(name)


def tmp_scene(tmp_path: Path, name: str, public: dict, base: str = "task1_v1"):
    """A variant of a built-in scene: its includes (pointing at the built-in common
    files), its internal part, and the public keys given here."""
    import yaml

    src = yaml.safe_load((BUILTIN_SCENE_DIR / f"{base}.yml").read_text())
    d = tmp_path / "scenes"
    d.mkdir(exist_ok=True)
    rel = os.path.relpath(BUILTIN_SCENE_DIR, d)
    src["includes"] = [f"{rel}/{inc}" for inc in src["includes"]]
    src["public_description"].update(public)
    (d / f"{name}.yml").write_text(yaml.safe_dump(src))
    return SceneLibrary(scene_dirs=[d]).load(name)


def cfg(q) -> Configuration:
    return Configuration(q=[float(v) for v in q])


def limits(sim, names, v_scale=1.0, acc=None):
    """Request limits: a share of the scene's velocity limits, its acceleration or acc."""
    out = []
    for n in names:
        lim = sim.limits[n]
        a = lim.acceleration if acc is None else acc
        out.append(Limits(max_velocity=v_scale * lim.velocity, max_acceleration=a))
    return out


def condition(kind, op, threshold, joint="", direction=(0.0, 0.0, 0.0)):
    c = StopCondition(condition_type=kind, condition_operator=op, threshold=threshold)
    c.joint_name = joint
    c.force_direction.x, c.force_direction.y, c.force_direction.z = direction
    return c


def run(sim, names, points, joint_limits=(), max_time=20.0, record=None):
    """Runs a path to its end (or stop); `record(sim)` is called after every step."""
    a = sim.start_path(list(names), [cfg(p) for p in points], 0.0, list(joint_limits), None)
    steps = 0
    while not a.done.is_set():
        sim.advance(1)
        if record is not None:
            record(sim)
        steps += 1
        assert steps < max_time / DT, "the path did not end"
    return a


def down(x, y, z, yaw=0.0) -> np.ndarray:
    """TCP pose in lwr_base (= world in the scenes used) with the approach axis down."""
    return pose_to_matrix([x, y, z, math.pi, 0.0, yaw])


def yaw_of(T) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def arm_q(sim) -> np.ndarray:
    return sim.world.measured()[0][ARM_IDX]


def move_tcp(sim, T, v_scale=0.5, q_start=None):
    start = sim.world.target_position[ARM_IDX] if q_start is None else q_start
    q = sim.search_ik(start, T)
    a = run(sim, ARM, [q], limits(sim, ARM, v_scale))
    assert a.stop_reason == "path finished"
    return q


def set_gripper(sim, width):
    a = run(sim, [robot.GRIPPER_JOINT], [[width]])
    assert "path finished" in a.stop_reason
    sim.advance(200)


def world_force(sim, n=100) -> np.ndarray:
    """Mean estimated external force at the TCP, rotated into world axes."""
    out = []
    for _ in range(n):
        sim.advance(1)
        f = sim.estimated_external_force()[:3]
        R = sim.world.model.forward(sim.world.measured()[0])["tcp"][:3, :3]
        out.append(R @ f)
    return np.mean(out, axis=0)


def grasp(sim, name, lift=0.10, q_start=None, high=0.0):
    """Approaches object `name` from above at its current pose (the TCP `high` above its
    origin), closes, lifts."""
    w = sim.world
    T = w.body_pose(w.objects[name].uid)
    assert T[2, 2] > 0.99, "the object does not lie flat"
    x, y, z = T[:3, 3]
    yaw = yaw_of(T)
    q_above = move_tcp(sim, down(x, y, z + 0.12, yaw), q_start=q_start)
    move_tcp(sim, down(x, y, z + high, yaw), v_scale=0.2, q_start=q_above)
    set_gripper(sim, 0.0)
    if lift:
        move_tcp(sim, down(x, y, z + high + lift, yaw), v_scale=0.2)
        sim.advance(200)
    return x, y, z, yaw


def read_log(sim) -> dict:
    path = sim.save_log()
    with open(path, encoding="utf-8") as f:
        return json.load(f)
