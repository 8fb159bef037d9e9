"""One camera frame -> 3-D keypoints: MediaPipe holistic on the colour image, then depth lifting."""

from typing import Optional

from .camera import Frame
from .depth import DepthParams, lift
from .landmarks import Keypoints
from .tracker import HolisticTracker


class FramePipeline:
    def __init__(self, tracker: HolisticTracker, depth: Optional[DepthParams] = None) -> None:
        self.tracker = tracker
        self.depth = depth or DepthParams()

    def process(self, frame: Frame) -> Keypoints:
        kp = self.tracker.process(frame.rgb)
        return lift(kp, frame.depth_m, frame.intrinsics, self.depth)

    def close(self) -> None:
        self.tracker.close()
