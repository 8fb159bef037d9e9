"""The frame layout of CAN safety hardware (the `frames:` of a `type: can` device, inline or in a
layout file such as configs/devices/can_safety_layout.yaml): which frame carries which signal, in
which bits, with what timeout, counter and checksum; and the candump text form of a frame.

Errors name the field (frames[0].signals.estop.byte) and, for a file, its line.
"""

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Tuple

from ..config import ConfigError, load_yaml
from ..paths import device_config

SIGNALS = ("estop", "reset", "deadman", "left_engage", "right_engage", "mode")
CHECKSUMS = ("xor8", "sum8")


@dataclass(frozen=True)
class BitField:
    byte: int
    bit: int = 0
    length: int = 1
    active_low: bool = False

    def read(self, data: bytes) -> int:
        v = (data[self.byte] >> self.bit) & ((1 << self.length) - 1)
        return (v ^ 1) if (self.active_low and self.length == 1) else v


@dataclass(frozen=True)
class FrameSpec:
    name: str
    id: int
    dlc: int
    extended: bool
    timeout: Optional[float]
    signals: Dict[str, BitField]
    counter: Optional[BitField] = None
    checksum: Optional[Tuple[int, str]] = None  # (byte, kind)


# ---------------------------------------------------------------------------------- layout


def _int(where: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ConfigError(f"{where}: expected an integer in [{lo}, {hi}], got {v!r}")
    return v


def _field(where: str, d: Any, dlc: int) -> BitField:
    if not isinstance(d, dict):
        raise ConfigError(f"{where}: expected a mapping {{byte, bit, length, active_low}}, got {d!r}")
    for k in d:
        if k not in ("byte", "bit", "length", "active_low"):
            raise ConfigError(f"{where}: unknown key {k!r}; allowed: byte, bit, length, active_low")
    byte = _int(f"{where}.byte", d.get("byte"), 0, dlc - 1)
    bit = _int(f"{where}.bit", d.get("bit", 0), 0, 7)
    length = _int(f"{where}.length", d.get("length", 1), 1, 8 - bit)
    low = d.get("active_low", False)
    if not isinstance(low, bool):
        raise ConfigError(f"{where}.active_low: expected true or false, got {low!r}")
    return BitField(byte, bit, length, low)


def parse_frames(frames: Any, where: str, where_frame: Optional[Callable[[int], str]] = None) -> List[FrameSpec]:
    """Validate a frame layout (a list of frame mappings); errors name the field (and file:line)."""
    if not isinstance(frames, list) or not frames:
        raise ConfigError(f"{where + ': ' if where else ''}frames: expected a non-empty list of frame layouts")
    out: List[FrameSpec] = []
    ids: Dict[Tuple[int, bool], str] = {}
    allowed = ("name", "id", "dlc", "extended", "timeout", "signals", "counter", "checksum")
    for i, f in enumerate(frames):
        at = where_frame(i) if where_frame else where
        w = f"{at}: frames[{i}]" if at else f"frames[{i}]"
        if not isinstance(f, dict):
            raise ConfigError(f"{w}: expected a mapping")
        for k in f:
            if k not in allowed:
                raise ConfigError(f"{w}: unknown key {k!r}; allowed: {', '.join(allowed)}")
        name = str(f.get("name", f"frame{i}"))
        ext = f.get("extended", False)
        if not isinstance(ext, bool):
            raise ConfigError(f"{w}.extended: expected true or false")
        fid = _int(f"{w}.id", f.get("id"), 0, 0x1FFFFFFF if ext else 0x7FF)
        if (fid, ext) in ids:
            raise ConfigError(f"{w}.id: 0x{fid:X} is already used by frame {ids[(fid, ext)]!r}")
        ids[(fid, ext)] = name
        dlc = _int(f"{w}.dlc", f.get("dlc"), 1, 8)
        timeout = f.get("timeout")
        if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float))
                                    or not math.isfinite(timeout) or not 0.005 <= timeout <= 10.0):
            raise ConfigError(f"{w}.timeout: expected seconds in [0.005, 10], got {timeout!r}")
        sigs = f.get("signals", {})
        if not isinstance(sigs, dict) or not sigs:
            raise ConfigError(f"{w}.signals: expected a non-empty mapping of signal -> bit field")
        signals: Dict[str, BitField] = {}
        for s, d in sigs.items():
            if s not in SIGNALS:
                raise ConfigError(f"{w}.signals: unknown signal {s!r}; known: {', '.join(SIGNALS)}")
            signals[s] = _field(f"{w}.signals.{s}", d, dlc)
            if s != "mode" and signals[s].length != 1:
                raise ConfigError(f"{w}.signals.{s}: a boolean signal has length 1")
        counter = _field(f"{w}.counter", f["counter"], dlc) if "counter" in f else None
        checksum = None
        if "checksum" in f:
            c = f["checksum"]
            if not isinstance(c, dict) or c.get("kind") not in CHECKSUMS:
                raise ConfigError(f"{w}.checksum: expected {{byte: N, kind: {' | '.join(CHECKSUMS)}}}, got {c!r}")
            checksum = (_int(f"{w}.checksum.byte", c.get("byte"), 0, dlc - 1), str(c["kind"]))
        out.append(FrameSpec(name, fid, dlc, ext, None if timeout is None else float(timeout), signals,
                             counter, checksum))
    return out


def layout_path(name: str) -> str:
    """A layout given by path, or by file name in configs/devices/ (like can_safety_layout.yaml)."""
    return device_config(name)


def checksum(data: bytes, skip: int, kind: str) -> int:
    """xor8 / sum8 of all bytes but the checksum byte itself."""
    acc = 0
    for i, b in enumerate(data):
        if i != skip:
            acc = (acc ^ b) if kind == "xor8" else (acc + b) & 0xFF
    return acc


# ---------------------------------------------------------------------------------- frames


def format_frame(fid: int, data: bytes, extended: bool = False) -> str:
    """candump form: 3 hex digits for standard ids, 8 for extended."""
    return (f"{fid:08X}" if extended else f"{fid:03X}") + "#" + data.hex().upper()


def parse_frame_text(text: str) -> Tuple[int, bool, bytes]:
    """(id, extended, data) from `101#0103`; ValueError on anything else."""
    if not isinstance(text, str) or len(text) > 64 or text.count("#") != 1:
        raise ValueError(f"not a frame in candump form: {text!r}")
    ids, _, hexdata = text.partition("#")
    if len(ids) not in (3, 8) or len(hexdata) % 2 or len(hexdata) > 16:
        raise ValueError(f"not a frame in candump form: {text!r}")
    return int(ids, 16), len(ids) == 8, bytes.fromhex(hexdata)




def load_layout(name: str) -> List[FrameSpec]:
    """The frames of a layout file (by path, or by name in configs/devices/); errors with file:line."""
    y = load_yaml(layout_path(name))
    frames = y.data.get("frames") if isinstance(y.data, dict) else None
    return parse_frames(frames, y.where("frames"), lambda i: y.where("frames", i))
