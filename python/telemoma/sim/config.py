"""Per-robot simulator facts (controllers, joints, topics, timeouts, initial pose) from YAML, validated.

The files live next to this module in robots/<robot>.yaml; `--config PATH` loads another one. Every
error names the file and line."""

import difflib
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

from telemoma.config import ConfigError, LoadedYaml, load_yaml
from telemoma.config.params import Param, ParamError, flag, number, vector

ROBOTS = ("tiago", "hsr", "fetch")
SIM_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "robots")


@dataclass(frozen=True)
class Wheels:
    left: str
    right: str
    radius: float
    separation: float


@dataclass(frozen=True)
class BaseConfig:
    model: str  # omni | diff
    command: str
    odom: str
    timeout: float
    max_vel: Tuple[float, float, float]
    max_acc: Optional[Tuple[float, float, float]]
    odom_rate_hz: float
    extra_odom: Tuple[str, ...] = ()
    wheels: Optional[Wheels] = None


@dataclass(frozen=True)
class MuxInput:
    name: str
    topic: str
    priority: int
    timeout: float


@dataclass(frozen=True)
class TwistMuxConfig:
    output: str
    topics: Tuple[MuxInput, ...]
    locks: Tuple[MuxInput, ...]


@dataclass(frozen=True)
class CmdVelMuxConfig:
    name: str
    output: str
    inputs: Tuple[str, ...]


@dataclass(frozen=True)
class ControllerConfig:
    ns: str
    joints: Tuple[str, ...]
    commands: Tuple[str, ...]
    actions: Tuple[str, ...]
    state: bool
    goal_tolerance: float
    goal_time: float
    grasp_services: Optional[Tuple[float, float]] = None  # (grasp, release) positions


@dataclass(frozen=True)
class GripperConfig:
    ns: str
    action: str
    joints: Tuple[str, ...]
    gap: Tuple[float, float]
    max_effort: float
    tolerance: float


@dataclass(frozen=True)
class CartesianTwistConfig:
    topic: str
    root: str
    tip: str
    timeout: float
    controller: str


@dataclass(frozen=True)
class CameraConfig:
    image: str
    info: str
    frame: str
    width: int
    height: int
    rate_hz: float


@dataclass(frozen=True)
class SimConfig:
    robot: str
    urdf: str
    rate_hz: float
    odom_frame: str
    base_frame: str
    joint_states_topic: str
    joint_states_rate_hz: float
    tf_rate_hz: float
    base: BaseConfig
    controllers: Tuple[ControllerConfig, ...]
    initial_positions: Dict[str, float]
    twist_mux: Optional[TwistMuxConfig] = None
    cmd_vel_mux: Optional[CmdVelMuxConfig] = None
    grippers: Tuple[GripperConfig, ...] = ()
    cartesian_twist: Optional[CartesianTwistConfig] = None
    camera: Optional[CameraConfig] = None
    path: str = ""
    extra: Dict[str, Any] = field(default_factory=dict)


