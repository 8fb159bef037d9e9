"""A synthetic operator: exact keypoints for a body pose given in the operator frame (body.py).

For tests with known answers, recorded-stream generation and benchmarks: the operator stands
`distance` m in front of a camera mounted `camera_height` m above the floor, and the caller moves
the hips (forward/left/yaw), crouches, and places each palm (relative to the hips, in the hip frame)
with an orientation and a thumb-index pinch distance.
"""

import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence

import numpy as np

from ...frames import matrix_from_quat
from .body import R_OP_CAM
from .camera import Intrinsics
from .landmarks import HAND, N_HAND, N_POSE, POSE, HandPoints, Keypoints
from .mapping import rot_z

# Hand points in the palm frame (x along the fingers, y from pinky to index knuckle), metres.
_HAND_LOCAL = np.zeros((N_HAND, 3))
for _name, _xyz in {
    "wrist": (0, 0, 0), "thumb_cmc": (0.02, 0.03, -0.01), "thumb_mcp": (0.04, 0.05, -0.02),
    "thumb_ip": (0.07, 0.06, -0.03), "index_finger_mcp": (0.09, 0.03, 0), "index_finger_pip": (0.12, 0.03, 0),
    "index_finger_dip": (0.145, 0.03, 0), "index_finger_tip": (0.17, 0.03, 0), "middle_finger_mcp": (0.09, 0, 0),
    "middle_finger_pip": (0.125, 0, 0), "middle_finger_dip": (0.15, 0, 0), "middle_finger_tip": (0.175, 0, 0),
    "ring_finger_mcp": (0.085, -0.02, 0), "ring_finger_pip": (0.115, -0.02, 0), "ring_finger_dip": (0.14, -0.02, 0),
    "ring_finger_tip": (0.16, -0.02, 0), "pinky_mcp": (0.08, -0.04, 0), "pinky_pip": (0.1, -0.04, 0),
    "pinky_dip": (0.115, -0.04, 0), "pinky_tip": (0.13, -0.04, 0),
}.items():
    _HAND_LOCAL[HAND[_name]] = _xyz
PALM_CENTRE_LOCAL = _HAND_LOCAL[[0, 5, 9, 13, 17]].mean(axis=0)
PALM_LENGTH = 0.09


@dataclass
class HandPose:
    position: Sequence[float] = (0.3, 0.2, 0.3)  # palm centre in the hip frame, m
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0)  # palm frame in the hip frame
    pinch_m: float = 0.08  # thumb tip to index tip


@dataclass
class OperatorPose:
    forward: float = 0.0  # hip centre offset from the start position, operator frame, m
    left: float = 0.0
    yaw: float = 0.0  # rad, + = turned left
    crouch: float = 0.0  # m the hips are lowered
    hands: Dict[str, Optional[HandPose]] = field(default_factory=lambda: {
        "left": HandPose((0.3, 0.2, 0.3)), "right": HandPose((0.3, -0.2, 0.3))})
    hands_up: bool = False  # both wrists above the head (the re-take gesture)


