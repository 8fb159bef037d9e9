"""The teleop node as a ROS user sees it (subprocesses against the simulator on the test master):
parameters in force, the rate from `_rate:=` and from roslaunch, remapping, /rosout, the status
topic, /diagnostics, the e-stop/reset services, markers, node names and Ctrl-C while connecting."""

import os
import signal
import subprocess
import threading
import time

import pytest

from conftest import ROOT, wait_for

pytestmark = pytest.mark.ros


class Topic:
    """Every message of a topic with its arrival time (monotonic)."""

    def __init__(self, name, msg_type):
        import rospy

        self.msgs = []
        self.lock = threading.Lock()
        self.sub = rospy.Subscriber(name, msg_type, self._on, queue_size=200)

    def _on(self, m):
        with self.lock:
            self.msgs.append((time.monotonic(), m))

    def since(self, t0):
        with self.lock:
            return [(t, m) for t, m in self.msgs if t >= t0]

    def last(self):
        with self.lock:
            return self.msgs[-1][1] if self.msgs else None

    def close(self):
        self.sub.unregister()


@pytest.fixture
def sim(ros_node, procs):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    p = procs.telemoma("-q", "sim", "--robot", "tiago")
    wait_for(lambda: rospy.has_param("/robot_description"), 60, what="the tiago simulator")
    return p


def status_topic():
    from telemoma.msgs import telemoma_msgs

    return Topic("/telemoma/status", telemoma_msgs().Status)


def measured_rate(topic, seconds=3.0):
    """Status messages per second over `seconds` of header stamps (the publisher's clock)."""
    wait_for(lambda: len(topic.since(0)) > 5, 60, what="status messages")
    t0 = time.monotonic()
    wait_for(lambda: time.monotonic() - t0 > seconds, seconds + 5, what="a measurement window")
    msgs = [m for _, m in topic.since(t0)]
    span = msgs[-1].header.stamp.to_sec() - msgs[0].header.stamp.to_sec()
    return (len(msgs) - 1) / span, msgs[-1]


def test_rate_parameter_from_the_command_line_is_in_force_and_on_the_status_topic(sim, procs):
    import rospy

    status = status_topic()
    procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "_rate:=50")
    try:
        rate, last = measured_rate(status)
        assert last.nominal_rate_hz == 50.0 and last.node == "/telemoma_teleop"
        # 50 Hz in force, not the default 100 (a paced loop never beats it; a busy machine runs below)
        assert 0.0 < rate < 55.0, rate
        assert 0.0 < last.rate_hz < 55.0
        tree = rospy.get_param("/telemoma_teleop/in_force")
        assert tree["rate"] == 50.0 and tree["robot"] == "tiago" and tree["config"] == "scripted"
        assert tree["config_file"].endswith("configs/scripted.yaml")
        assert tree["devices"]["script"]["rate_hz"] == 50 and tree["profile_file"].endswith("robots/tiago.yaml")
        parts = {p.part: p for p in last.parts}
        assert set(parts) == {"left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso", "head"}
        assert parts["base"].owner == "script" and parts["base"].source == "script" and not parts["base"].stale
        assert parts["head"].owner == "" and not last.estopped and last.recording == ""
    finally:
        status.close()


@pytest.mark.skipif(not os.path.exists("/usr/bin/roslaunch"), reason="Debian's roslaunch is not installed")
def test_roslaunch_rate_argument_runs_the_loop_at_that_rate(sim, procs):
    status = status_topic()
    env = {"ROS_PACKAGE_PATH": ROOT}
    procs.start(["roslaunch", "telemoma", "teleop.launch", "robot:=tiago", "config:=scripted", "rate:=50",
                 "args:=-q"], env=env)
    try:
        rate, last = measured_rate(status)
        assert last.nominal_rate_hz == 50.0 and 35.0 < rate < 55.0, rate
    finally:
        status.close()


def test_remapped_base_topic_carries_the_base_commands(sim, procs):
    import rospy
    from geometry_msgs.msg import Twist
    from std_msgs.msg import Empty

    # a controller on /foo_vel: it listens there and publishes something of its own (the graph check
    # does not count listen-only nodes such as rostopic echo)
    state = rospy.Publisher("/foo_controller/state", Empty, queue_size=1)
    foo, key = Topic("/foo_vel", Twist), Topic("/key_vel", Twist)
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "/key_vel:=/foo_vel")
    try:
        wait_for(lambda: any(abs(m.linear.x - 0.1) < 1e-6 for _, m in foo.since(0)), 60,
                 what="the scripted base twist on /foo_vel")
        assert key.since(0) == [], "nothing may reach the unremapped /key_vel"
        assert p.poll() is None
        os.killpg(p.pid, signal.SIGINT)
        out, _ = p.communicate(timeout=30)
        assert "remapping" not in out  # a remapping that is used is not warned about
    finally:
        foo.close()
        key.close()
        state.unregister()


