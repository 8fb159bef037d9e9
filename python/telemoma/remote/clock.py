"""Round-trip time and clock offset between two monotonic clocks, measured continuously.

A ping carries the sender's time t0; the peer answers with its own time tp; the answer arrives at t1.
offset = tp - (t0 + t1) / 2 (peer minus local), uncertain by half the round trip. The estimate is
taken from the sample with the smallest round trip among the recent ones (queueing only ever adds
delay), so one late answer does not move it.
"""

from collections import deque
from typing import Deque, Dict, Optional, Tuple

import numpy as np


class ClockSync:
    def __init__(self, window: int = 50) -> None:
        self._samples: Deque[Tuple[float, float]] = deque(maxlen=window)  # (rtt, offset)
        self.count = 0

    def add(self, t0: float, tp: float, t1: float) -> Optional[float]:
        """Record one exchange; returns its round trip in seconds (None if it makes no sense)."""
        rtt = t1 - t0
        if not 0.0 <= rtt < 60.0:
            return None
        self._samples.append((rtt, tp - 0.5 * (t0 + t1)))
        self.count += 1
        return rtt

    @property
    def ready(self) -> bool:
        return bool(self._samples)

    @property
    def offset(self) -> float:
        """Peer clock minus local clock, seconds (0 before the first sample)."""
        if not self._samples:
            return 0.0
        return min(self._samples)[1]

    @property
    def rtt(self) -> float:
        return self._samples[-1][0] if self._samples else float("nan")

    def summary(self) -> Dict[str, Optional[float]]:
        """For JSON: None until the first sample."""
        if not self._samples:
            return {"rtt_ms": None, "rtt_p50_ms": None, "offset_ms": 0.0}
        r = np.array([s[0] for s in self._samples]) * 1e3
        return {"rtt_ms": float(r[-1]), "rtt_p50_ms": float(np.median(r)), "offset_ms": self.offset * 1e3}
