"""Hand-held 6-DoF trackers (VR controllers, a phone) -> arm, gripper, base and torso commands.

Shared by the OpenVR device and the Quest-in-its-browser device (the phone uses the one-arm part,
hand_tracker.py). The input is the VR raw stream (vr_msgs.py): controller poses in the VR tracking
space (+y up, -z forward, +x right, metres) and Joy readings
axes = [trigger, grip, stick_x, stick_y], buttons = [grip, trigger, menu, stick/pad, a/x, b/y].
Parameters: vr_params.py.

Mapping (paper IV-A2):
- an arm moves only while its grip is held; each engage re-anchors (the first sample carries no
  motion, so pressing the grip again somewhere else never makes the robot jump);
- per-frame relative motion x gain, rotated from the VR space into the arm base frame
  (x forward, y left, z up = vr (-z, -x, +y)) after removing the operator's heading (`AxisAlignment`);
- trigger -> gripper (proportional: opening = 1 - trigger, or toggle on each press);
- left stick -> base (vx, vy), right stick -> base yaw and torso;
- the menu button makes the current heading of the headset (or of the controllers) "forward".
A controller that lost tracking (NaN pose) disengages its arm with one log line.
"""

import logging
import math
import threading
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..channel.schema import ARM_PARTS, GRIPPER_PARTS, SIDES, BaseCommand, GripperCommand, Sample, TorsoCommand
from .base import Device, DeviceError
from .hand_tracker import AxisAlignment, HandTracker, Pose, finite_pose, heading_of
from .vr_msgs import VR_RAW_TOPICS, pose_of_msg
from .vr_params import ArmMappingParams, VRMappingParams, vr_mapping

AXIS_TRIGGER, AXIS_GRIP, AXIS_STICK_X, AXIS_STICK_Y = range(4)
BTN_GRIP, BTN_TRIGGER, BTN_MENU, BTN_STICK, BTN_A_X, BTN_B_Y = range(6)
N_AXES, N_BUTTONS = 4, 6


Emit = Callable[[Sample], None]


# ------------------------------------------------------------------------------------ controllers
@dataclass
class JoyReading:
    axes: Tuple[float, ...]  # N_AXES, validated
    buttons: Tuple[int, ...]  # N_BUTTONS, 0/1
    stamp: float


def parse_joy(axes: Sequence[float], buttons: Sequence[int]) -> Tuple[Tuple[float, ...], Tuple[int, ...]]:
    """Validate one Joy reading of the contract; ValueError says what is wrong."""
    if len(axes) < N_AXES or len(buttons) < N_BUTTONS:
        raise ValueError(f"expected >= {N_AXES} axes and >= {N_BUTTONS} buttons, got {len(axes)} and "
                         f"{len(buttons)}")
    a = tuple(float(x) for x in list(axes)[:N_AXES])
    if not all(math.isfinite(x) for x in a):
        raise ValueError(f"non-finite axis value in {list(a)}")
    a = (min(1.0, max(0.0, a[0])), min(1.0, max(0.0, a[1])), min(1.0, max(-1.0, a[2])), min(1.0, max(-1.0, a[3])))
    b = tuple(1 if int(x) else 0 for x in list(buttons)[:N_BUTTONS])
    return a, b


def deadzone(x: float, dz: float) -> float:
    """Zero inside the dead zone, rescaled so full deflection is still 1."""
    if abs(x) <= dz:
        return 0.0
    return math.copysign((abs(x) - dz) / (1.0 - dz), x)


