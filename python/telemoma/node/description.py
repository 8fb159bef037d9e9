"""Which robot a robot description (URDF) belongs to, so teleop for one robot started against another
robot's simulator says so instead of failing to build a kinematic chain."""

import re
from typing import Optional

_ROBOT_TAG = re.compile(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']+)[\"']")
_PREFIXES = (("tiago", "tiago"), ("hsr", "hsr"), ("fetch", "fetch"))


def urdf_robot_name(xml: str) -> Optional[str]:
    m = _ROBOT_TAG.search(xml[:20000])
    return m.group(1) if m else None


def robot_of(xml: str) -> Optional[str]:
    """tiago, hsr or fetch for a description of one of them; None for anything else."""
    name = (urdf_robot_name(xml) or "").lower()
    for prefix, robot in _PREFIXES:
        if name.startswith(prefix):
            return robot
    return None


def mismatch(xml: object, robot: str, param: str) -> Optional[str]:
    """An error message when `xml` (the value of `param`) describes another known robot, else None."""
    if not isinstance(xml, str):
        return None
    other = robot_of(xml)
    if other is None or other == robot:
        return None
    return (f"{param} describes a {other} (URDF robot name {urdf_robot_name(xml)!r}), not a {robot}: is the "
            f"{other} simulator running? Start `telemoma sim --robot {robot}` (or the {robot}), or run teleop "
            f"with --robot {other}")
