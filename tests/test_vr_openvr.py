"""OpenVR: the init error becomes advice, controller states become the raw stream, and a recorded
stream replayed at its own pace drives a real Channel."""

import math
import os
import time

import numpy as np
import openvr
import pytest

from conftest import wait_for
from telemoma.channel.assignment import parse_assignment
from telemoma.channel.consolidate import Channel
from telemoma.devices.base import DeviceError
from telemoma.devices.replay import start_device
from telemoma.devices.vr import (
    QUEST,
    VIVE,
    OpenVRDevice,
    explain_init_error,
    joy_from_controller_state,
    pose_from_matrix34,
)
from telemoma.frames import matrix_from_quat
from telemoma.robots import load_profile

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def test_probe_and_start_explain_missing_steamvr():
    p = OpenVRDevice.probe()
    assert p.kind == "vr"
    assert p.present is False
    assert "SteamVR" in p.message and "Install" in p.message
    dev = OpenVRDevice("vr", ["left_arm"], {}, lambda s: None)
    with pytest.raises(DeviceError, match="SteamVR"):
        dev.start()
    dev.stop()  # safe after a failed start


def test_every_init_error_gets_advice():
    for name in ("InitError_Init_HmdNotFound", "InitError_Init_NoServerForBackgroundApp",
                 "InitError_Init_WebServerFailed"):
        exc = getattr(openvr.error_code, name)("")
        msg = explain_init_error(exc)
        assert msg.startswith("VR (OpenVR) is not available: ")
        assert ("headset" in msg) or ("SteamVR" in msg)
    assert "not running" in explain_init_error(openvr.error_code.InitError_Init_NoServerForBackgroundApp(""))


def _state(pressed=0, touched=0, axes=()):
    s = openvr.VRControllerState_t()
    s.ulButtonPressed, s.ulButtonTouched = pressed, touched
    for i, (x, y) in enumerate(axes):
        s.rAxis[i].x, s.rAxis[i].y = x, y
    return s


def test_vive_trackpad_layout():
    bit = lambda b: 1 << b  # noqa: E731
    s = _state(pressed=bit(openvr.k_EButton_Grip) | bit(openvr.k_EButton_ApplicationMenu),
               touched=bit(openvr.k_EButton_SteamVR_Touchpad), axes=[(0.3, -0.6), (0.7, 0.0)])
    axes, buttons = joy_from_controller_state(openvr, s, VIVE)
    assert axes == pytest.approx([0.7, 1.0, 0.3, -0.6])
    assert buttons == [1, 0, 1, 0, 0, 0]
    # an untouched trackpad's last position is not a command
    axes, _ = joy_from_controller_state(openvr, _state(axes=[(0.3, -0.6), (0.0, 0.0)]), VIVE)
    assert axes[2:] == [0.0, 0.0]


def test_quest_joystick_layout():
    bit = lambda b: 1 << b  # noqa: E731
    s = _state(pressed=bit(openvr.k_EButton_A) | bit(openvr.k_EButton_SteamVR_Trigger),
               axes=[(-1.0, 0.5), (0.95, 0.0), (0.8, 0.0)])
    axes, buttons = joy_from_controller_state(openvr, s, QUEST)
    assert axes == pytest.approx([0.95, 0.8, -1.0, 0.5])
    assert buttons == [1, 1, 0, 0, 1, 0]  # analog grip 0.8 counts as held


def test_pose_from_openvr_matrix():
    m = openvr.HmdMatrix34_t()
    q = np.array([0.0, math.sin(0.3), 0.0, math.cos(0.3)])
    r = matrix_from_quat(q)
    for i in range(3):
        for j in range(3):
            m.m[i][j] = r[i, j]
        m.m[i][3] = (0.1, 1.2, -0.4)[i]
    pos, quat = pose_from_matrix34(m.m)
    assert pos == pytest.approx([0.1, 1.2, -0.4])
    assert abs(float(np.dot(quat, q))) == pytest.approx(1.0, abs=1e-6)


def test_recorded_session_drives_channel_at_recorded_pace():
    a = parse_assignment("""
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params: {{source: bag, bag: {}, rate: 2.0, gripper_mode: toggle}}
""".format(os.path.join(DATA, "vr_reanchor.bag")))
    profile = load_profile("tiago")
    ch = Channel(profile, a, rate_hz=100.0)
    dev = OpenVRDevice("vr", list(a.devices["vr"].parts), a.devices["vr"].params, ch.submit)
    rep = start_device(dev)
    assert rep is not None
    moved = np.zeros(6)
    reanchors = 0
    grippers = []
    deadline = time.monotonic() + rep.duration + 2.0
    while not rep.finished.is_set() and time.monotonic() < deadline:
        act = ch.consolidate()
        moved += act.arms["right"].delta
        reanchors += act.arms["right"].reanchor
        grippers.append(act.grippers["right"])
        time.sleep(0.01)
    rep.stop()
    assert moved[:3] == pytest.approx([0.10, 0.0, 0.05], abs=5e-3)
    assert moved[5] == pytest.approx(0.2, abs=1e-2)
    assert reanchors == 2
    seen = [g for g in grippers if g is not None]
    assert seen[-1] == 0.0 and 1.0 in seen
    # the stream ended: once its staleness timeouts pass (their timing is test_channel's, on a virtual
    # clock), the arm holds and the base stops; nothing is replayed
    wait_for(lambda: (lambda a: a.arms["right"].mode == "hold" and np.all(a.base == 0))(ch.consolidate()), 3,
             what="the arm to hold and the base to stop after the stream ended")
