"""Recording benchmark: the control loop's device -> command latency and rate with recording off and
on, in the same run, against the simulator publishing the robot's camera streams.

Default load (HSR): two 640x480 colour streams (head, hand; JPEG) and one depth stream (head; PNG
16UC1) at 30 Hz, joint states and tf from the simulator, and the 100 Hz loop's action and
observation. Phases alternate off, on, off, on (--pairs, each --duration s); "on" records one episode into a
temporary directory through the same recorder `--record` uses. Latency is measured like `bench loop`
(tick-aligned: a sample submitted just before each tick, latency = arm command published - sample
stamp). Figures: dropped frames (queue drops while recording), process CPU % (of one core) with
recording on (this process + the recorder process), MB/s written, latency p99 off/on (and per phase)
and rates.
"""

import argparse
import json
import logging
import os
import shutil
import tempfile
import time
from types import SimpleNamespace
from typing import Any, Dict, List

import numpy as np

log = logging.getLogger("telemoma.bench.record")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="hsr", choices=("tiago", "hsr", "fetch"),
                   help="robot (hsr: 2 colour + 1 depth camera)")
    p.add_argument("--rate", type=float, default=100.0, help="control rate in Hz (100)")
    p.add_argument("--duration", type=float, default=6.0, help="seconds per phase (6)")
    p.add_argument("--pairs", type=int, default=2, help="off/on phase pairs, alternating (2: off on off on)")
    p.add_argument("--streams-in-off", action="store_true",
                   help="recording off still receives the camera streams (an idle recorder process), so on - off "
                        "is the cost of writing alone, not of the simulator sending the images")
    p.add_argument("--json", action="store_true", help="print only the JSON figures")


def _phase(robot: Any, profile: Any, rate: float, duration: float, record_dir: str = "",
           idle_dir: str = "") -> Dict[str, Any]:
    from ..record.session import RecordingSession, RecordSettings
    from ..robots.bench import driven_loop

    channel, loop, _ = driven_loop(robot, profile, rate)
    rec = None
    if record_dir:
        session = SimpleNamespace(devices={}, rate_hz=rate, loop=loop, channel=channel, robot=robot)
        rec = RecordingSession(RecordSettings(record_dir), session, "", profile)
        rec.start(ros=True)
        time.sleep(0.5)  # subscriptions connect before the measured phase
    idle = None
    if idle_dir:  # --streams-in-off: the recorder process receives the camera streams, records nothing
        session = SimpleNamespace(devices={}, rate_hz=rate, loop=loop, channel=channel, robot=robot)
        idle = RecordingSession(RecordSettings(idle_dir, start_now=False), session, "", profile)
        idle.start(ros=True)
        time.sleep(0.5)
    from ..robots.metrics import CommandMetrics

    metrics = CommandMetrics()
    robot.observers[:] = [metrics]
    child0 = _proc_cpu(getattr(rec.writer, "pid", 0)) if rec is not None else 0.0
    w0, c0 = time.monotonic(), time.process_time()
    stats = loop.run(duration=duration)
    wall, cpu = time.monotonic() - w0, time.process_time() - c0
    out: Dict[str, Any] = {"latency_ms": list(metrics.latency_ms), "rate_hz": stats.rate_hz, "ticks": stats.ticks,
                           "overruns": stats.overruns, "cpu_percent": 100.0 * cpu / wall, "wall_s": wall}
    if idle is not None:
        idle.stop()
    if rec is not None:
        out["recorder_cpu_percent"] = 100.0 * (_proc_cpu(getattr(rec.writer, "pid", 0)) - child0) / wall
        rec.stop()
        m = rec.episodes[-1] if rec.episodes else {}
        out["dropped"] = sum(rec.writer.stats.dropped.values())
        out["bytes"] = sum(os.path.getsize(os.path.join(record_dir, f)) for f in os.listdir(record_dir))
        out["topics"] = m.get("topics", {})
        out["error"] = rec.writer.error
    return out


def _proc_cpu(pid: int) -> float:
    """CPU seconds (user + system) of process `pid` so far (Linux /proc), 0 if unknown."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def _p99(values: List[float]) -> float:
    return float(np.percentile(np.asarray(values), 99)) if values else float("nan")


def run(args: argparse.Namespace) -> int:
    from ..robots import RobotError, load_profile
    from ..robots.bench import sim_robot

    profile = load_profile(args.robot)
    tmp = tempfile.mkdtemp(prefix="telemoma-bench-record-")
    phases: Dict[str, List[Dict[str, Any]]] = {"off": [], "on": [], "all": []}
    try:
        with sim_robot(args.robot, "telemoma_bench_record", sim_args=["--camera"]) as (robot, profile, _):
            for i, mode in enumerate(("off", "on") * max(1, args.pairs)):
                d = os.path.join(tmp, f"phase{i}")
                idle = d if mode == "off" and args.streams_in_off else ""
                phases[mode].append(_phase(robot, profile, args.rate, args.duration, d if mode == "on" else "",
                                           idle))
                phases["all"].append(phases[mode][-1])
    except RobotError as exc:
        log.error("%s", exc)
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    on, off = phases["on"], phases["off"]
    cams = {t: round(float(np.mean([p["topics"].get(t, {}).get("rate_hz", 0.0) for p in on])), 1)
            for c in profile.cameras for t in c.topics()}
    result = {
        "robot": args.robot,
        "streams_in_off": bool(args.streams_in_off),
        "dropped_frames": int(sum(p["dropped"] for p in on)),
        "cpu_percent": round(float(np.mean([p["cpu_percent"] + p["recorder_cpu_percent"] for p in on])), 1),
        "cpu_percent_control_process": round(float(np.mean([p["cpu_percent"] for p in on])), 1),
        "cpu_percent_recorder_process": round(float(np.mean([p["recorder_cpu_percent"] for p in on])), 1),
        "cpu_percent_off": round(float(np.mean([p["cpu_percent"] for p in off])), 1),
        "mb_per_s": round(sum(p["bytes"] for p in on) / sum(p["wall_s"] for p in on) / 1e6, 2),
        "loop_latency_p99_ms": {"off": round(_p99([x for p in off for x in p["latency_ms"]]), 3),
                                "on": round(_p99([x for p in on for x in p["latency_ms"]]), 3)},
        "loop_latency_p99_ms_per_phase": [round(_p99(p["latency_ms"]), 3) for p in phases["all"]],
        "loop_latency_p50_ms": {m: round(float(np.median([x for p in phases[m] for x in p["latency_ms"]])), 3)
                                for m in ("off", "on")},
        "loop_rate_hz": {"off": round(float(np.mean([p["rate_hz"] for p in off])), 2),
                         "on": round(float(np.mean([p["rate_hz"] for p in on])), 2)},
        "overruns": {"off": sum(p["overruns"] for p in off), "on": sum(p["overruns"] for p in on)},
        "camera_rate_hz": cams,
        "errors": [p["error"] for p in on if p["error"]],
    }
    print(json.dumps(result) if args.json else json.dumps(result, indent=2))
    return 0
