"""A still image's tracking result as the JSON document `telemoma vision IMAGE --json` prints."""

from typing import Any, Dict, List, Optional

import numpy as np

from ...frames import matrix_from_quat, quat_from_matrix
from .body import R_OP_CAM, BodyState, HandState
from .landmarks import POSE, REPORTED, Keypoints
from .mapping import rot_z


def _vec(v: Optional[np.ndarray], nd: int = 4) -> Optional[List[float]]:
    return None if v is None else [round(float(x), nd) for x in v]


def _num(v: Optional[float], nd: int = 4) -> Optional[float]:
    return None if v is None else round(float(v), nd)


def _hand(h: HandState, detected: bool, body: BodyState, grip_close: float, grip_open: float) -> Dict[str, Any]:
    out: Dict[str, Any] = {"tracked": bool(h.tracked), "detected": detected, "palm_pose": None, "grip": None}
    if h.tracked and h.position is not None and h.orientation is not None:
        rot_cam = R_OP_CAM.T @ matrix_from_quat(h.orientation)
        pose: Dict[str, Any] = {"frame": "camera", "position_m": _vec(R_OP_CAM.T @ h.position),
                                "orientation_xyzw": _vec(quat_from_matrix(rot_cam))}
        if body.hip_center is not None and body.hip_yaw is not None:
            pose["relative_to_hips_m"] = _vec(rot_z(-body.hip_yaw) @ (h.position - body.hip_center))
        out["palm_pose"] = pose
        ratio = h.grip_ratio
        state = None
        if ratio is not None:
            state = "closed" if ratio < grip_close else "open" if ratio > grip_open else "between"
        out["grip"] = {"pinch_m": _num(h.pinch_m), "ratio": _num(ratio), "state": state}
    return out


def report(kp: Keypoints, body: BodyState, min_visibility: float = 0.5, grip_close: float = 0.35,
           grip_open: float = 0.6) -> Dict[str, Any]:
    doc: Dict[str, Any] = {"person": bool(kp.pose_uv is not None), "landmarks": {}}
    if kp.pose_uv is None:
        return doc
    for name in REPORTED:
        i = POSE[name]
        lm: Dict[str, Any] = {"x": round(float(kp.pose_uv[i, 0]), 4), "y": round(float(kp.pose_uv[i, 1]), 4),
                              "visibility": round(float(kp.pose_vis[i]), 4)}
        if np.all(np.isfinite(kp.pose_xyz[i])):
            lm["xyz_m"] = _vec(kp.pose_xyz[i])
        doc["landmarks"][name] = lm
    hands = {s: _hand(body.hands[s], s in kp.hands, body, grip_close, grip_open) for s in ("left", "right")}
    doc["body"] = {"frame": "camera (x right, y down, z forward)", "hip_center_m": _vec(body.hip_center_cam),
                   "hip_yaw_rad": _num(body.hip_yaw), "hip_ankle_m": _num(body.hip_ankle), "hands": hands}
    doc["engaged"] = {
        "base": body.hips_valid, "torso": body.hips_valid and body.hip_ankle is not None,
        "left_arm": hands["left"]["tracked"], "right_arm": hands["right"]["tracked"],
        "left_gripper": hands["left"]["tracked"], "right_gripper": hands["right"]["tracked"],
    }
    return doc
