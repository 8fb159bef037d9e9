"""A V4L2/USB webcam (a laptop's camera) through OpenCV's VideoCapture, with a constant or configured
depth like the file source, so the vision interface can be tried without an RGB-D camera.

Specs: "webcam" (device 0), "webcam:N" (/dev/videoN) or "webcam:/dev/video2". camera_params:
width, height, fps (asked of the camera; it may pick the nearest mode), depth_m (a constant depth
plane, metres; without it only image coordinates are tracked) and hfov_deg (default 60, a typical
laptop camera).
"""

import logging
import os
import time
from typing import Any, Optional, Union

from ...channel.schema import now
from .camera import CameraError, CameraSource, Frame, Intrinsics
from .filesource import constant_depth

log = logging.getLogger("telemoma.vision.webcam")


def parse_device(arg: str) -> Union[int, str]:
    """"" -> 0, "2" -> 2, "/dev/video2" -> the path; anything else is a CameraError."""
    if arg == "":
        return 0
    if arg.isdigit():
        return int(arg)
    if arg.startswith("/dev/"):
        return arg
    raise CameraError(f"camera source 'webcam:{arg}': expected a device number (webcam:0) or a device path "
                      "(webcam:/dev/video0)")


class WebcamSource(CameraSource):
    def __init__(self, device: Union[int, str] = 0, width: int = 640, height: int = 480, fps: float = 30.0,
                 depth_m: Optional[float] = None, hfov_deg: float = 60.0) -> None:
        self.device = device
        self.width, self.height, self.fps = int(width), int(height), float(fps)
        if not (0 < self.width <= 4096 and 0 < self.height <= 4096):
            raise CameraError(f"webcam: width and height must be in 1..4096, got {width}x{height}")
        if not 1.0 <= self.fps <= 240.0:
            raise CameraError(f"webcam: fps must be in [1, 240], got {fps}")
        constant_depth(depth_m, 1, 1)  # validates the depth now, not at the first frame
        self.depth_m = depth_m
        self.hfov_deg = float(hfov_deg)
        self.description = f"webcam {device}"
        self._cap: Any = None
        self._intr: Optional[Intrinsics] = None
        self._depth: Any = None

    def _name(self) -> str:
        return f"camera source 'webcam:{self.device}'"

    def start(self) -> None:
        import cv2

        dev = self.device
        if isinstance(dev, str) and not os.path.exists(dev):
            raise CameraError(f"{self._name()}: {dev} does not exist (ls /dev/video*; is the camera plugged in?)")
        if isinstance(dev, int) and not os.path.exists(f"/dev/video{dev}"):
            raise CameraError(f"{self._name()}: no /dev/video{dev} (ls /dev/video*; is the camera plugged in, "
                              "and are you in the 'video' group?)")
        cap = cv2.VideoCapture(dev, cv2.CAP_V4L2)
        if not cap.isOpened():
            cap.release()
            raise CameraError(f"{self._name()}: OpenCV cannot open it (in use by another program, or no access: "
                              "check the 'video' group)")
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        cap.set(cv2.CAP_PROP_FPS, self.fps)
        ok, bgr = cap.read()
        if not ok or bgr is None:
            cap.release()
            raise CameraError(f"{self._name()}: opened but delivered no frame")
        h, w = bgr.shape[:2]
        self._intr = Intrinsics.from_fov(w, h, self.hfov_deg)
        self._depth = constant_depth(self.depth_m, w, h)
        self._cap = cap
        self.description = f"webcam {dev} ({w}x{h})"
        log.info("%s started", self.description)

    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        import cv2

        if self._cap is None or self._intr is None:
            raise CameraError(f"{self._name()}: read before start()")
        t0 = time.monotonic()
        ok, bgr = self._cap.read()  # V4L2 blocks until the next frame
        if not ok or bgr is None:
            if time.monotonic() - t0 > timeout:
                return None
            raise CameraError(f"{self._name()}: the camera stopped delivering frames (unplugged?)")
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        if rgb.shape[:2] != (self._intr.height, self._intr.width):
            self._intr = self._intr.scaled(rgb.shape[1], rgb.shape[0])
            self._depth = constant_depth(self.depth_m, rgb.shape[1], rgb.shape[0])
        depth = None if self._depth is None else self._depth.copy()
        return Frame(rgb, depth, self._intr, now(), "webcam_optical_frame")

    def stop(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None
