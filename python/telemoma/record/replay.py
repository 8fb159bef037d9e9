"""Send a recorded episode's consolidated actions to the simulator or a robot, then report how
closely the end effectors followed the recorded path.

The actions go through the same channel and safety model as a live session: each recorded tick
becomes device samples (arm deltas with their engaged flag, grippers, base twist, torso, head) that
the channel consolidates with its staleness timeouts, per-robot limits and e-stop latch. It starts
only when the robot is near the episode's first observed end-effector poses (--tolerance), or from
wherever it is with --from-current (deltas re-anchor there; the error is then measured against the
recorded path shifted to the current start), and only after the operator confirms (--yes skips).
"""

import argparse
import logging
import signal
import sys
import threading
import time
from typing import Any, Dict, List, Optional

import numpy as np

log = logging.getLogger("telemoma.replay")
SOURCE = "episode_replay"


def add_episode_arguments(p: argparse.ArgumentParser) -> None:
    """The episode mode's options (`telemoma replay EPISODE.bag --robot R`, replay_cli.py)."""
    g = p.add_argument_group("episode mode (a bag recorded with --record)")
    g.add_argument("--from-current", action="store_true",
                   help="start from the robot's current pose instead of requiring the episode's start pose")
    g.add_argument("--tolerance", type=float, default=0.02,
                   help="how near (m) each end effector must be to the episode's start pose (0.02)")
    g.add_argument("--yes", action="store_true", help="do not ask for confirmation")
    g.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the robot (10)")


def is_episode(path: str) -> bool:
    """Whether `path` is a recorded episode (it has a /telemoma/episode message)."""
    from .bagread import BagReadError, read_episode

    try:
        read_episode(path, meta_only=True)
    except BagReadError:
        return False
    return True


def _pos(obs_msg: Any) -> Dict[str, np.ndarray]:
    return {a.side: np.array([a.pose.position.x, a.pose.position.y, a.pose.position.z]) for a in obs_msg.arms}


def recorded_samples(action: Any, stamp: float) -> List[Any]:
    """One recorded tick as channel samples, stamped `stamp`."""
    from ..channel.schema import ArmCommand, BaseCommand, GripperCommand, HeadCommand, TorsoCommand

    out: List[Any] = []
    for a in action.arms:
        if a.mode == "delta" or not a.engaged:
            out.append(ArmCommand(side=a.side, source=SOURCE, delta=np.asarray(a.delta, float), engaged=bool(a.engaged),
                                  stamp=stamp))
        elif a.mode == "pose":
            out.append(ArmCommand(side=a.side, source=SOURCE, pose=np.asarray(a.pose, float), engaged=True,
                                  stamp=stamp))
        if a.has_gripper:
            out.append(GripperCommand(side=a.side, opening=float(a.gripper), source=SOURCE, stamp=stamp))
    out.append(BaseCommand(twist=np.asarray(action.base, float), source=SOURCE, stamp=stamp))
    if action.has_torso_height:
        out.append(TorsoCommand(source=SOURCE, height=float(action.torso_height), stamp=stamp))
    elif action.torso_delta:
        out.append(TorsoCommand(source=SOURCE, delta=float(action.torso_delta), stamp=stamp))
    if action.has_head:
        out.append(HeadCommand(pan=float(action.head_pan), tilt=float(action.head_tilt), source=SOURCE,
                               relative=bool(action.head_relative), stamp=stamp))
    return out


def path_error(recorded: Dict[str, np.ndarray], rec_t: np.ndarray, replayed: Dict[str, np.ndarray],
               rep_t: np.ndarray) -> Dict[str, Dict[str, float]]:
    """Per arm: distance (mm) from each recorded point to the nearest replayed point (the path), and
    between the recorded end point and where the replay was at the same time since its start."""
    out = {}
    for side, rec in recorded.items():
        rep = replayed.get(side)
        if rep is None or not len(rep) or not len(rec):
            continue
        d = np.sqrt(((rec[:, None, :] - rep[None, :, :]) ** 2).sum(-1)).min(axis=1) * 1e3
        k = min(len(rep) - 1, int(np.searchsorted(rep_t, rec_t[-1], side="left")))
        out[side] = {"mean_mm": float(d.mean()), "p95_mm": float(np.percentile(d, 95)), "max_mm": float(d.max()),
                     "final_mm": float(np.linalg.norm(rec[-1] - rep[k]) * 1e3), "points": int(len(rec))}
    return out


