"""Reading a recorded episode back as data, with `rosbags` (never Debian rosbag's classes built from a
file's own definitions). Only expected types are read, each checked by type name and md5: ours
(telemoma_msgs, from the project's .msg files), CompressedImage, JointState, TFMessage and the raw
device types; a connection of another type or md5 is skipped, a wrong telemoma_msgs md5 is an error.
"""

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import topics

OUR_TYPES = ("ArmAction", "ArmState", "Action", "Observation", "Episode")


class BagReadError(ValueError):
    """A recording that cannot be read as an episode; the message names the file."""


_STORE: Any = None


def typestore() -> Any:
    global _STORE
    if _STORE is None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        from ..msgs import DEFINITIONS_DIR

        ts = get_typestore(Stores.ROS1_NOETIC)
        d = os.path.join(DEFINITIONS_DIR, "telemoma_msgs", "msg")
        for name in OUR_TYPES:
            with open(os.path.join(d, f"{name}.msg"), encoding="utf-8") as f:
                ts.register(get_types_from_msg(f.read(), f"telemoma_msgs/msg/{name}"))
        _STORE = ts
    return _STORE


def _ros2name(ros1_type: str) -> str:
    pkg, name = ros1_type.split("/")
    return f"{pkg}/msg/{name}"


def expected_md5(ros1_type: str) -> Optional[str]:
    try:
        return str(typestore().generate_msgdef(_ros2name(ros1_type), ros_version=1)[1])
    except Exception:  # noqa: BLE001 - a type the store does not know
        return None


def _open(path: str) -> Any:
    from rosbags.rosbag1 import Reader

    if not os.path.isfile(path):
        raise BagReadError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise BagReadError(f"{path}: empty file")
    try:
        r = Reader(path)
        r.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises its own ReaderError and struct errors
        raise BagReadError(f"{path}: not a readable ROS 1 bag ({exc}); an unfinished recording needs "
                           f"`telemoma record repair`") from exc
    return r


def _checked_connections(path: str, reader: Any, wanted: Dict[str, str]) -> List[Any]:
    out = []
    for c in reader.connections:
        if c.topic not in wanted:
            continue
        ros1 = c.msgtype.replace("/msg/", "/")
        md5 = expected_md5(ros1)
        if ros1 != wanted[c.topic]:
            if ros1.startswith("telemoma_msgs/") or wanted[c.topic].startswith("telemoma_msgs/"):
                raise BagReadError(f"{path}: {c.topic} is {ros1}, expected {wanted[c.topic]}")
            continue  # e.g. a camera topic of another type: not read
        if md5 is None or md5 != c.digest:
            if ros1.startswith("telemoma_msgs/"):
                raise BagReadError(f"{path}: {c.topic} is {ros1} with md5 {c.digest}, this version reads md5 {md5} "
                                   f"(recorded by another TeleMoMa version)")
            continue
        out.append(c)
    return out


def read_topics(path: str, wanted: Dict[str, str]) -> List[Tuple[str, Any, int]]:
    """(topic, message, bag time in ns) of the `wanted` topics ({topic: ROS 1 type}), in time order;
    a connection of another type or md5 is not read (ours: an error)."""
    ts = typestore()
    r = _open(path)
    try:
        conns = _checked_connections(path, r, wanted)
        out = []
        if not conns:
            return out
        try:
            for c, t, raw in r.messages(connections=conns):
                out.append((c.topic, ts.deserialize_ros1(raw, c.msgtype), t))
        except Exception as exc:  # noqa: BLE001 - truncated chunk, bad serialisation
            raise BagReadError(f"{path}: corrupt message data ({exc})") from exc
        return out
    finally:
        r.close()


def read_episode_messages(path: str) -> List[Any]:
    return [m for _, m, _ in read_topics(path, {topics.EPISODE: topics.EPISODE_TYPE})]


def bag_time_range(path: str) -> Tuple[float, float]:
    r = _open(path)
    try:
        return r.start_time / 1e9, r.end_time / 1e9
    finally:
        r.close()


@dataclass
class CameraFrames:
    topic: str
    stamps: np.ndarray  # header stamps (s, wall), ascending
    data: Any  # BagFrames (read on demand) or a list of bytes; data[i] = frame i's compressed bytes

    def close(self) -> None:
        close = getattr(self.data, "close", None)
        if close is not None:
            close()


