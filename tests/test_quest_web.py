"""Quest-in-its-browser at the WebSocket boundary: WebXR-shaped xr messages (gamepads, tracked hands,
lost tracking, garbage) through the real server into the shared VR mapping and a real Channel."""

import contextlib
import json
import logging
import os
import time
from typing import Any, Dict, List, Optional

import numpy as np
import pytest
from websockets.sync.client import connect

from conftest import free_port, wait_for
from quest_rig import recording_quest
from telemoma.channel.assignment import parse_assignment
from telemoma.channel.consolidate import Channel
from telemoma.devices.quest_web import QuestWebDevice
from telemoma.devices.replay import start_device
from telemoma.robots import load_profile
from test_phone_server import _ctx, client_ms, drain

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
IDENT = [0.0, 0.0, 0.0, 1.0]


@pytest.fixture
def quest(tmp_path):
    port = free_port()
    a = parse_assignment(f"""
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params: {{port: {port}, cert_dir: {tmp_path}, silence_ms: 200, gripper_mode: toggle}}
""")
    ch = Channel(load_profile("tiago"), a, rate_hz=100.0)
    spec = a.devices["quest"]
    dev = QuestWebDevice("quest", list(spec.parts), spec.params, ch.submit)
    dev.start()
    with contextlib.ExitStack() as stack:
        def open_ws(role: str = "quest") -> Any:
            ws = stack.enter_context(connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=20))
            ws.send(json.dumps({"v": 1, "type": "hello", "role": role, "token": dev.server.token}))
            return ws
        yield dev, ch, open_ws
    dev.stop()


def xr(seq: int, inputs: Dict[str, Any], head: Optional[Dict[str, Any]] = None) -> str:
    msg: Dict[str, Any] = {"v": 1, "type": "xr", "seq": seq, "t": client_ms(), "inputs": inputs}
    if head is not None:
        msg["head"] = head
    return json.dumps(msg)


def pad(p: Optional[List[float]], grip: float = 0.0, trigger: float = 0.0, axes: Optional[List[float]] = None,
        by: float = 0.0) -> Dict[str, Any]:
    return {"pose": None if p is None else {"p": p, "q": IDENT}, "buttons": [trigger, grip, 0, 0, 0, by],
            "axes": axes or [0, 0, 0, 0]}


def hand(wrist: List[float], pinch_index: bool, pinch_middle: bool) -> Dict[str, Any]:
    thumb = [wrist[0], wrist[1], wrist[2] - 0.1]
    near = lambda on: [thumb[0] + (0.005 if on else 0.08), thumb[1], thumb[2]]  # noqa: E731
    return {"pose": None, "hand": {"wrist": {"p": wrist, "q": IDENT}, "thumb": thumb, "index": near(pinch_index),
                                   "middle": near(pinch_middle)}}


def welcome(ws: Any) -> None:
    assert json.loads(ws.recv(timeout=5))["type"] == "welcome"


def test_controllers_drive_arms_base_and_gripper_toggle(quest):
    dev, ch, open_ws = quest
    ws = open_ws()
    welcome(ws)
    drain(ch)
    grippers = []
    total = np.zeros(6)
    for k in range(30):
        trig = 1.0 if 10 <= k < 14 else 0.0  # one trigger click -> toggle closes
        ws.send(xr(k, {"right": pad([0.2, 1.0 + 0.002 * k, -0.3], grip=1.0, trigger=trig),
                       "left": pad([-0.2, 1.0, -0.3], axes=[0, 0, 0.0, -1.0])},
                   head={"p": [0, 1.6, 0], "q": IDENT}))
        time.sleep(0.02)
        act = ch.consolidate()
        total += act.arms["right"].delta
        grippers.append(act.grippers["right"])
    assert act.base[0] == pytest.approx(0.3)  # left stick pushed forward (gamepad y -1)
    wait_for(lambda: dev.frames == 30, 5, what="the server to handle 30 frames")
    total += drain(ch, 0.1)["right"]
    assert grippers[0] == 1.0 and grippers[-1] == 0.0
    assert total[:3] == pytest.approx([0.0, 0.0, 0.058], abs=1e-3)  # 29 steps of 2 mm up -> robot +z


