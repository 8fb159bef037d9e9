"""A mobile phone drives one arm from its browser (or from a native ARKit/ARCore app, same protocol).

The teleop node serves https://<robot-pc>:<port>/phone (devices/web); the page streams the phone's pose
(WebXR immersive-ar where the browser has it = 6-DoF, DeviceOrientation otherwise = orientation only)
and its on-screen buttons (hold-to-move "engage", gripper toggle, align) over a WebSocket. One
PhoneDevice per arm; devices with the same port share one server, and each phone page picks its arm
(or takes the first free one). The relative motion per frame is mapped like a VR controller
(hand_tracker.HandTracker): moves only while engage is held, re-anchors on every engage, gains, and the
phone's heading when it connects (or when "align" is pressed) is the robot's forward.

Raw stream (for recordings, topics under /telemoma/raw/phone/): `pose` geometry_msgs/PoseStamped
(frame_id "phone_world" for 6-DoF, "phone_orientation" when only the orientation is known; a NaN
position = tracking lost) and `joy` sensor_msgs/Joy with buttons = [engage, gripper, align, episode start,
success, failure, discard] (the last four drive recording, telemoma.record).

    params:
      port: 8443              # shared by every phone/Quest device with the same port
      host: 127.0.0.1         # loopback; an address or interface (wlan0) of this machine, 0.0.0.0 = all
      token: ""               # "" = a random token per start (URL shown on the terminal); "none" = no token
      cert_dir: ""            # default ~/.cache/telemoma/web
      silence_ms: 300         # no message for this long disengages the arm
      max_age_ms: 200         # a message older than this (sender's clock) when processed is dropped
      max_rate_hz: 100        # per-connection message rate limit (burst: 20)
      max_connections: 32     # and max_connections_per_address: 8, handshake_ms: 5000 (docs/security.md)
      gain: 1.0               # and rot_gain, pose_timeout, max_jump_m, max_jump_rad (vr_params)
"""

import math
import threading
from typing import Any, Optional

import numpy as np

from ..channel.schema import SIDES, GripperCommand
from .base import REPLAY_PARAMS, Device, DeviceError, Probe
from .hand_tracker import AxisAlignment, HandTracker, finite_pose, heading_of
from .vr_msgs import joy_msg, pose_msg, pose_of_msg
from .vr_params import ARM_MAPPING, arm_mapping
from .web.endpoint import probe_web
from .web.params import WEB_PARAMS, ServedEndpoint, configure_endpoint, server_settings
from .web.protocol import PHONE_BUTTONS, Message, PhonePose

FRAME_6DOF, FRAME_ORIENTATION = "phone_world", "phone_orientation"
BTN_ENGAGE, BTN_GRIPPER, BTN_ALIGN = range(3)
PARAMS = WEB_PARAMS + ARM_MAPPING + REPLAY_PARAMS


class PhoneDevice(Device, ServedEndpoint):
    kind = "phone"
    role = "phone"
    RAW_TOPICS = {"pose": "geometry_msgs/PoseStamped", "joy": "sensor_msgs/Joy"}
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        sides = sorted({p.split("_")[0] for p in self.parts if p.split("_")[0] in SIDES})
        if len(sides) > 1:
            raise DeviceError(f"device {self.name}: a phone drives one arm, but it is assigned "
                              f"{', '.join(sorted(self.parts))}; add one phone device per arm")
        self.side = sides[0] if sides else "right"
        p = self.read_params()
        self.arm_params = arm_mapping(p)
        self.server_settings = server_settings(p)
        configure_endpoint(self, p)
        self.tracker = HandTracker(self.side, self.name, self.arm_params, self.log)
        self.align = AxisAlignment()
        self.aligned = False
        self.buttons = [0, 0, 0]
        self.buttons_stamp = -math.inf
        self.gripper_closed = False
        self.last_pose: Optional[Any] = None
        self._lock = threading.Lock()

    @classmethod
    def probe(cls) -> Probe:
        return probe_web(cls.kind, "phone")

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        self.log.info("phone for the %s arm: open %s on the phone", self.side, self.serve("/phone"))

    def stop(self) -> None:
        self.stop_serving()

    # ------------------------------------------------------------------ network -> raw stream
    def on_message(self, msg: Message, stamp: float) -> None:
        assert isinstance(msg, PhonePose)
        b = msg.buttons
        self.handle_raw("joy", joy_msg([], [b[k] for k in PHONE_BUTTONS]), stamp)  # 3..6: episode buttons
        if msg.pose is None:
            pos, quat, frame = np.full(3, math.nan), np.array([0.0, 0.0, 0.0, 1.0]), FRAME_6DOF
        else:
            frame = FRAME_6DOF if msg.tracking == "6dof" else FRAME_ORIENTATION
            pos, quat = msg.pose.position, msg.pose.orientation
        self.handle_raw("pose", pose_msg(pos, quat, frame), stamp)

    def on_silent(self, reason: str, stamp: float) -> None:
        # (the server has logged why)
        with self._lock:
            self.emit(self.tracker.disengage(stamp))
            self.buttons = [0, 0, 0]
            if reason in ("disconnected", "stopped"):
                self.aligned = False  # the next phone (or reconnect) sets its own forward

    # ------------------------------------------------------------------ raw stream parser
    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        with self._lock:
            if topic == "joy":
                self._joy(list(msg.buttons), stamp)
            elif topic == "pose":
                self._pose(msg, stamp)
            else:
                raise DeviceError(f"not a phone raw topic: {topic!r}; expected pose or joy")

    def _joy(self, buttons: list, stamp: float) -> None:
        b = [1 if (i < len(buttons) and buttons[i]) else 0 for i in range(3)]
        prev, self.buttons, self.buttons_stamp = self.buttons, b, stamp
        if b[BTN_GRIPPER] and not prev[BTN_GRIPPER]:
            self.gripper_closed = not self.gripper_closed
        if b[BTN_ALIGN] and not prev[BTN_ALIGN]:
            self.aligned = False  # re-align on this frame's pose
        if self.tracker.engaged and not b[BTN_ENGAGE]:
            self.emit(self.tracker.disengage(stamp))
        self.emit(GripperCommand(side=self.side, opening=0.0 if self.gripper_closed else 1.0, source=self.name,
                                 stamp=stamp))

    def _pose(self, msg: Any, stamp: float) -> None:
        pos, quat = pose_of_msg(msg)
        pose = finite_pose(pos, quat)
        six_dof = msg.header.frame_id != FRAME_ORIENTATION
        if pose is not None and not self.aligned:
            yaw = heading_of(pose[1])
            if yaw is not None:
                self.align.reset(yaw)
                self.aligned = True
                self.log.info("%s phone: its current heading is the robot's forward", self.side)
        engaged = bool(self.buttons[BTN_ENGAGE]) and stamp - self.buttons_stamp <= self.arm_params.pose_timeout
        self.emit(self.tracker.update(pose, engaged, stamp, self.align, translate=six_dof))