class EpisodeReplay:
    def __init__(self, episode: Any, profile: Any, robot: Any, from_current: bool = False,
                 tolerance: float = 0.02) -> None:
        from ..channel.consolidate import Channel
        from ..channel.loop import ControlLoop

        self.ep, self.profile, self.robot = episode, profile, robot
        self.rate = float(episode.meta.get("rate_hz") or 100.0)
        self.from_current, self.tolerance = from_current, tolerance
        self.channel = Channel(profile, None, self.rate)
        self.replayed: Dict[str, List[np.ndarray]] = {}
        self.replay_t: List[float] = []
        self.t0 = 0.0
        self.loop = ControlLoop(self.channel, robot, self.rate, on_tick=self._on_tick)
        self.offset: Dict[str, np.ndarray] = {}

    def _on_tick(self, _action: Any) -> None:
        obs = self.channel.observation
        if obs is not None and len(obs.arms) == len(self.profile.arms):
            self.replay_t.append(time.monotonic() - self.t0)
            for side, st in obs.arms.items():
                self.replayed.setdefault(side, []).append(np.array(st.position, dtype=float))

    def check_start(self) -> Optional[str]:
        """None when the robot may start; else why not."""
        start = _pos(self.ep.observations[0])
        obs = self.robot.observe()
        if obs is None:
            return "no observation from the robot"
        for side, p in start.items():
            st = obs.arms.get(side)
            if st is None:
                return f"the robot reports no {side} arm"
            off = np.asarray(st.position) - p
            self.offset[side] = off if self.from_current else np.zeros(3)
            if not self.from_current and np.linalg.norm(off) > self.tolerance:
                return (f"the {side} end effector is {np.linalg.norm(off) * 1e3:.0f} mm from the episode's start pose "
                        f"(tolerance {self.tolerance * 1e3:.0f} mm): move it there or use --from-current")
        return None

    def run(self, stop: Optional[threading.Event] = None) -> Dict[str, Any]:
        stop = stop or threading.Event()
        done = threading.Event()

        self.t0 = time.monotonic()

        def feed() -> None:
            t0 = self.t0
            s0 = self.ep.stamps[0]
            for a, ts in zip(self.ep.actions, self.ep.stamps):
                delay = t0 + (ts - s0) - time.monotonic()
                if delay > 0 and stop.wait(delay):
                    break
                for s in recorded_samples(a, time.monotonic()):
                    self.channel.submit(s)
            done.set()

        th = threading.Thread(target=feed, name="episode-replay", daemon=True)
        th.start()
        end = threading.Event()

        def finish() -> None:
            done.wait()
            time.sleep(0.5)  # let the last targets settle
            end.set()

        threading.Thread(target=finish, daemon=True).start()
        stats = self.loop.run(stop=_either(stop, end))
        recorded = {side: np.array([_pos(o)[side] for o in self.ep.observations]) + self.offset.get(side, 0.0)
                    for side in _pos(self.ep.observations[0])}
        replayed = {s: np.array(v) for s, v in self.replayed.items()}
        return {"ticks": stats.ticks, "recorded_ticks": len(self.ep.actions), "rate_hz": round(stats.rate_hz, 1),
                "interrupted": stop.is_set(),
                "path_error": path_error(recorded, self.ep.stamps - self.ep.stamps[0], replayed,
                                         np.array(self.replay_t))}


def _either(a: threading.Event, b: threading.Event) -> threading.Event:
    out = threading.Event()

    def watch() -> None:
        while not (a.is_set() or b.is_set()):
            a.wait(0.05)
        out.set()

    threading.Thread(target=watch, daemon=True).start()
    return out


def run(args: argparse.Namespace) -> int:
    import json

    from ..robots import RobotError, create_robot, load_profile
    from ..robots.ros_io import ensure_node
    from .bagread import BagReadError, read_episode

    try:
        ep = read_episode(args.bag)
        if ep.meta.get("robot") != args.robot:
            raise BagReadError(f"{args.bag}: recorded on {ep.meta.get('robot')!r}, not {args.robot!r}")
        profile = load_profile(args.robot)
        ensure_node("telemoma_replay")
        robot = create_robot(profile, connect_timeout_s=args.timeout)
        robot.start()
    except (BagReadError, RobotError) as exc:
        log.error("%s", exc)
        return 1
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        rep = EpisodeReplay(ep, profile, robot, args.from_current, args.tolerance)
        deadline = time.monotonic() + args.timeout
        why = rep.check_start()
        while why == "no observation from the robot" and time.monotonic() < deadline:
            time.sleep(0.1)
            why = rep.check_start()
        if why:
            log.error("not replaying: %s", why)
            return 1
        if not args.yes:
            print(f"replay {ep.path}: {len(ep.actions)} ticks ({ep.duration:.1f} s, {ep.outcome}) "
                  f"on {args.robot}? [y/N] ",
                  end="", flush=True)
            if sys.stdin.readline().strip().lower() not in ("y", "yes"):
                print("not replaying")
                return 1
        report = rep.run(stop)
    finally:
        robot.stop()
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"replayed {report['ticks']} ticks at {report['rate_hz']} Hz ({report['recorded_ticks']} recorded)")
        for side, e in sorted(report["path_error"].items()):
            print(f"  {side:5s} EE path error mean {e['mean_mm']:.1f} mm, p95 {e['p95_mm']:.1f} mm, "
                  f"max {e['max_mm']:.1f} mm, final {e['final_mm']:.1f} mm")
    return 130 if report["interrupted"] else 0
