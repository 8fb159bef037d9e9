"""Capsule fitting (kinematics/capsule_fit.py): every point inside, tight on primitives, mesh readers."""

import math
import struct

import numpy as np
import pytest

from telemoma.kinematics.capsule_fit import (
    fit_capsule,
    fit_capsules,
    primitive_points,
    read_mesh_vertices,
    segment_distance,
)


def _inside(points, caps):
    d = np.min([segment_distance(points, c.a, c.b) - c.radius for c in caps], axis=0)
    return float(d.max())


def test_cylinder_fit_is_enclosing_and_tight():
    pts = primitive_points("cylinder", [0.05, 0.3])
    c = fit_capsule(pts)
    assert _inside(pts, [c]) <= 1e-9
    # a capsule around a long cylinder: radius about the cylinder's, axis along z
    assert 0.05 <= c.radius < 0.065
    assert abs(abs(c.b[2] - c.a[2]) - 0.3) < 0.05 and abs(c.a[0] - c.b[0]) < 1e-6
    # volume within 40 % of the cylinder's own
    assert c.volume < 1.4 * math.pi * 0.05 ** 2 * 0.3


def test_sphere_points_give_a_sphere_and_random_clouds_are_enclosed():
    c = fit_capsule(primitive_points("sphere", [0.1]))
    assert c.radius == pytest.approx(0.1, abs=2e-3) and np.linalg.norm(np.subtract(c.a, c.b)) < 0.01
    rng = np.random.default_rng(3)
    for _ in range(5):
        pts = rng.normal(size=(200, 3)) * [0.2, 0.05, 0.03] + rng.normal(size=3)
        assert _inside(pts, [fit_capsule(pts)]) <= 1e-9
    flat = primitive_points("box", [0.6, 0.5, 0.1])
    two = fit_capsules(flat, parts=2)
    assert len(two) == 2 and _inside(flat, two) <= 1e-9
    assert sum(c.volume for c in two) < fit_capsule(flat).volume


def test_mesh_readers(tmp_path):
    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0]], dtype=np.float32)
    stl = tmp_path / "t.stl"
    stl.write_bytes(b"\0" * 80 + struct.pack("<I", 1) + struct.pack("<3f", 0, 0, 1) + tri.tobytes() + b"\0\0")
    assert np.allclose(read_mesh_vertices(str(stl)), tri)
    obj = tmp_path / "t.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n")
    assert np.allclose(read_mesh_vertices(str(obj)), tri)
    dae = tmp_path / "t.dae"
    dae.write_text('<COLLADA><float_array id="m-positions-array" count="9">0 0 0 1 0 0 0 2 0</float_array></COLLADA>')
    assert np.allclose(read_mesh_vertices(str(dae)), tri)
    with pytest.raises(ValueError, match="unknown mesh format"):
        read_mesh_vertices(str(tmp_path / "x.ply"))
    with pytest.raises(ValueError, match="finite"):
        fit_capsule(np.array([[0, 0, math.nan]]))
