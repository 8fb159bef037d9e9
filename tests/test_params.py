"""The one parameter schema: every device type, robot profile and robot option is validated by it,
a misspelt key is an error with the config's file:line (in `teleop --check` too), NaN/inf and
out-of-range values are refused, and the README's device tables are what the declarations say."""

import math
import os
import re
import subprocess
import sys

import pytest

from telemoma.channel.assignment import parse_assignment
from telemoma.config import ConfigError, ParamError
from telemoma.config.params import Rule, Schema, flag, integer, number, section, vector
from telemoma.devices.build import build_devices, check_devices
from telemoma.devices.cli import params_text
from telemoma.devices.registry import DEVICE_TYPES
from telemoma.paths import project_root
from telemoma.robots.profile import load_profile

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")
ALL = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso", "head"]

# ------------------------------------------------------------------------------ the validator

S = Schema(number("gain", 1.0, 0.0, 10.0), integer("port", 8443, 0, 65535), flag("on", False),
           vector("vmax", [0.3, 0.3, 0.6], 3, above=0.0),
           section("gains", Schema(number("arm", 0.1, above=0.0, hi=5.0))),
           rules=[Rule("gain", "must not be 7", lambda v: v["gain"] != 7)])


def test_defaults_conversion_and_nested_paths() -> None:
    v = S.validate({"gain": 2, "vmax": [1, 1, 1]})
    assert v["gain"] == 2.0 and isinstance(v["gain"], float) and v["vmax"] == (1.0, 1.0, 1.0)
    assert v["port"] == 8443 and v["gains"] == {"arm": 0.1} and v["on"] is False
    v["gains"]["arm"] = 3.0
    assert S.validate({})["gains"] == {"arm": 0.1}  # defaults are not shared between validations


@pytest.mark.parametrize("values,keys,text", [
    ({"gian": 2.0}, ("params", "gian"), "unknown parameter 'gian'; did you mean 'gain'?"),
    ({"gain": math.nan}, ("params", "gain"), "params.gain: expected a finite number in [0, 10], got nan"),
    ({"gain": math.inf}, ("params", "gain"), "finite number"),
    ({"gain": -3}, ("params", "gain"), "gain must be in [0, 10], got -3"),
    ({"gain": True}, ("params", "gain"), "expected a number"),
    ({"gain": 7}, ("params", "gain"), "params.gain: must not be 7"),
    ({"port": 80.5}, ("params", "port"), "expected an integer"),
    ({"on": "yes"}, ("params", "on"), "expected true or false"),
    ({"vmax": [math.nan, 0.3, 0.6]}, ("params", "vmax"), "finite numbers > 0"),
    ({"vmax": [0.3, 0.6]}, ("params", "vmax"), "a list of 3 numbers"),
    ({"gains": {"amr": 1}}, ("params", "gains", "amr"), "params.gains: unknown key 'amr'"),
    ({"gains": {"arm": math.inf}}, ("params", "gains", "arm"), "params.gains.arm: expected a finite number"),
    ({"gains": [1]}, ("params", "gains"), "params.gains: expected a mapping"),
])
def test_bad_values_are_errors_naming_the_key(values, keys, text) -> None:
    with pytest.raises(ParamError) as err:
        S.validate(values, ("params",))
    assert err.value.keys == keys and text in str(err.value), str(err.value)


# ------------------------------------------------------------------------------ every device type

FRAMES = "[{name: box, id: 0x101, dlc: 1, timeout: 0.1, signals: {estop: {byte: 0}}}]"
# type -> (parts, params lines that make a valid device); each gets a misspelt key added
DEVICES = {
    "vr": (ALL[:6], ["rate_hz: 90"]),
    "quest_web": (ALL[:6], ["gain: 1.0"]),
    "phone": (["right_arm", "right_gripper"], ["port: 8443"]),
    "vision": (["base", "torso"], ["camera: realsense"]),
    "keyboard": (["base", "head"], ["rate_hz: 50"]),
    "spacemouse": (["left_arm", "base"], ["dead_zone: 0.1"]),
    "can": ([], [f"frames: {FRAMES}"]),
    "scripted": (["base"], ["rate_hz: 50"]),
}


