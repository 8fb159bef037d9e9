"""The teleop node's settings without ROS: flags > private parameters > YAML files, the errors, the
tree written back as "in force", the start/end conditions, the status text, camera specs and the
robot-description check."""

import logging

import numpy as np
import pytest

from telemoma.channel.schema import Action, ArmAction
from telemoma.config import ConfigError
from telemoma.node.conditions import Condition, Conditions
from telemoma.node.description import mismatch, robot_of
from telemoma.node.monitor import PartState, Snapshot
from telemoma.node.params import argv_params, resolve
from telemoma.node.statusline import status_text

NODE = "/telemoma_teleop"


def test_command_line_parameters_are_parsed_like_rospy():
    p = argv_params(["_rate:=50", "__name:=x", "/key_vel:=/foo", "_devices/vr/gain:=2.5", "_profile:={a: 1}",
                     "_config:=scripted"])
    assert p == {"rate": 50, "devices": {"vr": {"gain": 2.5}}, "profile": {"a": 1}, "config": "scripted"}


def test_parameters_fill_in_what_the_flags_do_not_give():
    s = resolve(None, None, None, None, {"robot": "hsr", "config": "scripted", "rate": 50}, NODE)
    assert (s.robot, s.rate_hz, s.profile.name) == ("hsr", 50.0, "hsr")
    assert s.assignment.path.endswith("configs/scripted.yaml")
    # a flag wins over the parameter
    s = resolve("fetch", None, 20.0, None, {"robot": "hsr", "config": "scripted", "rate": 50}, NODE)
    assert (s.robot, s.rate_hz) == ("fetch", 20.0)


