"""Arm controller for a Cartesian twist controller (Fetch's `cartesian_twist`): each tick's
end-effector motion goes out as a velocity in the chain root frame (the controller does the IK); an
empty frame_id stops it. The chain is kept for the observation (FK); no IK runs."""

from typing import Any, Sequence

import numpy as np

from ...frames import matrix_from_quat
from . import Tick
from .arm import ArmController


class CartesianArmController(ArmController):
    def __init__(self, host: Any, side: str, chain: Any, twist: Any, frame: str, tip_offset_m: float) -> None:
        super().__init__(host, side, chain, [])
        self.twist = twist
        self.frame = frame
        self.tip_offset_m = tip_offset_m  # the commanded link along x of the controller's tip
        self.on = False

    def writers(self) -> Sequence[Any]:
        return (self.twist,)

    def apply(self, tick: Tick) -> None:
        action = tick.action
        act = action.arms.get(self.side)
        if act is not None and act.mode == "delta" and not action.estopped and np.all(np.isfinite(act.delta)):
            self.twist.send6(self._wrist_twist(act.delta / tick.dt), frame_id=self.frame)
            self.on = True
            self.host.count(self.name, act.stamp if act.stamp != self.last_stamp else 0.0)
            self.last_stamp = act.stamp
        elif self.on:
            self.twist.send6(np.zeros(6), frame_id="")  # an empty frame_id stops the controller
            self.on = False

    def _wrist_twist(self, v: np.ndarray) -> np.ndarray:
        """Commanded-link twist -> the controller tip's twist, in the root frame."""
        q = self.host.arm_q(self)
        if q is None:
            return np.zeros(6)
        _, quat = self.chain.fk(q)
        r = matrix_from_quat(quat) @ np.array([self.tip_offset_m, 0.0, 0.0])  # tip -> commanded link
        out = v.copy()
        out[:3] = v[:3] - np.cross(v[3:], r)
        return out

    def stop(self) -> None:
        if self.on:
            try:
                self.twist.send6(np.zeros(6), frame_id="")
            except Exception:
                pass
            self.on = False
