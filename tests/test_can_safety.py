"""CAN-bus safety device on python-can's virtual bus: e-stop press/release, deadman gating through a
real Channel, heartbeat supervision (a silent bus latches), malformed frames, and the recorded bag."""

import logging
import os
import time
from typing import List

import can
import numpy as np
import pytest

from conftest import wait_for
from telemoma.channel.consolidate import Channel
from telemoma.channel.schema import ArmCommand, BaseCommand, SafetySignal
from telemoma.clock import VirtualClock
from telemoma.clock import use as use_clock
from telemoma.config import ConfigError
from telemoma.devices.base import DeviceError
from telemoma.devices.can_safety import CanSafetyDevice, checksum, parse_frame_text, parse_frames
from telemoma.devices.replay import BagReplayer
from telemoma.robots import load_profile

DATA = os.path.join(os.path.dirname(__file__), "data")
LAYOUT = os.path.join(DATA, "can_layout.yaml")

# Frame timeouts of 0.25 s: the sender below is this test process, and a busy machine may deschedule it
# for 100 ms; a healthy bus must not look silent then. Latch bounds below derive from TIMEOUT.
TIMEOUT = 0.25
FRAMES = [
    {"name": "box", "id": 0x101, "dlc": 2, "timeout": TIMEOUT,
     "signals": {"estop": {"byte": 0, "bit": 0, "active_low": True}, "reset": {"byte": 0, "bit": 1}},
     "counter": {"byte": 1, "bit": 0, "length": 4}},
    {"name": "pedal", "id": 0x102, "dlc": 2, "timeout": TIMEOUT,
     "signals": {"deadman": {"byte": 0, "bit": 0}, "left_engage": {"byte": 0, "bit": 1},
                 "mode": {"byte": 0, "bit": 4, "length": 2}},
     "checksum": {"byte": 1, "kind": "xor8"}},
]


class Sender:
    """A second node on the virtual bus playing the e-stop box and the pedal."""

    def __init__(self, channel: str) -> None:
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.counter = 0
        self.last_sent = 0.0  # monotonic time of the last frame sent

    def box(self, pressed: bool = False, reset: bool = False, counter=None) -> None:
        c = self.counter if counter is None else counter
        self.counter = (c + 1) % 16
        self.bus.send(can.Message(arbitration_id=0x101, data=[(0 if pressed else 1) | (reset << 1), c],
                                  is_extended_id=False))
        self.last_sent = time.monotonic()

    def pedal(self, held: bool = True, engage: bool = False, mode: int = 0, bad_sum: bool = False) -> None:
        b0 = int(held) | (int(engage) << 1) | (mode << 4)
        data = bytes([b0, 0])
        cs = checksum(data, 1, "xor8") ^ (0xFF if bad_sum else 0)
        self.bus.send(can.Message(arbitration_id=0x102, data=[b0, cs], is_extended_id=False))
        self.last_sent = time.monotonic()

    def raw(self, fid: int, data: List[int]) -> None:
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=False))

    def healthy(self, n: int, **pedal) -> None:
        for _ in range(n):
            self.box()
            self.pedal(**pedal)
            time.sleep(0.02)

    def close(self) -> None:
        self.bus.shutdown()


@pytest.fixture
def rig(request):
    """(device, sender, samples) on a fresh virtual channel."""
    channel = f"telemoma-test-{request.node.name}"
    samples: List[object] = []
    params = dict(getattr(request, "param", {}))
    params.setdefault("frames", FRAMES)
    dev = CanSafetyDevice("safety", [], dict(params, interface="virtual", channel=channel, deadman=True),
                          samples.append)
    sender = Sender(channel)
    dev.start()
    yield dev, sender, samples
    dev.stop()
    sender.close()


def last_safety(samples) -> SafetySignal:
    return [s for s in samples if isinstance(s, SafetySignal)][-1]


def wait_safety(samples, pred, what: str, timeout: float = 2.0) -> SafetySignal:
    """The device's newest SafetySignal once it satisfies `pred` (its thread decodes frames asynchronously)."""
    wait_for(lambda: any(isinstance(x, SafetySignal) for x in samples) and pred(last_safety(samples)),
             timeout, what=what)
    return last_safety(samples)


