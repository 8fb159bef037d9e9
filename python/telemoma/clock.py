"""The one clock everything that reads time uses: devices stamping samples, the channel's staleness,
the loop's deadlines, replay, the robot interface's rate policy and state timeouts, the simulator.

A live session runs on `WallClock` (monotonic seconds, immune to wall-clock jumps). An offline
replay runs on a `VirtualClock`: time moves only when the replay advances it, and callbacks
scheduled on it (recorded device messages, the kinematic plant's state) run in time order, so a
run depends on its input only, never on the machine's speed or load.

`now()` reads the process's current clock; `use(clock)` swaps it for a block (the offline replay).
Components that are handed a clock keep the one they were given.
"""

import heapq
import itertools
import threading
import time
from contextlib import contextmanager
from typing import Callable, Iterator, List, Optional, Tuple

try:  # Python 3.8+: typing.Protocol
    from typing import Protocol
except ImportError:  # pragma: no cover
    Protocol = object  # type: ignore[assignment,misc]


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on this clock (monotonic)."""

    def sleep(self, seconds: float) -> None:
        """Let `seconds` pass (a wall clock sleeps; a virtual clock advances)."""


class WallClock:
    """Monotonic wall time: the clock of a live session."""

    virtual = False

    # time.monotonic itself, not a method calling it: read several times every tick, one frame fewer
    now = staticmethod(time.monotonic)

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


class VirtualClock:
    """Time that moves only when told to; callbacks scheduled with `call_at` run when it passes them.

    Not tied to any thread: the replay that owns it advances it from one thread, tick by tick.
    Callbacks at the same time run in the order they were scheduled.
    """

    virtual = True

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)
        self._queue: List[Tuple[float, int, Callable[[], None]]] = []
        self._seq = itertools.count()
        self._lock = threading.Lock()

    def now(self) -> float:
        return self._t

    def call_at(self, t: float, fn: Callable[[], None]) -> None:
        """Run `fn` when the clock reaches `t` (at once on the next advance if `t` is past)."""
        with self._lock:
            heapq.heappush(self._queue, (float(t), next(self._seq), fn))

    def advance_to(self, t: float) -> None:
        """Move to `t`, running every callback due up to it at its own time, in order."""
        while True:
            with self._lock:
                if not self._queue or self._queue[0][0] > t:
                    break
                due, _, fn = heapq.heappop(self._queue)
            self._t = max(self._t, due)
            fn()
        self._t = max(self._t, float(t))

    def sleep(self, seconds: float) -> None:
        self.advance_to(self._t + max(0.0, seconds))

    @property
    def pending(self) -> int:
        return len(self._queue)


class RosClock(WallClock):
    """ROS time (rospy.get_time: wall time, or /clock under use_sim_time): the simulator's integrators
    and stamps; pacing still sleeps on the wall clock."""

    def now(self) -> float:
        import rospy

        return rospy.get_time()


_current: Clock = WallClock()


def current() -> Clock:
    """The process's current clock (the wall clock unless a replay swapped it)."""
    return _current


def now() -> float:
    """Seconds on the current clock."""
    return _current.now()


@contextmanager
def use(clock: Clock) -> Iterator[Clock]:
    """Make `clock` the current clock for the block (an offline replay's virtual clock)."""
    global _current
    saved = _current
    _current = clock
    try:
        yield clock
    finally:
        _current = saved


def resolve(clock: Optional[Clock]) -> Clock:
    """`clock`, or the current one when None (a component's default)."""
    return current() if clock is None else clock
