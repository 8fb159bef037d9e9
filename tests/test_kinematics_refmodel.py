"""Independent numpy forward kinematics of a URDF file (ElementTree parsing; no urdfdom, no KDL).

Used by tests/test_kinematics*.py to cross-check the C++ chains against the upstream descriptions in
../shared/reference/urdf/. (Not a test module itself; named test_kinematics_* to live with those tests.)
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

REFERENCE_DIR = Path(__file__).resolve().parent.parent.parent / "shared" / "reference" / "urdf"


def _floats(text: Optional[str], default: Tuple[float, float, float]) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    return np.array([float(v) for v in text.split()], dtype=float)


def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


class ReferenceJoint:
    def __init__(self, el: ET.Element):
        self.name = el.get("name")
        self.type = el.get("type")
        self.parent = el.find("parent").get("link")
        self.child = el.find("child").get("link")
        origin = el.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, (0, 0, 0))
        rpy = _floats(origin.get("rpy") if origin is not None else None, (0, 0, 0))
        self.origin = np.eye(4)
        self.origin[:3, :3] = rpy_matrix(*rpy)
        self.origin[:3, 3] = xyz
        axis = el.find("axis")
        self.axis = _floats(axis.get("xyz") if axis is not None else None, (1, 0, 0))
        limit = el.find("limit")
        self.lower = float(limit.get("lower", 0)) if limit is not None else 0.0
        self.upper = float(limit.get("upper", 0)) if limit is not None else 0.0
        # <safety_controller> soft limits (the range the robot's controllers enforce), as TRAC-IK reads them
        safety = el.find("safety_controller")
        self.soft_lower, self.soft_upper = self.lower, self.upper
        if safety is not None and "soft_lower_limit" in safety.attrib and "soft_upper_limit" in safety.attrib:
            self.soft_lower = max(self.lower, float(safety.get("soft_lower_limit")))
            self.soft_upper = min(self.upper, float(safety.get("soft_upper_limit")))
        mimic = el.find("mimic")
        self.mimic = None  # type: Optional[Tuple[str, float, float]]
        if mimic is not None:
            self.mimic = (mimic.get("joint"), float(mimic.get("multiplier", 1)), float(mimic.get("offset", 0)))

    def motion(self, value: float) -> np.ndarray:
        t = np.eye(4)
        if self.type in ("revolute", "continuous"):
            t[:3, :3] = axis_angle_matrix(self.axis, value)
        elif self.type == "prismatic":
            t[:3, 3] = self.axis / np.linalg.norm(self.axis) * value
        return t


class ReferenceRobot:
    def __init__(self, path: Path):
        root = ET.parse(str(path)).getroot()
        self.joints = {}  # type: Dict[str, ReferenceJoint]
        self.parent_joint = {}  # type: Dict[str, ReferenceJoint]
        for el in root.findall("joint"):
            j = ReferenceJoint(el)
            self.joints[j.name] = j
            self.parent_joint[j.child] = j

    def path(self, base: str, tip: str) -> List[ReferenceJoint]:
        out = []
        link = tip
        while link != base:
            j = self.parent_joint[link]
            out.append(j)
            link = j.parent
        return out[::-1]

    def fk(self, base: str, tip: str, values: Dict[str, float]) -> np.ndarray:
        """4x4 pose of tip in base; `values` maps joint name -> position (mimic joints are derived)."""
        t = np.eye(4)
        for j in self.path(base, tip):
            if j.type == "fixed":
                v = 0.0
            elif j.mimic is not None and j.name not in values:
                master, mult, off = j.mimic
                v = mult * values[master] + off
            else:
                v = values.get(j.name, 0.0)
            t = t @ j.origin @ j.motion(v)
        return t


def rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle of r_a^T r_b (rad), accurate for tiny angles."""
    d = r_a.T @ r_b
    s = np.linalg.norm([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]) / 2.0
    c = (np.trace(d) - 1.0) / 2.0
    return math.atan2(s, c)
