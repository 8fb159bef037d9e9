"""The phone / Quest WebSocket protocol (docs/phone_protocol.md): parse and validate one message.

Everything from the network is untrusted: a message is bounded in size, decoded as JSON only (no other
decoder), checked against the schema (version, type, required keys, types, finite numbers in range,
unit quaternions) and turned into a frozen dataclass, or rejected with a ProtocolError that says what
is wrong. Positions are metres in a y-up, right-handed tracking space with -z forward (WebXR
`local`/`local-floor`, ARKit, ARCore all use it); quaternions are x, y, z, w.
"""

import json
import math
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from telemoma.errors import TelemomaError
from telemoma.frames import norm3

VERSION = 1
MAX_MESSAGE_BYTES = 8192
MAX_POSITION_M = 100.0
QUAT_TOLERANCE = 0.01  # |norm - 1| allowed before renormalising (float32 sensors)
MAX_BUTTONS = 16
MAX_AXES = 8
ROLES = ("phone", "quest")
ARMS = ("left", "right", "auto")
TRACKING = ("6dof", "orientation", "lost")
# the episode buttons (telemoma.record): clicks that start / end episodes while recording
PHONE_EPISODE_BUTTONS = ("episode_start", "episode_success", "episode_failure", "episode_discard")
PHONE_BUTTONS = ("engage", "gripper", "align") + PHONE_EPISODE_BUTTONS
# the Quest page's episode buttons send one `episode` message per click (the VR view hides the page)
EPISODE_EVENTS = ("start", "success", "failure", "discard")
HAND_POINTS = ("thumb", "index", "middle")


class ProtocolError(TelemomaError, ValueError):
    """A message that breaks the protocol; the text is safe to send back to the client."""


@dataclass(frozen=True)
class XRPose:
    position: np.ndarray  # (3,) m
    orientation: np.ndarray  # (4,) unit x, y, z, w


@dataclass(frozen=True)
class Hello:
    role: str
    arm: str
    token: str
    client: str  # free text the client says about itself (logged, truncated)
    t: Optional[float] = None  # client clock at sending, ms (starts the clock-offset estimate)


@dataclass(frozen=True)
class PhonePose:
    seq: int
    t: float  # client clock at sending, ms: the server maps it to its own clock (web/clock.py)
    tracking: str  # 6dof | orientation | lost
    pose: Optional[XRPose]  # None when lost; position zeros when orientation-only
    buttons: Dict[str, bool]


@dataclass(frozen=True)
class XRHand:
    wrist: XRPose
    tips: Dict[str, np.ndarray]  # thumb, index, middle -> (3,) tip positions


@dataclass(frozen=True)
class XRInput:
    pose: Optional[XRPose]  # grip pose; None = not tracked this frame
    buttons: Tuple[float, ...]  # xr-standard gamepad button values in [0, 1]
    axes: Tuple[float, ...]  # xr-standard gamepad axes in [-1, 1]
    hand: Optional[XRHand]


@dataclass(frozen=True)
class XRFrame:
    seq: int
    t: float
    head: Optional[XRPose]
    inputs: Dict[str, XRInput]  # "left" / "right"


@dataclass(frozen=True)
class EpisodeButton:
    seq: int
    t: float
    event: str  # one of EPISODE_EVENTS: the page's Rec / Success / Failure / Discard button was clicked


Message = Union[Hello, PhonePose, XRFrame, EpisodeButton]


def _reject_constant(name: str) -> Any:
    raise ProtocolError(f"non-finite number {name} (JSON has no NaN/Infinity)")


def _obj(v: Any, where: str, required: Tuple[str, ...], optional: Tuple[str, ...] = ()) -> Dict[str, Any]:
    if not isinstance(v, dict):
        raise ProtocolError(f"{where}: expected an object, got {type(v).__name__}")
    missing = [k for k in required if k not in v]
    if missing:
        raise ProtocolError(f"{where}: missing {', '.join(missing)}")
    extra = sorted(set(v) - set(required) - set(optional))
    if extra:
        raise ProtocolError(f"{where}: unknown key(s) {', '.join(map(str, extra))}")
    return v


