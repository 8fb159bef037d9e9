"""The robot protocol the control loop drives: consolidated action in, observation out.

Robots (robots/) implement it; the channel and the loop only ever see this interface.
"""

import abc
from typing import Optional

from .profile import RobotProfile
from .schema import Action, Observation


class RobotInterface(abc.ABC):
    def __init__(self, profile: RobotProfile) -> None:
        self.profile = profile

    @abc.abstractmethod
    def start(self) -> None:
        """Connect (subscribe, wait for the first state) or raise RobotError."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Stop the robot (zero base twist, hold arms) and disconnect; safe to call twice."""

    @abc.abstractmethod
    def observe(self) -> Optional[Observation]:
        """The newest observation, or None before the first state arrived."""

    @abc.abstractmethod
    def apply(self, action: Action) -> None:
        """Send one tick's consolidated action to the robot's controllers."""
