"""Rotations and rigid transforms (numpy). Quaternions are (x, y, z, w), as in ROS messages.

What feeds robot commands is computed on Python floats with the math module, in a fixed order: numpy's
matmul, dot and norm go through BLAS, and its sin/cos/arctan2 through SIMD code, both chosen per CPU
and different in the last bit, so an offline replay would not give the same commands on every machine.
"""

import math
from typing import Sequence, Tuple

import numpy as np

_EPS = 1e-12


def as_vector(value: Sequence[float], n: int, name: str = "value") -> np.ndarray:
    """`value` as a float64 vector of length n, or ValueError naming the field."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected {n} values, got shape {arr.shape} ({value!r})")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: non-finite value in {arr.tolist()}")
    return arr


# The per-tick quaternion helpers below work on Python floats (math): for 4-vectors that is several
# times faster than numpy's per-call overhead, and libm's results do not depend on numpy's SIMD paths.


def _floats(v: Sequence[float]) -> list:
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


# Float-tuple cores: each public helper below is one of these plus the array conversion, so callers
# that chain several (the channel's delta accumulation, the arm target) skip the arrays in between
# and get the very same floats.
Quat = Tuple[float, float, float, float]


def _qnorm(x: float, y: float, z: float, w: float) -> Quat:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion {[x, y, z, w]} has no direction (norm {n})")
    return x / n, y / n, z / n, w / n


def _qmul(a: Sequence[float], b: Sequence[float]) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _q_from_rv(x: float, y: float, z: float) -> Quat:
    angle = math.sqrt(x * x + y * y + z * z)
    if not math.isfinite(angle):
        return math.nan, math.nan, math.nan, math.nan  # as numpy's sin/cos give it; callers reject them
    if angle < _EPS:
        # second-order accurate for tiny rotations; already unit: with |v| < 1e-12 the norm of
        # (v / 2, 1) rounds to exactly 1.0, so this is what normalising it would give, bit for bit
        return x / 2, y / 2, z / 2, 1.0
    s = math.sin(angle / 2)
    return x / angle * s, y / angle * s, z / angle * s, math.cos(angle / 2)


def _rv_from_q(q: Sequence[float]) -> Tuple[float, float, float]:
    x, y, z, w = _qnorm(*q)
    if w < 0:  # shortest rotation
        x, y, z, w = -x, -y, -z, -w
    s = math.sqrt(x * x + y * y + z * z)
    if s < _EPS:
        return 2.0 * x, 2.0 * y, 2.0 * z
    k = 2.0 * math.atan2(s, w) / s
    return x * k, y * k, z * k


def compose_rotvecs(first: Sequence[float], then: Sequence[float]) -> Tuple[float, float, float]:
    """The rotation vector of `then` applied after `first` (floats in, floats out)."""
    return _rv_from_q(_qmul(_q_from_rv(*then), _q_from_rv(*first)))


def quat_normalize(q: Sequence[float]) -> np.ndarray:
    x, y, z, w = _floats(q)
    return np.array(_qnorm(x, y, z, w))


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = _floats(a)
    bx, by, bz, bw = _floats(b)
    return np.array(_qmul((ax, ay, az, aw), (bx, by, bz, bw)))


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def quat_from_rotvec(rv: Sequence[float]) -> np.ndarray:
    x, y, z = _floats(rv)
    return np.array(_q_from_rv(x, y, z))


def rotvec_from_quat(q: Sequence[float]) -> np.ndarray:
    x, y, z, w = _floats(q)
    return np.array(_rv_from_q((x, y, z, w)))


def matrix_from_quat(q: Sequence[float]) -> np.ndarray:
    x, y, z, w = quat_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_from_matrix(m: np.ndarray) -> np.ndarray:
    m = np.asarray(m, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    return quat_normalize(q)


def quat_from_yaw(yaw: float) -> np.ndarray:
    h = float(yaw) / 2
    return np.array([0.0, 0.0, math.sin(h), math.cos(h)])


def yaw_from_quat(q: Sequence[float]) -> float:
    x, y, z, w = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def wrap_angle(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def rotation_angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) of the rotation taking quaternion a to b."""
    ax, ay, az, aw = _qnorm(*_floats(a))
    bx, by, bz, bw = _qnorm(*_floats(b))
    return 2.0 * math.acos(min(1.0, abs(ax * bx + ay * by + az * bz + aw * bw)))


def norm3(v: Sequence[float]) -> float:
    """Length of a 3-vector (fixed-order floats: the same bits on every CPU, unlike np.linalg.norm)."""
    x, y, z = _floats(v)
    return math.sqrt(x * x + y * y + z * z)


def dot3(a: Sequence[float], b: Sequence[float]) -> float:
    """a . b for 3-vectors (fixed-order floats)."""
    ax, ay, az = _floats(a)
    bx, by, bz = _floats(b)
    return ax * bx + ay * by + az * bz


def rotate_rows(points: np.ndarray, m: np.ndarray) -> np.ndarray:
    """`points @ m.T` for an (..., 3) array, as element-wise products and sums (exactly rounded per
    element, so the same on every CPU, unlike matmul's BLAS kernels)."""
    p = np.asarray(points, dtype=np.float64)
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    return np.stack([a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + i * z], axis=-1)


def rotate(m: np.ndarray, v: Sequence[float]) -> np.ndarray:
    """The 3x3 matrix `m` times the 3-vector `v` (fixed-order floats, not BLAS: see the module note)."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    x, y, z = _floats(v)
    return np.array((a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + i * z))


def apply_delta(
    pos: np.ndarray, quat: np.ndarray, dpos: np.ndarray, drot: np.ndarray
) -> Tuple[np.ndarray, np.ndarray]:
    """Pose moved by a delta expressed in the same (arm base) frame: p + dp, R(drot) * q."""
    return pos + dpos, np.array(_qnorm(*_qmul(_q_from_rv(*_floats(drot)), _floats(quat))))


def apply_delta6(pos: np.ndarray, quat: np.ndarray, delta: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
    """apply_delta with the delta as six floats (dx, dy, dz, rx, ry, rz): the very same arrays, without
    the slices and array additions (the per-tick arm target)."""
    x, y, z, rx, ry, rz = delta
    px, py, pz = pos.tolist()
    return np.array((px + x, py + y, pz + z)), np.array(_qnorm(*_qmul(_q_from_rv(rx, ry, rz), quat.tolist())))


def relative_delta(
    prev_pos: np.ndarray, prev_quat: np.ndarray, pos: np.ndarray, quat: np.ndarray
) -> Tuple[np.ndarray, np.ndarray]:
    """Inverse of apply_delta: (dp, drot) such that apply_delta(prev, dp, drot) == current."""
    dq = quat_multiply(quat_normalize(quat), quat_conjugate(quat_normalize(prev_quat)))
    return pos - prev_pos, rotvec_from_quat(dq)
