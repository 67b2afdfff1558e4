"""The harness's node kill: its NODE@SECONDS spec and a kill by pid (no ROS master)."""

import subprocess
import sys

import pytest

from euroc_eval import node_kill
from euroc_eval.node_kill import Kill, KillError


def test_a_kill_names_a_node_and_a_simulated_second():
    k = Kill.parse("/euroc_vision@60.5")
    assert (k.node, k.at) == ("/euroc_vision", 60.5)
    assert not k.due(60.0) and k.due(60.5)


@pytest.mark.parametrize("bad", ["euroc_vision@60", "/euroc_vision", "/v@-3", "/v@nan", ""])
def test_a_malformed_kill_is_refused_with_its_text(bad):
    with pytest.raises(KillError, match="NODE@SECONDS"):
        Kill.parse(bad)


def test_a_node_that_no_master_knows_is_an_error_not_a_hang():
    with pytest.raises(KillError, match="no answer"):
        node_kill.node_pid("/nobody", master_uri="http://127.0.0.1:9")


def test_the_kill_sends_sigkill_to_the_pid_the_node_reports(monkeypatch):
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(node_kill, "node_pid", lambda node, master_uri=None: child.pid)
    assert node_kill.kill_node("/euroc_vision") == child.pid
    assert child.wait(timeout=10) == -9
