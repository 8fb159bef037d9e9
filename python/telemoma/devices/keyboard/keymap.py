"""The keyboard's key map (configs/devices/keyboard_keymap.yaml or the file a device names): which
key drives which degree of freedom or event, the speeds of a held key and the auto-repeat timing.

    keys:   {w: base.vx+, s: base.vx-, i: arm.x+, space: estop, r: reset, tab: arm.switch, ...}
    speeds: {arm_linear: 0.05, arm_angular: 0.4, base_linear: 0.25, base_angular: 0.6, torso: 0.04, head: 0.6}
    timing: {tap: 0.25, initial_delay: 0.7, repeat_timeout: 0.15}

Errors (an unknown action, a key bound twice, a bad speed) name the file and line.
"""

import os
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

from ...config import ConfigError, LoadedYaml, load_yaml
from ...config.params import ParamError, Schema, number
from ...paths import configs_dir, device_config
from .terminal import _BY_BYTES, NAMED_KEYS, key_label

_ARM_DOFS = ("x", "y", "z", "roll", "pitch", "yaw")
_AXES: Dict[str, Tuple[str, ...]] = {
    "left_arm": _ARM_DOFS, "right_arm": _ARM_DOFS, "arm": _ARM_DOFS,
    "base": ("vx", "vy", "wz"), "torso": ("z",), "head": ("pan", "tilt"),
}
_TOGGLES = ("left_gripper.toggle", "right_gripper.toggle", "gripper.toggle")
# episode control while recording (telemoma.record): start, end as success/failure, discard
EPISODE_ACTIONS = ("episode.start", "episode.success", "episode.failure", "episode.discard")
_EVENTS = ("estop", "reset", "arm.switch") + _TOGGLES + EPISODE_ACTIONS


@dataclass(frozen=True)
class Binding:
    key: str
    action: str  # as written in the key map
    part: str = ""  # left_arm, right_arm, arm (active), base, torso, head, or "" for events
    axis: int = -1
    sign: float = 0.0


@dataclass
class Keymap:
    bindings: Dict[str, Binding]
    speeds: Dict[str, float]
    timing: Dict[str, float]
    path: str = ""


def parse_action(key: str, action: Any) -> Optional[Binding]:
    """The binding for one key, or None when `action` is not a known action."""
    if not isinstance(action, str):
        return None
    if action in _EVENTS:
        return Binding(key, action)
    part, _, dof = action.partition(".")
    if part not in _AXES or len(dof) < 2 or dof[-1] not in "+-":
        return None
    name, sign = dof[:-1], 1.0 if dof[-1] == "+" else -1.0
    if name not in _AXES[part]:
        return None
    return Binding(key, action, part, _AXES[part].index(name), sign)


def _normalize_key(y: LoadedYaml, raw: Any) -> str:
    if isinstance(raw, bool):
        raise y.error(f"key {raw!r}: YAML read this key as a boolean; quote it", "keys", raw)
    key = str(raw)
    if key in NAMED_KEYS:
        return key
    named = _BY_BYTES.get(key.encode("latin-1", errors="replace"))
    if named is not None:  # " " and "space" are the same key
        return named
    if len(key) == 1 and key.isprintable():
        return key
    raise y.error(f"key {key!r}: not a single character or one of {', '.join(NAMED_KEYS)}", "keys", raw)


# Speeds (at full key hold) and the auto-repeat timing, declared once: the keymap file sets them,
# a device's params may override them.
SPEEDS = {"arm_linear": (0.05, "m/s"), "arm_angular": (0.4, "rad/s"), "base_linear": (0.25, "m/s"),
          "base_angular": (0.6, "rad/s"), "torso": (0.04, "m/s"), "head": (0.6, "rad/s")}
TIMING = {"tap": (0.25, "s a single press moves"), "initial_delay": (0.7, "s before the terminal repeats a key"),
          "repeat_timeout": (0.15, "s without a repeat that count as released")}
DEFAULT_SPEEDS = {k: d for k, (d, _) in SPEEDS.items()}
DEFAULT_TIMING = {k: d for k, (d, _) in TIMING.items()}


def settings_schema(table: Dict[str, Tuple[float, str]], defaults: bool = True) -> Schema:
    """The schema of `speeds` or `timing`; without defaults (None = keep), for a device's overrides."""
    return Schema(*(number(k, d if defaults else None, above=0.0, help=h if defaults else f"{h} (unset: the key map's)",
                           optional=not defaults) for k, (d, h) in table.items()))


def _section(y: LoadedYaml, name: str, schema: Schema) -> Dict[str, float]:
    try:
        return schema.validate(y.data.get(name), (name,))
    except ParamError as exc:
        raise y.error(str(exc), *exc.keys) from exc


def parse_keymap(y: LoadedYaml) -> Keymap:
    d = y.data
    if not isinstance(d, dict):
        raise y.error("a key map must be a mapping with 'keys' (and optional 'speeds', 'timing')")
    for k in d:
        if k not in ("keys", "speeds", "timing"):
            raise y.error(f"unknown key {k!r}; allowed: keys, speeds, timing", k)
    keys = d.get("keys")
    if not isinstance(keys, dict) or not keys:
        raise y.error("keys: expected a non-empty mapping of key -> action", "keys")
    bindings: Dict[str, Binding] = {}
    first_raw: Dict[str, Any] = {}
    for raw, action in keys.items():
        key = _normalize_key(y, raw)
        if key in bindings:
            raise y.error(f"key {key_label(key)!r} is bound twice (first at {y.where('keys', first_raw[key])})",
                          "keys", raw)
        b = parse_action(key, action)
        if b is None:
            raise y.error(f"key {key_label(key)!r}: unknown action {action!r}; actions are "
                          f"<arm>.<x|y|z|roll|pitch|yaw><+|-> (arm: left_arm, right_arm, arm), "
                          f"base.<vx|vy|wz><+|->, torso.z<+|->, head.<pan|tilt><+|->, "
                          f"{', '.join(_EVENTS)}", "keys", raw)
        bindings[key] = b
        first_raw[key] = raw
    speeds = _section(y, "speeds", settings_schema(SPEEDS))
    timing = _section(y, "timing", settings_schema(TIMING))
    check_timing(timing, y.path)
    return Keymap(bindings, speeds, timing, y.path)


def check_timing(t: Dict[str, float], where: str) -> None:
    if not t["tap"] <= t["initial_delay"] or not t["repeat_timeout"] <= t["initial_delay"]:
        raise ConfigError(f"{where}: timing: tap and repeat_timeout must not exceed initial_delay ({t})")


def default_keymap_path() -> str:
    return os.path.join(configs_dir(), "devices", "keyboard_keymap.yaml")


def keymap_path(name: Optional[str]) -> str:
    """A key map by path, or by file name in configs/devices/ (default: keyboard_keymap.yaml there)."""
    return device_config(name) if name else default_keymap_path()


def load_keymap(path: Optional[str] = None) -> Keymap:
    return parse_keymap(load_yaml(keymap_path(path)))


