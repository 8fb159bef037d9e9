"""A device that plays a motion profile from its params: for tests, the dry-run demo, benchmarks.

    params:
      rate_hz: 50
      duration: 10            # s; then it goes silent (the channel's staleness takes over)
      arm_velocity: [0.02, 0, 0, 0, 0, 0]   # EE twist per arm (m/s, rad/s) while engaged
      base_twist: [0.1, 0, 0.2]
      torso_velocity: 0.01
      gripper_period: 4       # s for one open/close cycle (0 = keep open)
"""

import math
import time
from typing import Any

import numpy as np

from ..channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand, now
from ..config.params import Schema, number, vector
from .base import REPLAY_PARAMS, Device
from .worker import Worker

PARAMS = Schema(
    number("rate_hz", 50.0, 1.0, 1000.0, help="samples per second"),
    number("duration", 1e9, above=0.0, help="s of motion; then the device goes silent"),
    vector("arm_velocity", [0.0] * 6, 6, -1.0, 1.0, help="EE twist per arm while engaged (m/s, rad/s)"),
    vector("base_twist", [0.0] * 3, 3, -5.0, 5.0, help="vx, vy (m/s), wz (rad/s)"),
    number("torso_velocity", 0.0, -0.5, 0.5, help="m/s"),
    number("gripper_period", 0.0, 0.0, 3600.0, help="s for one open/close cycle (0 = keep open)"),
) + REPLAY_PARAMS


class ScriptedDevice(Device):
    kind = "scripted"
    PARAMS = PARAMS

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        p = self.read_params()
        self.rate = p["rate_hz"]
        self.duration = p["duration"]
        self.arm_vel = np.array(p["arm_velocity"])
        self.base_twist = np.array(p["base_twist"])
        self.torso_vel = p["torso_velocity"]
        self.gripper_period = p["gripper_period"]
        self.worker = Worker(f"scripted-{self.name}", self.log)
        self.sent = 0

    def start(self) -> None:
        self.worker.start(self._run)

    def stop(self) -> None:
        self.worker.stop()

    def _run(self) -> None:
        t0 = time.monotonic()
        dt = 1.0 / self.rate
        k = 0
        while not self.worker.stopping:
            t = time.monotonic() - t0
            if t > self.duration:
                return
            self.step(t, dt, first=(k == 0))
            k += 1
            self.worker.wait(t0 + k * dt - time.monotonic())

    def step(self, t: float, dt: float, first: bool = False) -> None:
        stamp = now()
        for side in ("left", "right"):
            delta = np.zeros(6) if first else self.arm_vel * dt
            self.emit(ArmCommand(side=side, source=self.name, delta=delta, engaged=True, stamp=stamp))
            if self.gripper_period > 0:
                opening = 0.5 + 0.5 * math.cos(2 * math.pi * t / self.gripper_period)
                self.emit(GripperCommand(side=side, opening=float(np.clip(opening, 0, 1)), source=self.name,
                                         stamp=stamp))
        self.emit(BaseCommand(twist=self.base_twist, source=self.name, stamp=stamp))
        if self.torso_vel:
            self.emit(TorsoCommand(source=self.name, delta=self.torso_vel * dt, stamp=stamp))
        self.sent += 1
