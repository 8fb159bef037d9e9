"""The robot interfaces' ROS I/O, by job (this module only gathers the names for callers):
graph checks (graph.py), transports (transport.py, nonblocking.py, offline.py), writers
(writers.py), readers (readers.py), the send-rate policy (rate_policy.py) and message conversion
(conversion.py)."""

from .conversion import odometry_to_arrays, relative_pose, set_point, trajectory_msg, twist_to  # noqa: F401
from .graph import Requirement, ensure_node, master_uri, missing, wait_for_graph  # noqa: F401
from .rate_policy import Throttled  # noqa: F401
from .readers import JointStateReader, OdometryReader, ResultWatch  # noqa: F401
from .transport import PUBLISH_MODES, RosTransport  # noqa: F401
from .writers import (  # noqa: F401
    GripperActionWriter,
    TrajectoryActionWriter,
    TrajectoryWriter,
    TwistWriter,
)