def _config(kind: str, extra: str) -> str:
    parts, lines = DEVICES[kind]
    body = "".join(f"      {ln}\n" for ln in lines + [extra])
    return f"devices:\n  dev:\n    type: {kind}\n    parts: [{', '.join(parts)}]\n    params:\n{body}"


def test_the_table_covers_every_device_type() -> None:
    assert set(DEVICES) == set(DEVICE_TYPES)


@pytest.mark.parametrize("kind", sorted(DEVICES))
def test_misspelt_param_is_an_error_with_file_and_line(kind: str) -> None:
    ok = parse_assignment(_config(kind, "rate: 1.0"), "cfg.yaml")
    assert check_devices(ok, set(ALL)) == []
    a = parse_assignment(_config(kind, "reet_hz: 5"), "cfg.yaml")  # line 7: the misspelt key
    errors = check_devices(a, set(ALL))
    assert len(errors) == 1 and errors[0].startswith(f"cfg.yaml:7: {kind} device: "), errors
    assert "unknown parameter 'reet_hz'" in errors[0] and errors[0].endswith("(device dev)")
    with pytest.raises(ConfigError, match=rf"^cfg.yaml:7: {kind} device: unknown params reet_hz"):
        build_devices(a, set(ALL), lambda s: None)  # the live path says the same


@pytest.mark.parametrize("kind,extra,line,text", [
    ("vr", "gain: -3", 7, "vr device: gain must be in [0, 10], got -3"),
    ("vr", "base_max_vel: [.nan, 0.3, 0.6]", 7, "params.base_max_vel: expected a list of 3 finite numbers"),
    ("quest_web", "silence_ms: .inf", 7, "params.silence_ms: expected a finite number"),
    ("phone", "token: short", 7, "params.token: a token must be 8-256"),
    ("keyboard", "keymap: nosuchkeymap", 7, "params.keymap: no key map 'nosuchkeymap'"),
    ("keyboard", "speeds: {base_linear: .nan}", 7, "params.speeds.base_linear: expected a finite number"),
    ("spacemouse", "gains: {arm_linear: .inf}", 7, "params.gains.arm_linear: expected a finite number"),
    ("can", "reconnect_s: .nan", 7, "params.reconnect_s: expected a finite number"),
    ("can", "reconnect_s: 0", 7, "reconnect_s must be in [0.05, 60], got 0"),
    ("vision", "mapping: {arm_gain: .nan}", 7, "params.mapping.arm_gain: expected a finite number"),
    ("scripted", "base_twist: [.inf, 0, 0]", 7, "params.base_twist: expected a list of 3 finite numbers"),
])
def test_bad_values_are_errors_with_file_and_line(kind, extra, line, text) -> None:
    errors = check_devices(parse_assignment(_config(kind, extra), "cfg.yaml"), set(ALL))
    assert len(errors) == 1 and errors[0].startswith(f"cfg.yaml:{line}: ") and text in errors[0], errors