def test_healthy_bus_deadman_and_estop_press_release(rig) -> None:
    dev, tx, samples = rig
    tx.healthy(5)
    wait_safety(samples, lambda s: s.estop is False and s.deadman is True, "healthy bus, deadman held")
    tx.healthy(3, held=False)
    assert wait_safety(samples, lambda s: s.deadman is False, "deadman released").estop is False
    tx.box(pressed=True)
    tx.pedal()
    wait_for(lambda: last_safety(samples).estop, 2, what="e-stop")
    tx.healthy(3)
    wait_safety(samples, lambda s: s.estop is False, "e-stop released (the channel's latch holds until reset)")
    tx.box(reset=True)
    wait_for(lambda: any(isinstance(x, SafetySignal) and x.reset for x in samples), 2, what="reset")
    assert dev.state()["left_engage"] == 0


def test_engage_and_mode_signals_are_decoded(rig) -> None:
    dev, tx, samples = rig
    tx.healthy(3, engage=True, mode=2)
    st = wait_for(lambda: dev.state()["mode"] == 2 and dev.state(), 2, what="decoded pedal state")
    assert st["left_engage"] == 1 and st["mode"] == 2 and st["deadman"] == 1 and st["estop"] == 0


def test_silent_bus_latches_estop(rig, caplog) -> None:
    dev, tx, samples = rig
    tx.healthy(5)
    wait_safety(samples, lambda s: s.estop is False, "a healthy bus")
    with caplog.at_level(logging.ERROR):
        wait_for(lambda: last_safety(samples).estop, 2, what="heartbeat latch")
        latched = last_safety(samples).stamp - tx.last_sent
        # never before the frame timeout after the last frames; within it + one supervision period (50 Hz),
        # plus slack for a descheduled device thread on a busy machine
        assert TIMEOUT - 0.01 <= latched < TIMEOUT + 0.02 + 0.3, latched  # -0.01: the box frame went just before
    s = last_safety(samples)
    assert s.deadman is False
    assert "no frame from box, pedal within its timeout" in caplog.text


def test_never_heard_is_latched_after_the_timeout(rig) -> None:
    dev, tx, samples = rig
    wait_for(lambda: samples and last_safety(samples).estop, 1, what="latch without any frame")


def test_only_one_device_silent_latches(rig) -> None:
    dev, tx, samples = rig
    tx.healthy(3)
    deadline = time.monotonic() + TIMEOUT + 2.0
    while not last_safety(samples).estop:  # the pedal keeps sending, the box went silent
        assert time.monotonic() < deadline, "a silent box did not latch the e-stop"
        tx.pedal()
        time.sleep(0.02)
    tx.pedal()
    assert last_safety(samples).estop is True and dev.silent_frames(time.monotonic()) == ["box"]


def test_malformed_frames_are_logged_and_ignored(rig, caplog) -> None:
    dev, tx, samples = rig
    tx.healthy(3)
    with caplog.at_level(logging.WARNING):
        tx.raw(0x101, [0])  # wrong DLC (a pressed e-stop, if it were believed... it is not)
        tx.pedal(held=False, bad_sum=True)  # bad checksum: must not release the deadman
        tx.box(counter=(tx.counter + 5) % 16)  # counter jump
        tx.raw(0x7FF, [1, 2, 3])  # unknown id: filtered by the kernel/bus filter or ignored
        wait_for(lambda: dev.counts["malformed"] >= 3 and "counter" in caplog.text, 2,
                 what="the malformed frames decoded")
    assert "DLC 1, expected 2" in caplog.text
    assert "xor8 checksum" in caplog.text
    assert "counter" in caplog.text
    assert dev.counts["malformed"] == 3
    s = last_safety(samples)
    assert s.estop is False and s.deadman is True
    tx.healthy(2)
    assert last_safety(samples).estop is False


@pytest.mark.parametrize("rig", [{"on_malformed": "estop"}], indirect=True)
def test_malformed_frame_latches_when_configured(rig) -> None:
    dev, tx, samples = rig
    tx.healthy(3)
    tx.raw(0x102, [1])
    wait_for(lambda: last_safety(samples).estop, 1, what="malformed -> e-stop")


