"""Robot profiles: which parts a robot has, its limits and its safety timeouts (configs/robots/).

The types are the channel's (channel/profile.py); this module reads and validates the files. Every
value is checked by the one parameter schema: unknown keys, NaN, inf and out-of-range values are
errors with file:line.
"""

import os
from typing import Any, Optional

from ..channel.profile import Limits, RobotProfile, Timeouts
from ..channel.schema import SIDES
from ..config import ConfigError, LoadedYaml, load_yaml
from ..config.cameras import parse_cameras
from ..config.fields import schema_of
from ..config.params import Param, ParamError, Schema, choice, flag, mapping, section, text
from ..paths import configs_dir

ROBOTS = ("tiago", "hsr", "fetch")


def _arms(v: Any) -> Any:
    if not v or len(set(v)) != len(v):
        raise ValueError(f"expected a non-empty list of distinct sides from {SIDES}, got {v!r}")
    return tuple(v)


PROFILE = Schema(
    text("name", None, help="robot name (default: the file's robot)"),
    Param("arms", (), "the channel arm slots this robot has", "list", choices=SIDES, check=_arms),
    choice("base", None, ("omni", "diff"), help="omni or diff drive"),
    flag("torso", False, help="has a torso lift"),
    flag("head", False, help="has a pan/tilt head"),
    section("limits", schema_of(Limits), cls=Limits, help="per-tick and velocity limits"),
    section("timeouts", schema_of(Timeouts), cls=Timeouts, help="staleness timeouts (s)"),
    mapping("interface", help="robot-interface options (robots/<robot>.py SPEC)"),
    mapping("cameras", help="camera streams recorded with --record and published by `sim --camera` "
                            "(config/cameras.py)"),
    mapping("collision", help="self-collision shapes, pairs and margin (telemoma.kinematics.collision)"),
)
_REQUIRED = {"arms": "a non-empty list of distinct sides from ('left', 'right')", "base": "'omni' or 'diff'",
             "torso": "true or false", "head": "true or false"}
_ERRORS = {"arms": "expected a non-empty list of distinct sides from ('left', 'right')",
           "base": "expected 'omni' or 'diff'", "torso": "expected true or false", "head": "expected true or false"}


def parse_profile(robot: str, y: LoadedYaml) -> RobotProfile:
    """A profile from already loaded data (a file, or one merged with overrides)."""
    d = y.data
    if not isinstance(d, dict):
        raise y.error("a robot profile must be a mapping")
    for k, what in _REQUIRED.items():
        if k not in d:
            raise y.error(f"{k}: missing; expected {what}")
    try:
        v = PROFILE.validate(d)
    except ParamError as exc:
        key = exc.keys[0] if exc.keys else None
        if key in _ERRORS and len(exc.keys) == 1:  # the profile's own wording for its top-level keys
            raise y.error(f"{key}: {_ERRORS[key]}, got {d.get(key)!r}", key) from exc
        raise y.error(str(exc), *exc.keys) from exc
    if d.get("collision") is not None:  # checked here too, so that a bad section fails at load (file:line)
        from ..kinematics.collision import parse_collision

        parse_collision(y, d["collision"])
    return RobotProfile(name=str(v["name"] or robot), arms=tuple(v["arms"]), base=v["base"], torso=v["torso"],
                        head=v["head"], limits=v["limits"], timeouts=v["timeouts"],
                        interface=dict(v["interface"] or {}), path=y.path,
                        cameras=parse_cameras(d.get("cameras"), y.where("cameras")))


def load_profile(robot: str, path: Optional[str] = None) -> RobotProfile:
    """The profile of `robot` from configs/robots/<robot>.yaml (or `path`)."""
    if path is None:
        if robot not in ROBOTS:
            raise ConfigError(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}")
        path = os.path.join(configs_dir(), "robots", f"{robot}.yaml")
    return parse_profile(robot, load_yaml(path))


__all__ = ["ROBOTS", "Limits", "RobotProfile", "Timeouts", "load_profile", "parse_profile"]
