"""A Quest web device inside a dry-run teleop session with a recorder attached (no ROS graph): the rig
of the Quest episode-button tests, through the socket and through the browser page."""

from contextlib import contextmanager
from typing import Any, Iterator, Tuple

from conftest import free_port
from telemoma.channel.assignment import parse_assignment
from telemoma.robots import create_robot, load_profile


@contextmanager
def recording_quest(tmp_path: Any, extra_params: str = "") -> Iterator[Tuple[int, Any, Any]]:
    """(port, quest device, recording session); episodes go to tmp_path/eps."""
    from telemoma.record.session import RecordingSession, RecordSettings
    from telemoma.teleop import TeleopSession

    port = free_port()
    extra = f", {extra_params}" if extra_params else ""
    a = parse_assignment(f"""
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params: {{port: {port}, cert_dir: {tmp_path}{extra}}}
""")
    profile = load_profile("tiago")
    session = TeleopSession(a, profile, create_robot(profile, dry_run=True))
    rec = RecordingSession(RecordSettings(str(tmp_path / "eps"), start_now=False), session, "", profile)
    rec.start(ros=False)
    dev = session.devices["quest"]
    dev.start()
    try:
        yield port, dev, rec
    finally:
        dev.stop()
        rec.stop()
