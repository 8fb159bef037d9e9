"""Hand-held 6-DoF trackers (VR controllers, a phone) -> arm, gripper, base and torso commands.

Shared by the OpenVR device, the Quest-in-its-browser device and the phone. The input is the VR raw
stream (see /telemoma/raw/vr/... in docs and `VR_RAW_TOPICS`): controller poses in the VR tracking
space (+y up, -z forward, +x right, metres) and Joy readings
axes = [trigger, grip, stick_x, stick_y], buttons = [grip, trigger, menu, stick/pad, a/x, b/y].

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
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Set, Tuple

import numpy as np

from ..channel.schema import (
    MAX_DELTA_M,
    SIDES,
    ArmCommand,
    BaseCommand,
    GripperCommand,
    Sample,
    TorsoCommand,
)
from ..frames import matrix_from_quat, quat_conjugate, quat_multiply, rotvec_from_quat
from .base import DeviceError

# The VR raw stream contract (topics relative to /telemoma/raw/<kind>/).
VR_RAW_TOPICS: Dict[str, str] = {
    "left/pose": "geometry_msgs/PoseStamped",
    "right/pose": "geometry_msgs/PoseStamped",
    "left/joy": "sensor_msgs/Joy",
    "right/joy": "sensor_msgs/Joy",
    "hmd/pose": "geometry_msgs/PoseStamped",
}
VR_FRAME = "vr_world"
AXIS_TRIGGER, AXIS_GRIP, AXIS_STICK_X, AXIS_STICK_Y = range(4)
BTN_GRIP, BTN_TRIGGER, BTN_MENU, BTN_STICK, BTN_A_X, BTN_B_Y = range(6)
N_AXES, N_BUTTONS = 4, 6

# Robot arm base frame (x forward, y left, z up) from the VR tracking space (x right, y up, -z forward).
VR_TO_ROBOT = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
# Keep every emitted delta clearly inside the schema's sanity bound.
_DELTA_SAFETY_M = 0.9 * MAX_DELTA_M

Emit = Callable[[Sample], None]
Pose = Tuple[np.ndarray, np.ndarray]  # position (3,), unit quaternion x, y, z, w


# ------------------------------------------------------------------------------------ params
class ParamReader:
    """Typed, range-checked reads of a device's `params:`; unknown keys are an error (typos)."""

    def __init__(self, device: str, params: Mapping[str, Any], extra_allowed: Sequence[str] = ()) -> None:
        self.device = device
        self.params = dict(params)
        self.used: Set[str] = set(extra_allowed)

    def _error(self, key: str, what: str) -> DeviceError:
        return DeviceError(f"device {self.device}: params.{key}: {what}, got {self.params[key]!r}")

    def number(self, key: str, default: float, lo: float, hi: float) -> float:
        self.used.add(key)
        if key not in self.params:
            return float(default)
        v = self.params[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
            raise self._error(key, f"expected a number in [{lo}, {hi}]")
        return float(v)

    def vector(self, key: str, default: Sequence[float], lo: float, hi: float) -> Tuple[float, ...]:
        self.used.add(key)
        if key not in self.params:
            return tuple(float(x) for x in default)
        v = self.params[key]
        ok = isinstance(v, list) and len(v) == len(default) and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and lo <= x <= hi
            for x in v)
        if not ok:
            raise self._error(key, f"expected a list of {len(default)} numbers in [{lo}, {hi}]")
        return tuple(float(x) for x in v)

    def choice(self, key: str, default: str, options: Sequence[str]) -> str:
        self.used.add(key)
        if key not in self.params:
            return default
        v = self.params[key]
        if v not in options:
            raise self._error(key, f"expected one of {', '.join(options)}")
        return str(v)

    def flag(self, key: str, default: bool) -> bool:
        self.used.add(key)
        v = self.params.get(key, default)
        if not isinstance(v, bool):
            raise self._error(key, "expected true or false")
        return v

    def text(self, key: str, default: Optional[str]) -> Optional[str]:
        self.used.add(key)
        v = self.params.get(key, default)
        if v is not None and not isinstance(v, str):
            raise self._error(key, "expected a string")
        return v

    def finish(self) -> None:
        unknown = sorted(set(self.params) - self.used)
        if unknown:
            raise DeviceError(f"device {self.device}: unknown params {', '.join(unknown)}; "
                              f"allowed: {', '.join(sorted(self.used))}")


# Params every device accepts for replaying a recording (devices/replay.py).
REPLAY_PARAMS = ("source", "bag", "topic_prefix", "rate", "loop")


