"""The recorder process and its link: drops are counted (never silent) and reach the episode's
metadata, a dead recorder process stops recording with one message while the loop goes on, the
recorder runs at a lower CPU priority, and the link never blocks a producer."""

import logging
import os
import signal
import time

from conftest import wait_for
from record_dry import dry_session
from telemoma.record import topics
from telemoma.record.bagread import read_episode
from telemoma.record.link import ProcLink
from telemoma.record.session import RecordingSession, RecordSettings


def test_a_full_link_drops_and_counts_without_waiting():
    link = ProcLink(maxsize=5)  # not started: nothing drains it
    t0 = time.perf_counter()
    results = [link.submit("/x", ("tick", k, 0.0, None, None)) for k in range(50)]
    assert time.perf_counter() - t0 < 0.5  # never blocks (a generous bound: 50 appends)
    assert results.count(True) == 5 and link.local_dropped == {"/x": 45} and link.stats.dropped == {"/x": 45}
    assert link.control(("open", "/nowhere"))  # opens and closes are never dropped


def test_dropped_records_are_counted_in_the_episode_and_flagged(tmp_path):
    session, profile = dry_session()
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False, queue_size=1), session,
                           session.assignment.path, profile)
    rec.start(ros=False)
    try:
        assert rec.request("start", "t")[0]
        sent = sum(rec.writer.submit(topics.ACTION, ("raw", "/telemoma/raw/x", ("std_msgs/String", b"\0\0\0\0",
                                                                                "992ce8a1687cec8c8bd883ec73ca41d1",
                                                                                "string data\n"), 1.0, None))
                   for _ in range(200))  # a burst the 50 Hz sender cannot have drained
        assert rec.request("success", "t")[0]
        with rec.finished:
            assert rec.finished.wait_for(lambda: len(rec.episodes) == 1, timeout=30)
    finally:
        rec.stop()
    meta = rec.episodes[0]
    dropped = meta["dropped"].get(topics.ACTION, 0)
    assert dropped == 200 - sent and dropped >= 100, meta["dropped"]
    assert any(f.startswith("dropped_frames") for f in meta["flags"])
    saved = read_episode(str(tmp_path / "episode_0001.bag"), meta_only=True)
    assert saved.meta["dropped"] == meta["dropped"] and saved.meta["index"] == 1  # the start message was kept


def test_a_killed_recorder_process_stops_recording_once_and_the_loop_goes_on(tmp_path, caplog):
    session, profile = dry_session()
    rec = RecordingSession(RecordSettings(str(tmp_path)), session, session.assignment.path, profile)
    rec.start(ros=False)
    session.start()
    try:
        session.loop.run(max_ticks=20)
        assert rec.recording
        with caplog.at_level(logging.ERROR, logger="telemoma.record"):
            os.kill(rec.writer.pid, signal.SIGKILL)
            wait_for(lambda: rec.writer.error is not None, 10, what="the link to notice the dead recorder")
            stats = session.loop.run(max_ticks=session.loop.stats.ticks + 50)  # the loop keeps ticking
        assert stats.ticks >= 70
        assert "recorder process" in rec.writer.error
        assert caplog.text.count("RECORDING STOPPED") == 1
        ok, msg = rec.request("success", "t")
        assert not ok and "recording stopped" in msg
        assert not rec.writer.submit(topics.ACTION, ("tick", 1, 0.0, None, None))  # refused at once
    finally:
        session.stop()
        rec.stop()
    assert os.path.exists(tmp_path / ("episode_0001" + topics.ACTIVE_SUFFIX))  # left for `record repair`


def test_the_recorder_process_runs_below_the_control_loop(tmp_path):
    session, profile = dry_session()
    rec = RecordingSession(RecordSettings(str(tmp_path), start_now=False), session, session.assignment.path,
                           profile)
    rec.start(ros=False)
    try:
        with open(f"/proc/{rec.writer.pid}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        nice, policy = int(fields[16]), int(fields[38])
        assert nice >= min(19, os.nice(0) + 10), nice
        assert policy == getattr(os, "SCHED_BATCH", policy)
    finally:
        rec.stop()
