"""The remote channel on loopback: `telemoma sim` and `telemoma remote serve` are child processes,
the operator's link runs in the test process; the base is watched at the simulator's odometry."""

import os
import re
import signal
import stat
import time

import numpy as np
import pytest

from conftest import Processes, wait_for
from remote_rig import Driver, Odometry, RobotSide, start_sim


@pytest.fixture(scope="module")
def rig(ros_node, tmp_path_factory):
    procs = Processes()
    tmp = str(tmp_path_factory.mktemp("remote"))
    try:
        start_sim(procs)
        side = RobotSide(procs, tmp)
        odom = Odometry()
        wait_for(lambda: odom.samples, 20, what="odometry from the simulator")
        yield side, odom
        odom.close()
    finally:
        procs.stop_all()


def drive_until_moving(link, odom, vx=0.2):
    d = Driver(link, base=[vx, 0.0, 0.0])
    wait_for(lambda: odom.vx() > 0.5 * vx, 15, what="the base to move")
    return d


def test_token_file_is_private_and_printed_once(rig):
    side, _ = rig
    token = open(side.token_path).read().strip()
    assert stat.S_IMODE(os.stat(side.token_path).st_mode) == 0o600
    text = side.text()
    assert text.count(token) == 1, "the token is printed once and never logged"
    assert "shown once" in text


def test_operator_drives_the_base_and_silence_stops_it(rig):
    side, odom = rig
    link = side.link("alice")
    d = drive_until_moving(link, odom)
    try:
        wait_for(lambda: len(link.rtts) > 50, 10, what="acks")
        d.paused.set()  # no command any more, the link stays up
        t_cut = d.last_sent
        wait_for(lambda: odom.stopped_since(t_cut) is not None and time.monotonic() - t_cut > 0.6, 5,
                 what="the base to stop")
        stop_s = odom.stopped_since(t_cut)
        print(f"silence -> base at rest at the odometry: {stop_s * 1e3:.0f} ms")
        # staleness timeout (0.15 s) + the sim's odometry period and controller ticks, with slack for a busy CI
        assert stop_s < 0.6
        assert link.connected
    finally:
        d.stop()
        link.stop()
    wait_for(lambda: "operator alice (127.0.0.1:" in side.text(), 5, what="the connect logged with the peer")


def test_closed_link_stops_the_base_at_once_and_is_logged(rig):
    side, odom = rig
    link = side.link("bob")
    d = drive_until_moving(link, odom)
    d.stop()
    t_cut = time.monotonic()
    link.stop()  # the connection closes
    wait_for(lambda: odom.stopped_since(t_cut) is not None and time.monotonic() - t_cut > 0.6, 5,
             what="the base to stop")
    print(f"closed link -> base at rest: {odom.stopped_since(t_cut) * 1e3:.0f} ms")
    assert odom.stopped_since(t_cut) < 0.6
    wait_for(lambda: re.search(r"controlling operator bob \(127\.0\.0\.1:\d+\) signed off", side.text()), 5,
             what="the sign-off logged")


def test_second_operator_waits_and_gets_control_only_when_released(rig):
    side, odom = rig
    a = side.link("carol")
    b = side.link("dave")
    try:
        assert a.role == "controller"
        assert b.role == "waiting"
        db = Driver(b, base=[0.3, 0.0, 0.0])  # the waiting operator's commands must not move the robot
        time.sleep(0.5)
        assert abs(odom.vx()) < 1e-3
        wait_for(lambda: "operator dave (127.0.0.1:" in side.text() and "waits" in side.text(), 5,
                 what="the waiting operator logged")
        a.send_control("release")
        wait_for(lambda: b.role == "controller", 5, what="control to pass")
        wait_for(lambda: odom.vx() > 0.15, 10, what="the new controller to drive")
        assert "take-over (released): control passes from carol" in side.text()
        db.stop()
    finally:
        a.stop()
        b.stop()


def test_the_robot_operator_approves_a_take_over_by_ros_service(rig):
    import rospy
    from std_srvs.srv import Trigger

    side, _ = rig
    rospy.wait_for_service("/telemoma/remote/approve", 20)
    approve = rospy.ServiceProxy("/telemoma/remote/approve", Trigger)
    status = rospy.ServiceProxy("/telemoma/remote/status", Trigger)
    a = side.link("erin")
    try:
        wait_for(lambda: a.role == "controller", 10, what="the first operator in control")
        r = approve()
        assert not r.success and "no operator is waiting" in r.message  # refused, nothing changes
        assert a.role == "controller"
        b = side.link("frank")
        try:
            wait_for(lambda: b.role == "waiting", 10, what="the second operator waiting")
            assert "waiting: frank" in status().message
            r = approve()
            assert r.success and "control passed to frank" in r.message, r.message
            wait_for(lambda: b.role == "controller" and a.role == "waiting", 10, what="the approved take-over")
            wait_for(lambda: "approve from ROS service caller" in side.text(), 5, what="the call logged")
            assert "take-over (approved): control passes from erin" in side.text()
            refuse = rospy.ServiceProxy("/telemoma/remote/refuse", Trigger)
            r = refuse()
            assert not r.success and "no take-over request" in r.message  # erin released: she has not asked
            a.send_control("take")
            wait_for(lambda: a.request == "pending", 5, what="erin's take-over request")
            assert "erin" in status().message and "asks for control" in status().message
            r = refuse()
            assert r.success and "request of erin" in r.message and "frank" in r.message, r.message
            wait_for(lambda: a.request == "refused", 5, what="erin told")
            assert b.role == "controller" and a.role == "waiting"
            wait_for(lambda: "refuse from ROS service caller" in side.text(), 5, what="the refusal logged")
        finally:
            b.stop()
    finally:
        a.stop()


