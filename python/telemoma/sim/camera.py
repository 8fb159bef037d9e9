"""A synthetic head camera (--camera): a moving test pattern on the robot's RGB topic, its camera_info,
and `<image>/compressed` (JPEG) when OpenCV is installed, so image consumers have frames to read."""

from typing import List, Optional

import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, CompressedImage, Image

from .config import CameraConfig


def pattern(width: int, height: int, t: float) -> np.ndarray:
    """An rgb8 frame: colour gradients with a bar that sweeps once every 2 s (shows the stream is live)."""
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[..., 0] = np.linspace(0, 255, width, dtype=np.uint8)[None, :]
    img[..., 1] = np.linspace(0, 255, height, dtype=np.uint8)[:, None]
    img[..., 2] = 96
    x = int((t % 2.0) / 2.0 * width)
    img[:, max(0, x - 4):x + 4] = 255
    return img


class SyntheticCamera:
    def __init__(self, cfg: CameraConfig) -> None:
        self.cfg = cfg
        self.period = 1.0 / cfg.rate_hz
        self._last = 0.0
        self.image_pub = rospy.Publisher(cfg.image, Image, queue_size=1)
        self.info_pub = rospy.Publisher(cfg.info, CameraInfo, queue_size=1)
        self.compressed_pub: Optional[rospy.Publisher] = None
        self._cv2 = None
        try:
            import cv2

            self._cv2 = cv2
            self.compressed_pub = rospy.Publisher(cfg.image + "/compressed", CompressedImage, queue_size=1)
        except ImportError:
            rospy.loginfo("sim camera: OpenCV not installed, no %s/compressed", cfg.image)
        self.exposed: List[str] = [f"pub {cfg.image} sensor_msgs/Image", f"pub {cfg.info} sensor_msgs/CameraInfo"]
        if self.compressed_pub is not None:
            self.exposed.append(f"pub {cfg.image}/compressed sensor_msgs/CompressedImage")

    def info(self, stamp: rospy.Time) -> CameraInfo:
        w, h = self.cfg.width, self.cfg.height
        f = 0.5 * w / np.tan(np.radians(58.0) / 2)  # Xtion-like 58 deg horizontal field of view
        msg = CameraInfo(width=w, height=h, distortion_model="plumb_bob")
        msg.header.stamp, msg.header.frame_id = stamp, self.cfg.frame
        msg.D = [0.0] * 5
        msg.K = [f, 0, w / 2, 0, f, h / 2, 0, 0, 1]
        msg.R = [1, 0, 0, 0, 1, 0, 0, 0, 1]
        msg.P = [f, 0, w / 2, 0, 0, f, h / 2, 0, 0, 0, 1, 0]
        return msg

    def maybe_publish(self, now: float) -> None:
        if now - self._last < self.period:
            return
        self._last = now
        stamp = rospy.Time.from_sec(now)
        frame = pattern(self.cfg.width, self.cfg.height, now)
        img = Image(height=self.cfg.height, width=self.cfg.width, encoding="rgb8", is_bigendian=0,
                    step=3 * self.cfg.width, data=frame.tobytes())
        img.header.stamp, img.header.frame_id = stamp, self.cfg.frame
        self.image_pub.publish(img)
        self.info_pub.publish(self.info(stamp))
        if self.compressed_pub is not None and self._cv2 is not None:
            ok, buf = self._cv2.imencode(".jpg", frame[..., ::-1], [int(self._cv2.IMWRITE_JPEG_QUALITY), 80])
            if ok:
                c = CompressedImage(format="rgb8; jpeg compressed bgr8", data=buf.tobytes())
                c.header = img.header
                self.compressed_pub.publish(c)
