"""Write a ROS 1 bag of std_msgs/String messages with `rosbags` (the keyboard and CAN raw streams)."""

import os
from typing import Iterable, Tuple

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore


def write_string_bag(path: str, topic: str, messages: Iterable[Tuple[float, str]], t0: float = 1000.0) -> None:
    """`messages`: (seconds from the start, text); bag times are t0 + seconds."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    String = ts.types["std_msgs/msg/String"]
    if os.path.exists(path):
        os.remove(path)
    with Writer(path) as w:
        conn = w.add_connection(topic, String.__msgtype__, typestore=ts)
        for t, data in messages:
            w.write(conn, int((t0 + t) * 1e9), ts.serialize_ros1(String(data=data), String.__msgtype__))