@pytest.mark.parametrize("rig", [{"on_unknown_id": "estop"}], indirect=True)
def test_unknown_id_latches_on_a_dedicated_bus(rig) -> None:
    dev, tx, samples = rig
    tx.healthy(3)
    tx.raw(0x555, [0])
    wait_for(lambda: last_safety(samples).estop, 1, what="unknown id -> e-stop")


def test_deadman_gates_motion_through_a_real_channel(request) -> None:
    profile = load_profile("tiago")
    ch = Channel(profile, None, rate_hz=100.0, require_deadman=True)
    channel = f"telemoma-test-{request.node.name}"
    seen: List[SafetySignal] = []

    def submit(sample) -> None:
        ch.submit(sample)
        if isinstance(sample, SafetySignal):
            seen.append(sample)

    def settled(what: str, **want) -> None:
        """Wait until the device has submitted a SafetySignal with these fields (it decodes asynchronously)."""
        wait_for(lambda: seen and all(getattr(seen[-1], k) == v for k, v in want.items()), 2, what=what)

    dev = CanSafetyDevice("safety", [], {"interface": "virtual", "channel": channel, "deadman": True,
                                          "frames": FRAMES}, submit)
    tx = Sender(channel)
    dev.start()
    try:
        def drive() -> None:
            ch.submit(BaseCommand(twist=np.array([0.2, 0.0, 0.0]), source="vr"))
            ch.submit(ArmCommand(side="left", source="vr", delta=np.array([0.001, 0, 0, 0, 0, 0]), engaged=True))

        def centre() -> None:
            ch.submit(BaseCommand(twist=np.zeros(3), source="vr"))

        tx.healthy(3, held=False)
        settled("pedal up", deadman=False)
        drive()
        a = ch.consolidate()
        assert a.base[0] == 0.0 and not a.arms["left"].engaged  # pedal up: nothing moves
        tx.healthy(3, held=True)
        settled("pedal down", deadman=True, arms_enabled=())
        drive()
        assert ch.consolidate().base[0] == 0.0  # pedal down with the stick pushed: a fresh start first
        centre()
        drive()
        a = ch.consolidate()
        # stick back at neutral, then pushed: the base moves; the left arm has its own engage button
        assert a.base[0] == pytest.approx(0.2) and not a.arms["left"].engaged and a.arms["right"].mode == "hold"
        tx.healthy(3, held=True, engage=True)
        settled("left engage pressed", deadman=True, arms_enabled=("left",))
        drive()
        a = ch.consolidate()
        assert a.base[0] == pytest.approx(0.2) and a.arms["left"].engaged
        tx.box(pressed=True)
        tx.pedal()
        wait_for(lambda: ch.estopped, 2, what="channel e-stop")
        tx.healthy(3)
        drive()
        assert ch.consolidate().base[0] == 0.0  # latched after release
        tx.box(reset=True)
        tx.pedal()
        wait_for(lambda: not ch.estopped, 2, what="reset from the box")
        tx.healthy(2)
        drive()
        assert ch.consolidate().base[0] == 0.0  # reset with the stick still pushed: nothing moves
        centre()
        drive()
        assert ch.consolidate().base[0] == pytest.approx(0.2)
        wait_for(lambda: ch.estopped, TIMEOUT + 2.0, what="the silent bus latching the channel's e-stop")
        drive()
        assert ch.estopped and ch.consolidate().base[0] == 0.0
    finally:
        dev.stop()
        tx.close()


# ------------------------------------------------------------------------------ configuration


