"""What the robot side shows the operator: camera frames and joint positions.

Cameras come from ROS image topics (sensor_msgs/Image rgb8/bgr8/mono8, or CompressedImage when the
topic ends in /compressed), or from a synthetic moving pattern (no ROS: tests, the benchmark). A
frame's capture time is its header stamp moved onto the monotonic clock.
"""

import logging
import threading
import time
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..channel.schema import now
from .video import CameraHub

log = logging.getLogger("telemoma.remote")

# The head RGB camera of each robot (shared/ROBOTS.md), used when the profile names none.
DEFAULT_CAMERAS = {
    "tiago": {"head": "/xtion/rgb/image_raw"},
    "fetch": {"head": "/head_camera/rgb/image_raw"},
    "hsr": {"head": "/hsrb/head_rgbd_sensor/rgb/image_raw"},
}


def profile_cameras(profile: object) -> Dict[str, str]:
    """name -> colour topic from the robot profile's `cameras` (when it has them), else the defaults."""
    cams = getattr(profile, "cameras", None)
    out: Dict[str, str] = {}
    if isinstance(cams, (tuple, list)):  # the profile's CameraSpec tuple (config/cameras.py)
        cams = {getattr(c, "name", f"cam{i}"): c for i, c in enumerate(cams)}
    if isinstance(cams, dict):
        for name, c in cams.items():
            topic = getattr(c, "color", None) or (c.get("color") if isinstance(c, dict) else None)
            if topic:
                out[str(name)] = str(topic)
    return out or dict(DEFAULT_CAMERAS.get(getattr(profile, "name", ""), {}))


def profile_depth_cameras(profile: object) -> Dict[str, str]:
    """NAME_depth -> depth topic for the profile's cameras that have one (config/cameras.py)."""
    cams = getattr(profile, "cameras", None)
    out: Dict[str, str] = {}
    for i, c in enumerate(cams if isinstance(cams, (tuple, list)) else ()):
        topic = getattr(c, "depth", None)
        if topic:
            out[f"{getattr(c, 'name', f'cam{i}')}_depth"] = str(topic)
    return out


def parse_camera_args(values: List[str]) -> Dict[str, str]:
    """--camera NAME=TOPIC (or just TOPIC, named after its position)."""
    out: Dict[str, str] = {}
    for i, v in enumerate(values):
        name, _, topic = v.partition("=") if "=" in v else (f"cam{i}", "", v)
        if not topic.startswith("/") or not name:
            raise ValueError(f"--camera {v}: expected NAME=/topic")
        out[name] = topic
    return out


class RosCameras:
    """Subscribes to image topics and keeps each one's newest frame in the hub."""

    def __init__(self, hub: CameraHub, topics: Dict[str, str], depth: Optional[Dict[str, str]] = None) -> None:
        import rospy
        from sensor_msgs.msg import CompressedImage, Image

        self.hub = hub
        self.subs = []
        self.bad: Dict[str, int] = {}
        for name, topic in (depth or {}).items():
            kind = CompressedImage if topic.endswith("/compressedDepth") else Image
            self.subs.append(rospy.Subscriber(topic, kind, self._depth, name, queue_size=1, buff_size=2 ** 24))
            log.info("depth camera %s: %s", name, topic)
        for name, topic in topics.items():
            if topic.endswith("/compressed"):
                self.subs.append(rospy.Subscriber(topic, CompressedImage, self._compressed, name, queue_size=1,
                                                  buff_size=2 ** 22))
            else:
                self.subs.append(rospy.Subscriber(topic, Image, self._raw, name, queue_size=1, buff_size=2 ** 24))
            log.info("camera %s: %s", name, topic)

    @staticmethod
    def _stamp(header: object) -> float:
        import rospy

        st = getattr(header, "stamp", None)
        if st is None or st.is_zero():
            return now()
        return now() - max(0.0, (rospy.Time.now() - st).to_sec())

    def _raw(self, msg: object, name: str) -> None:
        enc = getattr(msg, "encoding", "")
        h, w = int(msg.height), int(msg.width)
        data = np.frombuffer(msg.data, np.uint8)
        ch = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(enc)
        if ch is None or data.size < h * w * ch:
            self._warn(name, f"unsupported image encoding {enc!r} or short data")
            return
        step = int(getattr(msg, "step", w * ch)) or w * ch
        img = data[: h * step].reshape(h, step)[:, : w * ch].reshape(h, w, ch)
        if enc == "bgr8":
            img = img[..., ::-1]
        elif enc == "mono8":
            img = np.repeat(img, 3, axis=2)
        self.hub.put(name, np.ascontiguousarray(img), self._stamp(msg.header))

    def _compressed(self, msg: object, name: str) -> None:
        from .video import decode_jpeg

        img = decode_jpeg(bytes(msg.data))
        if img is None:
            self._warn(name, "cannot decode a compressed image")
            return
        self.hub.put(name, img, self._stamp(msg.header))

    def _depth(self, msg: object, name: str) -> None:
        from . import depth

        try:
            mm = depth.from_image_msg(msg) if hasattr(msg, "encoding") else depth.from_compressed_msg(msg)
        except ValueError as exc:
            self._warn(name, str(exc))
            return
        self.hub.put_depth(name, mm, self._stamp(msg.header))

    def _warn(self, name: str, why: str) -> None:
        n = self.bad[name] = self.bad.get(name, 0) + 1
        if n == 1 or n % 100 == 0:
            log.warning("camera %s: %s (%d frames skipped)", name, why, n)

    def close(self) -> None:
        for s in self.subs:
            s.unregister()


