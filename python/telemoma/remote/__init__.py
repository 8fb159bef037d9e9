"""Remote teleoperation: the robot side (`telemoma remote serve`) owns the channel's safety; the
operator side (`telemoma teleop --remote wss://HOST:PORT`) runs the devices and sends one consolidated
action per tick over a TLS WebSocket (docs/remote.md)."""

DEFAULT_PORT = 8765
