"""Reset is a fresh start for every part: after an e-stop reset (and a deadman re-press, and a device's
stop) nothing moves until its input has been back at neutral; a Quest that disconnects stops the base
at once (no ramp) and the base waits for the stick to be centred after the reconnect."""

import json
import logging
import time
from typing import Any

import numpy as np
import pytest
from websockets.sync.client import connect

from conftest import wait_for
from telemoma.channel.consolidate import Channel
from telemoma.channel.schema import BaseCommand, GripperCommand, HeadCommand, SafetySignal, TorsoCommand
from telemoma.devices.vr import OpenVRDevice
from telemoma.devices.vr_msgs import joy_msg, pose_msg
from telemoma.robots import load_profile
from test_phone_server import _ctx, client_ms
from test_quest_web import pad, quest, welcome, xr  # noqa: F401 (quest is a fixture)

ALL = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"]


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def vr():
    clk = Clock()
    ch = Channel(load_profile("tiago"), None, 100.0, clock=clk)
    dev = OpenVRDevice("vr", ALL, {}, ch.submit)

    def frame(stick_y: float = 0.0, trigger: float = 0.0, torso: float = 0.0) -> Any:
        """One VR frame (both controllers, grip released) at the clock's time, then one tick."""
        clk.t += 0.01
        for side in ("left", "right"):
            y = stick_y if side == "left" else torso
            dev.handle_raw(f"{side}/joy", joy_msg([trigger, 0.0, 0.0, y], [0, 0, 0, 0, 0, 0]), clk.t)
            dev.handle_raw(f"{side}/pose", pose_msg([0.2, 1.0, -0.3], [0, 0, 0, 1]), clk.t)
        return ch.consolidate()

    return ch, clk, frame


def _estop_and_reset(ch: Channel, clk: Clock) -> None:
    ch.submit(SafetySignal(source="keys", estop=True, stamp=clk.t))
    clk.t += 0.5
    ch.submit(SafetySignal(source="keys", reset=True, stamp=clk.t))


def test_reset_with_the_stick_still_pushed_does_not_drive_the_base(vr, caplog):
    ch, clk, frame = vr
    a = [frame(stick_y=1.0) for _ in range(10)]
    assert a[-1].base[0] == pytest.approx(0.3)  # driving
    _estop_and_reset(ch, clk)
    with caplog.at_level(logging.WARNING, logger="telemoma.channel"):
        held = [frame(stick_y=1.0) for _ in range(100)]  # 1 s of the stick still pushed after the reset
    assert all(np.all(x.base == 0) and "base" not in x.sources for x in held)
    assert "not at neutral after the e-stop reset" in caplog.text
    frame(stick_y=0.0)  # centred once...
    assert frame(stick_y=1.0).base[0] == pytest.approx(0.3)  # ...then it drives again


def test_torso_and_gripper_wait_for_neutral_after_a_reset(vr):
    ch, clk, frame = vr
    for _ in range(5):
        a = frame(trigger=0.0)
    assert a.grippers["left"] == pytest.approx(1.0)  # open, trigger released
    _estop_and_reset(ch, clk)
    for _ in range(20):  # trigger squeezed and torso stick pushed across the reset
        a = frame(trigger=1.0, torso=1.0)
        assert a.grippers["left"] is None and a.torso_delta == 0.0
    a = frame(trigger=0.0, torso=0.0)  # released: the gripper is where it was, the torso stick centred
    a = frame(trigger=1.0, torso=1.0)
    assert a.grippers["left"] == pytest.approx(0.0) and a.torso_delta > 0.0


def test_a_stalled_stream_is_not_a_release_a_long_silence_is(vr):
    """After a reset the base waits for neutral. A stream that stalls for longer than the base's
    staleness timeout (0.15 s) but under RELEASE_SILENCE_S (a loaded machine, a remote link's hiccup)
    with the stick still pushed must not count as a release; a longer silence (keys let go) does."""
    from telemoma.channel.neutral import RELEASE_SILENCE_S

    ch, clk, _ = vr
    ch.observation = None
    _estop_and_reset(ch, clk)
    pushed = lambda: ch.submit(BaseCommand(twist=[0.2, 0, 0], source="remote", stamp=clk.t))  # noqa: E731
    pushed()
    assert np.all(ch.consolidate().base == 0)
    gap = (load_profile("tiago").timeouts.base + RELEASE_SILENCE_S) / 2
    assert gap > load_profile("tiago").timeouts.base
    clk.t += gap
    ch.consolidate()
    pushed()
    assert np.all(ch.consolidate().base == 0), "a stall was taken for a release"
    clk.t += RELEASE_SILENCE_S + 0.02
    ch.consolidate()
    pushed()
    assert ch.consolidate().base[0] == pytest.approx(0.2)


