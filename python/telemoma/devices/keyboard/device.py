"""Terminal keyboard: one key per degree of freedom, works over SSH and without a display.

    params:
      keymap: my_keys.yaml   # a path or a file in configs/devices/ (default: keyboard_keymap.yaml)
      tty: /dev/pts/3        # read this terminal instead of stdin
      rate_hz: 50            # command rate while running
      speeds: {arm_linear: 0.05}            # override the keymap's speeds / timing
      timing: {repeat_timeout: 0.15}

The terminal is put in cbreak mode (no line buffering, no echo; Ctrl-C still interrupts) and
restored on stop, at exit, on SIGTERM/SIGHUP and when the reader fails (terminal.py); the key map
is keymap.py. Raw stream: `keys` (std_msgs/String): the bytes read from the terminal at that time
(latin-1), so a recorded session replays through `handle_raw` exactly like a live one.
"""

import os
import select
import sys
import termios
import threading
from typing import Any, Dict, Optional

import numpy as np

from ...channel.episodes import episode_request
from ...channel.schema import ArmCommand, BaseCommand, GripperCommand, HeadCommand, SafetySignal, TorsoCommand, now
from ...config import ConfigError
from ...config.params import Schema, number, section, text
from ..base import REPLAY_PARAMS, Device, DeviceError, DeviceParamError, Probe
from ..worker import Worker
from .keymap import (
    EPISODE_ACTIONS,
    SPEEDS,
    TIMING,
    Binding,
    check_timing,
    default_keymap_path,
    keymap_path,
    load_keymap,
    settings_schema,
)
from .terminal import KeyTracker, TerminalMode, decode_keys, key_label, open_terminal, show


def _keymap(name: str) -> str:
    path = keymap_path(name or None)
    if not os.path.isfile(path):
        known = sorted(f[:-5] for f in os.listdir(os.path.dirname(default_keymap_path())) if f.endswith(".yaml"))
        raise ValueError(f"no key map {name!r}: not a file, nor a name in configs/devices/ ({', '.join(known)})")
    load_keymap(path)  # a broken key map is an error now, with its own file:line
    return name


PARAMS = Schema(
    text("keymap", "", check=_keymap, help="a key map file, by path or by name in configs/devices/ "
                                          "(default keyboard_keymap.yaml)"),
    text("tty", None, help="read this terminal instead of stdin"),
    number("rate_hz", 50.0, 5.0, 500.0, help="command rate while running"),
    section("speeds", settings_schema(SPEEDS, defaults=False), help="override the key map's speeds"),
    section("timing", settings_schema(TIMING, defaults=False), help="override the key map's timing"),
) + REPLAY_PARAMS


class KeyboardDevice(Device):
    kind = "keyboard"
    RAW_TOPICS = {"keys": "std_msgs/String"}
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.read_params()
        self.keymap = load_keymap(p["keymap"])
        for overrides, target in ((p["speeds"], self.keymap.speeds), (p["timing"], self.keymap.timing)):
            target.update({k: v for k, v in overrides.items() if v is not None})
        try:
            check_timing(self.keymap.timing, f"device {self.name}: params")
        except ConfigError as exc:
            raise DeviceParamError(str(exc), ("params", "timing")) from exc
        self.rate = p["rate_hz"]
        self.tty_path: Optional[str] = p["tty"]
        t = self.keymap.timing
        self.tracker = KeyTracker(t["tap"], t["initial_delay"], t["repeat_timeout"])
        self.arms = [s for s in ("left", "right") if f"{s}_arm" in self.parts]
        self.active_arm = self.arms[0] if self.arms else "left"
        self.gripper_open: Dict[str, Optional[float]] = {"left": None, "right": None}
        self._pending = b""
        self._lock = threading.RLock()
        self._last_tick: Optional[float] = None
        self.ticker = Worker(f"keyboard-{self.name}", self.log)
        self.reader = Worker(f"keyboard-read-{self.name}", self.log)
        self._term: Optional[TerminalMode] = None
        self._fd: Optional[int] = None
        self._own_fd = False

    # -------------------------------------------------------------- which keys matter here
    def _relevant(self, b: Binding) -> bool:
        if b.action in ("estop", "reset") or b.action in EPISODE_ACTIONS:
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
        elif b.action in EPISODE_ACTIONS:
            ok, msg = episode_request(b.action.split(".")[1], f"keyboard {self.name}")
            (self.log.info if ok else self.log.warning)("keyboard %s: %s", self.name, msg)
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
        if not self.ticker.running and not self.ticker.stopping:
            self.ticker.start(lambda: self.ticker.every(self.rate, self.tick))

    # -------------------------------------------------------------- terminal
    def start(self) -> None:
        self._fd, self._own_fd = open_terminal(self.tty_path, f"keyboard {self.name}")
        show(self._fd, self.keymap_text())
        self._term = TerminalMode(self._fd)
        try:
            self._term.enter()
        except termios.error as exc:
            self._close_fd()
            raise DeviceError(f"keyboard {self.name}: cannot set terminal mode: {exc}") from exc
        self.ticker.reset()
        self.reader.start(self._read_loop)
        self._ensure_ticker()

    def _read_loop(self) -> None:
        fd = self._fd
        assert fd is not None and self._term is not None
        try:
            while not self.reader.stopping:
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
        self.reader.stop()
        self.ticker.stop()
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
