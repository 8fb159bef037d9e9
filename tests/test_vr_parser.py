"""The VR raw-stream parser (OpenVRDevice.handle_raw -> vr_mapping) from recorded bags.

The bags are made by tests/data/make_vr_bags.py, which says what motion each one contains.
"""

import logging
import math
import os
from typing import Any, Dict, List, Optional

import numpy as np
import pytest

from telemoma.channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand
from telemoma.devices.base import DeviceError
from telemoma.devices.replay import read_bag
from telemoma.devices.vr import OpenVRDevice
from telemoma.devices.vr_mapping import VR_RAW_TOPICS, VRMapper, VRMappingParams

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
ALL = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"]


def feed(bag: str, params: Optional[Dict[str, Any]] = None, parts: Optional[List[str]] = None) -> List[Any]:
    """Every sample the device emits for a bag, fed with the bag's own clock."""
    out: List[Any] = []
    dev = OpenVRDevice("vr", parts or ALL, params or {}, out.append)
    prefix = "/telemoma/raw/vr/"
    msgs = read_bag(os.path.join(DATA, bag), {prefix + t: ty for t, ty in VR_RAW_TOPICS.items()})
    for topic, msg, t in msgs:
        dev.handle_raw(topic[len(prefix):], msg, t - 900.0)
    return out


def arm(samples: List[Any], side: str) -> List[ArmCommand]:
    return [s for s in samples if isinstance(s, ArmCommand) and s.side == side]


def total(cmds: List[ArmCommand]) -> np.ndarray:
    return np.sum([c.delta for c in cmds if c.engaged], axis=0)


def test_follows_only_while_gripped_and_reanchors_without_jump():
    right = arm(feed("vr_reanchor.bag"), "right")
    moved = total(right)
    # grip held: forward 0.10 (VR -z) + up 0.05 (VR +y) + 0.2 rad yaw; the 0.05 m before the grip and the
    # 0.3 m moved while released are not followed, and gripping again far away does not jump.
    assert moved[:3] == pytest.approx([0.10, 0.0, 0.05], abs=2e-3)
    assert moved[3:] == pytest.approx([0.0, 0.0, 0.2], abs=5e-3)
    assert max(np.linalg.norm(c.delta[:3]) for c in right) < 0.01
    engaged = [c.engaged for c in right]
    rises = sum(1 for a, b in zip(engaged, engaged[1:]) if b and not a)
    assert rises == 2
    # the first engaged sample of each engage carries no motion: the channel re-anchors on it
    firsts = [b for a, b in zip(right, right[1:]) if b.engaged and not a.engaged]
    assert all(np.all(c.delta == 0) for c in firsts)


def test_gains_scale_translation_and_rotation_separately():
    moved = total(arm(feed("vr_reanchor.bag", {"gain": 2.0, "rot_gain": 0.5}), "right"))
    assert moved[:3] == pytest.approx([0.20, 0.0, 0.10], abs=4e-3)
    assert moved[5] == pytest.approx(0.1, abs=3e-3)


def test_gripper_proportional_and_toggle():
    prop = [s.opening for s in feed("vr_reanchor.bag") if isinstance(s, GripperCommand) and s.side == "right"]
    assert min(prop) == 0.0 and prop[-1] == 1.0  # follows 1 - trigger
    tog = [s.opening for s in feed("vr_reanchor.bag", {"gripper_mode": "toggle"})
           if isinstance(s, GripperCommand) and s.side == "right"]
    changes = [b for a, b in zip(tog, tog[1:]) if a != b]
    assert tog[0] == 1.0 and changes == [0.0, 1.0, 0.0]  # three clicks: close, open, close


def test_lost_tracking_disengages_once_and_resumes_without_jump(caplog):
    with caplog.at_level(logging.WARNING, logger="telemoma.device.vr"):
        left = arm(feed("vr_lost_tracking.bag"), "left")
    lost_logs = [r for r in caplog.records if "lost tracking" in r.getMessage()]
    assert len(lost_logs) == 1, [r.getMessage() for r in caplog.records]
    engaged = [c.engaged for c in left]
    assert engaged.count(False) == 15  # the 0.3 s of NaN poses at 50 Hz
    moved = total(left)
    assert moved[:3] == pytest.approx([0.0, 0.06, 0.0], abs=2e-3)  # the 0.2 m reappearance is not followed


