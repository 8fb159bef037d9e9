"""Consolidation semantics: staleness fallbacks, mixing devices, deadman, e-stop latch, limits."""

import threading
import time

import numpy as np
import pytest

from telemoma.channel.assignment import load_assignment
from telemoma.channel.consolidate import Channel
from telemoma.channel.loop import ControlLoop
from telemoma.channel.schema import (
    ArmCommand,
    BaseCommand,
    GripperCommand,
    SafetySignal,
    TorsoCommand,
    now,
)
from telemoma.robots.dry_run import DryRunRobot
from telemoma.robots.profile import load_profile


class Clock:
    def __init__(self, t: float = 100.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def tiago():
    return load_profile("tiago")


def make(profile, assignment=None, **kw):
    clock = Clock()
    return Channel(profile, assignment, 100.0, clock=clock, **kw), clock


def arm(side, delta, t, engaged=True, source="dev"):
    return ArmCommand(side=side, source=source, delta=delta, engaged=engaged, stamp=t)


def test_base_stream_that_stops_yields_zero_twist_within_timeout(tiago):
    ch, clk = make(tiago)
    timeout = tiago.timeouts.base
    for k in range(10):  # a 50 Hz stream ...
        clk.t = 100.0 + 0.02 * k
        ch.submit(BaseCommand(twist=[0.3, 0.1, 0.2], source="dev", stamp=clk.t))
        assert np.allclose(ch.consolidate().base, [0.3, 0.1, 0.2])
    last = clk.t
    clk.t = last + timeout * 0.9  # ... that stops: still within the timeout, the last command holds
    assert np.allclose(ch.consolidate().base, [0.3, 0.1, 0.2])
    clk.t = last + timeout + 1e-3
    a = ch.consolidate()
    assert np.all(a.base == 0.0) and "base" in a.stale
    clk.t += 1.0  # and it is never replayed afterwards
    assert np.all(ch.consolidate().base == 0.0)


def test_arm_stream_that_stops_holds(tiago):
    ch, clk = make(tiago)
    ch.submit(arm("left", [0] * 6, clk.t))
    assert ch.consolidate().arms["left"].reanchor
    clk.t += 0.01
    ch.submit(arm("left", [0.002, 0, 0, 0, 0, 0], clk.t))
    a = ch.consolidate()
    assert a.arms["left"].mode == "delta" and np.allclose(a.arms["left"].delta[:3], [0.002, 0, 0])
    clk.t += 0.01  # no new sample: a delta is consumed once, never applied twice
    a = ch.consolidate()
    assert a.arms["left"].mode == "delta" and np.all(a.arms["left"].delta == 0)
    clk.t += tiago.timeouts.arm + 0.01  # stream stopped: hold
    a = ch.consolidate()
    assert a.arms["left"].mode == "hold" and not a.arms["left"].engaged and "left_arm" in a.stale


def test_deltas_between_ticks_accumulate_and_large_steps_are_clamped(tiago):
    ch, clk = make(tiago)
    ch.submit(arm("right", [0] * 6, clk.t))
    ch.consolidate()
    for _ in range(3):  # a device faster than the loop: three samples in one tick
        ch.submit(arm("right", [0.001, 0.002, 0, 0, 0, 0.01], clk.t))
    a = ch.consolidate().arms["right"]
    assert np.allclose(a.delta, [0.003, 0.006, 0, 0, 0, 0.03], atol=1e-9) and not a.clamped
    ch.submit(arm("right", [0.025, 0, 0, 0, 0, 0], clk.t))  # 2.5 ticks' worth of motion
    steps = [ch.consolidate().arms["right"] for _ in range(4)]
    assert steps[0].clamped and np.isclose(steps[0].delta[0], tiago.limits.ee_step_m)
    assert np.isclose(sum(s.delta[0] for s in steps), 0.025)  # nothing lost, nothing invented
    assert np.isclose(steps[3].delta[0], 0.0)


def test_deadman_disengage_and_reanchor(tiago):
    ch, clk = make(tiago)
    ch.submit(arm("left", [0] * 6, clk.t))
    assert ch.consolidate().arms["left"].reanchor
    ch.submit(arm("left", [0.004, 0, 0, 0, 0, 0], clk.t))
    assert np.isclose(ch.consolidate().arms["left"].delta[0], 0.004)
    ch.submit(arm("left", [0.004, 0, 0, 0, 0, 0], clk.t, engaged=False))  # grip released
    a = ch.consolidate().arms["left"]
    assert a.mode == "hold" and not a.engaged
    # grip pressed again elsewhere: the motion that came with the engaging sample is not followed
    ch.submit(arm("left", [0.05, 0, 0, 0, 0, 0], clk.t, engaged=True))
    a = ch.consolidate().arms["left"]
    assert a.reanchor and a.engaged and np.all(a.delta == 0)
    ch.submit(arm("left", [0.001, 0, 0, 0, 0, 0], clk.t))
    a = ch.consolidate().arms["left"]
    assert not a.reanchor and np.isclose(a.delta[0], 0.001)


def test_mixing_vr_hands_vision_base_in_the_same_tick(tiago):
    ch, clk = make(tiago, load_assignment("vr_hands_vision_base"))
    for side in ("left", "right"):
        ch.submit(arm(side, [0] * 6, clk.t, source="vr"))
        ch.submit(GripperCommand(side=side, opening=0.25, source="vr", stamp=clk.t))
    ch.submit(BaseCommand(twist=[0.2, 0.0, 0.1], source="cam", stamp=clk.t))
    ch.submit(TorsoCommand(source="cam", delta=0.0005, stamp=clk.t))
    # the camera also sees the hands, and VR has joysticks: neither may take the other's parts
    assert not ch.submit(arm("left", [0.01, 0, 0, 0, 0, 0], clk.t, source="cam"))
    assert not ch.submit(BaseCommand(twist=[-0.5, 0, 0], source="vr", stamp=clk.t))
    a = ch.consolidate()
    assert a.sources == {"left_arm": "vr", "right_arm": "vr", "left_gripper": "vr", "right_gripper": "vr",
                         "base": "cam", "torso": "cam"}
    assert np.allclose(a.base, [0.2, 0.0, 0.1]) and np.isclose(a.torso_delta, 0.0005)
    assert a.grippers == {"left": 0.25, "right": 0.25}
    assert ch.counts["dropped_foreign"] == 2


def test_emergency_stop_latches_until_reset_and_rearm(tiago):
    ch, clk = make(tiago)
    ch.submit(arm("left", [0] * 6, clk.t))
    ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=clk.t))
    ch.consolidate()
    ch.submit(SafetySignal(source="keys", estop=True, stamp=clk.t))
    for _ in range(3):  # commands keep coming: nothing moves
        clk.t += 0.01
        ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=clk.t))
        ch.submit(arm("left", [0.001, 0, 0, 0, 0, 0], clk.t))
        a = ch.consolidate()
        assert a.estopped and np.all(a.base == 0) and a.arms["left"].mode == "hold"
    stamp_before_reset = clk.t
    clk.t += 0.01
    ch.submit(SafetySignal(source="keys", reset=True, stamp=clk.t))
    # a command produced before the reset is never replayed
    assert not ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=stamp_before_reset))
    ch.submit(arm("left", [0.001, 0, 0, 0, 0, 0], clk.t))
    a = ch.consolidate()
    assert not a.estopped and np.all(a.base == 0) and a.arms["left"].mode == "hold"  # must release first
    ch.submit(arm("left", [0] * 6, clk.t, engaged=False))
    ch.consolidate()
    ch.submit(arm("left", [0] * 6, clk.t, engaged=True))
    assert ch.consolidate().arms["left"].reanchor


