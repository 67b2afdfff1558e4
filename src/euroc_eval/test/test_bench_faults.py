"""The fault benchmark's cases, specs and table (no run)."""

from euroc_eval import bench_faults
from euroc_sim.faults import load_schedule
from euroc_sim.scenes import SceneLibrary


def test_every_case_schedule_loads_for_every_default_scene(tmp_path):
    paths = bench_faults.write_schedules(tmp_path)
    assert set(paths) == {n for n, c in bench_faults.CASES.items() if c.get("faults")}
    library = SceneLibrary()
    for scene in bench_faults.DEFAULT_SCENES:
        for path in paths.values():
            load_schedule(path, library.load(scene))


def test_specs_carry_their_case_its_schedule_or_kill_and_unique_keys(tmp_path):
    args = bench_faults.build_parser().parse_args(
        ["--scenes", "task1_v1", "--cases", "none", "slip", "kill_motion", "--out", str(tmp_path)]
    )
    specs = bench_faults.make_all_specs(args, tmp_path)
    by_case = {s["case"]: s for s in specs}
    assert by_case["none"]["faults"] == "" and by_case["none"]["kill"] == ""
    assert by_case["slip"]["faults"].endswith("slip.yml")
    assert by_case["kill_motion"]["kill"] == "/euroc_motion@30"
    assert len({s["key"] for s in specs}) == len(specs) == 3


def test_the_cost_is_against_the_same_scene_without_a_fault():
    records = [
        {
            "case": "none",
            "scene": "a",
            "sim_time": 100.0,
            "success": True,
            "objects_in_zone": 3,
            "objects_total": 3,
            "recoveries": 0,
        },
        {
            "case": "slip",
            "scene": "a",
            "sim_time": 130.0,
            "success": True,
            "objects_in_zone": 3,
            "objects_total": 3,
            "recoveries": 2,
            "faults_fired": 1,
        },
    ]
    rows = bench_faults.summarize(records, ["none", "slip"])
    assert rows[1][:4] == ["slip", 1, 1, "3/3"] and rows[1][6] == "+30.0" and rows[1][7] == "1"
