"""The suite without ROS: its job list, the refusal of a changed tree (in a temporary git
repository), the shards' combination and its refusals, publishing that replaces."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from euroc_eval import harness, suite
from euroc_eval import results as res
from euroc_eval.jobs import make_jobs, shard

BUILT_IN = [
    "task1_v1",
    "task1_v2",
    "task1_v3",
    *(f"task2_v{v}_{k}" for v in (1, 2, 3) for k in (1, 2, 3)),
    "task3_v1",
    "task3_v2",
    "task3_v3",
    *(f"task4_v{v}_{k}" for v in (1, 2, 3) for k in (1, 2, 3)),
]


def test_the_suite_is_these_forty_runs():
    from euroc_sim.scenes import SceneLibrary

    names = SceneLibrary().names()
    assert any(n.startswith(("task5", "task6")) for n in names)  # left out below
    keys = [j.key for j in suite.suite_jobs(names)]
    expected = [f"{s}_s0" for s in sorted(BUILT_IN)]
    expected += [
        f"{s}_s{seed}"
        for s in ("task1_v1", "task2_v1_1", "task2_v3_3", "task3_v1", "task4_v1_1", "task4_v3_3")
        for seed in (1, 2)
    ]
    expected += [
        "task1_v1_var5_s0",
        "task2_v2_1_var5_s0",
        "task3_v1_var5_s0",
        "task4_v1_1_var5_s0",
    ]
    assert keys == expected and len(keys) == 40 == len(set(keys))
    # the shards of the suite are disjoint and together the whole suite
    jobs = suite.suite_jobs(names)
    parts = [j.key for i in (1, 2, 3) for j in shard(jobs, i, 3)]
    assert sorted(parts) == sorted(keys)


def test_the_variants_are_written_the_same_each_time(tmp_path):
    from euroc_sim.scenes import SceneLibrary

    first = suite.write_variants(tmp_path / "a")
    again = suite.write_variants(tmp_path / "b")
    files = sorted(p.name for p in first.glob("*.yml"))
    assert files == [f"{s}_var5.yml" for s in suite.VARIANT_SOURCES]
    for name in files:
        assert (first / name).read_bytes() == (again / name).read_bytes()
    library = SceneLibrary([str(first)])
    for job in suite.suite_jobs(SceneLibrary().names())[-4:]:
        assert library.load(job.scene).name == job.scene


def test_the_hard_suite_is_twenty_variants_per_task_drawn_from_its_scenes_in_turn(
    tmp_path, monkeypatch
):
    from euroc_sim.scenes import SceneLibrary

    names = SceneLibrary().names()
    jobs = suite.suite_jobs(names, "hard")
    assert len(jobs) == 80 == len({j.key for j in jobs})
    assert [sum(j.task == t for j in jobs) for t in (1, 2, 3, 4)] == [20] * 4
    task1 = [j.scene for j in jobs if j.task == 1]
    assert task1[:4] == ["task1_v1_hard1", "task1_v2_hard2", "task1_v3_hard3", "task1_v1_hard4"]
    assert all(j.seed == 0 for j in jobs)
    # two per task written (the whole set takes long) and loaded back under the suite's names
    monkeypatch.setattr(suite, "HARD_PER_TASK", 2)
    folder = suite.write_variants(tmp_path / "hard", "hard", names)
    library = SceneLibrary([str(folder)])
    small = suite.suite_jobs(names, "hard")
    assert len(small) == 8
    for job in small:
        assert library.load(job.scene).name == job.scene
    with pytest.raises(suite.SuiteError, match="no scene of task 1"):
        suite.hard_sources(["task2_v1_1", "task3_v1", "task4_v1_1"])


def _git(repo, *args):
    env = dict(os.environ, GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@e", GIT_COMMITTER_NAME="t")
    env["GIT_COMMITTER_EMAIL"] = "t@e"
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, env=env)


@pytest.fixture
def repo(tmp_path):
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    (root / "src").mkdir()
    for rel in ("README.md", "docs/end_to_end.json", "src/code.py", "src/other.py"):
        (root / rel).write_text("v1\n")
    _git(root, "init", "-q")
    _git(root, "add", ".")
    _git(root, "commit", "-q", "-m", "one")
    return root


def test_a_tree_that_differs_from_head_is_refused(repo, monkeypatch, capsys):
    head = subprocess.run(
        ["git", "-C", str(repo), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert suite.clean_commit(repo) == head
    # where the results are published may differ, and untracked files do not count
    (repo / "README.md").write_text("new table\n")
    (repo / "docs" / "end_to_end.json").write_text("{}\n")
    (repo / "src" / "scratch.py").write_text("untracked\n")
    assert suite.changed_files(repo) == []
    assert suite.clean_commit(repo) == head
    (repo / "src" / "code.py").write_text("v2\n")  # changed, not staged
    (repo / "src" / "other.py").write_text("v2\n")
    _git(repo, "add", "src/other.py")  # staged
    assert suite.changed_files(repo) == ["src/code.py", "src/other.py"]
    with pytest.raises(suite.SuiteError, match="src/code.py, src/other.py"):
        suite.clean_commit(repo)
    # the command refuses before any run, with exit code 2
    monkeypatch.setattr(harness, "REPO", repo)
    assert harness.main(["suite", "--out", str(repo / "out")]) == 2
    err = capsys.readouterr().err
    assert "the tree differs from HEAD in src/code.py" in err
    assert not (repo / "out").exists()
    _git(repo, "rm", "-q", "--cached", "src/code.py")  # a deleted tracked file counts too
    assert "src/code.py" in suite.changed_files(repo)


def _shard(tmp_path, name, records, commit="abc1234", wall=100.0, **settings):
    """A shard's results folder (named after the shard, its commit and its settings)."""
    jobs = suite.job_dicts(make_jobs(["task1_v1", "task3_v1"], [0, 1]))
    folder = tmp_path / "_".join([name.replace("/", "of"), commit, *settings])
    settings = {"commit": commit, "suite": jobs, "shard": name, "wall_time_s": wall, **settings}
    harness.write_outputs(records, folder, name, "machine A", settings)
    return folder


