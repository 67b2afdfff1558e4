"""Every node's parameters live in one place, ``src/<package>/config/<node>.yaml``.

Held to it here (ROS-free, by reading the files):
- every ``<node>`` of ``launch/*.launch`` and ``tests/*.test`` loads its config file;
- a ``<param>`` inside a node sets only a parameter the file names, and only from an
  ``<arg>`` whose default is the file's (a literal value would be a second default);
- the package README lists the node's parameters in a table headed
  ``| parameter | type | default | meaning |``, below a line naming the config file, with the
  file's names and defaults, nothing more and nothing less;
- the Python nodes read their parameters through ``euroc_common.params.node_params``,
  never with a default of their own.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from euroc_common.params import load_defaults

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
LAUNCH_FILES = sorted((ROOT / "launch").glob("*.launch")) + sorted((ROOT / "tests").glob("*.test"))
CONFIG_RE = re.compile(r"\$\(find (\w+)\)/config/([\w-]+)\.yaml$")
ARG_RE = re.compile(r"^\$\(arg (\w+)\)$")
HEADER = ["parameter", "type", "default", "meaning"]


def config_files():
    return sorted(SRC.glob("*/config/*.yaml"))


def launched_nodes():
    """(launch file, node element, its args' defaults) for every node of this project's
    packages started anywhere (a node of another package, RViz, keeps its own settings)."""
    for path in LAUNCH_FILES:
        root = ET.parse(path).getroot()
        args = {a.get("name"): a.get("default") for a in root.iter("arg")}
        for node in root.iter("node"):
            if (SRC / node.get("pkg", "")).is_dir():
                yield path, node, args


def node_config(node) -> tuple[str, str] | None:
    loads = [r.get("file", "") for r in node.findall("rosparam") if r.get("command") == "load"]
    found = [CONFIG_RE.search(f) for f in loads]
    found = [m.groups() for m in found if m]
    return found[0] if len(found) == 1 else None


def readme_table(readme: Path, config_name: str) -> dict[str, str]:
    """The parameter table below the first line of ``readme`` naming ``config/<name>``:
    ``{name: default cell}``."""
    lines = readme.read_text().splitlines()
    start = next((i for i, line in enumerate(lines) if f"config/{config_name}" in line), None)
    assert start is not None, f"{readme.relative_to(ROOT)} names no config/{config_name}"
    rows = iter(lines[start + 1 :])
    line = next((line for line in rows if line.startswith("|")), "")
    cells = [c.strip().lower() for c in line.strip("|").split("|")]
    assert cells == HEADER, f"{readme.relative_to(ROOT)}: table after config/{config_name}: {line}"
    next(rows)  # the |---| line
    table = {}
    for line in rows:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        name = re.fullmatch(r"`~?([\w/]+)`", cells[0])
        assert name, f"{readme.relative_to(ROOT)}: parameter cell {cells[0]!r}"
        table[name.group(1)] = cells[2]
    return table


def cell_value(cell: str):
    inner = re.fullmatch(r"`(.*)`", cell)
    assert inner, f"default cell {cell!r} is not one `value`"
    value = yaml.safe_load(inner.group(1))
    return tuple(value) if isinstance(value, list) else value


def test_every_config_file_reads():
    assert config_files(), "no src/*/config/*.yaml"
    for path in config_files():
        assert load_defaults(path), f"{path} names no parameter"


def test_every_launched_node_loads_its_config_file():
    for path, node, _args in launched_nodes():
        found = node_config(node)
        where = f"{path.relative_to(ROOT)}: node {node.get('name')}"
        assert found, f"{where} loads no (or more than one) $(find pkg)/config/<node>.yaml"
        assert found[0] == node.get("pkg"), f"{where} loads another package's config"
        assert (SRC / found[0] / "config" / f"{found[1]}.yaml").is_file(), where


def test_a_launch_param_comes_from_an_arg_with_the_config_default():
    for path, node, args in launched_nodes():
        found = node_config(node)
        if not found:
            continue
        defaults = load_defaults(SRC / found[0] / "config" / f"{found[1]}.yaml")
        for p in node.iter("param"):
            where = f"{path.relative_to(ROOT)}: {node.get('name')} param {p.get('name')}"
            assert p.get("name") in defaults, f"{where}: not in config/{found[1]}.yaml"
            arg = ARG_RE.match(p.get("value", ""))
            assert arg, f"{where}: a literal value; set it in the config file or from an arg"
            default = args.get(arg.group(1))
            if default is None or "$(" in default:  # set by the caller, or computed
                continue
            got = yaml.safe_load(default) if default != "" else ""
            want = defaults[p.get("name")]
            got = tuple(got) if isinstance(got, list) else got
            assert got == want or str(got) == str(want), f"{where}: {default!r} vs {want!r}"


@pytest.mark.parametrize("path", config_files(), ids=lambda p: f"{p.parts[-3]}/{p.stem}")
def test_the_readme_lists_the_config_file(path):
    readme = path.parents[1] / "README.md"
    table = readme_table(readme, path.name)
    defaults = load_defaults(path)
    assert sorted(table) == sorted(defaults), f"{readme.relative_to(ROOT)} vs {path.name}"
    for name, cell in table.items():
        assert cell_value(cell) == defaults[name], f"{readme.relative_to(ROOT)}: {name}: {cell}"


def test_python_nodes_hold_no_default_of_their_own():
    own = re.compile(r"""\b(param|get_param)\(\s*f?["']~""")
    for path in [*SRC.glob("*/src/**/*.py"), *SRC.glob("*/nodes/*")]:
        if path.name == "params.py" and path.parent.name == "euroc_common":
            continue  # node_params itself
        text = path.read_text()
        assert not own.search(text), f"{path.relative_to(ROOT)} reads a ~parameter by hand"
