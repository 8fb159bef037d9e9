"""The README documents what the node and the command line offer: parameters, services, the status
message's fields, environment variables, every benchmark, and the staleness the profiles set."""

import os
import re

from conftest import ROOT
from telemoma.cli import BENCHES
from telemoma.node.params import INFO, INPUTS
from telemoma.robots.profile import ROBOTS, load_profile

README = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
MSG_DIR = os.path.join(ROOT, "python", "telemoma", "msgs", "definitions", "telemoma_msgs", "msg")


def _fields(name):
    out = []
    with open(os.path.join(MSG_DIR, name + ".msg")) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line and not line.startswith("Header"):
                out.append(line.split()[1])
    return out


def test_parameters_services_and_topics_are_in_the_readme():
    for p in INPUTS + INFO:
        assert f"`~{p}" in README, p
    for name in ("/telemoma/status", "/diagnostics", "/telemoma/ee_targets", "/telemoma/estop", "/telemoma/reset",
                 "telemoma_msgs/Status", "std_srvs/Trigger", "launch_prefix:=", "rviz:=true"):
        assert name in README, name


def test_every_status_field_is_described():
    for f in [x for x in _fields("Status") if x != "parts"] + _fields("PartStatus"):
        if f in ("node", "robot", "config", "part", "ticks", "overruns"):
            assert f in README
            continue
        assert f"`{f}`" in README or f.replace("_", " ").split()[0] in README, f


def test_environment_variables_used_by_the_code_are_documented():
    used = set()
    for dirpath, _, files in os.walk(os.path.join(ROOT, "python", "telemoma")):
        for fn in files:
            if fn.endswith(".py"):
                with open(os.path.join(dirpath, fn), encoding="utf-8") as f:
                    used |= set(re.findall(r"\"(TELEMOMA_[A-Z_]+)\"", f.read()))
    assert {"TELEMOMA_ROOT", "TELEMOMA_CONFIG_DIR", "TELEMOMA_URDF_DIR"} <= used
    for var in sorted(used):
        assert f"`{var}`" in README, var
    assert "ROS_PACKAGE_PATH" in README


def test_every_benchmark_is_documented():
    for name, _, _ in BENCHES:
        assert f"telemoma bench {name}" in README, name


def test_readme_staleness_matches_the_robot_profiles():
    m = re.search(r"base ([0-9.]+) s, arm and torso ([0-9.]+) s, head ([0-9.]+) s, gripper ([0-9.]+) s", README)
    assert m, "the README states the staleness timeouts"
    base, arm, head, gripper = (float(x) for x in m.groups())
    for robot in ROBOTS:
        t = load_profile(robot).timeouts
        assert (t.base, t.arm, t.torso, t.head, t.gripper) == (base, arm, arm, head, gripper), robot
