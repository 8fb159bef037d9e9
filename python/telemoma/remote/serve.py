"""`telemoma remote serve`: the robot side of remote teleoperation.

Runs next to the robot interface (on the robot PC, or beside `telemoma sim`): the channel, its
staleness timeouts, limits and e-stop latch run here, at the control rate, whatever the network does.
The operator connects with `telemoma teleop --remote wss://HOST:PORT --config ...`.

The robot operator decides on take-over requests from the approval page (--approval-page, on
loopback by default: its URL with a fresh token is written next to the token file), from its
standard input (a terminal or a pipe), one command a line: `approve`, `refuse`, `estop`, `reset` or
`status`, or with ROS (not --dry-run) from the services /telemoma/remote/approve, .../refuse and
.../status (std_srvs/Trigger; robot_ros.py). All of them decide through the same code (desk.py).
"""

import argparse
import logging
import os
import signal
import sys
import threading
from typing import Any, Optional, Tuple

from .. import realtime
from ..channel.consolidate import Channel
from ..channel.loop import ControlLoop
from ..channel.schema import Action, SafetySignal
from ..config import ConfigError
from . import DEFAULT_PORT, auth
from .approval_page import ApprovalPage, parse_where
from .console_sources import robot_targets
from .desk import decide_and_wait, status_line
from .server import RemoteServer, ServerSettings
from .streams import LinkStreams
from .video import CameraHub

log = logging.getLogger("telemoma.remote")
DEFAULT_PAGE = "127.0.0.1:0"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..robots import ROBOTS

    p.add_argument("--robot", required=True, choices=ROBOTS, help="robot to drive")
    p.add_argument("--host", default="127.0.0.1",
                   help="address or network interface (wlan0) to listen on (default 127.0.0.1; 0.0.0.0 = all)")
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT})")
    p.add_argument("--token-file", default="", help="shared secret (default ~/.config/telemoma/remote/token, "
                                                    "created with mode 0600 on first start)")
    p.add_argument("--cert-dir", default="", help="TLS certificate directory (default: the phone page's)")
    p.add_argument("--no-tls", action="store_true", help="plain ws:// (only inside a VPN or SSH tunnel)")
    p.add_argument("--rate", type=float, default=100.0, help="control rate in Hz (default 100)")
    p.add_argument("--max-age-ms", type=float, default=250.0,
                   help="drop commands older than this on arrival (default 250)")
    p.add_argument("--link-timeout-ms", type=float, default=3000.0,
                   help="close a link whose pings go unanswered this long (default 3000; the robot has "
                        "stopped long before, at the staleness timeout)")
    p.add_argument("--camera", action="append", default=[], metavar="NAME=TOPIC",
                   help="camera to stream (repeatable; default: the robot profile's head camera)")
    p.add_argument("--no-cameras", action="store_true", help="stream no camera")
    p.add_argument("--depth", action="store_true",
                   help="also offer the profile's depth cameras (NAME_depth, 16-bit PNG in mm; or with "
                        "--synthetic-camera a synthetic head_depth)")
    p.add_argument("--synthetic-camera", default="", metavar="WxH@FPS",
                   help="stream a synthetic pattern camera 'head' instead of ROS topics (tests, benchmarks)")
    p.add_argument("--approval-page", default=DEFAULT_PAGE, metavar="[HOST:]PORT|off",
                   help="the robot operator's page to approve or refuse take-over requests (default "
                        "127.0.0.1:0: loopback, any free port; HOST may be a network interface); its URL, with "
                        "a token made at every start, goes to approval-url.txt beside the token file")
    p.add_argument("--rt-priority", type=int, default=0, metavar="N",
                   help="real-time priority (SCHED_RR 1-49) for the network and control threads; needs root, "
                        "CAP_SYS_NICE or an rtprio limit (default 0: normal scheduling)")
    p.add_argument("--dry-run", action="store_true", help="log commands instead of talking to ROS")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds")


def _synthetic(spec: str) -> Tuple[Tuple[int, int], float]:
    try:
        size, fps = spec.split("@")
        w, h = size.lower().split("x")
        return (int(w), int(h)), float(fps)
    except ValueError:
        raise ValueError(f"--synthetic-camera {spec}: expected WxH@FPS, e.g. 640x480@15") from None


def _stdin_commands(server: RemoteServer, channel: Channel, stop: threading.Event) -> None:
    for line in sys.stdin:
        cmd = line.strip().lower()
        if cmd in ("approve", "refuse"):
            print(decide_and_wait(server, cmd, None, "the robot operator's terminal")[1], flush=True)
        elif cmd == "estop":
            channel.emergency_stop("robot operator")
        elif cmd == "reset":
            channel.submit(SafetySignal(source="robot operator", reset=True))
        elif cmd == "status":
            print(f"{status_line(server, channel)}; stats: {server.stats}", flush=True)
        elif cmd:
            print("commands: approve, refuse, estop, reset, status", flush=True)
        if stop.is_set():
            return


