"""`--record DIR`, `--task`, `--operator` for `telemoma teleop` and `telemoma demo`."""

import argparse
import logging
import sys
from typing import Any, Optional

from .session import RecordError, RecordingSession, RecordSettings

log = logging.getLogger("telemoma.record")


def add_record_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("recording (demonstration datasets)")
    g.add_argument("--record", metavar="DIR", default=None,
                   help="record the session: one ROS bag per episode in DIR (see `telemoma export`)")
    g.add_argument("--task", default="", help="task name written into each episode's metadata")
    g.add_argument("--operator", default="", help="operator note written into each episode's metadata")
    g.add_argument("--end-as", default="success", choices=("success", "failure", "discard"),
                   help="what an episode still recording when the session ends becomes (success)")
    g.add_argument("--wait-start", action="store_true",
                   help="do not start the first episode with the session; wait for a start request")
    g.add_argument("--episode-terminal", action="store_true",
                   help="also take episode commands typed on the terminal (s, y, n, d + Enter)")


class Recording:
    """The recorder of one session, wired to the episode controls."""

    def __init__(self, rec: RecordingSession, ros: bool, terminal: bool) -> None:
        from . import control

        self.rec = rec
        self.services: Any = None
        control.set_handler(rec.request)
        rec.start(ros=ros)
        if ros:
            self.services = control.EpisodeServices(rec.request)
        if terminal:
            control.TerminalControl(rec.request, rec.status).start()

    def stop(self, out: Any = None) -> None:
        from . import control

        self.rec.stop()
        control.set_handler(None)
        if self.services is not None:
            self.services.shutdown()
        print_summary(self.rec, out or sys.stdout)


def attach(args: argparse.Namespace, session: Any, profile: Any, config_path: str, ros: bool) -> Optional[Recording]:
    """The session's recorder when --record was given (RecordError for an unusable DIR)."""
    if not getattr(args, "record", None):
        return None
    settings = RecordSettings(args.record, task=args.task, operator=args.operator, end_as=args.end_as,
                              start_now=not args.wait_start)
    rec = RecordingSession(settings, session, config_path, profile)
    return Recording(rec, ros, bool(getattr(args, "episode_terminal", False)))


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
