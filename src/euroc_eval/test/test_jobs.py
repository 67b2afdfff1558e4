"""The job set: keys, repeats, shards, the default scenes."""

import pytest

from euroc_eval.jobs import (
    FRAMEWORK_TASKS,
    default_scenes,
    make_jobs,
    parse_shard,
    shard,
    task_of,
)


def test_task_of():
    assert task_of("task2_v1_3") == 2
    assert task_of("task12") == 12
    assert task_of("mytask1") is None
    assert task_of("task_x") is None


def test_keys_with_and_without_repeats():
    jobs = make_jobs(["task1_v1", "task3_v1"], seeds=[0, 4])
    assert [j.key for j in jobs] == ["task1_v1_s0", "task1_v1_s4", "task3_v1_s0", "task3_v1_s4"]
    rep = make_jobs(["task1_v1"], seeds=[1], repeat=3)
    assert [j.key for j in rep] == ["task1_v1_s1_r0", "task1_v1_s1_r1", "task1_v1_s1_r2"]
    assert make_jobs(["a", "a"], seeds=[2, 2])[0].to_dict()["key"] == "a_s2"
    assert len(make_jobs(["a", "a"], seeds=[2, 2])) == 1


@pytest.mark.parametrize("kwargs", [{"scenes": []}, {"seeds": []}, {"repeat": 0}])
def test_bad_job_sets(kwargs):
    args = {"scenes": ["task1_v1"], "seeds": [0], "repeat": 1, **kwargs}
    with pytest.raises(ValueError):
        make_jobs(args["scenes"], args["seeds"], args["repeat"])


def test_shards_partition_the_jobs():
    jobs = make_jobs([f"task{t}_v{v}" for t in (1, 2, 3) for v in (1, 2)], seeds=[0, 1, 2])
    for n in (1, 2, 3, 5, 40):
        parts = [shard(jobs, i, n) for i in range(1, n + 1)]
        keys = [j.key for p in parts for j in p]
        assert sorted(keys) == sorted(j.key for j in jobs)
        assert len(set(keys)) == len(keys)
        sizes = [len(p) for p in parts]
        assert max(sizes) - min(sizes) <= 1


@pytest.mark.parametrize("text", ["", "1", "0/2", "3/2", "a/b", "1/0"])
def test_bad_shard_text(text):
    with pytest.raises(ValueError):
        parse_shard(text)


def test_parse_shard():
    assert parse_shard("2/4") == (2, 4)
    assert parse_shard(" 1 / 1 ") == (1, 1)


def test_default_scenes_are_the_framework_tasks():
    from euroc_sim.scenes import SceneLibrary

    names = SceneLibrary().names()
    scenes = default_scenes(names)
    assert scenes, "no built-in scenes found"
    assert {task_of(s) for s in scenes} == set(FRAMEWORK_TASKS)
    assert not any(s.startswith(("task5", "task6")) for s in scenes)
    assert set(scenes) == {n for n in names if task_of(n) in FRAMEWORK_TASKS}


def test_launch_args_follow_includes_that_pass_all_args(tmp_path):
    from euroc_eval.report import REPO
    from euroc_eval.run_job import launch_args

    (tmp_path / "inner.launch").write_text(
        '<launch><arg name="scene"/><arg name="sim" default="true"/>'
        '<include file="$(dirname)/outer.launch" pass_all_args="true"/></launch>'
    )
    (tmp_path / "outer.launch").write_text(
        '<launch><arg name="scene" default="a"/>'
        '<include file="$(dirname)/inner.launch" pass_all_args="true"/>'
        '<include file="$(dirname)/other.launch"><arg name="x" value="1"/></include></launch>'
    )
    (tmp_path / "other.launch").write_text('<launch><arg name="hidden"/></launch>')
    # an include that does not pass its arguments on takes none from the command line;
    # an include cycle ends
    assert launch_args(tmp_path / "outer.launch") == {"scene", "sim"}
    assert launch_args(tmp_path / "missing.launch") == set()
    for task in FRAMEWORK_TASKS:  # the harness gives every task launch file sim:=false
        assert {"scene", "sim", "seed"} <= launch_args(REPO / "launch" / f"task{task}.launch")
