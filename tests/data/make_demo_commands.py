"""Record the controller commands that the bundled demo session produces on the simulated Tiago++
(tests/data/demo_commands_tiago.bag), the reference of tests/test_regression_demo.py.

The recorded VR stream (demo_session.bag) is replayed at 2x through the VR parser, the channel and
the Tiago++ interface into `telemoma sim --robot tiago`; a subscriber in the same node records
every command on the arm, torso, gripper and base topics. The bag is written with Debian's rosbag,
message time = seconds since the session started (plus T0).

Run: .venv/bin/python tests/data/make_demo_commands.py   (starts its own roscore and simulator)
"""

import dataclasses
import os
import sys
import threading
import time
from typing import Dict, List, Tuple

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "demo_commands_tiago.bag")
REPLAY_RATE = 2.0
T0 = 1000.0
TOPICS = {
    "/arm_left_controller/safe_command": "trajectory_msgs/JointTrajectory",
    "/arm_right_controller/safe_command": "trajectory_msgs/JointTrajectory",
    "/torso_controller/safe_command": "trajectory_msgs/JointTrajectory",
    "/gripper_left_controller/command": "trajectory_msgs/JointTrajectory",
    "/gripper_right_controller/command": "trajectory_msgs/JointTrajectory",
    "/key_vel": "geometry_msgs/Twist",
}

Recording = Dict[str, List[Tuple[float, object]]]  # topic -> [(s since start, message)]


def record(robot_name: str = "tiago", connect_timeout: float = 20.0) -> Recording:
    """Run the demo session against a running simulator (rospy initialised); return the commands."""
    import rospy
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import JointTrajectory

    from telemoma.channel.assignment import load_assignment
    from telemoma.robots import create_robot, load_profile
    from telemoma.teleop import TeleopSession, resolve_bag_paths

    types = {"trajectory_msgs/JointTrajectory": JointTrajectory, "geometry_msgs/Twist": Twist}
    out: Recording = {t: [] for t in TOPICS}
    lock = threading.Lock()
    t_start = [0.0]

    def keep(topic: str):
        def cb(msg) -> None:
            with lock:
                if t_start[0] > 0:
                    out[topic].append((time.monotonic() - t_start[0], msg))
        return cb

    subs = [rospy.Subscriber(t, types[typ], keep(t), queue_size=1000) for t, typ in TOPICS.items()]
    profile = load_profile(robot_name)
    a = resolve_bag_paths(load_assignment("demo_vr"))
    a = dataclasses.replace(a, devices={n: dataclasses.replace(s, params=dict(s.params, rate=REPLAY_RATE))
                                        for n, s in a.devices.items()})
    robot = create_robot(profile, connect_timeout_s=connect_timeout)
    session = TeleopSession(a, profile, robot)
    robot.start()  # creates the command publishers (session.start() will not start it twice)
    deadline = time.monotonic() + connect_timeout
    while any(s.get_num_connections() == 0 for s in subs) and time.monotonic() < deadline:
        time.sleep(0.05)  # the recording subscribers must be connected before the first command
    try:
        with lock:
            t_start[0] = time.monotonic()
        session.start()
        duration = max(r.duration for r in session.replayers) + 1.0
        session.run(duration=duration)
    finally:
        session.stop()
        time.sleep(0.3)
        for s in subs:
            s.unregister()
    return out


def main() -> int:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "python"))
    import rosbag
    import rospy

    from telemoma.robots.ros_io import ensure_node
    from telemoma.robots.stack import SimStack

    with SimStack("tiago"):
        ensure_node("telemoma_record")
        rec = record("tiago")
        rospy.signal_shutdown("recorded")
    with rosbag.Bag(OUT, "w", compression="bz2") as bag:
        for topic, items in rec.items():
            for t, msg in items:
                bag.write(topic, msg, rospy.Time.from_sec(T0 + t))
    counts = ", ".join(f"{t} {len(v)}" for t, v in rec.items())
    print(f"wrote {OUT} ({os.path.getsize(OUT) / 1e3:.0f} kB): {counts}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
