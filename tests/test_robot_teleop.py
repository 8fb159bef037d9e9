"""`telemoma teleop` as a ROS node (subprocess) against the simulator, and the launch files."""

import os
import signal
import subprocess
import threading
import time

import pytest

from conftest import ROOT, VENV_BIN, wait_for

pytestmark = pytest.mark.ros


def test_teleop_node_drives_the_robot_and_stops_the_base_on_sigint(ros_node, procs):
    import rospy
    from geometry_msgs.msg import Twist

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    twists = []
    lock = threading.Lock()

    def on_twist(m):
        with lock:
            twists.append((m.linear.x, m.angular.z))

    sub = rospy.Subscriber("/key_vel", Twist, on_twist, queue_size=100)
    procs.telemoma("-q", "sim", "--robot", "tiago")
    teleop = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "__name:=my_teleop")
    try:
        wait_for(lambda: len(twists) > 20, 30, what="base twists from the teleop node on /key_vel")
        assert any(abs(x - 0.1) < 1e-6 for x, _ in twists)  # the scripted 0.1 m/s, through the limits
        os.killpg(teleop.pid, signal.SIGINT)
        out, _ = teleop.communicate(timeout=15)
        assert teleop.returncode == 0, out[-2000:]
        # the teleop node has exited: its last message (however late this subscriber gets it) is a stop
        def last():
            with lock:
                return twists[-1]

        wait_for(lambda: last() == (0.0, 0.0), 5, what=f"the last command to the base to be a stop ({last()})")
        time.sleep(0.3)  # and nothing else comes after it
        assert last() == (0.0, 0.0), "the last command to the base must be a stop"
        assert "ran " in out and " ticks" in out
    finally:
        sub.unregister()


def test_teleop_without_a_master_fails_clearly():
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")  # nothing listens there
    p = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "teleop", "--robot", "hsr", "--config", "scripted"],
                       capture_output=True, text=True, timeout=30, env=env)
    assert p.returncode == 1
    assert "no ROS master at ROS_MASTER_URI=http://127.0.0.1:9" in p.stderr


def test_teleop_rejects_stray_arguments():
    p = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "teleop", "--robot", "hsr", "--config", "scripted",
                        "oops"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "unexpected arguments: oops" in p.stderr


@pytest.mark.skipif(not os.path.exists("/usr/bin/roslaunch"), reason="Debian's roslaunch is not installed")
def test_launch_files_resolve_to_the_teleop_command():
    env = dict(os.environ, ROS_PACKAGE_PATH=ROOT)
    p = subprocess.run(["roslaunch", "--args", "telemoma_teleop", "telemoma", "teleop.launch", "robot:=fetch",
                        "config:=only_vr"], capture_output=True, text=True, timeout=60, env=env)
    assert p.returncode == 0, p.stderr
    assert "launch/telemoma_node" in p.stdout and "launch/telemoma_node teleop __name:=telemoma_teleop" in p.stdout
    p = subprocess.run(["roslaunch", "--nodes", "telemoma", "demo.launch", "robot:=hsr"], capture_output=True,
                       text=True, timeout=60, env=env)
    assert p.returncode == 0, p.stderr
    assert "/telemoma_teleop" in p.stdout and "/telemoma_sim" in p.stdout
    wrapper = os.path.join(ROOT, "launch", "telemoma_node")
    q = subprocess.run([wrapper, "teleop", "--help"], capture_output=True, text=True, timeout=30)
    assert q.returncode == 0 and "--robot" in q.stdout
