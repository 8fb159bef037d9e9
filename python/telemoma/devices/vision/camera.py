"""Camera frames and the camera-source interface; `open_source` picks a source from a spec string.

Specs: "realsense" or "realsense:SERIAL" (pyrealsense2), "webcam" or "webcam:N" / "webcam:/dev/videoN"
(a V4L2/USB webcam through OpenCV, constant depth), "ros:NAMESPACE" (sensor_msgs image topics, e.g.
ros:/camera), "bag:PATH" (a ROS 1 bag of those topics), "file:PATH" or a plain path (an image or a
video, with a constant depth for testing). Anything else is a CameraError listing these forms.
"""

import abc
import math
import os
from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np

from telemoma.errors import TelemomaError


class CameraError(TelemomaError, RuntimeError):
    """A camera that cannot be opened or read; the message names the source and what to check."""


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of the colour image (depth is aligned to it)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise CameraError(f"invalid camera intrinsics fx={self.fx} fy={self.fy} cx={self.cx} cy={self.cy}")
        if self.width <= 0 or self.height <= 0:
            raise CameraError(f"invalid image size {self.width}x{self.height}")

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float = 69.0) -> "Intrinsics":
        """Square pixels, centred principal point, horizontal field of view (RealSense D435 colour: 69 deg)."""
        if not 10.0 <= hfov_deg <= 170.0:
            raise CameraError(f"horizontal field of view must be in [10, 170] deg, got {hfov_deg}")
        f = 0.5 * width / math.tan(math.radians(hfov_deg) / 2)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)

    def scaled(self, width: int, height: int) -> "Intrinsics":
        sx, sy = width / self.width, height / self.height
        return Intrinsics(self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy, width, height)


@dataclass
class Frame:
    """One colour image with its aligned depth (metres; 0 or NaN = no reading)."""

    rgb: np.ndarray  # (H, W, 3) uint8, RGB order
    depth_m: Optional[np.ndarray]  # (H, W) float32 metres, or None when the source has no depth
    intrinsics: Intrinsics
    stamp: float  # capture time, monotonic s (channel clock)
    frame_id: str = "camera_color_optical_frame"


class CameraSource(abc.ABC):
    """A camera (or a recording of one). `read` blocks up to `timeout` for the next frame."""

    description = "camera"

    @abc.abstractmethod
    def start(self) -> None:
        """Open the camera; raise CameraError saying which source was tried and what to check."""

    @abc.abstractmethod
    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        """The next frame, or None if none arrived in time. Raises EOFError at the end of a recording."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Release the camera; safe to call twice."""


SCHEMES = ("realsense", "webcam", "ros", "bag", "file")
VALID_SOURCES = ("realsense[:SERIAL], webcam[:N or :/dev/videoN], ros:NAMESPACE, bag:PATH, file:PATH, "
                 "or the path of an image or video file")


def _looks_like_path(spec: str) -> bool:
    return os.path.exists(spec) or os.sep in spec or os.path.splitext(spec)[1] != ""


def open_source(spec: str, params: Optional[Mapping[str, Any]] = None) -> CameraSource:
    """A (not yet started) source for `spec`; see the module docstring for the forms."""
    params = dict(params or {})
    if not isinstance(spec, str) or not spec.strip():
        raise CameraError(f"camera source must be a non-empty string, got {spec!r}")
    kind, sep, arg = spec.partition(":")
    if kind not in SCHEMES and (sep or not _looks_like_path(spec)):
        raise CameraError(f"unknown camera source {spec!r}; valid: {VALID_SOURCES}")
    if kind == "webcam":
        from .webcam import WebcamSource, parse_device

        return WebcamSource(parse_device(arg), width=int(params.get("width", 640)),
                            height=int(params.get("height", 480)), fps=float(params.get("fps", 30.0)),
                            depth_m=params.get("depth_m"), hfov_deg=float(params.get("hfov_deg", 60.0)))
    if kind == "realsense":
        from .realsense import RealSenseSource

        return RealSenseSource(serial=arg or None, width=int(params.get("width", 640)),
                               height=int(params.get("height", 480)), fps=int(params.get("fps", 30)))
    if kind == "ros":
        from .rosimage import RosCameraSource

        return RosCameraSource(arg or "/camera", params)
    if kind == "bag":
        from .rosimage import BagCameraSource

        return BagCameraSource(arg, params)
    from .filesource import FileSource

    path = arg if kind == "file" else spec
    return FileSource(path, depth_m=params.get("depth_m"), hfov_deg=float(params.get("hfov_deg", 69.0)),
                      loop=bool(params.get("loop", False)), fps=float(params.get("fps", 30.0)))
