"""euroc_common.params.coerce: values of the wrong type are refused with their name."""

import math

import pytest

from euroc_common.errors import ConversionError
from euroc_common.params import coerce, load_defaults


@pytest.mark.parametrize(
    ("value", "default", "want"),
    [
        (True, False, True),
        ("false", True, False),
        (" True ", False, True),
        (3, 1, 3),
        (4.0, 1, 4),
        (2, 0.5, 2.0),
        (0.25, 1.0, 0.25),
        ("abc", "x", "abc"),
        (123, "x", "123"),
        ([1, 2.5], (0.0, 0.0), (1.0, 2.5)),
        ([20, 30, 40], (30.0,), (20.0, 30.0, 40.0)),
        ("anything", None, "anything"),
    ],
)
def test_values_of_the_default_type_are_taken(value, default, want):
    got = coerce("~p", value, default)
    assert got == want and type(got) is type(want)


@pytest.mark.parametrize(
    ("value", "default", "says"),
    [
        ("false-ish", True, "true or false"),
        (1, True, "true or false"),
        (True, 2, "an integer"),
        (2.5, 2, "an integer"),
        ("3", 2, "an integer"),
        ("0.5", 1.0, "a finite number"),
        (math.nan, 1.0, "a finite number"),
        (math.inf, 1.0, "a finite number"),
        (False, 1.0, "a finite number"),
        (True, "name", "a string"),
        ([5], "name", "a string"),
        ([1.0, "x"], (0.0, 0.0), "a list of finite numbers"),
        ([1.0, math.nan], (0.0,), "a list of finite numbers"),
        (3.0, (0.0, 0.0), "a list of finite numbers"),
        ("1, 2", (0.0,), "a list of finite numbers"),
    ],
)
def test_values_of_another_type_are_refused_by_name(value, default, says):
    with pytest.raises(ConversionError) as err:
        coerce("/node/p", value, default)
    assert err.value.field == "/node/p"
    assert says in str(err.value)


def test_param_warns_and_keeps_the_default_for_a_value_of_another_type(monkeypatch):
    rospy = pytest.importorskip("rospy")
    from euroc_common.params import param

    server = {"~samples": 2.5, "~flag": "false", "~period": 0.04}
    monkeypatch.setattr(rospy, "get_param", lambda name, default=None: server.get(name, default))
    monkeypatch.setattr(rospy, "resolve_name", lambda name: "/node/" + name.lstrip("~"))
    said = []
    warn = lambda fmt, *args: said.append(fmt % args)  # noqa: E731
    assert param("~samples", 10, warn) == 10
    assert said == [
        "parameter /node/samples: wants an integer, got 2.5 (float): its default 10 is used"
    ]
    assert param("~flag", True, warn) is False
    assert param("~period", 0.02, warn) == 0.04
    assert param("~unset", 7, warn) == 7 and len(said) == 1


def test_a_config_file_reads_as_flat_defaults(tmp_path):
    path = tmp_path / "node.yaml"
    path.write_text(
        "rate: 50.0\nname: x\nempty: ''\nscene:\n  leaf: 0.005\n  frames: 6\nspan: [1, 2]\n"
    )
    assert load_defaults(path) == {
        "rate": 50.0,
        "name": "x",
        "empty": "",
        "scene/leaf": 0.005,
        "scene/frames": 6,
        "span": (1.0, 2.0),
    }


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("rate: [1, 2\n", "cannot read"),
        ("- 1\n- 2\n", "wants a mapping"),
        ("span: [1, x]\n", "a list of finite numbers"),
        ("1: 2\n", "is not a string"),
    ],
)
def test_a_malformed_config_file_is_refused_by_its_name(tmp_path, text, says):
    path = tmp_path / "node.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        load_defaults(path)
    assert str(path) in str(err.value) and says in str(err.value)


def test_a_missing_config_file_is_refused_by_its_name(tmp_path):
    with pytest.raises(ValueError, match="missing.yaml"):
        load_defaults(tmp_path / "missing.yaml")
