"""The fixed-rate control loop: observe, consolidate, apply, at a steady period."""

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

import numpy as np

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


@dataclass
class LoopStats:
    ticks: int = 0
    started: float = 0.0
    ended: float = 0.0
    tick_s: List[float] = field(default_factory=list)  # work per tick
    period_s: List[float] = field(default_factory=list)  # actual tick-to-tick period
    overruns: int = 0

    @property
    def duration(self) -> float:
        return max(0.0, self.ended - self.started)

    @property
    def rate_hz(self) -> float:
        return (len(self.period_s) / sum(self.period_s)) if self.period_s else 0.0

    def summary(self, nominal_hz: float) -> Dict[str, object]:
        jitter = [abs(p - 1.0 / nominal_hz) * 1e3 for p in self.period_s]
        return {
            "ticks": self.ticks,
            "duration_s": self.duration,
            "rate_hz": self.rate_hz,
            "nominal_hz": nominal_hz,
            "tick_us": {k: v * 1e6 for k, v in percentile_summary(self.tick_s).items()},
            "period_jitter_ms": percentile_summary(jitter),
            "overruns": self.overruns,
        }


class ControlLoop:
    """Runs `robot.apply(channel.consolidate())` at `rate_hz` against absolute deadlines."""

    def __init__(self, channel: Channel, robot: RobotInterface, rate_hz: float = 100.0,
                 on_tick: Optional[Callable[[Action], None]] = None, keep_stats: bool = True) -> None:
        if not 1.0 <= rate_hz <= 1000.0:
            raise ValueError(f"rate_hz must be in [1, 1000], got {rate_hz}")
        self.channel = channel
        self.robot = robot
        self.rate_hz = rate_hz
        self.period = 1.0 / rate_hz
        self.on_tick = on_tick
        self.keep_stats = keep_stats
        self.stats = LoopStats()
        self._stop = threading.Event()

    def stop(self) -> None:
        self._stop.set()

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
        clock = time.perf_counter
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
                if self.keep_stats:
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
                    time.sleep(delay)
        finally:
            st.ended = clock()
        return st
