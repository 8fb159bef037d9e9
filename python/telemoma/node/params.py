"""The teleop node's configuration: command-line flags, the node's private ROS parameters, YAML files.

Precedence, highest first: a command-line flag (--robot, --config, --rate, --profile); the node's
private parameter (~robot, ~config, ~rate, ~profile, ~devices/NAME/KEY), set by a launch file, by
`rosparam set`, or by `_name:=value` on the command line; the YAML files (configs/<config>.yaml and
configs/robots/<robot>.yaml), which are the defaults.

- ~config: a config name/path, or an inline mapping with the same keys as a config file;
- ~profile: a robot profile name/path, or an inline mapping merged over the robot's profile
  (e.g. `{interface: {gripper: pal-gripper}}`);
- ~devices/NAME/KEY: one device parameter (e.g. ~devices/vr/gain), checked by the device.

Errors name the file and line, or the parameter. While the node runs, its private namespace holds
what is in force (`rosparam get /telemoma_teleop`); at exit the namespace is put back as it was.
"""

import copy
import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from ..channel.assignment import Assignment, _parse, load_assignment
from ..config import ConfigError, LoadedYaml, load_yaml
from ..paths import configs_dir
from ..robots.profile import ROBOTS, RobotProfile, load_profile, parse_profile

# private parameters read as input; the *_file ones are written back for information only
INPUTS = ("robot", "config", "rate", "profile", "devices")
INFO = ("in_force",)  # written by the node (what is in force), never read as settings
RATE_RANGE = (1.0, 1000.0)


@dataclass
class NodeSettings:
    robot: str
    assignment: Assignment
    profile: RobotProfile
    rate_hz: float
    config_ref: Any  # what ~config / --config said (a name, a path or a mapping)
    profile_ref: Any = None
    overridden: Dict[str, Dict[str, str]] = field(default_factory=dict)  # device -> key -> parameter name

    def in_force(self) -> Dict[str, Any]:
        """The private parameter tree that describes this session."""
        devices = {name: _xmlrpc_safe(spec.params) for name, spec in self.assignment.devices.items()}
        out: Dict[str, Any] = {
            "robot": self.robot,
            "config": _xmlrpc_safe(self.config_ref),
            "config_file": self.assignment.path,
            "rate": float(self.rate_hz),
            "profile_file": self.profile.path,
            "devices": devices,
        }
        if self.profile_ref is not None:
            out["profile"] = _xmlrpc_safe(self.profile_ref)
        return out


def _xmlrpc_safe(v: Any) -> Any:
    """A copy without None values (XML-RPC has no null) and with tuples as lists."""
    if isinstance(v, Mapping):
        return {str(k): _xmlrpc_safe(x) for k, x in v.items() if x is not None}
    if isinstance(v, (list, tuple)):
        return [_xmlrpc_safe(x) for x in v if x is not None]
    return v


def argv_params(argv: Sequence[str]) -> Dict[str, Any]:
    """`_name:=value` arguments as rospy reads them (values parsed as YAML), without a ROS node."""
    import yaml

    out: Dict[str, Any] = {}
    for arg in argv:
        src, sep, dst = arg.partition(":=")
        src, dst = src.strip(), dst.strip()
        if not sep or not src or not dst or len(src) < 2 or src[0] != "_" or src[1] == "_":
            continue
        try:
            value = yaml.safe_load(dst)
        except yaml.YAMLError as exc:
            raise ConfigError(f"command-line parameter {arg!r}: not a YAML value ({exc})") from exc
        _set_path(out, src[1:].split("/"), value)
    return out


def _set_path(tree: Dict[str, Any], keys: List[str], value: Any) -> None:
    for k in keys[:-1]:
        nxt = tree.get(k)
        if not isinstance(nxt, dict):
            nxt = tree[k] = {}
        tree = nxt
    tree[keys[-1]] = value


def ros_private_params() -> Dict[str, Any]:
    """This node's private parameters from the parameter server (rospy already put `_x:=y` there)."""
    import rospy

    try:
        v = rospy.get_param("~")
    except KeyError:
        return {}
    return v if isinstance(v, dict) else {}


def _param(node: str, *keys: str) -> str:
    return "parameter " + "/".join([node.rstrip("/")] + list(keys))


def check_rate(value: Any, what: str) -> float:
    lo, hi = RATE_RANGE
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not lo <= value <= hi:
        raise ConfigError(f"{what}: the control rate must be a number of Hz in [{lo:.0f}, {hi:.0f}], got {value!r}")
    return float(value)


def _load_config(ref: Any, where: str) -> Assignment:
    if isinstance(ref, str) and ref.strip():
        return load_assignment(ref)
    if isinstance(ref, dict):
        return _parse(LoadedYaml(ref, where, {}))
    raise ConfigError(f"{where}: expected a config name, a YAML path or a mapping, got {ref!r}")


