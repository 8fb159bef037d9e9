"""Launch files forward rate/profile/launch_prefix/rviz without overriding what was not asked for;
launch/telemoma.rviz parses, names only topics the system publishes, and Debian's RViz loads it
headless under Xvfb; the operator status line in a terminal, in a log, and off with --quiet."""

import os
import pty
import select
import shutil
import subprocess
import sys
import time

import pytest
import yaml

from conftest import ROOT, wait_for

TELEMOMA = os.path.join(os.path.dirname(sys.executable), "telemoma")
RVIZ_CONFIG = os.path.join(ROOT, "launch", "telemoma.rviz")
needs_roslaunch = pytest.mark.skipif(not os.path.exists("/usr/bin/roslaunch"), reason="Debian's roslaunch is absent")


def roslaunch(*args):
    env = dict(os.environ, ROS_PACKAGE_PATH=ROOT)
    p = subprocess.run(["roslaunch", *args], capture_output=True, text=True, timeout=90, env=env)
    assert p.returncode == 0, p.stderr
    return p.stdout


def params(*args):
    out = {}
    for line in roslaunch("--dump-params", *args).splitlines():
        if line.startswith("/telemoma_teleop/"):
            k, _, v = line.partition(": ")
            out[k[len("/telemoma_teleop/"):]] = yaml.safe_load(v)
    return out


@needs_roslaunch
def test_teleop_launch_sets_only_the_parameters_asked_for():
    assert params("telemoma", "teleop.launch", "robot:=hsr", "config:=scripted") == {"robot": "hsr",
                                                                                     "config": "scripted"}
    assert params("telemoma", "teleop.launch", "config:=scripted", "rate:=50", "profile:=my_tiago") == {
        "robot": "tiago", "config": "scripted", "rate": 50.0, "profile": "my_tiago"}
    assert params("telemoma", "demo.launch", "rate:=30")["rate"] == 30.0
    assert "rate" not in params("telemoma", "demo.launch")  # the config's rate_hz stays in force


@needs_roslaunch
def test_launch_prefix_and_rviz_are_forwarded():
    args = roslaunch("--args", "/telemoma_teleop", "telemoma", "teleop.launch", "launch_prefix:=xterm -e")
    assert "xterm -e " in args and args.strip().endswith("launch/telemoma_node teleop __name:=telemoma_teleop")
    plain = roslaunch("--args", "/telemoma_teleop", "telemoma", "teleop.launch")
    assert "xterm" not in plain and "--rate" not in plain
    assert "/telemoma_rviz" not in roslaunch("--nodes", "telemoma", "demo.launch")
    nodes = roslaunch("--nodes", "telemoma", "demo.launch", "rviz:=true", "robot:=fetch")
    assert {"/telemoma_sim", "/telemoma_teleop", "/telemoma_rviz"} <= set(nodes.split())
    rviz = roslaunch("--args", "/telemoma_rviz", "telemoma", "demo.launch", "rviz:=true", "robot:=fetch")
    assert f"-d {RVIZ_CONFIG}" in rviz
    sim = roslaunch("--args", "/telemoma_sim", "telemoma", "demo.launch", "rviz:=true")
    assert "--camera" in sim  # RViz shows the head camera: the simulator publishes one


def rviz_topics():
    with open(RVIZ_CONFIG) as f:
        cfg = yaml.safe_load(f)
    displays = cfg["Visualization Manager"]["Displays"]
    topics = {d["Class"]: d.get("Marker Topic") or d.get("Image Topic") for d in displays}
    return cfg, displays, topics


def test_rviz_config_parses_and_shows_model_tf_targets_and_camera():
    cfg, displays, topics = rviz_topics()
    classes = {d["Class"] for d in displays}
    assert {"rviz/RobotModel", "rviz/TF", "rviz/MarkerArray", "rviz/Image"} <= classes
    assert next(d for d in displays if d["Class"] == "rviz/RobotModel")["Robot Description"] == "robot_description"
    assert topics["rviz/MarkerArray"] == "/telemoma/ee_targets"
    assert topics["rviz/Image"] == "/telemoma/rviz/camera"  # remapped per robot by launch/rviz.launch
    assert cfg["Visualization Manager"]["Global Options"]["Fixed Frame"] == "odom"


