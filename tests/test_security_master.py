"""A lost ROS master is noticed within 2 s and reported (the teleop node keeps running), and its
return is reported too; the start-up graph check does not take a monitor node for the controller."""

import logging
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import _master_up, free_port, wait_for
from telemoma.masterwatch import MasterWatch


def _roscore(port: int, home: str) -> subprocess.Popen:
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOME=home, ROS_IP="127.0.0.1")
    p = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    wait_for(lambda: _master_up(f"http://127.0.0.1:{port}"), 30, what="roscore")
    return p


def _children(pid: int) -> list:
    out = subprocess.run(["ps", "--ppid", str(pid), "-o", "pid="], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def _kill(p: subprocess.Popen) -> None:
    """roscore and the rosmaster and rosout it started (roslaunch puts them in their own sessions)."""
    for pid in _children(p.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    p.wait(10)


def test_a_lost_master_is_reported_within_2_s_and_its_return_too(tmp_path, caplog):
    port = free_port()
    core = _roscore(port, str(tmp_path))
    watch = MasterWatch(f"http://127.0.0.1:{port}").start()
    try:
        with caplog.at_level(logging.WARNING, logger="telemoma.master"):
            time.sleep(0.6)
            assert watch.alive and "lost" not in caplog.text
            _kill(core)
            t0 = time.monotonic()
            wait_for(lambda: "lost the ROS master" in caplog.text, 5, interval=0.01, what="the report")
            assert time.monotonic() - t0 < 2.0 + 0.5  # (0.5 s: a loaded machine's scheduling margin)
            assert not watch.alive and watch.lost_count == 1
            core = _roscore(port, str(tmp_path))
            wait_for(lambda: "is back" in caplog.text, 10, what="the master's return")
    finally:
        watch.stop()
        if core.poll() is None:
            _kill(core)


def test_an_unreachable_master_host_is_noticed_without_hanging():
    watch = MasterWatch("http://192.0.2.1:11311", period_s=0.1)  # TEST-NET: nothing answers
    watch.alive = True
    watch.start()
    try:
        wait_for(lambda: not watch.alive, 3, what="the unreachable master to be noticed")
    finally:
        t0 = time.monotonic()
        watch.stop()
        assert time.monotonic() - t0 < 3.0


@pytest.mark.usefixtures("ros_node")
def test_a_monitor_subscriber_is_not_the_controller():
    """A node that only listens on a command topic (a monitor, `rostopic echo`, `rosbag record`: it
    publishes nothing but /rosout) does not satisfy the graph check."""
    from telemoma.robots.ros_io import Requirement, missing

    topic = "/sec_test_controller/safe_command"
    code = ("import rospy\nfrom trajectory_msgs.msg import JointTrajectory\n"
            "rospy.init_node('sec_monitor', anonymous=True)\n"
            f"rospy.Subscriber({topic!r}, JointTrajectory, lambda m: None)\nrospy.spin()\n")
    echo = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        import rosgraph

        def subscribed() -> bool:
            _, subs, _ = rosgraph.Master("/probe").getSystemState()
            return any(t == topic for t, _ in subs)

        wait_for(subscribed, 20, what="rostopic echo to subscribe")
        assert missing([Requirement("command", topic)]) == [Requirement("command", topic)]
    finally:
        os.killpg(echo.pid, signal.SIGINT)
        echo.wait(10)