@dataclass
class Episode:
    path: str
    meta: Dict[str, Any]
    actions: List[Any]  # telemoma_msgs/Action, one per tick, paired with observations
    observations: List[Any]
    stamps: np.ndarray  # tick wall times (s)
    cameras: Dict[str, CameraFrames] = field(default_factory=dict)

    @property
    def outcome(self) -> str:
        return str(self.meta.get("outcome", ""))

    @property
    def duration(self) -> float:
        return float(self.stamps[-1] - self.stamps[0]) if len(self.stamps) > 1 else 0.0


def _stamp(h: Any) -> float:
    return float(h.stamp.sec) + float(h.stamp.nanosec) * 1e-9


def read_episode(path: str, camera_topics: Sequence[str] = (), meta_only: bool = False) -> Episode:
    """The episode in `path`: metadata, paired action/observation ticks, camera frames."""
    wanted = {topics.EPISODE: topics.EPISODE_TYPE}
    if not meta_only:
        wanted.update({topics.ACTION: topics.ACTION_TYPE, topics.OBSERVATION: topics.OBSERVATION_TYPE})
    msgs = read_topics(path, wanted)  # camera frames: read on demand below
    metas = [m for t, m, _ in msgs if t == topics.EPISODE]
    if not metas:
        raise BagReadError(f"{path}: no {topics.EPISODE} message: not a TeleMoMa episode")
    try:
        meta = dict(json.loads(metas[-1].metadata_json))
    except ValueError as exc:
        raise BagReadError(f"{path}: episode metadata is not JSON ({exc})") from exc
    meta.setdefault("outcome", metas[-1].outcome)
    meta["outcome"] = metas[-1].outcome
    if meta_only:
        return Episode(path, meta, [], [], np.zeros(0))
    acts = {int(m.tick): m for t, m, _ in msgs if t == topics.ACTION}
    obs = {int(m.tick): m for t, m, _ in msgs if t == topics.OBSERVATION}
    ticks = sorted(set(acts) & set(obs))
    if len(ticks) < 2:
        raise BagReadError(f"{path}: {len(ticks)} recorded ticks: too short (truncated episode?)")
    a = [acts[k] for k in ticks]
    o = [obs[k] for k in ticks]
    stamps = np.array([_stamp(m.header) for m in a])
    if np.any(np.diff(stamps) < 0):
        raise BagReadError(f"{path}: tick timestamps go backwards")
    return Episode(path, meta, a, o, stamps, camera_frames(path, camera_topics))


def camera_frames(path: str, camera_topics: Sequence[str]) -> Dict[str, CameraFrames]:
    """Each camera topic's frame stamps now, its data on demand (framestream.BagFrames)."""
    from .framestream import BagFrames

    cams: Dict[str, CameraFrames] = {}
    if not camera_topics:
        return cams
    r = _open(path)
    try:
        conns = _checked_connections(path, r, {t: topics.COMPRESSED_IMAGE for t in camera_topics})
    finally:
        r.close()
    for topic in camera_topics:
        mine = [c for c in conns if c.topic == topic]
        if not mine:  # (rosbags reads every connection when given none)
            cams[topic] = CameraFrames(topic, np.zeros(0), [])
            continue
        try:
            frames = BagFrames(path, topic, _open, mine)
        except Exception as exc:  # noqa: BLE001 - truncated chunk, short message
            raise BagReadError(f"{path}: corrupt camera data on {topic} ({exc})") from exc
        cams[topic] = CameraFrames(topic, frames.stamps, frames)
    return cams


def decode_color(data: bytes) -> np.ndarray:
    import cv2

    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise BagReadError("a colour frame is not a decodable JPEG/PNG")
    return np.ascontiguousarray(img[..., ::-1])


def decode_depth(data: bytes) -> np.ndarray:
    """compressedDepth (12-byte header + PNG 16UC1) or plain PNG -> uint16 (mm)."""
    import cv2

    start = data.find(b"\x89PNG")
    if start < 0 or start > 64:
        raise BagReadError("a depth frame is not a PNG (compressedDepth png expected)")
    img = cv2.imdecode(np.frombuffer(data[start:], np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16 or img.ndim != 2:
        raise BagReadError("a depth frame is not a 16-bit single-channel PNG")
    return img
