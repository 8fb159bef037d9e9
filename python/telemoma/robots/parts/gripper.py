"""Gripper controller: opening [0, 1] -> the controller's range, sent when it changes and again
every GRIPPER_RESEND_S while commanded (a lost or overridden command does not stick)."""

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import PartController, Tick

GRIPPER_RESEND_S = 0.5


class GripperController(PartController):
    def __init__(self, host: Any, side: str, writer: Any, closed: float, opened: float,
                 state_joints: Tuple[str, ...], state_scale: float = 1.0) -> None:
        self.host = host
        self.side = side
        self.name = f"{side}_gripper"
        self.writer = writer
        self.closed = closed
        self.opened = opened
        self.state_joints = state_joints
        self.state_scale = state_scale  # sum(state joints) * scale = value in command units
        self.last: Optional[float] = None
        self.sent_at = 0.0

    def writers(self) -> Sequence[Any]:
        return (self.writer,)

    def command(self, opening: float) -> float:
        return self.closed + opening * (self.opened - self.closed)

    def opening(self, state: Optional[np.ndarray]) -> float:
        if state is None:
            return 1.0 if self.last is None else self.last
        # the same sum as numpy's for these one or two joints (up to the sign of a zero, clamped below)
        v = sum(state.tolist()) * self.state_scale
        return min(1.0, max(0.0, (v - self.closed) / (self.opened - self.closed)))

    def apply(self, tick: Tick) -> None:
        opening = tick.action.grippers.get(self.side)
        if opening is None:
            return
        t = tick.t
        if self.last is None or abs(opening - self.last) > 1e-3 or t - self.sent_at > GRIPPER_RESEND_S:
            self.writer.send(np.array([self.command(opening)]))
            self.last, self.sent_at = opening, t
            self.host.count(self.name)
