"""Terminal keyboard: one key per degree of freedom, works over SSH and without a display.

    params:
      keymap: my_keys.yaml   # a path or a file in configs/devices/ (default: keyboard_keymap.yaml)
      tty: /dev/pts/3        # read this terminal instead of stdin
      rate_hz: 50            # command rate while running
      speeds: {arm_linear: 0.05}            # override the keymap's speeds / timing
      timing: {repeat_timeout: 0.15}

The terminal is put in cbreak mode (no line buffering, no echo; Ctrl-C still interrupts) and
restored on stop, at exit, on SIGTERM/SIGHUP and when the reader fails. Terminals send a key once,
then after an initial delay repeat it at a steady rate; a key counts as held while its repeats keep
arriving (`timing`), so a held key gives a steady command and releasing it stops the motion.
Terminals repeat only the last key pressed, so one DoF moves at a time.

Raw stream: `keys` (std_msgs/String): the bytes read from the terminal at that time (latin-1), so a
recorded session replays through `handle_raw` exactly like a live one.
"""

import atexit
import math
import os
import select
import signal
import sys
import termios
import threading
import tty
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..channel.schema import (
    ArmCommand,
    BaseCommand,
    GripperCommand,
    HeadCommand,
    SafetySignal,
    TorsoCommand,
    now,
)
from ..config import ConfigError, LoadedYaml, load_yaml
from ..paths import configs_dir
from .base import Device, DeviceError, Probe

# ------------------------------------------------------------------------------------ key names

NAMED_KEYS: Dict[str, bytes] = {
    "space": b" ", "tab": b"\t", "enter": b"\r", "backspace": b"\x7f", "esc": b"\x1b",
    "up": b"\x1b[A", "down": b"\x1b[B", "right": b"\x1b[C", "left": b"\x1b[D",
    "home": b"\x1b[H", "end": b"\x1b[F", "insert": b"\x1b[2~", "delete": b"\x1b[3~",
    "pageup": b"\x1b[5~", "pagedown": b"\x1b[6~",
}
# Other spellings terminals use for the same keys.
_ALIASES: Dict[bytes, str] = {
    b"\x1bOA": "up", b"\x1bOB": "down", b"\x1bOC": "right", b"\x1bOD": "left", b"\x1bOH": "home",
    b"\x1bOF": "end", b"\x1b[1~": "home", b"\x1b[4~": "end", b"\n": "enter", b"\x08": "backspace",
}
_BY_BYTES: Dict[bytes, str] = {v: k for k, v in NAMED_KEYS.items()}
_BY_BYTES.update(_ALIASES)


def decode_keys(data: bytes, pending: bytes = b"") -> Tuple[List[str], bytes]:
    """Split terminal bytes into key names; returns (keys, an incomplete escape sequence to keep)."""
    buf = pending + data
    keys: List[str] = []
    i = 0
    while i < len(buf):
        c = buf[i:i + 1]
        if c == b"\x1b":
            if i + 1 == len(buf):
                keys.append("esc")  # a lone ESC at the end of a read is the Esc key itself
                i += 1
                continue
            if buf[i + 1:i + 2] in (b"[", b"O"):
                j = i + 2
                while j < len(buf) and not 0x40 <= buf[j] <= 0x7E:
                    j += 1
                if j >= len(buf):
                    return keys, buf[i:]  # the rest of the sequence is in the next read
                seq = buf[i:j + 1]
                keys.append(_BY_BYTES.get(seq, "unknown"))
                i = j + 1
                continue
            keys.append("esc")
            i += 1
            continue
        name = _BY_BYTES.get(c)
        if name is None:
            ch = c.decode("latin-1")
            name = ch if ch.isprintable() else "unknown"
        keys.append(name)
        i += 1
    return keys, b""


def key_label(key: str) -> str:
    return key if key in NAMED_KEYS else repr(key)[1:-1]


# ------------------------------------------------------------------------------------ key map

