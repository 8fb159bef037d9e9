"""The action and observation structures of the teleoperation channel.

Units are SI; arm deltas are expressed in the arm's base frame, base twists in base_footprint
(REP-103/105). Every part command carries the (monotonic) time it was produced and the name of the
device that produced it. Construction validates: a NaN, a wrong shape or an out-of-range value
raises InvalidCommand naming the field and the value, so bad values never reach a robot.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple, Type, TypeVar, Union

import numpy as np

from .. import clock as _clock
from ..errors import TelemomaError

ARM_PARTS = ("left_arm", "right_arm")
GRIPPER_PARTS = ("left_gripper", "right_gripper")
PARTS = ARM_PARTS + GRIPPER_PARTS + ("base", "torso", "head")
SIDES = ("left", "right")
_ARM_PARTS = {"left": "left_arm", "right": "right_arm"}


class InvalidCommand(TelemomaError, ValueError):
    """A command or observation value that must not reach a robot."""


# The channel's clock: the process's current clock (telemoma.clock; monotonic seconds, immune to
# wall-clock jumps, or virtual time in an offline replay). clock.now itself: read several times a tick.
now = _clock.now


def _checked(name: str, value: Sequence[float], n: int, limit: Optional[float] = None) -> Tuple[np.ndarray, list]:
    """`value` as a new read-only float64 vector of length n, and its values as Python floats; raises
    InvalidCommand for a wrong shape, a non-finite value or one beyond `limit`. The checks run on the
    floats: for the 3-7 values of a command that is several times faster than numpy's reductions."""
    try:
        arr = np.array(value, dtype=np.float64)  # a copy: the caller may change its array afterwards
    except (TypeError, ValueError) as exc:
        raise InvalidCommand(f"{name}: not a numeric vector ({value!r})") from exc
    if arr.shape != (n,):
        raise InvalidCommand(f"{name}: expected {n} values, got shape {arr.shape} ({value!r})")
    vals = arr.tolist()
    if not all(map(math.isfinite, vals)):
        raise InvalidCommand(f"{name}: non-finite value in {vals}")
    if limit is not None and vals and max(map(abs, vals)) > limit:
        raise InvalidCommand(f"{name}: {vals} exceeds the sanity bound |x| <= {limit}")
    arr.setflags(write=False)
    return arr, vals


def _vector(name: str, value: Sequence[float], n: int, limit: Optional[float] = None) -> np.ndarray:
    return _checked(name, value, n, limit)[0]


