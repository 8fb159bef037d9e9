"""Camera frames from ROS: sensor_msgs/Image (raw) or CompressedImage topics plus CameraInfo, live
(rospy subscribers) or from a ROS 1 bag.

Default topics are realsense2_camera's (under the namespace): color/image_raw,
aligned_depth_to_color/image_raw, color/camera_info; with `compressed: true` the colour comes from
<color>/compressed and the depth from <depth>/compressedDepth. Depth is 16UC1 in mm or 32FC1 in m.
Messages are decoded without cv_bridge (not packaged in Debian); sizes are checked before decoding.
"""

import logging
import threading
from typing import Any, List, Mapping, Optional, Tuple

import numpy as np

from ...channel.schema import now
from .camera import CameraError, CameraSource, Frame, Intrinsics

log = logging.getLogger("telemoma.vision.ros")

MAX_SIDE = 4096  # larger images are refused: a camera for body tracking never needs more
MAX_BYTES = 64 * 1024 * 1024
_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}


def decode_image(msg: Any) -> np.ndarray:
    """A colour Image as RGB uint8 (H, W, 3), or a depth Image (16UC1 mm / 32FC1 m) as float32 metres."""
    h, w, step, enc = int(msg.height), int(msg.width), int(msg.step), str(msg.encoding)
    data = msg.data if isinstance(msg.data, (bytes, bytearray)) else bytes(msg.data)
    if not (0 < h <= MAX_SIDE and 0 < w <= MAX_SIDE):
        raise CameraError(f"image {w}x{h} is outside 1..{MAX_SIDE} pixels per side")
    if len(data) < h * step:
        raise CameraError(f"image data has {len(data)} bytes, {h}x{step} expected")
    big_endian = bool(getattr(msg, "is_bigendian", 0))
    if enc in _CHANNELS:
        c = _CHANNELS[enc]
        if step < w * c:
            raise CameraError(f"{enc} image row step {step} < {w}*{c}")
        arr = np.frombuffer(data, np.uint8, h * step).reshape(h, step)[:, : w * c].reshape(h, w, c)
        if enc == "mono8":
            return np.repeat(arr, 3, axis=2)
        if enc.startswith("bgr"):
            arr = arr[:, :, 2::-1]
        return np.ascontiguousarray(arr[:, :, :3])
    if enc in ("16UC1", "mono16", "32FC1"):
        dt = np.dtype(">u2" if big_endian else "<u2") if enc != "32FC1" else np.dtype(">f4" if big_endian else "<f4")
        if step < w * dt.itemsize:
            raise CameraError(f"{enc} image row step {step} < {w}*{dt.itemsize}")
        rows = np.frombuffer(data, np.uint8, h * step).reshape(h, step)[:, : w * dt.itemsize]
        arr = np.ascontiguousarray(rows).view(dt).reshape(h, w)
        return arr.astype(np.float32) * (np.float32(0.001) if enc != "32FC1" else np.float32(1.0))
    raise CameraError(f"unsupported image encoding {enc!r}; expected rgb8, bgr8, rgba8, bgra8, mono8, "
                      "16UC1 or 32FC1")


def decode_compressed(msg: Any, depth: bool = False) -> np.ndarray:
    """A CompressedImage (jpeg/png; depth as image_transport's compressedDepth PNG) decoded like decode_image."""
    import cv2

    data = msg.data if isinstance(msg.data, (bytes, bytearray)) else bytes(msg.data)
    if len(data) > MAX_BYTES:
        raise CameraError(f"compressed image of {len(data)} bytes exceeds {MAX_BYTES}")
    fmt = str(msg.format)
    if "compressedDepth" in fmt:
        data = data[12:]  # image_transport's compressedDepth header (format + quantisation params)
    buf = np.frombuffer(data, np.uint8)
    img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise CameraError(f"cannot decode compressed image (format {fmt!r})")
    if img.shape[0] > MAX_SIDE or img.shape[1] > MAX_SIDE:
        raise CameraError(f"image {img.shape[1]}x{img.shape[0]} exceeds {MAX_SIDE} pixels per side")
    if depth:
        if img.ndim != 2:
            raise CameraError(f"compressed depth decoded to shape {img.shape}; expected one channel")
        if img.dtype == np.uint16:
            return img.astype(np.float32) * np.float32(0.001)
        return img.astype(np.float32)
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    elif img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
    else:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    return img


