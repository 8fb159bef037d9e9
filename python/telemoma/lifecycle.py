"""The lifecycles of the project's background threads, written once.

`Worker` is a thread that runs a loop (devices reading hardware, the simulator's cameras, the
demo's progress line): it starts a daemon thread, stops it with one join policy (JOIN_TIMEOUT_S,
then a warning naming the thread that did not stop), and offers the two loops such threads run:
`every` (call a step at a fixed rate against absolute deadlines, skipping missed ones rather than
bursting) and the stop event to wait on. `Retry` paces reconnect attempts to hardware that went
away. `LoopThread` is the same lifecycle for an asyncio event loop in a thread (the phone/Quest
page server, the remote server and the operator console): start and wait until the server says it
is listening (or why it is not), run callbacks and coroutines on the loop from any thread, stop
thread-safely and join with the same policy.

It imports only `clock`, so every layer (devices, sim, remote, the CLI) may use it.
"""

import asyncio
import concurrent.futures
import logging
import threading
from typing import Any, Awaitable, Callable, Coroutine, Optional

from .clock import now

JOIN_TIMEOUT_S = 2.0  # how long stop() waits for a device thread before it gives up (and says so)
# An event loop's server closes its connections first (a close handshake per peer): it gets longer.
LOOP_JOIN_TIMEOUT_S = 5.0


class Worker:
    """One background thread: start, stop (one join policy), wait, and a fixed-rate loop."""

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


class LoopThread:
    """An asyncio event loop in its own daemon thread, running one server coroutine.

    `start(serve)` runs `serve()` on a new loop and waits until it calls `ready()` (listening) or
    `ready(error)` (it could not start, and returns); `stop()` sets the stop event from any thread
    and joins. The coroutine awaits `stopped()` and then closes what it opened."""

    def __init__(self, name: str, log: logging.Logger, what: str = "") -> None:
        self.name = name  # the thread's name
        self.what = what or name  # what the messages call it ("the remote server")
        self.log = log
        self.loop: Optional[asyncio.AbstractEventLoop] = None
        self.error = ""
        self._stop: Optional[asyncio.Event] = None
        self._ready = threading.Event()
        self._thread: Optional[threading.Thread] = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self, serve: Callable[[], Awaitable[None]], timeout_s: float = 10.0) -> str:
        """Start the thread and wait for `ready()`. Returns "" when serving, else why not (the
        coroutine's error, or that it did not get ready within `timeout_s`); the caller raises its
        own error type with it."""
        if self.running:
            return ""
        self._ready.clear()
        self.error = ""

        async def main() -> None:
            self._stop = asyncio.Event()  # made on the running loop (Python 3.8 binds it at creation)
            await serve()

        def run() -> None:
            loop = asyncio.new_event_loop()
            self.loop = loop
            try:
                loop.run_until_complete(main())
            except Exception as exc:  # the server failed: say so to start() and in the log
                self.log.exception("%s: event loop failed", self.what)
                self.ready(self.error or f"{self.what} failed: {exc}")
            finally:
                if not self._ready.is_set():  # returned without ready(): start() must not wait on
                    self.ready(f"{self.what} ended before it was serving")
                loop.close()

        self._thread = threading.Thread(target=run, name=self.name, daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            return f"{self.what} did not start within {timeout_s:g} s"
        return self.error

    def ready(self, error: str = "") -> None:
        """Called by the server coroutine: listening (no error), or it cannot start (and returns)."""
        if error and not self.error:
            self.error = error
        self._ready.set()

    async def stopped(self) -> None:
        """Await in the server coroutine: returns once stop() was called."""
        assert self._stop is not None, "stopped() is awaited inside the coroutine start() runs"
        await self._stop.wait()

    def call(self, fn: Callable[[], Any]) -> None:
        """Run `fn()` on the loop (from any thread); nothing when the loop is not running."""
        loop = self.loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(fn)

    def submit(self, coro: Coroutine[Any, Any, Any]) -> Optional["concurrent.futures.Future[Any]"]:
        """Run a coroutine on the loop (from any thread); None (and the coroutine closed) when the loop
        is not running."""
        loop = self.loop
        if loop is None or loop.is_closed():
            coro.close()
            return None
        return asyncio.run_coroutine_threadsafe(coro, loop)

    def stop(self) -> None:
        """Set the stop event on the loop's thread and join (LOOP_JOIN_TIMEOUT_S, then a warning); safe to
        call twice, before start() or from the loop's own thread."""
        loop, ev = self.loop, self._stop
        if loop is not None and ev is not None and not loop.is_closed():
            try:
                loop.call_soon_threadsafe(ev.set)
            except RuntimeError:  # closed between the check and the call: it has stopped anyway
                pass
        th, self._thread = self._thread, None
        if th is not None and th is not threading.current_thread():
            th.join(timeout=LOOP_JOIN_TIMEOUT_S)
            if th.is_alive():
                self.log.warning("%s: event loop did not stop within %.1f s (left as a daemon)", self.what,
                                 LOOP_JOIN_TIMEOUT_S)
