"""Arm controller: one ArmTracker (tracking IK) per arm slot; its joints go to one or more writers.
Latency runs from the oldest device sample not yet commanded to the command that carries it."""

from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from ...channel.schema import ArmAction, ArmState
from ..arm import ArmSettings, ArmTracker
from ..readers import index_or_slice
from . import PartController, Tick

_HOLD = ArmAction()


class ArmController(PartController):
    def __init__(self, host: Any, side: str, chain: Any, outputs: Sequence[Tuple[Any, Sequence[str]]],
                 torso_joint: Optional[str] = None, torso_scale: float = 1.0) -> None:
        from ...kinematics import default_weights

        self.host = host
        self.side = side
        self.name = f"{side}_arm"
        self.chain = chain
        names = list(chain.joint_names)
        self.virtual = bool(getattr(chain, "virtual_planar_base", False))
        self.state_names: Tuple[str, ...] = tuple(names[3:] if self.virtual else names)
        # writer -> where its joints are in the chain vector: a slice when consecutive (an arm's own
        # joints), so a tick copies a view instead of fancy indexing
        self.outputs: List[Tuple[Any, Any]] = [(w, index_or_slice([names.index(j) for j in joints]))
                                               for w, joints in outputs]
        self.weights = default_weights(chain)
        self.torso_index = names.index(torso_joint) if torso_joint in names else None
        self.torso_scale = torso_scale  # chain joint change per metre of torso command
        self.tracker: Optional[ArmTracker] = None
        self.frame = chain.base  # the observation's frame (a str made once, not per tick)
        self.last_stamp = 0.0  # stamp of the newest device sample seen
        self.pending_stamp = 0.0  # stamp of the oldest sample not yet sent (throttled writers)

    def writers(self) -> Sequence[Any]:
        return [w for w, _ in self.outputs]

    def needed_joints(self) -> Sequence[str]:
        return self.state_names

    def start(self) -> None:
        from ...kinematics import TrackingIK

        o = self.host.opt
        q0 = self.host.arm_q(self)
        assert q0 is not None
        sc, env = self.host.collisions.get(self.side, (None, None))  # self-collision model, if the profile has one
        ik = TrackingIK(self.chain, self.weights, q0, collision=sc)  # posture: the configuration the robot started in
        self.tracker = ArmTracker(self.side, self.chain, ik, ArmSettings(max_lead_m=o["max_lead_m"],
                                                                         max_lead_rad=o["max_lead_rad"]),
                                  environment=env)

    def apply(self, tick: Tick) -> None:
        action = tick.action
        act = action.arms.get(self.side, _HOLD)
        tr = self.tracker
        if action.estopped:
            act = _HOLD
            if tr is not None:
                tr.active = False
        if tr is None or (act.mode == "hold" and not tr.active):
            return  # nothing new: send nothing, and no state lookup on the hot path
        q = tr.step(act, self.host.arm_q(self), tick.dt)
        if self.virtual:
            tick.base_extra = tick.base_extra + tr.base_twist
        if q is None:
            return
        if act.mode != "hold" and act.stamp != self.last_stamp:
            self.last_stamp = act.stamp
            self.pending_stamp = self.pending_stamp or act.stamp
        sent = False
        for writer, idx in self.outputs:
            # a copy either way: a throttled writer keeps it, and the tracker's q_ref may change in place
            part = q[idx].copy() if idx.__class__ is slice else q[idx]
            sent = writer.send(part) is not False or sent  # False: a throttled writer held it
        if sent:
            self.host.count(self.name, self.pending_stamp)
            self.pending_stamp = 0.0

    def observe(self, obs: Any) -> None:
        q = self.host.arm_q(self)
        if q is None:
            return
        pos, quat = self.chain.fk(q)
        g = self.host.grippers.get(self.side)
        opening = 1.0 if g is None else g.opening(self.host.joints.positions(g.state_joints))
        pos = np.asarray(pos)
        obs.arms[self.side] = ArmState(pos, np.asarray(quat), opening, frame=self.frame)
        tr = self.tracker
        if tr is not None and tr.clamped:
            obs.clamped[self.name] = tr.clamped
        if tr is not None and tr.active and tr.target_pos is not None:
            for m in self.host.observers:
                m.on_arm(self.side, tr.target_pos, pos)
