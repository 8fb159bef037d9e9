"""Devices' thread lifecycle: `Worker` and `Retry` live in telemoma.lifecycle (the simulator and the
demo use them too); re-exported here so a device module imports them from its own package."""

from ..lifecycle import JOIN_TIMEOUT_S, Retry, Worker

__all__ = ["JOIN_TIMEOUT_S", "Retry", "Worker"]
