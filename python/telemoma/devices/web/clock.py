"""The time of a network message is its sender's.

Each message carries the client's send time `t` (ms, the page's performance.now()). The offset between
the client's clock and ours is the smallest `arrival - t` seen on the connection (starting with the
hello): the fastest delivery, so a message's age is how much longer than that it took. The estimate may
creep up by at most DRIFT_PER_S (client clock running slow), never jump, so a backlog that arrives
after a stall is old, not fresh. A sample's stamp is the send time on our clock, never in the future.
"""

from typing import Optional, Tuple

DRIFT_PER_S = 2e-4  # clocks of phones and PCs drift by far less than 200 ppm


class SenderClock:
    def __init__(self) -> None:
        self.offset: Optional[float] = None  # ours - theirs, s
        self._last = 0.0

    def observe(self, t_ms: float, arrival: float) -> Tuple[float, float]:
        """(stamp on our clock, age in s) of a message sent at client time t_ms that arrived at `arrival`."""
        seen = arrival - t_ms / 1000.0
        if self.offset is None:
            self.offset = seen
        else:
            allowed = self.offset + DRIFT_PER_S * max(0.0, arrival - self._last)
            self.offset = min(allowed, seen)
        self._last = arrival
        stamp = min(arrival, t_ms / 1000.0 + self.offset)
        return stamp, arrival - stamp
