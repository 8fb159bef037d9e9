"""Configuration errors are caught at load time with the file and line; --check exits 0 or 1."""

import os
import subprocess
import sys

import pytest

from telemoma.channel.assignment import check_against_robot, load_assignment, parse_assignment
from telemoma.config import ConfigError
from telemoma.paths import configs_dir
from telemoma.robots.profile import load_profile

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")

REQUIRED = ["only_vr", "only_vision", "only_keyboard", "only_spacemouse", "only_phone",
            "vr_hands_vision_base", "spacemouse_arms_keyboard_base"]


@pytest.mark.parametrize("name", sorted(f[:-5] for f in os.listdir(configs_dir()) if f.endswith(".yaml")))
def test_every_bundled_config_is_valid_on_every_robot(name):
    a = load_assignment(name)
    for robot in ("tiago", "hsr", "fetch"):
        errors, _ = check_against_robot(a, load_profile(robot))
        assert errors == []


def test_paper_combinations_are_bundled():
    for name in REQUIRED:
        assert os.path.isfile(os.path.join(configs_dir(), name + ".yaml"))
    a = load_assignment("vr_hands_vision_base")
    assert a.owner["left_arm"] == "vr" and a.owner["right_gripper"] == "vr"
    assert a.owner["base"] == "cam" and a.owner["torso"] == "cam"


@pytest.mark.parametrize(
    "text, expected",
    [
        ("devices:\n  a:\n    type: joystick\n    parts: [base]\n",
         "cfg.yaml:3: device 'a': unknown device type 'joystick'; known:"),
        ("devices:\n  a:\n    type: vr\n    parts: [base]\n  b:\n    type: keyboard\n    parts: [torso, base]\n",
         "cfg.yaml:7: part 'base' is assigned twice: to 'a' (cfg.yaml:2) and to 'b'"),
        ("devices:\n  a:\n    type: phone\n    parts: [left_arm, base]\n",
         "cfg.yaml:4: device 'a' (type phone) cannot drive 'base'; it can drive: left_arm, left_gripper"),
        ("devices:\n  a:\n    type: vr\n    parts: [left_leg]\n",
         "cfg.yaml:4: device 'a': unknown part 'left_leg'; parts are:"),
        ("devices:\n  a:\n    type: vr\n    parts: [base]\n  a:\n    type: vr\n    parts: [torso]\n",
         "cfg.yaml:5: duplicate key 'a' (first at line 2)"),
        ("devices:\n  a:\n    type: vr\n    parts: [base\n", "cfg.yaml:5: malformed YAML"),
        ("devices: {}\n", "cfg.yaml:1: devices: expected a non-empty mapping"),
        ("rate_hz: 0\ndevices:\n  a: {type: vr, parts: [base]}\n",
         "cfg.yaml:1: rate_hz: expected a number in [1, 1000]"),
        ("devices:\n  a: {type: vr, parts: [base]}\nextra: 1\n", "cfg.yaml:3: unknown key 'extra'"),
        ("devices:\n  a: {type: vr, parts: [base], gain: 2}\n", "cfg.yaml:2: device 'a': unknown key 'gain'"),
        ("devices:\n  a: {type: vr, parts: []}\n", "cfg.yaml:2: device 'a': no parts assigned"),
        ("devices:\n  a: {type: vr, parts: [base], params: [1]}\n", "cfg.yaml:2: device 'a': params must be a mapping"),
        ("- just\n- a list\n", "cfg.yaml:1: a teleoperation config must be a mapping"),
        ("", "cfg.yaml: file is empty"),
        ("devices:\n  a: !!python/object/apply:os.system [ls]\n", "cfg.yaml:2:"),
    ],
)
def test_config_errors_name_file_and_line(text, expected):
    with pytest.raises(ConfigError) as err:
        parse_assignment(text, "cfg.yaml")
    assert str(err.value).startswith(expected), str(err.value)


def test_missing_config_lists_known_names():
    with pytest.raises(ConfigError, match="no_such_config: no such configuration file or name; known names: .*only_vr"):
        load_assignment("no_such_config")


def test_robot_profile_errors(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("name: r\narms: [left, left]\nbase: omni\ntorso: true\nhead: false\n")
    with pytest.raises(ConfigError, match=r"r.yaml:2: arms: expected a non-empty list of distinct sides"):
        load_profile("r", str(p))
    p.write_text("name: r\narms: [left]\nbase: omni\ntorso: true\nhead: false\nlimits:\n  ee_step_m: -1\n")
    with pytest.raises(ConfigError, match=r"r.yaml:7: limits.ee_step_m: expected a number > 0, got -1"):
        load_profile("r", str(p))
    p.write_text("name: r\narms: [left]\nbase: tracks\ntorso: true\nhead: false\n")
    with pytest.raises(ConfigError, match=r"r.yaml:3: base: expected 'omni' or 'diff'"):
        load_profile("r", str(p))
    with pytest.raises(ConfigError, match="unknown robot 'pr2'"):
        load_profile("pr2")


def test_single_arm_robot_warns_but_accepts_the_other_arm():
    errors, warnings = check_against_robot(load_assignment("only_vr"), load_profile("fetch"))
    assert errors == []
    assert any("fetch has no 'left_arm'" in w for w in warnings)


def _check(robot, config):
    return subprocess.run([TELEMOMA, "teleop", "--robot", robot, "--config", config, "--check"],
                          capture_output=True, text=True, timeout=60)


def test_check_cli_valid_and_invalid(tmp_path):
    ok = _check("tiago", "vr_hands_vision_base")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "ok:" in ok.stdout and "left_arm<-vr" in ok.stdout and "base<-cam" in ok.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text("devices:\n  a:\n    type: phone\n    parts: [base]\n")
    r = _check("tiago", str(bad))
    assert r.returncode == 1
    assert f"error: {bad}:4: device 'a' (type phone) cannot drive 'base'" in r.stderr
    r = _check("tiago", "nope")
    assert r.returncode == 1 and "no such configuration" in r.stderr
