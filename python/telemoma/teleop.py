"""Run devices + teleoperation channel + robot interface in one node (low latency).

Settings come from the flags, else the node's private parameters (~robot, ~config, ~rate, ~profile,
~devices/NAME/KEY; `_rate:=50` works as in any rospy node), else the YAML files. With --check, only
validate the configuration - its structure, the robot's parts and every device's params - and exit
0 (valid) or 1 (errors listed, each with file:line or the parameter). With --dry-run, a built-in
robot logs the consolidated commands instead of talking to ROS.
"""

import argparse
import logging
import math
import signal
import sys
import threading
from typing import Any, Dict, List, Optional

from . import realtime
from .channel.assignment import Assignment, check_against_robot
from .channel.consolidate import Channel
from .channel.loop import ControlLoop, LoopStats
from .config import ConfigError
from .devices.base import Device, DeviceError
from .devices.build import build_devices, check_devices
from .devices.replay import BagReplayer, start_device
from .robots import ROBOTS, RobotError, RobotInterface, create_robot
from .robots.profile import RobotProfile

log = logging.getLogger("telemoma.teleop")


class TeleopSession:
    """Devices feeding a channel, consolidated at a fixed rate into a robot."""

    def __init__(self, assignment: Assignment, profile: RobotProfile, robot: RobotInterface,
                 rate_hz: Optional[float] = None, require_deadman: Optional[bool] = None) -> None:
        self.assignment = assignment
        self.profile = profile
        self.robot = robot
        self.rate_hz = float(assignment.rate_hz if rate_hz is None else rate_hz)
        self.recording = ""  # the bag being recorded ("" = none), shown on /telemoma/status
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

    def run(self, duration: Optional[float] = None, stop: Optional[threading.Event] = None,
            rt_priority: int = 0) -> LoopStats:
        """Runs the loop in the calling thread; `rt_priority` > 0: that thread is SCHED_RR meanwhile."""
        rt = realtime.apply(rt_priority, "control loop")
        try:
            return self.loop.run(duration=duration, stop=stop)
        finally:
            if rt:
                realtime.normal()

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


def _out(msg: str, err: bool) -> None:
    print(msg, file=sys.stderr if err else sys.stdout)


def check(settings: Any) -> int:
    a, profile = settings.assignment, settings.profile
    errors, warnings = check_against_robot(a, profile)
    errors += [_with_params(e, settings) for e in check_devices(a, set(profile.parts))]  # every device's params
    for w in warnings:
        _out(f"warning: {w}", True)
    for e in errors:
        _out(f"error: {e}", True)
    if errors:
        return 1
    owners = ", ".join(f"{p}<-{d}" for p, d in sorted(a.owner.items()) if p in profile.parts)
    _out(f"ok: {a.path} is valid for {profile.name} at {settings.rate_hz:g} Hz ({owners})", False)
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", choices=ROBOTS, help="robot to drive (default: the ~robot parameter; not with --remote)")
    p.add_argument("--config", help="device assignment: a name in configs/ or a YAML path (default: ~config)")
    p.add_argument("--profile", help="robot profile: a name in configs/robots/ or a YAML path (default: ~profile, "
                                     "else configs/robots/ROBOT.yaml)")
    p.add_argument("--check", action="store_true", help="validate the config against the robot and exit")
    p.add_argument("--dry-run", action="store_true", help="log commands instead of talking to ROS")
    p.add_argument("--rate", type=float, default=None,
                   help="control rate in Hz, 1..1000 (default: ~rate, else the config's rate_hz, else 100)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds (> 0)")
    p.add_argument("--host", default=None, help="serve the phone/Quest page on this address or interface (e.g. "
                   "wlan0, 0.0.0.0 = all) instead of the config's (default: 127.0.0.1, this machine only)")
    p.add_argument("--anonymous", action="store_true",
                   help="a unique node name (telemoma_teleop_<pid>_<time>); default: telemoma_teleop (or __name:=)")
    from .remote.operator_side import add_remote_arguments

    add_remote_arguments(p)  # --remote, --console, ...
    from .record.attach import add_record_arguments

    add_record_arguments(p)  # --record DIR, --task, --operator (telemoma.record)
    # roslaunch and rosrun users append remappings and parameters (__name:=..., _rate:=50, /a:=/b).
    p.add_argument("ros_args", nargs="*", help=argparse.SUPPRESS)


def _check_args(args: argparse.Namespace) -> Optional[str]:
    bad = [a for a in getattr(args, "ros_args", []) or [] if ":=" not in a]
    if bad:
        return f"unexpected arguments: {' '.join(bad)}"
    if args.rate is not None and not (math.isfinite(args.rate) and 1.0 <= args.rate <= 1000.0):
        return f"--rate: the control rate must be a number of Hz in [1, 1000], got {args.rate:g}"
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        return f"--duration: expected a number of seconds > 0, got {args.duration:g}"
    return None


def _with_params(msg: str, settings: Any) -> str:
    """A device error about a value that came from a ~devices/NAME/KEY parameter says so."""
    if settings is None:
        return msg
    names = sorted(p for dev, keys in settings.overridden.items() for k, p in keys.items()
                   if f"device {dev!r}" in msg or f"'{k}'" in msg or f"{k} " in msg or f"{k}:" in msg)
    return f"{msg} (set by {', '.join(names)})" if names else msg


