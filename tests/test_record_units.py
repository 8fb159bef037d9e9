"""The recorder without a ROS graph: the episode state machine, metadata, flags, the bounded queue,
keyboard episode keys, the camera config and the bag reader's type checks."""

import json
import os
import threading
import time

import numpy as np
import pytest

from record_dry import dry_session, record_dry
from telemoma.config import ConfigError
from telemoma.config.cameras import parse_cameras
from telemoma.record import control, topics
from telemoma.record.bagread import BagReadError, read_episode, read_topics
from telemoma.record.session import RecordError, RecordingSession, RecordSettings
from telemoma.record.writer import BagWriter, Item


def test_episode_state_machine_refuses_out_of_order_events(tmp_path):
    session, profile = dry_session()
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False), session, session.assignment.path, profile)
    rec.start(ros=False)
    try:
        assert rec.request("success", "t") == (False, "no episode is recording (start one first)")
        ok, msg = rec.request("start", "t")
        assert ok and "episode 1" in msg
        ok, msg = rec.request("start", "t")
        assert not ok and "already recording" in msg
        assert not rec.request("pause", "t")[0]
        assert rec.request("discard", "t")[0]
        assert "idle" in rec.status()
    finally:
        rec.stop()
    assert not [f for f in os.listdir(tmp_path) if f.startswith("episode_")]  # discarded: nothing left


def test_outcomes_indices_metadata_and_counts(tmp_path):
    rec = record_dry(str(tmp_path), ["success", "discard", "failure"], ticks=50)
    names = sorted(f for f in os.listdir(tmp_path) if f.startswith("episode_"))
    assert names == ["episode_0001.bag", "episode_0003.bag"]  # the discarded episode 2 left nothing
    e1 = read_episode(str(tmp_path / names[0]))
    e3 = read_episode(str(tmp_path / names[1]))
    assert (e1.outcome, e3.outcome) == ("success", "failure")
    assert e1.meta["ticks"] == len(e1.actions) == 50 and e1.meta["index"] == 1 and e3.meta["index"] == 3
    assert e1.meta["topics"][topics.ACTION]["messages"] == 50
    assert [d["kind"] for d in e1.meta["devices"]] == ["scripted"]
    assert e1.meta["rate_hz"] == 100.0 and e1.meta["arms"] == ["left", "right"]
    assert [m["index"] for m in rec.episodes] == [1, 3]


def test_quality_flags_for_a_slow_loop_and_stale_parts(tmp_path):
    session, profile = dry_session(rate=100.0)
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False, min_loop_hz=200.0), session,
                           session.assignment.path, profile)
    rec.start(ros=False)
    session.start()
    try:
        rec.request("start", "t")
        session.loop.run(max_ticks=30)
        for dev in session.devices.values():
            dev.stop()  # the scripted stream goes silent while its arms are engaged: stale
        session.loop.run(max_ticks=session.loop.stats.ticks + 40)
        time.sleep(1.05)  # an episode shorter than 1 s is not rate-flagged
        session.loop.run(max_ticks=session.loop.stats.ticks + 2)
        rec.request("success", "t")
    finally:
        session.stop()
        rec.stop()
    flags = rec.episodes[-1]["flags"]
    assert any(f.startswith("loop_rate_low") for f in flags), flags
    assert any(f.startswith("stale_while_engaged") for f in flags), flags
    assert rec.episodes[-1]["stale_parts"].get("left_arm", 0) >= 1


def test_a_full_queue_drops_and_counts_without_waiting():
    w = BagWriter(maxsize=5)  # not started: nothing drains the queue
    t0 = time.perf_counter()
    results = [w.submit(Item("/x", None, 0.0)) for _ in range(50)]
    assert time.perf_counter() - t0 < 0.5  # never blocks (a generous bound: 50 non-blocking puts)
    assert results.count(True) == 5 and w.stats.dropped == {"/x": 45}


def test_episode_requests_without_a_recorder_say_so():
    control.set_handler(None)
    ok, msg = control.episode_request("start", "keyboard kb")
    assert not ok and "--record" in msg


