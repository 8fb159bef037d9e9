"""A recorded scripted session on the simulator, shared by the record/export/replay tests.

`record_session(procs, tmp)` starts `telemoma sim --robot tiago --camera` and `telemoma teleop` with a
scripted device and `--record DIR`; episode 1 starts with the session, the test ends it as a success
over ROS (/telemoma/episode/success), starts episode 2 and ends it as a failure, then stops teleop.
"""

import os
import signal
import time

from conftest import wait_for

SCRIPTED = """description: scripted arms + base for the recording tests
devices:
  script:
    type: scripted
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      rate_hz: 50
      arm_velocity: [0.03, 0.0, 0.02, 0.0, 0.0, 0.1]
      base_twist: [0.1, 0.0, 0.2]
      torso_velocity: 0.01
      gripper_period: 3.0
"""


def call(event: str) -> str:
    import rospy
    from std_srvs.srv import Trigger

    name = f"/telemoma/episode/{event}"
    rospy.wait_for_service(name, timeout=30)
    r = rospy.ServiceProxy(name, Trigger)()
    assert r.success, f"{event}: {r.message}"
    return r.message


def bags(directory: str):
    return sorted(f for f in os.listdir(directory) if f.endswith(".bag") and not f.endswith(".active.bag"))


def start_sim(procs, robot: str = "tiago"):
    import rospy

    sim = procs.telemoma("sim", "--robot", robot, "--camera")
    wait_for(lambda: any(t == "/xtion/rgb/image_raw/compressed" for t, _ in rospy.get_published_topics()),
             timeout=60, interval=0.2, what="the simulator's camera topics")
    return sim


def record_session(procs, directory: str, config_path: str, episode_s: float = 2.5):
    with open(config_path, "w") as f:
        f.write(SCRIPTED)
    start_sim(procs)
    tele = procs.telemoma("teleop", "--robot", "tiago", "--config", config_path, "--record", directory,
                          "--task", "wave", "--operator", "test rig")
    wait_for(lambda: os.path.exists(os.path.join(directory, "episode_0001.active.bag")), timeout=60,
             interval=0.1, what="episode 1 to start")
    import rospy
    from std_msgs.msg import String

    status = rospy.wait_for_message("/telemoma/episode/status", String, timeout=30).data
    assert "recording episode 1" in status, status
    time.sleep(episode_s)  # the episode's length: a recording needs time to pass
    call("success")
    wait_for(lambda: "episode_0001.bag" in bags(directory), timeout=30, interval=0.1, what="episode 1 saved")
    call("start")
    time.sleep(episode_s)
    call("failure")
    wait_for(lambda: "episode_0002.bag" in bags(directory), timeout=30, interval=0.1, what="episode 2 saved")
    os.killpg(tele.pid, signal.SIGINT)
    out, _ = tele.communicate(timeout=30)
    assert tele.returncode == 0, out[-3000:]
    return out
