"""control_msgs generated from the shipped definitions: md5sums equal upstream (ROBOTS.md §4.2), classes
serialize, rosbag (Debian's) reads a bag written by the `rosbags` library, and the entry point behaves."""

import io
import os
import subprocess
import sys

import pytest

import telemoma.msgs as tmsgs

# ROBOTS.md §4.2: the md5sums a real robot checks.
CONTROL_MSGS_MD5 = {
    "JointTrajectoryControllerState": "10817c60c2486ef6b33e97dcd87f4474",
    "FollowJointTrajectoryAction": "bc4f9b743838566551c0390c65f1a248",
    "FollowJointTrajectoryActionGoal": "cff5c1d533bf2f82dd0138d57f4304bb",
    "FollowJointTrajectoryGoal": "69636787b6ecbde4d61d711979bc7ecb",
    "FollowJointTrajectoryActionResult": "c4fb3b000dc9da4fd99699380efcc5d9",
    "FollowJointTrajectoryResult": "493383b18409bfb604b4e26c676401d2",
    "FollowJointTrajectoryActionFeedback": "d8920dc4eae9fc107e00999cce4be641",
    "FollowJointTrajectoryFeedback": "10817c60c2486ef6b33e97dcd87f4474",
    "GripperCommandAction": "950b2a6ebe831f5d4f4ceaba3d8be01e",
    "GripperCommandActionGoal": "aa581f648a35ed681db2ec0bf7a82bea",
    "GripperCommandGoal": "86fd82f4ddc48a4cb6856cfa69217e43",
    "GripperCommandActionResult": "143702cb2df0f163c5283cedc5efc6b6",
    "GripperCommandActionFeedback": "653dff30c045f5e6ff3feb3409f4558d",
    "GripperCommandResult": "e4cbff56d3562bcf113da5a5adeef91f",
    "GripperCommandFeedback": "e4cbff56d3562bcf113da5a5adeef91f",
    "GripperCommand": "680acaff79486f017132a7f198d40f08",
    "JointTolerance": "f544fe9c16cf04547e135dd6063ff5be",
    "PointHeadAction": "7252920f1243de1b741f14f214125371",
    "PointHeadActionGoal": "b53a8323d0ba7b310ba17a2d3a82a6b8",
}
EXTRA_MD5 = {
    "trajectory_msgs/JointTrajectory": "65b4f94a94d1ed67169da35a02f33d3f",
    "trajectory_msgs/JointTrajectoryPoint": "f3cd1e1c4d320c79d6985c904ae5dcd3",
    "std_msgs/Header": "2176decaecbce78abc3b96ef049fabed",
    "actionlib_msgs/GoalID": "302881f31927c1df708a2dbab0e80ee8",
    "actionlib_msgs/GoalStatus": "d388f9b87b3c471f784434d671988d4a",
    "geometry_msgs/Twist": "9f195f881246fdfa2798d1d3eebca84a",
    "geometry_msgs/TwistStamped": "98d34b0043a2093cf9d9345ab6eef12e",
    "nav_msgs/Odometry": "cd5e73d190d741a2f92e81eda573aca7",
    "sensor_msgs/JointState": "3066dcd76a6cfaef579bd0f34173e9fd",
    "sensor_msgs/Image": "060021388200f6f0f447d0fcd9c64743",
    "sensor_msgs/CompressedImage": "8f7a12909da2c9d3332d540a0977563f",
    "sensor_msgs/CameraInfo": "c9a58c1b0b154e0e6da7578cb991d214",
}


@pytest.mark.parametrize("name", sorted(CONTROL_MSGS_MD5))
def test_control_msgs_md5_matches_upstream(name: str) -> None:
    cls = getattr(tmsgs.control_msgs(), name)
    assert cls._type == f"control_msgs/{name}"
    assert cls._md5sum == CONTROL_MSGS_MD5[name]


@pytest.mark.parametrize("full", sorted(EXTRA_MD5))
def test_debian_dependency_md5(full: str) -> None:
    import importlib

    pkg, name = full.split("/")
    assert getattr(importlib.import_module(f"{pkg}.msg"), name)._md5sum == EXTRA_MD5[full]


