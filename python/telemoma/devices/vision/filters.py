"""One Euro filter (Casiez, Roussel, Vogel, CHI 2012): a low-pass whose cut-off rises with speed, so a
still hand is steady and a moving hand is followed with little lag."""

import math
from typing import Optional

import numpy as np

from ...frames import quat_normalize


def _alpha(cutoff_hz: float, dt: float) -> float:
    tau = 1.0 / (2.0 * math.pi * cutoff_hz)
    return 1.0 / (1.0 + tau / dt)


class OneEuroFilter:
    """Filters a vector signal sampled at irregular times.

    min_cutoff (Hz): smoothing when still (lower = steadier); beta (s/unit): how fast the cut-off
    rises with speed (higher = less lag when moving); d_cutoff (Hz): smoothing of the speed estimate.
    """

    def __init__(self, min_cutoff: float = 1.0, beta: float = 0.5, d_cutoff: float = 1.0) -> None:
        if not (min_cutoff > 0 and d_cutoff > 0 and beta >= 0):
            raise ValueError(f"one euro filter needs min_cutoff > 0, d_cutoff > 0, beta >= 0 "
                             f"(got {min_cutoff}, {d_cutoff}, {beta})")
        self.min_cutoff, self.beta, self.d_cutoff = min_cutoff, beta, d_cutoff
        self._x: Optional[np.ndarray] = None
        self._dx: Optional[np.ndarray] = None
        self._t = 0.0

    def reset(self) -> None:
        self._x = None
        self._dx = None

    def __call__(self, x: np.ndarray, t: float) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if self._x is None or self._dx is None or x.shape != self._x.shape:
            self._x, self._dx, self._t = x.copy(), np.zeros_like(x), t
            return x.copy()
        dt = t - self._t
        if not dt > 1e-6:  # repeated or out-of-order stamp: keep the estimate
            return self._x.copy()
        self._t = t
        dx = (x - self._x) / dt
        a_d = _alpha(self.d_cutoff, dt)
        self._dx = a_d * dx + (1 - a_d) * self._dx
        # (fsum: correctly rounded, so the same on every CPU, unlike BLAS's norm)
        cutoff = self.min_cutoff + self.beta * math.sqrt(math.fsum(v * v for v in self._dx.tolist()))
        a = _alpha(cutoff, dt)
        self._x = a * x + (1 - a) * self._x
        return self._x.copy()


class QuaternionFilter:
    """One Euro filter on unit quaternions (x, y, z, w): sign kept continuous, result renormalised."""

    def __init__(self, min_cutoff: float = 1.0, beta: float = 0.5, d_cutoff: float = 1.0) -> None:
        self._f = OneEuroFilter(min_cutoff, beta, d_cutoff)
        self._last: Optional[np.ndarray] = None

    def reset(self) -> None:
        self._f.reset()
        self._last = None

    def __call__(self, q: np.ndarray, t: float) -> np.ndarray:
        q = quat_normalize(q)
        if self._last is not None and sum(a * b for a, b in zip(q.tolist(), self._last.tolist())) < 0:
            q = -q
        out = quat_normalize(self._f(q, t))
        self._last = out
        return out
