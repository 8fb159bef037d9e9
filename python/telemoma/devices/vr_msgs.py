"""The VR raw stream contract (topics relative to /telemoma/raw/<kind>/) and its ROS messages.

Controller poses in the VR tracking space (geometry_msgs/PoseStamped, NaN position = lost
tracking) and Joy readings axes = [trigger, grip, stick_x, stick_y],
buttons = [grip, trigger, menu, stick/pad, a/x, b/y]. Live devices build these messages and hand
them to the same parser a recording goes through.
"""

from typing import Any, Dict, Optional, Sequence, Tuple

VR_RAW_TOPICS: Dict[str, str] = {
    "left/pose": "geometry_msgs/PoseStamped",
    "right/pose": "geometry_msgs/PoseStamped",
    "left/joy": "sensor_msgs/Joy",
    "right/joy": "sensor_msgs/Joy",
    "hmd/pose": "geometry_msgs/PoseStamped",
}
VR_FRAME = "vr_world"


def load_raw_message_types() -> None:
    """Import the message classes up front, so the first live reading is not delayed by it."""
    import genpy  # noqa: F401
    from geometry_msgs.msg import PoseStamped  # noqa: F401
    from sensor_msgs.msg import Joy  # noqa: F401


def pose_msg(pos: Sequence[float], quat: Sequence[float], frame: str = VR_FRAME, wall: Optional[float] = None) -> Any:
    """A geometry_msgs/PoseStamped of the raw stream (NaN position = lost tracking)."""
    from genpy import Time
    from geometry_msgs.msg import PoseStamped

    m = PoseStamped()
    m.header.frame_id = frame
    if wall is not None:
        m.header.stamp = Time.from_sec(wall)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in quat)
    return m


def joy_msg(axes: Sequence[float], buttons: Sequence[int], wall: Optional[float] = None) -> Any:
    from genpy import Time
    from sensor_msgs.msg import Joy

    m = Joy()
    if wall is not None:
        m.header.stamp = Time.from_sec(wall)
    m.axes = [float(a) for a in axes]
    m.buttons = [int(b) for b in buttons]
    return m


def pose_of_msg(msg: Any) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
    """Position and orientation of a PoseStamped (a live or a recorded one: same attributes)."""
    p, o = msg.pose.position, msg.pose.orientation
    return (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)
