"""The ROS node and the bounded start-up check of the ROS graph (what a robot interface needs
before it can command the robot)."""

import os
import time
from dataclasses import dataclass
from typing import Dict, Iterable, List, Sequence, Set, Tuple

from ..rosnode import init_node
from .base import RobotError


def ensure_node(name: str = "telemoma_teleop", anonymous: bool = False) -> str:
    """Initialise this process's rospy node once (rospy allows one); returns the node name. The name
    is stable unless `anonymous` (or `__name:=` on the command line)."""
    import rospy

    if not rospy.core.is_initialized():
        check_master()
        # disable_signals: the teleop session owns SIGINT/SIGTERM so it can stop the base first.
        init_node(name, anonymous=anonymous, disable_signals=True)
    return rospy.get_name()


def master_uri() -> str:
    return os.environ.get("ROS_MASTER_URI", "http://localhost:11311")


def check_master(timeout: float = 3.0) -> None:
    import rosgraph

    deadline = time.monotonic() + timeout
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RobotError(f"no ROS master at ROS_MASTER_URI={master_uri()}: is the simulator or robot "
                             "running (roscore, `telemoma sim --robot R`)?")
        time.sleep(0.1)


@dataclass(frozen=True)
class Requirement:
    """Something on the ROS graph a robot interface needs before it can command the robot.

    kind: "command" (a topic someone subscribes to), "state" (a topic someone publishes),
    "action" (an action server: `<name>/goal` subscribed and `<name>/status` published),
    "service" (a ROS service).
    """

    kind: str
    name: str

    def describe(self) -> str:
        what = {"command": "command topic", "state": "state topic", "action": "action server",
                "service": "service"}[self.kind]
        return f"{what} {self.name}"


def _node_name() -> str:
    import rospy

    return rospy.get_name() if rospy.core.is_initialized() else "/telemoma_probe"


def _graph() -> Tuple[Dict[str, Set[str]], Dict[str, Set[str]], Set[str]]:
    import rosgraph

    me = _node_name()
    pubs, subs, srvs = rosgraph.Master(me).getSystemState()
    mine = {me}
    # a controller publishes something of its own (state, odometry, action status); a node that only
    # listens (rostopic echo, rosbag record, a monitor) publishes nothing but /rosout: not a controller
    talkers = {n for t, ns in pubs if t != "/rosout" for n in ns}
    return ({t: set(n) - mine for t, n in pubs}, {t: (set(n) & talkers) - mine for t, n in subs},
            {t for t, _ in srvs})


def missing(requirements: Iterable[Requirement]) -> List[Requirement]:
    pubs, subs, srvs = _graph()
    out = []
    for r in requirements:
        if r.kind == "command":
            ok = bool(subs.get(r.name))
        elif r.kind == "state":
            ok = bool(pubs.get(r.name))
        elif r.kind == "service":
            ok = r.name in srvs
        else:
            ok = bool(subs.get(r.name + "/goal")) and bool(pubs.get(r.name + "/status"))
        if not ok:
            out.append(r)
    return out


def wait_for_graph(requirements: Sequence[Requirement], timeout: float, robot: str) -> None:
    """Wait until every requirement is on the graph, or raise RobotError naming the missing ones."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            gone = missing(requirements)
        except OSError as exc:
            raise RobotError(f"lost the ROS master at ROS_MASTER_URI={master_uri()}: {exc}") from exc
        if not gone:
            return
        if time.monotonic() > deadline:
            names = "; ".join(r.describe() for r in gone)
            raise RobotError(f"{robot}: after {timeout:.1f} s these did not appear: {names}. Is the simulator "
                             f"(`telemoma sim --robot {robot}`) or the robot running? ROS_MASTER_URI={master_uri()}")
        time.sleep(0.05)
