"""tf for the simulated robot, published as tf2_msgs/TFMessage by hand (Debian 13's compiled tf2_ros
module does not import in the venv): odom -> base frame and every movable joint on /tf, the fixed
joints once on latched /tf_static, like robot_state_publisher."""

from typing import Dict, List, Set

import rospy
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from telemoma.frames import quat_from_yaw

from .base_model import Odometry
from .urdf_model import Joint, UrdfModel


def subtree_joints(model: UrdfModel, root_link: str) -> List[Joint]:
    """Joints below `root_link`, parents before children (joints above it belong to odom's side)."""
    out: List[Joint] = []
    stack = [root_link]
    seen: Set[str] = set()
    while stack:
        link = stack.pop()
        if link in seen:
            continue
        seen.add(link)
        for name in model.children.get(link, []):
            j = model.joints[name]
            out.append(j)
            stack.append(j.child)
    return out


def _tf(parent: str, child: str, stamp: rospy.Time, xyz, quat) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (float(v) for v in xyz)
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in quat)
    return t


class TfPublisher:
    def __init__(self, model: UrdfModel, odom_frame: str, base_frame: str) -> None:
        if base_frame not in {j.child for j in model.joints.values()} | {model.root}:
            raise ValueError(f"base frame {base_frame!r} is not a link of the URDF")
        self.odom_frame, self.base_frame = odom_frame, base_frame
        joints = subtree_joints(model, base_frame)
        self.fixed = [j for j in joints if not j.movable]
        self.moving = [j for j in joints if j.movable]
        self.pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
        self.static_pub = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)

    def publish_static(self) -> None:
        stamp = rospy.Time.now()
        self.static_pub.publish(TFMessage([_tf(j.parent, j.child, stamp, j.xyz, j.quat) for j in self.fixed]))

    def publish(self, now: float, positions: Dict[str, float], odom: Odometry) -> None:
        stamp = rospy.Time.from_sec(now)
        tfs = [_tf(self.odom_frame, self.base_frame, stamp, (odom.x, odom.y, 0.0), quat_from_yaw(odom.yaw))]
        for j in self.moving:
            xyz, quat = j.transform(positions.get(j.name, 0.0))
            tfs.append(_tf(j.parent, j.child, stamp, xyz, quat))
        self.pub.publish(TFMessage(tfs))
