"""Read ROS 1 bags as data, never as code.

A bag stores, next to every connection, the text definition of its message type. Debian's `rosbag`
turns that text into Python source (genpy) and executes it, so a crafted bag runs whatever its author
wrote. Here a bag is parsed with `rosbags` (a pure parser that never generates code from a file), only
the topics the caller expects are read, and each of them must be recorded with the type the caller
expects *and* that type's md5 as installed on this machine; its bytes are then deserialised by the
installed message class (`std_msgs.msg.String`, ...). Anything else is refused with a message naming
the topic, the recorded type and md5, and what was expected. The definition text inside the bag is
never used.
"""

import importlib
import os
import re
from typing import Any, Dict, List, Mapping, Tuple

from .errors import TelemomaError

_TYPE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/[A-Za-z][A-Za-z0-9_]*$")


class BagError(TelemomaError, ValueError):
    """A bag that cannot be read safely or does not hold what the caller expects."""


def installed_class(type_name: str) -> Any:
    """The installed message class for 'pkg/Name' (ImportError-free: BagError if not installed)."""
    if not _TYPE_NAME.match(type_name):
        raise BagError(f"{type_name!r} is not a ROS message type name (package/Name)")
    pkg, name = type_name.split("/")
    try:
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError) as exc:
        raise BagError(f"message type {type_name} is not installed on this machine ({exc})") from exc
    if getattr(cls, "_type", None) != type_name or not getattr(cls, "_md5sum", None):
        raise BagError(f"{pkg}.msg.{name} is not a ROS message class")
    return cls


def _type_of(conn: Any) -> str:
    """The ROS 1 type name of a connection (rosbags spells it pkg/msg/Name)."""
    parts = str(conn.msgtype).split("/")
    return f"{parts[0]}/{parts[2]}" if len(parts) == 3 and parts[1] == "msg" else str(conn.msgtype)


def _digest(conn: Any) -> str:
    return str(getattr(conn, "digest", None) or getattr(conn, "md5sum", "") or "")


def read_typed(path: str, topics: Mapping[str, str]) -> List[Tuple[str, Any, float]]:
    """(topic, message, bag time in s) for every message on `topics` (topic -> 'pkg/Type'), in time order.

    Raises BagError for a missing or unreadable file and for a connection on one of `topics` whose
    recorded type or md5 differs from the installed definition. Other topics are not looked at."""
    if not os.path.isfile(path):
        raise BagError(f"{path}: no such file")
    classes: Dict[str, Any] = {t: installed_class(ty) for t, ty in topics.items()}
    try:
        from rosbags.rosbag1 import Reader, ReaderError
    except ImportError as exc:  # pragma: no cover - rosbags is in requirements.txt
        raise BagError(f"reading bags needs the python package rosbags ({exc})") from exc
    out: List[Tuple[str, Any, float]] = []
    try:
        with Reader(path) as reader:
            conns = reader.connections
            conns = list(conns.values()) if isinstance(conns, dict) else list(conns)  # rosbags < 0.9.12
            wanted = [c for c in conns if c.topic in classes]
            for c in wanted:
                cls = classes[c.topic]
                if _type_of(c) != cls._type or _digest(c) != cls._md5sum:
                    raise BagError(
                        f"{path}: topic {c.topic} is recorded as {_type_of(c)} (md5 {_digest(c) or '?'}), "
                        f"expected {cls._type} (md5 {cls._md5sum} as installed here): refused, nothing "
                        f"of this bag was used")
            if not wanted:  # (an empty filter would mean "every connection" to rosbags)
                return []
            for conn, stamp_ns, raw in reader.messages(connections=wanted):
                msg = classes[conn.topic]()
                try:
                    msg.deserialize(raw)
                except Exception as exc:  # genpy raises DeserializationError, struct.error, ...
                    raise BagError(f"{path}: a {_type_of(conn)} message on {conn.topic} at "
                                   f"{stamp_ns * 1e-9:.3f} s does not decode: {exc}") from exc
                out.append((conn.topic, msg, stamp_ns // 10 ** 9 + (stamp_ns % 10 ** 9) * 1e-9))  # as rospy.Time.to_sec
    except ReaderError as exc:
        raise BagError(f"{path}: not a readable ROS 1 bag: {exc}") from exc
    except (OSError, ValueError, KeyError, IndexError) as exc:
        if isinstance(exc, BagError):
            raise
        raise BagError(f"{path}: not a readable ROS 1 bag: {exc}") from exc
    return out