@dataclass(frozen=True)
class Scene:
    distance: float = 2.5  # camera to operator, m
    camera_height: float = 1.0
    hip_height: float = 0.9
    intrinsics: Intrinsics = Intrinsics.from_fov(640, 480)

    def hand_points(self, hips_op: np.ndarray, yaw: float, hand: HandPose) -> np.ndarray:
        """21 hand points in the operator frame."""
        rh = rot_z(yaw)
        rp = matrix_from_quat(hand.orientation)
        palm = hips_op + rh @ np.asarray(hand.position, dtype=float)
        local = _HAND_LOCAL - PALM_CENTRE_LOCAL
        pts = local.copy()
        # the thumb tip sits pinch_m from the index tip, towards the palm side
        pts[HAND["thumb_tip"]] = local[HAND["index_finger_tip"]] + (0.0, 0.0, -hand.pinch_m)
        return palm + pts @ (rh @ rp).T

    def keypoints(self, pose: OperatorPose) -> Keypoints:
        """The operator's exact keypoints (camera frame) with image coordinates."""
        hips = np.array([-self.distance + pose.forward, pose.left, self.hip_height - self.camera_height - pose.crouch])
        ry = rot_z(pose.yaw)
        floor = -self.camera_height
        op = np.full((N_POSE, 3), np.nan)

        def put(name: str, local: Sequence[float], z_abs: Optional[float] = None) -> None:
            p = hips + ry @ np.asarray(local, dtype=float)
            if z_abs is not None:
                p[2] = z_abs
            op[POSE[name]] = p

        for s, y in (("left", 1.0), ("right", -1.0)):
            put(f"{s}_hip", (0, 0.1 * y, 0))
            put(f"{s}_shoulder", (0, 0.19 * y, 0.5))
            put(f"{s}_knee", (0.05 + pose.crouch * 0.5, 0.11 * y, 0), z_abs=floor + 0.45)
            put(f"{s}_ankle", (0, 0.11 * y, 0), z_abs=floor + 0.08)
            put(f"{s}_heel", (-0.05, 0.11 * y, 0), z_abs=floor + 0.05)
            put(f"{s}_foot_index", (0.15, 0.11 * y, 0), z_abs=floor + 0.02)
            put(f"{s}_ear", (0.0, 0.07 * y, 0.7))
            put(f"{s}_eye", (0.08, 0.03 * y, 0.73))
            put(f"{s}_eye_inner", (0.09, 0.015 * y, 0.73))
            put(f"{s}_eye_outer", (0.07, 0.045 * y, 0.73))
            put(f"mouth_{s}", (0.09, 0.025 * y, 0.64))
        put("nose", (0.11, 0, 0.69))
        kp = Keypoints(width=self.intrinsics.width, height=self.intrinsics.height)
        for s in ("left", "right"):
            hand = pose.hands.get(s)
            y = 1.0 if s == "left" else -1.0
            if pose.hands_up:
                wrist = hips + ry @ np.array([0.1, 0.25 * y, 1.0])
            elif hand is not None:
                hp = self.hand_points(hips, pose.yaw, hand)
                wrist = hp[HAND["wrist"]]
                kp.hands[s] = HandPoints(uvz=np.zeros((N_HAND, 3)), xyz=hp @ R_OP_CAM)
            else:
                wrist = hips + ry @ np.array([0.0, 0.22 * y, 0.0])  # arm hanging
            op[POSE[f"{s}_wrist"]] = wrist
            op[POSE[f"{s}_elbow"]] = (wrist + op[POSE[f"{s}_shoulder"]]) / 2
            for f in ("pinky", "index", "thumb"):
                op[POSE[f"{s}_{f}"]] = wrist + ry @ np.array([0.05, 0, 0])
        cam = op @ R_OP_CAM  # row-vector form of R_OP_CAM.T @ p
        kp.pose_xyz = cam
        kp.pose_vis = np.full(N_POSE, 0.99)
        kp.pose_uv = self.project(cam)
        for h in kp.hands.values():
            assert h.xyz is not None
            uv = self.project(h.xyz)
            rel = (h.xyz[:, 2] - h.xyz[0, 2]) * self.intrinsics.fx / (self.intrinsics.width * h.xyz[0, 2])
            h.uvz = np.column_stack([uv, rel])
        return kp

    def project(self, cam: np.ndarray) -> np.ndarray:
        k = self.intrinsics
        u = (k.fx * cam[:, 0] / cam[:, 2] + k.cx) / k.width
        v = (k.fy * cam[:, 1] / cam[:, 2] + k.cy) / k.height
        return np.column_stack([u, v])

    def depth_image(self, kp: Keypoints, background_m: float = 4.0) -> np.ndarray:
        """A depth image with the body's depth in a disc around each keypoint (nearest wins), background elsewhere."""
        import cv2

        k = self.intrinsics
        d = np.full((k.height, k.width), background_m, dtype=np.float32)
        pts = [(kp.pose_uv, kp.pose_xyz)] + [(h.uvz[:, :2], h.xyz) for h in kp.hands.values()]
        for uv, xyz in pts:
            if uv is None or xyz is None:
                continue
            for (u, v), p in zip(uv, xyz):
                if np.all(np.isfinite(p)) and 0 <= u < 1 and 0 <= v < 1:
                    disc = np.full_like(d, np.inf)
                    cv2.circle(disc, (int(u * k.width), int(v * k.height)), 6, float(p[2]), -1)
                    np.minimum(d, disc, out=d)
        return d


def still_noise(kp: Keypoints, rng: np.random.Generator, sigma_m: float) -> Keypoints:
    """A copy with Gaussian noise on every 3-D point (tracking jitter)."""
    out = Keypoints(kp.pose_uv, kp.pose_vis.copy(), kp.pose_xyz + rng.normal(0, sigma_m, kp.pose_xyz.shape),
                    {s: HandPoints(h.uvz.copy(), None if h.xyz is None else h.xyz + rng.normal(0, sigma_m, h.xyz.shape))
                     for s, h in kp.hands.items()}, kp.width, kp.height)
    return out


def angle_axis_quat(axis: Sequence[float], angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return np.concatenate([a * math.sin(angle / 2), [math.cos(angle / 2)]])
