"""Body + hand landmarks from an RGB image with MediaPipe holistic (legacy `solutions` API, 0.10.21)."""

import logging
import os
from typing import Any, Optional

import numpy as np

from telemoma.errors import TelemomaError

from .landmarks import N_HAND, N_POSE, HandPoints, Keypoints

log = logging.getLogger("telemoma.vision.tracker")


class TrackerError(TelemomaError, RuntimeError):
    """MediaPipe is missing or cannot run."""


def _load_holistic() -> Any:
    try:
        import mediapipe as mp

        return mp.solutions.holistic
    except (ImportError, AttributeError) as exc:
        raise TrackerError(f"MediaPipe holistic is not available ({exc}); install mediapipe==0.10.21 with "
                           "`.venv/bin/pip install --no-deps mediapipe==0.10.21` (requirements-nodeps.txt)") from exc


# Only the "full" pose model ships inside the mediapipe wheel; MediaPipe downloads the others on first
# use, which a robot PC without internet cannot do (it would fail deep inside MediaPipe).
_POSE_MODELS = {0: "pose_landmark_lite.tflite", 1: "pose_landmark_full.tflite", 2: "pose_landmark_heavy.tflite"}


def _check_pose_model(model_complexity: int) -> None:
    import mediapipe as mp

    path = os.path.join(os.path.dirname(mp.__file__), "modules", "pose_landmark", _POSE_MODELS[model_complexity])
    if not os.path.isfile(path):
        raise TrackerError(f"model_complexity {model_complexity} needs {path}, which is not in the mediapipe wheel "
                           "and would be downloaded from the internet; use model_complexity 1 (bundled), or "
                           "copy that model file there")


class HolisticTracker:
    """One MediaPipe holistic graph. `still=True` treats every image on its own (no temporal tracking)."""

    def __init__(self, still: bool = False, model_complexity: int = 1, min_detection: float = 0.5,
                 min_tracking: float = 0.5, mirrored: bool = False) -> None:
        if model_complexity not in (0, 1, 2):
            raise ValueError(f"model_complexity must be 0, 1 or 2, got {model_complexity!r}")
        holistic = _load_holistic()
        _check_pose_model(model_complexity)
        self.mirrored = mirrored  # a selfie-view image swaps the operator's sides
        self._graph = holistic.Holistic(static_image_mode=still, model_complexity=model_complexity,
                                        smooth_landmarks=True, min_detection_confidence=min_detection,
                                        min_tracking_confidence=min_tracking)

    def process(self, rgb: np.ndarray) -> Keypoints:
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"tracker needs an RGB uint8 image (H, W, 3), got {rgb.dtype} {rgb.shape}")
        res = self._graph.process(np.ascontiguousarray(rgb))
        return keypoints_from_result(res, rgb.shape[1], rgb.shape[0], self.mirrored)

    def close(self) -> None:
        if self._graph is not None:
            self._graph.close()
            self._graph = None  # type: ignore[assignment]

    def __enter__(self) -> "HolisticTracker":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _array(landmarks: Any, n: int) -> Optional[np.ndarray]:
    if landmarks is None:
        return None
    pts = landmarks.landmark
    if len(pts) != n:
        return None
    return np.array([[p.x, p.y, p.z, getattr(p, "visibility", 1.0)] for p in pts], dtype=np.float64)


def keypoints_from_result(res: Any, width: int, height: int, mirrored: bool = False) -> Keypoints:
    kp = Keypoints(width=width, height=height)
    pose = _array(res.pose_landmarks, N_POSE)
    if pose is not None:
        kp.pose_uv = pose[:, :2].copy()
        kp.pose_vis = np.clip(pose[:, 3], 0.0, 1.0)
    for side, attr in (("left", "left_hand_landmarks"), ("right", "right_hand_landmarks")):
        h = _array(getattr(res, attr, None), N_HAND)
        if h is not None:
            kp.hands[side] = HandPoints(uvz=h[:, :3].copy())
    if mirrored:
        from .landmarks import POSE_NAMES

        swap = [POSE_NAMES.index(n.replace("left", "#").replace("right", "left").replace("#", "right"))
                for n in POSE_NAMES]
        if kp.pose_uv is not None:
            kp.pose_uv, kp.pose_vis = kp.pose_uv[swap], kp.pose_vis[swap]
        kp.hands = {("right" if s == "left" else "left"): h for s, h in kp.hands.items()}
    return kp
