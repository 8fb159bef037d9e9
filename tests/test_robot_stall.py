"""A subscriber that stops reading never stalls the control loop (issue 10, point 2): with the default
`publish: nonblocking`, a separate process connects to the left arm's command topic, reads the
handshake and nothing more; over 60 s the loop keeps ticking, the simulator's own subscription keeps
getting commands (the arm keeps moving), and the operator is told with a warning."""

import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from conftest import ROOT

pytestmark = pytest.mark.ros

TOPIC = "/arm_left_controller/safe_command"
STALL_S = 60.0
RATE_HZ = 100.0


class _Capture(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@pytest.fixture
def tiago(ros_node, procs):
    import rospy

    from telemoma.robots import create_robot, load_profile

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    procs.telemoma("-q", "sim", "--robot", "tiago", stdout=subprocess.DEVNULL)
    profile = load_profile("tiago")
    robot = create_robot(profile, connect_timeout_s=30.0)
    robot.start()
    yield robot, profile
    robot.stop()


def test_a_subscriber_that_stops_reading_does_not_stall_the_loop(tiago, procs):
    from trajectory_msgs.msg import JointTrajectory

    from telemoma.channel.consolidate import Channel
    from telemoma.channel.loop import ControlLoop
    from telemoma.channel.schema import ArmCommand
    from telemoma.robots.readers import JointStateReader

    robot, profile = tiago
    assert robot.opt["publish"] == "nonblocking"  # the default
    capture = _Capture()
    logging.getLogger("telemoma.robot.publish").addHandler(capture)
    channel = Channel(profile, None, RATE_HZ)
    ticks = []

    def on_tick(_action):
        ticks.append(time.monotonic())
        k = len(ticks)
        w = 2 * math.pi * 0.25  # a 3 cm circle at 0.25 Hz with the left arm
        v = 0.03 * w * np.array([-math.sin(w * k / RATE_HZ), 0.0, math.cos(w * k / RATE_HZ)])
        channel.submit(ArmCommand(side="left", source="t", delta=np.concatenate([v / RATE_HZ, np.zeros(3)]),
                                  engaged=True))

    loop = ControlLoop(channel, robot, RATE_HZ, on_tick=on_tick, keep_stats=False)
    stop = threading.Event()
    thread = threading.Thread(target=loop.run, kwargs={"stop": stop}, daemon=True)
    thread.start()
    stalled = procs.start([sys.executable, os.path.join(ROOT, "tests", "data", "stalled_subscriber.py"), TOPIC,
                           JointTrajectory._type, JointTrajectory._md5sum])
    state = JointStateReader("/joint_states")
    names = tuple(f"arm_left_{i}_joint" for i in range(1, 8))
    port = robot.arms["left"].outputs[0][0]._pub
    try:
        line = stalled.stdout.readline()
        assert line.startswith("connected 1"), line
        n0, t0 = len(ticks), time.monotonic()
        samples = []
        while time.monotonic() - t0 < STALL_S:
            samples.append(state.positions(names))
            time.sleep(1.0)
        n1, t1 = len(ticks), time.monotonic()
    finally:
        stop.set()
        thread.join(5.0)
        os.killpg(stalled.pid, signal.SIGKILL)
        stalled.wait(10)
        state.close()
        logging.getLogger("telemoma.robot.publish").removeHandler(capture)
    # The loop kept ticking throughout: a blocking send would freeze it for good once the
    # subscriber's buffers are full (seconds in), so the bounds are wide: at least half the nominal
    # rate over the stall, and no gap longer than 2 s between ticks ...
    during = np.array([t for t in ticks if t0 <= t <= t1] + [t1])
    assert n1 - n0 >= 0.5 * RATE_HZ * (t1 - t0), (n1 - n0, t1 - t0)
    assert np.diff(during).max() < 2.0, np.diff(during).max()
    # ... the simulator's own connection kept getting commands: the arm moved during the last 20 s ...
    late = [q for q in samples[-20:] if q is not None]
    assert len(late) >= 2 and np.abs(np.array(late) - late[0]).max() > 1e-3
    assert not thread.is_alive(), "the loop did not stop: it is blocked"
    # ... and the operator was told, once per stall (not once per skipped message).
    told = [m for m in capture.messages if TOPIC in m and "has not read" in m]
    assert len(told) == 1, capture.messages
    assert port.skipped > RATE_HZ  # many messages were skipped, none waited on
