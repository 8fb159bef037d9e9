"""Simulated RGB-D streams (`telemoma sim --camera`): each camera of the robot profile
(configs/robots/<robot>.yaml `cameras:`) publishes a rendered colour image as JPEG
sensor_msgs/CompressedImage and, where it has one, a depth image as compressedDepth (PNG 16UC1 in mm,
behind image_transport's 12-byte header), at the camera's rate, from its own thread.

The scene is a room seen from the robot: a wall with coloured boxes and a floor, rendered once as a
panorama; the view turns with the base's yaw and the head's pan, so the images move when the robot
does. Encoded frames are cached per view, so a robot standing still costs almost nothing.
"""

import logging
import math
import struct
import time
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from ..config.cameras import CameraSpec
from ..lifecycle import Worker

log = logging.getLogger("telemoma.sim.rgbd")

FOV_RAD = math.radians(58.0)  # Xtion-like horizontal field of view
DEPTH_HEADER = struct.pack("<iff", 0, 0.0, 0.0)  # compressed_depth_image_transport ConfigHeader
VIEW_STEP_PX = 16  # the view turns in steps of this many pixels (re-encoded only when it changes)
_BOXES = [  # (azimuth deg, width deg, top, bottom as fractions of height, depth m, rgb)
    (-40, 14, 0.45, 0.80, 1.6, (200, 40, 40)), (0, 10, 0.50, 0.78, 1.2, (40, 160, 60)),
    (35, 18, 0.35, 0.80, 2.2, (40, 70, 200)), (110, 20, 0.40, 0.85, 1.8, (220, 180, 30)),
    (-120, 16, 0.30, 0.80, 2.5, (150, 60, 170)), (180, 25, 0.40, 0.82, 2.0, (30, 160, 170)),
]