def test_a_remapping_of_an_unused_name_is_warned_about(sim, procs):
    from rosgraph_msgs.msg import Log

    rosout = Topic("/rosout", Log)
    procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "/kye_vel:=/foo_vel")
    try:
        wait_for(lambda: [m for _, m in rosout.since(0) if m.level == Log.WARN and
                          "remapping /kye_vel:=/foo_vel: this node uses no name /kye_vel" in m.msg], 60,
                 what="the unused-remapping warning")
    finally:
        rosout.close()


def test_remapped_topic_without_a_subscriber_is_reported_by_its_resolved_name(sim, procs):
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "/key_vel:=/nobody_listens",
                       "_profile:={interface: {connect_timeout_s: 1.0}}")
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 1
    assert "command topic /nobody_listens" in out and "did not appear" in out


def test_estop_service_stops_the_base_within_0_25_s_latches_and_resets(sim, procs):
    import rospy
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Log
    from std_srvs.srv import Trigger

    odom, rosout, status = Topic("/mobile_base_controller/odom", Odometry), Topic("/rosout", Log), status_topic()
    procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted")
    try:
        wait_for(lambda: (odom.last() is not None and abs(odom.last().twist.twist.linear.x - 0.1) < 1e-3), 60,
                 what="the base moving at the scripted 0.1 m/s")
        rospy.wait_for_service("/telemoma/estop", 30)
        t0 = time.monotonic()
        r = rospy.ServiceProxy("/telemoma/estop", Trigger)()
        assert r.success and "latched" in r.message
        stopped = wait_for(lambda: next((t for t, m in odom.since(t0) if abs(m.twist.twist.linear.x) < 1e-6
                                         and abs(m.twist.twist.angular.z) < 1e-6), None), 5,
                           what="the base at rest")
        print(f"e-stop service call -> odometry at rest: {stopped - t0:.3f} s")
        assert stopped - t0 < 0.25, f"the base stopped {stopped - t0:.3f} s after the e-stop call"
        # latched: the scripted device keeps sending, the base stays at rest
        t1 = time.monotonic()
        wait_for(lambda: time.monotonic() - t1 > 1.0, 5)
        assert all(abs(m.twist.twist.linear.x) < 1e-6 for _, m in odom.since(t1 + 0.05))
        assert status.last().estopped and status.last().estop_source == "service /telemoma/estop"
        assert rospy.ServiceProxy("/telemoma/estop", Trigger)().message.startswith("e-stop was already latched")
        r = rospy.ServiceProxy("/telemoma/reset", Trigger)()
        assert r.success and "released" in r.message
        wait_for(lambda: not status.last().estopped, 10, what="the latch released on /telemoma/status")
        # like a device's reset: the scripted base input never returns to neutral, so the base stays at rest
        t2 = time.monotonic()
        wait_for(lambda: time.monotonic() - t2 > 0.5, 5)
        assert all(abs(m.twist.twist.linear.x) < 1e-6 for _, m in odom.since(t2))
        assert rospy.ServiceProxy("/telemoma/reset", Trigger)().message == "no e-stop latched: nothing to reset"
        # telemoma's own log lines reach /rosout, at their levels, from the teleop node
        def ours(level, text):
            return [m for _, m in rosout.since(0) if m.name == "/telemoma_teleop" and m.level == level
                    and text in m.msg]
        wait_for(lambda: ours(Log.ERROR, "e-stop latched by service /telemoma/estop"), 10, what="the e-stop on /rosout")
        wait_for(lambda: ours(Log.WARN, "e-stop released"), 10, what="the release warning on /rosout")
        assert ours(Log.INFO, "tiago: connected")
    finally:
        for t in (odom, rosout, status):
            t.close()


