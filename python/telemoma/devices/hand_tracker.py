"""One hand-held 6-DoF tracker (a VR controller, a phone) driving one arm: deadman, re-anchoring,
gains, glitch rejection, and the "which way is forward" alignment of the tracking space.

Tracking space: +y up, -z forward, +x right, metres (OpenVR, WebXR, ARKit, ARCore). The arm base
frame is x forward, y left, z up = vr (-z, -x, +y), after removing the operator's heading.
(Not to be confused with robots/arm.ArmTracker, the robot side's tracking IK of one arm.)
"""

import logging
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from ..channel.schema import MAX_DELTA_M, ArmCommand
from ..frames import matrix_from_quat, norm3, quat_conjugate, quat_multiply, rotate, rotvec_from_quat
from .vr_params import ArmMappingParams

# Robot arm base frame (x forward, y left, z up) from the VR tracking space (x right, y up, -z forward).
VR_TO_ROBOT = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
# Keep every emitted delta clearly inside the schema's sanity bound.
_DELTA_SAFETY_M = 0.9 * MAX_DELTA_M

Pose = Tuple[np.ndarray, np.ndarray]  # position (3,), unit quaternion x, y, z, w


def _rot_y(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def heading_of(quat: np.ndarray) -> Optional[float]:
    """Yaw about +y of where a tracked device points (-z; +y when held flat), or None if vertical."""
    m = matrix_from_quat(quat)
    for axis in (-m[:, 2], m[:, 1]):
        if math.hypot(axis[0], axis[2]) > 0.3:
            return math.atan2(-axis[0], -axis[2])
    return None


class AxisAlignment:
    """Which way is "forward" in the VR space: the operator's heading when it was last reset."""

    def __init__(self) -> None:
        self.yaw = 0.0
        self.to_robot = VR_TO_ROBOT.copy()

    def reset(self, yaw: float) -> None:
        self.yaw = float(math.atan2(math.sin(yaw), math.cos(yaw)))
        # v_robot = VR_TO_ROBOT @ Ry(yaw)^T @ v_vr: the heading direction becomes robot +x.
        # (column by column with frames.rotate: fixed-order floats, the same bits on every CPU)
        self.to_robot = np.column_stack([rotate(VR_TO_ROBOT, row) for row in _rot_y(self.yaw)])


def finite_pose(pos: Sequence[float], quat: Sequence[float]) -> Optional[Pose]:
    """(position, unit quaternion), or None for a lost/garbage reading (NaN, zero quaternion)."""
    p = np.asarray(pos, dtype=np.float64)
    q = np.asarray(quat, dtype=np.float64)
    if p.shape != (3,) or q.shape != (4,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        return None
    qx, qy, qz, qw = q.tolist()
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)  # floats, not BLAS: the same on every CPU
    if n < 0.5 or n > 1.5 or float(np.max(np.abs(p))) > 100.0:
        return None
    return p, q / n


class HandTracker:
    """One hand-held tracker driving one arm with deadman, re-anchoring and gains."""

    def __init__(self, side: str, source: str, params: ArmMappingParams, log: logging.Logger) -> None:
        self.side = side
        self.source = source
        self.p = params
        self.log = log
        self.prev: Optional[Pose] = None  # the pose the last emitted delta ended at
        self.prev_stamp = -math.inf
        self.engaged = False
        self.lost = False
        self.glitches = 0

    def _cmd(self, engaged: bool, delta: Optional[np.ndarray], stamp: float) -> ArmCommand:
        return ArmCommand(side=self.side, source=self.source, delta=np.zeros(6) if delta is None else delta,
                          engaged=engaged, stamp=stamp)

    def disengage(self, stamp: float, reason: str = "") -> ArmCommand:
        if self.engaged and reason:
            self.log.warning("%s arm disengaged: %s", self.side, reason)
        self.engaged = False
        self.prev = None
        return self._cmd(False, None, stamp)

    def update(self, pose: Optional[Pose], want_engaged: bool, stamp: float, align: AxisAlignment,
               translate: bool = True) -> ArmCommand:
        """One tracker reading -> the arm's command. `pose` None = tracking lost."""
        if pose is None:
            if not self.lost:
                self.log.warning("%s tracker lost tracking (no valid pose): %s arm disengaged until it is "
                                 "tracked again", self.side, self.side)
                self.lost = True
            return self.disengage(stamp)
        if self.lost:
            self.log.info("%s tracker is tracked again; hold the grip to move the %s arm", self.side, self.side)
            self.lost = False
        if not want_engaged:
            return self.disengage(stamp)
        pos, quat = pose
        gap = stamp - self.prev_stamp > self.p.pose_timeout
        self.prev_stamp = stamp
        if not self.engaged or self.prev is None or gap:
            # (re-)anchor: this reading is the new reference, it carries no motion
            self.engaged, self.prev = True, (pos, quat)
            return self._cmd(True, None, stamp)
        ppos, pquat = self.prev
        dp_vr = (pos - ppos) if translate else np.zeros(3)
        dq = quat_multiply(quat, quat_conjugate(pquat))
        dr_vr = rotvec_from_quat(dq)
        dp = self.p.gain * rotate(align.to_robot, dp_vr)
        dr = self.p.rot_gain * rotate(align.to_robot, dr_vr)
        self.prev = (pos, quat)
        if (norm3(dp_vr) > self.p.max_jump_m or norm3(dr_vr) > self.p.max_jump_rad
                or norm3(dp) > _DELTA_SAFETY_M or norm3(dr) > math.pi):
            self.glitches += 1
            if self.glitches == 1 or self.glitches % 100 == 0:
                self.log.warning("%s tracker jumped %.3f m / %.2f rad in one frame (tracking glitch, %d so "
                                 "far): re-anchored, the arm does not follow the jump", self.side,
                                 norm3(dp_vr), norm3(dr_vr), self.glitches)
            return self._cmd(True, None, stamp)
        return self._cmd(True, np.concatenate([dp, dr]), stamp)
