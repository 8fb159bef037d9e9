"""`telemoma` command line. Each subcommand lives with the concept it serves and exposes
`add_arguments(parser)` and `run(args) -> int`; modules are imported when the command line is
built, so they keep heavy imports (rospy, MediaPipe, OpenVR) inside `run`."""

import argparse
import importlib
import logging
import os
import sys
from typing import List, Optional, Sequence, Tuple

# (command, module, one-line help)
COMMANDS: List[Tuple[str, str, str]] = [
    ("teleop", "telemoma.teleop", "run devices + channel + robot interface (one node)"),
    ("sim", "telemoma.sim.cli", "fake-controller simulator exposing a robot's real ROS interfaces"),
    ("demo", "telemoma.demo", "the whole system on a simulated robot, driven by a recorded session"),
    ("replay", "telemoma.replay_cli", "replay a recorded session (--offline) or episode (--episode) on the robot"),
    ("devices", "telemoma.devices.cli", "list which input devices are present and working"),
    ("vision", "telemoma.devices.vision.cli", "body tracking from a still image or a live camera"),
    ("remote", "telemoma.remote.cli", "remote teleoperation: the robot side's server (remote serve)"),
    ("record", "telemoma.record.cli", "recorded episodes: list them, repair unfinished bags"),
    ("export", "telemoma.record.export.cli", "recorded episodes -> robomimic HDF5 or LeRobot v3 dataset"),
]

# telemoma bench <what>
BENCHES: List[Tuple[str, str, str]] = [
    ("channel", "telemoma.bench.channel", "per-tick consolidation cost and loop jitter"),
    ("ik", "telemoma.kinematics.bench", "global and tracking IK against KDL's solvers"),
    ("loop", "telemoma.robots.bench", "device-to-command latency against the simulator"),
    ("vision", "telemoma.bench.vision", "vision pipeline frame rate, jitter and lag"),
    ("vr", "telemoma.bench.web", "phone/Quest WebSocket latency and VR parser cost"),
    ("remote", "telemoma.bench.remote", "remote link: action round trip, camera frame latency, bandwidth"),
    ("record", "telemoma.bench.record", "control-loop latency with recording off and on (cameras + state)"),
]


def _common() -> argparse.ArgumentParser:
    """-v/-q, accepted before and after the subcommand (SUPPRESS: an absent flag keeps the other's)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help="debug logging")
    p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                   help="warnings and errors only (teleop: no status line)")
    return p


def _add(sub: "argparse._SubParsersAction", name: str, module: str, help_: str) -> None:
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        if exc.name is not None and module.startswith(exc.name):
            return  # that part of the system is not installed/built yet
        raise
    p = sub.add_parser(name, help=help_, description=(mod.__doc__ or help_).strip().split("\n\n")[0],
                       parents=[_common()])
    mod.add_arguments(p)
    p.set_defaults(_run=mod.run)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="telemoma",
        description="TeleMoMa: modular whole-body teleoperation for mobile manipulators (ROS 1).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    parser.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only (teleop: no status line)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module, help_ in COMMANDS:
        _add(sub, name, module, help_)
    bench = sub.add_parser("bench", help="benchmarks that print JSON figures", parents=[_common()],
                           description="Benchmarks: each prints its figures (JSON with --json).")
    bsub = bench.add_subparsers(dest="bench", metavar="WHAT")
    for name, module, help_ in BENCHES:
        _add(bsub, name, module, help_)
    bench.set_defaults(_run=lambda a: (bench.print_help(), 2)[1])
    return parser


def _line_buffered() -> None:
    """Logs reach a file or pipe line by line (`telemoma sim > sim.log`, roslaunch, a test waiting for
    "ready"): Python block-buffers stdout there, and ROS's log handler never flushes it."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(line_buffering=True)
            except (ValueError, OSError):  # a closed or unusual stream: keep it as it is
                pass


def main(argv: Optional[Sequence[str]] = None) -> int:
    _line_buffered()
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s",
                        datefmt="%H:%M:%S")
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # `telemoma ... | head`: the reader left; say nothing more
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (the interpreter flushes stdout at exit)
        except OSError:
            pass
        return 141


if __name__ == "__main__":
    sys.exit(main())
