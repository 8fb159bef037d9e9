"""Phones over the real HTTPS/WebSocket server into a real Channel: two arms on one port, disconnect and
silence disengage, hostile messages are logged and answered safely while the server keeps running."""

import contextlib
import dataclasses
import json
import logging
import math
import os
import ssl
import stat
import time
import urllib.request
from typing import Any, Dict, List, Optional

import numpy as np
import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from conftest import free_port, wait_for
from telemoma.channel.assignment import parse_assignment
from telemoma.channel.consolidate import Channel
from telemoma.devices.phone import PhoneDevice
from telemoma.devices.web.certs import CERT_NAME, KEY_NAME, fingerprint
from telemoma.robots import load_profile

IDENTITY = [0.0, 0.0, 0.0, 1.0]


def _ctx() -> ssl.SSLContext:
    ctx = ssl.create_default_context()
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE  # the page's certificate is self-signed
    return ctx


class Session:
    """Two phone devices (one per arm) on one port feeding a real Channel."""

    def __init__(self, tmp: str, extra: str = "") -> None:
        self.port = free_port()
        a = parse_assignment(f"""
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
    params: {{port: {self.port}, cert_dir: {tmp}, silence_ms: 200{extra}}}
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {self.port}, cert_dir: {tmp}, silence_ms: 200{extra}}}
""")
        # Staleness is not what these tests check (test_channel does): a loaded machine may not run
        # this thread for longer than the profile's 0.2 s, which would drop the deltas being counted.
        profile = load_profile("tiago")
        profile = dataclasses.replace(profile, timeouts=dataclasses.replace(profile.timeouts, arm=5.0, gripper=5.0))
        self.channel = Channel(profile, a, rate_hz=100.0)
        self.devices = [PhoneDevice(n, list(s.parts), s.params, self.channel.submit) for n, s in a.devices.items()]
        for d in self.devices:
            d.start()
        self.server = self.devices[0].server
        assert self.server is self.devices[1].server  # one shared server
        self.sockets = contextlib.ExitStack()

    def url(self) -> str:
        return f"wss://127.0.0.1:{self.port}/ws"

    def phone(self, arm: str = "auto", token: Optional[str] = None) -> Any:
        """A connected phone that said hello (with the server's own token unless one is given)."""
        ws = self.sockets.enter_context(connect(self.url(), ssl=_ctx(), open_timeout=20))
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "arm": arm, "t": client_ms(),
                            "token": self.server.token if token is None else token}))
        return ws

    def stream(self, ws: Any, *args: Any, **kw: Any) -> int:
        """stream(), then wait until the server has handled those messages (a loaded CI machine is slow)."""
        before = self.server.stats["messages"]
        seq = stream(ws, *args, **kw)
        n = args[3]
        wait_for(lambda: self.server.stats["messages"] >= before + n, 5, what=f"the server to handle {n} messages")
        return seq

    def stop(self) -> None:
        self.sockets.close()
        for d in self.devices:
            d.stop()


@pytest.fixture
def session(tmp_path):
    s = Session(str(tmp_path))
    yield s
    s.stop()


def client_ms() -> float:
    """The client's clock at sending, in ms (a page uses performance.now())."""
    return time.monotonic() * 1000.0


def pose(seq: int, p: List[float], engage: bool = True, q: Optional[List[float]] = None,
         gripper: bool = False, tracking: str = "6dof") -> str:
    return json.dumps({"v": 1, "type": "pose", "seq": seq, "t": client_ms(), "tracking": tracking,
                       "pose": {"p": p, "q": q or IDENTITY}, "buttons": {"engage": engage, "gripper": gripper}})


def welcome(ws: Any) -> Dict[str, Any]:
    msg = json.loads(ws.recv(timeout=5))
    assert msg["type"] == "welcome", msg
    return msg


def drain(ch: Channel, seconds: float = 0.0) -> Dict[str, np.ndarray]:
    """Consolidate for a while (as the control loop would); the summed deltas per arm."""
    moved = {"left": np.zeros(6), "right": np.zeros(6)}
    end = time.monotonic() + seconds
    while True:
        act = ch.consolidate()
        for side in moved:
            moved[side] += act.arms[side].delta
        if time.monotonic() >= end:
            return moved
        time.sleep(0.01)


def stream(ws: Any, start_seq: int, start: List[float], step: List[float], n: int, **kw: Any) -> int:
    for k in range(n):
        ws.send(pose(start_seq + k, [float(x) for x in np.add(start, np.multiply(step, k))], **kw))
        time.sleep(0.02)
    return start_seq + n


def test_two_phones_drive_two_arms_on_one_port(session):
    left, right = session.phone("left"), session.phone("right")
    assert welcome(left)["arm"] == "left" and welcome(right)["arm"] == "right"
    drain(session.channel)
    before = session.server.stats["messages"]
    moved = {"left": np.zeros(6), "right": np.zeros(6)}
    for k in range(26):
        left.send(pose(k, [0.0, 0.0, -0.002 * k]))  # forward (-z) -> robot +x
        right.send(pose(k, [0.0, 0.001 * k, 0.0]))  # up -> robot +z
        time.sleep(0.02)
        for side, d in drain(session.channel).items():
            moved[side] += d
    wait_for(lambda: session.server.stats["messages"] >= before + 52, 5, what="the server to handle 52 messages")
    for side, d in drain(session.channel).items():
        moved[side] += d
    assert moved["left"][:3] == pytest.approx([0.05, 0.0, 0.0], abs=1e-3)
    assert moved["right"][:3] == pytest.approx([0.0, 0.0, 0.025], abs=1e-3)
    left.close()
    right.close()