def test_deadman_device_gates_all_motion(tiago):
    ch, clk = make(tiago, require_deadman=True)
    ch.submit(arm("left", [0] * 6, clk.t))
    ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=clk.t))
    a = ch.consolidate()
    assert np.all(a.base == 0) and not a.arms["left"].engaged
    ch.submit(SafetySignal(source="pedal", deadman=True, stamp=clk.t))
    ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=clk.t))
    a = ch.consolidate()
    # the arm re-anchors; the base waits for its stick to come back to neutral (a fresh start)
    assert np.all(a.base == 0) and a.arms["left"].engaged and a.arms["left"].reanchor
    ch.submit(BaseCommand(twist=[0, 0, 0], source="dev", stamp=clk.t))
    ch.submit(BaseCommand(twist=[0.3, 0, 0], source="dev", stamp=clk.t))
    assert np.isclose(ch.consolidate().base[0], 0.3)
    ch.submit(SafetySignal(source="pedal", deadman=False, stamp=clk.t))
    a = ch.consolidate()
    assert np.all(a.base == 0) and not a.arms["left"].engaged


def test_limits_and_future_stamps(tiago):
    ch, clk = make(tiago)
    ch.submit(BaseCommand(twist=[2.0, -2.0, 3.0], source="dev", stamp=clk.t))
    ch.submit(TorsoCommand(source="dev", delta=0.2, stamp=clk.t))
    a = ch.consolidate()
    assert np.allclose(a.base, [0.5, -0.5, 1.0])  # the profile's base_max_vel
    assert np.isclose(a.torso_delta, tiago.limits.torso_max_vel / 100.0)
    assert not ch.submit(BaseCommand(twist=[0.1, 0, 0], source="dev", stamp=clk.t + 5.0))
    ch.submit(TorsoCommand(source="dev", height=0.9, stamp=clk.t))
    assert ch.consolidate().torso_height == tiago.limits.torso_range[1]