def test_constants_and_field_order() -> None:
    cm = tmsgs.control_msgs()
    r = cm.FollowJointTrajectoryResult
    assert (r.SUCCESSFUL, r.INVALID_GOAL, r.INVALID_JOINTS, r.OLD_HEADER_TIMESTAMP,
            r.PATH_TOLERANCE_VIOLATED, r.GOAL_TOLERANCE_VIOLATED) == (0, -1, -2, -3, -4, -5)
    assert r.__slots__ == ["error_code", "error_string"]
    assert cm.JointTrajectoryControllerState.__slots__ == ["header", "joint_names", "desired", "actual", "error"]
    assert cm.FollowJointTrajectoryGoal.__slots__ == ["trajectory", "path_tolerance", "goal_tolerance",
                                                       "goal_time_tolerance"]


def test_services_generated() -> None:
    mux = tmsgs.mux_select_srv()
    assert mux._type == "topic_tools/MuxSelect"
    assert mux._request_class.__slots__ == ["topic"] and mux._response_class.__slots__ == ["prev_topic"]
    q = tmsgs.control_srvs().QueryTrajectoryState
    assert q._response_class.__slots__ == ["name", "position", "velocity", "acceleration"]


def _roundtrip(msg):
    buf = io.BytesIO()
    msg.serialize(buf)
    out = type(msg)()
    out.deserialize(buf.getvalue())
    return out


def test_serialization_roundtrip() -> None:
    import genpy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    cm = tmsgs.control_msgs()
    st = cm.JointTrajectoryControllerState()
    st.header.stamp = genpy.Time(12, 345)
    st.header.frame_id = "torso_lift_link"
    st.joint_names = ["a", "b"]
    st.desired = JointTrajectoryPoint(positions=[0.1, -0.2], velocities=[0.0, 1.5],
                                      time_from_start=genpy.Duration(0, 5000))
    st.actual.positions = [0.05, -0.1]
    st.error.positions = [0.05, -0.1]
    back = _roundtrip(st)
    assert back.joint_names == ["a", "b"] and back.header.frame_id == "torso_lift_link"
    assert list(back.desired.positions) == [0.1, -0.2] and list(back.desired.velocities) == [0.0, 1.5]
    assert back.desired.time_from_start == genpy.Duration(0, 5000) and back.header.stamp == genpy.Time(12, 345)

    goal = cm.FollowJointTrajectoryActionGoal()
    goal.goal_id.id = "g1"
    goal.goal.trajectory = JointTrajectory(joint_names=["j"], points=[JointTrajectoryPoint(positions=[1.0])])
    goal.goal.goal_tolerance = [cm.JointTolerance(name="j", position=0.02, velocity=-1, acceleration=0)]
    goal.goal.goal_time_tolerance = genpy.Duration(0, 600_000_000)
    back = _roundtrip(goal)
    assert back.goal_id.id == "g1" and back.goal.trajectory.points[0].positions == (1.0,)
    assert back.goal.goal_tolerance[0].name == "j" and back.goal.goal_tolerance[0].velocity == -1
    res = _roundtrip(cm.FollowJointTrajectoryResult(error_code=-2, error_string="unknown joint x"))
    assert (res.error_code, res.error_string) == (-2, "unknown joint x")
    g = _roundtrip(cm.GripperCommandGoal(command=cm.GripperCommand(position=0.05, max_effort=10.0)))
    assert (g.command.position, g.command.max_effort) == (0.05, 10.0)


