"""Absolute 3-D keypoints from the aligned depth image (MediaPipe gives only relative depth).

Each pose landmark takes the median depth of a small window around its pixel, after dropping holes
(0, NaN, out of range) and readings far from the window's median (edges onto the background); too
few valid readings leave the point unknown (NaN) rather than guessing. Hands are small and their
fingers thin, so a hand takes one robust depth for its palm and keeps MediaPipe's relative finger
depths (scaled by that depth) for its shape.
"""

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from ...config.fields import param
from ...config.params import Rule
from .camera import Intrinsics
from .landmarks import PALM, HandPoints, Keypoints


@dataclass(frozen=True)
class DepthParams:
    window_px: int = param(7, lo=1, hi=51, help="side of the square window sampled around a keypoint (px)")
    min_m: float = param(0.3, above=0.0, hi=20.0, help="nearest valid depth (m)")
    max_m: float = param(6.0, above=0.0, hi=20.0, help="farthest valid depth (m)")
    outlier_m: float = param(0.12, above=0.0, hi=5.0, help="readings further than this from the window median "
                                                          "are not the body (m)")
    min_valid: float = param(0.25, above=0.0, hi=1.0, help="fraction of the window that must be valid")

    RULES = (Rule("max_m", "depth range must satisfy 0 < min_m < max_m", lambda v: v["min_m"] < v["max_m"]),)


def sample_depths(depth: np.ndarray, u: np.ndarray, v: np.ndarray, p: DepthParams) -> np.ndarray:
    """Robust depth (m) at each pixel (u[i], v[i]); NaN where the window holds too few consistent readings.

    Vectorised over the points: one gather of every window, then medians along the window axis."""
    h, w = depth.shape
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    out = np.full(u.shape, np.nan)
    finite = np.isfinite(u) & np.isfinite(v)
    ui = np.where(finite, np.round(np.nan_to_num(u)), -1).astype(np.int64)
    vi = np.where(finite, np.round(np.nan_to_num(v)), -1).astype(np.int64)
    inside = finite & (ui >= 0) & (ui < w) & (vi >= 0) & (vi < h)
    if not np.any(inside):
        return out
    r = p.window_px // 2
    off = np.arange(-r, r + 1)
    rows = vi[inside, None, None] + off[None, :, None]
    cols = ui[inside, None, None] + off[None, None, :]
    valid_px = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    win = depth[np.clip(rows, 0, h - 1), np.clip(cols, 0, w - 1)].astype(np.float64)
    win = np.where(valid_px & np.isfinite(win) & (win >= p.min_m) & (win <= p.max_m), win, np.nan)
    win = win.reshape(win.shape[0], -1)
    need = p.min_valid * win.shape[1]
    med, n_valid = _row_median(win)
    with np.errstate(invalid="ignore"):
        close = np.where(np.abs(win - med[:, None]) <= p.outlier_m, win, np.nan)
    res, n_close = _row_median(close)
    out[inside] = np.where((n_valid >= need) & (n_close >= need), res, np.nan)
    return out


def _row_median(a: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Median of the finite values of each row (NaN for none) and their count; faster than nanmedian."""
    s = np.sort(a, axis=1)  # NaNs sort last
    n = np.sum(np.isfinite(a), axis=1)
    lo = np.clip((n - 1) // 2, 0, a.shape[1] - 1)
    hi = np.clip(n // 2, 0, a.shape[1] - 1)
    rows = np.arange(a.shape[0])
    med = np.where(n > 0, (s[rows, lo] + s[rows, hi]) / 2.0, np.nan)
    return med, n


def sample_depth(depth: np.ndarray, u: float, v: float, p: DepthParams) -> float:
    """Robust depth (m) at one pixel (u, v), or NaN (see sample_depths)."""
    return float(sample_depths(depth, np.array([u]), np.array([v]), p)[0])


def deproject(intr: Intrinsics, u: np.ndarray, v: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Pixels (u, v) at depth z (m) -> (N, 3) points in the camera optical frame (x right, y down, z forward)."""
    x = (u - intr.cx) / intr.fx * z
    y = (v - intr.cy) / intr.fy * z
    return np.stack([x, y, z], axis=-1)


def _pixels(uv: np.ndarray, intr: Intrinsics) -> Tuple[np.ndarray, np.ndarray]:
    return uv[:, 0] * intr.width, uv[:, 1] * intr.height


def lift_hand(hand: HandPoints, depth: np.ndarray, intr: Intrinsics, p: DepthParams) -> Optional[np.ndarray]:
    u, v = _pixels(hand.uvz[:, :2], intr)
    zs = sample_depths(depth, u[list(PALM)], v[list(PALM)], p)
    zs = zs[np.isfinite(zs)]
    if zs.size < 2:
        return None
    z_palm = float(np.median(zs))
    rel = hand.uvz[:, 2] - float(np.mean(hand.uvz[list(PALM), 2]))
    # MediaPipe's hand z is in the units of the normalised image width.
    z = z_palm + rel * intr.width * z_palm / intr.fx
    z = np.clip(z, p.min_m, p.max_m)
    return deproject(intr, u, v, z)


def lift(kp: Keypoints, depth: Optional[np.ndarray], intr: Intrinsics, p: Optional[DepthParams] = None) -> Keypoints:
    """Fill kp.pose_xyz and each hand's xyz from `depth` (in place; returns kp). No depth: all stay NaN."""
    p = p or DepthParams()
    kp.pose_xyz = np.full_like(kp.pose_xyz, np.nan)
    for hand in kp.hands.values():
        hand.xyz = None
    if depth is None or kp.pose_uv is None:
        return kp
    if depth.shape != (intr.height, intr.width):
        raise ValueError(f"depth image {depth.shape[::-1]} does not match the colour image {intr.width}x{intr.height}")
    u, v = _pixels(kp.pose_uv, intr)
    z = sample_depths(depth, u, v, p)
    kp.pose_xyz = deproject(intr, u, v, z)
    for hand in kp.hands.values():
        hand.xyz = lift_hand(hand, depth, intr, p)
    return kp
