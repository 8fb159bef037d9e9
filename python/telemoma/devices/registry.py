"""Device implementations, registered against the channel's device-capability table.

The channel owns which device types exist and which parts each may drive
(channel/devicetypes.py); this table says which module implements each, imported only when a
device is built, so a configuration can be validated without importing heavy device code
(MediaPipe, OpenVR).
"""

import importlib
from dataclasses import dataclass
from typing import Any, Dict, FrozenSet, Tuple, Type

from ..channel.devicetypes import CAPABILITIES

# kind -> (python module relative to telemoma.devices, class)
IMPLEMENTATIONS: Dict[str, Tuple[str, str]] = {
    "vr": ("vr", "OpenVRDevice"),
    "quest_web": ("quest_web", "QuestWebDevice"),
    "vision": ("vision.device", "VisionDevice"),
    "keyboard": ("keyboard", "KeyboardDevice"),
    "spacemouse": ("spacemouse", "SpaceMouseDevice"),
    "phone": ("phone", "PhoneDevice"),
    "can": ("can_safety", "CanSafetyDevice"),
    "scripted": ("scripted", "ScriptedDevice"),
}


@dataclass(frozen=True)
class DeviceType:
    kind: str
    module: str  # python module, relative to telemoma.devices
    cls: str
    drives: FrozenSet[str]
    summary: str


DEVICE_TYPES: Dict[str, DeviceType] = {
    kind: DeviceType(kind, mod, cls, CAPABILITIES[kind].drives, CAPABILITIES[kind].summary)
    for kind, (mod, cls) in IMPLEMENTATIONS.items()
}
assert set(DEVICE_TYPES) == set(CAPABILITIES), "every device capability needs an implementation"


def device_type(kind: str) -> DeviceType:
    try:
        return DEVICE_TYPES[kind]
    except KeyError:
        raise KeyError(f"unknown device type {kind!r}; known: {', '.join(sorted(DEVICE_TYPES))}") from None


def device_class(kind: str) -> Type[Any]:
    t = device_type(kind)
    mod = importlib.import_module(f"telemoma.devices.{t.module}")
    return getattr(mod, t.cls)
