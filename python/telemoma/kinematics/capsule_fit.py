"""Capsules fitted to a link's collision geometry (mesh vertices or sampled primitives).

`fit_capsule(points)` returns the capsule (segment a-b, radius) of smallest volume found that encloses
every point: for each candidate axis (the three principal axes of the points and the link frame's
axes) the axis line goes through the centre of the smallest circle around the points projected on
the plane normal to it; for a range of radii the shortest segment that keeps every point inside is
computed exactly (a point at distance rho from the line and axial coordinate t is inside when
s0 - sqrt(r^2 - rho^2) <= t <= s1 + sqrt(r^2 - rho^2)). `fit_capsules(points, parts=2)` splits the points
along their second principal axis and fits one capsule to each half (flat bodies: a base, a torso).

Mesh readers (vertices only, in the mesh's own frame): binary/ASCII STL, Collada (.dae: the first
`positions` float array of every mesh, node transforms ignored, as ROS's mesh loader does with the
root transform), Wavefront OBJ. `primitive_points(kind, size)` samples a URDF box, cylinder or sphere.
Used by scripts/fit_collision_shapes.py, which writes the `collision.shapes` of the robot profiles.
"""

import math
import re
import struct
from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np


@dataclass(frozen=True)
class Capsule:
    a: Tuple[float, float, float]
    b: Tuple[float, float, float]
    radius: float

    @property
    def volume(self) -> float:
        length = float(np.linalg.norm(np.subtract(self.b, self.a)))
        return math.pi * self.radius ** 2 * length + 4.0 / 3.0 * math.pi * self.radius ** 3


def _min_circle_centre(xy: np.ndarray, iterations: int = 300) -> np.ndarray:
    """Approximate centre of the smallest enclosing circle (Badoiu-Clarkson), started at the box centre."""
    c = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    for i in range(iterations):
        far = xy[np.argmax(np.sum((xy - c) ** 2, axis=1))]
        c = c + (far - c) / (i + 2)
    return c


def _fit_axis(points: np.ndarray, u: np.ndarray, radii: int) -> Capsule:
    u = u / np.linalg.norm(u)
    v = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    t, xy = points @ u, np.stack([points @ v, points @ w], axis=1)
    c = _min_circle_centre(xy)
    rho = np.linalg.norm(xy - c, axis=1)
    r0 = float(rho.max())
    span = float(t.max() - t.min())
    best = None
    for r in np.linspace(r0, r0 + 0.5 * span + 1e-9, radii):
        h = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        s1, s0 = float(np.max(t - h)), float(np.min(t + h))
        if s1 < s0:  # any segment point in [s1, s0] works: a sphere
            s0 = s1 = 0.5 * (s0 + s1)
        vol = math.pi * r * r * (s1 - s0) + 4.0 / 3.0 * math.pi * r ** 3
        if best is None or vol < best[0]:
            best = (vol, float(r), s0, s1)
    assert best is not None
    _, r, s0, s1 = best
    base = c[0] * v + c[1] * w
    a, b = base + s0 * u, base + s1 * u
    return Capsule(tuple(float(x) for x in a), tuple(float(x) for x in b), r)  # type: ignore[arg-type]


def segment_distance(points: np.ndarray, a: Sequence[float], b: Sequence[float]) -> np.ndarray:
    """Distance of each point to the segment a-b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L2 = float(d @ d)
    s = np.clip((points - a) @ d / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (a + s[:, None] * d), axis=1)


def fit_capsule(points: np.ndarray, radii: int = 80) -> Capsule:
    """The smallest enclosing capsule found over the candidate axes (every point inside, 1e-9 m slack)."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(P) == 0 or not np.all(np.isfinite(P)):
        raise ValueError("fit_capsule needs finite points")
    centred = P - P.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False) if len(P) > 1 else (None, None, np.eye(3))
    axes = list(vt) + list(np.eye(3))
    best = min((_fit_axis(P, ax, radii) for ax in axes), key=lambda c: c.volume)
    slack = float(np.max(segment_distance(P, best.a, best.b)) - best.radius)
    if slack > 0:  # numerical: grow the radius so that every point is inside
        best = Capsule(best.a, best.b, best.radius + slack)
    return best


def fit_capsules(points: np.ndarray, parts: int = 1) -> List[Capsule]:
    """`parts` = 1: one capsule; 2: the points split at the median of their second principal axis."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    if parts == 1:
        return [fit_capsule(P)]
    if parts != 2:
        raise ValueError("parts must be 1 or 2")
    _, _, vt = np.linalg.svd(P - P.mean(axis=0), full_matrices=False)
    s = (P - P.mean(axis=0)) @ vt[1]
    m = float(np.median(s))
    return [fit_capsule(P[s <= m]), fit_capsule(P[s >= m])]


def primitive_points(kind: str, size: Sequence[float], n: int = 64) -> np.ndarray:
    """Surface points of a URDF primitive in its own frame: box (x, y, z), cylinder (radius, length; z axis),
    sphere (radius). A box's corners and a cylinder's rims are what bound it."""
    if kind == "box":
        hx, hy, hz = (0.5 * float(s) for s in size)
        return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    if kind == "cylinder":
        r, L = float(size[0]), float(size[1])
        ang = np.linspace(0, 2 * math.pi, n, endpoint=False)
        ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
        return np.concatenate([np.c_[ring, np.full(n, -L / 2)], np.c_[ring, np.full(n, L / 2)]])
    if kind == "sphere":
        r = float(size[0])
        g = np.random.default_rng(0).normal(size=(n * 4, 3))
        return r * g / np.linalg.norm(g, axis=1, keepdims=True)
    raise ValueError(f"unknown primitive {kind!r}")


def read_mesh_vertices(path: str) -> np.ndarray:
    """Vertices (N x 3) of an STL (binary or ASCII), Collada .dae or OBJ file, in the file's units."""
    low = path.lower()
    if not low.endswith((".stl", ".dae", ".obj")):
        raise ValueError(f"{path}: unknown mesh format (stl, dae, obj)")
    with open(path, "rb") as f:
        data = f.read()
    if low.endswith(".stl"):
        if data[:5] == b"solid" and b"facet" in data[:1000]:
            nums = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)
            return np.array([[float(x) for x in v] for v in nums])
        (count,) = struct.unpack_from("<I", data, 80)
        rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                            count=count, offset=84)
        return rec["v"].reshape(-1, 3).astype(float)
    if low.endswith(".dae"):
        text = data.decode("utf-8", "replace")
        out = []
        for m in re.finditer(r'<float_array[^>]*id="([^"]*)"[^>]*>([^<]*)</float_array>', text):
            if "position" in m.group(1).lower():
                out.append(np.array(m.group(2).split(), dtype=float).reshape(-1, 3))
        if not out:
            raise ValueError(f"{path}: no positions array")
        scale = re.search(r'<unit[^>]*meter="([^"]+)"', text)
        return np.concatenate(out) * (float(scale.group(1)) if scale else 1.0)
    if low.endswith(".obj"):
        rows = [line.split()[1:4] for line in data.decode("utf-8", "replace").splitlines() if line.startswith("v ")]
        return np.array(rows, dtype=float)
    raise ValueError(f"{path}: unknown mesh format (stl, dae, obj)")