def test_hand_tracking_pinches_engage_and_lost_hand_disengages(quest, caplog):
    dev, ch, open_ws = quest
    ws = open_ws()
    welcome(ws)
    drain(ch)
    total = np.zeros(6)
    for k in range(20):  # middle pinch = grip held; the wrist moves forward 2 mm per frame
        ws.send(xr(k, {"left": hand([-0.2, 1.0, -0.3 - 0.002 * k], False, True)}))
        time.sleep(0.02)
        total += drain(ch)["left"]
    wait_for(lambda: dev.frames == 20, 5, what="the server to handle 20 frames")
    total += drain(ch, 0.1)["left"]
    assert total[:3] == pytest.approx([0.038, 0.0, 0.0], abs=1e-3)
    with caplog.at_level(logging.WARNING, logger="telemoma.device.quest"):
        ws.send(xr(20, {"left": {"pose": None}}))  # the hand is not tracked this frame
        wait_for(lambda: "lost tracking" in caplog.text, 3, what="the lost-tracking log line")
    assert not ch.consolidate().arms["left"].engaged


def test_malformed_xr_and_wrong_role_messages(quest, caplog):
    dev, ch, open_ws = quest
    ws = open_ws()
    welcome(ws)
    n0 = dev.frames
    for k in range(5):
        ws.send(xr(k, {"right": pad([0.2, 1.0, -0.3 - 0.002 * k], grip=1.0)}))
        time.sleep(0.02)
    wait_for(lambda: dev.frames == n0 + 5, 5, what="the server to handle 5 frames")
    assert ch.consolidate().arms["right"].engaged
    bad = [
        xr(6, {"right": {"pose": {"p": [0, 0, 0], "q": IDENT}, "buttons": [2.0]}}),  # value > 1
        xr(7, {"right": {"pose": {"p": [0, 0, 0], "q": IDENT}, "buttons": [0.0] * 40}}),  # too many
        xr(8, {"middle": pad([0, 0, 0])}),  # no such hand
        json.dumps({"v": 1, "type": "pose", "seq": 9, "t": 0, "tracking": "lost", "buttons": {"engage": True}}),
    ]
    why = ["buttons[0]: 2.0 is not a finite number", "at most 16 numbers", "unknown key(s) middle",
           "sends XRFrame or EpisodeButton messages, not PhonePose"]
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):
        for m, w in zip(bad, why):
            ws.send(m)
            reply = json.loads(ws.recv(timeout=5))
            assert reply["type"] == "error" and w in reply["message"], reply
    assert "invalid message" in caplog.text  # logged once; repeats are counted, not logged each time
    assert not ch.consolidate().arms["right"].engaged
    # a phone cannot take the Quest's place
    phone = open_ws("phone")
    assert "no phone" in json.loads(phone.recv(timeout=5))["message"]


def test_silence_stops_the_base_and_both_arms(quest):
    dev, ch, open_ws = quest
    ws = open_ws()
    welcome(ws)
    n0 = dev.frames
    for k in range(5):
        ws.send(xr(k, {"right": pad([0.2, 1.0, -0.3], grip=1.0), "left": pad([-0.2, 1, -0.3], axes=[0, 0, 0, -1])}))
        time.sleep(0.02)
    wait_for(lambda: dev.frames == n0 + 5, 5, what="the server to handle 5 frames")
    act = ch.consolidate()
    assert act.arms["right"].engaged and act.base[0] > 0
    time.sleep(0.3)  # > silence_ms (200) after the last frame: the condition below holds from then on
    act = ch.consolidate()
    assert not act.arms["right"].engaged and np.all(act.base == 0)


def test_quest_replays_a_vr_raw_bag():
    out: List[Any] = []
    dev = QuestWebDevice("quest", ["right_arm"], {"source": "bag", "bag": os.path.join(DATA, "vr_reanchor.bag"),
                                                  "topic_prefix": "/telemoma/raw/vr", "rate": 4.0}, out.append)
    rep = start_device(dev)
    assert rep is not None and rep.finished.wait(5)
    moved = np.sum([s.delta for s in out if s.engaged], axis=0)
    assert moved[:3] == pytest.approx([0.10, 0.0, 0.05], abs=2e-3)