def _run(key, in_zone=3, collisions=(), refused=(), status="ok", sim=100.0):
    reason = "" if status == "ok" else "hung: stopped"
    log = {
        "score": {"objects_in_zone": in_zone, "objects_total": 3},
        "collisions": list(collisions),
        "refused_requests": list(refused),
        "objects": [{"name": f"o{i}", "in_zone": i < in_zone} for i in range(3)],
    }
    success, failures = res.judge(log, reason)
    framework = [{"object": f"o{i}", "outcome": "given up", "cause": "no plan"} for i in range(3)]
    scene, seed = key.rsplit("_s", 1)
    return {
        "key": key,
        "scene": scene,
        "task": int(scene[4]),
        "seed": int(seed),
        "status": status,
        "reason": reason,
        "success": success,
        "failures": failures,
        "causes": [] if success else res.failure_causes(log, framework, reason),
        "objects_in_zone": in_zone,
        "objects_total": 3,
        "collisions": len(collisions),
        "sim_time": sim,
        "job_dir": f"/local/{key}",
        "log": f"/local/{key}/log/x.json",
        "phases": {},
    }


MAST = {"body_a": "robot", "link_a": "lwr_link_4", "body_b": "robot", "link_b": "mast_link"}


def test_shards_combine_at_one_commit_only(tmp_path):
    a = _shard(tmp_path, "1/2", [_run("task1_v1_s0"), _run("task3_v1_s0")], wall=100.0)
    b = _shard(tmp_path, "2/2", [_run("task1_v1_s1")], wall=50.5)
    docs = [res.load_json(d / "results.json") for d in (a, b)]
    records, info = suite.combine_shards(docs)
    assert [r["key"] for r in records] == ["task1_v1_s0", "task1_v1_s1", "task3_v1_s0"]
    assert [j["key"] for j in info["not_run"]] == ["task3_v1_s1"]
    assert info["shards"] == {"1/2": 100.0, "2/2": 50.5} and info["wall_time_s"] == 150.5
    assert info["commit"] == "abc1234"
    other = _shard(tmp_path, "2/2", [_run("task1_v1_s1")], commit="def5678")
    with pytest.raises(suite.SuiteError, match="different commits: abc1234, def5678"):
        suite.combine_shards([docs[0], res.load_json(other / "results.json")])
    changed = _shard(tmp_path, "2/2", [_run("task1_v1_s1")], tree_changed="src/x.py")
    with pytest.raises(suite.SuiteError, match="tree changed"):
        suite.combine_shards([docs[0], res.load_json(changed / "results.json")])
    with pytest.raises(suite.SuiteError, match="appears in two inputs"):
        suite.combine_shards([docs[0], docs[0]])
    with pytest.raises(suite.SuiteError, match="not every input is a suite shard"):
        suite.combine_shards([docs[0], {"settings": {"commit": "abc1234"}, "runs": []}])


