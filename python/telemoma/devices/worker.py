"""The one lifecycle of a device that reads its hardware in a thread.

`Worker` starts a daemon thread, stops it with one join policy (JOIN_TIMEOUT_S, then a warning
naming the thread that did not stop), and offers the two loops devices run: `every` (call a step
at a fixed rate against absolute deadlines, skipping missed ones rather than bursting) and the
stop event to wait on. `Retry` paces reconnect attempts to hardware that went away.
"""

import logging
import threading
from typing import Callable, Optional

from ..channel.schema import now

JOIN_TIMEOUT_S = 2.0  # how long stop() waits for a device thread before it gives up (and says so)


class Worker:
    """One device thread: start, stop (one join policy), wait, and a fixed-rate loop."""

    def __init__(self, name: str, log: logging.Logger) -> None:
        self.name = name
        self.log = log
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self._lock = threading.Lock()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def thread(self) -> Optional[threading.Thread]:
        return self._thread

    @property
    def ended(self) -> bool:
        """The thread was started and has returned by itself (e.g. its stream ended)."""
        return self._thread is not None and not self._thread.is_alive()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def start(self, target: Callable[[], None]) -> None:
        """Run `target` in the thread (a no-op while one runs); an exception in it is logged."""
        def main() -> None:
            try:
                target()
            except Exception:  # the thread ends, the session does not; the channel's staleness holds
                self.log.exception("%s: thread failed", self.name)

        with self._lock:
            if self.running:
                return
            self._stop.clear()
            self._thread = threading.Thread(target=main, name=self.name, daemon=True)
            self._thread.start()

    def stop(self) -> None:
        """Ask the thread to end and wait for it (not when called from the thread itself)."""
        self._stop.set()
        th, self._thread = self._thread, None
        if th is not None and th is not threading.current_thread():
            th.join(timeout=JOIN_TIMEOUT_S)
            if th.is_alive():
                self.log.warning("%s: thread did not stop within %.1f s (left as a daemon)", self.name,
                                 JOIN_TIMEOUT_S)

    def reset(self) -> None:
        """Allow a new start() after stop()."""
        self._stop.clear()

    def wait(self, seconds: float) -> bool:
        """Sleep up to `seconds`; True as soon as a stop was asked for."""
        return self._stop.wait(max(0.0, seconds))

    def every(self, rate_hz: float, step: Callable[[], Optional[bool]], clock: Callable[[], float] = now) -> None:
        """Call `step` at `rate_hz` until stopped or it returns False. A failing step is logged and the
        loop goes on; a late step moves the schedule instead of bursting to catch up."""
        period = 1.0 / rate_hz
        nxt = clock()
        while not self._stop.is_set():
            try:
                if step() is False:
                    return
            except Exception:  # one bad step must not end the device; staleness holds the parts meanwhile
                self.log.exception("%s: step failed", self.name)
            nxt += period
            delay = nxt - clock()
            if delay < -period:
                nxt, delay = clock(), 0.0
            if self._stop.wait(max(0.0, delay)):
                return


class Retry:
    """Paces attempts to (re)open hardware: at most one per `interval_s`."""

    def __init__(self, interval_s: float) -> None:
        self.interval_s = interval_s
        self.next_at = 0.0
        self.attempts = 0

    def due(self, t: float) -> bool:
        """True (and the next attempt scheduled) when an attempt may be made at `t`."""
        if t < self.next_at:
            return False
        self.next_at = t + self.interval_s
        self.attempts += 1
        return True

    def after_failure(self, t: float) -> None:
        self.next_at = t + self.interval_s

    def wait_s(self, t: float) -> float:
        return max(0.0, self.next_at - t)
