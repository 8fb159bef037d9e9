"""The joint tree of a URDF: what the simulator needs for limits, mimics and tf.

Read by the project's one URDF reader (urdfdom, in the C++ extension: telemoma.kinematics.UrdfTree), so
the simulator, the robot interface and the IK see the same joints and limits. `lower`/`upper` are the
soft limits (<safety_controller>) where the URDF has them, as the real controllers enforce them.
"""

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from telemoma.errors import TelemomaError
from telemoma.frames import quat_from_rotvec, quat_multiply

MOVABLE = ("revolute", "continuous", "prismatic")


class UrdfError(TelemomaError, ValueError):
    pass


@dataclass(frozen=True)
class Joint:
    name: str
    type: str  # revolute, continuous, prismatic, fixed (zero-range revolute joints are read as fixed)
    parent: str
    child: str
    xyz: Tuple[float, float, float]
    quat: Tuple[float, float, float, float]  # origin rotation (x, y, z, w)
    axis: Tuple[float, float, float]
    lower: float  # soft limits where the URDF has them, else <limit>
    upper: float
    velocity: float  # m/s or rad/s; inf when the URDF gives none
    mimic: Optional[Tuple[str, float, float]] = None  # (joint, multiplier, offset)
    hard_lower: float = -math.inf  # <limit>
    hard_upper: float = math.inf

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE

    @property
    def bounded(self) -> bool:
        return self.type in ("revolute", "prismatic")

    def transform(self, q: float) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
        """Parent -> child translation and rotation at position q."""
        if self.type == "prismatic":
            a = self.axis
            # the joint displacement is along the axis in the joint frame (after the origin rotation)
            d = _rotate(self.quat, (a[0] * q, a[1] * q, a[2] * q))
            return (self.xyz[0] + d[0], self.xyz[1] + d[1], self.xyz[2] + d[2]), self.quat
        if self.type in ("revolute", "continuous"):
            rot = quat_from_rotvec(np.asarray(self.axis) * q)
            return self.xyz, tuple(quat_multiply(np.asarray(self.quat), rot))  # type: ignore[return-value]
        return self.xyz, self.quat


def _rotate(q: Sequence[float], v: Sequence[float]) -> Tuple[float, float, float]:
    x, y, z, w = q
    # v' = v + 2w(u x v) + 2u x (u x v), u = (x, y, z)
    cx = y * v[2] - z * v[1]
    cy = z * v[0] - x * v[2]
    cz = x * v[1] - y * v[0]
    return (v[0] + 2 * (w * cx + y * cz - z * cy),
            v[1] + 2 * (w * cy + z * cx - x * cz),
            v[2] + 2 * (w * cz + x * cy - y * cx))


@dataclass
class UrdfModel:
    name: str
    root: str
    joints: Dict[str, Joint]  # in document order
    children: Dict[str, List[str]]  # link -> joint names whose parent is that link

    @classmethod
    def from_string(cls, xml: str) -> "UrdfModel":
        from telemoma.kinematics import UrdfTree

        try:  # XML-level problems get XML-level messages; the content is urdfdom's
            robot = ET.fromstring(xml)
        except ET.ParseError as exc:
            raise UrdfError(f"URDF is not valid XML: {exc}") from None
        if robot.tag != "robot":
            raise UrdfError(f"URDF root element is <{robot.tag}>, expected <robot>")
        try:
            tree = UrdfTree(xml)
        except ValueError as exc:
            raise UrdfError(str(exc)) from None
        # urdfdom keeps joints in a map: restore the document order (joint_states, tf follow it)
        order = {n: k for k, n in enumerate(re.findall(r'<joint\s[^>]*?name\s*=\s*["\']([^"\']+)', xml))}
        joints: Dict[str, Joint] = {}
        for tj in sorted(tree.joints, key=lambda j: order.get(j.name, len(order))):
            joints[tj.name] = _joint(tj)
        children: Dict[str, List[str]] = {}
        for j in joints.values():
            children.setdefault(j.parent, []).append(j.name)
        return cls(tree.robot_name, tree.root, joints, children)

    @classmethod
    def from_file(cls, path: str) -> "UrdfModel":
        with open(path, encoding="utf-8") as f:
            return cls.from_string(f.read())

    def movable(self) -> List[Joint]:
        return [j for j in self.joints.values() if j.movable]

    def independent(self) -> List[Joint]:
        """Movable joints that are not mimics: the ones a controller commands."""
        return [j for j in self.joints.values() if j.movable and j.mimic is None]

    def resolve_mimics(self, positions: Dict[str, float]) -> Dict[str, float]:
        """`positions` plus every mimic joint's value (chains of mimics resolved)."""
        out = dict(positions)
        for _ in range(len(self.joints)):
            changed = False
            for j in self.joints.values():
                if j.mimic and j.mimic[0] in out:
                    v = out[j.mimic[0]] * j.mimic[1] + j.mimic[2]
                    if out.get(j.name) != v:
                        out[j.name] = v
                        changed = True
            if not changed:
                break
        return out


def _joint(tj: "object") -> Joint:
    """A Joint from the C++ reader's UrdfJoint."""
    jtype = tj.type  # type: ignore[attr-defined]
    lower, upper = float(tj.lower), float(tj.upper)  # type: ignore[attr-defined]
    if jtype == "fixed" and tj.urdf_type in ("revolute", "prismatic"):  # type: ignore[attr-defined]
        lower, upper = float(tj.hard_lower), float(tj.hard_upper)  # type: ignore[attr-defined]
    elif jtype in ("fixed", "continuous"):
        lower, upper = -math.inf, math.inf
    xyz = tuple(float(v) for v in tj.xyz)  # type: ignore[attr-defined]
    quat = tuple(float(v) for v in tj.quat_xyzw)  # type: ignore[attr-defined]
    axis = tuple(float(v) for v in tj.axis)  # type: ignore[attr-defined]
    mimic = tj.mimic  # type: ignore[attr-defined]
    return Joint(tj.name, jtype, tj.parent, tj.child, xyz, quat, axis,  # type: ignore[arg-type, attr-defined]
                 lower, upper, float(tj.velocity), tuple(mimic) if mimic else None,  # type: ignore[attr-defined]
                 float(tj.hard_lower), float(tj.hard_upper))  # type: ignore[attr-defined]
