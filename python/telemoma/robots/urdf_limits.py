"""Joint position/velocity limits read from a URDF string (for parts without a kinematic chain:
torso, head, grippers). Read by the project's one URDF reader (telemoma.kinematics.UrdfTree, urdfdom);
position limits are the soft limits (<safety_controller>) where the URDF has them, as the robot's
controllers enforce them. The chains' own limits come from telemoma.kinematics.Chain."""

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
    from ..kinematics import UrdfTree

    try:
        ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise RobotError(f"robot description is not valid XML: {exc}") from exc
    try:
        tree = UrdfTree(urdf_xml)
    except ValueError as exc:
        raise RobotError(f"robot description: {exc}") from exc
    out: Dict[str, JointLimit] = {}
    for n in names:
        try:
            j = tree.joint(n)
        except ValueError:
            raise RobotError(f"robot description has no joint {n!r}") from None
        if j.urdf_type == "continuous":
            lo, hi = -math.inf, math.inf
        elif j.urdf_type in ("revolute", "prismatic"):
            lo, hi = (j.lower, j.upper) if j.type != "fixed" else (j.hard_lower, j.hard_upper)
        else:
            raise RobotError(f"joint {n!r} has no <limit> in the robot description")
        out[n] = JointLimit(n, lo, hi, j.velocity)
    return out
