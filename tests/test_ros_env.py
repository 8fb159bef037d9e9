"""The private roscore and rospy work in the venv (the foundation every ROS test stands on)."""

import rospy
from std_msgs.msg import String

from conftest import wait_for


def test_publish_subscribe_roundtrip(ros_node):
    got = []
    sub = rospy.Subscriber("/telemoma_test/echo", String, lambda m: got.append(m.data))
    pub = rospy.Publisher("/telemoma_test/echo", String, queue_size=1)
    wait_for(lambda: pub.get_num_connections() > 0, what="subscriber connection")
    pub.publish(String(data="hello"))
    wait_for(lambda: got, what="echoed message")
    assert got == ["hello"]
    sub.unregister()
    pub.unregister()