def test_teleop_check_reports_device_params_with_file_and_line(tmp_path) -> None:
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("devices:\n  keys:\n    type: keyboard\n    parts: [base]\n    params:\n      keymap: nosuchkeymap\n"
                   "  vr:\n    type: vr\n    parts: [left_arm]\n    params:\n      gain: -3\n")
    r = subprocess.run([TELEMOMA, "-q", "teleop", "--robot", "tiago", "--config", str(cfg), "--check"],
                       capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert r.returncode == 1, r.stdout + r.stderr
    assert f"error: {cfg}:6: keyboard device: params.keymap: no key map 'nosuchkeymap'" in r.stderr, r.stderr
    assert f"error: {cfg}:11: vr device: gain must be in [0, 10], got -3 (device vr)" in r.stderr, r.stderr


# ------------------------------------------------------------------------------ robot profiles and options

PROFILE = "name: r\narms: [left]\nbase: omni\ntorso: true\nhead: false\nlimits:\n  {}\ntimeouts:\n  {}\n"


@pytest.mark.parametrize("limits,timeouts,text", [
    ("base_max_vel: [.nan, 0.5, 1.0]", "base: 0.2", r"r.yaml:7: limits.base_max_vel: expected a list of 3 finite"),
    ("base_max_vel: [.inf, 0.5, 1.0]", "base: 0.2", r"r.yaml:7: limits.base_max_vel: expected a list of 3 finite"),
    ("ee_step_m: .inf", "base: 0.2", r"r.yaml:7: limits.ee_step_m: expected a finite number"),
    ("ee_step_m: 0.01", "base: .inf", r"r.yaml:9: timeouts.base: expected a finite number"),
    ("ee_step_m: 0.01", "base: .nan", r"r.yaml:9: timeouts.base: expected a finite number"),
    ("ee_step_rad: 4.0", "base: 0.2", r"r.yaml:7: limits.ee_step_rad must be in \(0, 3.14159\d*\], got 4.0"),
    ("base_max_acc: [1, 1, 60]", "base: 0.2", r"r.yaml:7: limits.base_max_acc must be in \(0, 50\], got \[1, 1, 60\]"),
    ("torso_range: [0.3, 0.1]", "base: 0.2", r"r.yaml:7: limits.torso_range: lower must be < upper"),
    ("ee_step: 0.01", "base: 0.2", r"r.yaml:7: limits: unknown key 'ee_step'.*did you mean 'ee_step_m'"),
])
def test_profiles_refuse_nan_inf_and_out_of_range(tmp_path, limits, timeouts, text) -> None:
    p = tmp_path / "r.yaml"
    p.write_text(PROFILE.format(limits, timeouts))
    with pytest.raises(ConfigError, match=text):
        load_profile("r", str(p))


def test_bundled_profiles_load() -> None:
    for robot in ("tiago", "hsr", "fetch"):
        prof = load_profile(robot)
        assert all(math.isfinite(x) and x > 0 for x in prof.limits.base_max_vel)


def test_robot_options_refuse_unknown_keys_and_nan() -> None:
    from telemoma.robots import RobotError
    from telemoma.robots.options import resolve

    spec = {"horizon_s": (0.05, None), "publish": ("sync", ("sync", "queued")), "gripper_open": (0.1, None)}
    assert resolve(spec, {"publish": "queued"}, {"horizon_s": 0.1}, "x") == \
        {"horizon_s": 0.1, "publish": "queued", "gripper_open": 0.1}
    for iface, opts, text in [({"gripper_open": math.nan}, {}, "interface 'gripper_open' must be a finite number"),
                              ({}, {"horizn_s": 1.0}, "unknown option key 'horizn_s' (did you mean 'horizon_s'?)"),
                              ({}, {"horizon_s": -1.0}, "option 'horizon_s' must be > 0, got -1.0"),
                              ({"publish": "later"}, {}, "interface 'publish' must be one of ['sync', 'queued']")]:
        with pytest.raises(RobotError, match=re.escape(text)):
            resolve(spec, iface, opts, "x")


# ------------------------------------------------------------------------------ printed and documented

def test_devices_params_prints_the_declarations() -> None:
    r = subprocess.run([TELEMOMA, "devices", "--params", "keyboard"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "keymap" in r.stdout and "rate_hz" in r.stdout and "in [5, 500]" in r.stdout
    assert subprocess.run([TELEMOMA, "devices", "--params", "hovercraft"], capture_output=True,
                          timeout=120).returncode == 2


def test_readme_device_tables_are_generated_from_the_declarations() -> None:
    text = open(os.path.join(project_root(), "README.md"), encoding="utf-8").read()
    m = re.search(r"<!-- device-params:begin[^>]*-->\n(.*?)<!-- device-params:end -->", text, re.S)
    assert m, "README.md has no generated device-params section"
    assert m.group(1) == params_text(list(DEVICE_TYPES), markdown=True), \
        "README.md's device tables are stale: paste `telemoma devices --params all --markdown` between the markers"
