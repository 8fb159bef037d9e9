"""Body quantities the mapping needs, from one frame's 3-D keypoints.

Operator frame: the camera optical frame (x right, y down, z forward) turned so that, for an
operator facing the camera, x points from the operator towards the camera (the operator's forward),
y to the operator's left and z up — the same axes as a robot's base_footprint (REP-103). An operator
facing the camera therefore drives the robot as if standing where the robot stands, facing the same
way: step towards the camera = drive forward, raise the right hand = raise the right arm.
"""

import math
from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from ...frames import dot3, norm3, quat_from_matrix, rotate, rotate_rows
from .landmarks import HAND, PALM, Keypoints

# Rows: operator x (= -camera z), y (= camera x), z (= -camera y).
R_OP_CAM = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])

MIN_PALM_M, MAX_PALM_M = 0.03, 0.2  # wrist to middle knuckle: outside this the hand is a misdetection


@dataclass
class HandState:
    tracked: bool = False
    position: Optional[np.ndarray] = None  # palm centre, operator frame (m)
    orientation: Optional[np.ndarray] = None  # palm orientation, operator frame, quaternion x, y, z, w
    pinch_m: Optional[float] = None  # thumb tip to index tip
    grip_ratio: Optional[float] = None  # pinch / palm length: scale-free openness of the pinch


@dataclass
class BodyState:
    hip_center_cam: Optional[np.ndarray] = None  # m, camera frame
    hip_center: Optional[np.ndarray] = None  # m, operator frame
    hip_yaw: Optional[float] = None  # rad, operator frame; 0 = facing the camera, + = turned left
    hip_ankle: Optional[float] = None  # m, hip centre to ankle centre
    hands: Dict[str, HandState] = field(default_factory=lambda: {"left": HandState(), "right": HandState()})

    @property
    def hips_valid(self) -> bool:
        return self.hip_center is not None and self.hip_yaw is not None


def _unit(v: np.ndarray) -> Optional[np.ndarray]:
    n = norm3(v)
    return v / n if n > 1e-6 and math.isfinite(n) else None


def palm_frame(pts_op: np.ndarray) -> Optional[np.ndarray]:
    """Rotation matrix of the palm: x along the fingers, y across the knuckles (pinky -> index), z = x cross y."""
    x = _unit(pts_op[HAND["middle_finger_mcp"]] - pts_op[HAND["wrist"]])
    a = pts_op[HAND["index_finger_mcp"]] - pts_op[HAND["pinky_mcp"]]
    if x is None:
        return None
    y = _unit(a - dot3(a, x) * x)
    if y is None:
        return None
    return np.column_stack([x, y, np.cross(x, y)])


def hand_state(xyz_cam: Optional[np.ndarray]) -> HandState:
    if xyz_cam is None or not np.all(np.isfinite(xyz_cam)):
        return HandState()
    pts = rotate_rows(xyz_cam, R_OP_CAM)  # (not BLAS: the same bits on every CPU, see frames)
    palm_len = norm3(pts[HAND["middle_finger_mcp"]] - pts[HAND["wrist"]])
    if not MIN_PALM_M <= palm_len <= MAX_PALM_M:
        return HandState()
    rot = palm_frame(pts)
    if rot is None:
        return HandState()
    pinch = norm3(pts[HAND["thumb_tip"]] - pts[HAND["index_finger_tip"]])
    return HandState(True, pts[list(PALM)].mean(axis=0), quat_from_matrix(rot), pinch, pinch / palm_len)


def body_state(kp: Keypoints, min_visibility: float = 0.5) -> BodyState:
    """Body quantities; any that cannot be measured this frame stay None."""
    b = BodyState()
    lh, rh = kp.point("left_hip", min_visibility), kp.point("right_hip", min_visibility)
    if lh is not None and rh is not None:
        b.hip_center_cam = (lh + rh) / 2.0
        b.hip_center = rotate(R_OP_CAM, b.hip_center_cam)
        v = rotate(R_OP_CAM, lh - rh)  # right hip -> left hip: +y when facing the camera
        if math.hypot(v[0], v[1]) > 0.05:  # hips closer than 5 cm in the ground plane: yaw is undefined
            b.hip_yaw = math.atan2(-v[0], v[1])
        ankles = [p for p in (kp.point("left_ankle", min_visibility), kp.point("right_ankle", min_visibility))
                  if p is not None]
        if ankles:
            b.hip_ankle = norm3(b.hip_center_cam - np.mean(ankles, axis=0))
    for side in ("left", "right"):
        hand = kp.hands.get(side)
        b.hands[side] = hand_state(None if hand is None else hand.xyz)
    return b