def test_arms_resume_only_after_reengage_when_the_server_comes_back(rig):
    side, odom = rig
    link = side.link("erin")
    d = Driver(link, engaged=True, delta=[0.0005, 0, 0, 0, 0, 0])
    try:
        # a new controller must release first: engaged commands are held
        wait_for(lambda: link.parts.get("left_arm", {}).get("reengage"), 5, what="re-engage request")
        assert not link.parts["left_arm"]["engaged"]
        d.engaged = False
        wait_for(lambda: not link.parts.get("left_arm", {}).get("reengage", True), 5, what="release seen")
        d.engaged = True
        wait_for(lambda: link.parts.get("left_arm", {}).get("engaged"), 5, what="the arm engaged")
        connects = link.connects
        side.stop()  # the robot side goes away and comes back on the same port
        wait_for(lambda: not link.connected, 5, what="the link to drop")
        side.start()
        wait_for(lambda: link.connects > connects and link.parts, 30, what="the reconnect")
        print(f"reconnect after the server came back: {link.reconnect_s[-1]:.2f} s (from the drop)")
        time.sleep(0.3)
        assert link.parts["left_arm"]["reengage"] and not link.parts["left_arm"]["engaged"]
        d.engaged = False
        wait_for(lambda: not link.parts.get("left_arm", {}).get("reengage", True), 5, what="release seen")
        d.engaged = True
        wait_for(lambda: link.parts.get("left_arm", {}).get("engaged"), 5, what="the arm engaged again")
    finally:
        d.stop()
        link.stop()


def test_estop_latches_until_reset(rig):
    side, odom = rig
    link = side.link("frank")
    d = drive_until_moving(link, odom)
    try:
        t0 = time.monotonic()
        link.send_control("estop")
        wait_for(lambda: odom.stopped_since(t0) is not None and time.monotonic() - t0 > 0.5, 5, what="stop")
        print(f"e-stop -> base at rest: {odom.stopped_since(t0) * 1e3:.0f} ms")
        wait_for(lambda: link.robot_estopped, 5, what="the robot to report the latch")
        time.sleep(0.3)
        assert abs(odom.vx()) < 1e-3, "still commanding 0.2 m/s: the latch holds"
        link.send_control("reset")
        time.sleep(0.5)
        assert abs(odom.vx()) < 1e-3, "after a reset the base waits for a neutral (zero) command"
        d.base = np.zeros(3)
        time.sleep(0.3)
        d.base = np.array([0.2, 0.0, 0.0])
        wait_for(lambda: odom.vx() > 0.1, 10, what="motion after the reset and a neutral command")
    finally:
        d.stop()
        link.stop()


def test_camera_frames_come_back_with_their_capture_time(rig):
    side, _ = rig
    link = side.link("gina", video=[{"camera": "*", "width": 160, "height": 120, "fps": 5, "quality": 60}])
    try:
        assert link.cameras == ["head"]
        wait_for(lambda: len(link.frame_ages) >= 3, 20, what="camera frames")
        f = link.frames["head"]
        assert (f.header["w"], f.header["h"]) == (160, 120)
        assert f.jpeg[:2] == b"\xff\xd8"
        assert 0.0 <= f.age_s < 2.0
        link.send_control("video", camera="head", width=320, height=240, fps=5, quality=80)
        wait_for(lambda: link.frames["head"].header["w"] == 320, 10, what="the new resolution")
    finally:
        link.stop()


def test_killed_operator_process_stops_the_base(rig, procs, tmp_path):
    """The operator side as its own process (`telemoma teleop --remote`), killed with SIGKILL."""
    side, odom = rig
    env = {"XDG_CONFIG_HOME": str(tmp_path)}
    p = procs.telemoma("teleop", "--remote", side.url, "--config", "scripted", "--token-file", side.token_path,
                       "--console", "off", "--operator", "henry", env=env)
    try:
        wait_for(lambda: odom.vx() > 0.05, 30, what="the scripted base twist through the remote link")
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGKILL)
        wait_for(lambda: odom.stopped_since(t0) is not None and time.monotonic() - t0 > 0.6, 5, what="stop")
        print(f"operator process killed -> base at rest: {odom.stopped_since(t0) * 1e3:.0f} ms")
        assert odom.stopped_since(t0) < 0.6
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
