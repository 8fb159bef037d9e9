"""Command metrics as an observer a session attaches to a robot interface (`robot.attach(m)`):
device-sample -> command latency, end-effector tracking error per arm, base path length. The robot
calls `on_command` for every command it sends, `on_arm` when it observes an arm that has a target,
`on_base_pose` with each odometry pose. Bounded: at most `keep` values per series."""

import math
from collections import deque
from typing import Any, Deque, Dict, Optional

import numpy as np

from .. import clock as _clock


class CommandMetrics:
    def __init__(self, keep: int = 100000, clock: Optional[_clock.Clock] = None) -> None:
        self.keep = keep
        self.clock = _clock.resolve(clock)
        self.latency_ms: Deque[float] = deque(maxlen=keep)
        self.ee_errors: Dict[str, Deque[float]] = {}
        self.base_distance_m = 0.0
        self._last_pose: Any = None

    # ---------------------------------------------------------------------------- robot hooks
    def on_command(self, part: str, stamp: float) -> None:
        if stamp > 0.0:
            self.latency_ms.append((self.clock.now() - stamp) * 1e3)

    def on_arm(self, side: str, target_pos: np.ndarray, pos: np.ndarray) -> None:
        err = self.ee_errors.get(side)
        if err is None:
            err = self.ee_errors[side] = deque(maxlen=self.keep)
        (tx, ty, tz), (px, py, pz) = target_pos.tolist(), pos.tolist()  # floats: no ufunc per tick
        dx, dy, dz = tx - px, ty - py, tz - pz
        err.append(math.sqrt(dx * dx + dy * dy + dz * dz))

    def on_base_pose(self, pose: np.ndarray) -> None:
        last = self._last_pose
        if pose is last:
            return
        if last is not None:
            self.base_distance_m += math.hypot(pose[0] - last[0], pose[1] - last[1])
        self._last_pose = pose

    # ----------------------------------------------------------------------------- summaries
    def tracking_error(self) -> Dict[str, Dict[str, float]]:
        out = {}
        for side, errs in self.ee_errors.items():
            if errs:
                a = np.asarray(errs) * 1e3
                out[side] = {"mean_mm": float(a.mean()), "p95_mm": float(np.percentile(a, 95)),
                             "max_mm": float(a.max()), "n": int(a.size)}
        return out

    def base_distance(self) -> float:
        """Path length (m) the base travelled since the observer was attached, from odometry."""
        return self.base_distance_m
