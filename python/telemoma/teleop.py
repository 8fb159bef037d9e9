"""Run devices + teleoperation channel + robot interface in one node (low latency).

With --check, only validate the configuration - its structure, the robot's parts and every
device's params - and exit 0 (valid) or 1 (errors listed, each with file:line). With --dry-run,
a built-in robot logs the consolidated commands instead of talking to ROS.
"""

import argparse
import logging
import signal
import threading
from typing import Dict, List, Optional

from .channel.assignment import Assignment, check_against_robot, load_assignment
from .channel.consolidate import Channel
from .channel.loop import ControlLoop, LoopStats
from .config import ConfigError
from .devices.base import Device, DeviceError
from .devices.build import build_devices, check_devices
from .devices.replay import BagReplayer, start_device
from .robots import ROBOTS, RobotError, RobotInterface, create_robot, load_profile
from .robots.profile import RobotProfile

log = logging.getLogger("telemoma.teleop")


class TeleopSession:
    """Devices feeding a channel, consolidated at a fixed rate into a robot."""

    def __init__(self, assignment: Assignment, profile: RobotProfile, robot: RobotInterface,
                 rate_hz: Optional[float] = None, require_deadman: Optional[bool] = None) -> None:
        self.assignment = assignment
        self.profile = profile
        self.robot = robot
        self.rate_hz = float(rate_hz or assignment.rate_hz)
        if require_deadman is None:
            require_deadman = any(assignment.devices[n].params.get("deadman", False)
                                  for n in assignment.safety_devices)
        self.channel = Channel(profile, assignment, self.rate_hz, require_deadman=require_deadman)
        self.loop = ControlLoop(self.channel, robot, self.rate_hz)
        self.devices: Dict[str, Device] = {}
        self.replayers: List[BagReplayer] = []
        have = set(profile.parts)
        for name, spec in assignment.devices.items():
            for p in spec.parts:
                if p not in have:
                    log.info("%s has no %s: device %s will not drive it", profile.name, p, name)
        self.devices = build_devices(assignment, have, self.channel.submit, lambda: self.channel.observation)

    def start(self) -> None:
        self.robot.start()
        started: List[Device] = []
        try:
            for dev in self.devices.values():
                rep = start_device(dev)
                if rep is not None:
                    self.replayers.append(rep)
                started.append(dev)
                log.info("device %s (%s) drives %s", dev.name, dev.kind, ", ".join(sorted(dev.parts)) or "safety")
        except Exception:
            for dev in started:
                dev.stop()
            self.robot.stop()
            raise

    def run(self, duration: Optional[float] = None, stop: Optional[threading.Event] = None) -> LoopStats:
        return self.loop.run(duration=duration, stop=stop)

    def stop(self) -> None:
        self.loop.stop()
        for rep in self.replayers:
            rep.stop()
        for dev in self.devices.values():
            try:
                dev.stop()
            except Exception:  # a device failing to close must not keep the robot moving
                log.exception("device %s failed to stop", dev.name)
        self.robot.stop()


def resolve_bag_paths(assignment: Assignment, bag: Optional[str] = None) -> Assignment:
    """Replayed devices' bag paths made absolute: a relative path that does not exist from the
    working directory is taken relative to the project (roslaunch runs nodes in ROS_HOME).
    `bag` replaces every replayed device's recording."""
    import dataclasses
    import os

    from .paths import project_root

    devices = {}
    for name, spec in assignment.devices.items():
        params = dict(spec.params)
        if params.get("source") == "bag":
            path = bag or str(params.get("bag", ""))
            if path and not os.path.isabs(path) and not os.path.exists(path):
                path = os.path.join(project_root(), path)
            params["bag"] = path
        devices[name] = dataclasses.replace(spec, params=params)
    return dataclasses.replace(assignment, devices=devices)


