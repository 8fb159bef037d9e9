"""3Dconnexion SpaceMouse: 6-DoF puck -> end-effector deltas, with mode switching between parts.

    params:
      index: 0              # which SpaceMouse (in enumeration order) - two mice: 0 and 1
      path: /dev/hidraw3    # or pick one by its HID path
      rate_hz: 50
      dead_zone: 0.08       # fraction of full deflection ignored around rest, per axis
      gains:                # velocity at full deflection
        arm_linear: 0.1     # m/s
        arm_angular: 0.5    # rad/s
        base_linear: 0.3    # m/s
        base_angular: 0.6   # rad/s
        torso: 0.05         # m/s
      buttons: {mode: 0, gripper: 1}   # button indices: cycle the part / toggle the gripper
      modes: [left_arm, right_arm, base, torso]   # cycle order (default: these, if assigned)
      reconnect_s: 1.0

Paper, appendix B: a side button cycles the controlled part (left arm, right arm, base, torso);
the other toggles the gripper of the arm being controlled. The arm being controlled is engaged
(re-anchored on each switch); the others hold. For the base only x, y and yaw are used (vx, vy,
wz), for the torso only z. Axes follow REP-103: x forward, y left, z up.

The device is read through hidapi (the `hidapi` package ships its own hidraw backend) and decoded
with pyspacemouse's device descriptions. Unplugged mid-session: a log line, every part holds
(base zero), and the device is looked for again every `reconnect_s`.

Raw streams: `state` (sensor_msgs/Joy: axes x, y, z, roll, pitch, yaw in [-1, 1]; buttons) and
`status` (std_msgs/String: "connected <name>" / "disconnected <reason>").
"""

import os
import threading
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand, now
from ..config.params import Schema, integer, items, number, section, text
from .base import REPLAY_PARAMS, Device, DeviceError, Probe
from .spacemouse_hid import UDEV_HINT, HidReport, _HidHandle, find_spacemice, known_models, probe_hint
from .worker import Retry, Worker

MODE_ORDER = ("left_arm", "right_arm", "base", "torso")
GAINS = {"arm_linear": (0.1, "m/s"), "arm_angular": (0.5, "rad/s"), "base_linear": (0.3, "m/s"),
         "base_angular": (0.6, "rad/s"), "torso": (0.05, "m/s")}
DEFAULT_GAINS = {k: v for k, (v, _) in GAINS.items()}


def apply_dead_zone(axes: np.ndarray, dz: float) -> np.ndarray:
    """Zero inside the dead zone, then rescale so the command starts from 0 at its edge."""
    mag = np.abs(axes)
    out = np.where(mag <= dz, 0.0, np.sign(axes) * (mag - dz) / (1.0 - dz))
    return np.clip(out, -1.0, 1.0)


# ---------------------------------------------------------------------------------- device


PARAMS = Schema(
    integer("index", 0, 0, 63, help="which SpaceMouse, in enumeration order (two mice: 0 and 1)"),
    text("path", None, help="or pick one by its HID path (/dev/hidraw3)"),
    number("rate_hz", 50.0, 1.0, 1000.0, help="command rate"),
    number("dead_zone", 0.08, 0.0, below=0.9, help="fraction of full deflection ignored around rest, per axis"),
    section("gains", Schema(*(number(k, v, above=0.0, hi=5.0, help=u) for k, (v, u) in GAINS.items())),
            help="velocity at full deflection"),
    section("buttons", Schema(integer("mode", 0, 0, 31, help="button that cycles the controlled part"),
                              integer("gripper", 1, 0, 31, help="button that toggles the gripper")),
            help="button indices"),
    items("modes", MODE_ORDER, MODE_ORDER, help="cycle order (the assigned ones of these)"),
    number("reconnect_s", 1.0, 0.05, 60.0, help="s between looks for an unplugged SpaceMouse"),
) + REPLAY_PARAMS


