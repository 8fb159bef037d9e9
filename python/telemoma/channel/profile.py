"""What the channel needs to know about a robot: its parts, limits and safety timeouts.

The robot profiles in configs/robots/ are loaded into these types (robots/profile.py); the
channel only reads them. Every field declares its parameter (config/params.py), so a profile with
an unknown key, a NaN, an inf or an out-of-range value is refused with file:line.
"""

import math
from dataclasses import dataclass, field
from typing import Any, Dict, Tuple

from ..config.cameras import CameraSpec
from ..config.fields import param
from ..config.params import Rule
from .schema import MAX_DELTA_M, MAX_DELTA_RAD, MAX_TWIST, SIDES


@dataclass(frozen=True)
class Limits:
    ee_step_m: float = param(0.01, above=0.0, help="max end-effector translation per tick (m; commands are bounded "
                                                   f"to {MAX_DELTA_M} m anyway)")
    ee_step_rad: float = param(0.05, above=0.0, hi=MAX_DELTA_RAD, help="max end-effector rotation per tick (rad)")
    base_max_vel: Tuple[float, float, float] = param((0.5, 0.5, 1.0), above=0.0, hi=MAX_TWIST,
                                                     help="vx, vy (m/s), wz (rad/s)")
    base_max_acc: Tuple[float, float, float] = param((1.0, 1.0, 2.0), above=0.0, hi=50.0,
                                                     help="vx, vy (m/s^2), wz (rad/s^2)")
    torso_range: Tuple[float, float] = param((0.0, 0.35), lo=-2.0, hi=2.0, help="lower, upper torso height (m)")
    torso_max_vel: float = param(0.07, above=0.0, hi=1.0, help="m/s")
    head_max_vel: float = param(1.0, above=0.0, hi=2 * math.pi, help="rad/s")

    RULES = (Rule("torso_range", "lower must be < upper", lambda v: v["torso_range"][0] < v["torso_range"][1]),)


@dataclass(frozen=True)
class Timeouts:
    """Seconds after which a silent part falls back (base -> zero twist, arm/torso -> hold)."""

    base: float = param(0.2, above=0.0, hi=10.0, help="s")
    arm: float = param(0.2, above=0.0, hi=10.0, help="s")
    gripper: float = param(1.0, above=0.0, hi=10.0, help="s")
    torso: float = param(0.2, above=0.0, hi=10.0, help="s")
    head: float = param(0.5, above=0.0, hi=10.0, help="s")


@dataclass(frozen=True)
class RobotProfile:
    name: str
    arms: Tuple[str, ...]  # channel slots this robot has ("left", "right")
    base: str  # "omni" or "diff"
    torso: bool
    head: bool
    limits: Limits = field(default_factory=Limits)
    timeouts: Timeouts = field(default_factory=Timeouts)
    interface: Dict[str, Any] = field(default_factory=dict)  # robot-interface specifics (topics, ...)
    path: str = ""
    cameras: Tuple[CameraSpec, ...] = ()  # recorded camera streams (config/cameras.py)

    @property
    def parts(self) -> Tuple[str, ...]:
        out = [f"{s}_arm" for s in self.arms] + [f"{s}_gripper" for s in self.arms] + ["base"]
        if self.torso:
            out.append("torso")
        if self.head:
            out.append("head")
        return tuple(out)


__all__ = ["SIDES", "Limits", "RobotProfile", "Timeouts"]
