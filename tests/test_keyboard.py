"""Keyboard device: key map validation, key decoding, hold/release timing and the recorded session."""

import os
from typing import Dict, List, Tuple

import numpy as np
import pytest

from telemoma.channel.consolidate import Channel
from telemoma.channel.schema import ArmCommand, BaseCommand, GripperCommand, HeadCommand, SafetySignal
from telemoma.config import ConfigError, load_yaml
from telemoma.devices.base import DeviceError
from telemoma.devices.keyboard import KeyboardDevice, KeyTracker, decode_keys, load_keymap, parse_keymap
from telemoma.devices.replay import read_bag
from telemoma.robots import load_profile

DATA = os.path.join(os.path.dirname(__file__), "data")
BAG = os.path.join(DATA, "keyboard_session.bag")
ALL = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso", "head"]


def keymap_text(text: str, path: str = "km.yaml"):
    return parse_keymap(load_yaml(path, text))


# ------------------------------------------------------------------------------ key map


def test_bundled_keymap_loads_and_covers_every_dof() -> None:
    km = load_keymap()
    actions = {b.action for b in km.bindings.values()}
    for a in ("base.vx+", "base.vx-", "base.vy+", "base.wz-", "torso.z+", "torso.z-", "arm.x+", "arm.yaw-",
              "gripper.toggle", "estop", "reset", "arm.switch", "head.pan+"):
        assert a in actions, a
    assert km.speeds["base_linear"] > 0 and km.timing["repeat_timeout"] < km.timing["initial_delay"]


def test_unknown_action_is_an_error_with_file_and_line() -> None:
    with pytest.raises(ConfigError, match=r"km.yaml:3: key 'x': unknown action 'base.fly\+'"):
        keymap_text("keys:\n  w: base.vx+\n  x: base.fly+\n")


def test_duplicate_key_is_an_error_with_line() -> None:
    with pytest.raises(ConfigError, match=r"km.yaml:3: duplicate key 'w'"):
        keymap_text("keys:\n  w: base.vx+\n  w: base.vx-\n")
    # the same key spelled two ways
    with pytest.raises(ConfigError, match=r"km.yaml:3: key 'space' is bound twice \(first at km.yaml:2\)"):
        keymap_text("keys:\n  ' ': estop\n  space: reset\n")