def _scalar(name: str, value: float, lo: float = -math.inf, hi: float = math.inf) -> float:
    if value.__class__ is float and lo <= value <= hi and value - value == 0.0:
        return value  # a finite float in range: what the checks below return, without them
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidCommand(f"{name}: expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidCommand(f"{name}: non-finite value {v}")
    if v < lo or v > hi:
        raise InvalidCommand(f"{name}: {v} is outside [{lo}, {hi}]")
    return v


def _quat(name: str, value: Sequence[float]) -> np.ndarray:
    q, (x, y, z, w) = _checked(name, value, 4)
    n = math.sqrt(x * x + y * y + z * z + w * w)  # floats: the same bits on every CPU (BLAS's dot is not)
    if abs(n - 1.0) > 1e-3:
        raise InvalidCommand(f"{name}: quaternion {[x, y, z, w]} is not unit length (norm {n:.6f})")
    out = np.array((x / n, y / n, z / n, w / n))  # what q / n gives, without a ufunc call
    out.setflags(write=False)
    return out


def _stamp(part: str, stamp: Optional[float], source: str) -> float:
    """The sample's stamp (now when None), checked, and its device name checked."""
    if not isinstance(source, str) or not source:
        raise InvalidCommand(f"{part}.source: a device name is required, got {source!r}")
    if stamp is None:
        return now()
    if stamp.__class__ is float and 0.0 <= stamp < math.inf:
        return stamp  # what _scalar returns for a finite float >= 0, without building the field name
    return _scalar(f"{part}.stamp", stamp, 0.0)


_C = TypeVar("_C")


def _sample(cls: Type[_C]) -> Type[_C]:
    """A frozen dataclass whose __init__ fills the instance __dict__ directly. The generated one calls
    object.__setattr__ once per field: about half of a per-tick sample's construction time. Same
    signature and defaults; __post_init__ (the validation) runs as before; fields stay read-only."""
    cls = dataclass(frozen=True)(cls)
    fields = dataclasses.fields(cls)
    defaults = {f"_d_{f.name}": f.default for f in fields if f.default is not dataclasses.MISSING}
    params = ", ".join(f.name if f"_d_{f.name}" not in defaults else f"{f.name}=_d_{f.name}" for f in fields)
    body = "\n".join(f"    d[{f.name!r}] = {f.name}" for f in fields)
    src = f"def __init__(self, {params}):\n    d = self.__dict__\n{body}\n    self.__post_init__()\n"
    ns: Dict[str, object] = {}
    exec(src, dict(defaults), ns)  # code from our own field names, as dataclasses itself makes it
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"  # type: ignore[attr-defined]
    cls.__init__ = init  # type: ignore[misc]
    return cls


# Sanity bounds on a single command: far beyond any legal motion, they catch unit and parsing errors
# (mm sent as m, degrees as rad). Per-robot limits are applied later by the channel.
MAX_DELTA_M = 0.5
MAX_DELTA_RAD = math.pi
MAX_TWIST = 5.0


@_sample
class ArmCommand:
    """One arm's end-effector motion. Exactly one of delta / pose / joints is set.

    delta: (dx, dy, dz, rx, ry, rz) since the device's previous sample, in the arm base frame.
    pose:  absolute target (x, y, z, qx, qy, qz, qw) in the arm base frame.
    joints: joint-space target (the robot checks the length).
    engaged: the operator's deadman for this arm (VR grip held, hand visible, key held). A rising
    edge re-anchors: the robot target restarts from the measured end-effector pose.
    """

    side: str
    source: str
    delta: Optional[np.ndarray] = None
    pose: Optional[np.ndarray] = None
    joints: Optional[np.ndarray] = None
    engaged: bool = True
    stamp: Optional[float] = None

    def __post_init__(self) -> None:
        # Fields are set through __dict__: what object.__setattr__ does on a frozen dataclass, cheaper.
        fields = self.__dict__
        if self.side not in SIDES:
            raise InvalidCommand(f"arm side: unknown side {self.side!r}; expected one of {SIDES}")
        part = _ARM_PARTS[self.side]
        fields["stamp"] = _stamp(part, self.stamp, self.source)
        delta = self.delta
        if (delta is not None) + (self.pose is not None) + (self.joints is not None) != 1:
            given = [n for n in ("delta", "pose", "joints") if getattr(self, n) is not None]
            raise InvalidCommand(f"{part}: exactly one of delta, pose, joints must be set (got {given})")
        if delta is not None:
            d, v = _checked(part + ".delta", delta, 6)
            x, y, z, rx, ry, rz = v
            if math.sqrt(x * x + y * y + z * z) > MAX_DELTA_M:
                raise InvalidCommand(f"{part}.delta: translation {v[:3]} m exceeds {MAX_DELTA_M} m")
            if math.sqrt(rx * rx + ry * ry + rz * rz) > MAX_DELTA_RAD:
                raise InvalidCommand(f"{part}.delta: rotation {v[3:]} rad exceeds pi")
            fields["delta"] = d
        if self.pose is not None:
            p = _vector(f"{part}.pose", self.pose, 7, limit=10.0)
            q = _quat(f"{part}.pose.orientation", p[3:])
            full = np.concatenate([p[:3], q])
            full.setflags(write=False)
            object.__setattr__(self, "pose", full)
        if self.joints is not None:
            j = np.array(self.joints, dtype=np.float64).ravel()
            object.__setattr__(self, "joints", _vector(f"{part}.joints", j, j.size, limit=10.0))
        if self.engaged.__class__ is not bool:
            if not isinstance(self.engaged, (bool, np.bool_)):
                raise InvalidCommand(f"{part}.engaged: expected a bool, got {self.engaged!r}")
            fields["engaged"] = bool(self.engaged)

    @property
    def part(self) -> str:
        return _ARM_PARTS[self.side]


@_sample
class GripperCommand:
    """Gripper opening in [0, 1] (1 = fully open)."""

    side: str
    opening: float
    source: str
    stamp: Optional[float] = None

    def __post_init__(self) -> None:
        if self.side not in SIDES:
            raise InvalidCommand(f"gripper side: unknown side {self.side!r}; expected one of {SIDES}")
        part = f"{self.side}_gripper"
        t = _stamp(part, self.stamp, self.source)
        object.__setattr__(self, "stamp", t)
        object.__setattr__(self, "opening", _scalar(f"{part}.opening", self.opening, 0.0, 1.0))

    @property
    def part(self) -> str:
        return f"{self.side}_gripper"


@_sample
class BaseCommand:
    """Base twist (vx, vy, wz) in m/s and rad/s in base_footprint.

    stop: the device lost its operator (disconnect, silence): the base stops at once, not ramped down
    like a zero twist, and moves again only after the device's input has returned to neutral."""

    twist: np.ndarray
    source: str
    stamp: Optional[float] = None
    stop: bool = False
    part = "base"

    def __post_init__(self) -> None:
        fields = self.__dict__
        fields["stamp"] = _stamp("base", self.stamp, self.source)
        fields["twist"] = _checked("base.twist", self.twist, 3, limit=MAX_TWIST)[0]
        if self.stop.__class__ is not bool or (self.stop and np.any(self.twist != 0)):
            raise InvalidCommand(f"base.stop: expected true or false, with a zero twist when true, got {self.stop!r}")


@_sample
class TorsoCommand:
    """Torso height change in m since the device's previous sample (or an absolute height)."""

    source: str
    delta: Optional[float] = None
    height: Optional[float] = None
    stamp: Optional[float] = None
    part = "torso"

    def __post_init__(self) -> None:
        fields = self.__dict__
        fields["stamp"] = _stamp("torso", self.stamp, self.source)
        if (self.delta is None) == (self.height is None):
            raise InvalidCommand("torso: exactly one of delta, height must be set")
        if self.delta is not None:
            fields["delta"] = _scalar("torso.delta", self.delta, -MAX_DELTA_M, MAX_DELTA_M)
        if self.height is not None:
            fields["height"] = _scalar("torso.height", self.height, -2.0, 2.0)


@_sample
class HeadCommand:
    """Head pan/tilt in rad: a change since the previous sample (relative) or absolute angles."""

    pan: float
    tilt: float
    source: str
    relative: bool = True
    stamp: Optional[float] = None
    part = "head"

    def __post_init__(self) -> None:
        t = _stamp("head", self.stamp, self.source)
        object.__setattr__(self, "stamp", t)
        object.__setattr__(self, "pan", _scalar("head.pan", self.pan, -2 * math.pi, 2 * math.pi))
        object.__setattr__(self, "tilt", _scalar("head.tilt", self.tilt, -2 * math.pi, 2 * math.pi))


@_sample
class SafetySignal:
    """Emergency stop and deadman signals from any device (key, button, CAN box, pedal)."""

    source: str
    estop: bool = False
    reset: bool = False  # an explicit operator reset releases the e-stop latch
    deadman: Optional[bool] = None  # None: this sample says nothing about the deadman
    # per-arm engage buttons on safety hardware: ("left",) = only the left arm may move; None = no say
    arms_enabled: Optional[Tuple[str, ...]] = None
    gated_arms: Tuple[str, ...] = ()  # the arms this device has an engage button for
    stamp: Optional[float] = None
    part = "safety"

    def __post_init__(self) -> None:
        t = _stamp("safety", self.stamp, self.source)
        object.__setattr__(self, "stamp", t)
        for name in ("arms_enabled", "gated_arms"):
            v = getattr(self, name)
            if v is None:
                continue
            v = tuple(v)
            bad = [a for a in v if a not in SIDES]
            if bad:
                raise InvalidCommand(f"safety.{name}: unknown arm side(s) {bad}; expected {SIDES}")
            object.__setattr__(self, name, v)


PartCommand = Union[ArmCommand, GripperCommand, BaseCommand, TorsoCommand, HeadCommand]
Sample = Union[ArmCommand, GripperCommand, BaseCommand, TorsoCommand, HeadCommand, SafetySignal]


# ---------------------------------------------------------------------------------------------
# Consolidated per-tick action (what the robot interface receives)


_ZERO6 = np.zeros(6)
_ZERO6.setflags(write=False)


@dataclass
class ArmAction:
    """What one arm does this tick. mode: 'hold' | 'delta' | 'pose' | 'joints'."""

    mode: str = "hold"
    delta: np.ndarray = field(default_factory=lambda: _ZERO6)  # shared and read-only: replaced, never written
    pose: Optional[np.ndarray] = None
    joints: Optional[np.ndarray] = None
    engaged: bool = False
    reanchor: bool = False  # engaged rose this tick: restart the target from the measured pose
    clamped: bool = False  # the delta was cut to the per-tick step limit
    source: str = ""
    stamp: float = 0.0


@dataclass
class Action:
    """One control tick's consolidated command. Missing parts have already fallen back."""

    stamp: float
    arms: Dict[str, ArmAction]  # side -> ArmAction
    grippers: Dict[str, Optional[float]]  # side -> opening in [0, 1], None = keep
    base: np.ndarray  # (vx, vy, wz)
    torso_delta: float = 0.0
    torso_height: Optional[float] = None
    head: Optional[Tuple[float, float, bool]] = None  # (pan, tilt, relative)
    estopped: bool = False
    sources: Dict[str, str] = field(default_factory=dict)  # part -> device that produced it
    stale: Tuple[str, ...] = ()  # parts that fell back because their stream went silent


# ---------------------------------------------------------------------------------------------
# Observation (what flows back from the robot)


@dataclass
class ArmState:
    position: np.ndarray  # (3,) m, arm base frame
    orientation: np.ndarray  # (4,) unit quaternion x, y, z, w
    gripper: float  # opening in [0, 1]
    frame: str = ""

    def __post_init__(self) -> None:
        self.position = _checked("arm_state.position", self.position, 3)[0]
        self.orientation = _quat("arm_state.orientation", self.orientation)
        self.gripper = _scalar("arm_state.gripper", self.gripper, -0.05, 1.05)


@dataclass
class Observation:
    stamp: float
    arms: Dict[str, ArmState] = field(default_factory=dict)  # side -> state
    base_pose: np.ndarray = field(default_factory=lambda: np.zeros(3))  # x, y, yaw since reset
    base_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # vx, vy, wz
    torso: Optional[float] = None
    head: Optional[Tuple[float, float]] = None
    joints: Dict[str, float] = field(default_factory=dict)
    images: Dict[str, np.ndarray] = field(default_factory=dict)
    # part -> why the robot could not follow its last command: "collision" (held at the self-collision
    # margin, sliding along), "limit" (joint/speed limits, reach)
    clamped: Dict[str, str] = field(default_factory=dict)
