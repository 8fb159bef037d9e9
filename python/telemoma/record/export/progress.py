"""Export progress: a bar per episode (episode i/n, rows written) on a terminal, plain lines otherwise.

On a TTY the bar line is redrawn in place (at most 10 times a second) and ends with a newline per
episode; anything else (a log file, a pipe, CI) gets one line when an episode starts and one when it
is written, so logs stay readable.
"""

import sys
import time
from typing import Any, Optional, TextIO

BAR = 30


class Progress:
    def __init__(self, episodes: int, stream: Optional[TextIO] = None, tty: Optional[bool] = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty()) if tty is None else tty
        self.episodes = episodes
        self.index = 0
        self.name = ""
        self.total = 0
        self.done = 0
        self._drawn = 0.0
        self.t0 = time.monotonic()

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()

    def start(self, index: int, name: str, rows: int, work: int = 0) -> None:
        """Episode `index` (1-based) named `name` with `rows` rows; `work` units to do (default rows)."""
        self.index, self.name, self.total, self.done = index, name, max(1, work or rows), 0
        self.rows = rows
        self.t0 = time.monotonic()
        if self.tty:
            self._draw(force=True)
        else:
            self._write(f"export: episode {index}/{self.episodes} {name}: {rows} rows ...\n")

    def advance(self, units: int) -> None:
        self.done = min(self.total, self.done + units)
        if self.tty:
            self._draw()

    def _draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._drawn < 0.1 and self.done < self.total:
            return
        self._drawn = now
        frac = self.done / self.total
        fill = int(round(BAR * frac))
        self._write(f"\r[{self.index}/{self.episodes}] {self.name} |{'#' * fill}{'-' * (BAR - fill)}| "
                    f"{int(frac * self.rows)}/{self.rows} frames {100 * frac:3.0f}%")

    def finish(self, what: Any = "") -> None:
        self.done = self.total
        seconds = time.monotonic() - self.t0
        if self.tty:
            self._draw(force=True)
            self._write(f"  {seconds:.1f} s\n")
        else:
            self._write(f"export: episode {self.index}/{self.episodes} {self.name}: {self.rows} rows written "
                        f"({seconds:.1f} s){' ' + str(what) if what else ''}\n")
