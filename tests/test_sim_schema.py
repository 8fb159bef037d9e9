"""The simulator's config keys are declared once (sim/schema.py): every key the bundled files use is
declared with its meaning, `telemoma sim --params` prints them, and a misspelt, missing or
non-finite value anywhere in a sim file is an error that names the file and the line."""

import os
import re
import subprocess
from typing import Any, Iterator, List, Tuple

import pytest
import yaml

from conftest import VENV_BIN
from telemoma.config import ConfigError
from telemoma.sim import config as simconfig
from telemoma.sim.schema import SCHEMA

TELEMOMA = os.path.join(VENV_BIN, "telemoma")


def _paths(v: Any, prefix: str, tables: Tuple[str, ...]) -> Iterator[str]:
    """Every key path of a loaded file, with user-chosen names as <name> and list items as []."""
    if isinstance(v, dict):
        for k, sub in v.items():
            name = "<name>" if prefix.rstrip(".") in tables else str(k)
            path = prefix + name
            if name != "<name>":  # a table's entries are rows of their settings (or of the table itself)
                yield path
            yield from _paths(sub, path + ".", tables)
    elif isinstance(v, list) and v and isinstance(v[0], dict):
        for sub in v:
            yield from _paths(sub, prefix.rstrip(".") + "[].", tables)


def _declared() -> List[str]:
    return [r[0] for r in SCHEMA.rows()]


@pytest.mark.parametrize("robot", simconfig.ROBOTS)
def test_every_key_of_the_bundled_files_is_declared_with_its_meaning(robot: str) -> None:
    data = yaml.safe_load(open(simconfig.config_path(robot)))
    declared = set(_declared())
    used = set(_paths(data, "", ("controllers", "grippers", "initial_positions")))
    assert used, "the walk found no keys"
    assert used <= declared, sorted(used - declared)
    for name, what, default, meaning in SCHEMA.rows():
        assert meaning, f"{name} has no help"
        assert what and default


def test_sim_params_prints_the_declared_table() -> None:
    r = subprocess.run([TELEMOMA, "sim", "--params"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split()[:2] == ["parameter", "default"]
    printed = [ln.split()[0] for ln in lines[1:]]
    assert printed == _declared()
    row = next(ln for ln in lines if ln.startswith("base.timeout "))
    assert "required" in row and "a number > 0" in row and "stops the base" in row
    md = subprocess.run([TELEMOMA, "sim", "--params", "--markdown"], capture_output=True, text=True, timeout=60)
    assert md.returncode == 0 and md.stdout.startswith("| parameter |")
    assert "| `controllers.<name>.goal_time` |" in md.stdout
    assert "--params" in subprocess.run([TELEMOMA, "sim", "--help"], capture_output=True, text=True,
                                        timeout=60).stdout


def _line_of(text: str, needle: str) -> int:
    return next(i + 1 for i, ln in enumerate(text.splitlines()) if needle in ln)


# (robot, the text replaced, its replacement, the line to blame (a text on it), what the message says)
MISSPELT = [
    ("tiago", "  odom_rate_hz: 50\n", "  odom_rate: 50\n", "odom_rate: 50", "did you mean 'odom_rate_hz'"),
    ("tiago", "    goal_time: 0.6\n  /arm_right", "    goal_tme: 0.6\n  /arm_right", "goal_tme",
     "did you mean 'goal_time'"),
    ("tiago", "{name: navigation, topic: /nav_vel, priority: 10, timeout: 0.5}",
     "{name: navigation, topic: /nav_vel, prio: 10, timeout: 0.5}", "prio: 10", "twist_mux.topics[0]"),
    ("fetch", "    max_effort:", "    max_efort:", "max_efort", "did you mean 'max_effort'"),
    ("fetch", "  tip:", "  tipp:", "tipp:", "did you mean 'tip'"),
    ("hsr", "  rate_hz: 5\n", "  rate: 5\n", "rate: 5", "camera"),
    ("fetch", "  wheels: {left:", "  wheels: {lefft:", "lefft", "did you mean 'left'"),
]


@pytest.mark.parametrize("robot,old,new,blame,says", MISSPELT, ids=[m[3] for m in MISSPELT])
def test_a_misspelt_key_anywhere_is_an_error_with_file_and_line(tmp_path, robot, old, new, blame, says) -> None:
    src = open(simconfig.config_path(robot)).read()
    assert old in src
    bad = src.replace(old, new, 1)
    path = tmp_path / "bad.yaml"
    path.write_text(bad)
    with pytest.raises(ConfigError) as err:
        simconfig.load(path=str(path))
    msg = str(err.value)
    assert msg.startswith(f"{path}:{_line_of(bad, blame)}: "), msg
    assert says in msg and "unknown key" in msg


@pytest.mark.parametrize("old,new,says", [
    ("tf_rate_hz: 30\n", "", "missing key tf_rate_hz"),
    ("  odom_rate_hz: 50\n", "", "missing key base.odom_rate_hz"),
    ("rate_hz: 100 ", "rate_hz: .inf ", "rate_hz: expected a finite number"),
    ("  max_vel: [1.0, 1.0, 1.396]", "  max_vel: [1.0, .nan, 1.396]", "base.max_vel: expected a list of 3 finite"),
    ("  max_vel: [1.0, 1.0, 1.396]", "  max_vel: [1.0, 1.396]", "base.max_vel: expected a list of 3"),
    ("  /torso_controller:", "  torso_controller:", "namespace 'torso_controller' must be absolute"),
    ("  command: /mobile_base_controller/cmd_vel", "  command: mobile_base_controller/cmd_vel",
     "must be absolute"),
    ("priority: 10,", "priority: 300,", "twist_mux.topics[0].priority must be in [0, 255]"),
    ("    state: true\n    goal_tolerance: 0.02     # joint", "    state: 1\n    goal_tolerance: 0.02     # joint",
     "state: expected true or false"),
])
def test_wrong_values_are_errors_with_file_and_line(tmp_path, old: str, new: str, says: str) -> None:
    src = open(simconfig.config_path("tiago")).read()
    assert old in src
    path = tmp_path / "bad.yaml"
    path.write_text(src.replace(old, new, 1))
    with pytest.raises(ConfigError, match=re.escape(says)) as err:
        simconfig.load(path=str(path))
    assert re.match(rf"{re.escape(str(path))}:\d+: ", str(err.value)), err.value


def test_cli_reports_a_misspelt_key_with_file_and_line(tmp_path) -> None:
    src = open(simconfig.config_path("hsr")).read()
    path = tmp_path / "hsr.yaml"
    path.write_text(src.replace("  odom_rate_hz: 50\n", "  odom_rate_hx: 50\n", 1))
    r = subprocess.run([TELEMOMA, "sim", "--config", str(path), "--list"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2
    assert f"{path}:{_line_of(path.read_text(), 'odom_rate_hx')}:" in r.stderr and "odom_rate_hz" in r.stderr