def panorama(width: int, height: int) -> Tuple[np.ndarray, np.ndarray]:
    """A 360-degree colour (rgb8) and depth (uint16 mm) strip, `width` pixels per field of view."""
    pw = int(round(width * 2 * math.pi / FOV_RAD))
    rgb = np.empty((height, pw, 3), dtype=np.uint8)
    rows = np.arange(height)[:, None]
    horizon = int(0.62 * height)
    wall = rows < horizon
    rgb[..., 0] = np.where(wall, 205, 120 + (rows * 60) // height)
    rgb[..., 1] = np.where(wall, 200, 100 + (rows * 50) // height)
    rgb[..., 2] = np.where(wall, 185, 80)
    depth = np.empty((height, pw), dtype=np.uint16)
    floor_d = np.clip(1.2 * height / np.maximum(rows - horizon + 1, 1) * 0.35, 0.5, 3.0)
    depth[:] = np.where(wall, 3000, (floor_d * 1000).astype(np.uint16))
    for az, w, top, bot, d, colour in _BOXES:
        c = int(((math.radians(az) / (2 * math.pi)) % 1.0) * pw)
        half = int(math.radians(w) / (2 * math.pi) * pw / 2)
        cols = np.arange(c - half, c + half) % pw
        r0, r1 = int(top * height), int(bot * height)
        rgb[r0:r1, cols] = colour
        rgb[r0:r0 + 3, cols] = 255
        depth[r0:r1, cols] = int(d * 1000)
    # texture and sensor noise, so that frames compress like a real camera's (~30 kB JPEG, ~130 kB PNG)
    rng = np.random.default_rng(0)
    grain = rng.normal(0.0, 12.0, rgb.shape[:2]).astype(np.float32)
    grain = (grain + np.roll(grain, 1, 0) + np.roll(grain, 1, 1)) / 1.7
    rgb = np.clip(rgb + grain[..., None], 0, 255).astype(np.uint8)
    depth = np.clip(depth.astype(np.int32) + np.round(rng.normal(0.0, 0.5, depth.shape)).astype(np.int32),
                    1, 65535).astype(np.uint16)
    return rgb, depth


def robot_cameras(robot: str) -> Tuple[CameraSpec, ...]:
    """The `cameras:` of configs/robots/<robot>.yaml (read here: the simulator never imports robots/)."""
    import os

    from ..config import load_yaml
    from ..config.cameras import parse_cameras
    from ..paths import configs_dir

    y = load_yaml(os.path.join(configs_dir(), "robots", f"{robot}.yaml"))
    data = y.data.get("cameras") if isinstance(y.data, dict) else None
    return parse_cameras(data, y.where("cameras"))


class RgbdCamera:
    def __init__(self, spec: CameraSpec, view: Callable[[], float]) -> None:
        import rospy
        from sensor_msgs.msg import CompressedImage

        self.spec = spec
        self.view = view  # -> the camera's yaw (rad) in the room
        self.rgb, self.depth = panorama(spec.width, spec.height)
        self.color_pub = rospy.Publisher(spec.color, CompressedImage, queue_size=2)
        self.depth_pub = rospy.Publisher(spec.depth, CompressedImage, queue_size=2) if spec.depth else None
        self._cache: Dict[int, Tuple[bytes, Optional[bytes]]] = {}
        self.published = 0
        self.exposed = [f"pub {spec.color} sensor_msgs/CompressedImage (jpeg)"]
        if spec.depth:
            self.exposed.append(f"pub {spec.depth} sensor_msgs/CompressedImage (png 16UC1)")

    def encoded(self, yaw: float) -> Tuple[bytes, Optional[bytes]]:
        import cv2

        pw = self.rgb.shape[1]
        off = (int(round((yaw / (2 * math.pi)) * pw / VIEW_STEP_PX)) * VIEW_STEP_PX) % pw
        hit = self._cache.get(off)
        if hit is not None:
            return hit
        cols = (np.arange(self.spec.width) + off - self.spec.width // 2) % pw
        ok, jpg = cv2.imencode(".jpg", self.rgb[:, cols, ::-1], [int(cv2.IMWRITE_JPEG_QUALITY), 80])
        png = None
        if self.depth_pub is not None:
            ok2, enc = cv2.imencode(".png", np.ascontiguousarray(self.depth[:, cols]),
                                    [int(cv2.IMWRITE_PNG_COMPRESSION), 1])
            png = DEPTH_HEADER + enc.tobytes() if ok2 else None
        out = (jpg.tobytes() if ok else b"", png)
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[off] = out
        return out

    def publish(self, t: float) -> None:
        import rospy
        from sensor_msgs.msg import CompressedImage

        jpg, png = self.encoded(self.view())
        stamp = rospy.Time.from_sec(t)
        c = CompressedImage(format="rgb8; jpeg compressed bgr8", data=jpg)
        c.header.stamp, c.header.frame_id = stamp, self.spec.frame
        self.color_pub.publish(c)
        if self.depth_pub is not None and png is not None:
            d = CompressedImage(format="16UC1; compressedDepth png", data=png)
            d.header.stamp, d.header.frame_id = stamp, self.spec.frame
            self.depth_pub.publish(d)
        self.published += 1


class RgbdCameras:
    """All of a robot's cameras, each at its own rate, from one thread."""

    def __init__(self, specs: List[CameraSpec], view: Callable[[], float]) -> None:
        self.cameras = [RgbdCamera(s, view) for s in specs]
        self.exposed = [e for c in self.cameras for e in c.exposed]
        self._worker = Worker("sim-rgbd", log)

    def start(self) -> None:
        self._worker.start(self._run)

    def stop(self) -> None:
        self._worker.stop()

    def _run(self) -> None:
        import rospy

        due = {id(c): time.monotonic() for c in self.cameras}
        while not self._worker.stopping and not rospy.is_shutdown():
            now = time.monotonic()
            for c in self.cameras:
                if now >= due[id(c)]:
                    due[id(c)] += 1.0 / c.spec.rate_hz
                    if due[id(c)] < now:  # overran: re-phase instead of bursting
                        due[id(c)] = now + 1.0 / c.spec.rate_hz
                    try:
                        c.publish(rospy.get_time())
                    except Exception as exc:  # noqa: BLE001 - a camera must not take the simulator down
                        log.error("sim camera %s: %s", c.spec.name, exc)
            self._worker.wait(min(due.values()) - time.monotonic())
