"""Raw device streams: a session whose VR device replays a bag records that stream on
/telemoma/raw/vr/..., and a recorded episode replays through `source: bag` exactly like the original."""

import os

import numpy as np

from conftest import ROOT
from telemoma.channel.assignment import load_assignment
from telemoma.record.bagread import read_topics
from telemoma.record.session import RecordingSession, RecordSettings
from telemoma.robots import create_robot, load_profile
from telemoma.teleop import TeleopSession, resolve_bag_paths

SOURCE = os.path.join(ROOT, "tests", "data", "vr_reanchor.bag")
RAW = {f"/telemoma/raw/vr/{t}": typ for t, typ in (("left/pose", "geometry_msgs/PoseStamped"),
                                                    ("right/pose", "geometry_msgs/PoseStamped"),
                                                    ("right/joy", "sensor_msgs/Joy"))}


def _record(bag: str, directory: str) -> str:
    profile = load_profile("tiago")
    a = resolve_bag_paths(load_assignment(os.path.join(ROOT, "configs", "demo_vr.yaml")), bag)
    session = TeleopSession(a, profile, create_robot(profile, dry_run=True))
    rec = RecordingSession(RecordSettings(directory, end_as="success"), session, a.path, profile)
    rec.start(ros=False)
    session.start()
    try:
        session.run(duration=max(r.duration for r in session.replayers) + 0.5)
    finally:
        session.stop()
        rec.stop()
    return os.path.join(directory, "episode_0001.bag")


def _poses(path: str, topic: str):
    msgs = read_topics(path, {topic: RAW[topic]})
    return np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for _, m, _ in msgs])


def test_recorded_raw_stream_replays_like_the_original(tmp_path):
    first = _record(SOURCE, str(tmp_path / "a"))
    src = {t: _poses(SOURCE, t) for t in ("/telemoma/raw/vr/right/pose", "/telemoma/raw/vr/left/pose")}
    for t, ref in src.items():
        got = _poses(first, t)
        assert len(ref) > 50
        assert len(got) == len(ref)
        np.testing.assert_array_equal(np.nan_to_num(got, nan=9.0), np.nan_to_num(ref, nan=9.0))
    joy_src = [list(m.buttons) for _, m, _ in read_topics(SOURCE, {"/telemoma/raw/vr/right/joy": "sensor_msgs/Joy"})]
    joy_rec = [list(m.buttons) for _, m, _ in read_topics(first, {"/telemoma/raw/vr/right/joy": "sensor_msgs/Joy"})]
    assert joy_rec == joy_src
    # the recorded episode is itself a `source: bag` recording: replaying it records the same stream
    second = _record(first, str(tmp_path / "b"))
    for t, ref in src.items():
        np.testing.assert_array_equal(np.nan_to_num(_poses(second, t), nan=9.0), np.nan_to_num(ref, nan=9.0))
