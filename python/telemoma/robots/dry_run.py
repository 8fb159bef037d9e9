"""A robot that only logs: it integrates the commands kinematically so the channel can be exercised
end to end (observations that follow the commands) before any robot or simulator exists."""

import logging
import math
from typing import Dict, List, Optional

import numpy as np

from ..channel.profile import RobotProfile
from ..channel.robot import RobotInterface
from ..channel.schema import Action, ArmState, Observation, now
from ..frames import apply_delta, quat_normalize

log = logging.getLogger("telemoma.robot.dry_run")

_HOME = {"left": (0.4, 0.2, 0.1), "right": (0.4, -0.2, 0.1)}


class DryRunRobot(RobotInterface):
    def __init__(self, profile: RobotProfile, log_every: int = 100, keep: int = 0) -> None:
        super().__init__(profile)
        self.log_every = max(1, int(log_every))
        self.keep = keep  # how many past actions to keep in `history` (tests)
        self.history: List[Action] = []
        self.ticks = 0
        self.reset()

    def reset(self) -> None:
        self.ee: Dict[str, np.ndarray] = {s: np.array(_HOME[s]) for s in self.profile.arms}
        self.quat: Dict[str, np.ndarray] = {s: np.array([0.0, 0.0, 0.0, 1.0]) for s in self.profile.arms}
        self.grip: Dict[str, float] = {s: 1.0 for s in self.profile.arms}
        self.base_pose = np.zeros(3)
        self.base_vel = np.zeros(3)
        lo, hi = self.profile.limits.torso_range
        self.torso = (lo + hi) / 2 if self.profile.torso else None
        self._last_t: Optional[float] = None

    def start(self) -> None:
        log.info("dry-run %s: commands are logged, nothing moves", self.profile.name)

    def stop(self) -> None:
        self.base_vel = np.zeros(3)

    def observe(self) -> Observation:
        arms = {s: ArmState(self.ee[s], self.quat[s], self.grip[s], frame="arm_base") for s in self.profile.arms}
        return Observation(stamp=now(), arms=arms, base_pose=self.base_pose.copy(),
                           base_velocity=self.base_vel.copy(), torso=self.torso)

    def apply(self, action: Action) -> None:
        dt = 0.0 if self._last_t is None else max(0.0, action.stamp - self._last_t)
        self._last_t = action.stamp
        for side, arm in action.arms.items():
            if arm.mode == "delta":
                self.ee[side], self.quat[side] = apply_delta(self.ee[side], self.quat[side], arm.delta[:3],
                                                             arm.delta[3:])
            elif arm.mode == "pose" and arm.pose is not None:
                self.ee[side], self.quat[side] = arm.pose[:3].copy(), quat_normalize(arm.pose[3:])
        for side, g in action.grippers.items():
            if g is not None:
                self.grip[side] = g
        c, s = math.cos(self.base_pose[2]), math.sin(self.base_pose[2])
        vx, vy, wz = action.base
        self.base_pose += dt * np.array([c * vx - s * vy, s * vx + c * vy, wz])
        self.base_vel = action.base.copy()
        if self.torso is not None:
            lo, hi = self.profile.limits.torso_range
            target = action.torso_height if action.torso_height is not None else self.torso + action.torso_delta
            self.torso = float(np.clip(target, lo, hi))
        self.ticks += 1
        if self.keep:
            self.history.append(action)
            del self.history[: -self.keep]
        if self.ticks % self.log_every == 0:
            log.info("tick %d base=%s torso=%s arms=%s estop=%s", self.ticks, np.round(action.base, 3),
                     None if self.torso is None else round(self.torso, 3),
                     {k: (a.mode, np.round(self.ee[k], 3).tolist()) for k, a in action.arms.items()},
                     action.estopped)
