"""Episode requests: from devices (keyboard keys 1-4, see the key map), ROS services
/telemoma/episode/{start,success,failure,discard} (std_srvs/Trigger) and terminal lines.

One recorder per process registers itself as the handler (channel/episodes.py, which devices
import); a device asking while nothing records gets a clear "not recording" answer.
"""

import logging
import sys
import threading
from typing import Any, Callable, List

from ..channel.episodes import EVENTS, Handler, episode_request, episode_status, set_handler

log = logging.getLogger("telemoma.record")

SERVICE_NS = "/telemoma/episode"
TERMINAL_WORDS = {"s": "start", "start": "start", "y": "success", "success": "success", "n": "failure",
                  "failure": "failure", "d": "discard", "discard": "discard"}


class EpisodeServices:
    """std_srvs/Trigger services, one per event."""

    def __init__(self, handler: Handler) -> None:
        import rospy
        from std_srvs.srv import Trigger, TriggerResponse

        self._services: List[Any] = []
        for event in EVENTS:
            def cb(_req: Any, event: str = event) -> Any:
                ok, msg = handler(event, "service")
                return TriggerResponse(success=ok, message=msg)

            self._services.append(rospy.Service(f"{SERVICE_NS}/{event}", Trigger, cb))

    def shutdown(self) -> None:
        for s in self._services:
            s.shutdown("recording ended")


class TerminalControl:
    """Lines typed on the terminal: s(tart), y (success), n (failure), d(iscard), ? (status)."""

    def __init__(self, handler: Handler, status: Callable[[], str], stream: Any = None) -> None:
        self.handler, self.status = handler, status
        self.stream = stream or sys.stdin
        self._thread = threading.Thread(target=self._run, name="episode-terminal", daemon=True)

    def start(self) -> None:
        print("episodes: type s (start), y (success), n (failure), d (discard), ? (status) + Enter", flush=True)
        self._thread.start()

    def _run(self) -> None:
        for line in self.stream:
            word = line.strip().lower()
            if not word:
                continue
            if word == "?":
                print(self.status(), flush=True)
                continue
            event = TERMINAL_WORDS.get(word)
            if event is None:
                print(f"unknown command {word!r}: s, y, n, d or ?", flush=True)
                continue
            ok, msg = self.handler(event, "terminal")
            print(msg if ok else f"refused: {msg}", flush=True)


__all__ = ["EpisodeServices", "TerminalControl", "episode_request", "episode_status", "set_handler"]