class JointStates:
    """name -> position from the robot's joint_states topic (for the operator's 3-D view)."""

    def __init__(self, topic: str = "/joint_states") -> None:
        import rospy
        from sensor_msgs.msg import JointState

        self._lock = threading.Lock()
        self._q: Dict[str, float] = {}
        self.sub = rospy.Subscriber(topic, JointState, self._cb, queue_size=1)

    def _cb(self, msg: object) -> None:
        names, pos = msg.name, msg.position
        with self._lock:
            for n, p in zip(names, pos):
                if np.isfinite(p):
                    self._q[n] = float(p)

    def __call__(self) -> Dict[str, float]:
        with self._lock:
            return dict(self._q)

    def close(self) -> None:
        self.sub.unregister()


class SyntheticCamera:
    """A moving pattern at WxH and a rate, in a thread (no ROS); with `depth`, also NAME_depth:
    a plane whose distance (mm) grows with the row, with the same moving bar 500 mm nearer, and a
    corner without readings (0)."""

    def __init__(self, hub: CameraHub, name: str = "head", size: Tuple[int, int] = (640, 480),
                 fps: float = 15.0, depth: bool = False) -> None:
        self.hub, self.name, self.size, self.fps, self.depth = hub, name, size, fps, depth
        self._stop = threading.Event()
        w, h = size
        base = np.empty((h, w, 3), np.uint8)
        base[..., 0] = np.linspace(0, 255, w, dtype=np.uint8)[None, :]
        base[..., 1] = np.linspace(0, 255, h, dtype=np.uint8)[:, None]
        base[..., 2] = 96
        self._base = base
        self._thread: Optional[threading.Thread] = None

    def frame(self, t: float) -> np.ndarray:
        img = self._base.copy()
        w = self.size[0]
        x = int((t % 2.0) / 2.0 * w)
        img[:, max(0, x - 6):x + 6] = 255
        return img

    def depth_frame(self, t: float) -> np.ndarray:
        w, h = self.size
        d = np.repeat((1000 + 4 * np.arange(h, dtype=np.uint16))[:, None], w, axis=1)
        x = int((t % 2.0) / 2.0 * w)
        d[:, max(0, x - 6):x + 6] -= 500
        d[: h // 8, : w // 8] = 0
        return d

    def start(self) -> "SyntheticCamera":
        self._thread = threading.Thread(target=self._run, name="synthetic-camera", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        period = 1.0 / self.fps
        nxt = time.monotonic()
        while not self._stop.is_set():
            t = now()
            self.hub.put(self.name, self.frame(t), t)
            if self.depth:
                self.hub.put_depth(f"{self.name}_depth", self.depth_frame(t), t)
            nxt += period
            self._stop.wait(max(0.0, nxt - time.monotonic()))

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
