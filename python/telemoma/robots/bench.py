"""Loop benchmark: device sample -> controller command latency, CPU per tick and achieved rate,
with both arms, base and torso active against the simulator (private roscore + `telemoma sim`).

Two phases. "tick-aligned": a driver submits each tick's samples (arm deltas on every arm, a base
twist, a torso delta) right before the loop consolidates them, so the latency is the system's own
processing time: consolidation, tracking IK, message fill and publish. "free-running": a driver
thread submits at the nominal rate independently of the loop, as a real device does, so the
latency also includes waiting for the next tick (up to one period). Latency = publish time of the
arm command minus the sample's stamp (both monotonic, same process). CPU per tick is the loop
thread's CPU time (the process's, which includes rospy's I/O threads, is reported too).
"""

import argparse
import contextlib
import json
import logging
import math
import threading
import time
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np

from ..channel.schema import ArmCommand, BaseCommand, TorsoCommand, now

log = logging.getLogger("telemoma.bench.loop")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="tiago", choices=("tiago", "hsr", "fetch"), help="robot (tiago)")
    p.add_argument("--rate", type=float, default=100.0, help="control rate in Hz (100)")
    p.add_argument("--duration", type=float, default=8.0, help="seconds per phase (8)")
    p.add_argument("--master", default=None, help="use this running ROS master instead of a private roscore")
    p.add_argument("--no-sim", action="store_true", help="do not start the simulator (one is already running)")
    p.add_argument("--json", action="store_true", help="print only the JSON figures")


class Driver:
    """Whole-body motion samples: arms trace small circles, base and torso oscillate."""

    def __init__(self, channel: Any, profile: Any, rate_hz: float) -> None:
        self.channel = channel
        self.sides = profile.arms
        self.torso = profile.torso
        self.dt = 1.0 / rate_hz
        self.k = 0

    def submit(self) -> None:
        stamp = now()
        t = self.k * self.dt
        w = 2 * math.pi * 0.25
        # Velocity of a 3 cm circle at 0.25 Hz: about 5 mm/s... 47 mm/s, well inside the step limit.
        s = 0.03 * w * self.dt if self.k else 0.0
        delta = [-math.sin(w * t) * s, 0.0, math.cos(w * t) * s, 0.0, 0.0, 0.0]
        for side in self.sides:
            self.channel.submit(ArmCommand(side=side, source="bench", delta=delta, engaged=True, stamp=stamp))
        self.channel.submit(BaseCommand(twist=[0.1 * math.cos(w * t), 0.0, 0.1], source="bench", stamp=stamp))
        if self.torso:
            self.channel.submit(TorsoCommand(source="bench", delta=0.02 * math.cos(w * t) * self.dt, stamp=stamp))
        self.k += 1


def driven_loop(robot: Any, profile: Any, rate: float, aligned: bool = True,
                probe: Any = None) -> Tuple[Any, Any, Driver]:
    """(channel, loop, driver) for a benchmark phase; `aligned`: the driver submits right before each
    tick consolidates (the loop runs it), else the caller feeds it from its own thread. `probe` (aligned
    only): its begin() and end() bracket each driver sample + tick (bench record's per-tick timing)."""
    from ..channel.consolidate import Channel
    from ..channel.loop import ControlLoop

    channel = Channel(profile, None, rate)
    driver = Driver(channel, profile, rate)

    class AlignedLoop(ControlLoop):
        def tick(self):  # type: ignore[no-untyped-def]
            driver.submit()
            return super().tick()

    class ProbedLoop(ControlLoop):
        def tick(self):  # type: ignore[no-untyped-def]
            probe.begin()
            driver.submit()
            action = super().tick()
            probe.end()
            return action

    if probe is not None and aligned:
        return channel, ProbedLoop(channel, robot, rate), driver

    return channel, (AlignedLoop if aligned else ControlLoop)(channel, robot, rate), driver


@contextlib.contextmanager
def sim_robot(robot_name: str, node: str, master: Optional[str] = None, start_sim: bool = True,
              sim_args: Optional[List[str]] = None) -> Iterator[Tuple[Any, Any, str]]:
    """The benchmarks' rig: a private roscore and `telemoma sim` (SimStack), this process as a ROS node and
    the started robot interface; yields (robot, profile, master URI); stops the robot and the node after.
    Raises RobotError (and StackError) with a clear message when the rig cannot come up."""
    from . import create_robot, load_profile
    from .graph import ensure_node
    from .stack import SimStack

    profile = load_profile(robot_name)
    with SimStack(robot_name, master=master, start_sim=start_sim, sim_args=sim_args) as uri:
        ensure_node(node)
        robot = create_robot(profile, connect_timeout_s=15.0)
        robot.start()
        try:
            yield robot, profile, uri
        finally:
            robot.stop()
            import rospy

            rospy.signal_shutdown("bench finished")


def _phase(robot: Any, profile: Any, rate: float, duration: float, aligned: bool) -> Dict[str, Any]:
    _, loop, driver = driven_loop(robot, profile, rate, aligned)
    stop = threading.Event()
    feeder = None
    if not aligned:
        def feed() -> None:
            t0 = time.monotonic()
            k = 0
            while not stop.is_set():
                driver.submit()
                k += 1
                stop.wait(max(0.0, t0 + k / rate - time.monotonic()))

        feeder = threading.Thread(target=feed, name="bench-driver", daemon=True)
        feeder.start()
    from .metrics import CommandMetrics

    metrics = CommandMetrics()
    robot.observers[:] = [metrics]
    cpu0, pcpu0 = time.thread_time(), time.process_time()
    stats = loop.run(duration=duration)
    cpu, pcpu = time.thread_time() - cpu0, time.process_time() - pcpu0
    stop.set()
    if feeder is not None:
        feeder.join(1.0)
    lat = np.asarray(metrics.latency_ms)
    ticks = max(1, stats.ticks)
    return {
        "latency_ms": {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99)),
                       "max": float(lat.max()), "n": int(lat.size)} if lat.size else {},
        "cpu_ms_per_tick": cpu / ticks * 1e3,
        "process_cpu_ms_per_tick": pcpu / ticks * 1e3,
        "rate_hz": stats.rate_hz,
        "ticks": stats.ticks,
        "overruns": stats.overruns,
    }


def run(args: argparse.Namespace) -> int:
    from . import RobotError

    if not 1.0 <= args.rate <= 1000.0 or not args.duration > 0:
        log.error("--rate must be in [1, 1000] and --duration > 0")
        return 2
    try:
        with sim_robot(args.robot, "telemoma_bench", args.master, not args.no_sim) as (robot, profile, uri):
            aligned = _phase(robot, profile, args.rate, args.duration, aligned=True)
            free = _phase(robot, profile, args.rate, min(args.duration, 4.0), aligned=False)
    except RobotError as exc:
        log.error("%s", exc)
        return 1
    result = {
        "robot": args.robot,
        "nominal_hz": args.rate,
        "latency_ms": aligned["latency_ms"],
        "cpu_ms_per_tick": aligned["cpu_ms_per_tick"],
        "process_cpu_ms_per_tick": aligned["process_cpu_ms_per_tick"],
        "rate_hz": aligned["rate_hz"],
        "overruns": aligned["overruns"],
        "ticks": aligned["ticks"],
        "free_running": {"latency_ms": free["latency_ms"], "rate_hz": free["rate_hz"]},
        "master": uri,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=2))
    return 0
