"""The robot side of the robot protocol: robots implement `channel.robot.RobotInterface`."""

from ..channel.robot import RobotInterface
from ..errors import TelemomaError


class RobotError(TelemomaError, RuntimeError):
    """The robot cannot be reached or commanded; the message says what to check."""


__all__ = ["RobotError", "RobotInterface"]
