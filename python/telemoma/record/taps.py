"""Device readings as the ROS messages their raw topics carry (what the recorder writes)."""

import logging
from typing import Any, Dict, Optional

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