def intrinsics_from_info(msg: Any) -> Intrinsics:
    k = list(msg.K)
    if len(k) != 9:
        raise CameraError(f"camera_info K has {len(k)} values, 9 expected")
    return Intrinsics(float(k[0]), float(k[4]), float(k[2]), float(k[5]), int(msg.width), int(msg.height))


def topic_names(namespace: str, params: Mapping[str, Any]) -> Tuple[str, str, str, bool]:
    ns = namespace.rstrip("/")
    compressed = bool(params.get("compressed", False))
    color = params.get("color_topic") or f"{ns}/color/image_raw"
    depth = params.get("depth_topic") or f"{ns}/aligned_depth_to_color/image_raw"
    info = params.get("info_topic") or f"{ns}/color/camera_info"
    if compressed:
        color, depth = f"{color}/compressed", f"{depth}/compressedDepth"
    return str(color), str(depth), str(info), compressed


class _Assembler:
    """Pairs each colour image with the nearest-in-time depth image and the latest intrinsics."""

    def __init__(self, compressed: bool, max_sync_s: float, hfov_deg: float) -> None:
        self.compressed = compressed
        self.max_sync_s = max_sync_s
        self.hfov_deg = hfov_deg
        self.intr: Optional[Intrinsics] = None
        self.depth: Optional[Tuple[float, np.ndarray]] = None
        self.errors = 0

    def on_info(self, msg: Any) -> None:
        self.intr = intrinsics_from_info(msg)

    def on_depth(self, msg: Any) -> None:
        d = decode_compressed(msg, depth=True) if self.compressed else decode_image(msg)
        if d.ndim != 2:
            raise CameraError(f"depth topic carries a {d.shape} image; expected 16UC1 or 32FC1")
        self.depth = (msg.header.stamp.to_sec(), d)

    def frame(self, msg: Any, stamp: float) -> Frame:
        rgb = decode_compressed(msg) if self.compressed else decode_image(msg)
        if rgb.ndim != 3:
            raise CameraError("the colour topic carries a depth image; check color_topic")
        h, w = rgb.shape[:2]
        intr = self.intr or Intrinsics.from_fov(w, h, self.hfov_deg)
        if (intr.width, intr.height) != (w, h):
            intr = intr.scaled(w, h)
        depth = None
        if self.depth is not None and abs(self.depth[0] - msg.header.stamp.to_sec()) <= self.max_sync_s:
            d = self.depth[1]
            depth = d if d.shape == (h, w) else None
        return Frame(rgb, depth, intr, stamp, str(msg.header.frame_id or "camera_color_optical_frame"))


