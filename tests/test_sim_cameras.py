"""`telemoma sim --camera` publishes its cameras from a child process (sim/camera_proc.py): another
node and process than the controllers, the same topics, a view that turns with the base, scheduled
SCHED_BATCH by default, and gone with the simulator however that ends."""

import os
import signal
import subprocess
import time
import xmlrpc.client

import pytest

from conftest import wait_for
from test_sim_support import Latest

HEAD = "/hsrb/head_rgbd_sensor/rgb/image_rect_color/compressed"
DEPTH = "/hsrb/head_rgbd_sensor/depth_registered/image_rect_raw/compressedDepth"
HAND = "/hsrb/hand_camera/image_raw/compressed"
RAW = "/hsrb/head_rgbd_sensor/rgb/image_raw"  # the synthetic head camera (sim/camera.py)


def _publishers(topic: str):
    master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
    _, _, (pubs, _, _) = master.getSystemState("/telemoma_tests")
    return next((nodes for t, nodes in pubs if t == topic), [])


def _pid(node: str) -> int:
    master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
    code, _, uri = master.lookupNode("/telemoma_tests", node)
    assert code == 1, f"{node} is not registered"
    return int(xmlrpc.client.ServerProxy(uri).getPid("/telemoma_tests")[2])


def _start(procs, tmp_path, *extra):
    log = open(tmp_path / "sim.log", "w")  # noqa: SIM115 (the child writes to it)
    p = procs.telemoma("sim", "--robot", "hsr", "--camera", "--name", "cam_sim", *extra, stdout=log, stderr=log)

    def ready():
        assert p.poll() is None, (tmp_path / "sim.log").read_text()
        return "ready at" in (tmp_path / "sim.log").read_text()

    wait_for(ready, 60, what="the simulator to say ready")
    return p


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"  # a zombie has exited
    except FileNotFoundError:
        return True


def test_cameras_are_their_own_node_and_process_and_the_view_turns_with_the_base(ros_node, procs, tmp_path):
    import rospy
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import CompressedImage, Image

    p = _start(procs, tmp_path)
    # the sim says ready once the camera node has advertised: its topics are there already
    for topic in (HEAD, DEPTH, HAND, RAW):
        assert _publishers(topic) == ["/cam_sim_cameras"], topic
    sim_pid, cam_pid = _pid("/cam_sim"), _pid("/cam_sim_cameras")
    assert sim_pid == p.pid and cam_pid != sim_pid
    with open(f"/proc/{cam_pid}/stat", encoding="ascii") as f:
        assert int(f.read().rsplit(")", 1)[1].split()[1]) == sim_pid  # a child of the simulator
    assert os.sched_getscheduler(cam_pid) == os.SCHED_BATCH
    assert os.sched_getscheduler(sim_pid) == os.SCHED_OTHER  # the simulator itself: normal unless --sched batch
    head, depth, raw = Latest(HEAD, CompressedImage), Latest(DEPTH, CompressedImage), Latest(RAW, Image)
    try:
        first = head.wait(10)
        assert first.data[:2] == b"\xff\xd8" and first.header.frame_id == "head_rgbd_sensor_link"
        assert depth.wait(10).format == "16UC1; compressedDepth png" and raw.wait(10).encoding == "rgb8"
        assert head.fresh(5).data == first.data  # a robot standing still sees the same picture
        pub = rospy.Publisher("/hsrb/command_velocity", Twist, queue_size=1)
        tw = Twist()
        tw.angular.z = 0.5
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            pub.publish(tw)
            if head.fresh(5).data != first.data:
                break
        else:
            pytest.fail("the head camera's picture did not change while the base turned")
        pub.unregister()
    finally:
        for x in (head, depth, raw):
            x.close()
    os.kill(p.pid, signal.SIGINT)  # a normal stop takes the camera process along
    p.wait(30)
    wait_for(lambda: _gone(cam_pid), 30, what="the camera process to exit with the simulator")


def test_a_killed_simulator_leaves_no_camera_process_and_the_scheduling_classes_are_chosen(ros_node, procs,
                                                                                          tmp_path):
    p = _start(procs, tmp_path, "--sched", "batch", "--camera-sched", "normal")
    cam_pid = _pid("/cam_sim_cameras")
    assert os.sched_getscheduler(cam_pid) == os.SCHED_OTHER
    tasks = os.listdir(f"/proc/{p.pid}/task")  # every thread of the simulator, started after the choice
    assert len(tasks) > 3 and {os.sched_getscheduler(int(t)) for t in tasks} == {os.SCHED_BATCH}
    os.kill(p.pid, signal.SIGKILL)  # the simulator alone: its camera child sees its stdin close
    p.wait(10)
    wait_for(lambda: _gone(cam_pid), 30, what="the camera process to exit after the simulator was killed")


def test_a_dead_camera_process_is_reported_and_the_simulator_goes_on(ros_node, procs, tmp_path):
    import rospy
    from sensor_msgs.msg import JointState

    p = _start(procs, tmp_path)
    os.kill(_pid("/cam_sim_cameras"), signal.SIGKILL)
    wait_for(lambda: "the camera process exited" in (tmp_path / "sim.log").read_text(), 30,
             what="the simulator to report its camera process gone")
    assert p.poll() is None
    rospy.wait_for_message("/hsrb/joint_states", JointState, timeout=10)  # the controllers still publish


def test_sim_help_names_the_camera_process():
    from conftest import VENV_BIN

    r = subprocess.run([os.path.join(VENV_BIN, "telemoma"), "sim", "--help"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and "--camera-sched" in r.stdout and "--sched" in r.stdout and "child process" in r.stdout