def test_disconnect_disengages_at_once_and_reconnect_reanchors(session, caplog):
    ws = session.phone("right")
    welcome(ws)
    seq = session.stream(ws, 0, [0, 0, 0], [0, 0, -0.002], 10)
    assert session.channel.consolidate().arms["right"].engaged
    with caplog.at_level(logging.INFO, logger="telemoma.web"):
        ws.close()
        wait_for(lambda: "disconnected" in caplog.text, 3, what="the disconnect log line")
    act = session.channel.consolidate()
    assert not act.arms["right"].engaged and act.arms["right"].mode == "hold"
    # the operator walked 1 m away meanwhile; a new connection with engage held must not jump
    ws = session.phone("right")
    welcome(ws)
    drain(session.channel)
    session.stream(ws, seq, [0, 0, -1.0], [0, 0, -0.002], 10)
    moved = drain(session.channel, 0.1)["right"]
    assert moved[0] == pytest.approx(0.018, abs=1e-3)  # 9 steps of 2 mm: the first frame only anchors
    ws.close()


def test_silence_disengages_and_resume_does_not_jump(session, caplog):
    ws = session.phone("left")
    welcome(ws)
    seq = session.stream(ws, 0, [0, 0, 0], [0, 0, -0.002], 5)
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):  # silence_ms: 200, connection still open
        wait_for(lambda: "no message for 200 ms" in caplog.text, 3, what="the silence warning")
    assert not session.channel.consolidate().arms["left"].engaged
    drain(session.channel)
    session.stream(ws, seq, [0, 0, -0.5], [0, 0, -0.002], 6)
    assert drain(session.channel, 0.1)["left"][0] == pytest.approx(0.010, abs=1e-3)
    ws.close()


def _expect_error(ws: Any, text: str) -> None:
    msg = json.loads(ws.recv(timeout=5))
    assert msg["type"] == "error" and text in msg["message"], msg


@pytest.mark.parametrize("bad, why", [
    ("{not json", "not valid JSON"),
    ('[1, 2]', "must be a JSON object"),
    (json.dumps({"v": 2, "type": "pose"}), "unsupported protocol version"),
    (json.dumps({"v": 1, "type": "launch"}), "unknown message type"),
    ('{"v": 1, "type": "pose", "seq": 9, "t": 0, "tracking": "6dof", "pose": {"p": [NaN, 0, 0], '
     '"q": [0, 0, 0, 1]}, "buttons": {"engage": true}}', "non-finite"),
    (pose(9, [0, 0, 0], q=[0.0, 0.0, 0.5, 0.5]), "not a unit quaternion"),
    (pose(9, [0, 1e6, 0]), "not a finite number in"),
    (json.dumps({"v": 1, "type": "pose", "seq": 9, "t": 0, "tracking": "6dof", "buttons": {"engage": True}}),
     "pose: required"),
    (json.dumps({"v": 1, "type": "pose", "seq": 9, "t": 0, "tracking": "6dof", "pose": {"p": [0, 0, 0],
                 "q": IDENTITY}, "buttons": {"engage": "yes"}}), "buttons.engage"),
    (json.dumps({"v": 1, "type": "pose", "seq": 9, "t": 0, "tracking": "6dof", "pose": {"p": [0, 0, 0],
                 "q": IDENTITY}, "buttons": {"engage": True}, "exec": "rm -rf /"}), "unknown key(s) exec"),
    ("[" * 3000 + "]" * 3000, "nested too deeply"),
    (pose(2, [0, 0, 0]), "replayed or reordered"),
])
def test_invalid_message_disengages_is_answered_and_logged(session, caplog, bad, why):
    ws = session.phone("right")
    welcome(ws)
    seq = session.stream(ws, 0, [0, 0, 0], [0, 0, -0.002], 5)
    assert session.channel.consolidate().arms["right"].engaged
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):
        ws.send(bad)
        _expect_error(ws, why)
    assert "invalid message" in caplog.text
    assert not session.channel.consolidate().arms["right"].engaged
    # the connection and the server keep working: the next good message re-engages (re-anchored)
    session.stream(ws, seq + 10, [0, 0, -0.3], [0, 0, -0.002], 4)
    assert drain(session.channel, 0.1)["right"][0] == pytest.approx(0.006, abs=1e-3)
    ws.close()


