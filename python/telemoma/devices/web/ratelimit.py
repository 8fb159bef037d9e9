"""Per-connection message rate limit (a token bucket): a client may send `rate_hz` messages per second
on average, with short bursts up to `burst`; the excess is dropped, never queued."""

import time
from typing import Callable


class TokenBucket:
    def __init__(self, rate_hz: float, burst: float, clock: Callable[[], float] = time.monotonic) -> None:
        if not rate_hz > 0 or not burst >= 1:
            raise ValueError(f"rate limit needs rate_hz > 0 and burst >= 1, got {rate_hz}, {burst}")
        self.rate = float(rate_hz)
        self.burst = float(burst)
        self.clock = clock
        self.tokens = float(burst)
        self.last = clock()
        self.dropped = 0

    def allow(self) -> bool:
        t = self.clock()
        self.tokens = min(self.burst, self.tokens + (t - self.last) * self.rate)
        self.last = t
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        self.dropped += 1
        return False
