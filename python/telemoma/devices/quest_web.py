"""A Meta Quest in its own browser: WebXR immersive-vr, no SteamVR, no cable, no sideloaded app.

Open https://<robot-pc>:<port>/quest in the Quest's browser and press "Enter VR". The page streams the
headset pose and both controllers' grip poses with their xr-standard gamepad state (or, with hand
tracking, the wrist pose and finger tips) over the same WebSocket server as the phone. Each frame is
turned into the VR raw stream (vr_msgs.VR_RAW_TOPICS, recorded under /telemoma/raw/quest_web/) and
parsed exactly like OpenVR's, so the mapping (grip = deadman, trigger = gripper, sticks = base/torso,
menu = re-align) is the same:

- gamepad (xr-standard): trigger = buttons[0], grip = buttons[1], stick = axes[2], -axes[3] (the
  gamepad's y is + down), stick press = buttons[3], A/X = buttons[4], B/Y = buttons[5]; "menu" is
  B/Y, as with Touch controllers through SteamVR (the Quest keeps its own menu button);
- hands: grip = thumb-middle pinch, trigger = thumb-index pinch, no sticks.

The page's episode buttons (Rec / Success / Failure / Discard, outside the VR view) send one
`episode` message per click; it becomes the raw topic `episode` (sensor_msgs/Joy, buttons = [start,
success, failure, discard]: a press, then a release), which drives recording (telemoma.record) and
is recorded and replayed like the rest of the stream.

    params: port, host, token, cert_dir, silence_ms, max_age_ms, max_rate_hz, burst, max_connections...
    (as the phone) + every key of vr_params.VRMappingParams (gain, gripper_mode, base_max_vel, ...)

A disconnect, silence or a late/invalid message disengages both arms and stops the base at once
(BaseCommand.stop: not ramped down), and the base then waits for the sticks to return to neutral.
"""

import math
from typing import Any, List, Tuple

import numpy as np

from ..channel.schema import SIDES, BaseCommand
from .base import REPLAY_PARAMS, Probe
from .vr_mapping import VRStreamDevice
from .vr_msgs import VR_RAW_TOPICS, joy_msg, pose_msg
from .vr_params import VR_MAPPING
from .web.endpoint import probe_web
from .web.params import WEB_PARAMS, ServedEndpoint, configure_endpoint, server_settings
from .web.protocol import EPISODE_EVENTS, EpisodeButton, Message, XRFrame, XRInput, hand_pinch

_NAN_POS = np.full(3, math.nan)
_NO_ROT = np.array([0.0, 0.0, 0.0, 1.0])
PARAMS = WEB_PARAMS + VR_MAPPING + REPLAY_PARAMS
EPISODE_TOPIC = "episode"  # raw topic of the page's episode buttons (Joy buttons in EPISODE_EVENTS order)


def _at(values: Tuple[float, ...], i: int) -> float:
    return values[i] if i < len(values) else 0.0


def joy_from_xr(inp: XRInput) -> Tuple[List[float], List[int]]:
    """xr-standard gamepad (or hand pinches) -> the contract's Joy axes and buttons."""
    if inp.hand is not None and not inp.buttons:
        trigger, grip = hand_pinch(inp.hand, "index"), hand_pinch(inp.hand, "middle")
        return [trigger, grip, 0.0, 0.0], [int(grip >= 0.5), int(trigger >= 0.5), 0, 0, 0, 0]
    b, a = inp.buttons, inp.axes
    sx, sy = (_at(a, 2), -_at(a, 3)) if len(a) >= 4 else (_at(a, 0), -_at(a, 1))
    trigger, grip = _at(b, 0), _at(b, 1)
    pressed = [int(_at(b, i) >= 0.5) for i in range(6)]
    return [trigger, grip, sx, sy], [pressed[1], pressed[0], pressed[5], pressed[3], pressed[4], pressed[5]]


def pose_from_xr(inp: XRInput) -> Tuple[np.ndarray, np.ndarray]:
    pose = inp.pose if inp.pose is not None else (inp.hand.wrist if inp.hand is not None else None)
    if pose is None:
        return _NAN_POS, _NO_ROT  # not tracked this frame: the parser disengages the arm
    return pose.position, pose.orientation


class QuestWebDevice(VRStreamDevice, ServedEndpoint):
    kind = "quest_web"
    role = "quest"
    PARAMS = PARAMS
    RAW_TOPICS = dict(VR_RAW_TOPICS, **{EPISODE_TOPIC: "sensor_msgs/Joy"})

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.server_settings = server_settings(self.values)
        configure_endpoint(self, self.values)
        self.side = None
        self.frames = 0
        self.episode_presses = 0

    @classmethod
    def probe(cls) -> Probe:
        return probe_web(cls.kind, "quest")

    def start(self) -> None:
        self.log.info("Quest: open %s in the Quest's browser and press Enter VR", self.serve("/quest"))

    def stop(self) -> None:
        self.stop_serving()

    def on_message(self, msg: Message, stamp: float) -> None:
        if isinstance(msg, EpisodeButton):
            self.log.info("Quest page: episode button %r", msg.event)
            self.handle_raw(EPISODE_TOPIC, joy_msg([], [int(e == msg.event) for e in EPISODE_EVENTS]), stamp)
            self.handle_raw(EPISODE_TOPIC, joy_msg([], [0] * len(EPISODE_EVENTS)), stamp)  # released
            return
        assert isinstance(msg, XRFrame)
        if msg.head is not None:
            self.handle_raw("hmd/pose", pose_msg(msg.head.position, msg.head.orientation), stamp)
        for side, inp in msg.inputs.items():
            axes, buttons = joy_from_xr(inp)
            self.handle_raw(f"{side}/joy", joy_msg(axes, buttons), stamp)
            pos, quat = pose_from_xr(inp)
            self.handle_raw(f"{side}/pose", pose_msg(pos, quat), stamp)
        self.frames += 1

    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        if topic == EPISODE_TOPIC:
            self.episode_presses += int(any(getattr(msg, "buttons", ()) or ()))
            return  # episode buttons drive the recorder (its tap), not the robot
        super().handle_raw(topic, msg, stamp)

    def on_silent(self, reason: str, stamp: float) -> None:
        # (the server has logged why)
        with self._lock:
            for side in SIDES:
                self.mapper.joy[side] = None  # no fresh grip: nothing re-engages until the Quest sends again
                self.emit(self.mapper.arms[side].disengage(stamp))
            # a lost stream is a stop, not a command to smooth: the robot zeroes the base at once
            self.emit(BaseCommand(twist=np.zeros(3), source=self.name, stamp=stamp, stop=True))
