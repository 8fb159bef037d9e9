"""The `Throttled` send-rate policy for command writers (action goals that must not go out every tick)."""

import math
from typing import Callable, Optional

import numpy as np

from .. import clock as _clock


class Throttled:
    """At most one send per `period_s`, on the call nearest to when the next one is due: a send goes
    out once `period_s` minus half the usual call interval has passed, so tick jitter neither halves
    the rate (a 10 ms goal period at 100 Hz ticks is every tick, not every other one) nor doubles it
    (a 20 ms period at 100 Hz ticks is every other tick). A value held back goes out on a later
    flush(), so the final target of a motion is never lost (action goals: each one makes the server
    preempt). Time comes from `clock` (default: the writer's transport clock, else the current one)."""

    def __init__(self, writer, period_s: float, clock: Optional[Callable[[], float]] = None) -> None:
        self.writer = writer
        self.period_s = period_s
        if clock is None:
            tc = getattr(getattr(writer, "transport", None), "clock", None)
            clock = (tc or _clock.current()).now
        self._clock = clock
        self._last = -math.inf
        self._last_call = -math.inf
        self._call_dt = 0.0  # smoothed interval between send() calls (a pause counts as two periods)
        self._pending: Optional[np.ndarray] = None

    def __getattr__(self, name: str):
        return getattr(self.writer, name)  # requirement(), connected(), close(), ns, topic

    def send(self, values: np.ndarray) -> bool:
        t = self._clock()
        self._call_dt = 0.8 * self._call_dt + 0.2 * min(t - self._last_call, 2.0 * self.period_s)
        self._last_call = t
        return self._try(values, t)

    def _try(self, values: np.ndarray, t: float) -> bool:
        if t - self._last >= self.period_s - 0.5 * min(self._call_dt, self.period_s):
            self.writer.send(values)
            self._last, self._pending = t, None
            return True
        self._pending = values.copy()
        return False

    def flush(self) -> bool:
        if self._pending is None:
            return False
        return self._try(self._pending, self._clock())
