"""How the robot interface's writers and readers reach the robot: `RosTransport` (rospy topics,
services and parameters, live) or `offline.OfflineTransport` (an in-memory bus recording every
command, for the deterministic offline replay). Writers and readers only ever talk to a transport,
so the same per-part controllers run in both.

Publishing never waits on a peer. `publish: nonblocking` (the default) sends from the control thread
without blocking (nonblocking.NonBlockingPublisher): a subscriber that stops reading has its
messages skipped, and is reported, while the others keep getting theirs. `publish: threads` hands
each message to rospy's per-connection writer threads (queue of one); it costs a thread switch per
message on the hot path.
"""

import logging
import warnings
from typing import Any, Callable, Optional, Sequence

from .. import clock as _clock
from .graph import Requirement, wait_for_graph

log = logging.getLogger("telemoma.robot.transport")

PUBLISH_MODES = ("nonblocking", "threads")


class RosTransport:
    """Live ROS 1 I/O through rospy; its clock stamps state arrival and drives the rate policies."""

    offline = False

    def __init__(self, publish: str = "nonblocking", clock: Optional[_clock.Clock] = None) -> None:
        if publish not in PUBLISH_MODES:
            raise ValueError(f"publish mode must be one of {list(PUBLISH_MODES)}, got {publish!r}")
        self.publish_mode = publish
        self.clock = _clock.resolve(clock)

    def connect(self, node_name: str) -> None:
        """Initialise this process's rospy node (once)."""
        from .graph import ensure_node

        ensure_node(node_name)

    # -- topics
    def publisher(self, topic: str, msg_type: type) -> Any:
        import rospy

        if self.publish_mode == "threads":
            return rospy.Publisher(topic, msg_type, queue_size=1, tcp_nodelay=True)
        from .nonblocking import NonBlockingPublisher

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SyntaxWarning)  # rospy's hint to pass a queue_size
            pub = rospy.Publisher(topic, msg_type, queue_size=None, tcp_nodelay=True)
        return NonBlockingPublisher(pub, self.clock)

    def subscriber(self, topic: str, msg_type: type, callback: Callable[[Any], None], queue_size: int = 1) -> Any:
        import rospy

        return rospy.Subscriber(topic, msg_type, callback, queue_size=queue_size, tcp_nodelay=True)

    def service(self, name: str, srv_type: type) -> Callable[..., Any]:
        import rospy

        return rospy.ServiceProxy(name, srv_type)

    # -- identity and time
    def node_name(self) -> str:
        import rospy

        return rospy.get_name()

    def stamp(self) -> Any:
        """A header stamp (ROS time: wall time, or /clock under use_sim_time)."""
        import rospy

        return rospy.Time.now()

    # -- start-up
    def wait_for(self, requirements: Sequence[Requirement], timeout: float, robot: str) -> None:
        """The graph check on the names after remapping (what rospy's publishers and subscribers use)."""
        import dataclasses

        import rospy

        wait_for_graph([dataclasses.replace(r, name=rospy.resolve_name(r.name)) for r in requirements], timeout,
                       robot)

    def description(self, param: str) -> Optional[str]:
        """The robot description from the parameter server, or None when it has none."""
        import rospy

        try:
            if rospy.has_param(param):
                value = rospy.get_param(param)
                if isinstance(value, str) and value.strip():
                    return value
        except (OSError, rospy.ROSException) as exc:
            log.warning("cannot read %s (%s); using the bundled description", param, exc)
        return None
