"""Taps that hand recorded data to the writer: raw device readings and ROS topics as raw bytes."""

import logging
from typing import Any, Callable, Dict, Optional

from .writer import Item

log = logging.getLogger("telemoma.record")
_warned: Dict[str, bool] = {}


def _message_class(ros_type: str) -> Any:
    import importlib

    pkg, name = ros_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def raw_message(ros_type: str, msg: Any) -> Optional[Any]:
    """A device's raw reading as the ROS message its RAW_TOPICS names (a live keyboard hands text,
    a replay hands the message); None (warned once) for anything else."""
    if getattr(msg, "_type", None) == ros_type:
        return msg
    if ros_type == "std_msgs/String" and isinstance(msg, (str, bytes, bytearray)):
        from std_msgs.msg import String

        return String(data=msg if isinstance(msg, str) else bytes(msg).decode("latin-1"))
    key = f"{ros_type}:{type(msg).__name__}"
    if not _warned.get(key):
        _warned[key] = True
        log.warning("cannot record a %s reading as %s: not recorded", type(msg).__name__, ros_type)
    return None


class RawSubscriber:
    """Records `topic` as `ros_type`. Subscribes with the genpy class, not rospy.AnyMsg: rospy shares
    one subscription per topic and process, and an AnyMsg one would hand undecoded messages to the
    robot interface's own subscriber of the same topic. rospy refuses a publisher whose type or md5
    differs from the class's, so only the expected type is recorded; serialisation happens on the
    writer thread."""

    def __init__(self, topic: str, ros_type: str, md5: str, recorder: Any,
                 on_msg: Optional[Callable[[Any], None]] = None) -> None:
        import rospy

        self.topic, self.type, self.md5 = topic, ros_type, md5
        self.recorder = recorder
        self.on_msg = on_msg
        self.cls = _message_class(ros_type)
        if self.cls._md5sum != md5:
            raise ValueError(f"{ros_type}: installed class md5 {self.cls._md5sum} != expected {md5}")
        self.received = 0
        self._sub = rospy.Subscriber(topic, self.cls, self._cb, queue_size=10, buff_size=1 << 24)

    def _cb(self, msg: Any) -> None:
        import time

        self.received += 1
        if self.on_msg is not None:
            self.on_msg(msg)
        if self.recorder.recording:
            self.recorder.writer.submit(Item(self.topic, msg, time.time()))

    def unregister(self) -> None:
        self._sub.unregister()
