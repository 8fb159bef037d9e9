"""Torso controller: its own controller (a TorsoMapper-limited target), or coupled into an arm chain
(HSR's arm_lift, a whole-body chain's torso joint): the joint moves and the arm target moves with it.
Coupled torsos run before the arms (the arm step starts from the moved joint), others after them
(the arms are the latency-critical commands)."""

from typing import Any, Optional, Sequence

import numpy as np

from . import PartController, Tick


class TorsoController(PartController):
    name = "torso"

    def __init__(self, host: Any, joint: str, lower: float, upper: float, max_vel: float, writer: Any = None,
                 coupled: Optional[str] = None) -> None:
        from ...kinematics import TorsoMapper

        self.host = host
        self.joint = joint
        self.lower, self.upper, self.max_vel = lower, upper, max_vel
        self.writer = writer  # None: coupled into the arm `coupled`
        self.coupled = coupled
        self.target: Optional[float] = None
        self.mapper = TorsoMapper(lower, upper, max_vel)
        self._chain_mapper: Any = None  # the same limits in the coupled chain's joint units

    def writers(self) -> Sequence[Any]:
        return () if self.writer is None else (self.writer,)

    def needed_joints(self) -> Sequence[str]:
        return (self.joint,)

    def apply(self, tick: Tick) -> None:
        action = tick.action
        if action.estopped or (action.torso_delta == 0.0 and action.torso_height is None):
            self.target = None if action.estopped else self.target
            return
        if self.coupled is not None:
            self._coupled(action, tick.dt)
            return
        if self.target is None:
            m = self.host.joints.positions((self.joint,))
            if m is None:
                return
            self.target = float(m[0])
        goal = action.torso_height if action.torso_height is not None else self.target + action.torso_delta
        self.target = float(self.mapper.step(self.target, goal - self.target, tick.dt))
        self.writer.send(np.array([self.target]))
        self.host.count("torso")

    def _coupled(self, action: Any, dt: float) -> None:
        """Torso commands on a joint of an arm chain: move that joint, and the arm target with it."""
        from ...kinematics import TorsoMapper

        a = self.host.arms[self.coupled]
        tr, i = a.tracker, a.torso_index
        if tr is None or i is None:
            return
        q_meas = self.host.arm_q(a)
        if q_meas is None:
            return
        # Continue from the last command while the arm is where we sent it (the measured joints lag
        # the command by the controller's horizon); re-anchor only when it is not.
        if tr.q_ref is None or (not tr.active and float(np.abs(tr.q_ref - q_meas).max()) > 0.02):
            tr.anchor(q_meas)
        tr.keep_engaged()
        s = a.torso_scale
        if self._chain_mapper is None:
            self._chain_mapper = TorsoMapper(max(self.lower * s, float(a.chain.lower[i])),
                                             min(self.upper * s, float(a.chain.upper[i])), self.max_vel * s)
        cur = float(tr.q_ref[i])
        delta = (action.torso_height * s - cur) if action.torso_height is not None else action.torso_delta * s
        new = float(self._chain_mapper.step(cur, delta, dt))
        tr.move_joint(i, new)
        self.target = new / s

    def observe(self, obs: Any) -> None:
        t = self.host.joints.positions((self.joint,))
        obs.torso = None if t is None else float(t[0])
