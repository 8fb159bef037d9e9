"""Intel RealSense colour + depth (aligned to colour) through pyrealsense2."""

import logging
from typing import Any, Optional

import numpy as np

from ...channel.schema import now
from .camera import CameraError, CameraSource, Frame, Intrinsics

log = logging.getLogger("telemoma.vision.realsense")


def realsense_devices() -> int:
    """Number of connected RealSense devices (0 when the library is missing)."""
    try:
        import pyrealsense2 as rs
    except ImportError:
        return 0
    return len(rs.context().query_devices())


class RealSenseSource(CameraSource):
    def __init__(self, serial: Optional[str] = None, width: int = 640, height: int = 480, fps: int = 30) -> None:
        self.serial = serial
        self.width, self.height, self.fps = width, height, fps
        self.description = f"RealSense{' ' + serial if serial else ''} ({width}x{height}@{fps})"
        self._pipe: Any = None
        self._align: Any = None
        self._scale = 0.001
        self._intr: Optional[Intrinsics] = None

    def start(self) -> None:
        try:
            import pyrealsense2 as rs
        except ImportError as exc:
            raise CameraError(f"camera source 'realsense': pyrealsense2 is not importable ({exc}); "
                              "install it with `.venv/bin/pip install pyrealsense2`") from exc
        n = len(rs.context().query_devices())
        if n == 0:
            raise CameraError("camera source 'realsense': no RealSense camera found; check the USB 3 cable, "
                              "that Debian's libusb-1.0-0 is installed and that udev rules allow access "
                              "(`rs-enumerate-devices`)")
        cfg = rs.config()
        if self.serial:
            cfg.enable_device(self.serial)
        cfg.enable_stream(rs.stream.color, self.width, self.height, rs.format.rgb8, self.fps)
        cfg.enable_stream(rs.stream.depth, self.width, self.height, rs.format.z16, self.fps)
        pipe = rs.pipeline()
        try:
            profile = pipe.start(cfg)
        except RuntimeError as exc:
            raise CameraError(f"camera source 'realsense{':' + self.serial if self.serial else ''}': "
                              f"cannot start {self.width}x{self.height}@{self.fps} colour+depth: {exc}") from exc
        self._scale = profile.get_device().first_depth_sensor().get_depth_scale()
        vp = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        self._intr = Intrinsics(vp.fx, vp.fy, vp.ppx, vp.ppy, vp.width, vp.height)
        self._align = rs.align(rs.stream.color)
        self._pipe = pipe
        log.info("%s started (depth scale %.5f m)", self.description, self._scale)

    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        if self._pipe is None or self._intr is None:
            raise CameraError("RealSense source read before start()")
        ok, frames = self._pipe.try_wait_for_frames(int(timeout * 1000))
        if not ok:
            return None
        frames = self._align.process(frames)
        color, depth = frames.get_color_frame(), frames.get_depth_frame()
        if not color or not depth:
            return None
        rgb = np.asanyarray(color.get_data()).copy()
        d = np.asanyarray(depth.get_data()).astype(np.float32) * self._scale
        return Frame(rgb, d, self._intr, now(), "camera_color_optical_frame")

    def stop(self) -> None:
        if self._pipe is not None:
            try:
                self._pipe.stop()
            finally:
                self._pipe = None
