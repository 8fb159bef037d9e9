"""Unfinished recordings: a bag a killed recorder left behind (DIR/episode_NNNN.active.bag).

Everything up to its last flushed chunk (at most `writer.flush_s` before the kill) is kept: the bag
is reindexed with Debian's rosbag (which reads the record headers only, it builds no message
classes), an Episode message with outcome `interrupted` is appended, and it is renamed
DIR/episode_NNNN.bag.
"""

import json
import logging
import os
from typing import List, Tuple

from . import topics

log = logging.getLogger("telemoma.record")


class RepairError(RuntimeError):
    pass


def _last_metadata(path: str) -> dict:
    """The episode's first metadata message (written at its start), read safely, or {}."""
    from .bagread import read_episode_messages

    try:
        msgs = read_episode_messages(path)
    except Exception:  # noqa: BLE001 - a bag whose header message was lost: repair anyway
        return {}
    if not msgs:
        return {}
    try:
        return dict(json.loads(msgs[-1].metadata_json))
    except ValueError:
        return {}


def repair_bag(path: str) -> str:
    """Reindex `path` (an .active.bag), mark it interrupted, rename it; returns the new path."""
    import rosbag

    if not path.endswith(topics.ACTIVE_SUFFIX):
        raise RepairError(f"{path}: not an unfinished recording (expected *{topics.ACTIVE_SUFFIX})")
    try:
        with rosbag.Bag(path, "a", allow_unindexed=True) as bag:
            for _ in bag.reindex():
                pass
    except (rosbag.ROSBagException, rosbag.ROSBagFormatException, OSError, ValueError, IndexError) as exc:
        raise RepairError(f"{path}: cannot reindex: {exc}") from exc
    meta = _last_metadata(path)
    end = None
    from .bagread import bag_time_range

    try:
        _, end = bag_time_range(path)
    except Exception:  # noqa: BLE001
        end = None
    from . import convert

    meta.update({"outcome": "interrupted", "end_wall": end, "repaired": True})
    msg = convert.episode_msg(int(meta.get("index", 0)), "interrupted", str(meta.get("robot", "")),
                              str(meta.get("task", "")), str(meta.get("operator", "")), json.dumps(meta),
                              float(end or meta.get("start_wall") or 0.0))
    import rospy

    with rosbag.Bag(path, "a") as bag:
        bag.write(topics.EPISODE, msg, rospy.Time.from_sec(float(end or 0.0) or 1e-3))
    final = path[: -len(topics.ACTIVE_SUFFIX)] + topics.BAG_SUFFIX
    os.replace(path, final)
    return final


def repair_dir(directory: str) -> List[Tuple[str, str]]:
    """Repair every unfinished bag in `directory`: [(new path or old path, 'interrupted' | error)]."""
    out = []
    if not os.path.isdir(directory):
        return out
    for name in sorted(os.listdir(directory)):
        if name.endswith(topics.ACTIVE_SUFFIX):
            path = os.path.join(directory, name)
            try:
                out.append((repair_bag(path), "interrupted"))
            except RepairError as exc:
                log.error("%s", exc)
                out.append((path, str(exc)))
    return out
