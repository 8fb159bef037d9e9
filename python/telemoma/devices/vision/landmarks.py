"""MediaPipe landmark names and the per-frame keypoint set the rest of the pipeline works on.

Names and indices follow MediaPipe's pose (33) and hand (21) models. "left"/"right" are the
operator's own sides (MediaPipe labels the subject's anatomy on an un-mirrored image).
"""

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np

POSE_NAMES: Tuple[str, ...] = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip", "right_hip",
    "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel", "right_heel",
    "left_foot_index", "right_foot_index",
)
HAND_NAMES: Tuple[str, ...] = (
    "wrist", "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip", "index_finger_mcp",
    "index_finger_pip", "index_finger_dip", "index_finger_tip", "middle_finger_mcp",
    "middle_finger_pip", "middle_finger_dip", "middle_finger_tip", "ring_finger_mcp",
    "ring_finger_pip", "ring_finger_dip", "ring_finger_tip", "pinky_mcp", "pinky_pip", "pinky_dip",
    "pinky_tip",
)
N_POSE = len(POSE_NAMES)
N_HAND = len(HAND_NAMES)
POSE = {n: i for i, n in enumerate(POSE_NAMES)}
HAND = {n: i for i, n in enumerate(HAND_NAMES)}
# The points whose mean is the palm centre (rigid part of the hand).
PALM = (HAND["wrist"], HAND["index_finger_mcp"], HAND["middle_finger_mcp"], HAND["ring_finger_mcp"],
        HAND["pinky_mcp"])
# What `telemoma vision --json` reports (the landmarks the mapping uses).
REPORTED = ("nose", "left_shoulder", "right_shoulder", "left_wrist", "right_wrist", "left_hip",
            "right_hip", "left_ankle", "right_ankle")

POSE_EDGES: Tuple[Tuple[int, int], ...] = tuple(
    (POSE[a], POSE[b]) for a, b in (
        ("left_shoulder", "right_shoulder"), ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
        ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"), ("left_shoulder", "left_hip"),
        ("right_shoulder", "right_hip"), ("left_hip", "right_hip"), ("left_hip", "left_knee"),
        ("left_knee", "left_ankle"), ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
        ("nose", "left_eye"), ("nose", "right_eye"),
    )
)
HAND_EDGES: Tuple[Tuple[int, int], ...] = (
    (0, 1), (1, 2), (2, 3), (3, 4), (0, 5), (5, 6), (6, 7), (7, 8), (5, 9), (9, 10), (10, 11), (11, 12),
    (9, 13), (13, 14), (14, 15), (15, 16), (13, 17), (0, 17), (17, 18), (18, 19), (19, 20),
)


@dataclass
class HandPoints:
    """One tracked hand: normalised image coordinates (+ MediaPipe's relative depth) and 3-D points."""

    uvz: np.ndarray  # (21, 3): x, y normalised to the image, z relative to the wrist (image-width units)
    xyz: Optional[np.ndarray] = None  # (21, 3) m in the camera frame; None when depth is unknown


@dataclass
class Keypoints:
    """One camera frame's tracking result. Unknown 3-D values are NaN; visibility is in [0, 1]."""

    pose_uv: Optional[np.ndarray] = None  # (33, 2) normalised image coordinates; None: no person
    pose_vis: np.ndarray = field(default_factory=lambda: np.zeros(N_POSE))
    pose_xyz: np.ndarray = field(default_factory=lambda: np.full((N_POSE, 3), np.nan))  # m, camera frame
    hands: Dict[str, HandPoints] = field(default_factory=dict)  # "left"/"right" -> tracked hand
    width: int = 0
    height: int = 0

    @property
    def person(self) -> bool:
        return self.pose_uv is not None or bool(np.any(np.isfinite(self.pose_xyz)))

    def point(self, name: str, min_visibility: float = 0.0) -> Optional[np.ndarray]:
        """The 3-D point of a pose landmark, or None if it is unknown or not visible enough."""
        i = POSE[name]
        p = self.pose_xyz[i]
        if not np.all(np.isfinite(p)) or self.pose_vis[i] < min_visibility:
            return None
        return p
