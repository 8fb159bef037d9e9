"""Base controller: BaseMapper (velocity + acceleration limits, diff-drive lateral policy) plus any
base motion a whole-body chain asks for. A base whose command stream has stopped (stale, e-stop,
deadman) is stopped at once, not ramped down: the controllers' own limits handle the rest. After a
stop, `stop_repeats` zero twists go out, then silence (twist_mux's other inputs take over)."""

from typing import Any, Optional, Sequence

import numpy as np

from ..conversion import relative_pose
from . import NO_BASE_MOTION, PartController, Tick


class BaseController(PartController):
    name = "base"

    def __init__(self, host: Any, writer: Any, mapper: Any, reader: Any) -> None:
        self.host = host
        self.writer = writer
        self.mapper = mapper
        self.reader = reader  # odometry (None: no base state)
        self.origin: Optional[np.ndarray] = None
        self.zeros_left = 0
        self._rel: Any = (None, None, None)  # (origin, odometry pose, the pose relative to origin)
        self._vmax = np.asarray(host.profile.limits.base_max_vel)

    def writers(self) -> Sequence[Any]:
        return (self.writer,) if self.reader is None else (self.writer, self.reader)

    def ready(self) -> bool:
        return self.reader is None or self.reader.pose is not None

    def start(self) -> None:
        if self.reader is not None:
            self.origin = self.reader.pose

    def apply(self, tick: Tick) -> None:
        action, extra = tick.action, tick.base_extra
        estopped = action.estopped
        live = not estopped and "base" in action.sources
        if extra is not NO_BASE_MOTION and (estopped or max(map(abs, extra.tolist())) < 1e-4):
            extra = NO_BASE_MOTION  # IK rounding noise must not keep the base "moving"
        if live:
            # without a whole-body arm's extra, the twist itself (base + zeros differs only in the sign
            # of a zero, which the mapper's output does not carry: it starts from +0 and adds)
            cmd = np.asarray(self.mapper.step(action.base if extra is NO_BASE_MOTION else action.base + extra, tick.dt))
            if self.mapper.lateral_refused:
                self.host.warn_once("lateral", "%s: diff-drive base cannot move sideways; lateral velocity "
                                    "refused", self.host.profile.name)
        else:
            # No live base command: the operator's motion stops now (never ramped down on a lost
            # stream); only a whole-body arm's own base motion continues.
            self.mapper.reset()
            if not extra.any():
                if self.zeros_left > 0:
                    self.writer.send(np.zeros(3))
                    self.zeros_left -= 1
                    self.host.count("base")
                return
            cmd = np.clip(extra, -self._vmax, self._vmax)
        self.writer.send(cmd)
        self.host.count("base")
        self.zeros_left = self.host.opt["stop_repeats"] if any(cmd.tolist()) else max(0, self.zeros_left - 1)

    def observe(self, obs: Any) -> None:
        r = self.reader
        if r is None or r.pose is None or self.origin is None:
            return
        pose = r.pose
        for m in self.host.observers:
            m.on_base_pose(pose)
        origin, last, rel = self._rel
        if last is not pose or origin is not self.origin:  # odometry is slower than the ticks: computed once
            rel = relative_pose(self.origin, pose)
            self._rel = (self.origin, pose, rel)
        obs.base_pose = rel
        obs.base_velocity = r.velocity
