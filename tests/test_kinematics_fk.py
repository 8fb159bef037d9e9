"""FK of the project's chains vs the upstream descriptions, plus URDF reading details and the Jacobian."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from telemoma import kinematics as kin


def _load_refmodel():
    """The independent numpy URDF FK next to this file (loaded by path: no reliance on sys.path)."""
    path = Path(__file__).with_name("test_kinematics_refmodel.py")
    spec = importlib.util.spec_from_file_location("telemoma_tests_kinematics_refmodel", str(path))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_ref = _load_refmodel()
REFERENCE_DIR, ReferenceRobot, rotation_angle = _ref.REFERENCE_DIR, _ref.ReferenceRobot, _ref.rotation_angle

needs_reference = pytest.mark.skipif(
    not REFERENCE_DIR.is_dir(),
    reason="upstream reference URDFs not available (expected ../shared/reference/urdf next to the repo)",
)

REFERENCE_FILE = {"fetch": "fetch.urdf", "tiago": "tiago_dual.urdf", "hsr": "hsrb4s.urdf"}
ISSUE_CHAINS = [(r, n) for r in ("fetch", "tiago", "hsr") for n in kin.CHAINS[r]]


@needs_reference
@pytest.mark.parametrize("robot,name", ISSUE_CHAINS)
def test_fk_matches_reference_urdf(robot, name):
    chain = kin.chain_for(robot, name)
    base, tip, options = kin.CHAINS[robot][name]
    virtual = options.get("virtual_planar_base", False)
    ref = ReferenceRobot(REFERENCE_DIR / ("hsrb4s_virtual_base.urdf" if virtual else REFERENCE_FILE[robot]))
    rename = {"base_x": "joint_x", "base_y": "joint_y", "base_yaw": "joint_rz"}
    configs = chain.random_configurations(1000, 12345)
    worst_pos = worst_rot = 0.0
    for q in configs:
        values = {rename.get(n, n): float(v) for n, v in zip(chain.joint_names, q)}
        expected = ref.fk(base, tip, values)
        got = chain.fk_matrix(q)
        worst_pos = max(worst_pos, float(np.linalg.norm(got[:3, 3] - expected[:3, 3])))
        worst_rot = max(worst_rot, rotation_angle(got[:3, :3], expected[:3, :3]))
    assert worst_pos <= 1e-9, f"position error {worst_pos:.3g} m"
    assert worst_rot <= 1e-9, f"rotation error {worst_rot:.3g} rad"


@needs_reference
@pytest.mark.parametrize("robot", ["fetch", "tiago", "hsr"])
def test_limits_and_names_match_reference(robot):
    ref = ReferenceRobot(REFERENCE_DIR / REFERENCE_FILE[robot])
    for name in kin.CHAINS[robot]:
        chain = kin.chain_for(robot, name)
        for i, jn in enumerate(chain.joint_names):
            if jn.startswith("base_") and chain.virtual_planar_base:
                continue
            j = ref.joints[jn]
            if j.type == "continuous":
                assert chain.continuous[i] and chain.lower[i] == -math.inf and chain.upper[i] == math.inf
            else:  # soft limits where the upstream description has them (Tiago), else <limit>
                assert chain.lower[i] == pytest.approx(j.soft_lower, abs=1e-12), jn
                assert chain.upper[i] == pytest.approx(j.soft_upper, abs=1e-12), jn
                assert chain.hard_lower[i] == pytest.approx(j.lower, abs=1e-12), jn
                assert chain.hard_upper[i] == pytest.approx(j.upper, abs=1e-12), jn
    if robot == "tiago":  # the soft limits are really narrower there: 0.07 rad on joints 1-4, 0.02 on 5-7
        chain = kin.chain_for("tiago", "left")
        inset = np.asarray(chain.lower) - np.asarray(chain.hard_lower)
        assert inset == pytest.approx([0.07] * 4 + [0.02] * 3, abs=1e-9)


@pytest.mark.parametrize("robot,name", ISSUE_CHAINS)
def test_own_fk_matches_kdl_fk(robot, name):
    chain = kin.chain_for(robot, name)
    for q in chain.random_configurations(200, 7):
        assert np.abs(chain.fk_matrix(q) - chain.kdl_fk(q)).max() < 1e-12


def test_fk_tuple_matches_matrix():
    chain = kin.chain_for("tiago", "right")
    q = chain.random_configurations(1, 3)[0]
    pos, quat = chain.fk(q)
    t = chain.fk_matrix(q)
    assert pos.shape == (3,) and quat.shape == (4,)
    assert np.allclose(pos, t[:3, 3], atol=1e-15)
    x, y, z, w = quat
    assert abs(np.linalg.norm(quat) - 1) < 1e-12 and w >= 0
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(r, t[:3, :3], atol=1e-12)


@pytest.mark.parametrize("robot,name", ISSUE_CHAINS)
def test_jacobian_matches_finite_differences(robot, name):
    chain = kin.chain_for(robot, name)
    h = 1e-6
    for q in chain.random_configurations(20, 99):
        jac = chain.jacobian(q)
        assert jac.shape == (6, chain.dof)
        t0 = chain.fk_matrix(q)
        for i in range(chain.dof):
            dq = np.zeros(chain.dof)
            dq[i] = h
            tp, tm = chain.fk_matrix(q + dq), chain.fk_matrix(q - dq)
            v = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            dr = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ t0[:3, :3].T  # skew(omega)
            w = np.array([dr[2, 1] - dr[1, 2], dr[0, 2] - dr[2, 0], dr[1, 0] - dr[0, 1]]) / 2
            assert np.allclose(jac[:3, i], v, atol=1e-7), (i, jac[:3, i], v)
            assert np.allclose(jac[3:, i], w, atol=1e-7), (i, jac[3:, i], w)


def test_bundled_urdfs_have_the_frames_other_parts_use():
    import xml.etree.ElementTree as ET

    need = {
        "tiago": ["base_footprint", "base_link", "torso_lift_link", "arm_left_tool_link", "arm_right_tool_link",
                  "gripper_left_base_link", "gripper_right_base_link", "gripper_left_grasping_frame",
                  "gripper_right_grasping_frame", "xtion_rgb_optical_frame", "head_2_link"],
        "hsr": ["base_footprint", "base_link", "hand_palm_link", "head_rgbd_sensor_link", "torso_lift_link"],
        "fetch": ["base_link", "torso_lift_link", "wrist_roll_link", "gripper_link",
                  "head_camera_rgb_optical_frame"],
    }
    joints = {
        "tiago": ["torso_lift_joint", "head_1_joint", "head_2_joint", "gripper_left_finger_joint",
                  "gripper_right_finger_joint"] + [f"arm_{s}_{i}_joint" for s in ("left", "right")
                                                   for i in range(1, 8)],
        "hsr": ["arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint",
                "hand_motor_joint", "head_pan_joint", "head_tilt_joint", "torso_lift_joint"],
        "fetch": ["torso_lift_joint", "head_pan_joint", "head_tilt_joint", "l_gripper_finger_joint",
                  "r_gripper_finger_joint", "shoulder_pan_joint", "wrist_roll_joint"],
    }
    for robot in kin.ROBOTS:
        root = ET.fromstring(kin.bundled_urdf(robot))
        links = {el.get("name") for el in root.findall("link")}
        jels = {el.get("name"): el for el in root.findall("joint")}
        assert set(need[robot]) <= links, set(need[robot]) - links
        assert set(joints[robot]) <= set(jels), set(joints[robot]) - set(jels)
        assert not root.findall(".//mesh"), "bundled URDFs use primitive geometry only"
    tiago = {el.get("name"): el for el in ET.fromstring(kin.bundled_urdf("tiago")).findall("joint")}
    for side in ("left", "right"):
        lim = tiago[f"gripper_{side}_finger_joint"].find("limit")
        assert (float(lim.get("lower")), float(lim.get("upper"))) == (0.0, 0.8)
    hsr = {el.get("name"): el for el in ET.fromstring(kin.bundled_urdf("hsr")).findall("joint")}
    mimic = hsr["torso_lift_joint"].find("mimic")
    assert mimic.get("joint") == "arm_lift_joint" and float(mimic.get("multiplier")) == 0.5
    assert not any(n.startswith(("odom", "joint_x", "base_x")) for n in hsr), "HSR URDF has no base joints"
    fetch = ET.fromstring(kin.bundled_urdf("fetch"))
    gripper_axis = [el for el in fetch.findall("joint") if el.get("name") == "gripper_axis"][0]
    assert gripper_axis.find("origin").get("xyz") == "0.16645 0 0"


def test_fetch_dummy_root_and_base_link_chain():
    u = kin.bundled_urdf("fetch")
    chain = kin.Chain(u, "fetch_root", "gripper_link")
    chain_b = kin.chain_for("fetch", "arm_torso")
    q = chain.random_configurations(1, 5)[0]
    assert chain.joint_names == chain_b.joint_names
    assert np.allclose(chain.fk_matrix(q), chain_b.fk_matrix(q), atol=1e-15)


def test_hsr_zero_range_joint_is_fixed_and_torso_mimic_is_coupled():
    u = kin.bundled_urdf("hsr")
    chain = kin.chain_for("hsr", "arm")
    assert "wrist_ft_sensor_frame_joint" not in chain.joint_names
    assert chain.dof == 5
    # head chain goes through torso_lift_joint, a mimic of arm_lift_joint x 0.5 which is not on that path:
    head = kin.Chain(u, "base_link", "head_tilt_link")
    assert head.joint_names == ["torso_lift_joint", "head_pan_joint", "head_tilt_joint"]
    # a mimic joint whose master is not on the chain becomes an independent variable of that chain
    xml = u.replace('<robot name="hsrb">', '<robot name="hsrb">\n  <link name="lift_probe"/>\n'
                    '  <joint name="probe_joint" type="fixed"><parent link="torso_lift_link"/>'
                    '<child link="lift_probe"/><origin xyz="0 0 0"/></joint>')
    assert kin.Chain(xml, "base_link", "lift_probe").joint_names == ["torso_lift_joint"]


def test_mimic_joint_in_chain_follows_master():
    xml = """<robot name="m">
      <link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="0" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="j1" multiplier="0.5" offset="0.1"/></joint>
    </robot>"""
    chain = kin.Chain(xml, "a", "c")
    assert chain.joint_names == ["j1"]
    pos, _ = chain.fk([0.4])
    assert np.allclose(pos, [0.3, 0, 0.4])
    assert np.allclose(chain.jacobian([0.4])[:3, 0], [0.5, 0, 1])
    with pytest.raises(ValueError, match="mimic joint 'j2'"):
        chain.kdl_fk([0.4])


def test_continuous_joints_have_infinite_limits_and_nominal_zero():
    chain = kin.chain_for("fetch", "arm")
    cont = np.array(chain.continuous)
    assert [n for n, c in zip(chain.joint_names, cont) if c] == [
        "upperarm_roll_joint", "forearm_roll_joint", "wrist_roll_joint"]
    assert np.all(np.isinf(chain.lower[cont])) and np.all(chain.nominal[cont] == 0)
    assert np.allclose(chain.velocity_limits, [1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268])


def test_virtual_base_joints_come_first():
    chain = kin.chain_for("hsr", "whole_body")
    assert chain.joint_names[:3] == ["base_x", "base_y", "base_yaw"]
    assert chain.dof == 8
    q = np.zeros(8)
    q[:3] = [1.0, -0.5, math.pi / 2]
    t0 = kin.chain_for("hsr", "arm").fk_matrix(np.zeros(5))
    t = chain.fk_matrix(q)
    rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    assert np.allclose(t[:3, 3], [1.0, -0.5, 0] + rz @ t0[:3, 3], atol=1e-12)
