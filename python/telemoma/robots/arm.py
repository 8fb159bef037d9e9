"""Per-arm end-effector target tracking: consolidated arm actions -> joint targets via tracking IK.

The target lives in the chain's base frame. On re-anchor it restarts from the measured pose, each
delta moves it, and every tick one tracking-IK step moves the joints toward it within position and
velocity limits. A target the IK cannot follow (out of reach, at a limit) is pulled back to within
`max_lead` of the reachable pose, so letting go never makes the arm lunge to a far-away target.

The IK integrates from the joints it last commanded (smooth commands, no controller lag in the
loop); it re-syncs to the measured joints on re-anchor and whenever the controller has fallen far
behind (a blocked or stopped controller must not accumulate a distant command).

For chains with a virtual planar base (HSR whole-body), the first three variables are the base
(x, y, yaw) relative to the current base frame: they restart from zero every tick, their step
becomes `base_twist`, and the target is moved into the base frame the step predicts.

With a self-collision model on the IK (`TrackingIK(..., collision=...)`), `environment()` gives the
positions of the joints outside the chain (the other arm, torso, head) each tick, and `clamped` says why
the last step could not follow the target: "collision" (a pair held at its margin: the arm slides
along the obstacle), "limit" (joint or speed limits, reach) or "" (it followed).
"""

import logging
import math
import operator
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional

import numpy as np

from ..channel.schema import ArmAction
from ..frames import (
    apply_delta,
    apply_delta6,
    norm3,
    quat_conjugate,
    quat_from_rotvec,
    quat_from_yaw,
    quat_multiply,
    rotvec_from_quat,
)

log = logging.getLogger("telemoma.robot.arm")

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)  # the base twist of a chain without a virtual base (shared, never written)


@dataclass(frozen=True)
class ArmSettings:
    max_lead_m: float = 0.03  # how far the target may run ahead of the reachable pose
    max_lead_rad: float = 0.3
    resync_rad: float = 0.35  # commanded vs measured joints beyond this: restart from measured
    hold_settle_s: float = 0.5  # after a hold, keep converging on the target for at most this long
    settle_m: float = 2e-4
    settle_rad: float = 2e-3


