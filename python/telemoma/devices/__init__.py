"""Human interfaces: one module per device, each a parser from its signals to channel samples."""

from .base import Device, DeviceError, Probe
from .registry import DEVICE_TYPES, device_class, device_type

__all__ = ["DEVICE_TYPES", "Device", "DeviceError", "Probe", "device_class", "device_type"]
