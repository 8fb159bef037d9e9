"""Offline deterministic replay: a recorded raw device stream through the devices' parsers, the
channel and the robot interface's command computation (IK, mapping, limits), tick by tick on a
virtual clock, without ROS transport. The robot's writers publish into an in-memory bus
(robots.offline.OfflineTransport) that records every command; its joint state and odometry come
from a kinematic integration of those commands (sim.offline_plant). The result depends only on
the inputs: two runs on any machine under any load give the same serialised commands.
"""

import dataclasses
import logging
from typing import Any, List, Optional

from . import clock as _clock

log = logging.getLogger("telemoma.replay.offline")

START_S = 1000.0  # virtual time of the first tick (any fixed value: bag stamps = this + session time)


@dataclasses.dataclass
class OfflineResult:
    robot: str
    records: List[Any]  # robots.offline.Recorded, in send order
    ticks: int
    delivered: int  # recorded device messages handed to the parsers
    duration_s: float


def replay_offline(robot_name: str, bag: Optional[str], config: str = "demo_vr", rate_hz: Optional[float] = None,
                   tail_s: float = 1.0, speed: float = 1.0) -> OfflineResult:
    """Run the session offline; raises ConfigError / DeviceError / RobotError with a clear message."""
    from .channel.assignment import check_against_robot, load_assignment
    from .config import ConfigError
    from .robots import create_robot, load_profile
    from .robots.offline import OfflineTransport
    from .sim.config import load as load_sim
    from .sim.node import urdf_path
    from .sim.offline_plant import KinematicPlant
    from .teleop import TeleopSession, resolve_bag_paths

    profile = load_profile(robot_name)
    a = resolve_bag_paths(load_assignment(config), bag)
    errors, _ = check_against_robot(a, profile)
    if errors:
        raise ConfigError("; ".join(errors))
    replayed = [n for n, s in a.devices.items() if s.params.get("source") == "bag"]
    if not replayed:
        raise ConfigError(f"{a.path}: no device with `source: bag`: an offline replay needs a recording")
    if speed != 1.0:
        a = dataclasses.replace(a, devices={n: dataclasses.replace(s, params=dict(s.params, rate=speed))
                                            if n in replayed else s for n, s in a.devices.items()})
    vclock = _clock.VirtualClock(START_S)
    with _clock.use(vclock):
        bus = OfflineTransport(vclock)
        cfg = load_sim(robot_name)
        with open(urdf_path(cfg), encoding="utf-8") as f:
            plant = KinematicPlant(cfg, f.read(), bus, vclock)
        plant.start()
        robot = create_robot(profile, transport=bus)
        session = TeleopSession(a, profile, robot, rate_hz)
        robot.start()
        replayers = _schedule(session, vclock)
        duration = max(r.duration for r in replayers) + tail_s
        try:
            stats = session.loop.run(duration=duration)
        finally:
            robot.stop()
    return OfflineResult(profile.name, bus.records, stats.ticks, sum(r.delivered for r in replayers), duration)


def _schedule(session: Any, vclock: Any) -> List[Any]:
    from .devices.base import DeviceError
    from .devices.replay import BagReplayer

    replayers = []
    for dev in session.devices.values():
        p = dev.params
        if p.get("source", "live") != "bag":
            raise DeviceError(f"device {dev.name}: an offline replay drives only `source: bag` devices "
                              f"(it has source {p.get('source', 'live')!r})")
        if not p.get("bag"):
            raise DeviceError(f"device {dev.name}: source 'bag' needs a 'bag' path")
        rep = BagReplayer(dev, str(p["bag"]), p.get("topic_prefix"), float(p.get("rate", 1.0)))
        rep.schedule(vclock)
        replayers.append(rep)
    return replayers