def test_keyboard_keys_start_and_end_episodes(tmp_path):
    from telemoma.devices.keyboard import KeyboardDevice

    calls = []
    control.set_handler(lambda e, s: (calls.append((e, s)), (True, e))[1])
    try:
        kb = KeyboardDevice("kb", ["base"], {}, lambda s: None)
        for key in "1234":
            kb.handle_raw("keys", key, time.monotonic())
    finally:
        control.set_handler(None)
    assert [e for e, _ in calls] == ["start", "success", "failure", "discard"]
    assert all(s == "keyboard kb" for _, s in calls)


def test_camera_config_is_validated():
    cams = parse_cameras({"head": {"color": "/a/b/compressed", "depth": "/a/d", "rate_hz": 15}}, "f.yaml")
    assert cams[0].min_rate_hz == pytest.approx(12.0) and cams[0].topics() == ("/a/b/compressed", "/a/d")
    with pytest.raises(ConfigError, match="f.yaml: cameras.head.color"):
        parse_cameras({"head": {"color": "relative"}}, "f.yaml")
    with pytest.raises(ConfigError, match="unknown key 'fps'"):
        parse_cameras({"head": {"color": "/a", "fps": 3}}, "f.yaml")
    with pytest.raises(ConfigError, match="rate"):
        parse_cameras({"head": {"color": "/a", "rate_hz": float("nan")}}, "f.yaml")


def test_every_robot_profile_names_its_cameras():
    from telemoma.robots import load_profile

    tiago, fetch, hsr = (load_profile(r) for r in ("tiago", "fetch", "hsr"))
    assert tiago.cameras[0].color.startswith("/xtion/") and fetch.cameras[0].color.startswith("/head_camera/")
    assert [c.name for c in hsr.cameras] == ["head", "hand"]
    assert all(t.startswith("/hsrb/") for c in hsr.cameras for t in c.topics())


def test_unusable_directory(tmp_path):
    f = tmp_path / "f"
    f.write_text("")
    session, profile = dry_session()
    with pytest.raises(RecordError, match="cannot record into"):
        RecordingSession(RecordSettings(str(f)), session, session.assignment.path, profile)


def test_reader_refuses_our_topics_with_another_md5(tmp_path):
    """A bag whose /telemoma/action has another md5 (another TeleMoMa version) is a clear error."""
    from rosbags.rosbag1 import Writer

    path = tmp_path / "odd.bag"
    with Writer(path) as w:
        c = w.add_connection(topics.ACTION, "telemoma_msgs/msg/Action", msgdef="int32 x\n", md5sum="0" * 32)
        w.write(c, 1, b"\x00\x00\x00\x00")
    with pytest.raises(BagReadError, match="another TeleMoMa version"):
        read_topics(str(path), {topics.ACTION: topics.ACTION_TYPE})


def test_reader_skips_unexpected_types(tmp_path):
    from rosbags.rosbag1 import Writer

    path = tmp_path / "other.bag"
    with Writer(path) as w:
        c = w.add_connection("/xtion/rgb/image_raw/compressed", "std_msgs/msg/String", msgdef="string data\n",
                             md5sum="992ce8a1687cec8c8bd883ec73ca41d1")
        w.write(c, 1, b"\x01\x00\x00\x00a")
    assert read_topics(str(path), {"/xtion/rgb/image_raw/compressed": topics.COMPRESSED_IMAGE}) == []
    with pytest.raises(BagReadError, match="not a TeleMoMa episode"):
        read_episode(str(path))


__all__ = ["json", "np", "threading"]


def test_device_buttons_start_and_end_episodes(tmp_path):
    """A VR controller button (from the recorded raw stream) mapped with --episode-button."""
    from sensor_msgs.msg import Joy

    from telemoma.channel.assignment import load_assignment
    from telemoma.record.attach import parse_buttons
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession, resolve_bag_paths

    with pytest.raises(RecordError, match="DEVICE:TOPIC:INDEX=EVENT"):
        parse_buttons(["vr:right/joy=start"])
    buttons = parse_buttons(["vr:right/joy:4=start", "vr:right/joy:5=failure"])
    profile = load_profile("tiago")
    a = resolve_bag_paths(load_assignment("demo_vr"))
    session = TeleopSession(a, profile, create_robot(profile, dry_run=True))
    with pytest.raises(RecordError, match="no device named 'kb'"):
        RecordingSession(RecordSettings(str(tmp_path), buttons={("kb", "keys", 1): "start"}), session, a.path, profile)
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False, buttons=buttons), session, a.path, profile)
    rec.start(ros=False)
    vr = session.devices["vr"]
    try:
        for b in ([0] * 6, [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 1, 0], [0] * 6):  # one press (held over two messages)
            vr.handle_raw("right/joy", Joy(axes=[0.0, 0.0], buttons=b), time.monotonic())
        assert rec.recording and rec.index == 1
        vr.handle_raw("right/joy", Joy(axes=[0.0, 0.0], buttons=[0, 0, 0, 0, 0, 1]), time.monotonic())
        assert not rec.recording
    finally:
        rec.stop()
    assert [m["outcome"] for m in rec.episodes] == ["failure"]