@pytest.mark.parametrize("frames,match", [
    ([], "non-empty list"),
    ([{"id": 0x800, "dlc": 1, "signals": {"estop": {"byte": 0}}}],
     r"frames\[0\].id: expected an integer in \[0, 2047\]"),
    ([{"id": 1, "dlc": 9, "signals": {"estop": {"byte": 0}}}], "dlc"),
    ([{"id": 1, "dlc": 1, "signals": {"estop": {"byte": 1}}}], r"signals.estop.byte: expected an integer in \[0, 0\]"),
    ([{"id": 1, "dlc": 1, "signals": {"launch": {"byte": 0}}}], "unknown signal 'launch'"),
    ([{"id": 1, "dlc": 1, "signals": {"estop": {"byte": 0, "length": 2}}}], "boolean signal has length 1"),
    ([{"id": 1, "dlc": 1, "signals": {"estop": {"byte": 0}}, "checksum": {"byte": 0, "kind": "crc"}}], "checksum"),
    ([{"id": 1, "dlc": 1, "signals": {"estop": {"byte": 0}}}, {"id": 1, "dlc": 1, "signals": {"estop": {"byte": 0}}}],
     "already used"),
    ([{"id": 1, "dlc": 1, "timeout": -1, "signals": {"estop": {"byte": 0}}}], "timeout"),
])
def test_bad_layouts_are_rejected(frames, match) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_frames(frames, "test")


def test_layout_file_errors_name_the_file(tmp_path) -> None:
    bad = tmp_path / "layout.yaml"
    bad.write_text("frames:\n  - id: 0x101\n    dlc: 1\n    signals: {estop: {byte: 3}}\n")
    with pytest.raises(DeviceError, match=r"layout.yaml:2: frames\[0\].signals.estop.byte"):
        CanSafetyDevice("s", [], {"layout": str(bad)}, lambda s: None)
    with pytest.raises(DeviceError, match="deadman: true needs a frame with a 'deadman' signal"):
        CanSafetyDevice("s", [], {"deadman": True, "frames": [FRAMES[0]]}, lambda s: None)
    d = CanSafetyDevice("s", [], {"layout": "can_safety_layout"}, lambda s: None)  # the bundled one
    assert [f.name for f in d.frames] == ["estop_box", "pedal"]


def test_unopenable_bus_is_a_clear_error() -> None:
    dev = CanSafetyDevice("s", [], {"interface": "socketcan", "channel": "nocan0", "frames": FRAMES},
                          lambda s: None)
    with pytest.raises(DeviceError, match="cannot open socketcan channel nocan0.*ip link set nocan0 up"):
        dev.start()


def test_frame_text_parsing() -> None:
    assert parse_frame_text("101#0103") == (0x101, False, b"\x01\x03")
    assert parse_frame_text("18FF0001#") == (0x18FF0001, True, b"")
    for bad in ("101", "1#00", "101#0", "101#00112233445566778899", "zz1#00", "1" * 100):
        with pytest.raises(ValueError):
            parse_frame_text(bad)


# ------------------------------------------------------------------------------ recorded session


def test_recorded_session_replay() -> None:
    """On the virtual clock (as `telemoma replay --offline` runs it): recorded frames and the device's
    own supervision ticks come in bag-time order, however slow the machine."""
    samples: List[SafetySignal] = []
    vclock = VirtualClock(100.0)
    t0 = vclock.now()
    with use_clock(vclock):
        dev = CanSafetyDevice("safety", [], {"layout": LAYOUT, "deadman": True},
                              lambda s: samples.append((vclock.now() - t0, s)))
        rep = BagReplayer(dev, os.path.join(DATA, "can_session.bag"))
        rep.schedule(vclock)
        try:
            vclock.advance_to(t0 + max(rep.duration, 2.5) + 0.2)
        finally:
            dev.stop()
    assert rep.delivered == len(rep.messages)
    assert vclock.pending <= 1  # the stopped ticker leaves at most its last, inert, entry

    def at(t0_: float, t1_: float):  # bag time; the first sample may precede the pedal's first frame
        return [s for t, s in samples if t0_ <= t < t1_]

    assert all(not s.estop and s.deadman for s in at(0.1, 0.95))
    assert all(s.deadman is False for s in at(1.05, 1.15))
    assert dev.counts["malformed"] == 2  # the wrong DLC and the skipped counter
    assert all(not s.estop for s in at(1.25, 1.45))
    assert any(s.estop for s in at(1.5, 1.7))
    assert any(s.reset for s in at(1.75, 1.9))
    assert all(s.estop and s.deadman is False for s in at(2.15, 2.45))  # silent: latched
