"""The fixed-rate control loop: observe, consolidate, apply, at a steady period."""

import logging
import math
import threading
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

from ..clock import Clock
from ..clock import resolve as resolve_clock
from .consolidate import Channel
from .robot import RobotInterface
from .schema import Action

log = logging.getLogger("telemoma.loop")


def percentile_summary(values: List[float]) -> Dict[str, float]:
    if not values:
        return {"median": float("nan"), "p99": float("nan"), "max": float("nan"), "mean": float("nan")}
    a = np.asarray(values)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()),
            "mean": float(a.mean())}


class Window:
    """The newest `size` values of a series in a fixed ring (memory does not grow with run time), plus
    exact count, sum, min and max over the whole run. append() is a few list operations (no numpy)."""

    def __init__(self, size: int = 8192) -> None:
        self.size = int(size)
        self.buf: List[float] = [0.0] * self.size
        self.n = 0  # values seen in the whole run
        self.total = 0.0
        self.peak = -math.inf
        self.low = math.inf

    def append(self, v: float) -> None:
        self.buf[self.n % self.size] = v
        self.n += 1
        self.total += v
        if v > self.peak:
            self.peak = v
        if v < self.low:
            self.low = v

    def __len__(self) -> int:
        return self.n

    def recent(self) -> np.ndarray:
        """The values in the ring (the newest min(n, size)), oldest first."""
        if self.n <= self.size:
            return np.asarray(self.buf[:self.n])
        k = self.n % self.size
        return np.asarray(self.buf[k:] + self.buf[:k])

    def summary(self, scale: float = 1.0) -> Dict[str, float]:
        """median and p99 over the ring; max and mean over the whole run."""
        if not self.n:
            return percentile_summary([])
        r = self.recent()
        return {"median": float(np.median(r)) * scale, "p99": float(np.percentile(r, 99)) * scale,
                "max": self.peak * scale, "mean": self.total / self.n * scale}


@dataclass
class LoopStats:
    ticks: int = 0
    started: float = 0.0
    ended: float = 0.0
    tick_s: Window = field(default_factory=Window)  # work per tick
    period_s: Window = field(default_factory=Window)  # actual tick-to-tick period
    overruns: int = 0

    @property
    def duration(self) -> float:
        return max(0.0, self.ended - self.started)

    @property
    def rate_hz(self) -> float:
        return (self.period_s.n / self.period_s.total) if self.period_s.total > 0 else 0.0

    def add(self, work_s: float, period_s: Optional[float]) -> None:
        self.tick_s.append(work_s)
        if period_s is not None:
            self.period_s.append(period_s)

    def summary(self, nominal_hz: float) -> Dict[str, object]:
        """Jitter = |period - nominal|: median, p99 and mean over the ring, max over the whole run."""
        nominal = 1.0 / nominal_hz
        jitter = percentile_summary([abs(p - nominal) * 1e3 for p in self.period_s.recent()])
        if self.period_s.n:
            jitter["max"] = max(abs(self.period_s.peak - nominal), abs(self.period_s.low - nominal)) * 1e3
        return {
            "ticks": self.ticks,
            "duration_s": self.duration,
            "rate_hz": self.rate_hz,
            "nominal_hz": nominal_hz,
            "tick_us": self.tick_s.summary(1e6),
            "period_jitter_ms": jitter,
            "overruns": self.overruns,
            "window_ticks": int(min(self.tick_s.n, self.tick_s.size)),  # percentiles are over these
        }


class ControlLoop:
    """Runs `robot.apply(channel.consolidate())` at `rate_hz` against absolute deadlines."""

    def __init__(self, channel: Channel, robot: RobotInterface, rate_hz: float = 100.0,
                 on_tick: Optional[Callable[[Action], None]] = None, keep_stats: bool = True,
                 clock: Optional[Clock] = None) -> None:
        if not 1.0 <= rate_hz <= 1000.0:
            raise ValueError(f"rate_hz must be in [1, 1000], got {rate_hz}")
        self.channel = channel
        self.robot = robot
        self.rate_hz = rate_hz
        self.period = 1.0 / rate_hz
        self.on_tick = on_tick  # see add_tick_listener: recording, the node's monitor and a console all listen
        self.keep_stats = keep_stats
        self.clock = resolve_clock(clock)  # deadlines: wall time live, virtual time in an offline replay
        self.stats = LoopStats()
        self._stop = threading.Event()

    def stop(self) -> None:
        self._stop.set()

    def add_tick_listener(self, fn: Callable[[Action], None]) -> None:
        """Calls `fn(action)` after every tick, after the listeners added before it (assigning `on_tick`
        would drop them: recording and the node's monitor both listen)."""
        prev = self.on_tick
        if prev is None:
            self.on_tick = fn
            return

        def both(action: Action) -> None:
            prev(action)
            fn(action)

        self.on_tick = both

    def tick(self) -> Action:
        obs = self.robot.observe()
        if obs is not None:
            self.channel.observation = obs
        action = self.channel.consolidate()
        self.robot.apply(action)
        if self.on_tick is not None:
            self.on_tick(action)
        return action

    def run(self, duration: Optional[float] = None, max_ticks: Optional[int] = None,
            stop: Optional[threading.Event] = None) -> LoopStats:
        st = self.stats
        clock = self.clock.now
        st.started = clock()
        end = None if duration is None else st.started + duration
        next_t = st.started
        last_start: Optional[float] = None
        try:
            while not self._stop.is_set() and (stop is None or not stop.is_set()):
                start = clock()
                if end is not None and start >= end:
                    break
                if max_ticks is not None and st.ticks >= max_ticks:
                    break
                self.tick()
                done = clock()
                st.ticks += 1
                if self.keep_stats:  # st.add(), inline
                    st.tick_s.append(done - start)
                    if last_start is not None:
                        st.period_s.append(start - last_start)
                last_start = start
                next_t += self.period
                if done > next_t:  # overran: skip missed deadlines rather than burst to catch up
                    st.overruns += 1
                    next_t = done
                delay = next_t - clock()
                if delay > 0:
                    self.clock.sleep(delay)
        finally:
            st.ended = clock()
        return st
