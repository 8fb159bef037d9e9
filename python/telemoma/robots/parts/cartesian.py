"""Arm controller for a Cartesian twist controller (Fetch's `cartesian_twist`): each tick's
end-effector motion goes out as a velocity in the chain root frame (the controller does the IK); an
empty frame_id stops it. The chain is kept for the observation (FK); no IK runs.

A velocity interface integrates each twist for as long as it is in force, which is the next tick's
interval, not the one just measured: under jitter an open-loop `delta / dt` drifts (a loaded machine
overshot a 5 cm path by 1.1 cm). So the part keeps the target pose (the anchor plus every delta) and
sends the feed-forward velocity plus a correction towards that target from the measured pose."""

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from ...frames import apply_delta, matrix_from_quat, norm3, relative_delta, rotate
from . import Tick
from .arm import ArmController

FEEDBACK_TIME_S = 0.1  # the position error is corrected over this time (>> the joint-state latency)
MAX_ERROR_M = 0.05  # a target this far from the measured pose is not chased: it is re-anchored
MAX_ERROR_RAD = 0.5


class CartesianArmController(ArmController):
    def __init__(self, host: Any, side: str, chain: Any, twist: Any, frame: str, tip_offset_m: float) -> None:
        super().__init__(host, side, chain, [])
        self.twist = twist
        self.frame = frame
        self.tip_offset_m = tip_offset_m  # the commanded link along x of the controller's tip
        self.on = False
        self._target: Optional[Tuple[np.ndarray, np.ndarray]] = None

    def writers(self) -> Sequence[Any]:
        return (self.twist,)

    def apply(self, tick: Tick) -> None:
        action = tick.action
        act = action.arms.get(self.side)
        if act is not None and act.mode == "delta" and not action.estopped and np.all(np.isfinite(act.delta)):
            q = self.host.arm_q(self)
            if q is None:  # no fresh state: nothing to correct against, and nothing to send
                self._halt()
                return
            pos, quat = self.chain.fk(q)
            pos, quat = np.asarray(pos, dtype=float), np.asarray(quat, dtype=float)
            v = self._velocity(act, pos, quat, tick.dt)
            self.twist.send6(self._wrist_twist(v, quat), frame_id=self.frame)
            self.on = True
            self.host.count(self.name, act.stamp if act.stamp != self.last_stamp else 0.0)
            self.last_stamp = act.stamp
        else:
            self._halt()

    def _halt(self) -> None:
        self._target = None  # the next engagement starts from where the arm is
        if self.on:
            self.twist.send6(np.zeros(6), frame_id="")  # an empty frame_id stops the controller
            self.on = False

    def _velocity(self, act: Any, pos: np.ndarray, quat: np.ndarray, dt: float) -> np.ndarray:
        """Feed-forward (this tick's delta over the tick) plus the correction towards the target."""
        delta = np.asarray(act.delta, dtype=float)
        if self._target is None or getattr(act, "reanchor", False):
            self._target = (pos, quat)
        tp, tq = apply_delta(self._target[0], self._target[1], delta[:3], delta[3:])
        ep, er = relative_delta(pos, quat, tp, tq)
        if norm3(ep) > MAX_ERROR_M or norm3(er) > MAX_ERROR_RAD:
            # blocked, or pushed away: do not store up a jump, follow from where the arm is
            tp, tq = apply_delta(pos, quat, delta[:3], delta[3:])
            ep, er = delta[:3], delta[3:]
        else:
            ep, er = ep - delta[:3], er - delta[3:]  # the error left after this tick's own motion
        self._target = (tp, tq)
        return np.concatenate([delta[:3] / dt + ep / FEEDBACK_TIME_S, delta[3:] / dt + er / FEEDBACK_TIME_S])

    def _wrist_twist(self, v: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """Commanded-link twist -> the controller tip's twist, in the root frame."""
        r = rotate(matrix_from_quat(quat), (self.tip_offset_m, 0.0, 0.0))  # tip -> commanded link
        out = v.copy()
        out[:3] = v[:3] - np.cross(v[3:], r)
        return out

    def stop(self) -> None:
        self._target = None
        if self.on:
            try:
                self.twist.send6(np.zeros(6), frame_id="")
            except Exception:
                pass
            self.on = False