def test_rosbags_written_bag_reads_back_with_debian_rosbag(tmp_path) -> None:
    """A bag written by the `rosbags` library (as the test data scripts do) with the control_msgs text
    from our generated class reads back into the generated class with Debian's rosbag."""
    import rosbag
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    cm = tmsgs.control_msgs()
    text = cm.JointTrajectoryControllerState._full_text.split("=" * 80)[0]
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(text, "control_msgs/msg/JointTrajectoryControllerState"))
    State = store.types["control_msgs/msg/JointTrajectoryControllerState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    Dur = store.types["builtin_interfaces/msg/Duration"]
    Point = store.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    import numpy as np

    def point(p):
        return Point(positions=np.array(p, float), velocities=np.array([], float),
                     accelerations=np.array([], float), effort=np.array([], float),
                     time_from_start=Dur(sec=0, nanosec=0))

    path = tmp_path / "state.bag"
    with Writer(path) as w:
        conn = w.add_connection("/arm_left_controller/state", State.__msgtype__, typestore=store)
        assert conn.digest == "10817c60c2486ef6b33e97dcd87f4474"
        for i in range(3):
            msg = State(header=Header(seq=i, stamp=Time(sec=100 + i, nanosec=0), frame_id=""),
                        joint_names=["arm_left_1_joint", "arm_left_2_joint"],
                        desired=point([0.1 * i, 0.2]), actual=point([0.1 * i, 0.19]), error=point([0.0, 0.01]))
            w.write(conn, (100 + i) * 10**9, store.serialize_ros1(msg, State.__msgtype__))

    with rosbag.Bag(str(path)) as bag:
        info = bag.get_type_and_topic_info()
        assert info.topics["/arm_left_controller/state"].msg_type == "control_msgs/JointTrajectoryControllerState"
        msgs = [m for _, m, _ in bag.read_messages(raw=False)]
    assert len(msgs) == 3
    # rosbag builds classes from the bag's own definition; the generated class must accept the same bytes.
    for i, m in enumerate(msgs):
        assert m._md5sum == cm.JointTrajectoryControllerState._md5sum
        buf = io.BytesIO()
        m.serialize(buf)
        ours = cm.JointTrajectoryControllerState().deserialize(buf.getvalue())
        assert ours.joint_names == ["arm_left_1_joint", "arm_left_2_joint"]
        assert ours.actual.positions == pytest.approx((0.1 * i, 0.19))
        assert ours.header.stamp.secs == 100 + i


def test_generate_into_fresh_dir_and_import_from_it(tmp_path) -> None:
    out = tmp_path / "gen"
    r = subprocess.run([sys.executable, "-m", "telemoma.msgs.generate", "--out", str(out), "--force"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "control_msgs: generated 25 types" in r.stdout
    root = out / "control_msgs"
    code = ("import control_msgs.msg as c; print(c.__file__); "
            "print(c.FollowJointTrajectoryAction._md5sum)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, PYTHONPATH=str(root)))
    assert r.returncode == 0, r.stderr
    file_, md5 = r.stdout.split()
    assert file_.startswith(str(root)) and md5 == CONTROL_MSGS_MD5["FollowJointTrajectoryAction"]


def test_subprocess_without_telemoma_import_sees_control_msgs() -> None:
    """The .pth written by generate makes `import control_msgs.msg` work in any venv process."""
    r = subprocess.run([sys.executable, "-c", "import control_msgs.msg, topic_tools.srv; print('ok')"],
                       capture_output=True, text=True, timeout=60, cwd="/")
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_missing_generation_gives_actionable_error(monkeypatch) -> None:
    monkeypatch.setattr(tmsgs, "SOURCES", {})
    with pytest.raises(tmsgs.MessagesNotGenerated, match="make setup"):
        tmsgs.control_msgs()


def test_malformed_action_definition_is_reported(tmp_path) -> None:
    from telemoma.msgs.generate import GenerationError, expand_action

    with pytest.raises(GenerationError, match="goal --- result --- feedback"):
        expand_action("Bad", "int32 a\n---\nint32 b\n")


def test_generate_help() -> None:
    r = subprocess.run([sys.executable, "-m", "telemoma.msgs.generate", "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "--out" in r.stdout and "--quiet" in r.stdout


def test_an_installed_control_msgs_is_not_shadowed(tmp_path) -> None:
    """On a robot PC with a real control_msgs on the path, `import telemoma.msgs` keeps it, and
    generate skips the package instead of writing a shadow copy."""
    fake = tmp_path / "site" / "control_msgs" / "msg"
    fake.mkdir(parents=True)
    (fake.parent / "__init__.py").write_text("")
    (fake / "__init__.py").write_text("REAL = True\n")
    code = ("import telemoma.msgs as m, control_msgs.msg as c; "
            "print(m.SOURCES['control_msgs']); print(getattr(c, 'REAL', False))")
    env = dict(os.environ, PYTHONPATH=str(tmp_path / "site"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0, r.stderr
    where, real = r.stdout.split()
    assert where == str(tmp_path / "site" / "control_msgs") and real == "True"
    out = tmp_path / "gen"
    r = subprocess.run([sys.executable, "-m", "telemoma.msgs.generate", "--out", str(out)],
                       capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode == 0, r.stderr
    assert "control_msgs: using the installed package" in r.stdout
    assert not (out / "control_msgs").exists() and (out / "topic_tools" / "topic_tools" / "srv").is_dir()