@pytest.mark.ros
def test_rviz_config_names_only_topics_the_system_publishes(ros_node, procs):
    """With the simulator (camera on) and teleop running, every topic RViz subscribes to is published."""
    import rosgraph
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    procs.telemoma("-q", "sim", "--robot", "tiago", "--camera")
    wait_for(lambda: rospy.has_param("/robot_description"), 60, what="the simulator")
    procs.telemoma("-q", "teleop", "--robot", "tiago", "--config", "scripted")
    camera = "/xtion/rgb/image_raw"  # rviz.launch's remapping for tiago
    _, _, topics = rviz_topics()
    wanted = {topics["rviz/MarkerArray"], camera, "/tf", "/tf_static"}

    def published():
        pubs = {t for t, _ in rosgraph.Master("/probe").getSystemState()[0]}
        return wanted <= pubs

    wait_for(published, 60, what=f"publishers of {sorted(wanted)}")
    assert rospy.get_param("/robot_description").lstrip().startswith("<")


@pytest.mark.ros
@pytest.mark.skipif(shutil.which("rviz") is None or shutil.which("xvfb-run") is None,
                    reason="Debian's rviz/xvfb are not installed (scripts/setup.sh installs them)")
def test_rviz_loads_the_config_headless(ros_node, procs):
    import rosgraph

    procs.start(["xvfb-run", "-a", "rviz", "-d", RVIZ_CONFIG, "__name:=telemoma_rviz_test",
                 "/telemoma/rviz/camera:=/xtion/rgb/image_raw"])

    def subscribed():
        subs = rosgraph.Master("/probe").getSystemState()[1]
        mine = {t for t, nodes in subs if "/telemoma_rviz_test" in nodes}
        return {"/telemoma/ee_targets", "/xtion/rgb/image_raw", "/tf"} <= mine

    wait_for(subscribed, 180, what="RViz subscribed to the config's topics")


def _pty_run(args, seconds):
    """Run a command with its stderr on a pseudo-terminal; return what it wrote there."""
    master, slave = pty.openpty()
    p = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave, close_fds=True)
    os.close(slave)
    out = b""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        r, _, _ = select.select([master], [], [], 0.2)
        if r:
            try:
                chunk = os.read(master, 65536)
            except OSError:
                break
            if not chunk:
                break
            out += chunk
        elif p.poll() is not None:
            break
    p.wait(30)
    os.close(master)
    return p.returncode, out.decode("utf-8", "replace")


def test_status_line_in_a_terminal_is_redrawn_in_place():
    rc, out = _pty_run([TELEMOMA, "teleop", "--robot", "tiago", "--config", "scripted", "--dry-run",
                        "--duration", "2"], 90)
    assert rc == 0, out[-2000:]
    assert "\r\x1b[K" in out and "Hz | L-arm script:ENGAGED" in out and "| e-stop off |" in out


def test_quiet_turns_the_status_line_off():
    rc, out = _pty_run([TELEMOMA, "teleop", "-q", "--robot", "tiago", "--config", "scripted", "--dry-run",
                        "--duration", "1.5"], 90)
    assert rc == 0 and "Hz | " not in out


def test_status_line_goes_to_the_log_under_roslaunch(tmp_path):
    # roslaunch appends __log:=...: the line is logged (every 10 s) instead of drawn
    p = subprocess.run([TELEMOMA, "teleop", "--robot", "tiago", "--config", "scripted", "--dry-run",
                        "--duration", "10.5", f"__log:={tmp_path}/teleop.log"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert "\x1b[K" not in p.stderr
    assert "telemoma.teleop: status:" in p.stderr and "L-arm script:ENGAGED" in p.stderr
