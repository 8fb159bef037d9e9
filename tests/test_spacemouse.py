"""SpaceMouse device: the recorded session (dead zone, gains, mode switching, gripper toggling,
unplug -> hold), HID report decoding, device selection, and a missing device at start."""

import logging
import os
import time
from typing import List

import numpy as np
import pytest

from conftest import wait_for
from telemoma.channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand
from telemoma.devices.base import DeviceError
from telemoma.devices.replay import read_bag
from telemoma.devices.spacemouse import SpaceMouseDevice, apply_dead_zone, known_models

DATA = os.path.join(os.path.dirname(__file__), "data")
BAG = os.path.join(DATA, "spacemouse_session.bag")
PREFIX = "/telemoma/raw/spacemouse/"
ALL = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"]


def replay(params, parts=ALL):
    """Feed the recorded stream through handle_raw on the bag's own clock (seconds from its start)."""
    samples: List[object] = []
    dev = SpaceMouseDevice("mouse", parts, params, samples.append)
    msgs = read_bag(BAG, {PREFIX + t: ty for t, ty in SpaceMouseDevice.RAW_TOPICS.items()})
    t0 = msgs[0][2]
    for topic, msg, tb in msgs:
        dev.handle_raw(topic[len(PREFIX):], msg, 100.0 + tb - t0)
    return dev, samples


def window(samples, cls, t0, t1, pred=lambda s: True):
    return [s for s in samples if isinstance(s, cls) and t0 <= s.stamp - 100.0 < t1 and pred(s)]


def arm_sum(samples, side, t0, t1):
    return sum((s.delta for s in window(samples, ArmCommand, t0, t1, lambda s: s.side == side)), np.zeros(6))


def test_dead_zone_rescales_from_its_edge() -> None:
    out = apply_dead_zone(np.array([0.05, -0.05, 0.54, -0.54, 1.0, 1.5]), 0.08)
    assert out[0] == 0.0 and out[1] == 0.0
    assert out[2] == pytest.approx(0.5) and out[3] == pytest.approx(-0.5)
    assert out[4] == pytest.approx(1.0) and out[5] == 1.0  # clipped


def test_recorded_dead_zone_and_gain() -> None:
    dev, samples = replay({})
    assert np.allclose(arm_sum(samples, "left", 0.0, 1.0), 0)  # rest, then inside the dead zone
    moved = arm_sum(samples, "left", 1.0, 2.0)
    gain = dev.gains["arm_linear"]
    assert moved[0] == pytest.approx(0.5 * gain * 1.0, rel=0.05)  # (0.54-0.08)/0.92 = 0.5 of full speed
    assert np.allclose(moved[1:], 0)
    dev2, samples2 = replay({"gains": {"arm_linear": 0.2}, "dead_zone": 0.0})
    assert arm_sum(samples2, "left", 1.0, 2.0)[0] == pytest.approx(0.54 * 0.2, rel=0.05)
    assert arm_sum(samples2, "left", 0.5, 1.0)[0] == pytest.approx(0.04 * 0.2 * 0.5, rel=0.1)


def test_recorded_gripper_toggle_and_mode_switching() -> None:
    dev, samples = replay({})
    grips = window(samples, GripperCommand, 0.0, 5.1)
    assert grips and grips[0].stamp - 100.0 == pytest.approx(2.0, abs=0.021)
    assert {g.side for g in grips} == {"left"} and grips[0].opening == 0.0
    # mode button at 2.5: the right arm engages (left disengages) and follows y
    left_eng = window(samples, ArmCommand, 2.65, 2.95, lambda s: s.side == "left")
    right_eng = window(samples, ArmCommand, 2.65, 2.95, lambda s: s.side == "right")
    assert not any(s.engaged for s in left_eng) and all(s.engaged for s in right_eng)
    r = arm_sum(samples, "right", 2.5, 3.0)
    assert r[1] > 0 and abs(r[0]) < 1e-12
    # base mode 3.1-3.6: vx and wz from x and yaw; z (0.9) is not used
    b = window(samples, BaseCommand, 3.2, 3.55)
    assert b and all(s.twist[0] == pytest.approx(0.5 * dev.gains["base_linear"]) for s in b)
    assert all(s.twist[1] == 0 and s.twist[2] == pytest.approx(0.5 * dev.gains["base_angular"]) for s in b)
    assert not any(s.engaged for s in window(samples, ArmCommand, 3.2, 3.55))
    assert sum(s.delta for s in window(samples, TorsoCommand, 3.1, 3.6)) == 0.0
    # torso mode 3.7-4.0: only z (down); x (0.9) does not move the base
    tz = sum(s.delta for s in window(samples, TorsoCommand, 3.7, 4.0))
    assert tz == pytest.approx(-0.5 * dev.gains["torso"] * 0.3, rel=0.1)
    assert all(s.twist[0] == 0 for s in window(samples, BaseCommand, 3.7, 4.0))


