"""The remote channel's messages (docs/remote.md): JSON text frames, binary camera frames.

Everything from the network is untrusted. A text message is bounded in size (the WebSocket library
closes a connection that sends more than MAX_MESSAGE_BYTES), decoded as JSON only (no pickle, no other
decoder), checked for its type and keys, and an action is turned into the channel's own samples
(telemoma.channel.schema), whose constructors reject NaN, wrong shapes and out-of-range values. A
message that fails any check raises ProtocolError with a text that is safe to send back.
"""

import json
import math
import struct
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..channel.schema import (
    SIDES,
    Action,
    ArmCommand,
    ArmState,
    BaseCommand,
    GripperCommand,
    HeadCommand,
    InvalidCommand,
    Observation,
    Sample,
    TorsoCommand,
)

VERSION = 1
MAX_MESSAGE_BYTES = 16384  # an action is ~300 bytes; an observation with every joint ~3 kB
MAX_JOINTS = 128
CLIENT_TYPES = ("hello", "action", "pong", "video", "estop", "reset", "release", "bye")


class ProtocolError(ValueError):
    """A message that breaks the protocol; the text is safe to send back to the peer."""


def dumps(obj: Dict[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def loads(raw: Any) -> Dict[str, Any]:
    """One text message as a dict with a known `type` (binary frames are not accepted from clients)."""
    if not isinstance(raw, str):
        raise ProtocolError("binary messages are not accepted: send JSON text")
    if len(raw) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        obj = json.loads(raw, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:
        raise ProtocolError(f"not JSON: {str(exc)[:80]}") from None
    if not isinstance(obj, dict) or not isinstance(obj.get("type"), str):
        raise ProtocolError("a message is a JSON object with a string 'type'")
    return obj


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not a number")


def _keys(obj: Dict[str, Any], where: str, allowed: Sequence[str]) -> None:
    extra = [k for k in obj if k not in allowed]
    if extra:
        raise ProtocolError(f"{where}: unknown key(s) {sorted(extra)[:5]}; allowed: {', '.join(allowed)}")


def number(obj: Dict[str, Any], key: str, where: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
        raise ProtocolError(f"{where}.{key}: expected a finite number in [{lo}, {hi}], got {str(v)[:40]}")
    return float(v)


def text(obj: Dict[str, Any], key: str, where: str, max_len: int = 64, default: Optional[str] = None) -> str:
    v = obj.get(key, default)
    if not isinstance(v, str) or len(v) > max_len or not v.isprintable():
        raise ProtocolError(f"{where}.{key}: expected printable text of at most {max_len} characters")
    return v


def _flag(obj: Dict[str, Any], key: str, where: str, default: bool = False) -> bool:
    v = obj.get(key, default)
    if not isinstance(v, bool):
        raise ProtocolError(f"{where}.{key}: expected true or false")
    return v


# ----------------------------------------------------------------------------------- actions
def encode_action(action: Action, seq: int) -> Dict[str, Any]:
    """One consolidated tick as a message; `t` is the producer's monotonic clock."""
    arms: Dict[str, Any] = {}
    for side, a in action.arms.items():
        m: Dict[str, Any] = {"mode": a.mode, "e": bool(a.engaged)}
        if a.mode == "delta":
            m["d"] = [float(x) for x in a.delta]
        elif a.mode == "pose" and a.pose is not None:
            m["p"] = [float(x) for x in a.pose]
        elif a.mode == "joints" and a.joints is not None:
            m["j"] = [float(x) for x in a.joints]
        arms[side] = m
    msg: Dict[str, Any] = {"type": "action", "seq": seq, "t": action.stamp, "arms": arms,
                           "grip": {s: (None if g is None else float(g)) for s, g in action.grippers.items()},
                           "base": [float(x) for x in action.base], "estop": bool(action.estopped),
                           "live": sorted(action.sources)}
    if action.torso_height is not None:
        msg["torso"] = {"h": float(action.torso_height)}
    elif action.torso_delta:
        msg["torso"] = {"d": float(action.torso_delta)}
    if action.head is not None:
        msg["head"] = [float(action.head[0]), float(action.head[1]), bool(action.head[2])]
    return msg


def merge_unsent(old: Dict[str, Any], new: Dict[str, Any]) -> Dict[str, Any]:
    """`new` carrying the relative motion of an `old` action that was never sent (nothing is lost,
    nothing is sent twice); absolute values are `new`'s."""
    for side, a in new.get("arms", {}).items():
        o = old.get("arms", {}).get(side)
        if o and a.get("mode") == "delta" and o.get("mode") == "delta" and a.get("e") and o.get("e"):
            a["d"] = [x + y for x, y in zip(a["d"], o["d"])]
    ot, nt = old.get("torso", {}), new.get("torso")
    if "d" in ot and (nt is None or "d" in nt):
        new["torso"] = {"d": ot["d"] + (nt or {}).get("d", 0.0)}
    oh, nh = old.get("head"), new.get("head")
    if oh and oh[2] and (nh is None or nh[2]):
        new["head"] = [oh[0] + (nh[0] if nh else 0.0), oh[1] + (nh[1] if nh else 0.0), True]
    return new


def _floats(v: Any, where: str, n: Optional[int] = None, max_n: int = MAX_JOINTS) -> List[float]:
    if not isinstance(v, list) or (n is not None and len(v) != n) or len(v) > max_n:
        raise ProtocolError(f"{where}: expected a list of {n if n is not None else f'at most {max_n}'} numbers")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ProtocolError(f"{where}: expected numbers, got {str(x)[:20]}")
        out.append(float(x))
    return out


def parse_action(obj: Dict[str, Any], source: str, stamp: float, arms: Sequence[str]) -> Tuple[
        int, float, List[Sample], bool]:
    """(seq, producer time, channel samples stamped `stamp`, estop) of an action message.

    Every value goes through the channel schema's constructors (InvalidCommand becomes ProtocolError).
    Arms and grippers the robot does not have are refused, so a mis-set client is told at once."""
    _keys(obj, "action", ("type", "seq", "t", "arms", "grip", "base", "torso", "head", "estop", "live"))
    seq = obj.get("seq")
    if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq < 2 ** 53:
        raise ProtocolError("action.seq: expected a whole number >= 0")
    t = number(obj, "t", "action", 0.0, 1e12)
    estop = _flag(obj, "estop", "action")
    samples: List[Sample] = []
    try:
        arm_msgs = obj.get("arms", {})
        if not isinstance(arm_msgs, dict):
            raise ProtocolError("action.arms: expected an object side -> arm command")
        for side, a in arm_msgs.items():
            where = f"action.arms.{str(side)[:10]}"
            if side not in SIDES or side not in arms or not isinstance(a, dict):
                raise ProtocolError(f"{where}: this robot's arms are {', '.join(arms)}")
            _keys(a, where, ("mode", "e", "d", "p", "j"))
            mode, engaged = a.get("mode"), _flag(a, "e", where)
            if mode == "hold" or not engaged:
                samples.append(ArmCommand(side, source, delta=np.zeros(6), engaged=False, stamp=stamp))
            elif mode == "delta":
                samples.append(ArmCommand(side, source, delta=_floats(a.get("d"), where + ".d", 6),
                                          engaged=True, stamp=stamp))
            elif mode == "pose":
                samples.append(ArmCommand(side, source, pose=_floats(a.get("p"), where + ".p", 7),
                                          engaged=True, stamp=stamp))
            elif mode == "joints":
                samples.append(ArmCommand(side, source, joints=_floats(a.get("j"), where + ".j"),
                                          engaged=True, stamp=stamp))
            else:
                raise ProtocolError(f"{where}.mode: expected hold, delta, pose or joints")
        grip = obj.get("grip", {})
        if not isinstance(grip, dict):
            raise ProtocolError("action.grip: expected an object side -> opening or null")
        for side, g in grip.items():
            if side not in arms:
                raise ProtocolError(f"action.grip.{str(side)[:10]}: this robot's grippers are {', '.join(arms)}")
            if g is not None:
                samples.append(GripperCommand(side, g, source, stamp=stamp))
        if "base" in obj:
            samples.append(BaseCommand(_floats(obj["base"], "action.base", 3), source, stamp=stamp))
        torso = obj.get("torso")
        if torso is not None:
            if not isinstance(torso, dict) or len(torso) != 1 or not set(torso) <= {"d", "h"}:
                raise ProtocolError("action.torso: expected {\"d\": metres} or {\"h\": metres}")
            samples.append(TorsoCommand(source, delta=torso.get("d"), height=torso.get("h"), stamp=stamp))
        else:
            samples.append(TorsoCommand(source, delta=0.0, stamp=stamp))  # keeps the torso stream live
        head = obj.get("head")
        if head is not None:
            if not isinstance(head, list) or len(head) != 3 or not isinstance(head[2], bool):
                raise ProtocolError("action.head: expected [pan, tilt, relative]")
            samples.append(HeadCommand(head[0], head[1], source, relative=head[2], stamp=stamp))
    except InvalidCommand as exc:
        raise ProtocolError(str(exc)[:300]) from None
    return seq, t, samples, estop


# ------------------------------------------------------------------------------ observations
def encode_observation(obs: Observation, joints: Dict[str, float]) -> Dict[str, Any]:
    arms = {s: {"p": [float(x) for x in a.position], "q": [float(x) for x in a.orientation],
                "g": float(a.gripper), "f": a.frame} for s, a in obs.arms.items()}
    return {"type": "obs", "t": obs.stamp, "arms": arms, "bp": [float(x) for x in obs.base_pose],
            "bv": [float(x) for x in obs.base_velocity], "torso": obs.torso,
            "head": None if obs.head is None else [float(obs.head[0]), float(obs.head[1])],
            "joints": {k: float(v) for k, v in list(joints.items())[:MAX_JOINTS]}}


def decode_observation(msg: Dict[str, Any], stamp: float) -> Observation:
    """The robot's observation (stamped with the receiver's clock); bad values raise ProtocolError."""
    try:
        arms = {}
        for side, a in (msg.get("arms") or {}).items():
            if side in SIDES and isinstance(a, dict):
                arms[side] = ArmState(_floats(a.get("p"), "obs.p", 3), _floats(a.get("q"), "obs.q", 4),
                                      number(a, "g", "obs.arm"), frame=text(a, "f", "obs.arm", 128, ""))
        obs = Observation(stamp=stamp, arms=arms)
        obs.base_pose = np.array(_floats(msg.get("bp"), "obs.bp", 3))
        obs.base_velocity = np.array(_floats(msg.get("bv"), "obs.bv", 3))
        if msg.get("torso") is not None:
            obs.torso = number(msg, "torso", "obs")
        if msg.get("head") is not None:
            h = _floats(msg["head"], "obs.head", 2)
            obs.head = (h[0], h[1])
        joints = msg.get("joints") or {}
        if isinstance(joints, dict):
            obs.joints = {str(k)[:64]: float(v) for k, v in list(joints.items())[:MAX_JOINTS]
                          if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)}
    except InvalidCommand as exc:
        raise ProtocolError(str(exc)[:300]) from None
    return obs


# ------------------------------------------------------------------------------ camera frames
_FRAME_MAGIC = b"TMF1"


def encode_frame(header: Dict[str, Any], jpeg: bytes) -> bytes:
    """A binary frame: magic, header length (u32, big-endian), JSON header, JPEG bytes."""
    h = dumps(header).encode()
    return _FRAME_MAGIC + struct.pack(">I", len(h)) + h + jpeg


def decode_frame(data: bytes) -> Tuple[Dict[str, Any], bytes]:
    if len(data) < 8 or data[:4] != _FRAME_MAGIC:
        raise ProtocolError("not a camera frame")
    (n,) = struct.unpack(">I", data[4:8])
    if n > 4096 or 8 + n > len(data):
        raise ProtocolError("camera frame header too long")
    header = json.loads(data[8:8 + n].decode())
    if not isinstance(header, dict):
        raise ProtocolError("camera frame header is not an object")
    return header, bytes(data[8 + n:])
