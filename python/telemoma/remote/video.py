"""Robot camera frames for the remote operator: the newest frame per camera, JPEG on demand.

A camera source (a ROS image topic, or a synthetic pattern) puts its newest RGB frame in a CameraHub
slot with its capture time; older frames are overwritten, never queued. Each connection asks for a
resolution, JPEG quality and frame rate (VideoRequest); with `adaptive`, the sender lowers quality
and then resolution while the link cannot take the frames (a frame is dropped, not queued, whenever
the connection's send buffer still holds an earlier one) and raises them again once it can.
"""

import threading
from dataclasses import dataclass, replace
from typing import Any, Dict, List, Optional, Set, Tuple

import numpy as np

from .protocol import ProtocolError, number, text


@dataclass
class RawFrame:
    rgb: np.ndarray  # (h, w, 3) uint8; for a depth camera (h, w) uint16 mm (depth.py)
    stamp: float  # capture time, the robot side's monotonic clock
    seq: int
    depth: bool = False


class CameraHub:
    """Newest frame per camera (any thread writes, senders read)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._frames: Dict[str, RawFrame] = {}
        self._declared: Set[str] = set()
        self._seq = 0

    def declare(self, name: str) -> None:
        """A camera that exists before its first frame arrives."""
        with self._lock:
            self._declared.add(name)

    def put(self, name: str, rgb: np.ndarray, stamp: float) -> None:
        with self._lock:
            self._seq += 1
            self._frames[name] = RawFrame(rgb, stamp, self._seq)

    def put_depth(self, name: str, depth_mm: np.ndarray, stamp: float) -> None:
        if depth_mm.ndim != 2 or depth_mm.dtype != np.uint16:
            raise ValueError("a depth frame is a 2-D uint16 array (mm)")
        with self._lock:
            self._seq += 1
            self._frames[name] = RawFrame(depth_mm, stamp, self._seq, depth=True)

    def latest(self, name: str) -> Optional[RawFrame]:
        with self._lock:
            return self._frames.get(name)

    @property
    def names(self) -> List[str]:
        with self._lock:
            return sorted(set(self._frames) | self._declared)


@dataclass(frozen=True)
class VideoRequest:
    camera: str
    width: int = 640
    height: int = 480
    quality: int = 70
    fps: float = 15.0
    adaptive: bool = True

    @classmethod
    def parse(cls, msg: Dict[str, Any]) -> "VideoRequest":
        allowed = {"type", "camera", "width", "height", "quality", "fps", "adaptive"}
        extra = set(msg) - allowed
        if extra:
            raise ProtocolError(f"video: unknown key(s) {sorted(extra)[:5]}")
        adaptive = msg.get("adaptive", True)
        if not isinstance(adaptive, bool):
            raise ProtocolError("video.adaptive: expected true or false")
        return cls(camera=text(msg, "camera", "video", 64),
                   width=int(number(msg, "width", "video", 16, 1920)) if "width" in msg else cls.width,
                   height=int(number(msg, "height", "video", 16, 1080)) if "height" in msg else cls.height,
                   quality=int(number(msg, "quality", "video", 10, 95)) if "quality" in msg else cls.quality,
                   fps=number(msg, "fps", "video", 0.0, 30.0) if "fps" in msg else cls.fps, adaptive=adaptive)


class Adapter:
    """Quality, then resolution, down while frames are dropped; back up after a clean stretch."""

    MIN_QUALITY = 25
    MIN_SCALE = 0.25

    def __init__(self, req: VideoRequest) -> None:
        self.req = req
        self.lossless = False  # a depth stream: only the resolution can go down
        self.quality = req.quality
        self.scale = 1.0
        self.clean = 0
        self.dropped = 0
        self.sent = 0

    def on_drop(self) -> None:
        self.dropped += 1
        self.clean = 0
        if not self.req.adaptive:
            return
        if self.quality > self.MIN_QUALITY and not self.lossless:
            self.quality = max(self.MIN_QUALITY, self.quality - 10)
        else:
            self.scale = max(self.MIN_SCALE, self.scale * 0.75)

    def on_sent(self) -> None:
        self.sent += 1
        self.clean += 1
        if self.req.adaptive and self.clean >= max(5, int(2 * self.req.fps)):  # ~2 s without a drop
            self.clean = 0
            if self.scale < 1.0:
                self.scale = min(1.0, self.scale / 0.75)
            elif self.quality < self.req.quality:
                self.quality = min(self.req.quality, self.quality + 5)

    def size(self) -> Tuple[int, int]:
        return max(16, int(self.req.width * self.scale)), max(16, int(self.req.height * self.scale))

    def with_request(self, req: VideoRequest) -> "Adapter":
        a = Adapter(req)
        a.dropped, a.sent = self.dropped, self.sent
        return a


def encode_jpeg(rgb: np.ndarray, width: int, height: int, quality: int) -> bytes:
    import cv2

    img = rgb
    if img.shape[1] != width or img.shape[0] != height:
        interp = cv2.INTER_AREA if width < img.shape[1] else cv2.INTER_LINEAR
        img = cv2.resize(img, (width, height), interpolation=interp)
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(img[..., ::-1]), [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def decode_jpeg(data: bytes) -> Optional[np.ndarray]:
    import cv2

    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return None if img is None else img[..., ::-1]


def default_request(camera: str, **kw: Any) -> VideoRequest:
    return replace(VideoRequest(camera), **kw)