_ARM_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
_AXES: Dict[str, Tuple[str, ...]] = {
    "left_arm": _ARM_DOFS, "right_arm": _ARM_DOFS, "arm": _ARM_DOFS,
    "base": ("vx", "vy", "wz"), "torso": ("z",), "head": ("pan", "tilt"),
}
_TOGGLES = ("left_gripper.toggle", "right_gripper.toggle", "gripper.toggle")
_EVENTS = ("estop", "reset", "arm.switch") + _TOGGLES
_SPEED_KEYS = ("arm_linear", "arm_angular", "base_linear", "base_angular", "torso", "head")
_TIMING_KEYS = ("tap", "initial_delay", "repeat_timeout")


@dataclass(frozen=True)
class Binding:
    key: str
    action: str  # as written in the key map
    part: str = ""  # left_arm, right_arm, arm (active), base, torso, head, or "" for events
    axis: int = -1
    sign: float = 0.0


@dataclass
class Keymap:
    bindings: Dict[str, Binding]
    speeds: Dict[str, float]
    timing: Dict[str, float]
    path: str = ""


def parse_action(key: str, action: Any) -> Optional[Binding]:
    """The binding for one key, or None when `action` is not a known action."""
    if not isinstance(action, str):
        return None
    if action in _EVENTS:
        return Binding(key, action)
    part, _, dof = action.partition(".")
    if part not in _AXES or len(dof) < 2 or dof[-1] not in "+-":
        return None
    name, sign = dof[:-1], 1.0 if dof[-1] == "+" else -1.0
    if name not in _AXES[part]:
        return None
    return Binding(key, action, part, _AXES[part].index(name), sign)


def _normalize_key(y: LoadedYaml, raw: Any) -> str:
    if isinstance(raw, bool):
        raise y.error(f"key {raw!r}: YAML read this key as a boolean; quote it", "keys", raw)
    key = str(raw)
    if key in NAMED_KEYS:
        return key
    named = _BY_BYTES.get(key.encode("latin-1", errors="replace"))
    if named is not None:  # " " and "space" are the same key
        return named
    if len(key) == 1 and key.isprintable():
        return key
    raise y.error(f"key {key!r}: not a single character or one of {', '.join(NAMED_KEYS)}", "keys", raw)


