"""The operator's view: the camera image with the skeleton, the hands and the engagement state."""

from typing import Dict, Optional

import numpy as np

from .landmarks import HAND_EDGES, POSE_EDGES, Keypoints
from .mapping import MapperStatus

_GREEN, _GREY, _YELLOW, _RED, _WHITE = (60, 220, 60), (150, 150, 150), (240, 200, 0), (230, 40, 40), (255, 255, 255)


def draw_overlay(rgb: np.ndarray, kp: Optional[Keypoints], status: Optional[MapperStatus] = None,
                 min_visibility: float = 0.5) -> np.ndarray:
    """A copy of `rgb` (RGB uint8) with the tracking result and the mapper's state drawn on it."""
    import cv2

    img = np.ascontiguousarray(rgb.copy())
    h, w = img.shape[:2]
    engaged: Dict[str, bool] = status.engaged if status is not None else {}
    if kp is not None and kp.pose_uv is not None:
        px = np.nan_to_num(kp.pose_uv * (w, h), nan=-1.0).astype(int)
        for a, b in POSE_EDGES:
            if kp.pose_vis[a] >= min_visibility and kp.pose_vis[b] >= min_visibility:
                cv2.line(img, tuple(px[a]), tuple(px[b]), _WHITE, 2, cv2.LINE_AA)
        for i, p in enumerate(px):
            if kp.pose_vis[i] >= min_visibility:
                cv2.circle(img, tuple(p), 3, _YELLOW, -1, cv2.LINE_AA)
        for side, hand in kp.hands.items():
            col = _GREEN if engaged.get(side) else _GREY
            hp = np.nan_to_num(hand.uvz[:, :2] * (w, h), nan=-1.0).astype(int)
            for a, b in HAND_EDGES:
                cv2.line(img, tuple(hp[a]), tuple(hp[b]), col, 2, cv2.LINE_AA)
    lines = []
    if kp is None or not kp.person:
        lines.append(("no person", _RED))
    if status is not None:
        if status.reference == "ready":
            lines.append(("reference ok (both hands up 1 s: re-take)", _GREEN))
        elif status.reference == "countdown":
            lines.append((f"stand still: reference in {status.remaining_s:.1f} s", _YELLOW))
        else:
            lines.append(("step in, face the camera, hips and feet visible", _YELLOW))
        for side in ("left", "right"):
            on = status.engaged.get(side, False)
            grip = "open" if status.gripper.get(side, 1.0) > 0.5 else "closed"
            lines.append((f"{side} arm: {'ENGAGED' if on else 'released'}  gripper {grip}", _GREEN if on else _GREY))
        vx, vy, wz = status.base
        lines.append((f"base vx {vx:+.2f} vy {vy:+.2f} wz {wz:+.2f}", _WHITE))
    for i, (text, col) in enumerate(lines):
        y = 22 + 22 * i
        cv2.putText(img, text, (10, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 4, cv2.LINE_AA)
        cv2.putText(img, text, (10, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, col, 1, cv2.LINE_AA)
    return img


def image_msg(rgb: np.ndarray, stamp_s: float, frame_id: str) -> object:
    """RGB uint8 array -> sensor_msgs/Image (rgb8)."""
    import rospy
    from sensor_msgs.msg import Image

    msg = Image()
    msg.header.stamp = rospy.Time.from_sec(stamp_s)
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(rgb.shape[0]), int(rgb.shape[1])
    msg.encoding, msg.is_bigendian, msg.step = "rgb8", 0, int(rgb.shape[1] * 3)
    msg.data = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
    return msg