def test_without_a_rate_the_configs_rate_hz_is_in_force(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("rate_hz: 40\ndevices:\n  s:\n    type: scripted\n    parts: [base]\n")
    assert resolve("tiago", str(cfg), None, None, {}, NODE).rate_hz == 40.0


@pytest.mark.parametrize("private, message", [
    ({"robot": "tiago", "config": "scripted", "rate": 5000}, "parameter /telemoma_teleop/rate: the control rate "
                                                            "must be a number of Hz in [1, 1000], got 5000"),
    ({"robot": "tiago", "config": "scripted", "rate": 0}, "got 0"),
    ({"robot": "tiago", "config": "scripted", "rate": "fast"}, "got 'fast'"),
    ({"robot": "tiago", "config": "scripted", "rat": 50}, "parameter /telemoma_teleop/rat: unknown parameter"),
    ({"config": "scripted"}, "no robot: give --robot {tiago,hsr,fetch} or set the parameter /telemoma_teleop/robot"),
    ({"robot": "pr2", "config": "scripted"}, "parameter /telemoma_teleop/robot: unknown robot 'pr2'"),
    ({"robot": "tiago"}, "no device assignment"),
    ({"robot": "tiago", "config": "scripted", "devices": {"vr": {"gain": 2}}},
     "parameter /telemoma_teleop/devices/vr: /"),
    ({"robot": "tiago", "config": "scripted", "devices": {"script": 3}},
     "parameter /telemoma_teleop/devices/script: expected a mapping"),
    ({"robot": "tiago", "config": {"devices": {"k": {"type": "keyboard", "parts": ["wings"]}}}},
     "parameter /telemoma_teleop/config: device 'k': unknown part 'wings'"),
    ({"robot": "tiago", "config": "scripted", "profile": {"limits": {"ee_step_m": -1}}},
     "parameter /telemoma_teleop/profile (over "),
    ({"robot": "tiago", "config": "scripted", "profile": "no_such_profile"}, "no_such_profile: no such robot profile"),
])
def test_bad_parameters_are_clear_errors(private, message):
    with pytest.raises(ConfigError) as e:
        resolve(None, None, None, None, private, NODE)
    assert message in str(e.value)


def test_a_bad_config_file_still_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("devices:\n  x:\n    type: scripted\n    parts: [base, fins]\n")
    with pytest.raises(ConfigError, match=r"bad.yaml:4: device 'x': unknown part 'fins'"):
        resolve(None, None, None, None, {"robot": "tiago", "config": str(bad)}, NODE)


def test_inline_config_device_overrides_and_profile_mapping():
    private = {"robot": "tiago", "config": {"rate_hz": 30, "devices": {"s": {"type": "scripted", "parts": ["base"],
                                                                          "params": {"rate_hz": 50}}}},
               "devices": {"s": {"rate_hz": 20, "base_twist": [0.2, 0, 0]}},
               "profile": {"interface": {"gripper": "pal-gripper"}, "timeouts": {"base": 0.1}}}
    s = resolve(None, None, None, None, private, NODE)
    assert s.rate_hz == 30.0
    assert s.assignment.devices["s"].params == {"rate_hz": 20, "base_twist": [0.2, 0, 0]}
    assert s.overridden["s"] == {"rate_hz": "parameter /telemoma_teleop/devices/s/rate_hz",
                                 "base_twist": "parameter /telemoma_teleop/devices/s/base_twist"}
    assert s.profile.interface["gripper"] == "pal-gripper" and s.profile.timeouts.base == 0.1
    assert s.profile.limits.ee_step_m == 0.01  # the rest is the file's
    tree = s.in_force()
    assert tree["rate"] == 30.0 and tree["devices"]["s"]["rate_hz"] == 20
    assert tree["profile"]["interface"]["gripper"] == "pal-gripper"
    assert tree["config_file"] == "parameter /telemoma_teleop/config"


def test_in_force_tree_has_no_null_values(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("devices:\n  s:\n    type: scripted\n    parts: [base]\n    params: {base_twist: null}\n")
    tree = resolve("tiago", str(cfg), None, None, {}, NODE).in_force()
    assert tree["devices"]["s"] == {}  # XML-RPC has no null: left out


def test_a_condition_is_said_when_it_starts_and_when_it_ends_every_time(caplog):
    t = [0.0]
    c = Condition(logging.getLogger("telemoma.test"), "%s went silent", "%s back after %.1f s", clock=lambda: t[0])
    with caplog.at_level(logging.INFO, logger="telemoma.test"):
        for start, end in ((1.0, 1.5), (3.0, 5.0)):
            t[0] = start
            assert c.update(True, "base") and not c.update(True, "base")
            t[0] = end
            assert c.update(False)
    lines = [r.getMessage() for r in caplog.records]
    assert lines == ["base went silent", "base back after 0.5 s", "base went silent", "base back after 2.0 s"]
    assert [r.levelname for r in caplog.records] == ["WARNING", "INFO", "WARNING", "INFO"]
    many = Conditions(logging.getLogger("telemoma.test"), "%s stale", "%s back %.1f")
    assert not many.update("x", False) and many.update("x", True) and many.active("x")


def test_monitor_tracks_stale_parts_until_their_stream_returns():
    from telemoma.channel.assignment import load_assignment
    from telemoma.node.monitor import Monitor
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession

    profile = load_profile("tiago")
    session = TeleopSession(load_assignment("scripted"), profile, create_robot(profile, dry_run=True), 100.0)
    m = Monitor(session)

    def action(stale=(), sources=(), engaged=False, clamped=False):
        arms = {s: ArmAction(engaged=engaged, clamped=clamped) for s in ("left", "right")}
        return Action(stamp=1.0, arms=arms, grippers={}, base=np.zeros(3), stale=tuple(stale),
                      sources={p: "script" for p in sources})

    m.on_tick(action(sources=("base", "left_arm"), engaged=True, clamped=True))
    snap = {p.part: p for p in m.snapshot().parts}
    assert snap["base"].source == "script" and not snap["base"].stale
    assert snap["left_arm"].engaged and snap["left_arm"].clamped and snap["left_arm"].owner == "script"
    m.on_tick(action(stale=("base",)))
    m.on_tick(action())  # the tick after: no longer in Action.stale, still stale until commands return
    assert {p.part: p for p in m.snapshot().parts}["base"].stale
    m.on_tick(action(sources=("base",)))
    assert not {p.part: p for p in m.snapshot().parts}["base"].stale


def _snap(**kw):
    parts = [PartState("left_arm", "vr", "vr", True, False, True), PartState("base", "kb", "", False, True),
             PartState("head", "")]
    d = dict(stamp=0.0, ticks=10, overruns=0, rate_hz=99.5, nominal_hz=100.0, estopped=False, estop_source="",
             latency_ms=1.25, parts=parts)
    d.update(kw)
    return Snapshot(**d)


def test_status_text_shows_rate_parts_estop_and_latency():
    text = status_text(_snap())
    assert text == " 99.5 Hz | L-arm vr:ENGAGED+clamp | base kb:STALE | e-stop off | lat 1.2 ms"
    assert "E-STOP" in status_text(_snap(estopped=True, estop_source="x"))
    assert "REC /tmp/a.bag" in status_text(_snap(recording="/tmp/a.bag"))


def test_description_of_another_robot_is_named():
    hsr = '<?xml version="1.0"?>\n<robot name="hsrb">\n<link name="base_footprint"/></robot>'
    assert robot_of(hsr) == "hsr"
    msg = mismatch(hsr, "tiago", "/robot_description")
    assert "/robot_description describes a hsr (URDF robot name 'hsrb'), not a tiago" in msg
    assert "telemoma sim --robot tiago" in msg and "--robot hsr" in msg
    assert mismatch(hsr, "hsr", "/robot_description") is None
    assert mismatch('<robot name="my_arm"/>', "tiago", "/robot_description") is None  # unknown: not judged


@pytest.mark.parametrize("spec", ["webcam0", "foo:bar", "usb:0", "camera"])
def test_unknown_camera_sources_list_the_valid_ones(spec):
    from telemoma.devices.vision.camera import CameraError, open_source

    with pytest.raises(CameraError) as e:
        open_source(spec)
    assert f"unknown camera source {spec!r}; valid: realsense[:SERIAL], webcam[:N" in str(e.value)
    assert "ros:NAMESPACE, bag:PATH, file:PATH" in str(e.value)


def test_webcam_specs_and_parameters():
    from telemoma.devices.vision.camera import CameraError, open_source
    from telemoma.devices.vision.webcam import WebcamSource

    src = open_source("webcam:3", {"depth_m": 1.5, "width": 320, "height": 240})
    assert isinstance(src, WebcamSource) and src.device == 3 and src.depth_m == 1.5
    assert open_source("webcam").device == 0
    assert open_source("webcam:/dev/video7").device == "/dev/video7"
    for bad, params in (("webcam:front", {}), ("webcam", {"depth_m": 50}), ("webcam", {"fps": 0})):
        with pytest.raises(CameraError):
            open_source(bad, params)
    with pytest.raises(CameraError, match="/dev/video99 does not exist"):
        open_source("webcam:/dev/video99").start()
