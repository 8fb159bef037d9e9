"""The vision device's raw stream: one visualization_msgs/MarkerArray of 3-D keypoints per camera frame.

Topic `<prefix>/keypoints` (prefix default /telemoma/raw/vision), layout:
- every marker: type POINTS (8), action ADD (0), header.frame_id = the camera's optical frame,
  header.stamp = the frame's capture time (drives the filters and the reference countdown, so a
  replay reproduces the live result), points in metres in that frame (x right, y down, z forward);
- ns "pose", id 0: MediaPipe's 33 pose landmarks in MediaPipe order (landmarks.POSE_NAMES); a point
  whose depth is unknown is NaN; colors[i].a is the landmark's visibility in [0, 1];
- ns "left_hand" (id 1) / "right_hand" (id 2): the operator's hands, 21 points in MediaPipe order
  (landmarks.HAND_NAMES), present only while the hand is tracked with depth;
- no "pose" marker (an empty array): no person in the frame.
It shows up in rviz as points. `<prefix>/retake_reference` (std_msgs/Empty) re-takes the reference.
Decoding checks every count and value: a hostile or corrupt message raises RawMessageError.
"""

import math
from typing import Any, Dict, Tuple

import numpy as np

from telemoma.errors import TelemomaError

from .landmarks import N_HAND, N_POSE, HandPoints, Keypoints

KEYPOINTS_TOPIC = "keypoints"
RETAKE_TOPIC = "retake_reference"
RAW_TOPICS = {KEYPOINTS_TOPIC: "visualization_msgs/MarkerArray", RETAKE_TOPIC: "std_msgs/Empty"}
POINTS, ADD = 8, 0
MAX_MARKERS = 8
MAX_ABS_M = 20.0
_IDS = {"pose": 0, "left_hand": 1, "right_hand": 2}


class RawMessageError(TelemomaError, ValueError):
    """A keypoint message that does not follow the documented layout."""


def encode(kp: Keypoints, stamp_s: float, frame_id: str) -> Any:
    """Keypoints -> visualization_msgs/MarkerArray (genpy classes from Debian's python3-visualization-msgs)."""
    import rospy
    from geometry_msgs.msg import Point
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker, MarkerArray

    stamp = rospy.Time.from_sec(stamp_s)
    out = MarkerArray()

    def marker(ns: str, pts: np.ndarray, vis: np.ndarray) -> Any:
        m = Marker(type=POINTS, action=ADD, ns=ns, id=_IDS[ns])
        m.header.stamp, m.header.frame_id = stamp, frame_id
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = 0.02
        m.points = [Point(float(x), float(y), float(z)) for x, y, z in pts]
        m.colors = [ColorRGBA(1.0, 1.0, 1.0, float(a)) for a in vis]
        return m

    if kp.pose_uv is not None:
        out.markers.append(marker("pose", kp.pose_xyz, kp.pose_vis))
        for side in ("left", "right"):
            h = kp.hands.get(side)
            if h is not None and h.xyz is not None and np.all(np.isfinite(h.xyz)):
                out.markers.append(marker(f"{side}_hand", h.xyz, np.ones(N_HAND)))
    return out


def _points(m: Any, n: int, allow_nan: bool) -> np.ndarray:
    pts = m.points
    if len(pts) != n:
        raise RawMessageError(f"marker {m.ns!r} has {len(pts)} points, {n} expected")
    arr = np.array([[p.x, p.y, p.z] for p in pts], dtype=np.float64)
    bad = np.isinf(arr) | (np.abs(np.nan_to_num(arr)) > MAX_ABS_M)
    if not allow_nan:
        bad |= np.isnan(arr)
    if np.any(bad):
        raise RawMessageError(f"marker {m.ns!r} has non-finite or out-of-range points (|x| <= {MAX_ABS_M} m)")
    return arr


def decode(msg: Any) -> Tuple[Keypoints, float, str]:
    """MarkerArray -> (keypoints, capture time s, frame id). Raises RawMessageError for bad layouts."""
    if not hasattr(msg, "markers"):
        raise RawMessageError(f"expected a visualization_msgs/MarkerArray, got {type(msg).__name__}")
    markers = list(msg.markers or [])
    if len(markers) > MAX_MARKERS:
        raise RawMessageError(f"{len(markers)} markers in one keypoint message (at most {MAX_MARKERS})")
    by_ns: Dict[str, Any] = {}
    for m in markers:
        if m.ns in _IDS:
            if m.ns in by_ns:
                raise RawMessageError(f"marker {m.ns!r} appears twice")
            if int(m.type) != POINTS:
                raise RawMessageError(f"marker {m.ns!r} has type {m.type}, POINTS (8) expected")
            by_ns[m.ns] = m
    kp = Keypoints()
    if "pose" not in by_ns:
        if set(by_ns) - {"pose"}:
            raise RawMessageError("hand markers without a pose marker")
        stamp = markers[0].header.stamp.to_sec() if markers else math.nan
        return kp, stamp, ""
    pm = by_ns["pose"]
    kp.pose_xyz = _points(pm, N_POSE, allow_nan=True)
    if len(pm.colors) != N_POSE:
        raise RawMessageError(f"pose marker has {len(pm.colors)} colours (visibilities), {N_POSE} expected")
    vis = np.array([c.a for c in pm.colors], dtype=np.float64)
    if not np.all(np.isfinite(vis)) or np.any(vis < 0) or np.any(vis > 1):
        raise RawMessageError("pose visibilities (colors[].a) must be in [0, 1]")
    kp.pose_vis = vis
    for side in ("left", "right"):
        hm = by_ns.get(f"{side}_hand")
        if hm is not None:
            kp.hands[side] = HandPoints(uvz=np.zeros((N_HAND, 3)), xyz=_points(hm, N_HAND, allow_nan=False))
    stamp = pm.header.stamp.to_sec()
    if not math.isfinite(stamp):
        raise RawMessageError("keypoint message has no valid stamp")
    return kp, stamp, str(pm.header.frame_id)
