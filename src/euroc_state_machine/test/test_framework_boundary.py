"""The line between simulator and framework, checked in the code.

No framework package (state machine, vision, motion, grasping, observer, and the common
ground they share) may import the simulator's package, read a scene file, a simulator
log, or call the evaluation-only service; the task launch files must not start that
service. The run-time half of the check is tests/end_to_end_*.test: the framework solves
a scene whose file is deleted once the simulator has loaded it.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
ROOT = SRC.parent
FRAMEWORK = (
    "euroc_state_machine",
    "euroc_vision",
    "euroc_motion",
    "euroc_grasping",
    "euroc_observer",
    "euroc_description",
    "euroc_msgs",
    "euroc_common",
)
CODE_SUFFIXES = {".py", ".cpp", ".hpp", ".h", ".launch", ".yaml", ".yml", ""}
FORBIDDEN = {
    "imports the simulator package": re.compile(r"^\s*(from|import)\s+euroc_sim\b", re.M),
    "names the evaluation-only service": re.compile(r"euroc_sim_eval|world_state"),
    "reads scene files": re.compile(
        r"SceneLibrary|load_scene_file|internal_description|euroc_sim/scenes|\bscenes/"
    ),
    "reads simulator logs": re.compile(r"euroc_c2s1_\w*\.(json|log)|euroc_logs"),
}


def framework_files():
    for pkg in FRAMEWORK:
        base = SRC / pkg
        for sub in ("src", "nodes", "include", "launch", "config"):
            folder = base / sub
            if not folder.is_dir():
                continue
            for f in sorted(folder.rglob("*")):
                if f.is_file() and f.suffix in CODE_SUFFIXES and "__pycache__" not in f.parts:
                    yield f


FILES = list(framework_files())


def test_the_framework_has_code_to_check():
    names = {f.relative_to(SRC).parts[0] for f in FILES}
    assert {"euroc_state_machine", "euroc_vision", "euroc_motion"} <= names
    assert any(f.suffix == ".cpp" for f in FILES)
    assert any(f.name == "state_machine" for f in FILES)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_no_framework_file_crosses_the_line(path):
    text = path.read_text(errors="replace")
    found = [what for what, rx in FORBIDDEN.items() if rx.search(text)]
    assert not found, f"{path.relative_to(ROOT)}: {', '.join(found)}"


def test_the_checks_catch_what_they_look_for():
    samples = {
        "imports the simulator package": "from euroc_sim.scenes import x",
        "names the evaluation-only service": "rospy.ServiceProxy('/euroc_sim_eval/world_state')",
        "reads scene files": "SceneLibrary().load('task1_v1')",
        "reads simulator logs": "open('euroc_c2s1_task1_v1.json')",
    }
    for what, text in samples.items():
        assert FORBIDDEN[what].search(text), what


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_task_launches_never_start_the_evaluation_service(n):
    wrapper = (ROOT / "launch" / f"task{n}.launch").read_text()
    assert "evaluation" not in wrapper and '"$(dirname)/task.launch"' in wrapper
    text = (ROOT / "launch" / "task.launch").read_text()
    assert "evaluation" not in text
    assert "framework.launch" in text and "state_machine" in text
    sim = (ROOT / "launch" / "sim.launch").read_text()
    assert '<arg name="evaluation" default="false"' in sim
