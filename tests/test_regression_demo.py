"""Bag-based regression. Offline: the recorded VR session (demo_session.bag) replayed deterministically
through the VR parser, the channel and each robot interface's command computation, on virtual time
(`telemoma replay --offline`), gives exactly the committed reference commands, byte for byte
(tests/data/demo_commands_{tiago,hsr,fetch}.bag, made by tests/data/make_demo_commands.py), also
with a CPU hog busy on every core, and with other BLAS and SIMD code than this CPU's (libm's is pinned:
make_demo_commands.PINNED_ENV). Live: the same session replayed on the wall clock into the simulator
delivers commands over ROS; only transport-level facts are checked there."""

import importlib.util
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from conftest import ROOT

DATA = os.path.join(ROOT, "tests", "data")
ROBOTS = ("tiago", "hsr", "fetch")


def _maker():
    spec = importlib.util.spec_from_file_location("make_demo_commands", os.path.join(DATA, "make_demo_commands.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


MAKER = _maker()


def _read(path):
    from telemoma.robots.offline import read_bag

    return read_bag(path)


def _replay(robot, out, **extra_env):
    env = MAKER.environment(dict(os.environ, PYTHONHASHSEED="random", **extra_env))  # set order must not matter
    p = subprocess.run(MAKER.command(robot, str(out)), cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return _read(str(out))


def _assert_identical(ref, new, what):
    for i, (r, n) in enumerate(zip(ref, new)):
        assert (r.topic, r.msgtype, r.md5sum) == (n.topic, n.msgtype, n.md5sum), (what, i, r.topic, n.topic)
        assert r.t == n.t, (what, i, r.topic, r.t, n.t)
        assert r.data == n.data, f"{what}: message {i} on {r.topic} at t={r.t:.3f} differs from the reference"
    assert len(ref) == len(new), (what, len(ref), len(new))


@pytest.mark.parametrize("robot", ROBOTS)
def test_offline_replay_reproduces_the_reference_commands_byte_for_byte(robot, tmp_path):
    ref = _read(MAKER.reference(robot))
    topics = {r.topic for r in ref}
    # The reference is a real session: arms, gripper and base all commanded, hundreds of times.
    assert sum(1 for r in ref if "arm" in r.topic) > 500 and any("gripper" in t for t in topics), topics
    assert len(topics) >= 3, topics
    _assert_identical(ref, _replay(robot, tmp_path / "a.bag"), robot)


def _hog():
    return subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)


def _cpu_s(proc):
    with open(f"/proc/{proc.pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_offline_replay_is_identical_with_a_cpu_hog_on_every_core(tmp_path):
    hogs = [_hog() for _ in range(os.cpu_count() or 2)]
    try:
        new = _replay("tiago", tmp_path / "hog.bag")
        busy = [_cpu_s(h) for h in hogs]
    finally:
        for h in hogs:
            os.killpg(h.pid, signal.SIGKILL)
            h.wait(10)
    assert all(b > 0.5 for b in busy), busy  # the hogs really competed for the CPU during the replay
    _assert_identical(_read(MAKER.reference("tiago")), new, "tiago under load")


def test_offline_replay_does_not_depend_on_the_cpu_specific_blas_and_simd_code(tmp_path):
    """A reference made on another CPU must hold here: numpy's BLAS kernels and SIMD loops are chosen
    per CPU and differ in the last bit (references made on earlier machines failed on this AMD one).
    Here the replay runs with OpenBLAS's generic SSE3 kernels and numpy's dispatched SIMD code switched
    off, and must still give the reference's bytes."""
    from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    simd = " ".join(f for f in __cpu_dispatch__ if __cpu_features__.get(f))
    new = _replay("tiago", tmp_path / "generic.bag", OPENBLAS_CORETYPE="Prescott", NPY_DISABLE_CPU_FEATURES=simd)
    _assert_identical(_read(MAKER.reference("tiago")), new, "tiago with generic BLAS and no SIMD dispatch")


# The modules a recorded session's commands are computed in (devices' parsers, channel, robot parts,
# kinematics wrapper, offline plant): none may call numpy's BLAS (matmul, dot, linalg) or its SIMD
# transcendental loops, whose results differ per CPU; the replay above cannot show it on a CPU whose
# variants happen to agree (this one has no AVX-512, for which numpy has its own sin/cos/arctan2 loops).
COMMAND_PATH = ("frames.py", "offline_replay.py", "channel/*.py", "robots/*.py", "robots/parts/*.py",
                "devices/*.py", "devices/keyboard/*.py", "devices/web/*.py", "kinematics/__init__.py",
                "kinematics/collision.py", "sim/offline_plant.py", "sim/base_model.py", "sim/joints.py",
                "devices/vision/body.py", "devices/vision/mapping.py", "devices/vision/filters.py",
                "devices/vision/reference.py", "devices/vision/landmarks.py", "devices/vision/device.py")
CPU_SPECIFIC = ("linalg", "dot", "matmul", "einsum", "inner", "outer", "vdot", "tensordot", "sin", "cos", "tan",
                "arcsin", "arccos", "arctan", "arctan2", "exp", "expm1", "log", "log1p", "power", "hypot",
                "sinh", "cosh", "tanh", "cbrt")


def _cpu_specific_calls(path):
    """(line, what) for each use of a CPU-specific numpy routine in the code (not comments or strings)."""
    import tokenize

    with open(path, "rb") as f:
        toks = [t for t in tokenize.tokenize(f.readline) if t.type not in (tokenize.COMMENT, tokenize.NL)]
    found = []
    for i, t in enumerate(toks):
        prev = toks[i - 1] if i else None
        if t.type == tokenize.OP and t.string in ("@", "@=") and prev is not None and prev.type not in (
                tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENCODING):
            found.append((t.start[0], "matmul operator"))  # (a decorator's @ starts a statement)
        elif t.type == tokenize.NAME and t.string in CPU_SPECIFIC and prev is not None and prev.string == ".":
            owner = toks[i - 2].string if i >= 2 else ""
            if owner == "np" or (t.string == "dot" and toks[i + 1].string == "("):
                found.append((t.start[0], f"{owner}.{t.string}"))
    return found


def test_the_command_path_calls_no_cpu_specific_numpy_code():
    import glob

    base = os.path.join(ROOT, "python", "telemoma")
    files = sorted({f for pattern in COMMAND_PATH for f in glob.glob(os.path.join(base, pattern))})
    assert len(files) > 60, files  # the patterns still match the tree
    bad = [f"{os.path.relpath(f, base)}:{line}: {what}" for f in files for line, what in _cpu_specific_calls(f)]
    assert not bad, "CPU-specific numpy code on the command path (frames.norm3/rotate/dot3 or math instead):\n" \
        + "\n".join(bad)


# ------------------------------------------------------------------------------------------ live
LIVE_RATE = 2.0  # the recording replayed at 2x on the wall clock


def _record_live(robot_name="tiago", connect_timeout=20.0):
    """Run the demo session on the wall clock against a running simulator; return topic -> [(t, msg)]."""
    import dataclasses

    import rospy
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import JointTrajectory

    from telemoma.channel.assignment import load_assignment
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession, resolve_bag_paths

    ref = _read(MAKER.reference(robot_name))
    types = {"trajectory_msgs/JointTrajectory": JointTrajectory, "geometry_msgs/Twist": Twist}
    topics = {r.topic: r.msgtype for r in ref}
    out = {t: [] for t in topics}
    lock = threading.Lock()
    t_start = [0.0]

    def keep(topic):
        def cb(msg):
            with lock:
                if t_start[0] > 0:
                    out[topic].append((time.monotonic() - t_start[0], msg))
        return cb

    subs = [rospy.Subscriber(t, types[typ], keep(t), queue_size=1000) for t, typ in topics.items()]
    profile = load_profile(robot_name)
    a = resolve_bag_paths(load_assignment("demo_vr"))
    a = dataclasses.replace(a, devices={n: dataclasses.replace(s, params=dict(s.params, rate=LIVE_RATE))
                                        for n, s in a.devices.items()})
    robot = create_robot(profile, connect_timeout_s=connect_timeout)
    session = TeleopSession(a, profile, robot)
    robot.start()
    deadline = time.monotonic() + connect_timeout
    while any(s.get_num_connections() == 0 for s in subs) and time.monotonic() < deadline:
        time.sleep(0.05)  # the recording subscribers must be connected before the first command
    try:
        with lock:
            t_start[0] = time.monotonic()
        session.start()
        duration = max(r.duration for r in session.replayers) + 1.0
        stats = session.run(duration=duration)
    finally:
        session.stop()
    # Wait until every command has arrived: the counts stop changing for a while.
    last, quiet_since = None, time.monotonic()
    while time.monotonic() - quiet_since < 0.5:
        now = {t: len(v) for t, v in out.items()}
        if now != last:
            last, quiet_since = now, time.monotonic()
        time.sleep(0.05)
    for s in subs:
        s.unregister()
    return ref, out, stats, duration


@pytest.fixture
def tiago_sim(ros_node, procs):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    return procs.telemoma("-q", "sim", "--robot", "tiago", stdout=subprocess.DEVNULL)


@pytest.mark.ros
def test_live_replay_delivers_the_commands_over_ros(tiago_sim):
    ref, live, stats, duration = _record_live("tiago")
    ref_msgs = {}
    for r in ref:
        ref_msgs.setdefault(r.topic, []).append(r)
    for topic, items in live.items():
        # Every topic the offline computation commands is commanded over ROS too...
        assert items, f"nothing arrived on {topic}"
        # ...at most once per control tick (plus the zero twists sent at stop) ...
        assert len(items) <= stats.ticks + 10, (topic, len(items), stats.ticks)
        # ...in the order sent, within the session, every value finite.
        t = np.array([i[0] for i in items])
        assert np.all(np.diff(t) >= 0) and t[-1] < duration + 5.0, topic
        for _, msg in items:
            if hasattr(msg, "points"):
                assert len(msg.points) == 1 and np.all(np.isfinite(msg.points[0].positions)), topic
                # The same joints, in the same order, as the offline commands on that topic.
                from trajectory_msgs.msg import JointTrajectory

                first = JointTrajectory().deserialize(ref_msgs[topic][0].data)
                assert list(msg.joint_names) == list(first.joint_names), topic
            else:
                assert np.all(np.isfinite([msg.linear.x, msg.linear.y, msg.angular.z])), topic
    # The session ran for its length on the wall clock, at the loop's rate or slower under load
    # (the bound a wide margin: a loop that ran too fast would mean a broken deadline).
    assert stats.ticks <= duration * 100.0 * 1.05 + 5, stats.ticks


def test_replay_cli_refuses_bad_input_clearly(tmp_path):
    def run(*args):
        return subprocess.run([sys.executable, "-m", "telemoma.cli", "replay", *args], cwd=ROOT, capture_output=True,
                              text=True, timeout=120)

    out = tmp_path / "c.bag"
    p = run(str(tmp_path / "nope.bag"), "--offline", "--commands-out", str(out))
    assert p.returncode == 1 and "does not exist" in p.stderr and not out.exists()
    p = run(MAKER.SESSION, "--offline")
    assert p.returncode == 2 and "--commands-out" in p.stderr
    p = run(MAKER.SESSION, "--commands-out", str(out))
    assert p.returncode == 2 and "--offline" in p.stderr and not out.exists()
    p = run(MAKER.SESSION, "--offline", "--commands-out", str(out), "--config", "only_keyboard")
    assert p.returncode == 1 and "source: bag" in p.stderr and not out.exists(), p.stderr
