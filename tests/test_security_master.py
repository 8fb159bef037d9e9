"""A lost ROS master is noticed within 2 s and reported (the teleop node keeps running), and its
return is reported too; the start-up graph check does not take a monitor node for the controller."""

import logging
import os
import signal
import subprocess
import sys
import threading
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


def test_teleop_reports_a_lost_master_within_2_s_and_keeps_commanding(tmp_path):
    """A real teleop node (scripted device, Tiago simulator) on a private roscore: the master is killed;
    teleop says so within 2 s, keeps running, and the simulator keeps getting commands peer-to-peer."""
    port = free_port()
    core = _roscore(port, str(tmp_path))
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOME=str(tmp_path), ROS_IP="127.0.0.1",
               PYTHONUNBUFFERED="1")
    bin_dir = os.path.dirname(sys.executable)
    sim = subprocess.Popen([os.path.join(bin_dir, "telemoma"), "-q", "sim", "--robot", "tiago"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    teleop = subprocess.Popen([os.path.join(bin_dir, "telemoma"), "teleop", "--robot", "tiago", "--config",
                               "scripted", "--duration", "40"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, start_new_session=True)
    lines: list = []

    def reader() -> None:
        assert teleop.stdout is not None
        for line in teleop.stdout:
            lines.append((time.monotonic(), line))

    th = threading.Thread(target=reader, daemon=True)
    th.start()
    watcher = None
    try:
        wait_for(lambda: any("drives" in ln for _, ln in lines), 60, what="teleop to start driving")
        # an independent observer of the simulator, started before the master goes away
        code = ("import rospy, sys\nfrom sensor_msgs.msg import JointState\n"
                "rospy.init_node('sec_observer', anonymous=True)\n"
                "rospy.Subscriber('/joint_states', JointState, lambda m: print(repr(m.position[list(m.name)"
                ".index('torso_lift_joint')]), flush=True))\nrospy.spin()\n")
        watcher = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                                   stderr=subprocess.DEVNULL, text=True, start_new_session=True)
        assert watcher.stdout is not None
        first = float(watcher.stdout.readline())
        t_kill = time.monotonic()
        for pid in _children(core.pid):
            os.kill(pid, signal.SIGKILL)  # the rosmaster (and rosout)
        wait_for(lambda: any("lost the ROS master" in ln for _, ln in lines), 10, interval=0.01,
                 what="teleop to report the lost master")
        t_report = next(t for t, ln in lines if "lost the ROS master" in ln)
        assert t_report - t_kill < 2.0 + 0.5, t_report - t_kill  # (0.5 s: a loaded machine's margin)
        time.sleep(2.0)
        assert teleop.poll() is None  # still running: the robot side is unchanged
        later = [float(watcher.stdout.readline()) for _ in range(5)][-1]
        assert later != first  # the torso keeps following the scripted command without a master
    finally:
        for p in (watcher, teleop, sim):
            if p is not None and p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait(5)
        if core.poll() is None:
            _kill(core)
