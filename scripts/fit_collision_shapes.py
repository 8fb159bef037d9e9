#!/usr/bin/env python3
"""Fits the capsules of a robot profile's `collision.shapes` to the upstream robot description's collision
geometry and prints them as YAML (paste into configs/robots/<robot>.yaml).

For every listed link: the vertices of its <collision> meshes (scaled and placed by the element's
<origin>) or the surface points of its primitives, in the link frame, get the smallest enclosing
capsule found (python/telemoma/kinematics/capsule_fit.py); `parts` 2 splits flat bodies into two.
Links whose mesh is not available fall back to the project URDF's primitives (said in the comment).
The link frames of the upstream and the project URDF are compared first (the shapes are only valid
when they agree).

  python scripts/fit_collision_shapes.py --robot fetch \\
      --upstream ../shared/reference/urdf/fetch.urdf --mesh-dir fetch_description=/path/to/fetch_description

Mesh packages (package://NAME/...) are looked up in the --mesh-dir NAME=DIR given; the meshes are data of
the upstream packages (fetch_description, tiago_description, hsr_meshes) and are not part of this project.
"""

import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET
from typing import Dict, List, Optional, Tuple

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))

from telemoma.kinematics.capsule_fit import fit_capsules, primitive_points, read_mesh_vertices  # noqa: E402

# robot -> [(link, parts)]
LINKS: Dict[str, List[Tuple[str, int]]] = {
    "fetch": [("base_link", 2), ("torso_lift_link", 1), ("head_pan_link", 1), ("head_tilt_link", 1),
              ("shoulder_pan_link", 1), ("shoulder_lift_link", 1), ("upperarm_roll_link", 1),
              ("elbow_flex_link", 1), ("forearm_roll_link", 1), ("wrist_flex_link", 1), ("wrist_roll_link", 1),
              ("gripper_link", 1)],
    "tiago": [("arm_left_1_link", 1), ("arm_left_2_link", 1), ("arm_left_3_link", 1), ("arm_left_4_link", 1),
              ("arm_left_5_link", 1), ("arm_left_6_link", 1),
              ("arm_right_1_link", 1), ("arm_right_2_link", 1), ("arm_right_3_link", 1), ("arm_right_4_link", 1),
              ("arm_right_5_link", 1), ("arm_right_6_link", 1)],
    "hsr": [("arm_flex_link", 1), ("arm_roll_link", 1), ("wrist_roll_link", 1), ("hand_palm_link", 1)],
}


def _rpy(rpy: List[float]) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _floats(s: Optional[str], n: int, default: float) -> List[float]:
    return [float(x) for x in s.split()] if s else [default] * n


def link_points(root: ET.Element, link: str, mesh_dirs: Dict[str, str]) -> Tuple[Optional[np.ndarray], str]:
    """Collision points of `link` in its frame and a note on where they came from (None: none usable)."""
    el = root.find(f"link[@name='{link}']")
    if el is None:
        return None, "no such link"
    pts, notes = [], []
    for col in el.findall("collision"):
        o = col.find("origin")
        xyz = _floats(o.get("xyz") if o is not None else None, 3, 0.0)
        R = _rpy(_floats(o.get("rpy") if o is not None else None, 3, 0.0))
        g = col.find("geometry")
        if g is None or len(g) == 0:
            continue
        shape = g[0]
        if shape.tag == "mesh":
            fn = shape.get("filename", "")
            scale = np.array(_floats(shape.get("scale"), 3, 1.0))
            local = None
            if fn.startswith("package://"):
                pkg, _, rel = fn[len("package://"):].partition("/")
                base = mesh_dirs.get(pkg)
                path = os.path.join(base, rel) if base else ""
                if base and os.path.isfile(path):
                    local = read_mesh_vertices(path) * scale
                    notes.append(f"{rel} ({len(local)} vertices)")
            if local is None:
                return None, f"mesh {fn} not available"
        elif shape.tag == "box":
            local = primitive_points("box", _floats(shape.get("size"), 3, 0.0))
            notes.append(f"box {shape.get('size')}")
        elif shape.tag == "cylinder":
            local = primitive_points("cylinder", [float(shape.get("radius", 0)), float(shape.get("length", 0))])
            notes.append(f"cylinder r {shape.get('radius')} l {shape.get('length')}")
        elif shape.tag == "sphere":
            local = primitive_points("sphere", [float(shape.get("radius", 0))])
            notes.append(f"sphere r {shape.get('radius')}")
        else:
            continue
        pts.append(local @ R.T + np.array(xyz))
    if not pts:
        return None, "no collision geometry"
    return np.concatenate(pts), "; ".join(notes)


def frames_agree(upstream_xml: str, project_xml: str, links: List[str]) -> List[str]:
    """Links whose frame (relative to its parent link, all joints at 0) differs between the two URDFs."""
    from telemoma.kinematics import UrdfTree

    up, pr = UrdfTree(upstream_xml), UrdfTree(project_xml)
    Pu, Pp = up.link_poses({}), pr.link_poses({})
    bad = []
    for link in links:
        ju = next((j for j in up.joints if j.child == link), None)
        jp = next((j for j in pr.joints if j.child == link), None)
        if ju is None or jp is None or ju.parent not in Pp:
            bad.append(f"{link}: no parent joint in both")
            continue
        Tu = np.linalg.solve(Pu[ju.parent], Pu[link])
        Tp = np.linalg.solve(Pp[ju.parent], Pp[link])
        if np.abs(Tu - Tp).max() > 1e-3:
            bad.append(f"{link}: frame differs by {np.abs(Tu - Tp).max():.4f}")
    return bad


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", required=True, choices=sorted(LINKS))
    ap.add_argument("--upstream", required=True, help="upstream URDF (e.g. ../shared/reference/urdf/fetch.urdf)")
    ap.add_argument("--project", help="the project URDF (default: the bundled one) for the frame check")
    ap.add_argument("--mesh-dir", action="append", default=[], help="NAME=DIR for package://NAME/ (repeatable)")
    args = ap.parse_args(argv)
    mesh_dirs = dict(m.split("=", 1) for m in args.mesh_dir)
    with open(args.upstream) as f:
        upstream = f.read()
    if args.project:
        with open(args.project) as f:
            project = f.read()
    else:
        from telemoma.kinematics import bundled_urdf

        project = bundled_urdf(args.robot)
    links = [ln for ln, _ in LINKS[args.robot]]
    for problem in frames_agree(upstream, project, links):
        print(f"# WARNING frame check: {problem}")
    root = ET.fromstring(upstream)
    for link, parts in LINKS[args.robot]:
        pts, note = link_points(root, link, mesh_dirs)
        if pts is None:
            print(f"    # {link}: not fitted ({note})")
            continue
        caps = fit_capsules(pts, parts)
        print(f"    {link}:  # fitted to {note}")
        for c in caps:
            a = ", ".join(f"{v:.4f}" for v in c.a)
            b = ", ".join(f"{v:.4f}" for v in c.b)
            print(f"      - {{capsule: [[{a}], [{b}]], radius: {c.radius:.4f}}}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
