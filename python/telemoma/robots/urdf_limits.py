"""Joint position/velocity limits read from a URDF string (for parts without a kinematic chain:
torso, head, grippers). The chains' own limits come from telemoma.kinematics."""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Dict, Sequence

from .base import RobotError


@dataclass(frozen=True)
class JointLimit:
    name: str
    lower: float
    upper: float
    velocity: float


def joint_limits(urdf_xml: str, names: Sequence[str]) -> Dict[str, JointLimit]:
    """Limits of `names`; RobotError naming the joint when one is absent or has no limits."""
    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise RobotError(f"robot description is not valid XML: {exc}") from exc
    joints = {j.get("name"): j for j in root.iter("joint")}
    out: Dict[str, JointLimit] = {}
    for n in names:
        j = joints.get(n)
        if j is None:
            raise RobotError(f"robot description has no joint {n!r}")
        lim = j.find("limit")
        if j.get("type") == "continuous":
            lo, hi = -math.inf, math.inf
        elif lim is None:
            raise RobotError(f"joint {n!r} has no <limit> in the robot description")
        else:
            lo, hi = float(lim.get("lower", "0")), float(lim.get("upper", "0"))
        vel = float(lim.get("velocity", "inf")) if lim is not None else math.inf
        out[n] = JointLimit(n, lo, hi, vel)
    return out
