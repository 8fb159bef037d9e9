"""Robot interfaces: one module per robot, plus the dry-run robot."""

import importlib
from typing import Any

from .base import RobotError, RobotInterface
from .profile import ROBOTS, RobotProfile, load_profile

# robot -> (module, class). Each class takes (profile, **options) and talks to that robot's real
# controller topics/actions (or the fake-controller simulator, which exposes the same).
ROBOT_CLASSES = {
    "tiago": ("telemoma.robots.tiago", "TiagoRobot"),
    "hsr": ("telemoma.robots.hsr", "HsrRobot"),
    "fetch": ("telemoma.robots.fetch", "FetchRobot"),
}


def create_robot(profile: RobotProfile, dry_run: bool = False, **options: Any) -> RobotInterface:
    if dry_run:
        from .dry_run import DryRunRobot

        return DryRunRobot(profile, **options)
    if profile.name not in ROBOT_CLASSES:
        raise RobotError(f"no robot interface for {profile.name!r}; known: {', '.join(ROBOT_CLASSES)}")
    module, cls = ROBOT_CLASSES[profile.name]
    return getattr(importlib.import_module(module), cls)(profile, **options)


__all__ = ["ROBOTS", "RobotError", "RobotInterface", "RobotProfile", "create_robot", "load_profile"]
