"""A device that plays a motion profile from its params: for tests, the dry-run demo, benchmarks.

    params:
      rate_hz: 50
      duration: 10            # s; then it goes silent (the channel's staleness takes over)
      arm_velocity: [0.02, 0, 0, 0, 0, 0]   # EE twist per arm (m/s, rad/s) while engaged
      base_twist: [0.1, 0, 0.2]
      torso_velocity: 0.01
      gripper_period: 4       # s for one open/close cycle (0 = keep open)
"""

import threading
import time
from typing import Any, List, Optional

import numpy as np

from ..channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand, now
from .base import Device, DeviceError


def _vec(params: Any, key: str, n: int, default: List[float]) -> np.ndarray:
    v = params.get(key, default)
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise DeviceError(f"scripted device: {key} must be {n} finite numbers, got {v!r}")
    return arr


class ScriptedDevice(Device):
    kind = "scripted"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.params
        self.rate = float(p.get("rate_hz", 50.0))
        if not 1.0 <= self.rate <= 1000.0:
            raise DeviceError(f"scripted device: rate_hz must be in [1, 1000], got {self.rate}")
        self.duration = float(p.get("duration", 1e9))
        self.arm_vel = _vec(p, "arm_velocity", 6, [0.0] * 6)
        self.base_twist = _vec(p, "base_twist", 3, [0.0] * 3)
        self.torso_vel = float(p.get("torso_velocity", 0.0))
        self.gripper_period = float(p.get("gripper_period", 0.0))
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.sent = 0

    def start(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"scripted-{self.name}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)

    def _run(self) -> None:
        t0 = time.monotonic()
        dt = 1.0 / self.rate
        k = 0
        while not self._stop.is_set():
            t = time.monotonic() - t0
            if t > self.duration:
                return
            self.step(t, dt, first=(k == 0))
            k += 1
            self._stop.wait(max(0.0, t0 + k * dt - time.monotonic()))

    def step(self, t: float, dt: float, first: bool = False) -> None:
        stamp = now()
        for side in ("left", "right"):
            delta = np.zeros(6) if first else self.arm_vel * dt
            self.emit(ArmCommand(side=side, source=self.name, delta=delta, engaged=True, stamp=stamp))
            if self.gripper_period > 0:
                opening = 0.5 + 0.5 * np.cos(2 * np.pi * t / self.gripper_period)
                self.emit(GripperCommand(side=side, opening=float(np.clip(opening, 0, 1)), source=self.name,
                                         stamp=stamp))
        self.emit(BaseCommand(twist=self.base_twist, source=self.name, stamp=stamp))
        if self.torso_vel:
            self.emit(TorsoCommand(source=self.name, delta=self.torso_vel * dt, stamp=stamp))
        self.sent += 1
