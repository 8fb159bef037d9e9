"""Head controller: relative or absolute pan/tilt, clipped to the URDF limits."""

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import PartController, Tick


class HeadController(PartController):
    name = "head"

    def __init__(self, host: Any, writer: Any, names: Sequence[str], pan: str, tilt: str,
                 lower: np.ndarray, upper: np.ndarray) -> None:
        self.host = host
        self.writer = writer
        self.names: Tuple[str, ...] = tuple(names)  # the controller's joint order
        self.pan, self.tilt = pan, tilt
        self.lower, self.upper = lower, upper  # (pan, tilt)
        self.target: Optional[np.ndarray] = None
        self._order = np.array([0 if n == pan else 1 for n in self.names], dtype=int)

    def writers(self) -> Sequence[Any]:
        return (self.writer,)

    def needed_joints(self) -> Sequence[str]:
        return (self.pan, self.tilt)

    def apply(self, tick: Tick) -> None:
        head = tick.action.head
        if head is None:
            return
        pan, tilt, relative = head
        if self.target is None or not relative:
            m = self.host.joints.positions((self.pan, self.tilt))
            if m is None:
                return
            self.target = m.copy()
        goal = self.target + (pan, tilt) if relative else np.array([pan, tilt])
        self.target = np.clip(goal, self.lower, self.upper)
        self.writer.send(self.target[self._order])
        self.host.count("head")

    def observe(self, obs: Any) -> None:
        h = self.host.joints.positions((self.pan, self.tilt))
        obs.head = None if h is None else (float(h[0]), float(h[1]))
