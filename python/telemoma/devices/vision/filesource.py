"""Recorded files as a camera: a video or a still image (repeated), with a constant depth for testing."""

import math
import os
import time
from typing import Any, Optional

import numpy as np

from ...channel.schema import now
from .camera import CameraError, CameraSource, Frame, Intrinsics

IMAGE_EXT = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def read_image(path: str) -> np.ndarray:
    """An RGB uint8 image from a file, or CameraError saying why it cannot be read."""
    import cv2

    if not os.path.isfile(path):
        raise CameraError(f"image {path!r} does not exist")
    bgr = cv2.imread(path, cv2.IMREAD_COLOR)
    if bgr is None:
        raise CameraError(f"cannot read {path!r} as an image (not an image file, or an unsupported format)")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def read_depth_png(path: str, scale: float = 0.001) -> np.ndarray:
    """A depth image file in metres: 16-bit PNG in mm (scale 0.001) or a float image in m."""
    import cv2

    if not os.path.isfile(path):
        raise CameraError(f"depth image {path!r} does not exist")
    d = cv2.imread(path, cv2.IMREAD_ANYDEPTH)
    if d is None or d.ndim != 2:
        raise CameraError(f"cannot read {path!r} as a single-channel depth image (16-bit PNG in mm)")
    if d.dtype == np.uint16:
        return d.astype(np.float32) * np.float32(scale)
    if d.dtype == np.float32:
        return d
    raise CameraError(f"depth image {path!r} has pixel type {d.dtype}; expected 16-bit mm or 32-bit float m")


def letterbox(rgb: np.ndarray, width: int = 640, height: int = 480) -> np.ndarray:
    """`rgb` scaled to fit width x height without distortion, centred on black (camera-sized test frames)."""
    import cv2

    h, w = rgb.shape[:2]
    s = min(width / w, height / h)
    nw, nh = max(1, int(round(w * s))), max(1, int(round(h * s)))
    out = np.zeros((height, width, 3), dtype=np.uint8)
    x0, y0 = (width - nw) // 2, (height - nh) // 2
    out[y0:y0 + nh, x0:x0 + nw] = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_AREA)
    return out


def constant_depth(depth_m: Optional[float], width: int, height: int) -> Optional[np.ndarray]:
    if depth_m is None:
        return None
    if isinstance(depth_m, bool) or not isinstance(depth_m, (int, float)) or not math.isfinite(depth_m) \
            or not 0.1 <= depth_m <= 20.0:
        raise CameraError(f"constant depth must be a number of metres in [0.1, 20], got {depth_m!r}")
    return np.full((height, width), float(depth_m), dtype=np.float32)


class FileSource(CameraSource):
    """A video (frames in order) or an image (the same frame repeated) at `fps`."""

    def __init__(self, path: str, depth_m: Optional[float] = None, hfov_deg: float = 69.0, loop: bool = False,
                 fps: float = 30.0) -> None:
        self.path = path
        self.depth_m = depth_m
        self.hfov_deg = hfov_deg
        self.loop = loop
        if not 0.1 <= fps <= 240:
            raise CameraError(f"file source fps must be in [0.1, 240], got {fps}")
        self.period = 1.0 / fps
        self.description = f"file {path!r}"
        self._image: Optional[np.ndarray] = None
        self._cap: Any = None
        self._depth: Optional[np.ndarray] = None
        self._intr: Optional[Intrinsics] = None
        self._next = 0.0

    def start(self) -> None:
        import cv2

        if not os.path.isfile(self.path):
            raise CameraError(f"camera source 'file:{self.path}': the file does not exist")
        if self.path.lower().endswith(IMAGE_EXT):
            self._image = read_image(self.path)
            h, w = self._image.shape[:2]
        else:
            cap = cv2.VideoCapture(self.path)
            if not cap.isOpened():
                raise CameraError(f"camera source 'file:{self.path}': OpenCV cannot open it as a video")
            w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
            self._cap = cap
        self._intr = Intrinsics.from_fov(w, h, self.hfov_deg)
        self._depth = constant_depth(self.depth_m, w, h)
        self._next = time.monotonic()

    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        import cv2

        if self._intr is None:
            raise CameraError("file source read before start()")
        delay = self._next - time.monotonic()
        if delay > timeout:
            time.sleep(timeout)
            return None
        if delay > 0:
            time.sleep(delay)
        self._next = max(self._next + self.period, time.monotonic() - self.period)
        if self._image is not None:
            rgb = self._image.copy()
        else:
            ok, bgr = self._cap.read()
            if not ok and self.loop:
                self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
                ok, bgr = self._cap.read()
            if not ok:
                raise EOFError(f"end of video {self.path!r}")
            rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        depth = None if self._depth is None else self._depth.copy()
        return Frame(rgb, depth, self._intr, now(), "camera_color_optical_frame")

    def stop(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None
