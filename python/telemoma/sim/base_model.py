"""Mobile base kinematics (ROS-free): a velocity command held until the controller's timeout, then zero,
integrated into odometry for an omnidirectional or a differential-drive base."""

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np


@dataclass
class Odometry:
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    vx: float = 0.0  # body frame
    vy: float = 0.0
    wz: float = 0.0


class BaseModel:
    def __init__(self, model: str, max_vel: Sequence[float], timeout: float,
                 max_acc: Optional[Sequence[float]] = None) -> None:
        if model not in ("omni", "diff"):
            raise ValueError(f"base model {model!r}: expected omni or diff")
        self.model = model
        self.max_vel = np.asarray(max_vel, dtype=np.float64)
        self.max_acc = None if max_acc is None else np.asarray(max_acc, dtype=np.float64)
        self.timeout = timeout
        self.cmd = np.zeros(3)
        self.cmd_time = -math.inf
        self.vel = np.zeros(3)
        self.odom = Odometry()

    def command(self, twist: Tuple[float, float, float], now: float) -> None:
        """Take (vx, vy, wz); raises ValueError for non-finite values (the base does not move)."""
        v = np.asarray(twist, dtype=np.float64)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"non-finite velocity command {list(twist)}")
        if self.model == "diff":
            v[1] = 0.0  # a differential drive cannot move sideways; the controllers ignore linear.y
        self.cmd = np.clip(v, -self.max_vel, self.max_vel)
        self.cmd_time = now

    def target(self, now: float) -> np.ndarray:
        return self.cmd if now - self.cmd_time <= self.timeout else np.zeros(3)

    def step(self, now: float, dt: float) -> Odometry:
        target = self.target(now)
        if self.max_acc is None:
            self.vel = target.copy()
        else:
            self.vel = self.vel + np.clip(target - self.vel, -self.max_acc * dt, self.max_acc * dt)
        vx, vy, wz = self.vel
        o = self.odom
        mid = o.yaw + 0.5 * wz * dt  # midpoint heading: exact for straight lines, 2nd order on arcs
        c, s = math.cos(mid), math.sin(mid)
        o.x += (c * vx - s * vy) * dt
        o.y += (s * vx + c * vy) * dt
        o.yaw = math.atan2(math.sin(o.yaw + wz * dt), math.cos(o.yaw + wz * dt))
        o.vx, o.vy, o.wz = float(vx), float(vy), float(wz)
        return o

    def wheel_rates(self, radius: float, separation: float) -> Tuple[float, float]:
        """Left and right wheel speeds (rad/s) of a differential drive at the current velocity."""
        vx, _, wz = self.vel
        return (vx - wz * separation / 2) / radius, (vx + wz * separation / 2) / radius
