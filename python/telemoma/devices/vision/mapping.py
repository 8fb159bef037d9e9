"""From body quantities to channel commands, as in the paper's vision interface:

- base: the hip centre's offset from the reference pose (forward/sideways) and the hip yaw relative
  to the reference drive the base twist, each through a dead zone, a gain and a speed cap;
- arms: each palm's pose relative to the hips (hip frame: origin at the hip centre, turned by the
  hip yaw) gives per-frame end-effector deltas; an arm is engaged only while its hand is tracked
  and re-anchors (zero first delta) when tracking resumes; a jump larger than max_hand_step between
  two frames is treated as a tracking glitch, not motion;
- torso: the change of the hip-ankle distance from the reference (crouch = lower), as an absolute
  height when the robot's torso position was known at the reference, otherwise as height deltas;
- grippers: the thumb-index distance (relative to the palm length) with hysteresis.

Until the reference is taken, and whenever the hips are lost, the base gets an explicit zero twist
and the arms are disengaged. Times: `t` is the capture time (s) that drives filters and the
countdown (the recorded time on replay), `stamp` the channel clock the commands carry.
"""

import logging
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from ...channel.schema import ArmCommand, BaseCommand, GripperCommand, InvalidCommand, Sample, TorsoCommand
from ...frames import norm3, quat_conjugate, quat_from_yaw, quat_multiply, rotate, rotvec_from_quat
from .body import BodyState, HandState
from .filters import OneEuroFilter, QuaternionFilter
from .landmarks import Keypoints
from .params import FilterParams, MappingParams, ReferenceParams
from .reference import READY, Reference, ReferenceCapture

log = logging.getLogger("telemoma.vision.mapping")

SIDES = ("left", "right")


def dead_zone(x: float, zone: float, gain: float, limit: float) -> float:
    """0 inside +-zone, then gain * (|x| - zone) with x's sign, capped at +-limit."""
    m = abs(x) - zone
    if m <= 0:
        return 0.0
    return math.copysign(min(limit, gain * m), x)


def backlash(follower: np.ndarray, target: np.ndarray, band: float) -> np.ndarray:
    """`follower` moved just enough to be within +-band of `target` per axis (mechanical play)."""
    return target - np.clip(target - follower, -band, band)


def rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class MapperStatus:
    """What the overlay and the CLI show."""

    reference: str = "waiting"
    remaining_s: float = 0.0
    engaged: Dict[str, bool] = field(default_factory=lambda: {s: False for s in SIDES})
    gripper: Dict[str, float] = field(default_factory=lambda: {s: 1.0 for s in SIDES})
    base: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    torso: Optional[float] = None  # last commanded height (or accumulated delta in delta mode)


class _HandTrack:
    def __init__(self, fp: FilterParams) -> None:
        self.pos_f = OneEuroFilter(fp.min_cutoff, fp.beta, fp.d_cutoff)
        self.rot_f = QuaternionFilter(fp.rot_min_cutoff, fp.rot_beta, fp.d_cutoff)
        self.prev: Optional[Tuple[np.ndarray, np.ndarray]] = None  # hip-frame position, orientation
        self.closed = False

    def lose(self) -> None:
        self.pos_f.reset()
        self.rot_f.reset()
        self.prev = None


