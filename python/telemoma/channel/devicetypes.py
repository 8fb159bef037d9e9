"""The device-capability table: which device types exist and which parts each may drive.

The channel checks assignments against it (`telemoma teleop --check` needs no device code);
device modules register their implementation against these kinds (devices/registry.py).
"""

from dataclasses import dataclass
from typing import Dict, FrozenSet

from .schema import ARM_PARTS, GRIPPER_PARTS

ARMS_HANDS = frozenset(ARM_PARTS + GRIPPER_PARTS)
WHOLE_BODY = ARMS_HANDS | {"base", "torso"}


@dataclass(frozen=True)
class DeviceCapability:
    kind: str
    drives: FrozenSet[str]  # empty: a safety-only device
    summary: str


CAPABILITIES: Dict[str, DeviceCapability] = {
    c.kind: c
    for c in (
        DeviceCapability("vr", WHOLE_BODY, "HTC Vive / Meta Quest controllers through SteamVR (OpenVR)"),
        DeviceCapability("quest_web", WHOLE_BODY, "Meta Quest controllers through WebXR in the Quest's browser"),
        DeviceCapability("vision", WHOLE_BODY, "one RGB-D camera watching the operator (MediaPipe holistic)"),
        DeviceCapability("keyboard", WHOLE_BODY | {"head"}, "terminal keyboard (works over SSH)"),
        DeviceCapability("spacemouse", WHOLE_BODY, "3Dconnexion SpaceMouse, mode switching between parts"),
        DeviceCapability("phone", ARMS_HANDS,
                         "a mobile phone's browser (WebXR / device orientation) over a secure WebSocket"),
        DeviceCapability("can", frozenset(), "CAN-bus e-stop box / deadman pedal (python-can)"),
        DeviceCapability("scripted", WHOLE_BODY | {"head"}, "a scripted motion profile (tests, demos, benchmarks)"),
    )
}
