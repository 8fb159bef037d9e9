"""Export recorded episodes as a dataset: robomimic HDF5 or a LeRobot v3 directory.

Reads episode bags (files, or every episode_*.bag in a directory), keeps the successful ones (add
outcomes with --include), aligns actions, observations and camera frames per control tick and writes
the dataset atomically (temporary file/directory renamed at the end), streaming each episode's
images chunk by chunk. Shows a progress bar per episode on a terminal (plain lines otherwise) and a
summary table.
"""

import argparse
import glob
import logging
import os
import sys
from typing import Any, List, Optional, Tuple

log = logging.getLogger("telemoma.export")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("inputs", nargs="+", metavar="DIR_OR_BAG", help="recording directories or episode bags")
    p.add_argument("--format", required=True, choices=("robomimic", "lerobot"), help="dataset layout")
    p.add_argument("--out", required=True, help="robomimic: FILE.hdf5; lerobot: a new directory")
    p.add_argument("--include", default="", help="also export these outcomes, e.g. failure,interrupted")
    p.add_argument("--hz", type=float, default=None, help="rows per second (default: every recorded tick)")
    p.add_argument("--action", default="delta", choices=("delta", "absolute"), help="arm action (delta)")
    p.add_argument("--parts", default="arms,grippers,base",
                   help="action blocks in order from arms,grippers,base,torso,head (arms,grippers,base)")
    p.add_argument("--image-size", default="128x128", help="WxH of exported images, or 'native' (128x128)")
    p.add_argument("--no-images", action="store_true", help="low-dimensional observations only")
    p.add_argument("--valid-fraction", type=float, default=0.1, help="robomimic mask/valid share (0.1)")
    p.add_argument("--robot", default=None, help="refuse episodes recorded on another robot")
    p.add_argument("--config", default=None, help="refuse episodes recorded with another device config")


def find_bags(inputs: List[str]) -> List[str]:
    out: List[str] = []
    for x in inputs:
        if os.path.isdir(x):
            found = sorted(glob.glob(os.path.join(x, "episode_*.bag")))
            found = [f for f in found if not f.endswith(".active.bag")]
            if not found:
                raise ValueError(f"{x}: no episode_*.bag in this directory")
            out.extend(found)
        elif os.path.isfile(x):
            out.append(x)
        else:
            raise ValueError(f"{x}: no such file or directory")
    return out


def _size(text: str) -> Optional[Tuple[int, int]]:
    if text == "native":
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--image-size: expected WxH (e.g. 128x128) or native, got {text!r}") from None
    if not (8 <= w <= 4096 and 8 <= h <= 4096):
        raise ValueError(f"--image-size: {w}x{h} is out of range")
    return w, h


def _terminate_cleanly() -> None:
    """SIGTERM -> SystemExit, so the writers' cleanup removes their temporary file (a killed export of a
    long episode would otherwise leave gigabytes behind)."""
    import signal
    import threading

    from . import cancel

    if threading.current_thread() is threading.main_thread():
        def on_term(signum: int, frame: Any) -> None:
            cancel.request(128 + signum)
            raise SystemExit(128 + signum)

        signal.signal(signal.SIGTERM, on_term)


def run(args: argparse.Namespace) -> int:
    _terminate_cleanly()
    from ...config import ConfigError
    from ...robots.profile import load_profile
    from ..bagread import BagReadError, read_episode
    from .progress import Progress
    from .rows import Options, build_rows

    try:
        include = {"success"} | {s.strip() for s in args.include.split(",") if s.strip()}
        bad = include - {"success", "failure", "interrupted"}
        if bad:
            raise ValueError(f"--include: unknown outcome(s) {sorted(bad)}; use failure, interrupted")
        parts = tuple(p.strip() for p in args.parts.split(",") if p.strip())
        opts = Options(hz=args.hz, action=args.action, parts=parts,
                       image_size=_size(args.image_size), cameras=not args.no_images)
        bags = find_bags(args.inputs)
        chosen: List[Any] = []
        robot = args.robot
        for path in bags:
            meta = read_episode(path, meta_only=True).meta
            if meta.get("outcome") not in include:
                print(f"skip {path}: {meta.get('outcome')}", file=sys.stderr)
                continue
            if robot is None:
                robot = meta.get("robot")
            if meta.get("robot") != robot:
                raise BagReadError(f"{path}: recorded on {meta.get('robot')!r}, the others on {robot!r}")
            if args.config and os.path.basename(str(meta.get("config", ""))) != os.path.basename(args.config):
                raise BagReadError(f"{path}: recorded with config {meta.get('config')!r}, not {args.config!r}")
            chosen.append(path)
        if not chosen:
            raise BagReadError(f"no episode to export (outcomes {sorted(include)}) in {', '.join(args.inputs)}")
        profile = load_profile(str(robot))
        specs = list(profile.cameras) if opts.cameras else []
        topics = [t for c in specs for t in c.topics()]
        episodes, rows = [], []
        for i, path in enumerate(chosen):
            print(f"reading [{i + 1}/{len(chosen)}] {path}", file=sys.stderr, flush=True)
            ep = read_episode(path, topics)
            arms = list(ep.meta.get("arms") or profile.arms)
            if tuple(arms) != tuple(profile.arms):
                raise BagReadError(f"{path}: arm slots {arms} do not match the {robot} profile {list(profile.arms)}")
            episodes.append(ep)
            rows.append(build_rows(ep, arms, specs, opts))
        progress = Progress(len(rows))
        layout = rows[0].layout
        env_kwargs = {"robot": robot, "config": episodes[0].meta.get("config"),
                      "config_text": episodes[0].meta.get("config_text"), "action_layout": layout,
                      "action_mode": opts.action, "observation_keys": rows[0].obs_info,
                      "rate_hz": args.hz or episodes[0].meta.get("rate_hz"), "image_size": args.image_size}
        if args.format == "robomimic":
            from .robomimic import write_robomimic

            res = write_robomimic(args.out, episodes, rows, env_kwargs, args.valid_fraction, progress)
        else:
            from .lerobot import write_lerobot

            fps = int(round(args.hz or float(episodes[0].meta.get("rate_hz") or 100)))
            res = write_lerobot(args.out, episodes, rows, fps, str(robot), env_kwargs, progress)
    except (ValueError, OSError, ConfigError) as exc:  # BagReadError is a ValueError
        log.error("%s", exc)
        return 1
    print(f"{'episode':>8} {'outcome':>11} {'rows':>7} {'seconds':>8}  flags")
    for ep, r in zip(episodes, rows):
        print(f"{ep.meta.get('index', '?'):>8} {ep.outcome:>11} {len(r.actions):>7} {ep.duration:>8.1f}  "
              f"{', '.join(ep.meta.get('flags') or []) or '-'}")
    print(f"wrote {res}")
    return 0