@dataclass(frozen=True)
class ArmMappingParams:
    gain: float = 1.0  # robot metres per hand metre
    rot_gain: float = 1.0  # robot radians per hand radian
    pose_timeout: float = 0.25  # s without a pose while engaged: re-anchor on the next one
    max_jump_m: float = 0.15  # a per-frame hand jump larger than this is a tracking glitch
    max_jump_rad: float = 1.0

    @classmethod
    def read(cls, r: ParamReader) -> "ArmMappingParams":
        return cls(
            gain=r.number("gain", cls.gain, 0.0, 10.0),
            rot_gain=r.number("rot_gain", cls.rot_gain, 0.0, 5.0),
            pose_timeout=r.number("pose_timeout", cls.pose_timeout, 0.02, 5.0),
            max_jump_m=r.number("max_jump_m", cls.max_jump_m, 0.001, 0.4),
            max_jump_rad=r.number("max_jump_rad", cls.max_jump_rad, 0.01, 3.0),
        )


@dataclass(frozen=True)
class VRMappingParams:
    arm: ArmMappingParams = ArmMappingParams()
    gripper_mode: str = "proportional"  # or "toggle"
    grip_threshold: float = 0.5  # grip axis value that counts as held (the grip button always does)
    trigger_press: float = 0.6  # toggle mode: hysteresis thresholds of a trigger "click"
    trigger_release: float = 0.4
    stick_deadzone: float = 0.15
    base_max_vel: Tuple[float, float, float] = (0.3, 0.3, 0.6)  # full stick: vx, vy (m/s), wz (rad/s)
    torso_speed: float = 0.05  # m/s at full right stick
    joy_timeout: float = 0.25  # s: an older grip/stick reading counts as released

    @classmethod
    def read(cls, r: ParamReader) -> "VRMappingParams":
        p = cls(
            arm=ArmMappingParams.read(r),
            gripper_mode=r.choice("gripper_mode", cls.gripper_mode, ("proportional", "toggle")),
            grip_threshold=r.number("grip_threshold", cls.grip_threshold, 0.05, 1.0),
            trigger_press=r.number("trigger_press", cls.trigger_press, 0.05, 1.0),
            trigger_release=r.number("trigger_release", cls.trigger_release, 0.0, 0.95),
            stick_deadzone=r.number("stick_deadzone", cls.stick_deadzone, 0.0, 0.9),
            base_max_vel=r.vector("base_max_vel", cls.base_max_vel, 0.0, 2.0),  # type: ignore[arg-type]
            torso_speed=r.number("torso_speed", cls.torso_speed, 0.0, 0.5),
            joy_timeout=r.number("joy_timeout", cls.joy_timeout, 0.02, 5.0),
        )
        if p.trigger_release >= p.trigger_press:
            raise DeviceError(f"device {r.device}: params.trigger_release ({p.trigger_release}) must be "
                              f"below trigger_press ({p.trigger_press})")
        return p


