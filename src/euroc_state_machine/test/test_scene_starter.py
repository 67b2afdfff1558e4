"""The scene starter's behaviour against a fake task selector."""

import pytest

from euroc_state_machine.errors import SceneStartError, SceneStopError, TransportError
from euroc_state_machine.scene_starter import SceneStarter

YAML = "task_name: t\n"


class FakeSelector:
    """Scripted start/stop answers; records the calls and what was published."""

    def __init__(self, starts=None, stops=None):
        self.starts = list(starts or [(YAML, "")])
        self.stops = list(stops or [""])
        self.calls = []
        self.published = []

    def start(self, user_id, scene):
        self.calls.append(("start", user_id, scene))
        answer = self.starts.pop(0) if len(self.starts) > 1 else self.starts[0]
        if isinstance(answer, Exception):
            raise answer
        return answer

    def stop(self):
        self.calls.append(("stop",))
        answer = self.stops.pop(0) if len(self.stops) > 1 else self.stops[0]
        if isinstance(answer, Exception):
            raise answer
        return answer


def parse_ok(text, source):
    return {"text": text, "source": source}


def make(selector, **kw):
    kw.setdefault("parse", parse_ok)
    kw.setdefault("sleep", lambda _s: None)
    return SceneStarter(selector.start, selector.stop, selector.published.append, **kw)


def test_start_publishes_and_returns_the_parsed_description():
    sel = FakeSelector()
    starter = make(sel)
    desc = starter.start_scene("task1_v1", "me")
    assert desc == {"text": YAML, "source": "start_simulator(task1_v1)"}
    assert sel.published == [YAML]
    assert sel.calls == [("start", "me", "task1_v1")]
    assert starter.running and starter.scene == "task1_v1"
    starter.stop_scene()
    assert not starter.running
    assert sel.calls[-1] == ("stop",)


def test_selector_error_is_raised_with_its_message_and_nothing_published():
    sel = FakeSelector(starts=[("", "unknown scene 'nope'")])
    starter = make(sel)
    with pytest.raises(SceneStartError, match="unknown scene 'nope'") as err:
        starter.start_scene("nope")
    assert err.value.scene == "nope"
    assert sel.published == [] and not starter.running


def test_transport_errors_are_retried_a_bounded_number_of_times():
    sleeps = []
    sel = FakeSelector(starts=[TransportError("refused"), TransportError("refused"), (YAML, "")])
    starter = make(sel, retries=2, retry_delay=0.5, sleep=sleeps.append)
    starter.start_scene("task1_v1")
    assert sleeps == [0.5, 0.5]
    sel = FakeSelector(starts=[TransportError("refused")])
    with pytest.raises(SceneStartError, match="unreachable: refused"):
        make(sel, retries=2).start_scene("task1_v1")
    assert len(sel.calls) == 3


def test_restart_if_running_stops_and_tries_once_more():
    sel = FakeSelector(starts=[("", "a scene is already running"), (YAML, "")])
    starter = make(sel, restart_if_running=True)
    starter.start_scene("task1_v1")
    assert [c[0] for c in sel.calls] == ["start", "stop", "start"]
    sel = FakeSelector(starts=[("", "a scene is already running")])
    with pytest.raises(SceneStartError, match="already running"):
        make(sel, restart_if_running=True).start_scene("task1_v1")
    assert [c[0] for c in sel.calls] == ["start", "stop", "start"]


def test_invalid_description_stops_the_scene_and_names_the_fault():
    def parse_bad(text, source):
        raise ValueError("objects.red_cube.shape[0].size: needs 3 numbers")

    sel = FakeSelector()
    starter = make(sel, parse=parse_bad)
    with pytest.raises(SceneStartError, match=r"invalid: objects\.red_cube"):
        starter.start_scene("task1_v1")
    assert sel.calls[-1] == ("stop",) and not starter.running and sel.published == []


def test_empty_description_is_an_error():
    sel = FakeSelector(starts=[("  ", "")])
    with pytest.raises(SceneStartError, match="empty description"):
        make(sel).start_scene("task1_v1")
    assert sel.calls[-1] == ("stop",)


def test_bad_return_shape_and_bad_names():
    sel = FakeSelector(starts=["just a string"])
    with pytest.raises(SceneStartError, match="expected"):
        make(sel).start_scene("task1_v1")
    with pytest.raises(SceneStartError, match="empty"):
        make(FakeSelector()).start_scene("  ")
    with pytest.raises(ValueError):
        make(FakeSelector(), retries=-1)


def test_starting_again_stops_the_running_scene_first():
    sel = FakeSelector()
    starter = make(sel)
    starter.start_scene("task1_v1")
    starter.start_scene("task1_v2")
    assert [c[0] for c in sel.calls] == ["start", "stop", "start"]
    assert starter.scene == "task1_v2" and len(sel.published) == 2


def test_stop_errors():
    sel = FakeSelector(stops=["no scene running"])
    starter = make(sel)
    starter.stop_scene()  # nothing known to run: no call
    assert sel.calls == []
    with pytest.raises(SceneStopError, match="no scene running"):
        starter.stop_scene(force=True)
    sel = FakeSelector(stops=[TransportError("gone")])
    starter = make(sel, retries=1)
    starter.start_scene("task1_v1")
    with pytest.raises(SceneStopError, match="unreachable: gone"):
        starter.stop_scene()
    assert starter.running


def test_real_parser_rejects_garbage():
    pytest.importorskip("euroc_description.description")
    sel = FakeSelector(starts=[("objects: [1, 2", "")])
    starter = SceneStarter(sel.start, sel.stop, sel.published.append, sleep=lambda _s: None)
    with pytest.raises(SceneStartError, match="invalid"):
        starter.start_scene("task1_v1")
