"""The vision device: one RGB-D camera watching the operator drives base, arms, grippers and torso.

Live: camera frames -> MediaPipe holistic -> 3-D keypoints -> a keypoint message (rawmsg) that is
published for recording and handed to `handle_raw`, the same parser a replay of that recording
uses; `handle_raw` computes the body quantities and maps them to channel commands (mapping).
When a ROS node runs in the process it also publishes the operator overlay (sensor_msgs/Image,
`overlay_topic`) and listens on `<prefix>/retake_reference` (std_msgs/Empty) to re-take the
reference pose. Parameters: see params.py.
"""

import logging
import os
import threading
import time
from typing import Any, Optional

import numpy as np

from ...channel.devicetypes import CAPABILITIES
from ...channel.schema import ArmCommand, BaseCommand, InvalidCommand, now
from ..base import REPLAY_PARAMS, Device, DeviceError, DeviceParamError, Probe
from ..replay import default_prefix
from ..worker import Worker
from . import rawmsg
from .body import body_state
from .camera import CameraError, CameraSource, open_source
from .landmarks import Keypoints
from .mapping import SIDES, BodyMapper
from .params import VISION, ParamsError, vision_params

log = logging.getLogger("telemoma.vision")

OVERLAY_HZ = 10.0  # the overlay is for a human: drawing every frame would cost pipeline time