class BodyMapper:
    def __init__(self, name: str, mapping: Optional[MappingParams] = None, filt: Optional[FilterParams] = None,
                 reference: Optional[ReferenceParams] = None) -> None:
        self.name = name
        self.p = mapping or MappingParams()
        self.fp = filt or FilterParams()
        rp = reference or ReferenceParams()
        self.capture = ReferenceCapture(rp.countdown_s, rp.still_m, rp.still_rad, rp.gesture_s)
        self.status = MapperStatus()
        fp = self.fp
        self._hip_f = OneEuroFilter(fp.min_cutoff, fp.beta, fp.d_cutoff)
        self._yaw_f = OneEuroFilter(fp.rot_min_cutoff, fp.rot_beta, fp.d_cutoff)
        self._ha_f = OneEuroFilter(fp.min_cutoff, fp.beta, fp.d_cutoff)
        self._yaw_unwrapped: Optional[float] = None
        self._hands = {s: _HandTrack(fp) for s in SIDES}
        self._ref: Optional[Reference] = None
        self._arm_frame: Optional[np.ndarray] = None  # (x, y, z, yaw) of the hip frame the hands use
        self._arm_frame_t = 0.0
        self._torso_ref: Optional[float] = None  # robot torso position when the reference was taken
        self._torso_target = 0.0
        self.torso_position: Optional[float] = None  # set by the device from the robot's observation

    # ------------------------------------------------------------------ filtering
    def _filter(self, b: BodyState, t: float) -> BodyState:
        if not self.fp.enabled:
            return b
        out = BodyState(hands={})
        if b.hip_center is not None:
            out.hip_center = self._hip_f(b.hip_center, t)
            out.hip_center_cam = b.hip_center_cam
        else:
            self._hip_f.reset()
        if b.hip_yaw is not None:
            # unwrap so the filter never averages across +-pi
            if self._yaw_unwrapped is None:
                self._yaw_unwrapped = b.hip_yaw
            else:
                self._yaw_unwrapped += math.remainder(b.hip_yaw - self._yaw_unwrapped, 2 * math.pi)
            out.hip_yaw = math.remainder(float(self._yaw_f(np.array([self._yaw_unwrapped]), t)[0]), 2 * math.pi)
        else:
            self._yaw_f.reset()
            self._yaw_unwrapped = None
        if b.hip_ankle is not None:
            out.hip_ankle = float(self._ha_f(np.array([b.hip_ankle]), t)[0])
        else:
            self._ha_f.reset()
        for side in SIDES:
            h = b.hands[side]
            track = self._hands[side]
            if h.tracked and h.position is not None and h.orientation is not None:
                out.hands[side] = HandState(True, track.pos_f(h.position, t), track.rot_f(h.orientation, t),
                                            h.pinch_m, h.grip_ratio)
            else:
                out.hands[side] = HandState()
        return out

    # ------------------------------------------------------------------ mapping
    def retake_reference(self) -> None:
        self.capture.retake()

    def step(self, body: BodyState, kp: Keypoints, t: float, stamp: float) -> List[Sample]:
        """Commands for one frame. Never raises for bad tracking: it holds instead."""
        f = self._filter(body, t)
        was_ready = self.capture.state == READY
        ref = self.capture.update(f, kp, t)
        if ref is not None and not was_ready:
            self._torso_ref = self.torso_position
            self._torso_target = 0.0
        if ref is None and was_ready:
            log.info("%s: reference released: base stopped, arms disengaged", self.name)
        self._ref = ref
        st = self.status
        st.reference, st.remaining_s = self.capture.state, self.capture.remaining
        out: List[Sample] = []
        try:
            out.append(BaseCommand(twist=self._base(f), source=self.name, stamp=stamp))
        except InvalidCommand as exc:  # cannot happen with finite inputs; never let it reach the robot
            log.error("%s: base command rejected (%s): stopping the base", self.name, exc)
            out.append(BaseCommand(twist=np.zeros(3), source=self.name, stamp=stamp))
        st.base = tuple(float(v) for v in out[-1].twist)  # type: ignore[assignment]
        self._update_arm_frame(f, t)
        for side in SIDES:
            try:
                out.extend(self._arm(side, f, stamp))
            except InvalidCommand as exc:  # e.g. a large gain times a fast hand: beyond the schema's bounds
                log.error("%s: %s arm command rejected (%s): arm released", self.name, side, exc)
                self._hands[side].lose()
                st.engaged[side] = False
                out.append(ArmCommand(side=side, source=self.name, delta=np.zeros(6), engaged=False, stamp=stamp))
        torso = self._torso(f, stamp)
        if torso is not None:
            out.append(torso)
        return out

    def _base(self, f: BodyState) -> np.ndarray:
        ref = self._ref
        if ref is None or f.hip_center is None:
            return np.zeros(3)
        p = self.p
        off = rotate(rot_z(-ref.hip_yaw), f.hip_center - ref.hip_center)  # in the reference's operator frame
        vx = dead_zone(float(off[0]), p.base_dead_zone_m, p.base_gain, p.base_max_vel)
        vy = dead_zone(float(off[1]), p.base_dead_zone_m, p.base_gain, p.base_max_vel) if p.lateral else 0.0
        wz = 0.0
        if f.hip_yaw is not None:
            dyaw = math.remainder(f.hip_yaw - ref.hip_yaw, 2 * math.pi)
            wz = dead_zone(dyaw, p.yaw_dead_zone_rad, p.yaw_gain, p.yaw_max_vel)
        return np.array([vx, vy, wz])

    def _update_arm_frame(self, f: BodyState, t: float) -> None:
        if f.hip_center is None or f.hip_yaw is None:
            self._arm_frame = None
            return
        now = np.array([*f.hip_center, f.hip_yaw])
        dt = t - self._arm_frame_t
        self._arm_frame_t = t
        if self._arm_frame is None:
            self._arm_frame = now
            return
        prev = self._arm_frame
        now[3] = prev[3] + math.remainder(now[3] - prev[3], 2 * math.pi)  # unwrapped next to the follower
        p = self.p
        frame = np.concatenate([backlash(prev[:3], now[:3], p.arm_frame_band_m),
                                backlash(prev[3:], now[3:], p.arm_frame_band_rad)])
        if dt > 0:  # settle the offset the backlash leaves after a body motion, down to a third of the band
            off = now - frame
            inner = np.array([p.arm_frame_band_m] * 3 + [p.arm_frame_band_rad]) / 3.0
            frame += (1.0 - math.exp(-min(dt, 1.0) / p.arm_frame_settle_s)) * (off - np.clip(off, -inner, inner))
        self._arm_frame = frame

    def _arm(self, side: str, f: BodyState, stamp: float) -> List[Sample]:
        track = self._hands[side]
        h = f.hands[side]
        st = self.status
        ok = (self._ref is not None and h.tracked and self._arm_frame is not None
              and h.position is not None and h.orientation is not None)
        if not ok:
            if st.engaged[side]:
                log.info("%s: %s hand lost: %s arm disengaged", self.name, side, side)
            track.lose()
            st.engaged[side] = False
            return [ArmCommand(side=side, source=self.name, delta=np.zeros(6), engaged=False, stamp=stamp)]
        assert h.position is not None and h.orientation is not None and self._arm_frame is not None
        yaw = float(self._arm_frame[3])
        pos = rotate(rot_z(-yaw), h.position - self._arm_frame[:3])
        quat = quat_multiply(quat_from_yaw(-yaw), h.orientation)
        p = self.p
        delta = np.zeros(6)
        engaged = True
        if track.prev is not None:
            dp = pos - track.prev[0]
            dr = rotvec_from_quat(quat_multiply(quat, quat_conjugate(track.prev[1])))
            if norm3(dp) > p.max_hand_step_m or norm3(dr) > p.max_hand_step_rad:
                log.warning("%s: %s hand jumped %.2f m / %.2f rad in one frame: treated as a tracking glitch",
                            self.name, side, norm3(dp), norm3(dr))
                track.lose()
                engaged = False
            else:
                delta[:3] = p.arm_gain * dp
                if p.arm_rotation:
                    delta[3:] = p.rotation_gain * dr
        if engaged:
            track.prev = (pos, quat)
        if engaged and not st.engaged[side]:
            log.info("%s: %s hand tracked: %s arm engaged", self.name, side, side)
        st.engaged[side] = engaged
        out: List[Sample] = [ArmCommand(side=side, source=self.name, delta=delta, engaged=engaged, stamp=stamp)]
        if h.grip_ratio is not None and math.isfinite(h.grip_ratio):
            if track.closed and h.grip_ratio > p.grip_open:
                track.closed = False
            elif not track.closed and h.grip_ratio < p.grip_close:
                track.closed = True
            st.gripper[side] = 0.0 if track.closed else 1.0
            out.append(GripperCommand(side=side, opening=st.gripper[side], source=self.name, stamp=stamp))
        return out

    def _torso(self, f: BodyState, stamp: float) -> Optional[TorsoCommand]:
        ref = self._ref
        if ref is None or ref.hip_ankle is None or f.hip_ankle is None:
            return None  # no command: the channel holds the torso
        p = self.p
        change = dead_zone(f.hip_ankle - ref.hip_ankle, p.torso_dead_zone_m, p.torso_gain, 0.5)
        try:
            if self._torso_ref is not None:
                height = self._torso_ref + change
                self.status.torso = height
                return TorsoCommand(source=self.name, height=height, stamp=stamp)
            delta = change - self._torso_target
            self._torso_target = change
            self.status.torso = change
            return TorsoCommand(source=self.name, delta=delta, stamp=stamp)
        except InvalidCommand as exc:
            log.error("%s: torso command rejected (%s): holding", self.name, exc)
            return None
