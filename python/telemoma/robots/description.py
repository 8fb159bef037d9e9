"""The robot description an interface builds its chains and limits from: the transport's (the
`/robot_description` parameter live) or the bundled URDF."""

import logging
from typing import Any

from .base import RobotError

log = logging.getLogger("telemoma.robot")


def load_description(transport: Any, param: str, robot: str) -> str:
    value = transport.description(param)
    if value is not None:
        log.info("%s: robot description from the %s parameter", robot, param)
        return value
    from ..kinematics import bundled_urdf

    log.info("%s: no %s parameter; using the bundled description", robot, param)
    return bundled_urdf(robot)


def build_chain(robot: str, urdf: str, name: str) -> Any:
    """The kinematic chain `name` of robot `robot` (kinematics.CHAINS) from `urdf`."""
    from ..kinematics import CHAINS, Chain

    table = CHAINS[robot]
    if name not in table:
        raise RobotError(f"{robot}: unknown chain {name!r}; known: {', '.join(sorted(table))}")
    base, tip, kw = table[name]
    try:
        return Chain(urdf, base, tip, **kw)
    except ValueError as exc:
        raise RobotError(f"{robot}: cannot build the {base} -> {tip} chain from the robot description: {exc}") from exc
