"""The joint tree of a URDF, read with xml.etree: what the simulator needs for limits, mimics and tf.

Deliberately independent of the C++ kinematics so the simulator runs where the extension is not built.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from telemoma.errors import TelemomaError
from telemoma.frames import quat_from_rotvec, quat_multiply, quat_normalize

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
    lower: float
    upper: float
    velocity: float  # m/s or rad/s; inf when the URDF gives none
    mimic: Optional[Tuple[str, float, float]] = None  # (joint, multiplier, offset)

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


def quat_from_rpy(r: float, p: float, y: float) -> Tuple[float, float, float, float]:
    """URDF rpy (fixed-axis roll, pitch, yaw) as a quaternion: R = Rz(y) Ry(p) Rx(r)."""
    qx = quat_from_rotvec((r, 0.0, 0.0))
    qy = quat_from_rotvec((0.0, p, 0.0))
    qz = quat_from_rotvec((0.0, 0.0, y))
    return tuple(quat_multiply(quat_multiply(qz, qy), qx))  # type: ignore[return-value]


def _floats(text: Optional[str], n: int, default: Sequence[float], what: str) -> Tuple[float, ...]:
    if text is None:
        return tuple(default)
    try:
        vals = tuple(float(v) for v in text.split())
    except ValueError:
        raise UrdfError(f"{what}: not numbers: {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise UrdfError(f"{what}: expected {n} finite numbers, got {text!r}")
    return vals


@dataclass
class UrdfModel:
    name: str
    root: str
    joints: Dict[str, Joint]  # in document order
    children: Dict[str, List[str]]  # link -> joint names whose parent is that link

    @classmethod
    def from_string(cls, xml: str) -> "UrdfModel":
        try:
            robot = ET.fromstring(xml)
        except ET.ParseError as exc:
            raise UrdfError(f"URDF is not valid XML: {exc}") from None
        if robot.tag != "robot":
            raise UrdfError(f"URDF root element is <{robot.tag}>, expected <robot>")
        links = [ln.get("name") for ln in robot.findall("link")]
        joints: Dict[str, Joint] = {}
        for el in robot.findall("joint"):
            j = _read_joint(el)
            if j.name in joints:
                raise UrdfError(f"joint {j.name!r} is defined twice")
            joints[j.name] = j
        children: Dict[str, List[str]] = {}
        child_links = set()
        for j in joints.values():
            children.setdefault(j.parent, []).append(j.name)
            if j.child in child_links:
                raise UrdfError(f"link {j.child!r} has two parent joints")
            child_links.add(j.child)
        roots = [ln for ln in links if ln not in child_links]
        if len(roots) != 1:
            raise UrdfError(f"URDF must have exactly one root link, found {roots}")
        for j in joints.values():
            if j.mimic and j.mimic[0] not in joints:
                raise UrdfError(f"joint {j.name!r} mimics unknown joint {j.mimic[0]!r}")
        return cls(robot.get("name", ""), roots[0], joints, children)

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


def _read_joint(el: ET.Element) -> Joint:
    name = el.get("name")
    jtype = el.get("type")
    if not name or jtype not in MOVABLE + ("fixed", "floating", "planar"):
        raise UrdfError(f"joint {name!r}: unsupported or missing type {jtype!r}")
    parent, child = el.find("parent"), el.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise UrdfError(f"joint {name!r}: needs <parent link=...> and <child link=...>")
    origin = el.find("origin")
    xyz = _floats(origin.get("xyz") if origin is not None else None, 3, (0, 0, 0), f"joint {name} origin xyz")
    rpy = _floats(origin.get("rpy") if origin is not None else None, 3, (0, 0, 0), f"joint {name} origin rpy")
    axis_el = el.find("axis")
    axis = _floats(axis_el.get("xyz") if axis_el is not None else None, 3, (1, 0, 0), f"joint {name} axis")
    if jtype in MOVABLE:
        axis = tuple(quat_normalize(tuple(axis) + (0.0,))[:3])  # unit axis
    lower, upper, vel = -math.inf, math.inf, math.inf
    lim = el.find("limit")
    if lim is not None:
        vel = float(lim.get("velocity", "inf"))
        if jtype in ("revolute", "prismatic"):
            lower, upper = float(lim.get("lower", "0")), float(lim.get("upper", "0"))
    elif jtype in ("revolute", "prismatic"):
        raise UrdfError(f"joint {name!r}: {jtype} joint without <limit>")
    if jtype == "revolute" and lower == upper:
        jtype = "fixed"  # e.g. HSR's wrist_ft_sensor_frame_joint: a frame, not a joint
    if jtype in ("floating", "planar"):
        jtype = "fixed"  # not driven by the simulator; its origin is used as is
    mimic = None
    mel = el.find("mimic")
    if mel is not None and jtype in MOVABLE:
        mimic = (mel.get("joint", ""), float(mel.get("multiplier", "1")), float(mel.get("offset", "0")))
    return Joint(name, jtype, parent.get("link", ""), child.get("link", ""), xyz,  # type: ignore[arg-type]
                 quat_from_rpy(*rpy), axis, lower, upper, vel, mimic)  # type: ignore[arg-type]