def test_terminal_lines_drive_episodes():
    import io

    calls = []
    tc = control.TerminalControl(lambda e, s: (calls.append(e), (True, e))[1], lambda: "status",
                                 io.StringIO("s\n?\nbogus\ny\nd\n"))
    tc._run()
    assert calls == ["start", "success", "discard"]


def test_record_list_cli(tmp_path):
    import subprocess

    from conftest import VENV_BIN

    record_dry(str(tmp_path), ["success", "failure"], ticks=30)
    (tmp_path / ("episode_0009" + topics.ACTIVE_SUFFIX)).write_bytes(b"")
    p = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "record", "list", str(tmp_path)], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert "episode_0001.bag  success" in lines[0] and "30 ticks" in lines[0] and "task dry" in lines[0]
    assert "failure" in lines[1] and "unfinished" in lines[2] and "record repair" in lines[2]


def test_sim_rgbd_frames_decode_like_a_real_cameras():
    import cv2

    from telemoma.record.bagread import decode_color, decode_depth
    from telemoma.sim.rgbd import DEPTH_HEADER, panorama

    rgb, depth = panorama(64, 48)
    assert rgb.shape[0] == 48 and rgb.shape[1] > 6 * 64 and depth.dtype == np.uint16
    ok, png = cv2.imencode(".png", depth[:, :64])
    assert ok
    back = decode_depth(DEPTH_HEADER + png.tobytes())  # compressedDepth: 12-byte header, then PNG
    np.testing.assert_array_equal(back, depth[:, :64])
    ok, jpg = cv2.imencode(".jpg", np.ascontiguousarray(rgb[:, :64, ::-1]))
    assert decode_color(jpg.tobytes()).shape == (48, 64, 3)
    with pytest.raises(BagReadError, match="not a PNG"):
        decode_depth(jpg.tobytes())


def test_phone_page_episode_buttons(tmp_path):
    """The phone page's Rec / Success buttons arrive as Joy buttons 3 and 4 and drive episodes."""
    import json as _json

    from sensor_msgs.msg import Joy

    from telemoma.channel.assignment import load_assignment
    from telemoma.devices.web.protocol import parse_message
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession

    msg = parse_message(_json.dumps({"v": 1, "type": "pose", "seq": 1, "t": 0.0, "tracking": "lost",
                                     "buttons": {"engage": False, "episode_start": True}}))
    assert msg.buttons["episode_start"] is True and msg.buttons["episode_discard"] is False
    profile = load_profile("tiago")
    a = load_assignment("only_phone")
    session = TeleopSession(a, profile, create_robot(profile, dry_run=True))
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False), session, a.path, profile)
    rec.start(ros=False)
    phone = next(d for d in session.devices.values() if d.kind == "phone")
    try:
        phone.handle_raw("joy", Joy(buttons=[0, 0, 0, 1, 0, 0, 0]), time.monotonic())
        assert rec.recording
        phone.handle_raw("joy", Joy(buttons=[0, 0, 0, 0, 1, 0, 0]), time.monotonic())
        assert not rec.recording
    finally:
        rec.stop()
    assert [m["outcome"] for m in rec.episodes] == ["success"]


def test_episode_topic_is_latched_in_the_bag(tmp_path):
    from rosbags.rosbag1 import Reader

    record_dry(str(tmp_path), ["success"], ticks=10)
    with Reader(tmp_path / "episode_0001.bag") as r:
        conn = next(c for c in r.connections if c.topic == topics.EPISODE)
        assert conn.ext.latching == 1 and conn.msgtype == "telemoma_msgs/msg/Episode"
