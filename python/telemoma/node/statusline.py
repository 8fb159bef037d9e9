"""The operator's status line: rate, each part's owner and state, e-stop and latency.

In a terminal it is one line redrawn in place twice a second (log lines clear it before they print);
otherwise (roslaunch, a pipe) the same text goes to the log every LOG_PERIOD_S seconds."""

import logging
import sys
from typing import Any, Optional, TextIO

from .monitor import Snapshot

log = logging.getLogger("telemoma.teleop")

TTY_PERIOD_S = 0.5
LOG_PERIOD_S = 10.0
_SHORT = {"left_arm": "L-arm", "right_arm": "R-arm", "left_gripper": "L-grip", "right_gripper": "R-grip",
          "base": "base", "torso": "torso", "head": "head"}


def status_text(snap: Snapshot) -> str:
    parts = [f"{snap.rate_hz:5.1f} Hz"]
    for st in snap.parts:
        if not st.owner:
            continue
        state = "STALE" if st.stale else "ENGAGED" if st.engaged and st.part.endswith("_arm") else \
            "on" if st.source else "idle"
        if st.clamped:
            state += "+clamp"
        parts.append(f"{_SHORT.get(st.part, st.part)} {st.owner}:{state}")
    parts.append("E-STOP" if snap.estopped else "e-stop off")
    parts.append(f"lat {snap.latency_ms:.1f} ms" if snap.latency_ms >= 0 else "lat -")
    if snap.recording:
        parts.append(f"REC {snap.recording}")
    return " | ".join(parts)


class _ClearLine(logging.Filter):
    """Before a log record reaches the terminal, erase the status line it would run into."""

    def __init__(self, line: "StatusLine") -> None:
        super().__init__()
        self.line = line

    def filter(self, record: logging.LogRecord) -> bool:
        self.line.clear()
        return True


class StatusLine:
    def __init__(self, out: Optional[TextIO] = None, tty: Optional[bool] = None) -> None:
        self.out = out or sys.stderr
        self.tty = self.out.isatty() if tty is None else tty
        self.period = TTY_PERIOD_S if self.tty else LOG_PERIOD_S
        self._shown = False
        self._filters = []
        if self.tty:
            for h in logging.getLogger().handlers:
                if isinstance(h, logging.StreamHandler) and getattr(h, "stream", None) is self.out:
                    f = _ClearLine(self)
                    h.addFilter(f)
                    self._filters.append((h, f))

    def clear(self) -> None:
        if self._shown:
            self.out.write("\r\x1b[K")
            self._shown = False

    def show(self, snap: Snapshot) -> None:
        text = status_text(snap)
        if self.tty:
            self.out.write("\r\x1b[K" + text)
            self.out.flush()
            self._shown = True
        else:
            log.info("status: %s", text)

    def close(self) -> None:
        self.clear()
        for h, f in self._filters:
            h.removeFilter(f)
        if self.tty:
            self.out.flush()


def make(quiet: bool, under_roslaunch: bool, out: Any = None) -> Optional[StatusLine]:
    if quiet:
        return None
    return StatusLine(out, tty=False if under_roslaunch else None)
