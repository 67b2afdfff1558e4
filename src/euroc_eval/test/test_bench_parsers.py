"""The benchmarks' command lines without running them: every module that `bench` runs by
name has a `build_parser()`, its defaults are these, and its `main` parses with it; so do
the other command lines of euroc_eval."""

import importlib

import pytest

from euroc_eval.bench import BENCHMARKS

# The options of each benchmark when none is given (`scenes` is the harness's own).
DEFAULTS = {
    "icp": {"seed": 5, "reps": 3, "keep": None, "no_write": False},
    "sim": {"scene": "task1_v1", "seconds": 20.0, "no_write": False, "baseline": None},
    "planning": {
        "queries": 8,
        "quick": False,
        "seed": 1,
        "no_execute": False,
        "no_write": False,
        "only": None,
        "no_grasps": False,
    },
    "field": {
        "scenes": list(importlib.import_module("euroc_eval.bench_field").SCENES),
        "repeat": 3,
        "no_write": False,
    },
    "grasps": {"scene": "task1_v1", "repeat": 3, "no_write": False},
    "vision": {
        "scenes": "",
        "open3d": True,
        "write": True,
        "seed": 0,
        "close_view": "camera",
        "close_range": True,
        "mount_pair": True,
        "tilt": True,
        "calibration_look": True,
        "dump": "",
        "vision_param": [],
        "calibration_errors": True,
    },
    "capture": {"scene": "task1_v1", "divisors": "6,1", "views": 4, "seed": 0, "write": True},
    "faults": {
        "scenes": list(importlib.import_module("euroc_eval.bench_faults").DEFAULT_SCENES),
        "cases": list(importlib.import_module("euroc_eval.bench_faults").CASES),
        "seed": 0,
        "jobs": 2,
        "out": None,
        "write": True,
    },
    "fuzz": {"from_log": "", "commit": "", "write": True},
}


def test_every_benchmark_has_its_defaults_here():
    assert set(DEFAULTS) == set(BENCHMARKS) - {"scenes"}


@pytest.mark.parametrize("name", sorted(DEFAULTS))
def test_defaults(name):
    module = importlib.import_module(BENCHMARKS[name])
    assert vars(module.build_parser().parse_args([])) == DEFAULTS[name]


@pytest.mark.parametrize("name", sorted(DEFAULTS))
def test_main_parses_with_build_parser(name, capsys):
    module = importlib.import_module(BENCHMARKS[name])
    with pytest.raises(SystemExit) as stop:
        module.main(["--help"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == module.build_parser().format_help()


@pytest.mark.parametrize("name", ["euroc_eval.variants", "euroc_eval.demo", "euroc_eval.scripted"])
def test_other_mains_parse_with_build_parser(name, capsys):
    module = importlib.import_module(name)
    with pytest.raises(SystemExit) as stop:
        module.main(["--help"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == module.build_parser().format_help()