def episode(seq: int, event: Any) -> str:
    return json.dumps({"v": 1, "type": "episode", "seq": seq, "t": client_ms(), "event": event})


def test_episode_buttons_are_validated_and_become_the_raw_episode_topic(quest):
    """The Quest page's episode buttons: one validated `episode` message per click -> a press and a
    release on the raw `episode` topic (Joy [start, success, failure, discard]); bad ones are refused."""
    dev, ch, open_ws = quest
    seen: List[Any] = []
    orig = dev.handle_raw

    def tap(topic: str, msg: Any, stamp: float) -> None:
        if topic == "episode":
            seen.append(list(msg.buttons))
        orig(topic, msg, stamp)

    dev.handle_raw = tap
    ws = open_ws()
    welcome(ws)
    for k, event in enumerate(("start", "success", "failure", "discard")):
        ws.send(episode(k, event))
    wait_for(lambda: dev.episode_presses == 4, 5, what="four episode button presses")
    assert seen == [[1, 0, 0, 0], [0] * 4, [0, 1, 0, 0], [0] * 4, [0, 0, 1, 0], [0] * 4, [0, 0, 0, 1], [0] * 4]
    bad = [(episode(10, "pause"), "episode.event: expected one of start, success, failure, discard"),
           (episode(11, 1), "episode.event: expected one of"),
           (json.dumps({"v": 1, "type": "episode", "seq": 12, "t": client_ms()}), "missing event"),
           (json.dumps({"v": 1, "type": "episode", "seq": 13, "t": client_ms(), "event": "start", "x": 1}),
            "unknown key(s) x"),
           (episode(3, "start"), "replayed or reordered")]  # seq shared with the xr stream: no replay
    for m, why in bad:
        ws.send(m)
        reply = json.loads(ws.recv(timeout=5))
        assert reply["type"] == "error" and why in reply["message"], reply
    assert dev.episode_presses == 4 and len(seen) == 8  # nothing refused reached the device
    # the robot is not driven by episode buttons: nothing engaged, base still
    act = ch.consolidate()
    assert not any(a.engaged for a in act.arms.values()) and np.all(act.base == 0)


def test_phone_connections_cannot_send_episode_messages(tmp_path):
    from telemoma.devices.phone import PhoneDevice

    port = free_port()
    a = parse_assignment(f"""
devices:
  phone:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {port}, cert_dir: {tmp_path}}}
""")
    ch = Channel(load_profile("tiago"), a, rate_hz=100.0)
    dev = PhoneDevice("phone", ["right_arm", "right_gripper"], a.devices["phone"].params, ch.submit)
    dev.start()
    try:
        with connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=20) as ws:
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": dev.server.token}))
            welcome(ws)
            ws.send(episode(0, "start"))
            reply = json.loads(ws.recv(timeout=5))
            assert reply["type"] == "error" and "sends PhonePose messages, not EpisodeButton" in reply["message"]
    finally:
        dev.stop()


def test_quest_episode_buttons_drive_a_recording_session(tmp_path):
    """Through the real server into a RecordingSession: Rec starts an episode, Success saves it."""
    with recording_quest(tmp_path) as (port, dev, rec):
        with connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=20) as ws:
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "quest", "token": dev.server.token}))
            welcome(ws)
            ws.send(episode(0, "start"))
            wait_for(lambda: rec.recording, 5, what="the Rec button to start an episode")
            ws.send(episode(1, "start"))  # a second Rec while recording is refused, nothing changes
            ws.send(episode(2, "success"))
            wait_for(lambda: not rec.recording, 5, what="the Success button to end it")
            with rec.finished:
                assert rec.finished.wait_for(lambda: len(rec.episodes) == 1, timeout=30)
    assert [m["outcome"] for m in rec.episodes] == ["success"] and rec.episodes[0]["index"] == 1
    from telemoma.record.bagread import read_topics

    bag = str(tmp_path / "eps" / "episode_0001.bag")
    pressed = [list(m.buttons) for _, m, _ in read_topics(bag, {"/telemoma/raw/quest_web/episode": "sensor_msgs/Joy"})]
    # Rec's release, the refused second Rec (press, release), then Success: recorded, so a replay repeats them
    assert pressed == [[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 1, 0, 0]]