class SpaceMouseDevice(Device):
    kind = "spacemouse"
    RAW_TOPICS = {"state": "sensor_msgs/Joy", "status": "std_msgs/String"}
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.read_params()
        self.rate = p["rate_hz"]
        self.dead_zone = p["dead_zone"]
        self.gains = dict(p["gains"])
        self.button_mode = p["buttons"]["mode"]
        self.button_gripper = p["buttons"]["gripper"]
        self.modes = [m for m in p["modes"] if m in self.parts]
        if not self.modes and any(g in self.parts for g in ("left_gripper", "right_gripper")):
            raise DeviceError("spacemouse: assigned grippers but no arm, base or torso to drive")
        self.mode_index = 0
        self.index = p["index"]
        self.path: Optional[str] = p["path"]
        self.reconnect_s = p["reconnect_s"]
        self.gripper_open: Dict[str, Optional[float]] = {"left": None, "right": None}
        self.connected: Optional[bool] = None  # None: no status seen (a recording without one)
        self._prev_buttons: List[int] = []
        self._last_stamp: Optional[float] = None
        self._lock = threading.Lock()
        self.worker = Worker(f"spacemouse-{self.name}", self.log)
        self.retry = Retry(self.reconnect_s)
        self._handle: Optional[_HidHandle] = None
        self._axes = np.zeros(6)
        self._buttons: List[int] = []
        self._warned_missing = False

    @property
    def connect_attempts(self) -> int:
        return self.retry.attempts

    @property
    def mode(self) -> Optional[str]:
        return self.modes[self.mode_index] if self.modes else None

    # ------------------------------------------------------------------ parsing
    def handle_raw(self, topic: str, msg: Any, stamp: float) -> None:
        if topic == "status":
            self._status(str(getattr(msg, "data", msg)), stamp)
        elif topic == "state":
            self._state(msg, stamp)
        else:
            raise DeviceError(f"spacemouse: unknown raw topic {topic!r}")

    def _status(self, text: str, t: float) -> None:
        with self._lock:
            was = self.connected
            self.connected = text.startswith("connected")
            self._last_stamp = None
            self._prev_buttons = []
        if was and not self.connected:
            self.log.error("spacemouse %s: %s - holding every part; looking for it every %.1f s",
                           self.name, text, self.reconnect_s)
        elif self.connected and not was:
            self.log.info("spacemouse %s: %s; controlling %s", self.name, text, self.mode)
        self.hold(t)

    def _state(self, msg: Any, t: float) -> None:
        try:
            axes = np.asarray(msg.axes, dtype=float)
            buttons = [int(b) for b in msg.buttons]
        except (AttributeError, TypeError, ValueError) as exc:
            self.log.warning("spacemouse %s: unreadable state message ignored (%s)", self.name, exc)
            self.hold(t)
            return
        if axes.shape != (6,) or not np.all(np.isfinite(axes)) or np.any(np.abs(axes) > 2.0):
            self.log.warning("spacemouse %s: bad axes %s ignored; holding", self.name, axes.tolist())
            self.hold(t)
            return
        with self._lock:
            if self.connected is False:  # readings after an unplug are not the operator's
                unplugged = True
            else:
                unplugged = False
                prev = self._prev_buttons or [0] * len(buttons)
                self._prev_buttons = buttons
                dt = 0.0 if self._last_stamp is None else min(max(t - self._last_stamp, 0.0), 2.0 / self.rate)
                self._last_stamp = t
        if unplugged:
            self.hold(t)
            return
        pressed = [i for i, b in enumerate(buttons) if b and not (prev[i] if i < len(prev) else 0)]
        if self.button_mode in pressed and len(self.modes) > 1:
            self.mode_index = (self.mode_index + 1) % len(self.modes)
            self.log.info("spacemouse %s: now controlling %s", self.name, self.mode)
        if self.button_gripper in pressed:
            self._toggle_gripper(t)
        self.command(apply_dead_zone(axes, self.dead_zone), dt, t)

    def _toggle_gripper(self, t: float) -> None:
        mode = self.mode
        if mode not in ("left_arm", "right_arm"):
            return  # the gripper button acts on the arm being controlled
        side = mode.split("_")[0]
        if f"{side}_gripper" not in self.parts:
            return
        self.gripper_open[side] = self.toggled_opening(side, self.gripper_open[side])
        self.log.info("spacemouse %s: %s gripper %s", self.name, side,
                      "open" if self.gripper_open[side] else "closed")

    def command(self, axes: np.ndarray, dt: float, t: float) -> None:
        """Emit every assigned part's command: the controlled part moves, the others hold."""
        g = self.gains
        mode = self.mode
        for side in ("left", "right"):
            if f"{side}_arm" in self.parts:
                active = mode == f"{side}_arm"
                delta = np.zeros(6)
                if active:
                    delta[:3] = axes[:3] * g["arm_linear"] * dt
                    delta[3:] = axes[3:] * g["arm_angular"] * dt
                self.emit(ArmCommand(side=side, source=self.name, delta=delta, engaged=active, stamp=t))
            opening = self.gripper_open[side]
            if opening is not None and f"{side}_gripper" in self.parts:
                self.emit(GripperCommand(side=side, opening=opening, source=self.name, stamp=t))
        if "base" in self.parts:
            twist = np.zeros(3)
            if mode == "base":
                twist = np.array([axes[0] * g["base_linear"], axes[1] * g["base_linear"],
                                  axes[5] * g["base_angular"]])
            self.emit(BaseCommand(twist=twist, source=self.name, stamp=t))
        if "torso" in self.parts:
            dz = float(axes[2] * g["torso"] * dt) if mode == "torso" else 0.0
            self.emit(TorsoCommand(source=self.name, delta=dz, stamp=t))

    def hold(self, t: float) -> None:
        """Every part holds: arms disengaged, base zero twist, torso still."""
        for side in ("left", "right"):
            if f"{side}_arm" in self.parts:
                self.emit(ArmCommand(side=side, source=self.name, delta=np.zeros(6), engaged=False, stamp=t))
        if "base" in self.parts:
            self.emit(BaseCommand(twist=np.zeros(3), source=self.name, stamp=t))
        if "torso" in self.parts:
            self.emit(TorsoCommand(source=self.name, delta=0.0, stamp=t))

    # ------------------------------------------------------------------ live hardware
    def _select(self) -> Tuple[str, HidReport]:
        mice = find_spacemice()
        if self.path:
            for path, m in mice:
                if path == self.path or os.path.realpath(path) == os.path.realpath(self.path):
                    return path, m
            raise OSError(f"no SpaceMouse at {self.path}")
        if self.index >= len(mice):
            raise OSError(f"SpaceMouse #{self.index} not found ({len(mice)} connected)")
        return mice[self.index]

    def _connect(self, t: float) -> None:
        try:
            path, model = self._select()
            self._handle = _HidHandle(path, model)
        except OSError as exc:
            if not self._warned_missing:
                self.log.error("spacemouse %s: %s; holding every part, retrying every %.1f s (%s)",
                               self.name, exc, self.reconnect_s, probe_hint())
                self._warned_missing = True
            return
        self._warned_missing = False
        self._axes = np.zeros(6)
        self._buttons = [0] * len(model.buttons)
        self.handle_raw("status", f"connected {model.name} at {path}", t)

    def _make_joy(self) -> Any:
        try:
            from sensor_msgs.msg import Joy
        except ImportError:  # no ROS messages: the parser only needs .axes and .buttons
            return _Joy(list(self._axes), list(self._buttons))
        return Joy(axes=[float(a) for a in self._axes], buttons=list(self._buttons))

    def start(self) -> None:
        try:
            import hid  # noqa: F401
            import pyspacemouse  # noqa: F401
        except ImportError as exc:
            raise DeviceError(f"spacemouse {self.name}: {exc}; pip install hidapi pyspacemouse") from exc
        self.worker.start(lambda: self.worker.every(self.rate, self._poll))

    def _poll(self) -> None:
        """One read of the hardware: (re)connect when due, else read and parse its reports. An error is
        logged by the worker and the loop goes on; staleness holds the parts meanwhile."""
        t = now()
        if self._handle is None:
            if self.retry.due(t):
                self._connect(t)
            if self._handle is None:
                self.hold(t)
                return
        assert self._handle is not None
        try:
            self._handle.read_all(self._axes, self._buttons)
        except (OSError, ValueError) as exc:
            self._handle.close()
            self._handle = None
            self.retry.after_failure(t)
            self.handle_raw("status", f"disconnected (unplugged? {exc})", t)
        else:
            self.handle_raw("state", self._make_joy(), t)

    def stop(self) -> None:
        self.worker.stop()
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    @classmethod
    def probe(cls) -> Probe:
        try:
            mice = find_spacemice()
        except ImportError as exc:
            return Probe(cls.kind, False, f"{exc}: pip install hidapi pyspacemouse")
        except (OSError, RuntimeError) as exc:
            return Probe(cls.kind, False, f"HID enumeration failed: {exc}")
        if mice:
            unreadable = [p for p, _ in mice if p.startswith("/dev/") and not os.access(p, os.R_OK | os.W_OK)]
            names = ", ".join(f"{m.name} at {p}" for p, m in mice)
            if unreadable:
                return Probe(cls.kind, False, f"found {names} but no permission on {', '.join(unreadable)}: "
                             f"{UDEV_HINT}")
            return Probe(cls.kind, True, f"found {names}")
        return Probe(cls.kind, False, f"no SpaceMouse found: {probe_hint()}")


@dataclass
class _Joy:
    axes: List[float]
    buttons: List[int]


__all__ = ["PARAMS", "HidReport", "SpaceMouseDevice", "apply_dead_zone", "find_spacemice", "known_models"]
