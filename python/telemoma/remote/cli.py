"""Remote teleoperation over a network (docs/remote.md).

`telemoma remote serve --robot R` runs the robot side; the operator runs
`telemoma teleop --remote wss://HOST:PORT --config ...` (no ROS needed there).
"""

import argparse

from . import serve


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="remote_command", metavar="WHAT")
    s = sub.add_parser("serve", help="the robot side: channel safety, cameras, WebSocket server",
                       description=(serve.__doc__ or "").strip().split("\n\n")[0])
    serve.add_arguments(s)
    s.set_defaults(_remote=serve.run)
    p.set_defaults(_remote=None, _remote_parser=p)


def run(args: argparse.Namespace) -> int:
    if args._remote is None:
        args._remote_parser.print_help()
        return 2
    return int(args._remote(args) or 0)
