"""The time of a message is its sender's: a backlog (a stalled link, a flood) never drives the robot.

The client stamps each message with its own clock (`t`); the server measures the offset from the
hello on and drops, when it processes a message, anything older than the device's max_age (200 ms)."""

import json
import time
from typing import Any, List, Tuple

import numpy as np
import pytest
from websockets.sync.client import connect

from conftest import wait_for
from telemoma.channel.schema import ArmCommand
from telemoma.devices.web.clock import SenderClock
from test_phone_server import IDENTITY, _ctx, drain, welcome
from test_security_web import attacker, phone_session


def _msg(seq: int, t_ms: float, z: float, engage: bool = True) -> str:
    return json.dumps({"v": 1, "type": "pose", "seq": seq, "t": t_ms, "tracking": "6dof",
                       "pose": {"p": [0.0, 1.0, z], "q": IDENTITY}, "buttons": {"engage": engage}})


@pytest.fixture
def phone(tmp_path):
    s = phone_session(str(tmp_path), ", max_rate_hz: 1000, burst: 1000")
    ch = s["channel"]
    seen: List[Tuple[float, Any]] = []  # (channel time at submit, sample)
    raw = ch.submit

    def submit(sample: Any) -> bool:
        seen.append((ch.clock(), sample))
        return raw(sample)

    s["device"]._emit = submit  # every sample the device hands the channel, with when
    s["seen"] = seen
    with connect(f"wss://127.0.0.1:{s['port']}/ws", ssl=_ctx(), open_timeout=5) as ws:
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "arm": "right", "token": s["server"].token,
                            "t": time.monotonic() * 1e3}))
        welcome(ws)
        s["ws"] = ws
        yield s
    s["device"].stop()


def test_backlog_after_a_stall_does_not_move_the_arm(phone):
    """2 s stall: the client keeps producing engaged motion for 1.5 s, then releases engage; the link
    then delivers all of it at once. Nothing of the backlog may move the arm."""
    ws, ch, srv = phone["ws"], phone["channel"], phone["server"]
    seq, z = 0, 0.0
    for _ in range(20):  # live: the arm follows
        ws.send(_msg(seq, time.monotonic() * 1e3, z))
        seq, z = seq + 1, z - 0.002
        time.sleep(0.02)
    wait_for(lambda: srv.stats["messages"] >= 20, 5, what="the live messages")
    assert drain(ch, 0.05)["right"][0] > 0.03
    queued = []
    t_end = time.monotonic() + 2.0
    while time.monotonic() < t_end:  # the stall: produced (and stamped) now, delivered later
        engage = t_end - time.monotonic() > 0.5
        queued.append(_msg(seq, time.monotonic() * 1e3, z, engage=engage))
        seq, z = seq + 1, z - 0.002
        time.sleep(0.02)
    drain(ch)
    late_before = srv.stats["late"]
    for m in queued:
        ws.send(m)
    wait_for(lambda: srv.stats["late"] + srv.stats["messages"] >= late_before + 20 + len(queued) - 5, 10,
             what="the backlog to be processed")
    moved = drain(ch, 0.3)["right"]
    assert np.allclose(moved, 0.0, atol=1e-9), moved
    assert srv.stats["late"] - late_before >= 0.7 * len(queued)
    assert not ch.consolidate().arms["right"].engaged


def test_after_a_flood_from_another_process_stops_the_arm_stops_within_the_age_limit(tmp_path):
    # (a generous handshake deadline: this test is about the flood, not about a loaded machine's TLS)
    s = phone_session(str(tmp_path), ", max_rate_hz: 1000, burst: 1000, handshake_ms: 30000")
    ch, srv = s["channel"], s["server"]
    seen: List[Tuple[float, Any]] = []
    raw = ch.submit
    s["device"]._emit = lambda sample: (seen.append((ch.clock(), sample)), raw(sample))[1]
    try:
        out = attacker("flood", str(s["port"]), srv.token, "4000", timeout=120)
        assert out["welcome"] == "welcome"
        arm = [(t, x) for t, x in seen if isinstance(x, ArmCommand) and x.engaged]
        assert arm, "nothing of the flood was used"
        limit = srv._endpoints[0].max_age_s
        ages = [t - x.stamp for t, x in arm]
        assert max(ages) <= limit + 0.05, max(ages)  # + the device's own work
        # the arm stops moving at most max_age after the operator's last message
        assert arm[-1][0] <= out["last_send"] + limit + 0.05, (arm[-1][0] - out["last_send"], srv.stats)
    finally:
        s["device"].stop()


def test_the_sender_clock_never_stamps_in_the_future_and_ages_a_backlog():
    c = SenderClock()
    # the client's clock is 1000 s behind ours; 5 ms transit
    stamp, age = c.observe(0.0, 1000.005)
    assert stamp == pytest.approx(1000.005) and age == 0.0
    stamp, age = c.observe(20.0, 1000.024)  # faster delivery: the offset estimate tightens
    assert stamp == pytest.approx(1000.024) and age == 0.0
    stamp, age = c.observe(40.0, 1002.5)  # sent 2.46 s ago (a stall)
    assert age == pytest.approx(2.456, abs=1e-3) and stamp < 1002.5
    stamp, age = c.observe(1e9, 1002.6)  # a client claiming the far future is stamped now, not later
    assert stamp <= 1002.6
    # a client clock that runs slow by 100 ppm stays fresh over an hour
    c = SenderClock()
    for k in range(3600):
        _, age = c.observe(k * 1000.0 * (1 - 1e-4), 5.0 + k)
    assert age < 0.05