def test_recorded_unplug_holds_and_ignores_stray_readings(caplog) -> None:
    with caplog.at_level(logging.INFO):
        dev, samples = replay({})
    assert "disconnected (unplugged? read error) - holding every part" in caplog.text
    assert sum(abs(s.delta) for s in window(samples, TorsoCommand, 4.0, 4.5)) == 0.0
    assert all(s.twist[0] == 0 for s in window(samples, BaseCommand, 4.0, 4.5))
    assert not any(s.engaged for s in window(samples, ArmCommand, 4.0, 4.5))
    assert dev.connected is True and dev.mode == "torso"  # reconnected at 4.5, same mode


def test_modes_follow_the_assignment() -> None:
    dev, samples = replay({}, parts=["right_arm", "right_gripper"])
    assert dev.modes == ["right_arm"]
    # the mode button does nothing with one part; the right arm followed every motion
    assert arm_sum(samples, "right", 1.0, 2.0)[0] > 0
    assert {g.side for g in window(samples, GripperCommand, 0, 6)} == {"right"}
    assert not window(samples, BaseCommand, 0, 6)


def test_bad_readings_hold(caplog) -> None:
    samples: List[object] = []
    dev = SpaceMouseDevice("mouse", ["left_arm", "base"], {"modes": ["base", "left_arm"]}, samples.append)

    class Joy:
        def __init__(self, axes, buttons):
            self.axes, self.buttons = axes, buttons

    dev.handle_raw("state", Joy([0.9, 0, 0, 0, 0, 0], [0, 0]), 1.0)
    dev.handle_raw("state", Joy([0.9, 0, 0, 0, 0, 0], [0, 0]), 1.02)
    assert samples[-1].twist[0] > 0
    with caplog.at_level(logging.WARNING):
        dev.handle_raw("state", Joy([float("nan"), 0, 0, 0, 0, 0], [0, 0]), 1.04)
        dev.handle_raw("state", Joy([0.1, 0.2], [0, 0]), 1.06)
        dev.handle_raw("state", Joy(None, [0]), 1.08)
    assert caplog.text.count("spacemouse mouse") == 3
    assert samples[-1].twist[0] == 0.0  # bad input -> hold, not the last good command


def test_bad_params_are_rejected() -> None:
    for params, match in [({"dead_zone": 0.95}, "dead_zone"), ({"gains": {"warp": 1}}, "unknown gain"),
                          ({"gains": {"arm_linear": float("inf")}}, "gains.arm_linear"),
                          ({"modes": ["head"]}, "modes"), ({"buttons": {"launch": 2}}, "buttons")]:
        with pytest.raises(DeviceError, match=match):
            SpaceMouseDevice("m", ["left_arm"], params, lambda s: None)


def test_hid_report_decoding_with_the_model_table() -> None:
    """A SpaceMouse Wireless report (REP-103 axes): pushing the puck forward is +x, up is +z."""
    model = {m.name: m for m in known_models()}["SpaceMouseWireless"]
    axes, buttons = np.zeros(6), [0, 0]
    # HID: y toward the user is positive; forward = negative HID y = +x in REP-103 (ROS convention)
    hid_y = (-175) & 0xFFFF
    report = [1, 0, 0, hid_y & 0xFF, hid_y >> 8, 0, 0, 0, 0, 0, 0, 0, 0]
    model.decode(report, axes, buttons)
    assert axes[0] == pytest.approx(0.5) and np.allclose(axes[1:], 0)
    model.decode([3, 0b10], axes, buttons)
    assert buttons == [0, 1]
    model.decode([], axes, buttons)  # an empty read changes nothing
    assert axes[0] == pytest.approx(0.5)


