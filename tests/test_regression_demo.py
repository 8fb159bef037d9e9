"""Bag-based regression: the recorded VR session replayed through the VR parser, the channel and the
Tiago++ interface into the simulator reproduces the recorded controller commands
(tests/data/demo_commands_tiago.bag, made by tests/data/make_demo_commands.py)."""

import importlib.util
import os
import signal
import subprocess

import numpy as np
import pytest

from conftest import ROOT, VENV_BIN

pytestmark = pytest.mark.ros

DATA = os.path.join(ROOT, "tests", "data")
REFERENCE = os.path.join(DATA, "demo_commands_tiago.bag")


def _maker():
    spec = importlib.util.spec_from_file_location("make_demo_commands", os.path.join(DATA, "make_demo_commands.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _values(msg):
    if hasattr(msg, "points"):
        return np.asarray(msg.points[0].positions, dtype=float)
    return np.array([msg.linear.x, msg.linear.y, msg.angular.z])


def _series(items):
    t = np.array([i[0] for i in items])
    v = np.array([_values(i[1]) for i in items])
    return t, v


def _held(t, v, at):
    """The command in force at each time of `at` (zero-order hold; before the first: the first)."""
    idx = np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 1)
    return v[idx]


@pytest.fixture
def tiago_sim(ros_node):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    proc = subprocess.Popen([os.path.join(VENV_BIN, "telemoma"), "-q", "sim", "--robot", "tiago"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    yield proc
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)


def test_replayed_session_reproduces_the_recorded_commands(tiago_sim):
    from telemoma.bags import read_typed  # a bag is data: installed, md5-checked types only

    maker = _maker()
    ref = {t: [] for t in maker.TOPICS}
    for topic, msg, stamp in read_typed(REFERENCE, maker.TOPICS):
        ref[topic].append((stamp - maker.T0, msg))
    new = maker.record("tiago")
    for topic in maker.TOPICS:
        assert ref[topic], f"reference has no {topic}"
        assert new[topic], f"the replay sent nothing on {topic}"
        # Same amount of commanding (tick phase and thread timing shift a few messages).
        n_ref, n_new = len(ref[topic]), len(new[topic])
        assert abs(n_new - n_ref) <= max(10, 0.15 * n_ref), (topic, n_ref, n_new)
        tr, vr = _series(ref[topic])
        tn, vn = _series(new[topic])
        # Compare the command in force over the session, on a 20 ms grid.
        grid = np.arange(max(tr[0], tn[0]), min(tr[-1], tn[-1]), 0.02)
        err = np.abs(_held(tr, vr, grid) - _held(tn, vn, grid))
        if topic.endswith("safe_command") and "arm" in topic:
            # Joint targets (rad). Thread timing shifts when a sample lands in a tick: allow +-50 ms.
            shifted = np.min([np.abs(_held(tr, vr, grid) - _held(tn, vn, grid + s)).max(axis=1)
                              for s in np.arange(-0.05, 0.051, 0.01)], axis=0)
            assert np.percentile(err, 95) < 0.03 and shifted.max() < 0.03, (topic, err.max(), shifted.max())
            assert np.abs(vr[-1] - vn[-1]).max() < 0.01, (topic, vr[-1], vn[-1])
        elif "torso" in topic:
            assert err.max() < 0.01 and abs(vr[-1][0] - vn[-1][0]) < 0.005, topic
        elif "gripper" in topic:
            shifted = np.min([np.abs(_held(tr, vr, grid) - _held(tn, vn, grid + s)).max(axis=1)
                              for s in np.arange(-0.05, 0.051, 0.01)], axis=0)
            assert np.percentile(shifted, 95) < 0.03 and abs(vr[-1][0] - vn[-1][0]) < 0.02, (topic, shifted.max())
        else:  # base twist: the distance commanded agrees
            dist_r = np.sum(np.abs(_held(tr, vr, grid)[:, 0])) * 0.02
            dist_n = np.sum(np.abs(_held(tn, vn, grid)[:, 0])) * 0.02
            assert abs(dist_r - dist_n) < 0.1 * dist_r + 0.01, (dist_r, dist_n)