# ------------------------------------------------------------------------------------ frames
def _rot_y(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def heading_of(quat: np.ndarray) -> Optional[float]:
    """Yaw about +y of where a tracked device points (-z; +y when held flat), or None if vertical."""
    m = matrix_from_quat(quat)
    for axis in (-m[:, 2], m[:, 1]):
        if math.hypot(axis[0], axis[2]) > 0.3:
            return math.atan2(-axis[0], -axis[2])
    return None


class AxisAlignment:
    """Which way is "forward" in the VR space: the operator's heading when it was last reset."""

    def __init__(self) -> None:
        self.yaw = 0.0
        self.to_robot = VR_TO_ROBOT.copy()

    def reset(self, yaw: float) -> None:
        self.yaw = float(math.atan2(math.sin(yaw), math.cos(yaw)))
        # v_robot = VR_TO_ROBOT @ Ry(yaw)^T @ v_vr: the heading direction becomes robot +x.
        self.to_robot = VR_TO_ROBOT @ _rot_y(self.yaw).T


def finite_pose(pos: Sequence[float], quat: Sequence[float]) -> Optional[Pose]:
    """(position, unit quaternion), or None for a lost/garbage reading (NaN, zero quaternion)."""
    p = np.asarray(pos, dtype=np.float64)
    q = np.asarray(quat, dtype=np.float64)
    if p.shape != (3,) or q.shape != (4,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        return None
    n = float(np.linalg.norm(q))
    if n < 0.5 or n > 1.5 or float(np.max(np.abs(p))) > 100.0:
        return None
    return p, q / n


# ------------------------------------------------------------------------------------ one arm
class ArmTracker:
    """One hand-held tracker driving one arm with deadman, re-anchoring and gains."""

    def __init__(self, side: str, source: str, params: ArmMappingParams, log: logging.Logger) -> None:
        self.side = side
        self.source = source
        self.p = params
        self.log = log
        self.prev: Optional[Pose] = None  # the pose the last emitted delta ended at
        self.prev_stamp = -math.inf
        self.engaged = False
        self.lost = False
        self.glitches = 0

    def _cmd(self, engaged: bool, delta: Optional[np.ndarray], stamp: float) -> ArmCommand:
        return ArmCommand(side=self.side, source=self.source, delta=np.zeros(6) if delta is None else delta,
                          engaged=engaged, stamp=stamp)

    def disengage(self, stamp: float, reason: str = "") -> ArmCommand:
        if self.engaged and reason:
            self.log.warning("%s arm disengaged: %s", self.side, reason)
        self.engaged = False
        self.prev = None
        return self._cmd(False, None, stamp)

    def update(self, pose: Optional[Pose], want_engaged: bool, stamp: float, align: AxisAlignment,
               translate: bool = True) -> ArmCommand:
        """One tracker reading -> the arm's command. `pose` None = tracking lost."""
        if pose is None:
            if not self.lost:
                self.log.warning("%s tracker lost tracking (no valid pose): %s arm disengaged until it is "
                                 "tracked again", self.side, self.side)
                self.lost = True
            return self.disengage(stamp)
        if self.lost:
            self.log.info("%s tracker is tracked again; hold the grip to move the %s arm", self.side, self.side)
            self.lost = False
        if not want_engaged:
            return self.disengage(stamp)
        pos, quat = pose
        gap = stamp - self.prev_stamp > self.p.pose_timeout
        self.prev_stamp = stamp
        if not self.engaged or self.prev is None or gap:
            # (re-)anchor: this reading is the new reference, it carries no motion
            self.engaged, self.prev = True, (pos, quat)
            return self._cmd(True, None, stamp)
        ppos, pquat = self.prev
        dp_vr = (pos - ppos) if translate else np.zeros(3)
        dq = quat_multiply(quat, quat_conjugate(pquat))
        dr_vr = rotvec_from_quat(dq)
        dp = self.p.gain * (align.to_robot @ dp_vr)
        dr = self.p.rot_gain * (align.to_robot @ dr_vr)
        self.prev = (pos, quat)
        if (np.linalg.norm(dp_vr) > self.p.max_jump_m or np.linalg.norm(dr_vr) > self.p.max_jump_rad
                or np.linalg.norm(dp) > _DELTA_SAFETY_M or np.linalg.norm(dr) > math.pi):
            self.glitches += 1
            if self.glitches == 1 or self.glitches % 100 == 0:
                self.log.warning("%s tracker jumped %.3f m / %.2f rad in one frame (tracking glitch, %d so "
                                 "far): re-anchored, the arm does not follow the jump", self.side,
                                 float(np.linalg.norm(dp_vr)), float(np.linalg.norm(dr_vr)), self.glitches)
            return self._cmd(True, None, stamp)
        return self._cmd(True, np.concatenate([dp, dr]), stamp)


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
        self.arms = {s: ArmTracker(s, source, params.arm, log) for s in SIDES}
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
def load_raw_message_types() -> None:
    """Import the message classes up front, so the first live reading is not delayed by it."""
    import genpy  # noqa: F401
    from geometry_msgs.msg import PoseStamped  # noqa: F401
    from sensor_msgs.msg import Joy  # noqa: F401


def pose_msg(pos: Sequence[float], quat: Sequence[float], frame: str = VR_FRAME, wall: Optional[float] = None) -> Any:
    """A geometry_msgs/PoseStamped of the raw stream (NaN position = lost tracking)."""
    from genpy import Time
    from geometry_msgs.msg import PoseStamped

    m = PoseStamped()
    m.header.frame_id = frame
    if wall is not None:
        m.header.stamp = Time.from_sec(wall)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in quat)
    return m


def joy_msg(axes: Sequence[float], buttons: Sequence[int], wall: Optional[float] = None) -> Any:
    from genpy import Time
    from sensor_msgs.msg import Joy

    m = Joy()
    if wall is not None:
        m.header.stamp = Time.from_sec(wall)
    m.axes = [float(a) for a in axes]
    m.buttons = [int(b) for b in buttons]
    return m


def pose_of_msg(msg: Any) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
    """Position and orientation of a PoseStamped (a live or a recorded one: same attributes)."""
    p, o = msg.pose.position, msg.pose.orientation
    return (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)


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