def check(robot: str, config: str) -> int:
    try:
        profile = load_profile(robot)
        a = load_assignment(config)
    except ConfigError as exc:
        print(f"error: {exc}")
        return 1
    errors, warnings = check_against_robot(a, profile)
    errors += check_devices(a, set(profile.parts))  # every device's params, with file:line
    for w in warnings:
        print(f"warning: {w}")
    for e in errors:
        print(f"error: {e}")
    if errors:
        return 1
    owners = ", ".join(f"{p}<-{d}" for p, d in sorted(a.owner.items()) if p in profile.parts)
    print(f"ok: {a.path} is valid for {profile.name} ({owners})")
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", choices=ROBOTS, help="robot to drive (required unless --remote)")
    p.add_argument("--config", required=True, help="device assignment: a name in configs/ or a YAML path")
    p.add_argument("--check", action="store_true", help="validate the config against the robot and exit")
    p.add_argument("--dry-run", action="store_true", help="log commands instead of talking to ROS")
    p.add_argument("--rate", type=float, default=None, help="control rate in Hz (default: the config's, 100)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    p.add_argument("--host", default=None, help="serve the phone/Quest page on this address or interface (e.g. "
                   "wlan0, 0.0.0.0 = all) instead of the config's (default: 127.0.0.1, this machine only)")
    from .remote.operator_side import add_remote_arguments

    add_remote_arguments(p)  # --remote, --console, ...
    from .record.attach import add_record_arguments

    add_record_arguments(p)  # --record DIR, --task, --operator (telemoma.record)
    # roslaunch appends remapping arguments (__name:=..., __log:=...) to a node's command line.
    p.add_argument("ros_args", nargs="*", help=argparse.SUPPRESS)


def _check_ros_args(args: argparse.Namespace) -> Optional[str]:
    bad = [a for a in getattr(args, "ros_args", []) or [] if ":=" not in a]
    return f"unexpected arguments: {' '.join(bad)}" if bad else None


def run(args: argparse.Namespace) -> int:
    err = _check_ros_args(args)
    if err:
        log.error("%s", err)
        return 2
    if getattr(args, "remote", "") and not args.check:
        from .remote.operator_side import run_remote

        return run_remote(args)
    if not args.robot:
        log.error("--robot is required (unless --remote)")
        return 2
    if args.check:
        return check(args.robot, args.config)
    try:
        profile = load_profile(args.robot)
        a = resolve_bag_paths(load_assignment(args.config))
        if args.host:
            from .devices.web.endpoint import override_host

            a = override_host(a, args.host)
        errors, warnings = check_against_robot(a, profile)
        if errors:
            for e in errors:
                log.error("%s", e)
            return 1
        if not args.dry_run:
            from .robots.ros_io import ensure_node

            ensure_node("telemoma_teleop")  # once, before devices and robot subscribe
        robot = create_robot(profile, dry_run=args.dry_run)
        session = TeleopSession(a, profile, robot, args.rate)
    except (ConfigError, RobotError, DeviceError) as exc:
        log.error("%s", exc)
        return 1
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    if not args.dry_run:
        import rospy

        rospy.on_shutdown(stop.set)  # e.g. another node took our name: stop (and stop the base)
    # an SSH session that drops sends SIGHUP: stop the robot like on SIGTERM rather than die
    signal.signal(signal.SIGHUP, lambda *_: stop.set())
    from .record.attach import RecordError, attach

    try:
        recording = attach(args, session, profile, a.path, ros=not args.dry_run)
    except RecordError as exc:
        log.error("%s", exc)
        return 1
    try:
        session.start()
    except (RobotError, DeviceError) as exc:
        log.error("%s", exc)
        if recording is not None:
            recording.stop()
        return 1
    watch = None
    if not args.dry_run:
        from .masterwatch import MasterWatch

        watch = MasterWatch().start()  # a lost master is reported within 2 s; the loop keeps running
    console = None
    if getattr(args, "console", None) not in (None, "off"):
        from .remote.console import start_local_console

        console = start_local_console(session, args.console)
    try:
        stats = session.run(duration=args.duration, stop=stop)
    finally:
        session.stop()  # stops the devices, then the robot: zero twist to the base
        if watch is not None:
            watch.stop()
        if console is not None:
            console.stop()
        if recording is not None:
            recording.stop()
    s = stats.summary(session.rate_hz)
    log.info("ran %d ticks in %.1f s (%.1f Hz)", s["ticks"], s["duration_s"], s["rate_hz"])
    return 0
