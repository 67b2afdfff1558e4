"""The node's parameters (config/motion.yaml) against the core's defaults (ROS-free): the
values the node passes to `MotionCore` and `MotionCore.reachability` are the ones their
own defaults hold for offline use."""

from __future__ import annotations

import inspect
from pathlib import Path

from euroc_common.params import load_defaults
from euroc_motion.core import REACH_TIME_PER_POSE, MotionCore

CONFIG = Path(__file__).resolve().parents[1] / "config" / "motion.yaml"
# parameter of the file: argument of MotionCore
CORE_ARGS = {
    "clearance_margin": "margin",
    "self_margin": "self_margin",
    "via_delta": "via_delta",
    "plan_delta": "plan_delta",
    "seed": "seed",
}


def test_the_file_agrees_with_the_core_defaults():
    params = load_defaults(CONFIG)
    signature = inspect.signature(MotionCore.__init__).parameters
    for name, arg in CORE_ARGS.items():
        default = signature[arg].default
        assert type(params[name]) is type(default), name
        assert params[name] == default, f"{name}: file {params[name]!r}, core {default!r}"
    assert params["reach_time_per_pose"] == REACH_TIME_PER_POSE
    assert params["planner"] == "RRTConnect"