@pytest.mark.parametrize("text,match", [
    ("keys:\n  true: estop\n", "boolean; quote it"),
    ("keys:\n  ab: estop\n", "not a single character"),
    ("keys:\n  w: base.vx+\nspeeds:\n  base_linear: -1\n", "speeds.base_linear: expected a number > 0"),
    ("keys:\n  w: base.vx+\nspeeds:\n  warp: 1\n", "unknown setting"),
    ("keys:\n  w: base.vx+\ntiming:\n  tap: 2.0\n", "must not exceed initial_delay"),
    ("keys: {}\n", "non-empty mapping"),
    ("keys:\n  w: 3\n", "unknown action 3"),
    ("keys:\n  w: torso.x+\n", "unknown action 'torso.x\\+'"),
    ("nonsense: 1\nkeys:\n  w: estop\n", "km.yaml:1: unknown key 'nonsense'"),
])
def test_bad_keymaps_are_rejected(text: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        keymap_text(text)


def test_bad_device_params_are_rejected(tmp_path) -> None:
    with pytest.raises(DeviceError, match="params.speeds.base_linear"):
        KeyboardDevice("k", ["base"], {"speeds": {"base_linear": float("nan")}}, lambda s: None)
    with pytest.raises(DeviceError, match="rate_hz"):
        KeyboardDevice("k", ["base"], {"rate_hz": 0}, lambda s: None)
    bad = tmp_path / "bad.yaml"
    bad.write_text("keys:\n  w: base.vx+\n  q: jump\n")
    with pytest.raises(DeviceError, match=r"bad.yaml:3: key 'q': unknown action 'jump'"):
        KeyboardDevice("k", ["base"], {"keymap": str(bad)}, lambda s: None)


# ------------------------------------------------------------------------------ decoding


def test_decode_keys_splits_escape_sequences_across_reads() -> None:
    assert decode_keys(b"w\x1b[Aq \t") == (["w", "up", "q", "space", "tab"], b"")
    keys, rest = decode_keys(b"a\x1b[")
    assert keys == ["a"] and rest == b"\x1b["
    assert decode_keys(b"B", rest) == (["down"], b"")
    assert decode_keys(b"\x1bOD\x1b[5~\x1b") == (["left", "pageup", "esc"], b"")
    assert decode_keys(b"\x01\x1b[99~") == (["unknown", "unknown"], b"")


def test_tracker_press_repeat_release() -> None:
    tr = KeyTracker(tap=0.25, initial_delay=0.7, repeat_timeout=0.15)
    assert tr.event("w", 0.0) is True
    assert tr.moving("w", 0.2) and not tr.moving("w", 0.3)  # a tap moves for `tap`
    assert tr.held("w", 0.6)  # still waiting for the first auto-repeat
    assert tr.event("w", 0.5) is False  # that was a repeat, not a new press
    assert tr.moving("w", 0.6) and not tr.moving("w", 0.66)  # repeats stopped -> released
    assert tr.event("w", 1.0) is True  # a new press after release
    assert tr.event("a", 1.05) is True and not tr.held("w", 1.06)  # the terminal repeats only the newest key


# ------------------------------------------------------------------------------ recorded session


def run_session(params: Dict, parts: List[str] = ALL, dt: float = 0.01):
    """Feed the recorded key bytes into a keyboard device on a synthetic clock; tick every dt."""
    samples: List[Tuple[float, object]] = []
    dev = KeyboardDevice("keys", parts, params, lambda s: samples.append(s))
    msgs = read_bag(BAG, {"/telemoma/raw/keyboard/keys": "std_msgs/String"})
    t0 = 100.0 - msgs[0][2]
    end = msgs[-1][2] + t0 + 0.5
    i, t = 0, 100.0
    while t < end:
        while i < len(msgs) and msgs[i][2] + t0 <= t + 1e-9:
            dev.feed(msgs[i][1].data.encode("latin-1"), msgs[i][2] + t0)
            i += 1
        dev.tick(t)
        t = round(t + dt, 6)
    return dev, samples


def series(samples, cls, pred=lambda s: True):
    return [(s.stamp - 100.0, s) for s in samples if isinstance(s, cls) and pred(s)]


def base_vx(samples, t: float) -> float:
    best = min(series(samples, BaseCommand), key=lambda p: abs(p[0] - t))
    return float(best[1].twist[0])


def test_recorded_session_hold_release_and_tap() -> None:
    dev, samples = run_session({})
    v = dev.keymap.speeds["base_linear"]
    assert base_vx(samples, 0.1) == pytest.approx(v)  # tap moves ...
    assert base_vx(samples, 0.4) == 0.0  # ... only for `tap` (0.25 s)
    for t in (1.1, 1.55, 2.0, 2.45):  # held: steady from the first press through the repeats
        assert base_vx(samples, t) == pytest.approx(v), t
    assert base_vx(samples, 2.5 + dev.keymap.timing["repeat_timeout"] + 0.02) == 0.0  # released
    # between the press and the first repeat (0.5 s) the key is held but the motion pauses after `tap`
    assert base_vx(samples, 1.35) == 0.0


def arm_motion(samples, side: str, t0: float, t1: float) -> np.ndarray:
    total = np.zeros(6)
    for t, s in series(samples, ArmCommand, lambda s: s.side == side):
        if t0 <= t < t1:
            total += s.delta
    return total


def test_recorded_session_arm_engages_while_held_and_switches_arm() -> None:
    dev, samples = run_session({})
    lin = dev.keymap.speeds["arm_linear"]
    engaged = {round(t, 2): s.engaged for t, s in series(samples, ArmCommand, lambda s: s.side == "left")}
    assert engaged[2.9] is False and engaged[3.05] is True and engaged[4.7] is True and engaged[5.3] is False
    # the tap at 3.0 moves ~tap * speed; the hold 4.0-5.0 moves for the tap and the repeats
    assert arm_motion(samples, "left", 2.9, 3.9)[0] == pytest.approx(0.25 * lin, abs=0.02 * lin)
    held = arm_motion(samples, "left", 3.9, 5.4)
    assert held[0] == pytest.approx((0.25 + 0.65) * lin, abs=0.05 * lin) and np.allclose(held[1:], 0)
    # tab switched the active arm: u now drives the right arm up
    right = arm_motion(samples, "right", 5.5, 6.5)
    assert right[2] > 0.5 * lin and np.allclose(right[:2], 0) and np.allclose(arm_motion(samples, "left", 5.5, 6.5), 0)


def test_recorded_session_gripper_head_and_estop() -> None:
    dev, samples = run_session({})
    grips = series(samples, GripperCommand)
    assert grips and grips[0][0] == pytest.approx(6.6, abs=1e-6)
    assert grips[0][1].side == "right" and grips[0][1].opening == 0.0  # unknown state -> assumed open -> close
    tilt = sum(s.tilt for t, s in series(samples, HeadCommand) if 6.7 < t < 7.0)
    assert tilt < 0  # up arrow: head.tilt-
    safety = series(samples, SafetySignal)
    assert [(round(t, 2), s.estop, s.reset) for t, s in safety] == [(7.0, True, False), (8.2, False, True)]


def test_recorded_session_through_a_channel_latches_and_resets() -> None:
    """The e-stop key latches the real channel: the w held after it does not move the base."""
    profile = load_profile("tiago")
    clock = [0.0]
    ch = Channel(profile, None, rate_hz=100.0, clock=lambda: clock[0])
    dev, samples = run_session({})
    actions = {}
    for s in samples:
        clock[0] = s.stamp
        ch.submit(s)
        actions[round(s.stamp - 100.0, 2)] = ch.consolidate(s.stamp)
    assert actions[2.0].base[0] > 0 and not actions[2.0].estopped
    assert actions[7.8].estopped and actions[7.8].base[0] == 0.0  # w held during the e-stop
    assert not actions[8.6].estopped and actions[8.6].base[2] > 0  # q after the reset turns the base


def test_unassigned_parts_are_not_driven_and_not_printed() -> None:
    dev, samples = run_session({}, parts=["base", "torso"])
    assert not series(samples, ArmCommand) and not series(samples, GripperCommand)
    text = dev.keymap_text()
    assert "base.vx+" in text and "arm.x+" not in text and "estop" in text


def test_speed_params_override_the_keymap() -> None:
    dev, samples = run_session({"speeds": {"base_linear": 0.1}})
    assert base_vx(samples, 2.0) == pytest.approx(0.1)


def test_replayed_bag_through_a_teleop_session() -> None:
    """The recorded session replayed at its pace (handle_raw + the device's own ticker) drives a robot."""
    from telemoma.channel.assignment import parse_assignment
    from telemoma.robots.dry_run import DryRunRobot
    from telemoma.teleop import TeleopSession

    a = parse_assignment(f"devices:\n  keys:\n    type: keyboard\n    parts: [base]\n"
                         f"    params: {{source: bag, bag: {BAG}, rate: 4.0}}\n")
    profile = load_profile("tiago")
    robot = DryRunRobot(profile, keep=2000)
    session = TeleopSession(a, profile, robot, rate_hz=100.0)
    session.start()
    try:
        session.run(duration=2.6)
    finally:
        session.stop()
    vx = [act.base[0] for act in robot.history]
    assert max(vx) == pytest.approx(0.25)
    assert any(act.estopped for act in robot.history)
    assert vx[-1] == 0.0