def test_missing_device_at_start_holds_and_retries(caplog) -> None:
    """No SpaceMouse here: a clear log line, hold commands, periodic retries, the session runs on."""
    samples: List[object] = []
    dev = SpaceMouseDevice("mouse", ["left_arm", "base"], {"path": "/dev/hidraw-none", "reconnect_s": 0.1,
                                                             "rate_hz": 50}, samples.append)
    with caplog.at_level(logging.ERROR):
        dev.start()
        try:
            wait_for(lambda: len(samples) > 20, 3, what="hold commands")
            time.sleep(0.3)
        finally:
            dev.stop()
    assert "no SpaceMouse at /dev/hidraw-none; holding every part, retrying every 0.1 s" in caplog.text
    assert caplog.text.count("no SpaceMouse at") == 1  # said once, not every retry
    assert dev.connect_attempts >= 3
    assert all(not s.engaged for s in samples if isinstance(s, ArmCommand))
    assert all(np.all(s.twist == 0) for s in samples if isinstance(s, BaseCommand))


def test_probe_explains_what_is_missing() -> None:
    p = SpaceMouseDevice.probe()
    if not p.present:
        assert "no SpaceMouse found" in p.message or "permission" in p.message


def test_mode_switch_reanchors_through_a_real_channel() -> None:
    """Switching to the right arm engages it with a re-anchor; the left arm holds from then on."""
    from telemoma.channel.consolidate import Channel
    from telemoma.robots import load_profile

    clock = [0.0]
    ch = Channel(load_profile("tiago"), None, rate_hz=50.0, clock=lambda: clock[0])
    dev, samples = replay({})
    by_t = {}
    for i, s in enumerate(samples):
        clock[0] = s.stamp
        ch.submit(s)
        if i + 1 == len(samples) or samples[i + 1].stamp != s.stamp:  # one tick per reading
            by_t[round(s.stamp - 100.0, 2)] = ch.consolidate(s.stamp)
    reanchors = sorted((t, side) for t, a in by_t.items() for side, arm in a.arms.items() if arm.reanchor)
    assert (0.0, "left") in reanchors or (0.02, "left") in reanchors
    assert any(side == "right" and 2.5 <= t <= 2.62 for t, side in reanchors)
    assert by_t[2.8].arms["left"].mode == "hold" and by_t[2.8].arms["right"].mode == "delta"
    assert by_t[3.3].base[0] > 0 and by_t[4.2].base[0] == 0.0  # base mode, then unplugged


def test_device_selection_errors_name_the_device() -> None:
    dev = SpaceMouseDevice("mouse_right", ["right_arm"], {"index": 1}, lambda s: None)
    with pytest.raises(OSError, match=r"SpaceMouse #1 not found \(\d+ connected\)"):
        dev._select()


def test_first_gripper_toggle_starts_from_the_observed_opening() -> None:
    from telemoma.channel.schema import ArmState, Observation

    obs = Observation(stamp=0.0, arms={"left": ArmState([0.4, 0.2, 0.1], [0, 0, 0, 1], gripper=0.1)})
    samples: List[object] = []
    dev = SpaceMouseDevice("mouse", ["left_arm", "left_gripper"], {}, samples.append, lambda: obs)

    class Joy:
        axes = [0.0] * 6

        def __init__(self, buttons):
            self.buttons = buttons

    dev.handle_raw("state", Joy([0, 0]), 1.0)
    dev.handle_raw("state", Joy([0, 1]), 1.02)
    grips = [s for s in samples if isinstance(s, GripperCommand)]
    assert grips[0].opening == 1.0  # the gripper was closed: the first press opens it