class VisionDevice(Device):
    kind = "vision"
    drives = CAPABILITIES["vision"].drives
    RAW_TOPICS = rawmsg.RAW_TOPICS
    PARAMS = VISION + REPLAY_PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        try:
            self.cfg = vision_params(self.params, self.name)
        except ParamsError as exc:
            raise DeviceParamError(str(exc), exc.keys) from exc
        self.mapper = BodyMapper(self.name, self.cfg.mapping, self.cfg.filter, self.cfg.reference)
        self.prefix = str(self.params.get("topic_prefix") or default_prefix(self.kind)).rstrip("/")
        self._lock = threading.Lock()
        self.worker = Worker(f"vision-{self.name}", log)
        self._source: Optional[CameraSource] = None
        self._pipeline: Any = None
        self._pub_raw: Any = None
        self._pub_overlay: Any = None
        self._sub_retake: Any = None
        self._show = False
        self._last_overlay = 0.0
        self.last_keypoints: Optional[Keypoints] = None
        self.overlay: Optional[np.ndarray] = None  # the newest operator overlay (RGB)
        self.frames = 0
        self.rejected = 0

    @property
    def _thread(self) -> Optional[threading.Thread]:  # the camera thread (tests wait on it)
        return self.worker.thread

    # ------------------------------------------------------------------ parsing (live and replay)
    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        if topic == rawmsg.RETAKE_TOPIC:
            self.retake_reference()
            return
        if topic != rawmsg.KEYPOINTS_TOPIC:
            raise DeviceError(f"vision device: unknown raw topic {topic!r}; known: {', '.join(self.RAW_TOPICS)}")
        try:
            kp, t, _ = rawmsg.decode(msg)
        except (rawmsg.RawMessageError, AttributeError, TypeError, ValueError) as exc:
            self.rejected += 1
            if self.rejected in (1, 10, 100, 1000):
                log.error("%s: rejected a keypoint message (%s; %d so far): holding", self.name, exc, self.rejected)
            self.hold(stamp)
            return
        self.process(kp, t, stamp)

    def process(self, kp: Keypoints, t: float, stamp: float) -> None:
        """Map one frame's keypoints (t: capture time, s) to commands stamped `stamp` (channel clock)."""
        if not np.isfinite(t):
            t = stamp
        body = body_state(kp, self.cfg.mapping.min_visibility)
        obs = self.observation()
        with self._lock:
            self.mapper.torso_position = obs.torso if obs is not None else None
            samples = self.mapper.step(body, kp, t, stamp)
            self.last_keypoints = kp
        for s in samples:
            self.emit(s)

    def hold(self, stamp: Optional[float] = None) -> None:
        """Explicitly stop the base and release the arms (bad input, end of stream)."""
        stamp = now() if stamp is None else stamp
        try:
            self.emit(BaseCommand(twist=np.zeros(3), source=self.name, stamp=stamp))
            for side in SIDES:
                self.emit(ArmCommand(side=side, source=self.name, delta=np.zeros(6), engaged=False, stamp=stamp))
        except InvalidCommand as exc:  # e.g. a bad stamp: the channel's staleness stops the robot anyway
            log.error("%s: could not send the hold commands (%s)", self.name, exc)

    def retake_reference(self) -> None:
        with self._lock:
            self.mapper.retake_reference()

    # ------------------------------------------------------------------ live source
    def start(self) -> None:
        from .pipeline import FramePipeline
        from .tracker import HolisticTracker, TrackerError

        try:
            self._source = open_source(self.cfg.camera, self.cfg.camera_params)
            self._source.start()
        except CameraError as exc:
            raise DeviceError(f"vision device {self.name}: {exc}") from exc
        try:
            tracker = HolisticTracker(model_complexity=self.cfg.model_complexity, mirrored=self.cfg.mirrored)
        except TrackerError as exc:
            self._source.stop()
            raise DeviceError(f"vision device {self.name}: {exc}") from exc
        self._pipeline = FramePipeline(tracker, self.cfg.depth)
        self._start_ros()
        self._show = self.cfg.show == "true" or (self.cfg.show == "auto" and bool(os.environ.get("DISPLAY")))
        self.worker.start(self._run)
        log.info("%s: tracking the operator from %s", self.name, self._source.description)

    def _start_ros(self) -> None:
        try:
            import rospy
        except ImportError:
            return
        if not rospy.core.is_initialized():
            return
        from sensor_msgs.msg import Image
        from std_msgs.msg import Empty
        from visualization_msgs.msg import MarkerArray

        if self.cfg.publish_raw:
            self._pub_raw = rospy.Publisher(f"{self.prefix}/{rawmsg.KEYPOINTS_TOPIC}", MarkerArray, queue_size=5)
        topic = self.cfg.overlay_topic or f"/telemoma/vision/{self.name}/overlay"
        if topic != "none":
            self._pub_overlay = rospy.Publisher(topic, Image, queue_size=1)
        self._sub_retake = rospy.Subscriber(f"{self.prefix}/{rawmsg.RETAKE_TOPIC}", Empty,
                                            lambda _m: self.retake_reference(), queue_size=1)

    def _run(self) -> None:
        assert self._source is not None
        try:
            while not self.worker.stopping:
                try:
                    frame = self._source.read(timeout=0.5)
                except EOFError:
                    log.info("%s: camera stream ended", self.name)
                    break
                except CameraError as exc:
                    log.error("%s: camera read failed (%s): holding", self.name, exc)
                    self.hold()
                    self.worker.wait(0.2)
                    continue
                if frame is None:
                    continue
                try:
                    kp = self._pipeline.process(frame)
                    wall = time.time() - (now() - frame.stamp)
                    msg = rawmsg.encode(kp, wall, frame.frame_id)
                    if self._pub_raw is not None:
                        self._pub_raw.publish(msg)
                    self.handle_raw(rawmsg.KEYPOINTS_TOPIC, msg, frame.stamp)
                    self.frames += 1
                    self._publish_overlay(frame.rgb, kp, wall, frame.frame_id)
                except Exception:  # one bad frame must not end tracking
                    log.exception("%s: frame processing failed: holding", self.name)
                    self.hold()
        finally:
            self.hold()

    def _publish_overlay(self, rgb: np.ndarray, kp: Keypoints, wall: float, frame_id: str) -> None:
        t = time.monotonic()
        if t - self._last_overlay < 1.0 / OVERLAY_HZ:
            return
        self._last_overlay = t
        from .overlay import draw_overlay, image_msg

        img = draw_overlay(rgb, kp, self.mapper.status, self.cfg.mapping.min_visibility)
        self.overlay = img
        if self._pub_overlay is not None:
            self._pub_overlay.publish(image_msg(img, wall, frame_id))
        if self._show:
            import cv2

            try:
                cv2.imshow(f"telemoma vision: {self.name}", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
                cv2.waitKey(1)
            except cv2.error as exc:  # opencv-python-headless has no GUI
                log.warning("%s: cannot show the overlay window (%s); it is still published", self.name,
                            str(exc).strip().splitlines()[-1])
                self._show = False

    def stop(self) -> None:
        self.worker.stop()
        if self._source is not None:
            self._source.stop()
            self._source = None
        if self._pipeline is not None:
            self._pipeline.close()
            self._pipeline = None
        for h in (self._pub_raw, self._pub_overlay, self._sub_retake):
            if h is not None:
                h.unregister()
        self._pub_raw = self._pub_overlay = self._sub_retake = None

    @classmethod
    def probe(cls) -> Probe:
        try:
            import mediapipe as mp

            mp.solutions.holistic  # noqa: B018 - the legacy API this device needs
        except (ImportError, AttributeError) as exc:
            return Probe(cls.kind, False, f"MediaPipe holistic unavailable ({exc}); install mediapipe==0.10.21")
        from .realsense import realsense_devices

        n = realsense_devices()
        if n:
            return Probe(cls.kind, True, f"MediaPipe ready, {n} RealSense camera(s) connected")
        return Probe(cls.kind, False, "MediaPipe ready but no RealSense camera connected; use camera: ros:/ns "
                                      "(ROS image topics) or file:PATH, or plug in a RealSense")