def run(args: argparse.Namespace) -> int:
    from ..robots import RobotError, create_robot, load_profile

    try:
        profile = load_profile(args.robot)
        token_path = args.token_file or auth.default_token_path()
        token, created = auth.ensure_token(token_path)
        synthetic = _synthetic(args.synthetic_camera) if args.synthetic_camera else None
        realtime.check(args.rt_priority)
        from ..devices.web.access import resolve_host

        host = resolve_host(args.host)  # an address, or a network interface such as wlan0
        page_at = parse_where(args.approval_page)
        from .sources import parse_camera_args, profile_cameras, profile_depth_cameras

        topics = {} if (args.no_cameras or synthetic) else (parse_camera_args(args.camera) or profile_cameras(profile))
        depth_topics = profile_depth_cameras(profile) if args.depth and not (args.no_cameras or synthetic) else {}
    except (ConfigError, auth.AuthError, ValueError, OSError) as exc:
        log.error("%s", exc)
        return 1
    if created:  # printed once, on stdout only: logs may be collected elsewhere
        print(f"remote token (shown once; stored in {token_path}, mode 0600) - give it to the operator:\n"
              f"{token}", flush=True)
    else:
        log.info("remote token: %s", token_path)
    if not args.dry_run:
        from ..robots.ros_io import ensure_node

        ensure_node("telemoma_remote")
    try:
        robot = create_robot(profile, dry_run=args.dry_run)
    except RobotError as exc:
        log.error("%s", exc)
        return 1
    channel = Channel(profile, None, args.rate)
    last: dict = {"action": None}

    def on_tick(action: Action) -> None:
        last["action"] = action

    loop = ControlLoop(channel, robot, args.rate, on_tick=on_tick, keep_stats=False)
    hub = CameraHub()
    closers: list = []
    joints: Any = dict
    if synthetic is not None:
        from .sources import SyntheticCamera

        closers.append(SyntheticCamera(hub, "head", synthetic[0], synthetic[1], depth=args.depth).start())
    if not args.dry_run:
        from .sources import JointStates, RosCameras

        joints = JointStates(str(profile.interface.get("joint_states", "/joint_states")))
        closers.append(joints)
        if topics or depth_topics:
            closers.append(RosCameras(hub, topics, depth_topics))
    for name in list(topics) + list(depth_topics):  # the welcome lists the cameras, frames or not yet
        hub.declare(name)

    def observe() -> Tuple[Optional[Any], Optional[Action]]:
        return channel.observation, last["action"]

    settings = ServerSettings(host=host, port=args.port, tls=not args.no_tls, cert_dir=args.cert_dir,
                              max_age_s=args.max_age_ms / 1e3, link_timeout_s=args.link_timeout_ms / 1e3)
    server = RemoteServer(settings, token, channel, profile.name, list(profile.arms), observe, joints,
                          streams=LinkStreams(hub), targets=lambda: robot_targets(robot))
    page = None if page_at is None else ApprovalPage(server, lambda: channel.estopped, page_at[0], page_at[1],
                                                     not args.no_tls, args.cert_dir, os.path.dirname(token_path))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda *_: stop.set())
    try:
        robot.start()
        server.start()
        if page is not None:
            try:
                page.start()
            except RuntimeError as exc:
                if args.approval_page != DEFAULT_PAGE:
                    raise  # the page asked for: a clear error
                log.error("%s: approve take-overs from this terminal or the ROS services", exc)
                page = None
    except (RobotError, RuntimeError) as exc:
        log.error("%s", exc)
        server.stop()
        robot.stop()
        return 1
    print(f"listening on {'ws' if args.no_tls else 'wss'}://{host}:{server.port} for {profile.name}"
          + (f"; certificate SHA-256 {server.fingerprint}" if not args.no_tls else ""), flush=True)
    if sys.stdin is not None and not sys.stdin.closed:  # a terminal, or a pipe from a supervising program
        threading.Thread(target=_stdin_commands, args=(server, channel, stop), daemon=True).start()
    if not args.dry_run:
        import rospy

        from .robot_ros import RobotOperatorServices

        rospy.on_shutdown(stop.set)
        closers.append(RobotOperatorServices(server, channel))
    server.call(lambda: realtime.apply(args.rt_priority, "remote server loop"))
    realtime.apply(args.rt_priority, "control loop")
    try:
        loop.run(duration=args.duration, stop=stop)
    finally:
        if page is not None:
            page.stop()
        server.stop()
        robot.stop()
        for c in closers:
            c.close()
    return 0
