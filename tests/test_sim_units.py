"""The simulator's ROS-free parts (trajectory execution, base model, twist_mux decision, URDF reading,
config validation) and its command line (help, errors, start-up time, clean SIGINT exit, roslaunch)."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, VENV_BIN
from telemoma.config import ConfigError
from telemoma.sim import config as simconfig
from telemoma.sim import trajectory as tj
from telemoma.sim.base_model import BaseModel
from telemoma.sim.config import MuxInput
from telemoma.sim.muxes import TwistMuxSelector
from telemoma.sim.urdf_model import UrdfError, UrdfModel

LIM = tj.JointLimits(np.array([-1.0, -2.0]), np.array([1.0, 2.0]), np.array([1.0, 1.0]))
J = ["a", "b"]


def _build(points, stamp=0.0, now=10.0, current=None, actual=(0.0, 0.0), names=J):
    return tj.build(J, LIM, names, [tj.RawPoint(p, v, t) for p, v, t in points], stamp, now, current,
                    np.array(actual, dtype=float))


def test_trajectory_linear_interpolation_and_reorder() -> None:
    traj = _build([([0.5, 1.0], [], 1.0)], names=["b", "a"])  # message order b, a
    q, v = traj.sample(10.5)
    assert q == pytest.approx([0.5, 0.25]) and v == pytest.approx([1.0, 0.5])
    assert traj.sample(12.0)[0] == pytest.approx([1.0, 0.5]) and traj.sample(12.0)[1] == pytest.approx([0, 0])


def test_trajectory_cubic_with_velocities_hits_waypoint_velocity() -> None:
    traj = _build([([0.5, 0.0], [1.0, 0.0], 1.0), ([1.0, 0.0], [0.0, 0.0], 2.0)])
    q, v = traj.sample(11.0)
    assert q[0] == pytest.approx(0.5) and v[0] == pytest.approx(1.0)
    assert traj.sample(10.0)[0][0] == pytest.approx(0.0)


def test_new_trajectory_replaces_old_from_its_start_time() -> None:
    old = _build([([1.0, 0.0], [], 1.0)], now=10.0)
    # stamped 0.5 s in the future: until then the old one runs, then the new one from old's state there
    new = _build([([0.0, 0.0], [], 0.5)], stamp=10.5, now=10.0, current=old)
    assert new.sample(10.25)[0][0] == pytest.approx(old.sample(10.25)[0][0])
    assert new.sample(10.5)[0][0] == pytest.approx(0.5)
    assert new.sample(11.0)[0][0] == pytest.approx(0.0)


@pytest.mark.parametrize("points,code,text", [
    ([([math.nan, 0.0], [], 1.0)], tj.INVALID_GOAL, "non-finite"),
    ([([0.0], [], 1.0)], tj.INVALID_GOAL, "1 positions for 2"),
    ([([0.0, 0.0], [1.0], 1.0)], tj.INVALID_GOAL, "velocities"),
    ([([1.5, 0.0], [], 1.0)], tj.INVALID_GOAL, "outside"),
    ([([0.1, 0.0], [], 1.0), ([0.2, 0.0], [], 1.0)], tj.INVALID_GOAL, "increasing"),
    ([([0.1, 0.0], [], -1.0)], tj.INVALID_GOAL, "increasing"),
    ([], tj.INVALID_GOAL, "no points"),
])
def test_bad_trajectories_rejected(points, code, text) -> None:
    with pytest.raises(tj.TrajectoryRejected, match=text) as e:
        _build(points)
    assert e.value.code == code


def test_joint_name_errors_and_old_stamp() -> None:
    for names, text in ((["a", "x"], "unknown"), (["a"], "missing"), (["a", "a"], "duplicate")):
        with pytest.raises(tj.TrajectoryRejected, match=text) as e:
            _build([([0.0, 0.0][: len(names)], [], 1.0)], names=names)
        assert e.value.code == tj.INVALID_JOINTS
    with pytest.raises(tj.TrajectoryRejected) as e:
        _build([([0.1, 0.0], [], 1.0)], stamp=5.0, now=10.0)
    assert e.value.code == tj.OLD_HEADER_TIMESTAMP


def test_slightly_late_single_point_runs_from_now() -> None:
    """A per-tick command stamped a few ms ago with time_from_start 0 is executed, not refused."""
    traj = _build([([0.4, 0.0], [], 0.0)], stamp=10.0 - 0.01, now=10.0)
    assert traj.goal[0] == pytest.approx(0.4) and traj.start == 10.0
    late = _build([([0.4, 0.0], [], 0.1), ([0.5, 0.0], [], 0.2)], stamp=9.85, now=10.0)
    assert late.sample(10.05)[0][0] == pytest.approx(0.5)


def test_within_margin_is_clamped_not_rejected() -> None:
    traj = _build([([1.0 + 0.5 * tj.LIMIT_MARGIN, 0.0], [], 1.0)])
    assert traj.goal[0] == 1.0


def test_tolerances_and_velocity_limited_step() -> None:
    tol = tj.tolerances(J, [("b", 0.1), ("a", -1)], 0.02)
    assert tol[0] == math.inf and tol[1] == 0.1
    assert tj.tolerances(J, [("a", 0.0)], 0.02)[0] == 0.02
    with pytest.raises(tj.TrajectoryRejected):
        tj.tolerances(J, [("zz", 0.1)], 0.02)
    new = tj.step_toward(np.zeros(2), np.array([1.0, -0.001]), np.array([0.5, 0.5]), 0.01)
    assert new == pytest.approx([0.005, -0.001])


def test_base_model_omni_diff_timeout() -> None:
    omni = BaseModel("omni", (1.0, 1.0, 1.0), timeout=0.25)
    omni.command((0.5, 0.2, 0.0), now=0.0)
    for i in range(100):
        omni.step(0.01 * (i + 1), 0.01)
    # 0.25 s of motion, then the timeout stops it
    assert omni.odom.x == pytest.approx(0.5 * 0.25, abs=0.006) and omni.odom.y == pytest.approx(0.05, abs=0.003)
    assert omni.odom.vx == 0.0
    diff = BaseModel("diff", (1.0, 0.0, 4.5), timeout=0.25)
    diff.command((0.0, 0.7, 2.0), now=0.0)  # a diff drive has no lateral motion
    diff.step(0.1, 0.1)
    assert diff.odom.vy == 0.0 and diff.odom.wz == 2.0 and diff.odom.y == 0.0
    circle = BaseModel("diff", (1.0, 0.0, 4.5), timeout=100.0)
    circle.command((0.5, 0.0, 0.5), 0.0)  # radius 1 m
    for i in range(int(2 * math.pi / 0.5 / 0.01)):
        circle.step(0.01 * i, 0.01)
    assert math.hypot(circle.odom.x, circle.odom.y) < 0.01  # back at the start after a full circle
    with pytest.raises(ValueError):
        omni.command((math.nan, 0.0, 0.0), 1.0)
    clamp = BaseModel("omni", (0.3, 0.3, 0.5), timeout=1.0)
    clamp.command((5.0, -5.0, 5.0), 0.0)
    assert clamp.cmd.tolist() == [0.3, -0.3, 0.5]
    ramp = BaseModel("omni", (1.0, 1.0, 1.0), timeout=1.0, max_acc=(1.0, 1.0, 1.0))
    ramp.command((1.0, 0.0, 0.0), 0.0)
    ramp.step(0.1, 0.1)
    assert ramp.odom.vx == pytest.approx(0.1)


def test_twist_mux_selector_priorities_timeouts_locks() -> None:
    topics = (MuxInput("nav", "/nav_vel", 10, 0.5), MuxInput("joy", "/joy_vel", 100, 0.5))
    locks = (MuxInput("pause", "/pause_navigation", 10, 0.0),)
    m = TwistMuxSelector(topics, locks)
    assert m.on_input("nav", 0.0)
    assert m.on_input("joy", 0.1)
    assert not m.on_input("nav", 0.2)  # joystick is fresher and higher priority
    assert m.on_input("nav", 0.7)  # joystick timed out (0.1 + 0.5)
    m.on_lock("pause", True, 0.8)
    assert not m.on_input("nav", 0.9)  # navigation blocked by the lock
    assert m.on_input("joy", 0.95)
    m.on_lock("pause", False, 1.0)
    assert m.selected(1.0).name == "joy"


URDF = """<robot name="t">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 1" rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" velocity="0.1" effort="1"/></joint>
  <joint name="follow" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" velocity="0.1" effort="1"/><mimic joint="slide" multiplier="0.5"/></joint>
  <joint name="frame" type="revolute"><parent link="l2"/><child link="l3"/>
    <limit lower="0" upper="0" velocity="1" effort="1"/></joint>
