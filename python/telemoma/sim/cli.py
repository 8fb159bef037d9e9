"""Fake-controller simulator: one ROS node exposing a robot's real controller topics, actions and state.

`telemoma sim --robot tiago|hsr|fetch` (needs a running ROS master). The robot's interfaces, joints,
timeouts and initial pose come from telemoma/sim/robots/<robot>.yaml (or --config). Ctrl-C stops it.
`--list` prints what it would expose and exits: no ROS master needed, a running simulator is untouched.
`--params` prints every key of a sim config file (declared in sim/schema.py) with its type and meaning.
The node is /telemoma_sim (`--name`, `__name:=`, or `--anonymous` for a unique one).
"""

import argparse
import logging
import os
import sys

from .config import ROBOTS

log = logging.getLogger("telemoma.sim")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", choices=ROBOTS, help="robot to simulate (required unless --config is given)")
    p.add_argument("--config", metavar="YAML", help="a sim config file instead of the bundled one")
    p.add_argument("--camera", action="store_true",
                   help="also publish the robot's cameras from a child process (node NAME_cameras): a synthetic "
                        "head-camera image + camera_info (+ /compressed) at a few Hz, and the robot profile's RGB-D "
                        "streams (JPEG colour, PNG depth) at their rates")
    p.add_argument("--camera-sched", choices=("batch", "normal"), default="batch",
                   help="the camera process's Linux scheduling class (batch: a frame falling due never preempts "
                        "another process's running thread, as a robot's camera drivers on the robot's own computer "
                        "cannot; normal: the default class)")
    p.add_argument("--sched", choices=("normal", "batch"), default="normal",
                   help="the simulator process's Linux scheduling class (normal). batch: its controllers never "
                        "preempt another process's running thread when a command wakes them, as a robot's "
                        "controllers on the robot's own computer cannot (`bench record` uses it)")
    p.add_argument("--rate", type=float, metavar="HZ", help="integration rate (default: the config's rate_hz)")
    p.add_argument("--name", default="telemoma_sim", help="ROS node name (default telemoma_sim)")
    p.add_argument("--anonymous", action="store_true", help="a unique node name (NAME_<pid>_<time>)")
    p.add_argument("--keep-description", action="store_true",
                   help="never set /robot_description (by default it is set from the bundled URDF if absent)")
    p.add_argument("--list", action="store_true",
                   help="print what the simulator exposes and exit (starts no node, needs no ROS master)")
    p.add_argument("--params", action="store_true",
                   help="print every key a sim config file takes (type, range, default, meaning) and exit")
    p.add_argument("--markdown", action="store_true", help="with --params: a Markdown table")
    # roslaunch appends __name:=... __log:=... remappings: accept them here, rospy reads them from sys.argv
    p.add_argument("ros_args", nargs="*", help=argparse.SUPPRESS)


def run(args: argparse.Namespace) -> int:
    bad = [a for a in args.ros_args if ":=" not in a]
    if bad:
        print(f"telemoma sim: unexpected arguments {bad} (see --help)", file=sys.stderr)
        return 2
    if args.params:
        from telemoma.config.fields import table

        from .schema import SCHEMA

        print(table(SCHEMA, markdown=args.markdown))
        return 0
    if args.robot is None and args.config is None:
        print(f"telemoma sim: give --robot {{{','.join(ROBOTS)}}} or --config YAML", file=sys.stderr)
        return 2
    if args.rate is not None and not (args.rate > 0 and args.rate <= 1000):
        print(f"telemoma sim: --rate must be in (0, 1000] Hz, got {args.rate}", file=sys.stderr)
        return 2

    from .camera_proc import set_sched

    set_sched(args.sched)  # before any thread starts: they all inherit it
    from telemoma.config import ConfigError

    from . import config as simconfig

    try:
        cfg = simconfig.load(args.robot, args.config)
    except ConfigError as exc:
        print(f"telemoma sim: {exc}", file=sys.stderr)
        return 2
    if args.rate is not None:
        import dataclasses

        cfg = dataclasses.replace(cfg, rate_hz=args.rate)
    if args.list:
        from .listing import exposed

        print("\n".join(exposed(cfg, camera=args.camera, set_description=not args.keep_description)))
        return 0

    import rosgraph

    uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    if not rosgraph.is_master_online():
        print(f"telemoma sim: no ROS master at {uri}: start roscore (or set ROS_MASTER_URI)", file=sys.stderr)
        return 1

    try:
        import telemoma.msgs  # noqa: F401  (makes control_msgs importable)
        from telemoma.msgs import MessagesNotGenerated, control_msgs

        control_msgs()
    except MessagesNotGenerated as exc:
        print(f"telemoma sim: {exc}", file=sys.stderr)
        return 1

    import rospy

    from .node import SimNode

    try:
        node = SimNode(cfg, camera=args.camera, set_description=not args.keep_description,
                       camera_sched=args.camera_sched)
    except (OSError, ValueError) as exc:
        print(f"telemoma sim: {exc}", file=sys.stderr)
        return 1
    from ..rosnode import init_node
    from .camera_proc import CameraProcessError

    init_node(args.name, anonymous=args.anonymous, disable_signals=False)
    try:
        node.start()
    except CameraProcessError as exc:
        print(f"telemoma sim: {exc}", file=sys.stderr)
        node.stop()
        return 1
    rospy.loginfo("telemoma sim (%s, %s) ready at %.0f Hz as %s; exposes:\n  %s", cfg.robot, cfg.path, cfg.rate_hz,
                  rospy.get_name(), "\n  ".join(node.exposed))
    try:
        node.spin()
    finally:
        node.stop()
    rospy.loginfo("telemoma sim: stopped")
    return 0