class VRMapper:
    """Both controllers (+ headset) of one operator -> channel samples for every part."""

    def __init__(self, source: str, params: VRMappingParams, emit: Emit, log: logging.Logger) -> None:
        self.source = source
        self.p = params
        self.emit = emit
        self.log = log
        self.align = AxisAlignment()
        self.arms = {s: HandTracker(s, source, params.arm, log) for s in SIDES}
        self.joy: Dict[str, Optional[JoyReading]] = {s: None for s in SIDES}
        self.poses: Dict[str, Optional[Pose]] = {s: None for s in SIDES}
        self.hmd: Optional[Pose] = None
        self.hmd_stamp = -math.inf
        self.gripper_closed = {s: False for s in SIDES}  # toggle mode state (starts open)
        self.trigger_down = {s: False for s in SIDES}
        self._bad_joy: Dict[str, int] = {s: 0 for s in SIDES}
        self._torso_stamp: Optional[float] = None

    # -- inputs
    def on_pose(self, side: str, pos: Sequence[float], quat: Sequence[float], stamp: float) -> None:
        pose = finite_pose(pos, quat)
        self.poses[side] = pose
        self.emit(self.arms[side].update(pose, self._grip_held(side, stamp), stamp, self.align))

    def on_hmd(self, pos: Sequence[float], quat: Sequence[float], stamp: float) -> None:
        pose = finite_pose(pos, quat)
        if pose is not None:
            self.hmd, self.hmd_stamp = pose, stamp

    def on_joy(self, side: str, axes: Sequence[float], buttons: Sequence[int], stamp: float) -> None:
        try:
            a, b = parse_joy(axes, buttons)
        except (TypeError, ValueError) as exc:
            self._bad_joy[side] += 1
            if self._bad_joy[side] == 1 or self._bad_joy[side] % 100 == 0:
                self.log.warning("%s controller: bad button/axis reading (%s); treating it as released "
                                 "(%d so far)", side, exc, self._bad_joy[side])
            self.joy[side] = None
            self.emit(self.arms[side].disengage(stamp, "bad controller reading"))
            self._emit_body(side, stamp)
            return
        prev = self.joy[side]
        self.joy[side] = JoyReading(a, b, stamp)
        if self.arms[side].engaged and not self._grip_held(side, stamp):
            self.emit(self.arms[side].disengage(stamp))  # release stops the arm now, not at the next pose
        if b[BTN_MENU] and not (prev is not None and prev.buttons[BTN_MENU]):
            self.reset_alignment(stamp)
        self._emit_gripper(side, a, stamp)
        self._emit_body(side, stamp)

    # -- derived
    def _fresh_joy(self, side: str, stamp: float) -> Optional[JoyReading]:
        j = self.joy[side]
        if j is None or stamp - j.stamp > self.p.joy_timeout:
            return None
        return j

    def _grip_held(self, side: str, stamp: float) -> bool:
        j = self._fresh_joy(side, stamp)
        return j is not None and (bool(j.buttons[BTN_GRIP]) or j.axes[AXIS_GRIP] >= self.p.grip_threshold)

    def _emit_gripper(self, side: str, a: Tuple[float, ...], stamp: float) -> None:
        trigger = a[AXIS_TRIGGER]
        if self.p.gripper_mode == "proportional":
            opening = 1.0 - trigger
        else:
            if not self.trigger_down[side] and trigger >= self.p.trigger_press:
                self.trigger_down[side] = True
                self.gripper_closed[side] = not self.gripper_closed[side]
            elif self.trigger_down[side] and trigger <= self.p.trigger_release:
                self.trigger_down[side] = False
            opening = 0.0 if self.gripper_closed[side] else 1.0
        self.emit(GripperCommand(side=side, opening=opening, source=self.source, stamp=stamp))

    def _stick(self, side: str, stamp: float) -> Tuple[float, float]:
        j = self._fresh_joy(side, stamp)
        if j is None:
            return 0.0, 0.0
        dz = self.p.stick_deadzone
        return deadzone(j.axes[AXIS_STICK_X], dz), deadzone(j.axes[AXIS_STICK_Y], dz)

    def _emit_body(self, side: str, stamp: float) -> None:
        lx, ly = self._stick("left", stamp)
        rx, ry = self._stick("right", stamp)
        vmax = self.p.base_max_vel
        self.emit(BaseCommand(twist=np.array([ly * vmax[0], -lx * vmax[1], -rx * vmax[2]]), source=self.source,
                              stamp=stamp))
        if side == "right":
            prev = self._torso_stamp
            dt = 0.0 if prev is None else min(max(stamp - prev, 0.0), 0.1)  # a gap never becomes a big step
            self._torso_stamp = stamp
            self.emit(TorsoCommand(source=self.source, delta=ry * self.p.torso_speed * dt, stamp=stamp))

    def reset_alignment(self, stamp: float) -> None:
        """The operator's current heading becomes the robot's forward."""
        yaws: List[float] = []
        if self.hmd is not None and stamp - self.hmd_stamp < 0.5:
            y = heading_of(self.hmd[1])
            if y is not None:
                yaws.append(y)
        if not yaws:
            yaws = [y for y in (heading_of(p[1]) for p in self.poses.values() if p is not None) if y is not None]
        if not yaws:
            self.log.warning("axis alignment not reset: no tracked headset or controller pointing forward")
            return
        yaw = math.atan2(sum(math.sin(y) for y in yaws), sum(math.cos(y) for y in yaws))
        self.align.reset(yaw)
        self.log.info("axis alignment reset: the operator's heading (%.0f deg in VR space) is now the robot's "
                      "forward", math.degrees(yaw))


# ------------------------------------------------------------------------------------ raw stream
class VRStream:
    """The parser of the VR raw stream: one raw message -> the mapper (live and replay alike)."""

    def __init__(self, mapper: VRMapper, log: logging.Logger) -> None:
        self.mapper = mapper
        self.log = log

    def handle(self, topic: str, msg: Any, stamp: float) -> None:
        side, _, what = topic.partition("/")
        try:
            if what == "pose" and side in SIDES:
                pos, quat = pose_of_msg(msg)
                self.mapper.on_pose(side, pos, quat, stamp)
            elif what == "joy" and side in SIDES:
                self.mapper.on_joy(side, list(msg.axes), list(msg.buttons), stamp)
            elif topic == "hmd/pose":
                pos, quat = pose_of_msg(msg)
                self.mapper.on_hmd(pos, quat, stamp)
            else:
                raise DeviceError(f"not a VR raw topic: {topic!r}; expected one of {', '.join(VR_RAW_TOPICS)}")
        except AttributeError as exc:
            raise DeviceError(f"VR raw topic {topic}: not a {VR_RAW_TOPICS.get(topic, 'known')} message "
                              f"({type(msg).__name__}: {exc})") from exc


__all__ = ["VR_RAW_TOPICS", "ArmMappingParams", "AxisAlignment", "HandTracker", "JoyReading", "Pose", "VRMapper",
           "VRMappingParams", "VRStream", "VRStreamDevice", "deadzone", "finite_pose", "heading_of", "parse_joy"]


class VRStreamDevice(Device):
    """A device whose readings are the VR raw stream (OpenVR, the Quest in its browser): the mapping
    from its validated params, the mapper, and the parser every reading (live or recorded) goes through."""

    drives = frozenset(ARM_PARTS + GRIPPER_PARTS + ("base", "torso"))
    RAW_TOPICS = dict(VR_RAW_TOPICS)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.values = self.read_params()
        self.mapping = vr_mapping(self.values)
        self.mapper = VRMapper(self.name, self.mapping, self.emit, self.log)
        self.stream = VRStream(self.mapper, self.log)
        self._lock = threading.Lock()

    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        with self._lock:
            self.stream.handle(topic, msg, stamp)