def _num(v: Any, where: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ProtocolError(f"{where}: expected a number, got {type(v).__name__}")
    f = float(v)
    if not math.isfinite(f) or not lo <= f <= hi:
        raise ProtocolError(f"{where}: {v!r} is not a finite number in [{lo}, {hi}]")
    return f


def _vec(v: Any, where: str, n: int, bound: float) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        raise ProtocolError(f"{where}: expected a list of {n} numbers")
    return np.array([_num(x, f"{where}[{i}]", -bound, bound) for i, x in enumerate(v)])


def _pose(v: Any, where: str) -> XRPose:
    d = _obj(v, where, ("p", "q"))
    p = _vec(d["p"], f"{where}.p", 3, MAX_POSITION_M)
    q = _vec(d["q"], f"{where}.q", 4, 1.5)
    n = math.sqrt(sum(v * v for v in q.tolist()))  # floats, not BLAS: the same on every CPU
    if abs(n - 1.0) > QUAT_TOLERANCE:
        raise ProtocolError(f"{where}.q: not a unit quaternion (norm {n:.4f})")
    return XRPose(p, q / n)


def _int(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < 2 ** 53:
        raise ProtocolError(f"{where}: expected an integer >= 0")
    return v


def _bool(v: Any, where: str) -> bool:
    if not isinstance(v, bool):
        raise ProtocolError(f"{where}: expected true or false")
    return v


def _numbers(v: Any, where: str, most: int, lo: float, hi: float) -> Tuple[float, ...]:
    if not isinstance(v, list) or len(v) > most:
        raise ProtocolError(f"{where}: expected a list of at most {most} numbers")
    return tuple(_num(x, f"{where}[{i}]", lo, hi) for i, x in enumerate(v))


def _hello(d: Dict[str, Any]) -> Hello:
    _obj(d, "hello", ("v", "type", "role"), ("arm", "token", "client", "t"))
    role, arm = d["role"], d.get("arm", "auto")
    if role not in ROLES:
        raise ProtocolError(f"hello.role: expected one of {', '.join(ROLES)}")
    if arm not in ARMS:
        raise ProtocolError(f"hello.arm: expected one of {', '.join(ARMS)}")
    token, client = d.get("token", ""), d.get("client", "")
    if not isinstance(token, str) or len(token) > 256:
        raise ProtocolError("hello.token: expected a string of at most 256 characters")
    if not isinstance(client, str):
        raise ProtocolError("hello.client: expected a string")
    t = None if d.get("t") is None else _num(d["t"], "hello.t", 0.0)
    return Hello(role, arm, token, client[:80], t)


def _phone_pose(d: Dict[str, Any]) -> PhonePose:
    _obj(d, "pose message", ("v", "type", "seq", "t", "tracking", "buttons"), ("pose",))
    tracking = d["tracking"]
    if tracking not in TRACKING:
        raise ProtocolError(f"tracking: expected one of {', '.join(TRACKING)}")
    pose: Optional[XRPose] = None
    if tracking != "lost":
        if d.get("pose") is None:
            raise ProtocolError(f"pose: required when tracking is {tracking!r}")
        pose = _pose(d["pose"], "pose")
        if tracking == "orientation":
            pose = XRPose(np.zeros(3), pose.orientation)
    b = _obj(d["buttons"], "buttons", ("engage",), ("gripper", "align") + PHONE_EPISODE_BUTTONS)
    buttons = {k: _bool(b.get(k, False), f"buttons.{k}") for k in PHONE_BUTTONS}
    return PhonePose(_int(d["seq"], "seq"), _num(d["t"], "t", 0.0), tracking, pose, buttons)


def _xr_input(v: Any, where: str) -> XRInput:
    d = _obj(v, where, ("pose",), ("buttons", "axes", "hand"))
    pose = None if d["pose"] is None else _pose(d["pose"], f"{where}.pose")
    hand = None
    if d.get("hand") is not None:
        h = _obj(d["hand"], f"{where}.hand", ("wrist",) + HAND_POINTS)
        tips = {k: _vec(h[k], f"{where}.hand.{k}", 3, MAX_POSITION_M) for k in HAND_POINTS}
        hand = XRHand(_pose(h["wrist"], f"{where}.hand.wrist"), tips)
    return XRInput(pose, _numbers(d.get("buttons", []), f"{where}.buttons", MAX_BUTTONS, 0.0, 1.0),
                   _numbers(d.get("axes", []), f"{where}.axes", MAX_AXES, -1.0, 1.0), hand)


def _xr_frame(d: Dict[str, Any]) -> XRFrame:
    _obj(d, "xr message", ("v", "type", "seq", "t", "inputs"), ("head",))
    head = None if d.get("head") is None else _pose(d["head"], "head")
    raw = _obj(d["inputs"], "inputs", (), ("left", "right"))
    inputs = {side: _xr_input(v, f"inputs.{side}") for side, v in raw.items() if v is not None}
    return XRFrame(_int(d["seq"], "seq"), _num(d["t"], "t", 0.0), head, inputs)


def _episode(d: Dict[str, Any]) -> EpisodeButton:
    _obj(d, "episode message", ("v", "type", "seq", "t", "event"))
    event = d["event"]
    if not isinstance(event, str) or event not in EPISODE_EVENTS:
        raise ProtocolError(f"episode.event: expected one of {', '.join(EPISODE_EVENTS)}, got {_short(event)}")
    return EpisodeButton(_int(d["seq"], "seq"), _num(d["t"], "t", 0.0), event)


_PARSERS = {"hello": _hello, "pose": _phone_pose, "xr": _xr_frame, "episode": _episode}


def parse_message(data: Union[str, bytes]) -> Message:
    """One WebSocket message -> a validated message, or ProtocolError."""
    if isinstance(data, bytes):
        raise ProtocolError("binary messages are not part of the protocol; send JSON text")
    if len(data.encode("utf-8", "replace")) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"message larger than {MAX_MESSAGE_BYTES} bytes")
    try:
        d = json.loads(data, parse_constant=_reject_constant)
    except RecursionError as exc:
        raise ProtocolError("message nested too deeply") from exc
    except ValueError as exc:  # JSONDecodeError, or our own ProtocolError from parse_constant
        if isinstance(exc, ProtocolError):
            raise
        raise ProtocolError(f"not valid JSON ({exc.msg} at character {exc.pos})") from exc  # type: ignore
    if not isinstance(d, dict):
        raise ProtocolError("a message must be a JSON object")
    v, kind = d.get("v"), d.get("type")
    if type(v) is not int or v != VERSION:  # (true == 1 in Python, not in this protocol)
        raise ProtocolError(f"unsupported protocol version {_short(v)}; this server speaks v{VERSION}")
    parser = _PARSERS.get(kind) if isinstance(kind, str) else None
    if parser is None:
        raise ProtocolError(f"unknown message type {_short(kind)}; expected one of {', '.join(_PARSERS)}")
    return parser(d)


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def reply(kind: str, **fields: Any) -> str:
    """A server -> client message."""
    msg: Dict[str, Any] = {"v": VERSION, "type": kind}
    msg.update(fields)
    return json.dumps(msg)


def hand_pinch(hand: XRHand, finger: str, closed_m: float = 0.015, open_m: float = 0.06) -> float:
    """How pinched thumb and `finger` are: 1 touching, 0 apart (for hand tracking without a gamepad)."""
    d = norm3(hand.tips["thumb"] - hand.tips[finger])
    return float(min(1.0, max(0.0, (open_m - d) / (open_m - closed_m))))


def as_list(v: np.ndarray) -> List[float]:
    return [float(x) for x in v]
