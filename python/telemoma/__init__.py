"""TeleMoMa: modular whole-body teleoperation for mobile manipulators on ROS 1."""

__version__ = "0.1.0"
