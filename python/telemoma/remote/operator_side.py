"""`telemoma teleop --remote wss://HOST:PORT --config ...`: the operator side, without ROS.

The devices and the channel run here exactly as in local teleop; the robot is a RemoteRobot whose
apply() sends each tick's consolidated action to `telemoma remote serve` and whose observe() returns
what the robot side last sent. The robot side applies its own staleness, limits and e-stop.
"""

import argparse
import logging
import signal
import threading
from typing import Any, Dict, List, Optional

from ..channel.profile import RobotProfile
from ..channel.robot import RobotInterface
from ..channel.schema import Action, Observation
from .client import RemoteLink, read_settings

log = logging.getLogger("telemoma.remote")


class RemoteRobot(RobotInterface):
    def __init__(self, profile: RobotProfile, link: RemoteLink) -> None:
        super().__init__(profile)
        self.link = link
        self.last_action: Optional[Action] = None
        self.sent = 0

    def start(self) -> None:
        pass  # the link is up before the session is built (it tells which robot this is)

    def stop(self) -> None:
        self.link.stop()  # signs off: the robot side stops the robot

    def observe(self) -> Optional[Observation]:
        return self.link.observation

    def apply(self, action: Action) -> None:
        self.last_action = action
        if self.link.connected:  # while the link is down nothing is kept to be sent later
            self.link.send_action(action)
            self.sent += 1


def add_remote_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("remote teleoperation (docs/remote.md)")
    g.add_argument("--remote", default="", metavar="wss://HOST:PORT",
                   help="drive a robot served by `telemoma remote serve` (then --robot is optional)")
    g.add_argument("--token-file", default="", help="the robot's token (default ~/.config/telemoma/remote/token; "
                                                    "or set TELEMOMA_REMOTE_TOKEN)")
    g.add_argument("--fingerprint", default="", help="the robot's certificate SHA-256 (default: remembered on "
                                                     "first contact in ~/.config/telemoma/remote/known_robots)")
    from .. import realtime

    realtime.add_argument(g, "the control thread (and with --remote the link's)")
    g.add_argument("--operator", default="", help="your name, shown to the robot side (default: login name)")
    g.add_argument("--video", default="640x480@15:70", metavar="WxH@FPS:QUALITY",
                   help="camera stream settings, adapted down on a slow link (default 640x480@15:70; 'off')")
    g.add_argument("--console", default=None, metavar="[HOST:]PORT",
                   help="serve the operator console here (remote default 127.0.0.1:8600; 'off')")


def video_requests(spec: str) -> List[Dict[str, Any]]:
    if spec == "off":
        return []
    try:
        size, rest = spec.split("@")
        fps, _, q = rest.partition(":")
        w, h = size.lower().split("x")
        return [{"camera": "*", "width": int(w), "height": int(h), "fps": float(fps), "quality": int(q or 70),
                 "adaptive": True}]
    except ValueError:
        raise ValueError(f"--video {spec}: expected WxH@FPS:QUALITY, e.g. 640x480@15:70, or off") from None


def run_remote(args: argparse.Namespace) -> int:
    from ..channel.assignment import check_against_robot, load_assignment
    from ..config import ConfigError
    from ..devices.base import DeviceError
    from ..robots import RobotError, load_profile
    from ..teleop import TeleopSession, resolve_bag_paths
    from .auth import AuthError

    if getattr(args, "record", None):
        log.error("--record is not available with --remote (the recorder needs the robot's ROS graph): record "
                  "with a local teleop session")
        return 1
    try:
        settings = read_settings(args.remote, args.token_file, args.operator, args.fingerprint)
        settings.video = video_requests(args.video)
        from .. import realtime

        settings.rt_priority = realtime.check(args.rt_priority)
        a = resolve_bag_paths(load_assignment(args.config))
        if getattr(args, "host", None):  # where the phone/Quest page of a local device listens
            from ..devices.web.endpoint import override_host

            a = override_host(a, args.host)
    except (AuthError, ConfigError, ValueError) as exc:
        log.error("%s", exc)
        return 1
    link = RemoteLink(settings)
    link.start()
    if not link.welcomed.wait(15.0) or link.fatal:
        log.error("%s", link.fatal or f"no answer from {args.remote} within 15 s (is `telemoma remote serve` "
                                      f"running there, and the port open?)")
        link.stop()
        return 1
    if args.robot and args.robot != link.robot:
        log.error("--robot %s, but %s serves %s", args.robot, args.remote, link.robot)
        link.stop()
        return 1
    try:
        profile = load_profile(link.robot)
        errors, warnings = check_against_robot(a, profile)
        for e in errors:
            log.error("%s", e)
        if errors:
            link.stop()
            return 1
        robot = RemoteRobot(profile, link)
        session = TeleopSession(a, profile, robot, args.rate)
    except (ConfigError, RobotError, DeviceError) as exc:
        log.error("%s", exc)
        link.stop()
        return 1
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda *_: stop.set())
    console = None
    where = "127.0.0.1:8600" if args.console is None else args.console
    if where != "off":
        from .console import ConsoleServer, RemoteConsoleSource

        try:
            console = ConsoleServer(RemoteConsoleSource(session, link), where)
            console.start()
        except (RuntimeError, ValueError, OSError) as exc:
            log.error("operator console: %s", exc)
            console = None
    try:
        session.start()
    except (RobotError, DeviceError) as exc:
        log.error("%s", exc)
        session.stop()
        return 1
    realtime.apply(settings.rt_priority, "operator control loop")
    try:
        stats = session.run(duration=args.duration, stop=stop)
    finally:
        session.stop()
        if console is not None:
            console.stop()
    s = stats.summary(session.rate_hz)
    log.info("ran %d ticks in %.1f s (%.1f Hz); link: %s", s["ticks"], s["duration_s"], s["rate_hz"],
             {k: v for k, v in link.summary().items() if k in ("action_rtt_ms", "connects", "reconnect_s")})
    return 0
