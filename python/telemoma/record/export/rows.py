"""One recorded episode as training rows: actions and observations on a common tick grid.

Row k is control tick k (or, with `hz`, the first tick at or after t0 + k/hz, the actions of the
ticks in between accumulated). Each camera frame is matched to a row by its capture stamp: the
newest frame taken at or before the row's tick, never a later one; leading rows before every
camera has a frame are dropped (counted in `trimmed`). Image observations are ImageColumns:
decoded chunk by chunk when written (images.py), never a whole episode at once.
"""

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ...frames import quat_from_rotvec, quat_multiply, rotvec_from_quat
from ..bagread import BagReadError, Episode
from .images import ImageColumn

PARTS = ("arms", "grippers", "base", "torso", "head")
DEFAULT_PARTS = ("arms", "grippers", "base")


@dataclass
class Options:
    hz: Optional[float] = None  # None: every recorded tick
    action: str = "delta"  # or "absolute"
    parts: Tuple[str, ...] = DEFAULT_PARTS
    image_size: Optional[Tuple[int, int]] = (128, 128)  # (width, height); None = as recorded
    cameras: bool = True


@dataclass
class Rows:
    actions: np.ndarray  # (N, D) float64
    layout: List[Dict[str, object]]  # one entry per action block: name, dims, units, frame
    obs: Dict[str, Any]  # low-dimensional: (N, d) arrays; images: ImageColumn (N, H, W, C), lazy
    stamps: np.ndarray  # (N,) wall time of each row's tick
    ticks: np.ndarray  # (N,) tick ids
    trimmed: int = 0
    obs_info: Dict[str, str] = field(default_factory=dict)


def _grid(stamps: np.ndarray, hz: Optional[float]) -> np.ndarray:
    if hz is None:
        return np.arange(len(stamps))
    if not hz > 0:
        raise ValueError(f"--hz must be > 0, got {hz}")
    times = np.arange(stamps[0], stamps[-1] + 1e-9, 1.0 / hz)
    idx = np.unique(np.searchsorted(stamps, times - 1e-9, side="left"))
    return idx[idx < len(stamps)]


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return rotvec_from_quat(quat_multiply(quat_from_rotvec(b), quat_from_rotvec(a)))


def action_layout(arms: Sequence[str], opts: Options) -> List[Dict[str, object]]:
    out: List[Dict[str, object]] = []
    for side in arms:
        if "arms" in opts.parts:
            if opts.action == "delta":
                out.append({"name": f"{side}_arm_delta", "dims": ["dx", "dy", "dz", "rx", "ry", "rz"],
                            "units": "m, rad (rotation vector)", "frame": f"{side} arm base frame"})
            else:
                out.append({"name": f"{side}_arm_pose", "dims": ["x", "y", "z", "qx", "qy", "qz", "qw"],
                            "units": "m, unit quaternion", "frame": f"{side} arm base frame"})
        if "grippers" in opts.parts:
            out.append({"name": f"{side}_gripper", "dims": ["opening"], "units": "0 closed .. 1 open", "frame": ""})
    if "base" in opts.parts:
        out.append({"name": "base_twist", "dims": ["vx", "vy", "wz"], "units": "m/s, rad/s", "frame": "base_footprint"})
    if "torso" in opts.parts:
        out.append({"name": "torso_delta", "dims": ["dz"], "units": "m", "frame": "torso joint"})
    if "head" in opts.parts:
        out.append({"name": "head_delta", "dims": ["pan", "tilt"], "units": "rad", "frame": "head joints"})
    return out


def _arm(msg_list: Sequence[object], side: str) -> Optional[object]:
    for a in msg_list:
        if a.side == side:  # type: ignore[attr-defined]
            return a
    return None


def _obs_pose(o: object, side: str) -> Tuple[np.ndarray, np.ndarray, float]:
    st = _arm(o.arms, side)  # type: ignore[attr-defined]
    if st is None:
        return np.full(3, np.nan), np.array([0.0, 0.0, 0.0, 1.0]), float("nan")
    p, q = st.pose.position, st.pose.orientation
    return np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]), float(st.gripper)


