"""Topic names of a recorded episode and the message types each may hold."""

from typing import Dict

from ..channel.episodes import EVENTS

ACTION = "/telemoma/action"
OBSERVATION = "/telemoma/observation"
EPISODE = "/telemoma/episode"
RAW_PREFIX = "/telemoma/raw"
TF = "/tf"
TF_STATIC = "/tf_static"

ACTION_TYPE = "telemoma_msgs/Action"
OBSERVATION_TYPE = "telemoma_msgs/Observation"
EPISODE_TYPE = "telemoma_msgs/Episode"
COMPRESSED_IMAGE = "sensor_msgs/CompressedImage"
JOINT_STATE = "sensor_msgs/JointState"
TF_MESSAGE = "tf2_msgs/TFMessage"

# The file suffix of a bag still being written; a finished episode drops it.
ACTIVE_SUFFIX = ".active.bag"
BAG_SUFFIX = ".bag"

OUTCOMES = ("success", "failure", "interrupted")


def raw_prefix(kind: str, name: str, shared: bool) -> str:
    """Where a device's raw stream is recorded: /telemoma/raw/<kind> (what `source: bag` reads by
    default), or /telemoma/raw/<kind>/<name> when several devices of one kind run together."""
    return f"{RAW_PREFIX}/{kind}/{name}" if shared else f"{RAW_PREFIX}/{kind}"


def episode_name(index: int) -> str:
    return f"episode_{index:04d}"


def standard_md5s() -> Dict[str, str]:
    """md5sums of the standard types a recording holds, from the installed genpy classes."""
    from sensor_msgs.msg import CompressedImage, JointState
    from tf2_msgs.msg import TFMessage

    return {COMPRESSED_IMAGE: CompressedImage._md5sum, JOINT_STATE: JointState._md5sum,
            TF_MESSAGE: TFMessage._md5sum}


__all__ = ["EVENTS", "OUTCOMES", "episode_name", "raw_prefix", "standard_md5s"]