class RosCameraSource(CameraSource):
    """Subscribes to the image topics in this process's rospy node (which must be initialised)."""

    def __init__(self, namespace: str, params: Mapping[str, Any]) -> None:
        self.color, self.depth, self.info, compressed = topic_names(namespace, params)
        self.description = f"ROS topics {self.color} + {self.depth} + {self.info}"
        self._asm = _Assembler(compressed, float(params.get("max_sync_s", 0.05)), float(params.get("hfov_deg", 69.0)))
        self._cond = threading.Condition()
        self._latest: Optional[Tuple[Any, float]] = None
        self._subs: List[Any] = []
        self.connect_timeout = float(params.get("connect_timeout", 5.0))

    def _note(self, exc: CameraError) -> None:
        self._asm.errors += 1
        if self._asm.errors in (1, 100, 1000):  # a hostile or broken publisher must not flood the log
            log.error("%s: dropped a bad message (%s; %d so far)", self.description, exc, self._asm.errors)

    def _guard(self, fn: Any, msg: Any) -> None:
        try:
            fn(msg)
        except CameraError as exc:
            self._note(exc)

    def _on_color(self, msg: Any) -> None:
        with self._cond:
            self._latest = (msg, now())  # only the newest frame matters: older ones add lag
            self._cond.notify_all()

    def start(self) -> None:
        import rospy
        from sensor_msgs.msg import CameraInfo, CompressedImage, Image

        if not rospy.core.is_initialized():
            import os

            import rosgraph

            uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
            if not rosgraph.is_master_online():
                raise CameraError(f"camera source 'ros': no ROS master at ROS_MASTER_URI={uri} to subscribe to "
                                  f"{self.color}: start roscore and the camera driver (or set ROS_MASTER_URI)")
            raise CameraError(f"camera source 'ros': no ROS node in this process to subscribe to {self.color}")
        img_t = CompressedImage if self._asm.compressed else Image
        self._subs = [
            rospy.Subscriber(self.info, CameraInfo, lambda m: self._guard(self._asm.on_info, m), queue_size=1),
            rospy.Subscriber(self.depth, img_t, lambda m: self._guard(self._asm.on_depth, m), queue_size=1,
                             buff_size=2 ** 24),
            rospy.Subscriber(self.color, img_t, self._on_color, queue_size=1, buff_size=2 ** 24),
        ]
        with self._cond:
            self._cond.wait_for(lambda: self._latest is not None, timeout=self.connect_timeout)
            got = self._latest is not None
        if not got:
            self.stop()
            raise CameraError(f"camera source 'ros': no image on {self.color} within {self.connect_timeout:.0f} s; "
                              "check that the camera driver runs (rostopic hz) and ROS_MASTER_URI")

    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        with self._cond:
            if not self._cond.wait_for(lambda: self._latest is not None, timeout=timeout):
                return None
            msg, stamp = self._latest  # type: ignore[misc]
            self._latest = None
        try:
            return self._asm.frame(msg, stamp)
        except CameraError as exc:
            self._note(exc)
            return None

    def stop(self) -> None:
        for s in self._subs:
            s.unregister()
        self._subs = []


class BagCameraSource(CameraSource):
    """The image topics of a ROS 1 bag, delivered at the recorded pace."""

    def __init__(self, path: str, params: Mapping[str, Any]) -> None:
        self.path = path
        self.color, self.depth, self.info, compressed = topic_names(str(params.get("namespace", "/camera")), params)
        self.description = f"bag {path!r} ({self.color})"
        self._asm = _Assembler(compressed, float(params.get("max_sync_s", 0.05)), float(params.get("hfov_deg", 69.0)))
        self.rate = float(params.get("rate", 1.0))
        self._msgs: List[Tuple[str, Any, float]] = []
        self._i = 0
        self._t0: Optional[Tuple[float, float]] = None

    def start(self) -> None:
        from ...bags import BagError, read_typed  # a bag is data: installed types only, md5-checked

        img = "sensor_msgs/CompressedImage" if self._asm.compressed else "sensor_msgs/Image"
        try:
            self._msgs = read_typed(self.path, {self.color: img, self.depth: img, self.info: "sensor_msgs/CameraInfo"})
        except BagError as exc:
            raise CameraError(f"camera source 'bag:{self.path}': cannot read the bag: {exc}") from exc
        if not any(t == self.color for t, _, _ in self._msgs):
            raise CameraError(f"camera source 'bag:{self.path}': no messages on {self.color}; "
                              "set color_topic/namespace to the recorded topics (rosbag info)")

    def read(self, timeout: float = 1.0) -> Optional[Frame]:
        import time

        while self._i < len(self._msgs):
            topic, msg, tb = self._msgs[self._i]
            if self._t0 is None:
                self._t0 = (time.monotonic(), tb)
            due = self._t0[0] + (tb - self._t0[1]) / self.rate
            delay = due - time.monotonic()
            if delay > timeout:
                time.sleep(timeout)
                return None
            if delay > 0:
                time.sleep(delay)
            self._i += 1
            try:
                if topic == self.info:
                    self._asm.on_info(msg)
                elif topic == self.depth:
                    self._asm.on_depth(msg)
                else:
                    return self._asm.frame(msg, now())
            except CameraError as exc:
                log.error("%s: skipped a bad %s message (%s)", self.description, topic, exc)
        raise EOFError(f"end of bag {self.path!r}")

    def stop(self) -> None:
        self._msgs = []

