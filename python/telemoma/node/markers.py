"""/telemoma/ee_targets (visualization_msgs/MarkerArray): the end-effector targets teleop commands,
one arrow per arm (position and orientation, in the arm chain's base frame) and a label, for RViz.
Green while the arm is engaged, grey while it holds, red under an e-stop."""

from typing import Any, List

from .monitor import Snapshot

MARKERS_TOPIC = "/telemoma/ee_targets"
PERIOD_S = 0.1


def _color(engaged: bool, estopped: bool) -> "tuple":
    if estopped:
        return (0.9, 0.1, 0.1, 1.0)
    return (0.1, 0.8, 0.2, 1.0) if engaged else (0.6, 0.6, 0.6, 0.8)


def targets(robot: Any) -> List[Any]:
    """(side, frame, position, quaternion) of every arm with a target; [] for robots without trackers."""
    out = []
    for side, arm in sorted(getattr(robot, "arms", {}).items()):
        tr = getattr(arm, "tracker", None)
        if tr is None or tr.target_pos is None or tr.target_quat is None:
            continue
        out.append((side, str(arm.chain.base), tr.target_pos.copy(), tr.target_quat.copy()))
    return out


class TargetMarkers:
    def __init__(self, robot: Any) -> None:
        import rospy
        from visualization_msgs.msg import MarkerArray

        self.robot = robot
        self.pub = rospy.Publisher(MARKERS_TOPIC, MarkerArray, queue_size=2)

    def publish(self, snap: Snapshot) -> None:
        import rospy
        from visualization_msgs.msg import Marker, MarkerArray

        engaged = {st.part[:-4]: st.engaged for st in snap.parts if st.part.endswith("_arm")}
        arr = MarkerArray()
        stamp = rospy.Time.now()
        for i, (side, frame, pos, quat) in enumerate(targets(self.robot)):
            for kind, mid in ((Marker.ARROW, 2 * i), (Marker.TEXT_VIEW_FACING, 2 * i + 1)):
                m = Marker()
                m.header.stamp, m.header.frame_id = stamp, frame
                m.ns, m.id, m.type, m.action = "telemoma_ee_targets", mid, kind, Marker.ADD
                m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
                (m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                 m.pose.orientation.w) = (float(v) for v in quat)
                m.color.r, m.color.g, m.color.b, m.color.a = _color(engaged.get(side, False), snap.estopped)
                m.lifetime = rospy.Duration(1.0)
                if kind == Marker.ARROW:
                    m.scale.x, m.scale.y, m.scale.z = 0.12, 0.015, 0.015
                else:
                    m.pose.position.z += 0.08
                    m.scale.z = 0.05
                    m.text = f"{side} target"
                arr.markers.append(m)
        if arr.markers:
            self.pub.publish(arr)

    def close(self) -> None:
        self.pub.unregister()
