"""Replay a recorded session. `--offline`: the recorded raw device stream goes through the parsers,
the channel and the robot interface's command computation on virtual time, tick by tick, without
ROS, and the commands the robot would have received are written to a bag (`--commands-out`).
Two offline runs give byte-identical serialised commands, on any machine, under any load.
"""

import argparse
import json
import logging
import sys
from typing import Any, Callable, Dict

log = logging.getLogger("telemoma.replay")

# mode -> runner; a mode is chosen by its flag (--offline). Other modes register here.
MODES: Dict[str, Callable[[argparse.Namespace], int]] = {}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="recorded raw device stream (a ROS 1 bag, e.g. tests/data/demo_session.bag)")
    p.add_argument("--robot", default="tiago", choices=("tiago", "hsr", "fetch"), help="robot (tiago)")
    p.add_argument("--config", default="demo_vr", help="device assignment whose `source: bag` devices replay "
                   "the recording (demo_vr)")
    p.add_argument("--rate", type=float, default=None, help="control rate in Hz (default: the config's, 100)")
    mode = p.add_argument_group("mode")
    mode.add_argument("--offline", dest="mode", action="store_const", const="offline",
                      help="deterministic replay on virtual time, no ROS (writes --commands-out)")
    mode.add_argument("--episode", dest="mode", action="store_const", const="episode",
                      help="send a recorded episode (telemoma --record) to the simulator or robot; the default "
                           "for an episode bag (telemoma.record.replay)")
    from .record.replay import add_episode_arguments

    add_episode_arguments(p)  # --from-current, --tolerance, --yes, --timeout
    p.add_argument("--commands-out", metavar="FILE", default=None,
                   help="offline: write the commands the robot would have received to this bag")
    p.add_argument("--speed", type=float, default=1.0, help="replay speed factor of the recording (1)")
    p.add_argument("--tail", type=float, default=1.0, help="seconds to run after the last recorded message (1)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    mode = getattr(args, "mode", None)
    if mode is None:
        from .record.replay import is_episode

        mode = "episode" if is_episode(args.bag) else None
    if mode is None:
        log.error("choose a replay mode: --offline (deterministic, writes --commands-out) or --episode")
        return 2
    return MODES[mode](args)


def run_offline(args: argparse.Namespace) -> int:
    import os

    from .config import ConfigError
    from .devices.base import DeviceError
    from .offline_replay import replay_offline
    from .robots import RobotError
    from .robots.offline import write_bag

    if not args.commands_out:
        log.error("--offline needs --commands-out FILE (where to write the commands)")
        return 2
    if not (args.speed > 0 and args.tail >= 0) or (args.rate is not None and not 1.0 <= args.rate <= 1000.0):
        log.error("--speed must be > 0, --tail >= 0 and --rate in [1, 1000]")
        return 2
    if not os.path.isfile(args.bag):
        log.error("recorded stream %s does not exist", args.bag)
        return 1
    try:
        res = replay_offline(args.robot, args.bag, args.config, args.rate, args.tail, args.speed)
    except (ConfigError, DeviceError, RobotError) as exc:
        log.error("%s", exc)
        return 1
    write_bag(args.commands_out, res.records)
    summary: Dict[str, Any] = {"robot": res.robot, "ticks": res.ticks, "duration_s": round(res.duration_s, 3),
                               "recorded_messages_replayed": res.delivered, "commands": len(res.records),
                               "topics": _counts(res.records), "commands_out": args.commands_out}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"offline replay ({res.robot}): {res.ticks} ticks, {res.delivered} recorded messages, "
              f"{len(res.records)} commands -> {args.commands_out}")
        for topic, n in summary["topics"].items():
            print(f"  {topic:45s} {n}")
    if not res.records:
        log.error("the replay produced no commands")
        return 1
    return 0


def _counts(records: Any) -> Dict[str, int]:
    out: Dict[str, int] = {}
    for r in records:
        out[r.topic] = out.get(r.topic, 0) + 1
    return dict(sorted(out.items()))


MODES["offline"] = run_offline

if __name__ == "__main__":
    from .cli import main

    sys.exit(main(["replay"] + sys.argv[1:]))


def run_episode(args: argparse.Namespace) -> int:
    from .record.replay import run as run_recorded_episode

    return run_recorded_episode(args)


MODES["episode"] = run_episode
