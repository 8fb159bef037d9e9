"""The interface every robot implements: consolidated action in, observation out."""

import abc
from typing import Optional

from ..channel.schema import Action, Observation
from .profile import RobotProfile


class RobotError(RuntimeError):
    """The robot cannot be reached or commanded; the message says what to check."""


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