def _numbers(y: LoadedYaml, section: str, names: Tuple[str, ...], defaults: Dict[str, float]) -> Dict[str, float]:
    sec = y.data.get(section, {}) if isinstance(y.data, dict) else {}
    if not isinstance(sec, dict):
        raise y.error(f"{section}: expected a mapping", section)
    out = dict(defaults)
    for k, v in sec.items():
        if k not in names:
            raise y.error(f"{section}.{k}: unknown setting; known: {', '.join(names)}", section, k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise y.error(f"{section}.{k}: expected a number > 0, got {v!r}", section, k)
        out[k] = float(v)
    return out


DEFAULT_SPEEDS = {"arm_linear": 0.05, "arm_angular": 0.4, "base_linear": 0.25, "base_angular": 0.6,
                  "torso": 0.04, "head": 0.6}
DEFAULT_TIMING = {"tap": 0.25, "initial_delay": 0.7, "repeat_timeout": 0.15}


def parse_keymap(y: LoadedYaml) -> Keymap:
    d = y.data
    if not isinstance(d, dict):
        raise y.error("a key map must be a mapping with 'keys' (and optional 'speeds', 'timing')")
    for k in d:
        if k not in ("keys", "speeds", "timing"):
            raise y.error(f"unknown key {k!r}; allowed: keys, speeds, timing", k)
    keys = d.get("keys")
    if not isinstance(keys, dict) or not keys:
        raise y.error("keys: expected a non-empty mapping of key -> action", "keys")
    bindings: Dict[str, Binding] = {}
    first_raw: Dict[str, Any] = {}
    for raw, action in keys.items():
        key = _normalize_key(y, raw)
        if key in bindings:
            raise y.error(f"key {key_label(key)!r} is bound twice (first at {y.where('keys', first_raw[key])})",
                          "keys", raw)
        b = parse_action(key, action)
        if b is None:
            raise y.error(f"key {key_label(key)!r}: unknown action {action!r}; actions are "
                          f"<arm>.<x|y|z|roll|pitch|yaw><+|-> (arm: left_arm, right_arm, arm), "
                          f"base.<vx|vy|wz><+|->, torso.z<+|->, head.<pan|tilt><+|->, "
                          f"{', '.join(_EVENTS)}", "keys", raw)
        bindings[key] = b
        first_raw[key] = raw
    speeds = _numbers(y, "speeds", _SPEED_KEYS, DEFAULT_SPEEDS)
    timing = _numbers(y, "timing", _TIMING_KEYS, DEFAULT_TIMING)
    _check_timing(timing, y.path)
    return Keymap(bindings, speeds, timing, y.path)


def _check_timing(t: Dict[str, float], where: str) -> None:
    if not t["tap"] <= t["initial_delay"] or not t["repeat_timeout"] <= t["initial_delay"]:
        raise ConfigError(f"{where}: timing: tap and repeat_timeout must not exceed initial_delay ({t})")


def default_keymap_path() -> str:
    return os.path.join(configs_dir(), "devices", "keyboard_keymap.yaml")


def keymap_path(name: Optional[str]) -> str:
    """A key map by path, or by file name in configs/devices/ (default: keyboard_keymap.yaml there)."""
    if not name:
        return default_keymap_path()
    if os.path.isabs(name) or os.path.exists(name):
        return name
    cand = os.path.join(configs_dir(), "devices", name if name.endswith(".yaml") else name + ".yaml")
    return cand if os.path.exists(cand) else name


def load_keymap(path: Optional[str] = None) -> Keymap:
    return parse_keymap(load_yaml(keymap_path(path)))


# ------------------------------------------------------------------------------------ key hold


@dataclass
class _Held:
    first: float
    last: float
    repeating: bool = False


@dataclass
class KeyTracker:
    """Turns press/auto-repeat events into "held" and "moving" states (see the module docstring)."""

    tap: float
    initial_delay: float
    repeat_timeout: float
    keys: Dict[str, _Held] = field(default_factory=dict)

    def _window(self, h: _Held) -> float:
        return self.repeat_timeout if h.repeating else self.initial_delay

    def event(self, key: str, t: float) -> bool:
        """Record one key event at `t`; True if it is a new press (not an auto-repeat)."""
        h = self.keys.get(key)
        if h is not None and 0.0 <= t - h.last <= self._window(h):
            h.repeating = True
            h.last = t
            return False
        # Terminals repeat only the newest key: from now on no other key can count as held.
        self.keys.clear()
        self.keys[key] = _Held(t, t)
        return True

    def held(self, key: str, t: float) -> bool:
        h = self.keys.get(key)
        return h is not None and t - h.last <= self._window(h)

    def moving(self, key: str, t: float) -> bool:
        h = self.keys.get(key)
        if h is None:
            return False
        return t - h.last <= (self.repeat_timeout if h.repeating else self.tap)

    def expire(self, t: float) -> None:
        for k in [k for k, h in self.keys.items() if t - h.last > self._window(h)]:
            del self.keys[k]

    def clear(self) -> None:
        self.keys.clear()


# ------------------------------------------------------------------------------------ terminal


class TerminalMode:
    """cbreak mode on a terminal fd, restored exactly once on restore(), at exit and on signals."""

    SIGNALS = (signal.SIGTERM, signal.SIGHUP)

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.saved: Optional[List[Any]] = None
        self._prev_handlers: Dict[int, Any] = {}
        self._lock = threading.Lock()

    def enter(self) -> None:
        self.saved = termios.tcgetattr(self.fd)
        atexit.register(self.restore)
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._prev_handlers[sig] = signal.signal(sig, self._on_signal)
        tty.setcbreak(self.fd, termios.TCSANOW)  # keeps ISIG: Ctrl-C still stops the session

    def restore(self) -> None:
        with self._lock:
            saved, self.saved = self.saved, None
        if saved is None:
            return
        try:
            termios.tcsetattr(self.fd, termios.TCSANOW, saved)
        except termios.error:
            pass  # the terminal is gone (SSH closed): nothing left to restore
        atexit.unregister(self.restore)
        if threading.current_thread() is threading.main_thread():
            for sig, prev in self._prev_handlers.items():
                if signal.getsignal(sig) == self._on_signal:
                    signal.signal(sig, prev)
            self._prev_handlers.clear()

    def _on_signal(self, signum: int, frame: Any) -> None:
        prev = self._prev_handlers.get(signum, signal.SIG_DFL)
        self.restore()
        if callable(prev):
            prev(signum, frame)
        elif prev == signal.SIG_DFL:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)


