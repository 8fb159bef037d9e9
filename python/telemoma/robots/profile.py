"""Robot profiles: which parts a robot has, its limits and its safety timeouts (configs/robots/)."""

import os
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

from ..channel.schema import SIDES
from ..config import ConfigError, LoadedYaml, load_yaml
from ..paths import configs_dir

ROBOTS = ("tiago", "hsr", "fetch")


@dataclass(frozen=True)
class Limits:
    ee_step_m: float = 0.01  # max end-effector translation per tick
    ee_step_rad: float = 0.05  # max end-effector rotation per tick
    base_max_vel: Tuple[float, float, float] = (0.5, 0.5, 1.0)  # vx, vy, wz
    base_max_acc: Tuple[float, float, float] = (1.0, 1.0, 2.0)
    torso_range: Tuple[float, float] = (0.0, 0.35)
    torso_max_vel: float = 0.07
    head_max_vel: float = 1.0


@dataclass(frozen=True)
class Timeouts:
    """Seconds after which a silent part falls back (base -> zero twist, arm/torso -> hold)."""

    base: float = 0.2
    arm: float = 0.2
    gripper: float = 1.0
    torso: float = 0.2
    head: float = 0.5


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

    @property
    def parts(self) -> Tuple[str, ...]:
        out = [f"{s}_arm" for s in self.arms] + [f"{s}_gripper" for s in self.arms] + ["base"]
        if self.torso:
            out.append("torso")
        if self.head:
            out.append("head")
        return tuple(out)


def _floats(y: LoadedYaml, keys: Tuple[str, ...], n: int, positive: bool = True) -> Tuple[float, ...]:
    v = y.data
    for k in keys:
        v = v[k]
    if not isinstance(v, list) or len(v) != n or not all(isinstance(x, (int, float)) for x in v):
        raise y.error(f"{'.'.join(keys)}: expected a list of {n} numbers, got {v!r}", *keys)
    if positive and any(x <= 0 for x in v):
        raise y.error(f"{'.'.join(keys)}: values must be > 0, got {v!r}", *keys)
    return tuple(float(x) for x in v)


def _positive(y: LoadedYaml, keys: Tuple[str, ...]) -> float:
    v = y.data
    for k in keys:
        v = v[k]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
        raise y.error(f"{'.'.join(keys)}: expected a number > 0, got {v!r}", *keys)
    return float(v)


_TOP = {"name", "arms", "base", "torso", "head", "limits", "timeouts", "interface"}


def load_profile(robot: str, path: Optional[str] = None) -> RobotProfile:
    """The profile of `robot` from configs/robots/<robot>.yaml (or `path`)."""
    if path is None:
        if robot not in ROBOTS:
            raise ConfigError(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}")
        path = os.path.join(configs_dir(), "robots", f"{robot}.yaml")
    return parse_profile(robot, load_yaml(path))


def parse_profile(robot: str, y: LoadedYaml) -> RobotProfile:
    """A profile from already loaded data (a file, or a file merged with the node's ~profile parameter)."""
    d = y.data
    if not isinstance(d, dict):
        raise y.error("a robot profile must be a mapping")
    unknown = set(d) - _TOP
    if unknown:
        k = sorted(unknown)[0]
        raise y.error(f"unknown key {k!r}; allowed: {', '.join(sorted(_TOP))}", k)
    arms = d.get("arms")
    if not isinstance(arms, list) or not arms or any(a not in SIDES for a in arms) or len(set(arms)) != len(arms):
        raise y.error(f"arms: expected a non-empty list of distinct sides from {SIDES}, got {arms!r}", "arms")
    if d.get("base") not in ("omni", "diff"):
        raise y.error(f"base: expected 'omni' or 'diff', got {d.get('base')!r}", "base")
    for k in ("torso", "head"):
        if not isinstance(d.get(k), bool):
            raise y.error(f"{k}: expected true or false, got {d.get(k)!r}", k)
    lim = d.get("limits", {}) or {}
    lk = set(Limits.__dataclass_fields__)
    for k in lim:
        if k not in lk:
            raise y.error(f"limits: unknown key {k!r}; allowed: {', '.join(sorted(lk))}", "limits", k)
    kw: Dict[str, Any] = {}
    for k in lim:
        if k in ("base_max_vel", "base_max_acc"):
            kw[k] = _floats(y, ("limits", k), 3)
        elif k == "torso_range":
            r = _floats(y, ("limits", k), 2, positive=False)
            if not r[0] < r[1]:
                raise y.error(f"limits.torso_range: lower must be < upper, got {list(r)}", "limits", k)
            kw[k] = r
        else:
            kw[k] = _positive(y, ("limits", k))
    to = d.get("timeouts", {}) or {}
    tk = set(Timeouts.__dataclass_fields__)
    for k in to:
        if k not in tk:
            raise y.error(f"timeouts: unknown key {k!r}; allowed: {', '.join(sorted(tk))}", "timeouts", k)
    tkw = {k: _positive(y, ("timeouts", k)) for k in to}
    iface = d.get("interface", {}) or {}
    if not isinstance(iface, dict):
        raise y.error("interface: expected a mapping", "interface")
    return RobotProfile(
        name=str(d.get("name", robot)),
        arms=tuple(arms),
        base=d["base"],
        torso=d["torso"],
        head=d["head"],
        limits=Limits(**kw),
        timeouts=Timeouts(**tkw),
        interface=iface,
        path=y.path,
    )
