"""`--record DIR`, `--task`, `--operator` for `telemoma teleop` and `telemoma demo`."""

import argparse
import logging
import sys
import threading
import time
from typing import Any, Dict, Optional, Tuple

from .session import RecordError, RecordingSession, RecordSettings

log = logging.getLogger("telemoma.record")
STATUS_TOPIC = "/telemoma/episode/status"


def add_record_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("recording (demonstration datasets)")
    g.add_argument("--record", metavar="DIR", default=None,
                   help="record the session: one ROS bag per episode in DIR (see `telemoma export`)")
    g.add_argument("--task", default="", help="task name written into each episode's metadata")
    if "--operator" not in p._option_string_actions:  # teleop's remote options already name the operator
        g.add_argument("--operator", default="", help="operator note written into each episode's metadata")
    g.add_argument("--end-as", default="success", choices=("success", "failure", "discard"),
                   help="what an episode still recording when the session ends becomes (success)")
    g.add_argument("--wait-start", action="store_true",
                   help="do not start the first episode with the session; wait for a start request")
    g.add_argument("--episode-terminal", action="store_true",
                   help="also take episode commands typed on the terminal (s, y, n, d + Enter)")
    g.add_argument("--episode-button", action="append", default=[], metavar="DEVICE:TOPIC:INDEX=EVENT",
                   help="a device button that starts/ends episodes, e.g. vr:right/joy:4=start, "
                        "vr:right/joy:5=success, spacemouse:state:2=discard (repeatable; the keyboard's "
                        "keys 1-4 are in its key map)")


class Recording:
    """The recorder of one session, wired to the episode controls."""

    def __init__(self, rec: RecordingSession, ros: bool, terminal: bool) -> None:
        from . import control

        self.rec = rec
        self.services: Any = None
        control.set_handler(rec.request, rec.status)
        rec.start(ros=ros)
        self._stop = threading.Event()
        if ros:
            self.services = control.EpisodeServices(rec.request)
            threading.Thread(target=self._status, name="recording-status", daemon=True).start()
        if terminal:
            control.TerminalControl(rec.request, rec.status).start()

    def _status(self) -> None:
        """The recording state on /telemoma/episode/status (latched std_msgs/String), once a second."""
        import rospy
        from std_msgs.msg import String

        pub = rospy.Publisher(STATUS_TOPIC, String, queue_size=1, latch=True)
        last = None
        while not self._stop.wait(0.2):
            text = self.rec.status()
            if text != last or int(time.monotonic()) % 5 == 0:
                pub.publish(String(data=text))
                last = text

    def stop(self, out: Any = None) -> None:
        from . import control

        self._stop.set()
        self.rec.stop()
        control.set_handler(None)
        if self.services is not None:
            self.services.shutdown()
        print_summary(self.rec, out or sys.stdout)


def attach(args: argparse.Namespace, session: Any, profile: Any, config_path: str, ros: bool) -> Optional[Recording]:
    """The session's recorder when --record was given (RecordError for an unusable DIR)."""
    if not getattr(args, "record", None):
        return None
    operator = getattr(args, "operator", "") or ""
    settings = RecordSettings(args.record, task=args.task, operator=operator, end_as=args.end_as,
                              start_now=not args.wait_start, buttons=parse_buttons(args.episode_button))
    rec = RecordingSession(settings, session, config_path, profile)
    return Recording(rec, ros, bool(getattr(args, "episode_terminal", False)))


def parse_buttons(specs: Any) -> Dict[Tuple[str, str, int], str]:
    """['vr:right/joy:4=start', ...] -> {('vr', 'right/joy', 4): 'start'} (RecordError if malformed)."""
    from .topics import EVENTS

    out: Dict[Tuple[str, str, int], str] = {}
    for spec in specs or []:
        where, _, event = str(spec).partition("=")
        parts = where.split(":")
        if event not in EVENTS or len(parts) != 3 or not parts[2].isdigit() or not parts[0] or not parts[1]:
            raise RecordError(f"--episode-button {spec!r}: expected DEVICE:TOPIC:INDEX=EVENT with EVENT one of "
                              f"{', '.join(EVENTS)} (e.g. vr:right/joy:4=start)")
        out[(parts[0], parts[1], int(parts[2]))] = event
    return out


def print_summary(rec: RecordingSession, out: Any) -> None:
    eps = rec.episodes
    print(f"recorded {len(eps)} episode(s) in {rec.directory}", file=out)
    for m in eps:
        flags = ", ".join(m.get("flags") or []) or "-"
        print(f"  episode {m['index']:4d}  {m['outcome']:8s} {m['ticks']:6d} ticks {m['duration_s']:7.1f} s  "
              f"loop {m['loop_rate_hz']:6.1f} Hz  flags: {flags}", file=out)
    if rec.writer.error:
        print(f"  RECORDING STOPPED: {rec.writer.error}", file=out)
    dropped = sum(rec.writer.stats.dropped.values())
    if dropped:
        print(f"  dropped {dropped} messages (queue full): {dict(rec.writer.stats.dropped)}", file=out)


__all__ = ["RecordError", "Recording", "add_record_arguments", "attach"]