def _under_roslaunch(argv: List[str]) -> bool:
    return any(a.startswith("__log:=") for a in argv)


def _init_ros(args: argparse.Namespace) -> str:
    from .robots.ros_io import ensure_node

    return ensure_node("telemoma_teleop", anonymous=args.anonymous)


def _settings(args: argparse.Namespace, node: Optional[str]) -> Any:
    from .node.params import argv_params, resolve, ros_private_params

    private = ros_private_params() if node else argv_params(args.ros_args)
    return resolve(args.robot, args.config, args.rate, args.profile, private, node or "/telemoma_teleop")


def _check_description(profile: RobotProfile) -> None:
    import rospy

    from .node.description import mismatch

    param = str(profile.interface.get("urdf_param", "/robot_description"))
    try:
        xml = rospy.get_param(param, None)
    except (OSError, rospy.ROSException):
        return
    err = mismatch(xml, profile.name, rospy.resolve_name(param))
    if err:
        raise RobotError(err)


def run(args: argparse.Namespace) -> int:
    err = _check_args(args)
    if err:
        log.error("%s", err)
        return 2
    if getattr(args, "remote", "") and not args.check:
        from .remote.operator_side import run_remote

        return run_remote(args)
    quiet = bool(getattr(args, "quiet", False))
    node: Optional[str] = None
    settings: Any = None
    try:
        if not (args.check or args.dry_run):
            node = _init_ros(args)
        settings = _settings(args, node)
        log.debug("settings in force: %s", settings.in_force())
        if args.check:
            return check(settings)
        profile, a = settings.profile, resolve_bag_paths(settings.assignment)
        if args.host:
            from .devices.web.endpoint import override_host

            a = override_host(a, args.host)
        settings.assignment = a
        errors, _ = check_against_robot(a, profile)
        if errors:
            for e in errors:
                log.error("%s", e)
            return 1
        if node:
            _check_description(profile)
        robot = create_robot(profile, dry_run=args.dry_run)
        session = TeleopSession(a, profile, robot, settings.rate_hz)
    except (ConfigError, RobotError, DeviceError, ValueError) as exc:
        msg = _with_params(str(exc), settings)
        if args.check:
            _out(f"error: {msg}", True)
        else:
            log.error("%s", msg)
        return 1
    log.info("%s: %s on %s at %g Hz", node or "dry run", a.path, profile.name, settings.rate_hz)
    return _run_session(args, session, settings, node, quiet)


def _run_session(args: argparse.Namespace, session: TeleopSession, settings: Any, node: Optional[str],
                 quiet: bool) -> int:
    from .node import statusline

    stop = threading.Event()
    running = threading.Event()

    def on_signal(*_: object) -> None:
        stop.set()
        if not running.is_set():  # connecting: the waits are in this thread, interrupt them now
            raise KeyboardInterrupt()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    # an SSH session that drops sends SIGHUP: stop the robot like on SIGTERM rather than die
    signal.signal(signal.SIGHUP, on_signal)
    if node:
        import rospy

        rospy.on_shutdown(stop.set)  # e.g. another node took our name: stop (and stop the base)
    from .record.attach import RecordError, attach

    try:
        recording = attach(args, session, session.profile, settings.assignment.path, ros=not args.dry_run)
    except RecordError as exc:
        log.error("%s", exc)
        return 1
    session.recording = str(args.record) if recording is not None else ""  # shown on /telemoma/status
    line = statusline.make(quiet, _under_roslaunch(args.ros_args))
    extras: Any = None
    watch: Any = None
    console: Any = None
    stats: Optional[LoopStats] = None
    rc = 0
    try:
        log.info("connecting to %s (Ctrl-C stops)", "the dry-run robot" if not node else session.profile.name)
        session.start()
        if node:
            from .node.runtime import NodeRuntime

            extras = NodeRuntime(session, settings, node, line)
        else:
            from .node.runtime import LocalStatus

            extras = LocalStatus(session, line)
        extras.start()
        if node:
            from .masterwatch import MasterWatch

            watch = MasterWatch().start()  # a lost master is reported within 2 s; the loop keeps running
        if getattr(args, "console", None) not in (None, "off"):
            from .remote.console import start_local_console

            console = start_local_console(session, args.console)
        running.set()
        stats = session.run(duration=args.duration, stop=stop, rt_priority=getattr(args, "rt_priority", 0))
    except (RobotError, DeviceError) as exc:
        log.error("%s", exc)
        rc = 1
    except KeyboardInterrupt:
        log.warning("interrupted while connecting: stopped")
        rc = 130
    finally:
        running.set()
        if extras is not None:
            extras.stop()
        session.stop()  # whatever happened: the devices, then the robot (zero twist to the base)
        if watch is not None:
            watch.stop()
        if console is not None:
            console.stop()
        if recording is not None:
            recording.stop()
    if stats is not None:
        s = stats.summary(session.rate_hz)
        log.info("ran %d ticks in %.1f s (%.1f Hz, %d overruns)", s["ticks"], s["duration_s"], s["rate_hz"],
                 s["overruns"])
    return rc