def test_publishing_replaces_the_results_and_lists_every_failure(tmp_path, monkeypatch, capsys):
    readme, published = tmp_path / "README.md", tmp_path / "docs" / "end_to_end.json"
    old = "| `task2_v1_2_s0` | 3/3 | yes | old row |"
    readme.write_text(
        f"# X\n\nprose\n\n<!-- section:results -->\n{old}\n<!-- /section:results -->\n\nmore\n"
    )
    published.parent.mkdir()
    published.write_text(json.dumps({"runs": [{"key": "task2_v1_2_s0", "success": True}]}))
    monkeypatch.setattr(harness, "README", readme)
    monkeypatch.setattr(harness, "PUBLISHED_JSON", published)
    a = _shard(tmp_path, "1/2", [_run("task1_v1_s0", sim=90.0), _run("task1_v1_s1", sim=110.0)])
    refused = {"service": "move_along_joint_path", "reason": "joint limit"}
    b = _shard(
        tmp_path,
        "2/2",
        [_run("task3_v1_s0", in_zone=2, collisions=[MAST], refused=[refused], sim=200.0)],
    )
    other = _shard(tmp_path, "2/2", [_run("task3_v1_s0")], commit="def5678")
    out = tmp_path / "merged"
    # shards at different commits: refused, nothing published
    assert harness.main(["merge", str(out), str(a), str(other), "--publish"]) == 2
    assert old in readme.read_text()
    assert harness.main(["merge", str(out), str(a), str(b), "--publish"]) == 0
    text = readme.read_text()
    assert old not in text and text.startswith("# X\n\nprose\n") and text.endswith("more\n")
    section = text.split("<!-- section:results -->")[1].split("<!-- /section:results -->")[0]
    lines = section.splitlines()
    assert sum(ln.startswith("Commit `abc1234`: 2 of 4 runs succeeded") for ln in lines) == 1
    assert "1 not run; wall time 200 s (shards 1/2 100 s, 2/2 100 s)." in section
    assert sum(ln.startswith("Machine: machine A") for ln in lines) == 1
    assert (
        "| scene | runs | successes | objects in zone | collisions | sim time median (s) "
        "| sim time worst (s) |" in lines
    )
    assert "| `task1_v1` | 2 | 2 | 6/6 | 0 | 100.0 | 110.0 |" in lines
    assert "| `task3_v1` | 1 (1 not run) | 0 | 2/3 | 1 | 200.0 | 200.0 |" in lines
    causes = "collision 1, no plan 1, refused 1"
    assert f"| 3 | 1 | 0 | 2/3 | 1 | 200.0 | 200.0 | 0 % | {causes} |" in lines
    failed = [ln for ln in lines if ln.startswith("- `task3_v1_s0`")]
    assert failed == [
        "- `task3_v1_s0` (collision, no plan, refused): 2/3 objects in zone; "
        "1 collision: lwr_link_4 with mast_link; refused: move_along_joint_path: joint limit"
    ]
    assert "Not run:" in lines and "- `task3_v1_s1`" in lines
    doc = json.loads(published.read_text())
    assert [r["key"] for r in doc["runs"]] == ["task1_v1_s0", "task1_v1_s1", "task3_v1_s0"]
    assert doc["not_run"] == ["task3_v1_s1"] and doc["commit"] == "abc1234"
    assert doc["wall_time_s"] == 200.0 and len(doc["suite"]) == 4
    assert all("job_dir" not in r and "log" not in r for r in doc["runs"])
    for name in suite.PUBLISHED_PLOTS:
        assert (published.parent / name).read_bytes().startswith(b"\x89PNG")
    # a README without the markers: nothing is written
    readme.write_text("# X\n")
    assert harness.main(["merge", str(out), str(a), str(b), "--publish"]) == 2
    assert "no <!-- section:results --> markers" in capsys.readouterr().err
    assert readme.read_text() == "# X\n"


