"""The node's parameters (config/grasping.yaml) against the core's dataclass defaults
(ROS-free): the file names every field of GraspConfig and (prefix ``place_``) PlaceConfig,
`config_from_params` builds both from it, and the file's values are the dataclass
defaults but where the node deliberately takes another value (listed here)."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import pytest

from euroc_common.params import load_defaults
from euroc_grasping.grasps import GraspConfig, config_from_params
from euroc_grasping.places import PlaceConfig

CONFIG = Path(__file__).resolve().parents[1] / "config" / "grasping.yaml"
# the node's value where it differs from the offline default: (file, dataclass)
NODE_ONLY = {"max_reach_checks": (24, 60)}
# the node's own parameters, not fields of a config dataclass
NODE_OWN = {
    "description_topic",
    "description_wait",
    "reachability_service",
    "reachability_timeout",
    "touch_margin",
    "touch_above",
}


@pytest.fixture(scope="module")
def params():
    return load_defaults(CONFIG)


def test_the_file_names_every_field_and_nothing_else(params):
    names = {f.name for f in fields(GraspConfig)}
    names |= {"place_" + f.name for f in fields(PlaceConfig)}
    assert not names & NODE_OWN
    assert sorted(params) == sorted(names | NODE_OWN)


def test_the_file_agrees_with_the_dataclass_defaults(params):
    grasp = config_from_params(GraspConfig, params)
    place = config_from_params(PlaceConfig, params, "place_")
    for cfg, default, prefix in ((grasp, GraspConfig(), ""), (place, PlaceConfig(), "place_")):
        for f in fields(cfg):
            got, want = getattr(cfg, f.name), getattr(default, f.name)
            assert type(got) is type(want), f"{prefix}{f.name}: {got!r} vs {want!r}"
            if prefix + f.name in NODE_ONLY:
                assert (got, want) == NODE_ONLY[prefix + f.name], f.name
            else:
                assert got == want, f"{prefix}{f.name}: file {got!r}, dataclass {want!r}"


def test_a_missing_field_is_named(params):
    del params["friction"]
    with pytest.raises(KeyError, match="friction"):
        config_from_params(GraspConfig, params)
