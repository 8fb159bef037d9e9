"""Drive a simulated robot from the bundled recorded VR session, with nothing else running.

Starts a private roscore on a free port (or uses --master), the fake-controller simulator
(`telemoma sim --robot R`) and, in this process, the teleop session whose VR device replays
tests/data/demo_session.bag (configs/demo_vr.yaml): both arms, grippers, torso and base. Prints one
progress line per second and a summary (duration, ticks, loop rate, command latency, EE tracking
error per arm, base distance). Exit code 0 only when the session ran and commanded the robot.
"""

import argparse
import json
import logging
import signal
import sys
import time
from typing import Any, Dict

from .lifecycle import Worker

log = logging.getLogger("telemoma.demo")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="tiago", choices=("tiago", "hsr", "fetch"), help="robot to simulate (tiago)")
    p.add_argument("--config", default="demo_vr", help="device assignment with a `source: bag` device (demo_vr)")
    p.add_argument("--bag", default=None, help="recorded raw stream to replay instead of the bundled one")
    p.add_argument("--master", default=None, help="use this running ROS master instead of a private roscore")
    p.add_argument("--no-sim", action="store_true", help="do not start the simulator (one is already running)")
    p.add_argument("--rate", type=float, default=None, help="control rate in Hz (default: the config's, 100)")
    p.add_argument("--timeout", type=float, default=15.0, help="seconds to wait for the simulator (15)")
    from . import realtime

    realtime.add_argument(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    from .record.attach import add_record_arguments

    add_record_arguments(p)  # --record DIR, --task, --operator (telemoma.record)


def _pct(values: Any, q: float) -> float:
    import numpy as np

    return float(np.percentile(np.asarray(values), q)) if len(values) else float("nan")


class Progress:
    """One line per second: time, ticks, rate over the last second, EE error per arm, base distance."""

    def __init__(self, session: Any, metrics: Any, out: Any) -> None:
        self.session, self.metrics, self.out = session, metrics, out
        self._worker = Worker("demo-progress", log)

    def start(self) -> None:
        self._worker.start(self._run)

    def stop(self) -> None:
        self._worker.stop()

    def _run(self) -> None:
        t0 = time.monotonic()
        last_ticks, last_t = 0, t0
        while not self._worker.wait(1.0):
            now = time.monotonic()
            ticks = self.session.loop.stats.ticks
            rate = (ticks - last_ticks) / (now - last_t)
            last_ticks, last_t = ticks, now
            errs = []
            for side, e in sorted(self.metrics.ee_errors.items()):
                errs.append(f"{side} {e[-1] * 1e3:5.1f} mm" if e else f"{side}    -    ")
            print(f"  t={now - t0:5.1f} s  ticks={ticks:5d}  rate={rate:6.1f} Hz  EE err: {', '.join(errs)}  "
                  f"base {self.metrics.base_distance():5.2f} m", file=self.out, flush=True)


def summarize(robot: Any, metrics: Any, stats: Any, rate_hz: float, delivered: int) -> Dict[str, Any]:
    s = stats.summary(rate_hz)
    lat = list(metrics.latency_ms)
    return {
        "robot": robot.profile.name,
        "duration_s": round(s["duration_s"], 3),
        "ticks": s["ticks"],
        "rate_hz": round(s["rate_hz"], 2),
        "nominal_hz": rate_hz,
        "overruns": s["overruns"],
        "latency_ms": {"p50": round(_pct(lat, 50), 3), "p99": round(_pct(lat, 99), 3), "n": len(lat)},
        "ee_tracking_error": metrics.tracking_error(),
        "base_distance_m": round(metrics.base_distance(), 3),
        "commands_sent": dict(sorted(robot.sent.items())),
        "recorded_messages_replayed": delivered,
    }


def print_summary(summary: Dict[str, Any], out: Any) -> None:
    lat = summary["latency_ms"]
    print(f"demo summary ({summary['robot']}):", file=out)
    print(f"  duration          {summary['duration_s']:.1f} s, {summary['ticks']} ticks", file=out)
    print(f"  loop rate         {summary['rate_hz']:.1f} Hz (nominal {summary['nominal_hz']:.0f}, "
          f"{summary['overruns']} overruns)", file=out)
    print(f"  command latency   p50 {lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms (device sample -> controller "
          f"command published, {lat['n']} commands)", file=out)
    for side, e in sorted(summary["ee_tracking_error"].items()):
        print(f"  EE error {side:5s}    mean {e['mean_mm']:.1f} mm, p95 {e['p95_mm']:.1f} mm, max {e['max_mm']:.1f} mm",
              file=out)
    print(f"  base distance     {summary['base_distance_m']:.2f} m", file=out)
    sent = ", ".join(f"{k} {v}" for k, v in summary["commands_sent"].items())
    print(f"  commands sent     {sent}", file=out)


def run(args: argparse.Namespace) -> int:
    import math
    import os

    from .channel.assignment import load_assignment
    from .config import ConfigError
    from .devices.base import DeviceError
    from .record.session import RecordError
    from .robots import RobotError, load_profile
    from .robots.stack import SimStack
    from .teleop import resolve_bag_paths

    if args.rate is not None and not (math.isfinite(args.rate) and 1.0 <= args.rate <= 1000.0):
        log.error("--rate: the control rate must be a number of Hz in [1, 1000], got %g", args.rate)
        return 2
    if not (math.isfinite(args.timeout) and args.timeout > 0):
        log.error("--timeout: expected a number of seconds > 0, got %g", args.timeout)
        return 2
    if args.bag is not None and not os.path.isfile(args.bag):
        log.error("--bag %s: no such file (nothing was started)", args.bag)
        return 1
    try:
        profile = load_profile(args.robot)
        assignment = resolve_bag_paths(load_assignment(args.config), args.bag)
    except ConfigError as exc:
        log.error("%s", exc)
        return 1
    missing = sorted({str(s.params.get("bag")) for s in assignment.devices.values()
                      if s.params.get("source") == "bag" and not os.path.isfile(str(s.params.get("bag", "")))})
    if missing:
        log.error("%s: recording(s) not found: %s (nothing was started)", assignment.path, ", ".join(missing))
        return 1
    if not any(s.params.get("source") == "bag" for s in assignment.devices.values()):
        log.error("%s has no device with `source: bag`: the demo replays a recording", assignment.path)
        return 1
    # Ctrl-C and SIGTERM (e.g. from a parent) clean up. SIGINT is set too, not left to Python: a process
    # started from a background job inherits SIGINT ignored, and the demo must still stop on it (as teleop).
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    out = sys.stdout
    stack = SimStack(args.robot, master=args.master, start_sim=not args.no_sim, timeout=args.timeout,
                     sim_args=["--camera"] if args.record else None)  # a recording holds camera streams
    try:
        with stack:
            from .robots.graph import ensure_node

            ensure_node("telemoma_demo")
            try:
                summary = _session(args, profile, assignment, stack, out)
            finally:
                _shutdown_rospy()  # before the stack takes the master away
    except (RobotError, DeviceError, ConfigError, RecordError) as exc:
        log.error("%s", exc)
        return 1
    except KeyboardInterrupt:
        print("demo: interrupted; stopped the robot and the simulator", file=out)
        return 130
    if args.json:
        print(json.dumps(summary, indent=2), file=out)
    else:
        print_summary(summary, out)
    ok = summary["ticks"] > 0 and summary["recorded_messages_replayed"] > 0 and any(
        k.endswith("_arm") for k in summary["commands_sent"])
    if not ok:
        log.error("the session did not command the robot (no arm commands sent)")
    return 0 if ok else 1


def _session(args: argparse.Namespace, profile: Any, assignment: Any, stack: Any, out: Any) -> Dict[str, Any]:
    from .devices.base import DeviceError
    from .robots import RobotError, create_robot
    from .robots.metrics import CommandMetrics
    from .teleop import TeleopSession

    robot = create_robot(profile, connect_timeout_s=args.timeout)
    metrics = robot.attach(CommandMetrics())
    session = TeleopSession(assignment, profile, robot, args.rate)
    bags = ", ".join(str(s.params["bag"]) for s in assignment.devices.values() if "bag" in s.params)
    print(f"demo: {profile.name} simulator at {stack.uri}, replaying {bags}", file=out, flush=True)
    from .record.attach import attach

    recording = attach(args, session, profile, assignment.path, ros=True)
    try:
        session.start()
    except (RobotError, DeviceError):
        if recording is not None:
            recording.stop(out)
        stack.check_sim()  # a simulator that died says more than "topic did not appear"
        raise
    progress = Progress(session, metrics, out)
    progress.start()
    try:
        stats = session.run(duration=max(r.duration for r in session.replayers) + 1.0,
                            rt_priority=getattr(args, "rt_priority", 0))
    finally:
        progress.stop()
        delivered = sum(r.delivered for r in session.replayers)
        session.stop()  # devices first, then the robot: zero twist to the base
        if recording is not None:
            recording.stop(out)
    stack.check_sim()
    return summarize(robot, metrics, stats, float(args.rate or assignment.rate_hz), delivered)


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt()


def _shutdown_rospy() -> None:
    import rospy

    if rospy.core.is_initialized():
        rospy.signal_shutdown("demo finished")
