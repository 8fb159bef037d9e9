"""Episodes recorded in-process on the dry-run robot (no ROS graph): fast inputs for the export and
state-machine tests."""

import os
import threading
from typing import Any, List, Tuple

from conftest import ROOT
from telemoma.channel.assignment import load_assignment
from telemoma.record.session import RecordingSession, RecordSettings
from telemoma.robots import create_robot, load_profile
from telemoma.teleop import TeleopSession


def dry_session(robot: str = "tiago", rate: float = 100.0) -> Tuple[Any, Any]:
    profile = load_profile(robot)
    a = load_assignment(os.path.join(ROOT, "configs", "scripted.yaml"))
    session = TeleopSession(a, profile, create_robot(profile, dry_run=True), rate)
    return session, profile


def record_dry(directory: str, outcomes: List[str], robot: str = "tiago", ticks: int = 60,
               task: str = "dry") -> RecordingSession:
    """One episode per outcome, `ticks` control ticks each, ended with that outcome."""
    session, profile = dry_session(robot)
    rec = RecordingSession(RecordSettings(directory, task=task, start_now=False), session,
                           session.assignment.path, profile)
    rec.start(ros=False)
    session.start()
    try:
        for outcome in outcomes:
            ok, msg = rec.request("start", "test")
            assert ok, msg
            session.loop.run(max_ticks=session.loop.stats.ticks + ticks)
            n = len(rec.episodes)
            ok, msg = rec.request(outcome, "test")
            assert ok, msg
            if outcome != "discard":
                with rec.finished:
                    assert rec.finished.wait_for(lambda n=n: len(rec.episodes) > n, timeout=30)
    finally:
        session.stop()
        rec.stop()
    return rec


__all__ = ["dry_session", "record_dry", "threading"]