def test_diagnostics_markers_and_stable_node_name(sim, procs):
    import rosgraph
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    from visualization_msgs.msg import MarkerArray

    diag, markers = Topic("/diagnostics", DiagnosticArray), Topic("/telemoma/ee_targets", MarkerArray)
    if rospy.has_param("/telemoma_teleop"):
        rospy.delete_param("/telemoma_teleop")  # what earlier tests' `_rate:=` left, as rosrun would
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted")
    try:
        wait_for(lambda: any(s.name.startswith("telemoma_teleop: ") for _, a in diag.since(0) for s in a.status), 60,
                 what="teleop diagnostics")
        names = {s.name: s for _, a in diag.since(0) for s in a.status if s.name.startswith("telemoma_teleop")}
        assert {"telemoma_teleop: control loop", "telemoma_teleop: device script",
                "telemoma_teleop: part left_arm", "telemoma_teleop: part base"} <= set(names)
        assert names["telemoma_teleop: part base"].hardware_id == "tiago"
        assert {kv.key for kv in names["telemoma_teleop: part left_arm"].values} >= {"owner", "engaged", "stale",
                                                                                     "clamped"}
        wait_for(lambda: markers.since(0), 30, what="end-effector target markers")
        frames = {m.header.frame_id for _, a in markers.since(0) for m in a.markers}
        assert frames == {"torso_lift_link"}, frames  # Tiago's arm chains start at the torso lift link
        nodes = {n for _, ns in rosgraph.Master("/probe").getSystemState()[0] for n in ns}
        assert "/telemoma_teleop" in nodes
        assert rospy.get_param("/telemoma_teleop/in_force/robot") == "tiago"  # in force while it runs ...
        os.killpg(p.pid, signal.SIGINT)
        p.communicate(timeout=30)
        assert p.returncode == 0 and not rospy.has_param("/telemoma_teleop/in_force")  # ... and removed as it was
    finally:
        diag.close()
        markers.close()


def test_status_is_published_at_10_hz_also_when_the_loop_is_slower(sim, procs):
    status = status_topic()
    procs.telemoma("-q", "teleop", "--robot", "tiago", "--config", "scripted", "--rate", "4")
    try:
        rate, last = measured_rate(status, 3.0)
        assert last.nominal_rate_hz == 4.0 and rate >= 9.0, rate
    finally:
        status.close()


def test_anonymous_teleop_gets_a_unique_name(sim, procs):
    status = status_topic()
    procs.telemoma("-q", "teleop", "--robot", "tiago", "--config", "scripted", "--anonymous")
    try:
        wait_for(lambda: status.last() is not None, 60, what="status")
        assert status.last().node.startswith("/telemoma_teleop_") and status.last().node != "/telemoma_teleop"
    finally:
        status.close()


def test_ctrl_c_while_connecting_stops_at_once(ros_node, procs):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    p = procs.telemoma("teleop", "--robot", "fetch", "--config", "scripted",
                       "_profile:={interface: {connect_timeout_s: 120.0}}")  # no simulator: it waits

    seen = []
    for line in p.stdout:
        seen.append(line)
        if "connecting to fetch" in line:
            break
    time.sleep(0.5)  # well inside the connect wait (120 s)
    os.killpg(p.pid, signal.SIGINT)
    out, _ = p.communicate(timeout=30)  # far below the 120 s connect timeout
    out = "".join(seen) + out
    assert p.returncode == 130, out[-2000:]
    assert "interrupted while connecting" in out


def test_teleop_against_another_robots_description_names_that_robot(ros_node):
    import rospy

    with open(os.path.join(ROOT, "urdf", "hsrb.urdf")) as f:
        rospy.set_param("/robot_description", f.read())
    try:
        p = subprocess.run([os.path.join(os.path.dirname(__import__("sys").executable), "telemoma"), "teleop",
                            "--robot", "tiago", "--config", "scripted"], capture_output=True, text=True, timeout=60)
    finally:
        rospy.delete_param("/robot_description")
    assert p.returncode == 1
    assert "/robot_description describes a hsr (URDF robot name 'hsrb'), not a tiago" in p.stderr


def test_sim_list_needs_no_master_and_leaves_a_running_simulator_alone(sim, procs):
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")
    p = subprocess.run([os.path.join(os.path.dirname(__import__("sys").executable), "telemoma"), "sim", "--robot",
                        "tiago", "--list"], capture_output=True, text=True, timeout=60, env=env)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert "sub /key_vel geometry_msgs/Twist" in p.stdout and len(lines) == len(set(lines))  # printed once
    time.sleep(0.5)
    assert sim.poll() is None, "the running simulator must survive"


@pytest.mark.parametrize("robot", ["tiago", "hsr", "fetch"])
def test_sim_list_equals_what_a_started_simulator_exposes(ros_node, procs, robot, tmp_path):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    listed = subprocess.run([os.path.join(os.path.dirname(__import__("sys").executable), "telemoma"), "sim",
                             "--robot", robot, "--camera", "--list"], capture_output=True, text=True, timeout=60)
    want = listed.stdout.splitlines()
    log = tmp_path / "sim.log"

    def logged():
        text = log.read_text() if log.exists() else ""
        if "exposes:" not in text:
            return None
        block = []
        for line in text.split("exposes:", 1)[1].splitlines()[1:]:
            if not line.startswith("  "):
                break
            block.append(line.strip())
        return block if len(block) >= len(want) else None

    with open(log, "w") as out:
        p = procs.telemoma("sim", "--robot", robot, "--camera", stdout=out)
        exposed = wait_for(logged, 90, what="the simulator's list of what it exposes")
    assert p.poll() is None  # procs stops it
    assert exposed == want