def test_a_published_suite_merges_with_the_shards_run_after_it(tmp_path, monkeypatch):
    readme, published = tmp_path / "README.md", tmp_path / "docs" / "end_to_end.json"
    readme.write_text("# X\n\n<!-- section:results -->\n<!-- /section:results -->\n")
    monkeypatch.setattr(harness, "README", readme)
    monkeypatch.setattr(harness, "PUBLISHED_JSON", published)
    a = _shard(tmp_path, "1/2", [_run("task1_v1_s0"), _run("task1_v1_s1", in_zone=2)])
    b = _shard(tmp_path, "2/2", [_run("task3_v1_s0"), _run("task3_v1_s1")], wall=80.0)
    assert harness.main(["merge", str(tmp_path / "m1"), str(a), "--publish"]) == 0
    first = tmp_path / "first.json"
    first.write_text(published.read_text())
    assert json.loads(first.read_text())["not_run"] == ["task3_v1_s0", "task3_v1_s1"]
    assert harness.main(["merge", str(tmp_path / "m2"), str(first), str(b), "--publish"]) == 0
    doc = json.loads(published.read_text())
    assert [r["key"] for r in doc["runs"]] == [
        "task1_v1_s0",
        "task1_v1_s1",
        "task3_v1_s0",
        "task3_v1_s1",
    ]
    assert doc["not_run"] == [] and doc["shards"] == {"1/2": 100.0, "2/2": 80.0}
    assert doc["machine"] == "machine A" and doc["commit"] == "abc1234"
    assert "Commit `abc1234`: 3 of 4 runs succeeded; wall time 180 s" in readme.read_text()
    # a published suite at another commit is refused like any shard
    other = _shard(tmp_path, "2/2", [_run("task3_v1_s0")], commit="def5678")
    assert harness.main(["merge", str(tmp_path / "m3"), str(first), str(other), "--publish"]) == 2


def test_a_shard_cannot_publish_alone(capsys):
    assert harness.main(["suite", "--shard", "1/2", "--publish"]) == 2
    assert "merge the shards with --publish" in capsys.readouterr().err


def test_a_hard_suite_publishes_in_its_own_section_and_document(tmp_path, monkeypatch):
    readme, published = tmp_path / "README.md", tmp_path / "docs" / "end_to_end.json"
    main_rows = "| `task1_v1_s0` | 3/3 | yes | the main suite's row |"
    readme.write_text(
        f"# X\n\n<!-- section:results -->\n{main_rows}\n<!-- /section:results -->\n\n"
        "<!-- section:hard -->\nnot run yet\n<!-- /section:hard -->\n"
    )
    published.parent.mkdir()
    monkeypatch.setattr(harness, "README", readme)
    monkeypatch.setattr(harness, "PUBLISHED_JSON", published)
    runs = [_run("task1_v1_s0"), _run("task3_v1_s0", in_zone=1), _run("task1_v1_s1")]
    hard = _shard(tmp_path, "1/1", runs, suite_kind="hard")
    assert harness.main(["merge", str(tmp_path / "m"), str(hard), "--publish"]) == 0
    text = readme.read_text()
    assert main_rows in text and "not run yet" not in text  # only the hard section replaced
    section = text.split("<!-- section:hard -->")[1]
    assert "## Hard variants" in section and suite.HARD_PROSE in section
    assert "| 3 | 1 | 0 | 1/3 | 0 | 100.0 | 100.0 | 0 % | no plan 2 |" in section
    assert "- `task3_v1_s0` (no plan, no plan): 1/3 objects in zone" in section
    doc = json.loads((published.parent / "end_to_end_hard.json").read_text())
    assert doc["kind"] == "hard" and len(doc["runs"]) == 3
    assert not published.exists() and not (published.parent / suite.PUBLISHED_PLOTS[0]).exists()
    # a hard shard and a main one are not one suite
    main = _shard(tmp_path, "1/1", runs)
    docs = [res.load_json(d / "results.json") for d in (hard, main)]
    with pytest.raises(suite.SuiteError, match="different or unknown kinds: hard, main"):
        suite.combine_shards(docs)