def test_channel_rules_for_every_part_and_a_device_that_goes_quiet(vr):
    ch, clk, _ = vr
    ch.observation = None
    ch.submit(HeadCommand(pan=0.01, tilt=0.0, source="keys", stamp=clk.t))
    ch.submit(GripperCommand(side="right", opening=0.3, source="keys", stamp=clk.t))
    ch.consolidate()
    _estop_and_reset(ch, clk)
    ch.submit(HeadCommand(pan=0.01, tilt=0.0, source="keys", stamp=clk.t))  # key still held
    ch.submit(GripperCommand(side="right", opening=0.9, source="keys", stamp=clk.t))  # changed meanwhile
    a = ch.consolidate()
    assert a.head is None and a.grippers["right"] is None
    ch.submit(GripperCommand(side="right", opening=0.3, source="keys", stamp=clk.t))  # back where it is
    assert ch.consolidate().grippers["right"] == pytest.approx(0.3)
    # a keyboard sends nothing while no key is held: silence for the head's timeout is a release
    clk.t += 0.6
    ch.consolidate()
    ch.submit(HeadCommand(pan=0.01, tilt=0.0, source="keys", stamp=clk.t))
    assert ch.consolidate().head is not None
    # a device's stop (disconnect): the base stops now and waits for neutral
    ch.submit(BaseCommand(twist=[0.2, 0, 0], source="keys", stamp=clk.t))
    assert ch.consolidate().base[0] == pytest.approx(0.2)
    ch.submit(BaseCommand(twist=[0, 0, 0], source="keys", stamp=clk.t, stop=True))
    a = ch.consolidate()
    assert "base" not in a.sources and np.all(a.base == 0)
    ch.submit(BaseCommand(twist=[0.2, 0, 0], source="keys", stamp=clk.t))
    assert np.all(ch.consolidate().base == 0)
    with pytest.raises(Exception, match="base.stop"):
        BaseCommand(twist=[0.1, 0, 0], source="keys", stop=True)
    ch.submit(TorsoCommand(source="keys", delta=0.0, stamp=clk.t))
    assert ch.consolidate().torso_delta == 0.0


def test_quest_disconnect_stops_the_base_at_once_and_reconnect_waits_for_neutral(quest):  # noqa: F811
    dev, ch, open_ws = quest
    ws = open_ws()
    welcome(ws)
    forward = {"left": pad([-0.2, 1.0, -0.3], axes=[0, 0, 0.0, -1.0])}  # left stick pushed forward
    for k in range(10):
        ws.send(xr(k, forward))
        time.sleep(0.02)
    wait_for(lambda: dev.frames >= 10, 5, what="the Quest frames")
    a = ch.consolidate()
    assert a.base[0] == pytest.approx(0.3) and a.sources.get("base") == "quest"
    ws.close()
    wait_for(lambda: "base" in ch._fresh.waiting, 5, what="the disconnect")  # the device's stop arrived
    a = ch.consolidate()
    # no base command in force: the robot interface zeroes the twist this tick (no ramp-down)
    assert "base" not in a.sources and np.all(a.base == 0)
    with connect(dev.server.urls("/ws")[0].replace("https", "wss"), ssl=_ctx(), open_timeout=5) as ws2:
        ws2.send(json.dumps({"v": 1, "type": "hello", "role": "quest", "token": dev.server.token,
                             "t": client_ms()}))
        welcome(ws2)
        for k in range(10):  # reconnected with the stick still pushed: nothing
            ws2.send(xr(k, forward))
            time.sleep(0.02)
            assert np.all(ch.consolidate().base == 0)
        ws2.send(xr(10, {"left": pad([-0.2, 1.0, -0.3])}))  # centred
        ws2.send(xr(11, forward))
        wait_for(lambda: dev.frames >= 22, 5, what="the last frames")
        assert ch.consolidate().base[0] == pytest.approx(0.3)
