"""Conditions that come and go (a stale stream, a held e-stop): one warning when a condition starts
and one line when it ends, every time, instead of a warning once per process."""

import logging
import time
from typing import Callable, Dict, Optional


class Condition:
    """`update(active, detail)` each time the condition is evaluated; logs only on changes."""

    def __init__(self, log: logging.Logger, start: str, end: str, level: int = logging.WARNING,
                 end_level: int = logging.INFO, clock: Callable[[], float] = time.monotonic) -> None:
        self.log = log
        self.start_msg = start  # "%s"-format with the detail given to update()
        self.end_msg = end  # "%s"-format with the detail, then the duration in s
        self.level, self.end_level = level, end_level
        self.clock = clock
        self.active = False
        self.since = 0.0
        self.episodes = 0
        self._detail = ""

    def update(self, active: bool, detail: str = "") -> bool:
        """Returns whether the condition changed state."""
        if active == self.active:
            return False
        self.active = active
        if active:
            self.since = self.clock()
            self.episodes += 1
            self._detail = detail
            self.log.log(self.level, self.start_msg, detail or self._detail)
        else:
            self.log.log(self.end_level, self.end_msg, detail or self._detail, self.clock() - self.since)
        return True


class Conditions:
    """Conditions by key, created on first use with the same messages."""

    def __init__(self, log: logging.Logger, start: str, end: str, level: int = logging.WARNING,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.log, self.start, self.end, self.level, self.clock = log, start, end, level, clock
        self.items: Dict[str, Condition] = {}

    def update(self, key: str, active: bool, detail: Optional[str] = None) -> bool:
        c = self.items.get(key)
        if c is None:
            if not active:
                return False
            c = self.items[key] = Condition(self.log, self.start, self.end, self.level, clock=self.clock)
        return c.update(active, key if detail is None else detail)

    def active(self, key: str) -> bool:
        c = self.items.get(key)
        return c is not None and c.active
