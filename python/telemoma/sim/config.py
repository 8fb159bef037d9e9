"""Per-robot simulator facts (controllers, joints, topics, timeouts, initial pose) from YAML, validated.

The files live next to this module in robots/<robot>.yaml; `--config PATH` loads another one. Every
key is declared once in sim/schema.py (`telemoma sim --params` prints them); every error names the file
and line."""

import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from telemoma.config import ConfigError, LoadedYaml, load_yaml
from telemoma.config.params import ParamError

from .schema import SCHEMA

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


def _values(y: LoadedYaml) -> Dict[str, Any]:
    """The whole file checked against the declared schema; errors carry file:line."""
    try:
        return SCHEMA.validate(y.data, ())
    except ParamError as exc:
        raise y.error(str(exc), *exc.keys) from exc


def _mux(items: List[Dict[str, Any]]) -> Tuple[MuxInput, ...]:
    return tuple(MuxInput(m["name"], m["topic"], m["priority"], m["timeout"]) for m in items)


def _base(v: Dict[str, Any]) -> BaseConfig:
    w = v["wheels"]
    wheels = None if w is None else Wheels(w["left"], w["right"], w["radius"], w["separation"])
    return BaseConfig(v["model"], v["command"], v["odom"], v["timeout"], v["max_vel"], v["max_acc"],
                      v["odom_rate_hz"], v["extra_odom"], wheels)


def _controllers(y: LoadedYaml, table: Dict[str, Dict[str, Any]]) -> Tuple[ControllerConfig, ...]:
    if not table:
        raise y.error("controllers: expected a mapping of namespace -> controller", "controllers")
    out = []
    for ns, c in table.items():
        if not c["joints"]:
            raise y.error(f"controllers.{ns}.joints: at least one joint", "controllers", ns, "joints")
        g = c["grasp_services"]
        out.append(ControllerConfig(ns, c["joints"], c["commands"], c["actions"], c["state"], c["goal_tolerance"],
                                    c["goal_time"], None if g is None else (g["grasp"], g["release"])))
    return tuple(out)


def _grippers(y: LoadedYaml, table: Dict[str, Dict[str, Any]]) -> Tuple[GripperConfig, ...]:
    out = []
    for ns, g in table.items():
        if len(g["joints"]) != 2:
            raise y.error(f"grippers.{ns}.joints: a parallel gripper has two finger joints", "grippers", ns, "joints")
        if not g["gap"][0] < g["gap"][1]:
            raise y.error(f"grippers.{ns}.gap: expected [min, max] with 0 <= min < max", "grippers", ns, "gap")
        out.append(GripperConfig(ns, g["action"], g["joints"], g["gap"], g["max_effort"], g["tolerance"]))
    return tuple(out)


def parse(y: LoadedYaml) -> SimConfig:
    v = _values(y)
    tm = v["twist_mux"]
    twist_mux = None if tm is None else TwistMuxConfig(tm["output"], _mux(tm["topics"]), _mux(tm["locks"]))
    if twist_mux is not None and any(m.timeout <= 0 for m in twist_mux.topics):
        raise y.error("twist_mux.topics: every input needs a timeout > 0", "twist_mux", "topics")
    cm = v["cmd_vel_mux"]
    if cm is not None and (not cm["inputs"] or not all(t.startswith("/") for t in cm["inputs"])):
        raise y.error("cmd_vel_mux.inputs: expected absolute topics", "cmd_vel_mux", "inputs")
    cmd_mux = None if cm is None else CmdVelMuxConfig(cm["name"], cm["output"], cm["inputs"])
    ct = v["cartesian_twist"]
    cart = None if ct is None else CartesianTwistConfig(ct["topic"], ct["root"], ct["tip"], ct["timeout"],
                                                        ct["controller"])
    cam = v["camera"]
    camera = None if cam is None else CameraConfig(cam["image"], cam["info"], cam["frame"], cam["width"],
                                                   cam["height"], cam["rate_hz"])
    controllers = _controllers(y, v["controllers"])
    if cart is not None and cart.controller not in {c.ns for c in controllers}:
        raise y.error(f"cartesian_twist.controller: {cart.controller!r} is not a configured controller",
                      "cartesian_twist", "controller")
    return SimConfig(
        robot=v["robot"], urdf=v["urdf"], rate_hz=v["rate_hz"], odom_frame=v["frames"]["odom"],
        base_frame=v["frames"]["base"], joint_states_topic=v["joint_states"]["topic"],
        joint_states_rate_hz=v["joint_states"]["rate_hz"], tf_rate_hz=v["tf_rate_hz"], base=_base(v["base"]),
        controllers=controllers, initial_positions={str(j): x for j, x in v["initial_positions"].items()},
        twist_mux=twist_mux, cmd_vel_mux=cmd_mux, grippers=_grippers(y, v["grippers"]), cartesian_twist=cart,
        camera=camera, path=y.path)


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
