"""Recordings on disk: list a recording directory's episodes, repair unfinished bags.

`telemoma record repair DIR` reindexes every bag a killed recorder left (episode_NNNN.active.bag),
marks it `interrupted` and renames it episode_NNNN.bag. `telemoma record list DIR` prints each
episode's outcome, length and quality flags.
"""

import argparse
import glob
import logging
import os

log = logging.getLogger("telemoma.record")


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="record_cmd", metavar="ACTION")
    r = sub.add_parser("repair", help="reindex unfinished episode bags and mark them interrupted")
    r.add_argument("directory")
    ls = sub.add_parser("list", help="episodes in a recording directory")
    ls.add_argument("directory")


def run(args: argparse.Namespace) -> int:
    from .bagread import BagReadError, read_episode
    from .repair import repair_dir

    cmd = getattr(args, "record_cmd", None)
    if cmd is None:
        log.error("say what to do: telemoma record repair DIR | telemoma record list DIR")
        return 2
    if not os.path.isdir(args.directory):
        log.error("%s: no such directory", args.directory)
        return 1
    if cmd == "repair":
        results = repair_dir(args.directory)
        if not results:
            print(f"{args.directory}: nothing to repair")
        bad = 0
        for path, outcome in results:
            print(f"{path}: {outcome}")
            bad += outcome != "interrupted"
        return 1 if bad else 0
    rc = 0
    for path in sorted(glob.glob(os.path.join(args.directory, "episode_*.bag"))):
        if path.endswith(".active.bag"):
            print(f"{path}: unfinished (run `telemoma record repair {args.directory}`)")
            continue
        try:
            m = read_episode(path, meta_only=True).meta
        except BagReadError as exc:
            print(f"{path}: unreadable: {exc}")
            rc = 1
            continue
        print(f"{os.path.basename(path)}  {m.get('outcome', '?'):11s} {m.get('ticks', 0):6d} ticks "
              f"{m.get('duration_s', 0.0):7.1f} s  task {m.get('task') or '-'}  flags: "
              f"{', '.join(m.get('flags') or []) or '-'}")
    return rc
