"""A device's stop (a Quest that disconnected) zeroes the base on the robot's topic at once: the next
twist published after it is zero, not a ramp down through the acceleration limiter (issue: 182-200 ms
and 43-52 mm of travel). Real roscore, the Tiago simulator, the real robot interface and channel."""

import threading
import time

import numpy as np
import pytest

from conftest import wait_for
from telemoma.channel.schema import BaseCommand, now
from telemoma.robots import create_robot, load_profile
from test_robot_ros import Loop, Sim


@pytest.fixture(scope="module")
def tiago(ros_node):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    sim = Sim("tiago")
    profile = load_profile("tiago")
    robot = create_robot(profile, connect_timeout_s=20.0)
    try:
        robot.start()
    except Exception:
        sim.stop()
        raise
    loop = Loop(robot, profile)
    yield robot, loop
    loop.stop()
    robot.stop()
    sim.stop()


def test_a_stop_zeroes_the_published_twist_at_once(tiago):
    import rospy
    from geometry_msgs.msg import Twist

    robot, loop = tiago
    topic = robot.base.writer.topic
    got = []
    lock = threading.Lock()

    def cb(m: Twist) -> None:
        with lock:
            got.append((time.monotonic(), m.linear.x))

    sub = rospy.Subscriber(topic, Twist, cb, queue_size=200)
    try:
        t_end = time.monotonic() + 1.5
        while time.monotonic() < t_end:  # ramp up to 0.3 m/s and hold
            loop.channel.submit(BaseCommand(twist=np.array([0.3, 0.0, 0.0]), source="quest"))
            time.sleep(0.02)
        wait_for(lambda: got and got[-1][1] > 0.29, 5, what="the base at speed")
        t_stop = now()
        loop.channel.submit(BaseCommand(twist=np.zeros(3), source="quest", stop=True))
        # (the interface sends a few zero twists after a stop, then goes quiet for twist_mux)
        wait_for(lambda: sum(t > t_stop for t, _ in got) >= 3, 5, what="twists after the stop")
        with lock:
            after = [v for t, v in got if t > t_stop]
        first_low = next(i for i, v in enumerate(after) if v < 0.29)
        # at most one message of the old speed was already on its way; the next one is zero
        assert first_low <= 1 and after[first_low] == 0.0, after[:10]
        # and the stick still pushed after the stop does not restart the base (fresh start)
        for _ in range(20):
            loop.channel.submit(BaseCommand(twist=np.array([0.3, 0.0, 0.0]), source="quest"))
            time.sleep(0.02)
        with lock:
            assert all(v == 0.0 for t, v in got if t > t_stop + 0.1)
    finally:
        sub.unregister()