def _resolve_profile_file(ref: str) -> str:
    if os.path.isfile(ref):
        return ref
    cand = os.path.join(configs_dir(), "robots", ref if ref.endswith(".yaml") else ref + ".yaml")
    if os.path.isfile(cand):
        return cand
    raise ConfigError(f"{ref}: no such robot profile file or name in {os.path.join(configs_dir(), 'robots')}")


def _deep_merge(base: Any, over: Mapping[str, Any]) -> Dict[str, Any]:
    out = dict(base) if isinstance(base, dict) else {}
    for k, v in over.items():
        out[k] = _deep_merge(out.get(k), v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _load_profile(robot: str, ref: Any, where: str) -> RobotProfile:
    if ref is None:
        return load_profile(robot)
    if isinstance(ref, str) and ref.strip():
        return load_profile(robot, _resolve_profile_file(ref))
    if isinstance(ref, dict):
        base = load_profile(robot)  # the file itself is valid (file:line errors otherwise) ...
        merged = _deep_merge(load_yaml(base.path).data, ref)
        return parse_profile(robot, LoadedYaml(merged, f"{where} (over {base.path})", {}))  # ... so errors are ours
    raise ConfigError(f"{where}: expected a profile name, a YAML path or a mapping, got {ref!r}")


def _apply_overrides(a: Assignment, devices: Any, node: str) -> Tuple[Assignment, Dict[str, Dict[str, str]]]:
    where = _param(node, "devices")
    if devices in (None, {}):
        return a, {}
    if not isinstance(devices, dict):
        raise ConfigError(f"{where}: expected a mapping device -> {{parameter: value}}, got {devices!r}")
    specs = dict(a.devices)
    overridden: Dict[str, Dict[str, str]] = {}
    for name, values in devices.items():
        if name not in specs:
            raise ConfigError(f"{_param(node, 'devices', str(name))}: {a.path} has no device {name!r}; "
                              f"its devices: {', '.join(sorted(specs))}")
        if not isinstance(values, dict):
            raise ConfigError(f"{_param(node, 'devices', name)}: expected a mapping of device parameters, "
                              f"got {values!r}")
        params = copy.deepcopy(specs[name].params)
        changed = {k: v for k, v in values.items() if params.get(k) != v}
        params.update(values)
        specs[name] = dataclasses.replace(specs[name], params=params)
        overridden[name] = {k: _param(node, "devices", name, str(k)) for k in changed}
    return dataclasses.replace(a, devices=specs), overridden


def resolve(robot_flag: Optional[str], config_flag: Optional[str], rate_flag: Optional[float],
            profile_flag: Optional[str], private: Mapping[str, Any], node: str) -> NodeSettings:
    """The session's settings from flags > private parameters > files; ConfigError when invalid."""
    unknown = sorted(set(private) - set(INPUTS) - set(INFO))
    if unknown:
        raise ConfigError(f"{_param(node, unknown[0])}: unknown parameter; the teleop node reads "
                          f"{', '.join('~' + k for k in INPUTS)}")
    robot = robot_flag if robot_flag is not None else private.get("robot")
    if robot is None:
        raise ConfigError(f"no robot: give --robot {{{','.join(ROBOTS)}}} or set the {_param(node, 'robot')}")
    if robot not in ROBOTS:
        what = "--robot" if robot_flag is not None else _param(node, "robot")
        raise ConfigError(f"{what}: unknown robot {robot!r}; known: {', '.join(ROBOTS)}")
    config_ref: Any = config_flag if config_flag is not None else private.get("config")
    if config_ref is None:
        raise ConfigError(f"no device assignment: give --config NAME or set the {_param(node, 'config')}")
    assignment = _load_config(config_ref, _param(node, "config"))
    profile_ref = profile_flag if profile_flag is not None else private.get("profile")
    profile = _load_profile(robot, profile_ref, _param(node, "profile"))
    if profile.name != robot:
        raise ConfigError(f"{profile.path}: this profile is for {profile.name!r}, not {robot!r} (its `name:`)")
    if rate_flag is not None:
        rate = check_rate(rate_flag, "--rate")
    elif private.get("rate") is not None:
        rate = check_rate(private["rate"], _param(node, "rate"))
    else:
        rate = assignment.rate_hz
    assignment, overridden = _apply_overrides(assignment, private.get("devices"), node)
    return NodeSettings(robot, assignment, profile, rate, config_ref, profile_ref, overridden)


class PublishedParams:
    """Writes what is in force under `~in_force` (never over the inputs `~rate`, `~config`…, so a node that
    died without cleaning up cannot turn its own resolved values into the next start's settings);
    `restore()` removes it again."""

    def __init__(self, settings: NodeSettings) -> None:
        import rospy

        self._tree = settings.in_force()
        try:
            rospy.set_param("~in_force", self._tree)
        except Exception as exc:  # the parameter tree is information: never a reason not to drive
            import logging

            logging.getLogger("telemoma.node").warning("could not publish the parameters in force: %s", exc)

    def restore(self) -> None:
        import rospy

        try:
            if rospy.has_param("~in_force"):
                rospy.delete_param("~in_force")
        except Exception:  # the master may be gone at shutdown
            pass