def test_diff_drive_robot_gets_no_lateral_velocity():
    ch, clk = make(load_profile("fetch"))
    ch.submit(BaseCommand(twist=[0.2, 0.3, 0.1], source="dev", stamp=clk.t))
    assert np.allclose(ch.consolidate().base, [0.2, 0.0, 0.1])


def test_single_arm_robot_has_only_its_slot():
    ch, clk = make(load_profile("hsr"))
    ch.submit(arm("left", [0] * 6, clk.t))
    ch.submit(arm("right", [0] * 6, clk.t))
    assert set(ch.consolidate().arms) == {"right"}


def test_real_time_loop_with_threaded_device_and_stream_stop(tiago):
    """End to end in real time: a device thread at 50 Hz, the loop at 100 Hz, the dry-run robot."""
    ch = Channel(tiago, None, 100.0)
    robot = DryRunRobot(tiago, log_every=10 ** 6, keep=1000)
    loop = ControlLoop(ch, robot, 100.0)
    stop_feed = threading.Event()

    def feed():
        ch.submit(arm("right", [0] * 6, now()))
        while not stop_feed.is_set():
            t = now()
            ch.submit(arm("right", [0.0004, 0, 0, 0, 0, 0], t))  # 2 cm/s at 50 Hz
            ch.submit(BaseCommand(twist=[0.1, 0, 0], source="dev", stamp=t))
            time.sleep(0.02)

    th = threading.Thread(target=feed, daemon=True)
    x0 = robot.ee["right"][0]
    th.start()
    loop_thread = threading.Thread(target=loop.run, kwargs={"duration": 1.5}, daemon=True)
    loop_thread.start()
    time.sleep(1.0)
    stop_feed.set()
    t_stop = now()
    loop_thread.join(5)
    th.join(1)
    moved = robot.ee["right"][0] - x0
    assert 0.012 < moved < 0.025  # ~1 s of 2 cm/s, each delta applied exactly once
    # after the stream stopped, the base is zero within the timeout and stays zero
    late = [a for a in robot.history if a.stamp > t_stop + tiago.timeouts.base + 0.02]
    assert late and all(np.all(a.base == 0) for a in late)
    stats = loop.stats.summary(100.0)
    assert abs(stats["rate_hz"] - 100.0) < 5.0


def test_torso_deltas_faster_than_its_speed_limit_are_carried_over_not_lost(tiago):
    ch, clk = make(tiago)
    step = tiago.limits.torso_max_vel / 100.0  # 0.7 mm per tick
    ch.submit(TorsoCommand(source="dev", delta=0.002, stamp=clk.t))  # one 30 Hz sample: 2 mm
    got = [ch.consolidate().torso_delta for _ in range(4)]
    assert np.allclose(got, [step, step, 0.002 - 2 * step, 0.0])
    ch.submit(TorsoCommand(source="dev", delta=-0.1, stamp=clk.t))  # far ahead: bounded backlog
    total = sum(ch.consolidate().torso_delta for _ in range(50))
    assert np.isclose(total, -6 * step)  # one step now plus at most five ticks' worth carried


def test_per_arm_engage_buttons_on_safety_hardware_gate_each_arm(tiago):
    ch, clk = make(tiago)
    for side in ("left", "right"):
        ch.submit(arm(side, [0] * 6, clk.t))
    ch.submit(SafetySignal(source="can", arms_enabled=("left",), gated_arms=("left", "right"), stamp=clk.t))
    a = ch.consolidate()
    assert a.arms["left"].engaged and not a.arms["right"].engaged
    ch.submit(SafetySignal(source="can", arms_enabled=("left", "right"), gated_arms=("left", "right"),
                           stamp=clk.t))
    a = ch.consolidate()
    assert a.arms["right"].engaged and a.arms["right"].reanchor
    with pytest.raises(ValueError, match=r"safety.arms_enabled: unknown arm side\(s\) \['middle'\]"):
        SafetySignal(source="can", arms_enabled=("middle",))