def test_oversized_message_closes_that_connection_only(session, caplog):
    ws = session.phone("right")
    welcome(ws)
    session.stream(ws, 0, [0, 0, 0], [0, 0, -0.002], 3)
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):
        ws.send(json.dumps({"v": 1, "type": "pose", "pad": "x" * 20000}))
        with pytest.raises(ConnectionClosed):
            for _ in range(5):
                ws.recv(timeout=3)
        wait_for(lambda: "larger than" in caplog.text, 3, what="the oversized-message log line")
    # the log line comes before the server's disconnect handling: wait for the disengage it causes
    wait_for(lambda: not session.channel.consolidate().arms["right"].engaged, 5, what="the arm to disengage")
    ws2 = session.phone("right")
    welcome(ws2)
    ws2.close()


def test_too_fast_is_rate_limited(session, caplog):
    ws = session.phone("left")
    welcome(ws)
    drain(session.channel)
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):
        for k in range(300):  # as fast as the socket takes them, 1 mm each
            ws.send(pose(k, [0.0, 0.0, -0.001 * k]))
        wait_for(lambda: session.server.stats["rate_limited"] > 100, 3, what="rate limiting")
    assert "faster than 100 messages/s" in caplog.text
    accepted = session.server.stats["messages"]
    assert accepted < 150  # the burst (20) and ~100/s, not 300
    ws.close()


def test_token_is_required_when_configured(tmp_path, caplog):
    s = Session(str(tmp_path), extra=", token: s3cret-token")
    try:
        with caplog.at_level(logging.WARNING, logger="telemoma.web"):
            bad = s.phone("left", token="guess")
            _expect_error(bad, "wrong or missing token")
            with pytest.raises(ConnectionClosed):
                bad.recv(timeout=3)
        assert "refused" in caplog.text
        assert not s.channel.consolidate().arms["left"].engaged
        good = s.phone("left", token="s3cret-token")
        welcome(good)
        good.close()
        assert s.server.urls("/phone", with_token=True)[0].endswith("/phone?token=s3cret-token")
        assert "s3cret-token" not in s.server.how_to_open("/phone")
    finally:
        s.stop()


def test_an_arm_takes_one_phone_and_auto_picks_the_free_one(session):
    a = session.phone("right")
    welcome(a)
    stream(a, 0, [0, 0, 0], [0, 0, 0], 2)
    b = session.phone("right")
    _expect_error(b, "already driven")
    c = session.phone("auto")
    assert welcome(c)["arm"] == "left"
    d = session.phone("auto")
    _expect_error(d, "already driven")
    for ws in (a, b, c, d):
        ws.close()


def test_page_is_served_and_nothing_else(session, tmp_path):
    ctx = _ctx()
    with urllib.request.urlopen(f"https://127.0.0.1:{session.port}/phone", context=ctx, timeout=5) as r:
        body = r.read().decode()
        assert r.headers["Content-Type"].startswith("text/html")
        assert "default-src 'self'" in r.headers["Content-Security-Policy"]
    assert "HOLD TO MOVE" in body and "/static/phone.js" in body
    for path in ("/static/../server.py", "/etc/passwd", "/static/nothing.js"):
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(f"https://127.0.0.1:{session.port}{path}", context=ctx, timeout=5)
        assert e.value.code == 404
    key = os.path.join(str(tmp_path), KEY_NAME)
    assert stat.S_IMODE(os.stat(key).st_mode) == 0o600


def test_certificate_is_created_once_and_reused(tmp_path):
    first = Session(str(tmp_path))
    fp = fingerprint(os.path.join(str(tmp_path), CERT_NAME))
    first.stop()
    second = Session(str(tmp_path))
    try:
        assert fingerprint(os.path.join(str(tmp_path), CERT_NAME)) == fp
    finally:
        second.stop()


def test_orientation_only_phone_rotates_but_does_not_translate(session):
    ws = session.phone("left")
    welcome(ws)
    drain(session.channel)
    before = session.server.stats["messages"]
    for k in range(11):
        a = 0.02 * k  # turning about up (VR +y) -> robot +z rotation
        ws.send(pose(k, [0.5 * k, 0, 0], q=[0.0, math.sin(a / 2), 0.0, math.cos(a / 2)], tracking="orientation"))
        time.sleep(0.02)
    wait_for(lambda: session.server.stats["messages"] >= before + 11, 5, what="the server to handle 11 messages")
    moved = drain(session.channel, 0.1)["left"]
    assert moved[:3] == pytest.approx([0, 0, 0], abs=1e-9)
    assert moved[3:] == pytest.approx([0, 0, 0.2], abs=2e-3)
    ws.close()


def test_gripper_button_toggles(session):
    ws = session.phone("right")
    welcome(ws)
    presses = [False, True, True, False, False, True, False]
    seen = []
    for k, g in enumerate(presses):
        before = session.server.stats["messages"]
        ws.send(pose(k, [0, 0, 0], engage=False, gripper=g))
        wait_for(lambda b=before: session.server.stats["messages"] > b, 5, what="the server to handle the message")
        seen.append(session.channel.consolidate().grippers["right"])
    assert seen == [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    ws.close()


def test_a_phone_cannot_drive_two_arms():
    from telemoma.devices.base import DeviceError

    with pytest.raises(DeviceError, match="one phone device per arm"):
        PhoneDevice("p", ["left_arm", "right_arm"], {}, lambda s: None)