def test_sticks_drive_base_and_torso_with_dead_zone_and_menu_realigns():
    samples = feed("vr_sticks_menu.bag")
    base = [s for s in samples if isinstance(s, BaseCommand)]
    vmax = VRMappingParams().base_max_vel
    dz = VRMappingParams().stick_deadzone
    first = base[5].twist  # left stick forward + half right
    assert first == pytest.approx([vmax[0], -(0.5 - dz) / (1 - dz) * vmax[1], 0.0], abs=1e-6)
    yaw = base[int(0.7 * 50) * 2].twist  # right stick full left -> turn left (+wz)
    assert yaw == pytest.approx([0.0, 0.0, vmax[2]], abs=1e-6)
    in_dz = [s.twist for s in base if 1.0 + 100 < s.stamp < 1.2 + 100 - 0.04]
    assert in_dz and all(np.all(t == 0) for t in in_dz)
    torso = sum(s.delta for s in samples if isinstance(s, TorsoCommand))
    assert torso == pytest.approx(0.5 * VRMappingParams().torso_speed, abs=2e-3)
    # after the menu press the headset's heading (VR +x) is forward: moving along VR +x drives robot +x
    moved = total(arm(samples, "right"))
    assert moved[:3] == pytest.approx([0.10, 0.0, 0.0], abs=2e-3)


def test_assigned_parts_only():
    out: List[Any] = []
    dev = OpenVRDevice("vr", ["left_arm", "right_arm"], {}, out.append)
    # Device.emit filters, the device's own emit list only sees what it may drive
    got: List[Any] = []
    dev._emit = got.append
    prefix = "/telemoma/raw/vr/"
    topics = {prefix + x: ty for x, ty in VR_RAW_TOPICS.items()}
    for topic, msg, t in read_bag(os.path.join(DATA, "vr_sticks_menu.bag"), topics):
        dev.handle_raw(topic[len(prefix):], msg, t)
    assert got and {s.part for s in got} == {"left_arm", "right_arm"}


def test_bad_params_and_topics_are_clear_errors():
    with pytest.raises(DeviceError, match="params.gripper_mode"):
        OpenVRDevice("vr", ALL, {"gripper_mode": "grab"}, lambda s: None)
    with pytest.raises(DeviceError, match="unknown params gian"):
        OpenVRDevice("vr", ALL, {"gian": 2.0}, lambda s: None)
    with pytest.raises(DeviceError, match="params.gain"):
        OpenVRDevice("vr", ALL, {"gain": float("nan")}, lambda s: None)
    dev = OpenVRDevice("vr", ALL, {}, lambda s: None)
    with pytest.raises(DeviceError, match="not a VR raw topic"):
        dev.handle_raw("left/twist", object(), 1.0)
    with pytest.raises(DeviceError, match="not a geometry_msgs/PoseStamped"):
        dev.handle_raw("left/pose", object(), 1.0)


def test_garbage_joy_reading_disengages_and_stops_base(caplog):
    out: List[Any] = []
    m = VRMapper("vr", VRMappingParams(), out.append, logging.getLogger("telemoma.device.vr"))
    q = (0.0, 0.0, 0.0, 1.0)
    m.on_joy("right", [0, 1, 0, 0], [1, 0, 0, 0, 0, 0], 1.0)
    m.on_pose("right", (0, 1, 0), q, 1.0)
    m.on_joy("left", [0, 0, 0, 1.0], [0] * 6, 1.01)
    m.on_pose("right", (0, 1, -0.01), q, 1.02)
    assert out[-1].engaged and out[-1].delta[0] == pytest.approx(0.01)
    assert any(isinstance(s, BaseCommand) and s.twist[0] > 0 for s in out)
    out.clear()
    with caplog.at_level(logging.WARNING):
        m.on_joy("left", [0, 0, 0, math.nan], [0] * 6, 1.03)
        m.on_joy("right", [0, 1], [1], 1.03)
    assert "bad button/axis reading" in caplog.text
    assert [s.engaged for s in out if isinstance(s, ArmCommand)] == [False, False]
    assert all(np.all(s.twist == 0) for s in out if isinstance(s, BaseCommand))
    m.on_pose("right", (0, 1, -0.05), q, 1.04)
    assert not out[-1].engaged  # no valid grip reading: the arm stays still


def test_pose_gap_reanchors_instead_of_replaying_motion():
    out: List[Any] = []
    m = VRMapper("vr", VRMappingParams(), out.append, logging.getLogger("t"))
    q = (0.0, 0.0, 0.0, 1.0)
    for k in range(3):
        m.on_joy("right", [0, 1, 0, 0], [1, 0, 0, 0, 0, 0], 1.0 + k * 0.02)
        m.on_pose("right", (0, 1, -0.01 * k), q, 1.0 + k * 0.02)
    # half a second of silence (stream stalled), hand moved 10 cm meanwhile
    m.on_joy("right", [0, 1, 0, 0], [1, 0, 0, 0, 0, 0], 1.55)
    m.on_pose("right", (0, 1, -0.12), q, 1.55)
    assert out[-1].engaged and np.all(out[-1].delta == 0)
