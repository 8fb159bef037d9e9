"""Device types known to configurations.

Kept as static data so a configuration can be validated (`telemoma teleop --check`) without
importing heavy device code (MediaPipe, OpenVR). A device module registers under its `kind`.
"""

import importlib
from dataclasses import dataclass
from typing import Dict, FrozenSet, Type

from ..channel.schema import ARM_PARTS, GRIPPER_PARTS

_ARMS_HANDS = frozenset(ARM_PARTS + GRIPPER_PARTS)
_WHOLE_BODY = _ARMS_HANDS | {"base", "torso"}


@dataclass(frozen=True)
class DeviceType:
    kind: str
    module: str  # python module, relative to telemoma.devices
    cls: str
    drives: FrozenSet[str]
    summary: str


DEVICE_TYPES: Dict[str, DeviceType] = {
    t.kind: t
    for t in (
        DeviceType("vr", "vr", "OpenVRDevice", _WHOLE_BODY,
                   "HTC Vive / Meta Quest controllers through SteamVR (OpenVR)"),
        DeviceType("quest_web", "quest_web", "QuestWebDevice", _WHOLE_BODY,
                   "Meta Quest controllers through WebXR in the Quest's browser"),
        DeviceType("vision", "vision.device", "VisionDevice", _WHOLE_BODY,
                   "one RGB-D camera watching the operator (MediaPipe holistic)"),
        DeviceType("keyboard", "keyboard", "KeyboardDevice", _WHOLE_BODY | {"head"},
                   "terminal keyboard (works over SSH)"),
        DeviceType("spacemouse", "spacemouse", "SpaceMouseDevice", _WHOLE_BODY,
                   "3Dconnexion SpaceMouse, mode switching between parts"),
        DeviceType("phone", "phone", "PhoneDevice", _ARMS_HANDS,
                   "a mobile phone's browser (WebXR / device orientation) over a secure WebSocket"),
        DeviceType("can", "can_safety", "CanSafetyDevice", frozenset(),
                   "CAN-bus e-stop box / deadman pedal (python-can)"),
        DeviceType("scripted", "scripted", "ScriptedDevice", _WHOLE_BODY | {"head"},
                   "a scripted motion profile (tests, demos, benchmarks)"),
    )
}


def device_type(kind: str) -> DeviceType:
    try:
        return DEVICE_TYPES[kind]
    except KeyError:
        raise KeyError(f"unknown device type {kind!r}; known: {', '.join(sorted(DEVICE_TYPES))}") from None


def device_class(kind: str) -> Type:
    t = device_type(kind)
    mod = importlib.import_module(f"telemoma.devices.{t.module}")
    return getattr(mod, t.cls)