class ArmTracker:
    def __init__(self, side: str, chain: Any, ik: Any, settings: ArmSettings,
                 environment: Optional[Callable[[], Optional[Dict[str, float]]]] = None) -> None:
        self.side = side
        self.chain = chain
        self.ik = ik
        self.s = settings
        self.collision = getattr(ik, "collision", None)  # the IK's SelfCollision, or None
        self.environment = environment
        self.clamped = ""  # why the last step did not follow the target: "", "limit", "collision"
        self.collision_ticks = 0
        self._res: Any = None  # reused TrackingResult (no allocation per tick)
        self.virtual = bool(getattr(chain, "virtual_planar_base", False))
        self.lower = np.asarray(chain.lower, dtype=float)
        self.upper = np.asarray(chain.upper, dtype=float)
        self.q_ref: Optional[np.ndarray] = None  # last commanded chain configuration
        self.target_pos: Optional[np.ndarray] = None
        self.target_quat: Optional[np.ndarray] = None
        self.base_twist = _ZERO3
        self.active = False  # commanding (engaged, or settling after a hold)
        self._hold_time = 0.0
        self._warned = set()
        self.resyncs = 0
        self.pullbacks = 0

    def _warn_once(self, key: str, msg: str, *args: object) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning(msg, *args)

    def anchor(self, q_meas: np.ndarray) -> None:
        """Restart the target from the measured configuration (no jump on engage)."""
        self.q_ref = q_meas.copy()
        self.target_pos, self.target_quat = (np.asarray(v, dtype=float) for v in self.chain.fk(q_meas))

    def keep_engaged(self) -> None:
        """Commanding from outside the arm's own input (a coupled torso): active, no hold countdown."""
        self.active = True
        self._hold_time = 0.0

    def move_joint(self, index: int, value: float) -> None:
        """Set one joint of the commanded configuration; the target moves with the end effector."""
        assert self.q_ref is not None and self.target_pos is not None
        before = np.asarray(self.chain.fk(self.q_ref)[0])
        self.q_ref[index] = value
        self.target_pos = self.target_pos + (np.asarray(self.chain.fk(self.q_ref)[0]) - before)

    def step(self, action: ArmAction, q_meas: Optional[np.ndarray], dt: float) -> Optional[np.ndarray]:
        """Joint targets (the whole chain vector) to send this tick, or None to send nothing."""
        self.base_twist = _ZERO3
        if q_meas is None:
            if action.mode != "hold":
                self._warn_once("nostate", "%s arm: no current joint state (none yet, or stale); not moving", self.side)
            return None
        mode = action.mode
        if mode == "hold":
            if not self.active:
                return None
            self._hold_time += dt
            if self._hold_time > self.s.hold_settle_s:
                self.active = False
                return None
        else:
            self._hold_time = 0.0
            if action.reanchor or self.q_ref is None or not self.active:
                self.anchor(q_meas)
            self.active = True
        assert self.q_ref is not None and self.target_pos is not None and self.target_quat is not None
        if mode == "delta":
            d = np.asarray(action.delta, dtype=float)
            dl = d.tolist()
            if not all(map(math.isfinite, dl)):
                # The channel validates samples; this guards the robot against any other caller.
                self._warn_once("nan", "%s arm: non-finite delta %s ignored", self.side, d)
                return None
            if d.shape == (6,):
                self.target_pos, self.target_quat = apply_delta6(self.target_pos, self.target_quat, dl)
            else:
                self.target_pos, self.target_quat = apply_delta(self.target_pos, self.target_quat, d[:3], d[3:])
        elif mode == "pose" and action.pose is not None:
            self.target_pos, self.target_quat = action.pose[:3].copy(), action.pose[3:].copy()
        elif mode == "joints" and action.joints is not None:
            return self._joints(action.joints)
        # (on Python floats: the same differences as numpy's, without a ufunc call per tick)
        if max(map(abs, map(operator.sub, self.q_ref.tolist(), q_meas.tolist()))) > self.s.resync_rad:
            # The controller is not following (blocked, stopped, preempted): do not run away from it.
            self.resyncs += 1
            self._warn_once("resync", "%s arm: the controller is not following the commands; restarting "
                            "from the measured joints", self.side)
            self.q_ref = q_meas.copy()
        q_in = self.q_ref
        if self.virtual:
            q_in = q_in.copy()
            q_in[:3] = 0.0
        res = self._ik_step(q_in, dt)
        q_new = np.array(res.q, dtype=float)  # a writable copy (the result's array is read-only)
        self._note_clamp(res)
        s = self.s
        pos_error, rot_error = res.pos_error, res.rot_error
        if pos_error > s.max_lead_m or rot_error > s.max_lead_rad:
            self._pull_back(q_new)
        if self.virtual:
            self._move_base(q_new, dt)
        self.q_ref = q_new
        if mode == "hold" and pos_error < s.settle_m and rot_error < s.settle_rad:
            self.active = False
        return q_new

    def _ik_step(self, q_in: np.ndarray, dt: float) -> Any:
        if self.collision is not None and self.environment is not None:
            apply_to = getattr(self.environment, "apply_to", None)  # ArmEnvironment: by index, no dict
            if apply_to is not None:
                apply_to(self.collision)
            else:
                env = self.environment()
                if env:
                    self.collision.set_positions(env)
        res = self._res
        if res is None:
            from ..kinematics import TrackingResult

            res = self._res = TrackingResult()
        try:
            return self.ik.step(q_in, self.target_pos, self.target_quat, dt, res)  # `out` (positional: cheaper)
        except TypeError:  # an IK without `out=` (tests, other solvers)
            return self.ik.step(q_in, self.target_pos, self.target_quat, dt)

    def _note_clamp(self, res: Any) -> None:
        if getattr(res, "collision", False):
            self.clamped = "collision"
            self.collision_ticks += 1
            pair = ""
            if self.collision is not None and getattr(res, "min_pair", -1) >= 0:
                pair = " ({} - {})".format(*self.collision.pair_links(res.min_pair))
            self._warn_once("collision", "%s arm: held back to keep clear of a self-collision%s; sliding along it",
                            self.side, pair)
        else:
            self.clamped = "limit" if res.clamped else ""

    def _joints(self, joints: np.ndarray) -> Optional[np.ndarray]:
        n = self.chain.dof - (3 if self.virtual else 0)
        if joints.shape != (n,):
            self._warn_once("jlen", "%s arm: joint command has %d values, the arm has %d joints; ignored",
                            self.side, joints.size, n)
            return None
        q = self.q_ref.copy()
        q[-n:] = joints
        q = np.clip(q, self.lower, self.upper)
        self.anchor(q)
        return q

    def _pull_back(self, q_new: np.ndarray) -> None:
        """Keep the target within max_lead of the pose the IK actually reached."""
        pos, quat = (np.asarray(v, dtype=float) for v in self.chain.fk(q_new))
        err = self.target_pos - pos
        n = norm3(err)
        pulled = False
        if n > self.s.max_lead_m:
            self.target_pos = pos + err * (self.s.max_lead_m / n)
            pulled = True
        rv = rotvec_from_quat(quat_multiply(self.target_quat, quat_conjugate(quat)))
        a = norm3(rv)
        if a > self.s.max_lead_rad:
            self.target_quat = quat_multiply(quat_from_rotvec(rv * (self.s.max_lead_rad / a)), quat)
            pulled = True
        if pulled:
            self.pullbacks += 1
            self._warn_once("reach", "%s arm: target out of reach or at a joint limit; holding it at the "
                            "reachable pose", self.side)

    def _move_base(self, q_new: np.ndarray, dt: float) -> None:
        bx, by, byaw = (float(v) for v in q_new[:3])
        c, s = math.cos(byaw), math.sin(byaw)
        d = self.target_pos - np.array([bx, by, 0.0])
        self.target_pos = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
        self.target_quat = quat_multiply(quat_conjugate(quat_from_yaw(byaw)), self.target_quat)
        self.base_twist = np.array([bx, by, byaw]) / dt if dt > 0 else np.zeros(3)
        q_new[:3] = 0.0

    def error(self, q_meas: np.ndarray) -> Optional[float]:
        """Distance (m) between the target and the measured end effector, when there is a target."""
        if self.target_pos is None:
            return None
        pos, _ = self.chain.fk(q_meas)
        return norm3(self.target_pos - np.asarray(pos))
