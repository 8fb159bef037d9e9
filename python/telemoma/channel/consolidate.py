"""Consolidation: asynchronous device samples in, one safe action per control tick out.

Devices call `Channel.submit` from their own threads at their own rates. Each tick the loop calls
`Channel.consolidate`, which takes the newest sample of every part and applies, in this order:

- ownership: a sample for a part its device was not assigned is dropped (logged once);
- the emergency-stop latch: everything holds, the base gets a zero twist, until an explicit reset,
  after which each arm must be released and engaged again, and every other part waits until its
  input is back at neutral (neutral.py; also after a deadman re-press, and for the base after a
  device's stop, e.g. a Quest that disconnected);
- staleness: a part whose newest sample is older than its timeout falls back
  (base -> zero twist, arm -> hold, torso -> hold, gripper -> keep); an old sample is never replayed;
- the deadman: an arm moves only while its device says the operator is engaged (and, when a
  safety device provides one, while the deadman pedal/button is held); a rising edge re-anchors;
- per-robot limits: end-effector step per tick, base velocity, torso speed and range.

Deltas (arm, torso, relative head) are accumulated between ticks and consumed once, so a device
slower than the loop is not applied twice and a faster one loses nothing.
"""

import logging
import math
import threading
from typing import Any, Callable, Dict, Optional, Set, Tuple

import numpy as np

from ..frames import compose_rotvecs
from .assignment import Assignment
from .neutral import GATED_PARTS, FreshStart
from .profile import RobotProfile
from .schema import (
    SIDES,
    Action,
    ArmAction,
    ArmCommand,
    BaseCommand,
    GripperCommand,
    HeadCommand,
    Observation,
    SafetySignal,
    Sample,
    TorsoCommand,
    now,
)

log = logging.getLogger("telemoma.channel")

_SAMPLE_TYPES = (ArmCommand, GripperCommand, BaseCommand, TorsoCommand, HeadCommand, SafetySignal)
# A sample stamped further in the future than this is a clock bug, not a command.
MAX_FUTURE_S = 0.05
# Backlog of arm motion carried over when a tick's step limit clips it, in ticks' worth of steps.
MAX_BACKLOG_TICKS = 5.0


_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)  # the base twist of a tick without one (read-only: shared by every Action)


def _take_scalar_step(acc: float, step: float) -> float:
    return min(step, max(-step, acc))


def _backlog(rest: float, step: float) -> float:
    """What a clipped 1-D delta carries to the next tick, bounded like the arms' backlog."""
    cap = MAX_BACKLOG_TICKS * step
    return min(cap, max(-cap, float(rest)))




_NO_MOTION = (0.0,) * 6
_ARM_PARTS = {"left": "left_arm", "right": "right_arm"}  # side -> part name, without an f-string per tick
_GRIPPER_PARTS = {"left": "left_gripper", "right": "right_gripper"}


class _ArmSlot:
    __slots__ = ("last", "acc", "prev_engaged", "need_release")

    def __init__(self) -> None:
        self.last: Optional[ArmCommand] = None
        # accumulated delta on Python floats, replaced rather than written (a 6-vector costs more in numpy)
        self.acc: Tuple[float, ...] = _NO_MOTION
        self.prev_engaged = False
        self.need_release = False