def build_rows(ep: Episode, arms: Sequence[str], camera_specs: Sequence[object], opts: Options) -> Rows:
    bad = [p for p in opts.parts if p not in PARTS]
    if bad:
        raise ValueError(f"--parts: unknown part(s) {bad}; choose from {', '.join(PARTS)}")
    if opts.action not in ("delta", "absolute"):
        raise ValueError(f"--action must be delta or absolute, got {opts.action!r}")
    n = len(ep.actions)
    idx = _grid(ep.stamps, opts.hz)
    layout = action_layout(arms, opts)
    # per-tick quantities
    grip_cmd = {}
    for side in arms:
        g = np.empty(n)
        cur = _obs_pose(ep.observations[0], side)[2]
        cur = 1.0 if not math.isfinite(cur) else cur
        for k, a in enumerate(ep.actions):
            am = _arm(a.arms, side)
            if am is not None and am.has_gripper:
                cur = float(am.gripper)
            g[k] = cur
        grip_cmd[side] = g
    rows = []
    bounds = list(idx) + [n]
    for j in range(len(idx)):
        lo, hi = bounds[j], max(bounds[j] + 1, bounds[j + 1])
        span = ep.actions[lo:hi]
        row: List[float] = []
        for side in arms:
            if "arms" in opts.parts:
                d = np.zeros(6)
                for a in span:
                    am = _arm(a.arms, side)
                    if am is not None and am.mode == "delta":
                        dd = np.asarray(am.delta, dtype=float)
                        d[:3] += dd[:3]
                        d[3:] = _compose(d[3:], dd[3:])
                if opts.action == "delta":
                    row.extend(d.tolist())
                else:
                    last_pose = next((np.asarray(_arm(a.arms, side).pose, float) for a in reversed(span)
                                      if _arm(a.arms, side) is not None and _arm(a.arms, side).mode == "pose"), None)
                    if last_pose is not None:
                        row.extend(last_pose.tolist())
                    else:
                        p, q, _ = _obs_pose(ep.observations[lo], side)
                        q2 = quat_multiply(quat_from_rotvec(d[3:]), q)
                        row.extend((p + d[:3]).tolist() + (q2 / np.linalg.norm(q2)).tolist())
            if "grippers" in opts.parts:
                row.append(float(grip_cmd[side][hi - 1]))
        if "base" in opts.parts:
            row.extend(np.mean([np.asarray(a.base, float) for a in span], axis=0).tolist())
        if "torso" in opts.parts:
            row.append(float(sum(a.torso_delta for a in span)))
        if "head" in opts.parts:
            row.extend([float(sum(a.head_pan for a in span if a.has_head and a.head_relative)),
                        float(sum(a.head_tilt for a in span if a.has_head and a.head_relative))])
        rows.append(row)
    actions = np.asarray(rows, dtype=np.float64)
    obs, info = _low_dim(ep, arms, idx)
    stamps = ep.stamps[idx]
    keep = np.ones(len(idx), dtype=bool)
    if opts.cameras:
        for spec in camera_specs:
            for key, topic, depth in ((f"{spec.name}_image", spec.color, False),
                                      (f"{spec.name}_depth", spec.depth, True)):
                if not topic:
                    continue
                frames = ep.cameras.get(topic)
                if frames is None or len(frames.stamps) == 0:
                    raise BagReadError(f"{ep.path}: no frames on {topic} (camera {spec.name})")
                pick = np.searchsorted(frames.stamps, stamps, side="right") - 1
                keep &= pick >= 0
                obs[key] = pick  # frame index per row, decoded below
                info[key] = "uint16 depth in mm, (H, W, 1)" if depth else "uint8 RGB, (H, W, 3)"
                obs[key + "#frames"] = frames  # type: ignore[assignment]
    trimmed = int(np.argmax(keep)) if keep.any() else len(keep)
    if not keep.any():
        raise BagReadError(f"{ep.path}: no tick has a camera frame taken at or before it")
    sl = slice(trimmed, None)
    out_obs: Dict[str, Any] = {}
    for key, v in obs.items():
        if key.endswith("#frames"):
            continue
        if key in info and ("depth" in info[key] or "RGB" in info[key]):
            out_obs[key] = ImageColumn(ep.path, obs[key + "#frames"], v[sl], key.endswith("_depth"),  # type: ignore
                                       opts.image_size)
        else:
            out_obs[key] = v[sl]
    return Rows(actions[sl], layout, out_obs, stamps[sl], idx[sl], trimmed, info)


def _low_dim(ep: Episode, arms: Sequence[str], idx: np.ndarray) -> Tuple[Dict[str, np.ndarray], Dict[str, str]]:
    obs: Dict[str, np.ndarray] = {}
    info: Dict[str, str] = {}
    sel = [ep.observations[k] for k in idx]
    for side in arms:
        poses = [_obs_pose(o, side) for o in sel]
        obs[f"{side}_eef_pos"] = np.array([p for p, _, _ in poses])
        obs[f"{side}_eef_quat"] = np.array([q for _, q, _ in poses])
        obs[f"{side}_gripper"] = np.array([[g] for _, _, g in poses])
        info[f"{side}_eef_pos"] = f"m, {side} arm base frame"
        info[f"{side}_eef_quat"] = f"x, y, z, w, {side} arm base frame"
        info[f"{side}_gripper"] = "opening 0 closed .. 1 open"
    bp = np.array([list(o.base_pose) for o in sel], dtype=float)
    x0, y0, th0 = bp[0]
    c, s = math.cos(th0), math.sin(th0)
    rel = np.column_stack([c * (bp[:, 0] - x0) + s * (bp[:, 1] - y0), -s * (bp[:, 0] - x0) + c * (bp[:, 1] - y0),
                           np.arctan2(np.sin(bp[:, 2] - th0), np.cos(bp[:, 2] - th0))])
    delta = np.zeros_like(bp)
    for k in range(1, len(bp)):
        ck, sk = math.cos(bp[k - 1, 2]), math.sin(bp[k - 1, 2])
        dx, dy = bp[k, 0] - bp[k - 1, 0], bp[k, 1] - bp[k - 1, 1]
        delta[k] = (ck * dx + sk * dy, -sk * dx + ck * dy, math.atan2(math.sin(bp[k, 2] - bp[k - 1, 2]),
                                                                      math.cos(bp[k, 2] - bp[k - 1, 2])))
    obs["base_pose"], info["base_pose"] = rel, "x, y (m), yaw (rad) since the episode's first row"
    obs["base_delta"], info["base_delta"] = delta, "change since the previous row, in its base frame"
    obs["base_velocity"] = np.array([list(o.base_velocity) for o in sel], dtype=float)
    info["base_velocity"] = "vx, vy (m/s), wz (rad/s), odometry"
    if all(o.has_torso for o in sel):
        obs["torso"], info["torso"] = np.array([[o.torso] for o in sel]), "m"
    return obs, info