# ------------------------------------------------------------------------------------ device


def _std_fd(stream: Any, default: int) -> int:
    """The fd behind sys.stdin/stderr, or the process's own when they were replaced (e.g. by pytest)."""
    try:
        return int(stream.fileno())
    except (AttributeError, ValueError, OSError):
        return default


def _dict_param(params: Dict[str, Any], key: str) -> Dict[str, Any]:
    v = params.get(key, {}) or {}
    if not isinstance(v, dict):
        raise DeviceError(f"keyboard: params.{key} must be a mapping, got {v!r}")
    return v


class KeyboardDevice(Device):
    kind = "keyboard"
    RAW_TOPICS = {"keys": "std_msgs/String"}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.params
        try:
            self.keymap = load_keymap(p.get("keymap"))
        except ConfigError as exc:
            raise DeviceError(f"keyboard {self.name}: {exc}") from exc
        for section, names, target in (("speeds", _SPEED_KEYS, self.keymap.speeds),
                                       ("timing", _TIMING_KEYS, self.keymap.timing)):
            for k, v in _dict_param(p, section).items():
                if k not in names:
                    raise DeviceError(f"keyboard: params.{section}.{k}: unknown; known: {', '.join(names)}")
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                    raise DeviceError(f"keyboard: params.{section}.{k}: expected a number > 0, got {v!r}")
                target[k] = float(v)
        try:
            _check_timing(self.keymap.timing, "keyboard params")
        except ConfigError as exc:
            raise DeviceError(str(exc)) from exc
        self.rate = float(p.get("rate_hz", 50.0))
        if not 5.0 <= self.rate <= 500.0:
            raise DeviceError(f"keyboard: rate_hz must be in [5, 500], got {self.rate}")
        self.tty_path: Optional[str] = p.get("tty")
        t = self.keymap.timing
        self.tracker = KeyTracker(t["tap"], t["initial_delay"], t["repeat_timeout"])
        self.arms = [s for s in ("left", "right") if f"{s}_arm" in self.parts]
        self.active_arm = self.arms[0] if self.arms else "left"
        self.gripper_open: Dict[str, Optional[float]] = {"left": None, "right": None}
        self._pending = b""
        self._lock = threading.RLock()
        self._last_tick: Optional[float] = None
        self._stop = threading.Event()
        self._ticker: Optional[threading.Thread] = None
        self._reader: Optional[threading.Thread] = None
        self._term: Optional[TerminalMode] = None
        self._fd: Optional[int] = None
        self._own_fd = False

    # -------------------------------------------------------------- which keys matter here
    def _relevant(self, b: Binding) -> bool:
        if b.action in ("estop", "reset"):
            return True
        if b.action == "arm.switch":
            return len(self.arms) > 1
        if b.action.endswith(".toggle"):
            side = b.action.split("_")[0] if b.action != "gripper.toggle" else None
            return any(f"{s}_gripper" in self.parts for s in ([side] if side else self.arms))
        if b.part == "arm":
            return bool(self.arms)
        return b.part in self.parts

    def keymap_text(self) -> str:
        lines = [f"keyboard {self.name}: key map ({self.keymap.path})"]
        for b in self.keymap.bindings.values():
            if self._relevant(b):
                lines.append(f"  {key_label(b.key):>9}  {b.action}")
        if len(self.arms) > 1:
            lines.append(f"  active arm: {self.active_arm}")
        lines.append("  (a held key moves its DoF; release stops it; Ctrl-C quits)")
        return "\n".join(lines) + "\n"

    # -------------------------------------------------------------- parsing
    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        if topic != "keys":
            raise DeviceError(f"keyboard: unknown raw topic {topic!r}")
        data = getattr(msg, "data", msg)
        if isinstance(data, str):
            data = data.encode("latin-1", errors="replace")
        if not isinstance(data, (bytes, bytearray)):
            raise DeviceError(f"keyboard: raw 'keys' must carry text, got {type(data).__name__}")
        if self.feed(bytes(data), stamp):
            self.tick(stamp)  # a new press is sent now, not at the next tick
        self._ensure_ticker()

    def feed(self, data: bytes, t: float) -> bool:
        """Key bytes read at time `t` (channel clock); True if a motion key was newly pressed."""
        pressed = False
        with self._lock:
            keys, self._pending = decode_keys(data, self._pending)
            for key in keys:
                b = self.keymap.bindings.get(key)
                if b is None or not self._relevant(b):
                    continue
                if self.tracker.event(key, t):
                    if b.part:
                        pressed = True
                    else:
                        self._on_press(b, t)
        return pressed

    def _on_press(self, b: Binding, t: float) -> None:
        if b.action == "estop":
            self.log.error("keyboard %s: EMERGENCY STOP key pressed", self.name)
            self.tracker.clear()
            self.emit(SafetySignal(source=self.name, estop=True, stamp=t))
        elif b.action == "reset":
            self.log.warning("keyboard %s: reset key pressed", self.name)
            self.emit(SafetySignal(source=self.name, reset=True, stamp=t))
        elif b.action == "arm.switch":
            i = self.arms.index(self.active_arm)
            self.active_arm = self.arms[(i + 1) % len(self.arms)]
            self.log.info("keyboard %s: keys now drive the %s arm", self.name, self.active_arm)
        else:
            side = self.active_arm if b.action == "gripper.toggle" else b.action.split("_")[0]
            if f"{side}_gripper" not in self.parts:
                return
            self.gripper_open[side] = self.toggled_opening(side, self.gripper_open[side])
            self.emit(GripperCommand(side=side, opening=self.gripper_open[side], source=self.name, stamp=t))

    # -------------------------------------------------------------- per-tick commands
    def velocities(self, t: float) -> Dict[str, np.ndarray]:
        """Commanded velocity per part at time t, and which arms are engaged (key held)."""
        sp = self.keymap.speeds
        v = {"left_arm": np.zeros(6), "right_arm": np.zeros(6), "base": np.zeros(3), "torso": np.zeros(1),
             "head": np.zeros(2), "engaged": np.zeros(2, dtype=bool)}
        for key in list(self.tracker.keys):
            b = self.keymap.bindings.get(key)
            if b is None or not b.part or not self._relevant(b):
                continue
            part = f"{self.active_arm}_arm" if b.part == "arm" else b.part
            if part.endswith("_arm"):
                if self.tracker.held(key, t):
                    v["engaged"][0 if part == "left_arm" else 1] = True
                speed = sp["arm_linear"] if b.axis < 3 else sp["arm_angular"]
            elif part == "base":
                speed = sp["base_linear"] if b.axis < 2 else sp["base_angular"]
            else:
                speed = sp[part]
            if self.tracker.moving(key, t):
                v[part][b.axis] += b.sign * speed
        return v

    def tick(self, t: Optional[float] = None) -> None:
        """Emit one command per assigned part for time `t` (the ticker calls this at rate_hz)."""
        t = now() if t is None else t
        with self._lock:
            dt = 0.0 if self._last_tick is None else min(max(t - self._last_tick, 0.0), 2.0 / self.rate)
            self._last_tick = t
            v = self.velocities(t)
            self.tracker.expire(t)
            for i, side in enumerate(("left", "right")):
                if f"{side}_arm" in self.parts:
                    engaged = bool(v["engaged"][i])
                    self.emit(ArmCommand(side=side, source=self.name, delta=v[f"{side}_arm"] * dt if engaged
                                         else np.zeros(6), engaged=engaged, stamp=t))
                g = self.gripper_open[side]
                if g is not None and f"{side}_gripper" in self.parts:
                    self.emit(GripperCommand(side=side, opening=g, source=self.name, stamp=t))
            if "base" in self.parts:
                self.emit(BaseCommand(twist=v["base"], source=self.name, stamp=t))
            if "torso" in self.parts:
                self.emit(TorsoCommand(source=self.name, delta=float(v["torso"][0] * dt), stamp=t))
            if "head" in self.parts:
                pan, tilt = v["head"] * dt
                self.emit(HeadCommand(pan=float(pan), tilt=float(tilt), source=self.name, stamp=t))

    def _ensure_ticker(self) -> None:
        if self._ticker is None and not self._stop.is_set():
            self._ticker = threading.Thread(target=self._tick_loop, name=f"keyboard-{self.name}", daemon=True)
            self._ticker.start()

    def _tick_loop(self) -> None:
        period = 1.0 / self.rate
        nxt = now()
        while not self._stop.is_set():
            try:
                self.tick()
            except Exception:  # a bad tick must not end the session; the channel's staleness holds
                self.log.exception("keyboard %s: tick failed", self.name)
            nxt += period
            self._stop.wait(max(0.0, nxt - now()))

    # -------------------------------------------------------------- terminal
    def start(self) -> None:
        if self.tty_path:
            try:
                self._fd = os.open(self.tty_path, os.O_RDWR | os.O_NOCTTY)
            except OSError as exc:
                raise DeviceError(f"keyboard {self.name}: cannot open terminal {self.tty_path}: {exc}") from exc
            self._own_fd = True
        else:
            self._fd = _std_fd(sys.stdin, 0)
        if not os.isatty(self._fd):
            self._close_fd()
            raise DeviceError(f"keyboard {self.name}: {'stdin' if not self.tty_path else self.tty_path} is not "
                              "a terminal; run teleop in a terminal (ssh -t works), under roslaunch give "
                              "launch_prefix:=\"xterm -e\", or set params.tty to one")
        try:
            background = os.tcgetpgrp(self._fd) != os.getpgrp()
        except OSError:  # not our controlling terminal (a pty given in params.tty): no job control
            background = False
        if background:
            self._close_fd()
            raise DeviceError(f"keyboard {self.name}: teleop runs in the background of its terminal; the "
                              "keyboard needs it in the foreground (no trailing &, or `fg`)")
        text = self.keymap_text().encode("utf-8", errors="replace")
        try:  # on the terminal the operator types into (a terminal fd is normally open read-write)
            os.write(self._fd, text)
        except OSError:
            try:
                os.write(_std_fd(sys.stderr, 2), text)
            except OSError:
                pass
        self._term = TerminalMode(self._fd)
        try:
            self._term.enter()
        except termios.error as exc:
            self._close_fd()
            raise DeviceError(f"keyboard {self.name}: cannot set terminal mode: {exc}") from exc
        self._stop.clear()
        self._reader = threading.Thread(target=self._read_loop, name=f"keyboard-read-{self.name}", daemon=True)
        self._reader.start()
        self._ensure_ticker()

    def _read_loop(self) -> None:
        fd = self._fd
        assert fd is not None and self._term is not None
        try:
            while not self._stop.is_set():
                r, _, _ = select.select([fd], [], [], 0.05)
                if not r:
                    continue
                data = os.read(fd, 1024)
                if not data:
                    self.log.error("keyboard %s: terminal closed; keys stop (motion falls back to hold)",
                                   self.name)
                    return
                self.handle_raw("keys", data.decode("latin-1"), now())
        except OSError as exc:
            self.log.error("keyboard %s: terminal read failed (%s); keys stop", self.name, exc)
        finally:
            self._term.restore()
            with self._lock:
                self.tracker.clear()  # no key can stay held once the terminal is gone

    def _close_fd(self) -> None:
        if self._own_fd and self._fd is not None:
            os.close(self._fd)
        self._fd, self._own_fd = None, False

    def stop(self) -> None:
        self._stop.set()
        for th in (self._reader, self._ticker):
            if th is not None and th is not threading.current_thread():
                th.join(timeout=1.0)
        self._reader = self._ticker = None
        if self._term is not None:
            self._term.restore()
            self._term = None
        self._close_fd()

    @classmethod
    def probe(cls) -> Probe:
        try:
            fd = sys.stdin.fileno()
            is_tty = os.isatty(fd)
        except (OSError, ValueError):
            is_tty = False
        if is_tty:
            return Probe(cls.kind, True, f"stdin is a terminal ({os.ttyname(fd)}); works over SSH too")
        return Probe(cls.kind, False, "stdin is not a terminal: run teleop in one (ssh -t) or set params.tty")
