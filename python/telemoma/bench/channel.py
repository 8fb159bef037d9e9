"""Channel benchmark: per-tick consolidation cost with every part fed, and the loop's jitter.

A scripted device feeds both arms, both grippers, base and torso at --feed-hz from its own thread
(as real devices do); the control loop consolidates at --rate into the dry-run robot.
"""

import argparse
import json
import sys
import time
from typing import Any, Dict, List

from ..channel.schema import Action


def measure(rate_hz: float, duration: float, feed_hz: float) -> Dict[str, Any]:
    from ..channel.consolidate import Channel
    from ..channel.loop import ControlLoop, percentile_summary
    from ..devices.scripted import ScriptedDevice
    from ..robots.dry_run import DryRunRobot
    from ..robots.profile import load_profile

    profile = load_profile("tiago")
    channel = Channel(profile, None, rate_hz)
    parts = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"]
    dev = ScriptedDevice("bench", parts, {"rate_hz": feed_hz, "arm_velocity": [0.05, 0, 0.02, 0, 0, 0.1],
                                          "base_twist": [0.2, 0.0, 0.3], "torso_velocity": 0.02,
                                          "gripper_period": 2.0}, channel.submit)
    robot = DryRunRobot(profile, log_every=10 ** 9)
    cost: List[float] = []
    raw = channel.consolidate

    def timed_consolidate(t: Any = None) -> Action:  # instrument only the consolidation itself
        t0 = time.perf_counter()
        a = raw(t)
        cost.append(time.perf_counter() - t0)
        return a

    channel.consolidate = timed_consolidate  # type: ignore[assignment]
    loop = ControlLoop(channel, robot, rate_hz)
    dev.start()
    time.sleep(0.1)  # let the device's first samples in
    try:
        stats = loop.run(duration=duration)
    finally:
        dev.stop()
    s = stats.summary(rate_hz)
    warm = cost[10:] if len(cost) > 20 else cost
    return {
        "tick_us": {k: v * 1e6 for k, v in percentile_summary(warm).items()},
        "loop_tick_us": s["tick_us"],
        "period_jitter_ms": s["period_jitter_ms"],
        "rate_hz": s["rate_hz"],
        "nominal_hz": rate_hz,
        "ticks": s["ticks"],
        "overruns": s["overruns"],
        "samples_accepted": channel.counts["accepted"],
        "feed_hz": feed_hz,
        "duration_s": s["duration_s"],
        "python": sys.version.split()[0],
    }


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rate", type=float, default=100.0, help="control rate in Hz (default 100)")
    p.add_argument("--duration", type=float, default=10.0, help="seconds to run (default 10)")
    p.add_argument("--feed-hz", type=float, default=100.0, help="device sample rate (default 100)")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args: argparse.Namespace) -> int:
    if not 1 <= args.rate <= 1000 or not 1 <= args.feed_hz <= 1000 or not args.duration > 0:
        print("error: --rate and --feed-hz must be in [1, 1000] and --duration > 0", file=sys.stderr)
        return 2
    print(f"bench channel: {args.duration:.0f} s at {args.rate:.0f} Hz ...", file=sys.stderr)
    r = measure(args.rate, args.duration, args.feed_hz)
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"consolidate: median {r['tick_us']['median']:.1f} us, p99 {r['tick_us']['p99']:.1f} us; "
              f"jitter median {r['period_jitter_ms']['median']:.3f} ms, p99 {r['period_jitter_ms']['p99']:.3f} ms; "
              f"rate {r['rate_hz']:.2f} Hz")
    return 0