class Channel:
    def __init__(
        self,
        profile: RobotProfile,
        assignment: Optional[Assignment] = None,
        rate_hz: float = 100.0,
        require_deadman: bool = False,
        clock: Callable[[], float] = now,
    ) -> None:
        self.profile = profile
        self.assignment = assignment
        self.dt = 1.0 / rate_hz
        self.require_deadman = require_deadman
        self.clock = clock
        self._lock = threading.Lock()
        self._arms: Dict[str, _ArmSlot] = {s: _ArmSlot() for s in SIDES}
        self._grippers: Dict[str, Optional[GripperCommand]] = {s: None for s in SIDES}
        self._base: Optional[BaseCommand] = None
        self._torso_last: Optional[TorsoCommand] = None
        self._torso_acc = 0.0
        self._head_last: Optional[HeadCommand] = None
        self._head_acc = (0.0, 0.0)  # pan, tilt (Python floats: replaced, never written)
        self._estop = False
        self._estop_source = ""
        self._reset_at = -np.inf
        self._deadman: Dict[str, bool] = {}
        self._arm_gate: Dict[str, Dict[str, bool]] = {}  # safety source -> side -> engage held
        self._warned: Set[Tuple[str, str]] = set()
        self._fresh = FreshStart()
        self._gripper_applied: Dict[str, Optional[float]] = {s: None for s in SIDES}
        self.observation: Optional[Observation] = None
        self.counts = {"accepted": 0, "rejected": 0, "dropped_stale": 0, "dropped_foreign": 0, "held_neutral": 0}

    # ---------------------------------------------------------------- input side (any thread)
    def _warn_once(self, key: Tuple[str, str], msg: str, *args: object) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning(msg, *args)

    def submit(self, sample: Sample) -> bool:
        """Take one device sample; returns whether it was accepted. Never raises for bad samples."""
        t = self.clock()
        kind: Any = type(sample)
        if kind not in _SAMPLE_TYPES:  # a subclass (or not a sample at all)
            kind = next((k for k in _SAMPLE_TYPES if isinstance(sample, k)), None)
            if kind is None:
                self.counts["rejected"] += 1
                self._warn_once(("type", type(sample).__name__), "rejected a %s: not a channel sample",
                                type(sample).__name__)
                return False
        source = sample.source
        if sample.stamp > t + MAX_FUTURE_S:
            self.counts["rejected"] += 1
            self._warn_once((source, "future"), "rejected %s sample from %s stamped %.3f s in the future",
                            sample.part, source, sample.stamp - t)
            return False
        if kind is SafetySignal:
            return self._safety(sample, t)
        if self.assignment is not None:
            part = sample.part
            owner = self.assignment.owner.get(part)
            if owner != source:
                self.counts["dropped_foreign"] += 1
                self._warn_once((source, part), "ignoring %s commands from %s: the config assigns it to %s",
                                part, source, owner)
                return False
        with self._lock:
            if sample.stamp < self._reset_at:  # produced before an e-stop reset: never replay
                self.counts["dropped_stale"] += 1
                return False
            if kind is ArmCommand:
                slot = self._arms[sample.side]
                if sample.delta is not None and slot.last is not None and slot.last.engaged and sample.engaged:
                    # accumulated on Python floats: the same sums as in numpy, without its per-call cost
                    a, d = slot.acc, sample.delta.tolist()
                    slot.acc = (a[0] + d[0], a[1] + d[1], a[2] + d[2]) + compose_rotvecs(a[3:], d[3:])
                elif not sample.engaged:
                    slot.acc = _NO_MOTION
                slot.last = sample
                self.counts["accepted"] += 1
                return True
            if kind is BaseCommand and sample.stop:  # the device lost its operator
                self._base = None
                self._fresh.arm(("base",), t, f"stop from {source}")
                self.counts["accepted"] += 1
                return True
            if self._fresh.waiting and not self._fresh.admit(sample):
                self.counts["held_neutral"] += 1
                return False
            if kind is GripperCommand:
                self._grippers[sample.side] = sample
            elif kind is BaseCommand:
                self._base = sample
            elif kind is TorsoCommand:
                if sample.delta is not None:
                    self._torso_acc += sample.delta
                self._torso_last = sample
            elif kind is HeadCommand:
                if sample.relative:
                    pan, tilt = self._head_acc
                    self._head_acc = (pan + sample.pan, tilt + sample.tilt)
                self._head_last = sample
            self.counts["accepted"] += 1
        return True

    def _safety(self, s: SafetySignal, t: float) -> bool:
        with self._lock:
            held_before = self._deadman_held()
            if s.estop and not self._estop:
                log.error("EMERGENCY STOP from %s: all motion stopped (latched until reset)", s.source)
                self._estop, self._estop_source = True, s.source
            elif s.reset and self._estop and not s.estop:
                log.warning("e-stop reset by %s: release and re-engage each arm, and bring every stick and key "
                            "back to neutral, to move again", s.source)
                self._estop = False
                self._reset_at = t
                for slot in self._arms.values():
                    slot.need_release = True
                    slot.acc = _NO_MOTION
                self._fresh_start(GATED_PARTS, t, "e-stop reset")
            if s.deadman is not None:
                self._deadman[s.source] = bool(s.deadman)
                if self.require_deadman and not held_before and self._deadman_held() and not self._estop:
                    self._fresh_start(("base", "torso", "head"), t, "deadman re-press")
            if s.gated_arms:
                enabled = s.arms_enabled or ()
                self._arm_gate[s.source] = {side: side in enabled for side in s.gated_arms}
        return True

    def _fresh_start(self, parts: Tuple[str, ...], t: float, reason: str) -> None:
        """Forget these parts' last commands; each waits for a neutral input (lock held)."""
        obs = self.observation
        refs: Dict[str, object] = {"torso": obs.torso if obs is not None else None,
                                   "head": obs.head if obs is not None else None}
        for side in SIDES:
            held = self._gripper_applied[side]
            if held is None and obs is not None and side in obs.arms:
                held = obs.arms[side].gripper
            refs[f"{side}_gripper"] = held
            if f"{side}_gripper" in parts:
                self._grippers[side] = None
        if "base" in parts:
            self._base = None
        if "torso" in parts:
            self._torso_last, self._torso_acc = None, 0.0
        if "head" in parts:
            self._head_last = None
            self._head_acc = (0.0, 0.0)
        self._fresh.arm(parts, t, reason, refs)

    def _timeout(self, part: str) -> float:
        to = self.profile.timeouts
        return float(getattr(to, "gripper" if part.endswith("_gripper") else part))

    def emergency_stop(self, source: str = "operator") -> None:
        self.submit(SafetySignal(source=source, estop=True))

    @property
    def estopped(self) -> bool:
        return self._estop

    # ---------------------------------------------------------------- output side (loop thread)
    def _deadman_held(self) -> bool:
        if not self.require_deadman:
            return True
        return bool(self._deadman) and all(self._deadman.values())

    def _arm_enabled(self, side: str) -> bool:
        """Per-arm engage buttons of safety hardware, where one is wired for this arm."""
        if not self._arm_gate:
            return True
        return all(g.get(side, True) for g in self._arm_gate.values())

    def consolidate(self, t: Optional[float] = None) -> Action:
        t = self.clock() if t is None else t
        profile = self.profile
        lim = profile.limits
        to = profile.timeouts
        stale = []
        sources: Dict[str, str] = {}
        with self._lock:
            if self._fresh.waiting:
                self._fresh.expire(t, self._timeout)
            estop = self._estop
            motion_ok = not estop and (not self.require_deadman or self._deadman_held())
            gated = bool(self._arm_gate)
            arms: Dict[str, ArmAction] = {}
            for side in profile.arms:
                slot = self._arms[side]
                last = slot.last
                if last is not None and t - last.stamp > to.arm:
                    stale.append(_ARM_PARTS[side])
                    slot.last, last = None, None
                    slot.acc = _NO_MOTION
                engaged = last is not None and last.engaged and motion_ok and (not gated or self._arm_enabled(side))
                if slot.need_release:
                    if last is not None and not last.engaged:
                        slot.need_release = False
                    engaged = False
                if engaged:
                    source, reanchor = last.source, not slot.prev_engaged
                    sources[_ARM_PARTS[side]] = source
                    if last.pose is not None:
                        act = ArmAction("pose", pose=last.pose, engaged=True, reanchor=reanchor, source=source,
                                        stamp=last.stamp)
                    elif last.joints is not None:
                        act = ArmAction("joints", joints=last.joints, engaged=True, reanchor=reanchor, source=source,
                                        stamp=last.stamp)
                    else:
                        # submit() already dropped the delta that came with the engaging sample:
                        # the motion before engaging is not the robot's to follow.
                        delta, clamped = self._take_step(slot, lim.ee_step_m, lim.ee_step_rad)
                        # (positional: no keyword matching in the per-tick constructor)
                        act = ArmAction("delta", delta, None, None, True, reanchor, clamped, source, last.stamp)
                else:
                    slot.acc = _NO_MOTION
                    act = ArmAction()
                slot.prev_engaged = engaged
                arms[side] = act
            grippers: Dict[str, Optional[float]] = {}
            for side in profile.arms:
                g = self._grippers[side]
                if g is not None and t - g.stamp > to.gripper:
                    self._grippers[side], g = None, None
                if g is None or estop:
                    grippers[side] = None
                else:
                    grippers[side] = g.opening
                    sources[_GRIPPER_PARTS[side]] = g.source
                    self._gripper_applied[side] = g.opening
            base = _ZERO3
            b = self._base
            if b is not None and t - b.stamp > to.base:
                stale.append("base")
                self._base, b = None, None
            if b is not None and motion_ok:
                # clipped to the velocity limits on Python floats (what np.clip gives, without its overhead)
                (vx, vy, wz), (mx, my, mw) = b.twist.tolist(), lim.base_max_vel
                base = np.array([min(mx, max(-mx, vx)), 0.0 if profile.base == "diff" else min(my, max(-my, vy)),
                                 min(mw, max(-mw, wz))])
                sources["base"] = b.source
            torso_delta, torso_height = 0.0, None
            tl = self._torso_last
            if tl is not None and t - tl.stamp > to.torso:
                stale.append("torso")
                self._torso_last, tl = None, None
                self._torso_acc = 0.0
            if profile.torso and tl is not None and motion_ok:
                step = lim.torso_max_vel * self.dt
                torso_delta = _take_scalar_step(self._torso_acc, step)
                self._torso_acc = _backlog(self._torso_acc - torso_delta, step)
                if tl.height is not None:
                    torso_height = float(np.clip(tl.height, *lim.torso_range))
                sources["torso"] = tl.source
            else:
                self._torso_acc = 0.0
            head = None
            hl = self._head_last
            if hl is not None and t - hl.stamp > to.head:
                self._head_last, hl = None, None
            if profile.head and hl is not None and motion_ok:
                if hl.relative:
                    step = lim.head_max_vel * self.dt
                    acc_pan, acc_tilt = self._head_acc
                    pan = _take_scalar_step(acc_pan, step)
                    tilt = _take_scalar_step(acc_tilt, step)
                    self._head_acc = (_backlog(acc_pan - pan, step), _backlog(acc_tilt - tilt, step))
                    head = (pan, tilt, True)
                else:
                    head = (hl.pan, hl.tilt, False)
                    self._head_acc = (0.0, 0.0)
                sources["head"] = hl.source
            else:
                self._head_acc = (0.0, 0.0)
        if stale:
            self.counts["dropped_stale"] += len(stale)
        return Action(t, arms, grippers, base, torso_delta, torso_height, head, estop, sources, tuple(stale))

    @staticmethod
    def _take_step(slot: _ArmSlot, max_m: float, max_rad: float) -> Tuple[np.ndarray, bool]:
        """Consume up to one tick's step from the accumulated delta; keep a bounded backlog.

        Plain float arithmetic: on 3-vectors it is several times faster than numpy calls."""
        x, y, z, rx, ry, rz = slot.acc
        n = math.sqrt(x * x + y * y + z * z)
        a = math.sqrt(rx * rx + ry * ry + rz * rz)
        if n <= max_m and a <= max_rad:  # within one step (every tick of a device slower than the limit)
            slot.acc = (x * 0.0, y * 0.0, z * 0.0, rx * 0.0, ry * 0.0, rz * 0.0)  # signed zeros, as below
            return np.array((x, y, z, rx, ry, rz)), False
        s, keep = _step_scale(n, max_m)
        r, rkeep = _step_scale(a, max_rad)
        slot.acc = (x * keep, y * keep, z * keep, rx * rkeep, ry * rkeep, rz * rkeep)
        return np.array((x * s, y * s, z * s, rx * r, ry * r, rz * r)), s < 1.0 or r < 1.0


def _step_scale(n: float, limit: float) -> Tuple[float, float]:
    """(the share of a 3-vector of norm n taken this tick, the share kept for the next ones): what is
    left over stays, but an operator far ahead of the robot must not leave a long tail of motion."""
    scale = 1.0 if n <= limit else limit / n
    rest = n - n * scale
    cap = MAX_BACKLOG_TICKS * limit
    return scale, 0.0 if n == 0 else (1.0 - scale) * (1.0 if rest <= cap else cap / rest)