class _Reader:
    """Typed accessors that raise ConfigError with file:line; values are checked by the one
    parameter validator (config/params.py: finite numbers, vectors, bools)."""

    def __init__(self, y: LoadedYaml) -> None:
        self.y = y

    def get(self, keys: Sequence[Any], required: bool = True, default: Any = None) -> Any:
        v = self.y.data
        for k in keys:
            if isinstance(v, list) and isinstance(k, int) and 0 <= k < len(v):
                v = v[k]
                continue
            if not isinstance(v, dict) or k not in v:
                if required:
                    raise self.y.error(f"missing key {'.'.join(str(x) for x in keys)}", *keys[:-1])
                return default
            v = v[k]
        return v

    def mapping(self, keys: Sequence[Any], allowed: Sequence[str], required: bool = True) -> Optional[dict]:
        v = self.get(keys, required)
        if v is None:
            return None
        if not isinstance(v, dict):
            raise self.y.error(f"{self._name(keys)}: expected a mapping, got {v!r}", *keys)
        unknown = sorted(set(v) - set(allowed))
        if unknown:
            close = difflib.get_close_matches(str(unknown[0]), list(allowed), 1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self.y.error(f"{self._name(keys)}: unknown keys {unknown}{hint}; allowed: {sorted(allowed)}",
                               *(tuple(keys) + (unknown[0],)))
        return v

    def _convert(self, p: Param, keys: Sequence[Any], v: Any) -> Any:
        try:
            return p.convert(v, tuple(keys))
        except ParamError as exc:
            raise self.y.error(str(exc), *keys) from exc

    def number(self, keys: Sequence[Any], positive: bool = True, required: bool = True,
               default: Optional[float] = None, allow_zero: bool = False) -> float:
        v = self.get(keys, required, default)
        x = self._convert(number(self._name(keys), None), keys, v)  # the shared check: a finite number
        if positive and not (x > 0 or (allow_zero and x == 0)):
            raise self.y.error(f"{self._name(keys)}: must be > 0, got {v!r}", *keys)
        return float(x)

    def string(self, keys: Sequence[Any], required: bool = True, default: Optional[str] = None) -> str:
        v = self.get(keys, required, default)
        if not isinstance(v, str) or not v:
            raise self.y.error(f"{self._name(keys)}: expected a non-empty string, got {v!r}", *keys)
        return v

    def strings(self, keys: Sequence[Any], required: bool = True) -> Tuple[str, ...]:
        v = self.get(keys, required, [])
        if not isinstance(v, list) or not all(isinstance(s, str) and s for s in v):
            raise self.y.error(f"{self._name(keys)}: expected a list of names, got {v!r}", *keys)
        if len(set(v)) != len(v):
            raise self.y.error(f"{self._name(keys)}: duplicate names in {v!r}", *keys)
        return tuple(v)

    def numbers(self, keys: Sequence[Any], n: int, required: bool = True) -> Optional[Tuple[float, ...]]:
        v = self.get(keys, required)
        if v is None:
            return None
        return self._convert(vector(self._name(keys), None, n), keys, v)  # type: ignore[no-any-return]

    def boolean(self, keys: Sequence[Any], default: bool) -> bool:
        return self._convert(flag(self._name(keys), default), keys, self.get(keys, False, default))  # type: ignore

    @staticmethod
    def _name(keys: Sequence[Any]) -> str:
        return ".".join(str(k) for k in keys)


def _topic(r: _Reader, keys: Sequence[Any]) -> str:
    t = r.string(keys)
    if not t.startswith("/"):
        raise r.y.error(f"{_Reader._name(keys)}: topic {t!r} must be absolute (start with /)", *keys)
    return t


def _base(r: _Reader) -> BaseConfig:
    r.mapping(["base"], ["model", "command", "odom", "extra_odom", "timeout", "max_vel", "max_acc",
                         "odom_rate_hz", "wheels"])
    model = r.string(["base", "model"])
    if model not in ("omni", "diff"):
        raise r.y.error(f"base.model: expected omni or diff, got {model!r}", "base", "model")
    max_vel = r.numbers(["base", "max_vel"], 3)
    assert max_vel is not None
    if any(v < 0 for v in max_vel):
        raise r.y.error("base.max_vel: values must be >= 0", "base", "max_vel")
    max_acc = r.numbers(["base", "max_acc"], 3, required=False)
    if max_acc is not None and any(v <= 0 for v in max_acc):
        raise r.y.error("base.max_acc: values must be > 0 (or null for none)", "base", "max_acc")
    wheels = None
    if r.get(["base", "wheels"], False) is not None:
        r.mapping(["base", "wheels"], ["left", "right", "radius", "separation"])
        wheels = Wheels(r.string(["base", "wheels", "left"]), r.string(["base", "wheels", "right"]),
                        r.number(["base", "wheels", "radius"]), r.number(["base", "wheels", "separation"]))
    extra = r.strings(["base", "extra_odom"], required=False)
    return BaseConfig(model, _topic(r, ["base", "command"]), _topic(r, ["base", "odom"]),
                      r.number(["base", "timeout"]), max_vel, max_acc,  # type: ignore[arg-type]
                      r.number(["base", "odom_rate_hz"]), extra, wheels)


def _mux_inputs(r: _Reader, key: str, sub: str, allow_zero_timeout: bool) -> Tuple[MuxInput, ...]:
    items = r.get([key, sub], required=sub == "topics", default=[])
    if not isinstance(items, list):
        raise r.y.error(f"{key}.{sub}: expected a list", key, sub)
    out = []
    for i, _ in enumerate(items):
        r.mapping([key, sub, i], ["name", "topic", "priority", "timeout"])
        prio = r.get([key, sub, i, "priority"])
        if isinstance(prio, bool) or not isinstance(prio, int) or not 0 <= prio <= 255:
            raise r.y.error(f"{key}.{sub}[{i}].priority: expected an integer 0..255, got {prio!r}", key, sub, i)
        out.append(MuxInput(r.string([key, sub, i, "name"]), _topic(r, [key, sub, i, "topic"]), prio,
                            r.number([key, sub, i, "timeout"], allow_zero=allow_zero_timeout)))
    return tuple(out)


_CONTROLLER_KEYS = ["joints", "commands", "actions", "state", "goal_tolerance", "goal_time", "grasp_services"]


def _controllers(r: _Reader) -> Tuple[ControllerConfig, ...]:
    ctrls = r.get(["controllers"])
    if not isinstance(ctrls, dict) or not ctrls:
        raise r.y.error("controllers: expected a mapping of namespace -> controller", "controllers")
    out = []
    for ns in ctrls:
        if not isinstance(ns, str) or not ns.startswith("/"):
            raise r.y.error(f"controllers: namespace {ns!r} must be absolute", "controllers", ns)
        k = ["controllers", ns]
        r.mapping(k, _CONTROLLER_KEYS)
        joints = r.strings(k + ["joints"])
        if not joints:
            raise r.y.error(f"controllers.{ns}.joints: at least one joint", *k, "joints")
        grasp = None
        if r.get(k + ["grasp_services"], False) is not None:
            r.mapping(k + ["grasp_services"], ["grasp", "release"])
            grasp = (r.number(k + ["grasp_services", "grasp"], positive=False),
                     r.number(k + ["grasp_services", "release"], positive=False))
        out.append(ControllerConfig(ns, joints, r.strings(k + ["commands"], required=False),
                                    r.strings(k + ["actions"], required=False),
                                    r.boolean(k + ["state"], True), r.number(k + ["goal_tolerance"]),
                                    r.number(k + ["goal_time"], allow_zero=True), grasp))
    return tuple(out)


def _grippers(r: _Reader) -> Tuple[GripperConfig, ...]:
    g = r.get(["grippers"], False, {}) or {}
    if not isinstance(g, dict):
        raise r.y.error("grippers: expected a mapping of namespace -> gripper", "grippers")
    out = []
    for ns in g:
        k = ["grippers", ns]
        if not isinstance(ns, str) or not ns.startswith("/"):
            raise r.y.error(f"grippers: namespace {ns!r} must be absolute", *k)
        r.mapping(k, ["action", "joints", "gap", "max_effort", "tolerance"])
        joints = r.strings(k + ["joints"])
        if len(joints) != 2:
            raise r.y.error(f"grippers.{ns}.joints: a parallel gripper has two finger joints", *k, "joints")
        gap = r.numbers(k + ["gap"], 2)
        assert gap is not None
        if not 0 <= gap[0] < gap[1]:
            raise r.y.error(f"grippers.{ns}.gap: expected [min, max] with 0 <= min < max", *k, "gap")
        out.append(GripperConfig(ns, r.string(k + ["action"]), joints, gap,  # type: ignore[arg-type]
                                 r.number(k + ["max_effort"]), r.number(k + ["tolerance"])))
    return tuple(out)


_TOP = ["robot", "urdf", "rate_hz", "frames", "joint_states", "tf_rate_hz", "base", "twist_mux", "cmd_vel_mux",
        "controllers", "grippers", "cartesian_twist", "initial_positions", "camera"]


def parse(y: LoadedYaml) -> SimConfig:
    r = _Reader(y)
    r.mapping([], _TOP)
    robot = r.string(["robot"])
    r.mapping(["frames"], ["odom", "base"])
    r.mapping(["joint_states"], ["topic", "rate_hz"])
    twist_mux = None
    if r.get(["twist_mux"], False) is not None:
        r.mapping(["twist_mux"], ["output", "topics", "locks"])
        twist_mux = TwistMuxConfig(_topic(r, ["twist_mux", "output"]), _mux_inputs(r, "twist_mux", "topics", False),
                                   _mux_inputs(r, "twist_mux", "locks", True))
    cmd_mux = None
    if r.get(["cmd_vel_mux"], False) is not None:
        r.mapping(["cmd_vel_mux"], ["name", "output", "inputs"])
        inputs = r.strings(["cmd_vel_mux", "inputs"])
        if not inputs or not all(t.startswith("/") for t in inputs):
            raise r.y.error("cmd_vel_mux.inputs: expected absolute topics", "cmd_vel_mux", "inputs")
        cmd_mux = CmdVelMuxConfig(_topic(r, ["cmd_vel_mux", "name"]), _topic(r, ["cmd_vel_mux", "output"]), inputs)
    cart = None
    if r.get(["cartesian_twist"], False) is not None:
        k = ["cartesian_twist"]
        r.mapping(k, ["topic", "root", "tip", "timeout", "controller"])
        cart = CartesianTwistConfig(_topic(r, k + ["topic"]), r.string(k + ["root"]), r.string(k + ["tip"]),
                                    r.number(k + ["timeout"]), r.string(k + ["controller"]))
    cam = None
    if r.get(["camera"], False) is not None:
        k = ["camera"]
        r.mapping(k, ["image", "info", "frame", "width", "height", "rate_hz"])
        w, h = r.number(k + ["width"]), r.number(k + ["height"])
        if w != int(w) or h != int(h) or w > 4096 or h > 4096:
            raise r.y.error("camera.width/height: whole numbers up to 4096", *k)
        cam = CameraConfig(_topic(r, k + ["image"]), _topic(r, k + ["info"]), r.string(k + ["frame"]),
                           int(w), int(h), r.number(k + ["rate_hz"]))
    init = r.get(["initial_positions"], False, {}) or {}
    if not isinstance(init, dict):
        raise r.y.error("initial_positions: expected a mapping joint -> position", "initial_positions")
    positions = {str(j): r.number(["initial_positions", j], positive=False) for j in init}
    controllers = _controllers(r)
    if cart is not None and cart.controller not in {c.ns for c in controllers}:
        raise r.y.error(f"cartesian_twist.controller: {cart.controller!r} is not a configured controller",
                        "cartesian_twist", "controller")
    return SimConfig(
        robot=robot, urdf=r.string(["urdf"]), rate_hz=r.number(["rate_hz"]),
        odom_frame=r.string(["frames", "odom"]), base_frame=r.string(["frames", "base"]),
        joint_states_topic=_topic(r, ["joint_states", "topic"]),
        joint_states_rate_hz=r.number(["joint_states", "rate_hz"]), tf_rate_hz=r.number(["tf_rate_hz"]),
        base=_base(r), controllers=controllers, initial_positions=positions, twist_mux=twist_mux,
        cmd_vel_mux=cmd_mux, grippers=_grippers(r), cartesian_twist=cart, camera=cam, path=y.path)


def config_path(robot: str) -> str:
    if robot not in ROBOTS:
        raise ConfigError(f"unknown robot {robot!r}; expected one of {', '.join(ROBOTS)}")
    return os.path.join(SIM_DIR, f"{robot}.yaml")


def load(robot: Optional[str] = None, path: Optional[str] = None) -> SimConfig:
    """The sim config of `robot` (bundled) or the file at `path`."""
    if path is None:
        if robot is None:
            raise ConfigError("give a robot or a config path")
        path = config_path(robot)
    cfg = parse(load_yaml(path))
    if robot is not None and cfg.robot != robot:
        raise ConfigError(f"{path}: describes robot {cfg.robot!r}, not {robot!r}")
    return cfg


def all_joint_names(cfg: SimConfig) -> List[str]:
    names: List[str] = []
    for c in cfg.controllers:
        names.extend(j for j in c.joints if j not in names)
    for g in cfg.grippers:
        names.extend(j for j in g.joints if j not in names)
    return names
