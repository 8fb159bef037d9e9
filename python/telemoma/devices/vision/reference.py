"""Reference pose capture: the operator stands still through a countdown, then the reference is taken.

Works without a window (state and remaining time are in the overlay and the log). The reference can
be re-taken at any time: `retake()` (a method, the device's ROS topic) or the gesture "both wrists
above the head" held for `gesture_s`.
"""

import logging
import math
from dataclasses import dataclass
from typing import List, Optional

import numpy as np

from ...frames import norm3
from .body import BodyState
from .landmarks import POSE, Keypoints

log = logging.getLogger("telemoma.vision.reference")

WAITING, COUNTDOWN, READY = "waiting", "countdown", "ready"


@dataclass(frozen=True)
class Reference:
    hip_center: np.ndarray  # operator frame, m
    hip_yaw: float
    hip_ankle: Optional[float]
    stamp: float


def hands_up(kp: Keypoints, min_visibility: float = 0.5) -> bool:
    """Both wrists above the nose (a pose nobody holds by accident while teleoperating).

    Uses the 3-D points when known (camera y points down), else the image coordinates."""
    idx = [POSE["nose"], POSE["left_wrist"], POSE["right_wrist"]]
    if np.any(kp.pose_vis[idx] < min_visibility):
        return False
    ys = kp.pose_xyz[idx, 1]
    if not np.all(np.isfinite(ys)):
        if kp.pose_uv is None:
            return False
        ys = kp.pose_uv[idx, 1]
    return bool(ys[1] < ys[0] and ys[2] < ys[0])


class ReferenceCapture:
    def __init__(self, countdown_s: float = 3.0, still_m: float = 0.05, still_rad: float = 0.2,
                 gesture_s: float = 1.0) -> None:
        if not (countdown_s >= 0 and still_m > 0 and still_rad > 0 and gesture_s > 0):
            raise ValueError("reference capture needs countdown_s >= 0, still_m > 0, still_rad > 0, gesture_s > 0")
        self.countdown_s, self.still_m, self.still_rad, self.gesture_s = countdown_s, still_m, still_rad, gesture_s
        self.state = WAITING
        self.reference: Optional[Reference] = None
        self.remaining = countdown_s
        self.captures = 0
        self._start: Optional[float] = None
        self._samples: List[BodyState] = []
        self._gesture_since: Optional[float] = None

    def retake(self) -> None:
        if self.state != WAITING:
            log.info("reference pose: re-taking; stand still facing the camera")
        self.state, self.reference, self._start, self._samples = WAITING, None, None, []
        self.remaining = self.countdown_s

    def update(self, body: BodyState, kp: Keypoints, t: float) -> Optional[Reference]:
        """Advance with one frame (t: capture time, s); returns the reference once it is taken."""
        if self.state == READY:
            if hands_up(kp):
                if self._gesture_since is None:
                    self._gesture_since = t
                elif t - self._gesture_since >= self.gesture_s:
                    self._gesture_since = None
                    self.retake()
            else:
                self._gesture_since = None
            return self.reference
        if not body.hips_valid:
            if self.state == COUNTDOWN:
                log.info("reference pose: lost the hips, waiting for the operator")
            self.state, self._start, self._samples = WAITING, None, []
            self.remaining = self.countdown_s
            return None
        assert body.hip_center is not None and body.hip_yaw is not None
        if self._start is None or self._moved(body):
            if self._start is None:
                log.info("reference pose: stand still for %.1f s", self.countdown_s)
            self.state, self._start, self._samples = COUNTDOWN, t, []
        self._samples.append(body)
        self.remaining = max(0.0, self.countdown_s - (t - self._start))
        if self.remaining > 0:
            return None
        centres = np.array([s.hip_center for s in self._samples])
        yaws = [float(s.hip_yaw) for s in self._samples]  # type: ignore[arg-type]
        ha = [s.hip_ankle for s in self._samples if s.hip_ankle is not None]
        # mean heading on math floats (numpy's sin/cos/arctan2 are CPU-specific SIMD code)
        yaw = math.atan2(math.fsum(map(math.sin, yaws)) / len(yaws), math.fsum(map(math.cos, yaws)) / len(yaws))
        self.reference = Reference(centres.mean(axis=0), yaw,
                                   float(np.mean(ha)) if ha else None, t)
        self.state = READY
        self.captures += 1
        r = self.reference
        log.info("reference pose taken: hips at %s m, yaw %.2f rad, hip-ankle %s", np.round(r.hip_center, 3),
                 r.hip_yaw, "unknown" if r.hip_ankle is None else f"{r.hip_ankle:.3f} m")
        return self.reference

    def _moved(self, body: BodyState) -> bool:
        first = self._samples[0] if self._samples else None
        if first is None or first.hip_center is None or first.hip_yaw is None:
            return False
        d = norm3(body.hip_center - first.hip_center)  # type: ignore[operator]
        dyaw = abs(math.remainder(body.hip_yaw - first.hip_yaw, 2 * math.pi))  # type: ignore[operator]
        return d > self.still_m or dyaw > self.still_rad
