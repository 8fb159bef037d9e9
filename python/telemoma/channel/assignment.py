"""Which device drives which body part, loaded from a YAML file in configs/.

    rate_hz: 100                # optional control-loop rate
    devices:
      vr:                       # a name of your choosing
        type: vr                # a device type (telemoma devices --types)
        parts: [left_arm, right_arm, left_gripper, right_gripper]
        params: {gain: 1.0}     # device-specific (telemoma devices --params TYPE), checked by the device
      cam:
        type: vision
        parts: [base, torso]

Errors (unknown type, unknown part, a part assigned twice, a device that cannot drive a part) are
raised at load time with the file and line.
"""

import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from ..config import ConfigError, LoadedYaml, load_yaml
from ..paths import configs_dir
from .devicetypes import CAPABILITIES as DEVICE_TYPES
from .schema import PARTS


@dataclass(frozen=True)
class DeviceSpec:
    name: str
    kind: str
    parts: Tuple[str, ...]
    params: Dict[str, Any]
    where: str  # file:line of the device entry
    source: Optional[LoadedYaml] = field(default=None, compare=False, repr=False)  # the file it came from

    def where_of(self, *keys: Any) -> str:
        """file:line of a value inside this device's entry (("params", "gain")), else of the entry."""
        if self.source is None:
            return self.where
        return self.source.where("devices", self.name, *keys)


@dataclass
class Assignment:
    path: str
    devices: Dict[str, DeviceSpec]
    owner: Dict[str, str]  # part -> device name
    rate_hz: float = 100.0
    description: str = ""
    safety_devices: List[str] = field(default_factory=list)

    def device_for(self, part: str) -> Optional[str]:
        return self.owner.get(part)


def resolve_config(name_or_path: str) -> str:
    """A config given by name (`vr_hands_vision_base`) or by path."""
    if os.path.isfile(name_or_path):
        return name_or_path
    cand = os.path.join(configs_dir(), name_or_path if name_or_path.endswith(".yaml") else name_or_path + ".yaml")
    if os.path.isfile(cand):
        return cand
    known = sorted(f[:-5] for f in os.listdir(configs_dir()) if f.endswith(".yaml"))
    raise ConfigError(f"{name_or_path}: no such configuration file or name; known names: {', '.join(known)}")


def _parse(y: LoadedYaml) -> Assignment:
    d = y.data
    if not isinstance(d, dict):
        raise y.error("a teleoperation config must be a mapping with a 'devices' key")
    allowed = {"devices", "rate_hz", "description"}
    for k in d:
        if k not in allowed:
            raise y.error(f"unknown key {k!r}; allowed: {', '.join(sorted(allowed))}", k)
    rate = d.get("rate_hz", 100.0)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 1.0 <= rate <= 1000.0:
        raise y.error(f"rate_hz: expected a number in [1, 1000], got {rate!r}", "rate_hz")
    devs = d.get("devices")
    if not isinstance(devs, dict) or not devs:
        raise y.error("devices: expected a non-empty mapping of device name -> {type, parts, params}", "devices")
    specs: Dict[str, DeviceSpec] = {}
    owner: Dict[str, str] = {}
    safety: List[str] = []
    for name, spec in devs.items():
        at = ("devices", name)
        if not isinstance(name, str) or not name.replace("_", "").replace("-", "").isalnum():
            raise y.error(f"device name {name!r}: use letters, digits, '_' or '-'", *at)
        if not isinstance(spec, dict):
            raise y.error(f"device {name!r}: expected a mapping with type, parts and params", *at)
        for k in spec:
            if k not in ("type", "parts", "params"):
                raise y.error(f"device {name!r}: unknown key {k!r}; allowed: type, parts, params", *at, k)
        kind = spec.get("type")
        if kind not in DEVICE_TYPES:
            raise y.error(f"device {name!r}: unknown device type {kind!r}; known: "
                          f"{', '.join(sorted(DEVICE_TYPES))}", *at, "type")
        parts = spec.get("parts", [])
        if not isinstance(parts, list) or not all(isinstance(p, str) for p in parts):
            raise y.error(f"device {name!r}: parts must be a list of part names", *at, "parts")
        for i, part in enumerate(parts):
            if part not in PARTS:
                raise y.error(f"device {name!r}: unknown part {part!r}; parts are: {', '.join(PARTS)}",
                              *at, "parts", i)
            if part not in DEVICE_TYPES[kind].drives:
                can = ", ".join(sorted(DEVICE_TYPES[kind].drives)) or "no motion parts (safety only)"
                raise y.error(f"device {name!r} (type {kind}) cannot drive {part!r}; it can drive: {can}",
                              *at, "parts", i)
            if part in owner:
                first = specs[owner[part]].where if owner[part] in specs else "?"
                raise y.error(f"part {part!r} is assigned twice: to {owner[part]!r} ({first}) and to {name!r}",
                              *at, "parts", i)
            owner[part] = name
        params = spec.get("params", {}) or {}
        if not isinstance(params, dict):
            raise y.error(f"device {name!r}: params must be a mapping", *at, "params")
        if not parts and DEVICE_TYPES[kind].drives:
            raise y.error(f"device {name!r}: no parts assigned", *at)
        if not DEVICE_TYPES[kind].drives:
            safety.append(name)
        specs[name] = DeviceSpec(name, kind, tuple(parts), params, y.where(*at), y)
    return Assignment(y.path, specs, owner, float(rate), str(d.get("description", "")), safety)


def load_assignment(name_or_path: str) -> Assignment:
    path = resolve_config(name_or_path)
    return _parse(load_yaml(path))


def parse_assignment(text: str, path: str = "<config>") -> Assignment:
    return _parse(load_yaml(path, text))


def check_against_robot(a: Assignment, profile: Any) -> Tuple[List[str], List[str]]:
    """(errors, warnings) of running config `a` on a robot profile."""
    errors: List[str] = []
    warnings: List[str] = []
    have = set(profile.parts)
    for part, dev in sorted(a.owner.items()):
        if part not in have:
            msg = f"{a.devices[dev].where}: {profile.name} has no {part!r}; device {dev!r} will not drive it"
            # A single-arm robot simply ignores the other arm slot (DESIGN.md); anything else
            # missing (e.g. a head on a robot without one) is also ignored, but said.
            warnings.append(msg)
    if not any(p in have for p in a.owner):
        errors.append(f"{a.path}: none of the assigned parts exist on {profile.name} "
                      f"(it has {', '.join(sorted(have))})")
    return errors, warnings
