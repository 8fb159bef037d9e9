"""The console's 3-D view: the robot's measured state and the commanded end-effector targets, drawn
from its URDF with viser (which serves its own bundled web client, offline).

Link poses come from the URDF's joint tree (telemoma.sim.urdf_model, pure Python) at the measured
joint positions, placed at the measured base pose; each link's <visual> boxes, cylinders and spheres
are drawn as viser primitives. Targets are spheres in their arm base frame. The view is robot-centred (see update()).
"""

import logging
import math
import xml.etree.ElementTree as ET
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..frames import quat_multiply
from ..sim.urdf_model import UrdfModel

log = logging.getLogger("telemoma.remote")

Pose = Tuple[np.ndarray, np.ndarray]  # position, quaternion x, y, z, w


def quat_from_rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, then y, then z) as a quaternion x, y, z, w."""
    def axis(i: int, a: float) -> np.ndarray:
        q = np.zeros(4)
        q[i], q[3] = math.sin(a / 2), math.cos(a / 2)
        return q

    return np.asarray(quat_multiply(quat_multiply(axis(2, y), axis(1, p)), axis(0, r)))


def _rot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    u = np.array([x, y, z])
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _compose(a: Pose, b: Pose) -> Pose:
    return a[0] + _rot(a[1], b[0]), np.asarray(quat_multiply(a[1], b[1]))


def _wxyz(q: np.ndarray) -> Tuple[float, float, float, float]:
    return float(q[3]), float(q[0]), float(q[1]), float(q[2])


def _floats(text: Optional[str], n: int) -> Tuple[float, ...]:
    vals = tuple(float(x) for x in (text or "").split()) if text else (0.0,) * n
    return vals if len(vals) == n else (0.0,) * n


def visuals(urdf_xml: str) -> Dict[str, List[Dict[str, Any]]]:
    """link -> its visual primitives: {kind, size, xyz, quat, rgb}."""
    root = ET.fromstring(urdf_xml)
    colors = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None and m.get("name"):
            colors[m.get("name")] = _floats(c.get("rgba"), 4)
    out: Dict[str, List[Dict[str, Any]]] = {}
    for link in root.findall("link"):
        for v in link.findall("visual"):
            g = v.find("geometry")
            if g is None or len(g) == 0:
                continue
            shape = g[0]
            o = v.find("origin")
            xyz = _floats(o.get("xyz") if o is not None else None, 3)
            rpy = _floats(o.get("rpy") if o is not None else None, 3)
            mat = v.find("material")
            rgba = (0.35, 0.4, 0.5, 1.0)
            if mat is not None:
                c = mat.find("color")
                rgba = _floats(c.get("rgba"), 4) if c is not None else colors.get(mat.get("name"), rgba)
            item = {"kind": shape.tag, "xyz": np.array(xyz), "quat": np.array(quat_from_rpy(*rpy)),
                    "rgb": tuple(int(255 * x) for x in rgba[:3])}
            if shape.tag == "box":
                item["size"] = _floats(shape.get("size"), 3)
            elif shape.tag == "cylinder":
                item["size"] = (float(shape.get("radius", 0.05)), float(shape.get("length", 0.1)))
            elif shape.tag == "sphere":
                item["size"] = (float(shape.get("radius", 0.05)),)
            else:
                continue  # meshes: the bundled URDFs have none
            out.setdefault(link.get("name", ""), []).append(item)
    return out


def link_poses(model: UrdfModel, q: Dict[str, float], base: Pose) -> Dict[str, Pose]:
    """World pose of every link at joint positions q (missing joints at 0, mimics resolved)."""
    q = model.resolve_mimics(dict(q))
    out = {model.root: base}
    stack = [model.root]
    while stack:
        link = stack.pop()
        for jn in model.children.get(link, []):
            j = model.joints[jn]
            xyz, quat = j.transform(q.get(jn, 0.0))
            out[j.child] = _compose(out[link], (np.asarray(xyz, float), np.asarray(quat, float)))
            stack.append(j.child)
    return out


class RobotScene:
    def __init__(self, robot: str, host: str = "127.0.0.1", port: int = 0) -> None:
        import viser

        from ..kinematics import bundled_urdf

        xml = bundled_urdf(robot)
        self.model = UrdfModel.from_string(xml)
        self.visuals = visuals(xml)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.port = self.server.get_port() if hasattr(self.server, "get_port") else port
        self.server.gui.configure_theme(show_share_button=False, show_logo=False)
        self.server.gui.main_panel.minimize()
        self.server.scene.set_up_direction("+z")

        cam = self.server.initial_camera
        cam.position, cam.look_at = (2.0, 1.4, 1.5), (0.0, 0.0, 0.7)

        @self.server.on_client_connect
        def _view(client: Any) -> None:  # looking at the robot from its front left
            client.camera.up_direction = (0.0, 0.0, 1.0)
            client.camera.position = (2.0, 1.4, 1.5)
            client.camera.look_at = (0.0, 0.0, 0.7)
        sc = self.server.scene
        self.grid = sc.add_grid("/grid", width=8.0, height=8.0, cell_size=0.5)
        self.frames: Dict[str, Any] = {}
        for link, items in self.visuals.items():
            f = sc.add_frame(f"/robot/{link}", show_axes=False)
            self.frames[link] = f
            for i, it in enumerate(items):
                name, pos, wxyz = f"/robot/{link}/v{i}", tuple(it["xyz"]), _wxyz(it["quat"])
                if it["kind"] == "box":
                    sc.add_box(name, color=it["rgb"], dimensions=tuple(it["size"]), position=pos, wxyz=wxyz)
                elif it["kind"] == "cylinder":
                    sc.add_cylinder(name, radius=it["size"][0], height=it["size"][1], color=it["rgb"],
                                    position=pos, wxyz=wxyz)
                else:
                    sc.add_icosphere(name, radius=it["size"][0], color=it["rgb"], position=pos, wxyz=wxyz)
        self.targets = {s: sc.add_icosphere(f"/targets/{s}", radius=0.03, color=(255, 40, 200), visible=False)
                        for s in ("left", "right")}
        self._last: Any = None
        self.update({}, np.zeros(3), {})

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}/"

    def update(self, joints: Dict[str, float], base_pose: Sequence[float],
               targets: Dict[str, Tuple[str, Sequence[float]]]) -> None:
        """Measured joints + base pose (x, y, yaw); targets: side -> (arm base link, xyz in it)."""
        key = (tuple(sorted((k, round(v, 4)) for k, v in joints.items())), tuple(round(float(x), 4) for x in base_pose),
               tuple(sorted((k, v[0], tuple(round(x, 4) for x in v[1])) for k, v in targets.items())))
        if key == self._last:
            return  # nothing moved: send nothing
        self._last = key
        # robot-centred: the robot stays at the origin (turned by its yaw) and the floor grid slides
        # under it, so the view never loses the robot however far it drives
        yaw = float(base_pose[2])
        base = (np.zeros(3), np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]))
        self.grid.position = (-(float(base_pose[0]) % 0.5), -(float(base_pose[1]) % 0.5), 0.0)
        poses = link_poses(self.model, joints, base)
        with self.server.atomic():
            for link, f in self.frames.items():
                p = poses.get(link)
                if p is not None:
                    f.position, f.wxyz = tuple(p[0]), _wxyz(p[1])
            for side, h in self.targets.items():
                t = targets.get(side)
                frame = poses.get(t[0]) if t else None
                if t is None or frame is None:
                    h.visible = False
                    continue
                h.position = tuple(_compose(frame, (np.asarray(t[1], float), np.array([0, 0, 0, 1.0])))[0])
                h.visible = True

    def stop(self) -> None:
        self.server.stop()
