"""The parameters of the hand-held tracker mapping (VR controllers, Quest in its browser, phone),
declared once: the devices' schemas, `telemoma devices --params` and the README come from here."""

from dataclasses import dataclass, field
from typing import Any, Mapping, Tuple

from ..config.fields import make, schema_of
from ..config.fields import param as p
from ..config.params import Rule, Schema


@dataclass(frozen=True)
class ArmMappingParams:
    gain: float = p(1.0, lo=0.0, hi=10.0, help="robot metres per hand metre")
    rot_gain: float = p(1.0, lo=0.0, hi=5.0, help="robot radians per hand radian")
    pose_timeout: float = p(0.25, lo=0.02, hi=5.0, help="s without a pose while engaged: re-anchor on the next")
    max_jump_m: float = p(0.15, lo=0.001, hi=0.4, help="a larger per-frame hand jump is a tracking glitch (m)")
    max_jump_rad: float = p(1.0, lo=0.01, hi=3.0, help="a larger per-frame hand rotation is a glitch (rad)")


@dataclass(frozen=True)
class VRMappingParams:
    arm: ArmMappingParams = field(default_factory=ArmMappingParams)
    gripper_mode: str = p("proportional", choices=("proportional", "toggle"),
                          help="trigger -> opening (proportional) or a toggle on each press")
    grip_threshold: float = p(0.5, lo=0.05, hi=1.0, help="grip axis value that counts as held")
    trigger_press: float = p(0.6, lo=0.05, hi=1.0, help="toggle mode: trigger value of a press")
    trigger_release: float = p(0.4, lo=0.0, hi=0.95, help="toggle mode: trigger value of a release")
    stick_deadzone: float = p(0.15, lo=0.0, hi=0.9, help="stick dead zone (fraction of full deflection)")
    base_max_vel: Tuple[float, float, float] = p((0.3, 0.3, 0.6), lo=0.0, hi=2.0,
                                                 help="full stick: vx, vy (m/s), wz (rad/s)")
    torso_speed: float = p(0.05, lo=0.0, hi=0.5, help="m/s at full right stick")
    joy_timeout: float = p(0.25, lo=0.02, hi=5.0, help="s: an older grip/stick reading counts as released")


ARM_MAPPING = schema_of(ArmMappingParams)
_VR_ONLY = schema_of(VRMappingParams, rules=[
    Rule("trigger_release", "must be below trigger_press", lambda v: v["trigger_release"] < v["trigger_press"])])
# The flat params of a VR-like device: the arm mapping's keys sit next to the rest (gain, gripper_mode, ...).
VR_MAPPING: Schema = ARM_MAPPING + _VR_ONLY.only(n for n in _VR_ONLY.params if n != "arm")


def arm_mapping(values: Mapping[str, Any]) -> ArmMappingParams:
    """The arm mapping from a device's validated params."""
    return make(ArmMappingParams, values)


def vr_mapping(values: Mapping[str, Any]) -> VRMappingParams:
    """The whole VR mapping from a device's validated params (see VR_MAPPING)."""
    return make(VRMappingParams, dict(values, arm=arm_mapping(values)))