</robot>"""


def test_urdf_model_prismatic_mimic_zero_range() -> None:
    m = UrdfModel.from_string(URDF)
    assert m.root == "base"
    assert m.joints["frame"].type == "fixed"  # zero-range revolute = a frame
    assert [j.name for j in m.independent()] == ["slide"]
    xyz, quat = m.joints["slide"].transform(0.2)
    assert xyz == pytest.approx((0.0, 0.2, 1.0), abs=1e-9)  # axis x rotated by the origin's 90 deg yaw
    assert m.resolve_mimics({"slide": 0.4})["follow"] == pytest.approx(0.2)
    for bad, text in (("<robot", "not valid XML"), ("<model/>", "expected <robot>"),
                      (URDF.replace('joint="slide"', 'joint="nope"'), "mimics unknown"),
                      (URDF.replace('<limit lower="0" upper="0.5" velocity="0.1" effort="1"/>', ""), "without")):
        with pytest.raises(UrdfError, match=text):
            UrdfModel.from_string(bad)


@pytest.mark.parametrize("robot", simconfig.ROBOTS)
def test_bundled_configs_load_and_match_the_urdf(robot: str) -> None:
    from telemoma.sim.joints import JointStore
    from telemoma.sim.node import urdf_path

    cfg = simconfig.load(robot)
    model = UrdfModel.from_file(urdf_path(cfg))
    store = JointStore(model, cfg.initial_positions)  # raises if a pose is out of range or unknown
    for c in cfg.controllers:
        store.indices(list(c.joints))
    for name, v in cfg.initial_positions.items():
        assert store.position[store.index[name]] == v


def test_config_errors_name_file_and_line(tmp_path) -> None:
    src = open(simconfig.config_path("tiago")).read()
    bad = tmp_path / "bad.yaml"
    bad.write_text(src.replace("timeout: 0.25", "timeout: -1"))
    with pytest.raises(ConfigError, match=r"bad.yaml:\d+: base.timeout: expected a number > 0"):
        simconfig.load(path=str(bad))
    bad.write_text(src.replace("  model: omni", "  model: hover"))
    with pytest.raises(ConfigError, match="base.model: expected one of omni, diff"):
        simconfig.load(path=str(bad))
    bad.write_text(src + "\nsurprise: 1\n")
    with pytest.raises(ConfigError, match="unknown parameter 'surprise'"):
        simconfig.load(path=str(bad))
    with pytest.raises(ConfigError, match="unknown robot"):
        simconfig.load("pr2")
    with pytest.raises(ConfigError, match="not 'hsr'"):
        simconfig.load("hsr", simconfig.config_path("tiago"))


TELEMOMA = os.path.join(VENV_BIN, "telemoma")


def _run(*args: str, env=None, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([TELEMOMA, *args], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, **(env or {})))


def test_cli_help_and_argument_errors() -> None:
    r = _run("sim", "--help")
    assert r.returncode == 0 and "--robot" in r.stdout and "--camera" in r.stdout and "--config" in r.stdout
    r = _run("sim")
    assert r.returncode == 2 and "give --robot" in r.stderr
    r = _run("sim", "--robot", "pr2")
    assert r.returncode == 2 and "invalid choice" in r.stderr
    r = _run("sim", "--robot", "tiago", "stray")
    assert r.returncode == 2 and "unexpected arguments" in r.stderr
    r = _run("sim", "--robot", "tiago", "--rate", "-5")
    assert r.returncode == 2 and "--rate" in r.stderr


def test_cli_without_master_says_so() -> None:
    r = _run("sim", "--robot", "tiago", env={"ROS_MASTER_URI": "http://127.0.0.1:9"}, timeout=30)
    assert r.returncode == 1 and "no ROS master" in r.stderr


def test_cli_bad_config_file(tmp_path) -> None:
    p = tmp_path / "x.yaml"
    p.write_text("robot: tiago\nrate_hz: [\n")
    r = _run("sim", "--config", str(p))
    assert r.returncode == 2 and "x.yaml" in r.stderr and "malformed YAML" in r.stderr


@pytest.mark.ros
def test_start_up_time_and_clean_sigint(ros_master, tmp_path) -> None:
    log = open(tmp_path / "sim.log", "w")
    t0 = time.monotonic()
    # without PYTHONUNBUFFERED (set on some machines, not on a clean Debian 13): the log to a file is
    # still written line by line, so "ready" shows while the simulator runs
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    p = subprocess.Popen([TELEMOMA, "sim", "--robot", "fetch", "--name", "sim_sigint"], stdout=log,
                         stderr=subprocess.STDOUT, start_new_session=True, env=env)
    try:
        while "ready at" not in open(tmp_path / "sim.log").read():
            # a liveness bound, not a speed test: ~2 s on an idle machine (the figure is printed)
            assert p.poll() is None and time.monotonic() - t0 < 90, open(tmp_path / "sim.log").read()[-3000:]
            time.sleep(0.05)
        print(f"fetch sim ready after {time.monotonic() - t0:.2f} s")
        os.killpg(p.pid, signal.SIGINT)
        assert p.wait(10) == 0
        assert "telemoma sim: stopped" in open(tmp_path / "sim.log").read()
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)


@pytest.mark.ros
def test_roslaunch_sim_launch(ros_master, tmp_path) -> None:
    import shutil

    if shutil.which("roslaunch") is None:
        pytest.skip("roslaunch not installed")
    env = dict(os.environ, ROS_PACKAGE_PATH=ROOT + os.pathsep + os.environ.get("ROS_PACKAGE_PATH", ""))
    log = open(tmp_path / "rl.log", "w")
    p = subprocess.Popen(["roslaunch", "--wait", "telemoma", "sim.launch", "robot:=hsr"], stdout=log,
                         stderr=subprocess.STDOUT, env=env, start_new_session=True, cwd=str(tmp_path))
    try:
        deadline = time.monotonic() + 90  # liveness only: roslaunch + the sim start in a few seconds idle
        while "ready at" not in open(tmp_path / "rl.log").read():
            assert p.poll() is None, open(tmp_path / "rl.log").read()
            assert time.monotonic() < deadline, open(tmp_path / "rl.log").read()
            time.sleep(0.1)
        r = subprocess.run([sys.executable, "/usr/bin/rostopic", "type", "/hsrb/arm_trajectory_controller/state"],
                           capture_output=True, text=True, timeout=30)
        assert r.stdout.strip() == "control_msgs/JointTrajectoryControllerState"
    finally:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)
