"""Recording benchmark: the control loop's device -> command latency in this process, with recording
off and on, in alternating phases of the same run, against the simulator publishing the robot's cameras.

Default load (HSR): two 640x480 colour streams (head, hand; JPEG) and one depth stream (head; PNG
16UC1) at 30 Hz from the simulator's camera process, its joint states and tf, and the 100 Hz loop's
action and observation. Phases alternate off, on, off, on, ... (--pairs, each --duration s); "on"
records one episode into a temporary directory through the same recorder process `--record` uses.

What the latency is: the loop runs in this process, tick-aligned as in `bench loop`: a whole-body
sample (arm delta, base twist, torso) is submitted just before each tick; latency = the moment the
arm command is published (this process's control thread, inside the tick) - the sample's stamp, one
value per arm and tick (HSR: one arm, 100 values a second). The simulator's and the recorder's work
enter it only through the CPU: a thread of another process that runs on the control thread's core
(the simulator and its camera process run SCHED_BATCH here by default: see --sim-sched).
Figures: dropped frames (queue drops while recording), CPU % (of one core) with recording on (this
process + the recorder process), MB/s written, latency p50/p99 off/on pooled over the phases (and per
phase, and on/off per pair), rates, and where the slowest 1 % of ticks spent their time: CPU, waiting
on the run queue (another thread had the core), other (the GIL, a lock).
"""

import argparse
import json
import logging
import os
import shutil
import tempfile
import time
from types import SimpleNamespace
from typing import Any, Dict, List, Tuple

import numpy as np

from .. import realtime

log = logging.getLogger("telemoma.bench.record")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="hsr", choices=("tiago", "hsr", "fetch"),
                   help="robot (hsr: 2 colour + 1 depth camera)")
    p.add_argument("--rate", type=float, default=100.0, help="control rate in Hz (100)")
    p.add_argument("--duration", type=float, default=10.0,
                   help="seconds per phase (10: 1000 latency samples at 100 Hz)")
    p.add_argument("--pairs", type=int, default=4,
                   help="off/on phase pairs, alternating (4: off on off on off on off on, ~95 s in all); the "
                        "pooled p99 of 4 x 10 s is the 40th slowest of 4000 samples per mode, and the alternation "
                        "spreads a busy machine's drift over both modes")
    p.add_argument("--streams-in-off", action="store_true",
                   help="mode: recording off still receives the camera streams (an idle recorder process "
                        "subscribed to the cameras, tf and joint states, writing nothing), so on - off is the "
                        "cost of writing alone. Default mode: off has no recorder at all, so on - off is the "
                        "whole cost of recording (the simulator sending ~9 MB/s of images, the recorder "
                        "receiving and writing them, this process feeding it each tick)")
    p.add_argument("--camera-sched", choices=("batch", "normal"), default="batch",
                   help="the simulator's camera process scheduling class (`telemoma sim --camera-sched`, batch)")
    p.add_argument("--sim-sched", choices=("batch", "normal"), default="batch",
                   help="the simulator's own scheduling class (`telemoma sim --sched`, batch). The simulator stands "
                        "for the robot's computer: with batch, a command it receives, a frame or a state message "
                        "it sends never preempts the control thread mid-tick, which a real robot's controllers "
                        "and camera drivers cannot either; normal shows the co-located mock's interference too")
    realtime.add_argument(p, "the control thread (the loop measured here)")
    p.add_argument("--json", action="store_true", help="print only the JSON figures")
    p.description = __doc__
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = ("Goal (issue 11): 0 dropped frames, latency p99 on <= 1.1 x off. On a busy machine compare "
                "several runs: loop_latency_p99_ratio_per_pair shows the spread, load_average_1min the load.")


def _phase(robot: Any, profile: Any, rate: float, duration: float, record_dir: str = "",
           idle_dir: str = "", rt_priority: int = 0) -> Dict[str, Any]:
    from ..record.session import RecordingSession, RecordSettings
    from ..robots.bench import driven_loop

    probe = _Probe()
    channel, loop, _ = driven_loop(robot, profile, rate, probe=probe)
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
    rt = realtime.apply(rt_priority, "control loop")
    try:
        stats = loop.run(duration=duration)
    finally:
        if rt:
            realtime.normal()
    wall, cpu = time.monotonic() - w0, time.process_time() - c0
    out: Dict[str, Any] = {"latency_ms": list(metrics.latency_ms), "rate_hz": stats.rate_hz, "ticks": stats.ticks,
                           "overruns": stats.overruns, "cpu_percent": 100.0 * cpu / wall, "wall_s": wall,
                           "probe": probe.rows()}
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


class _Probe:
    """Per tick, on the control thread: the wall time from the driver's sample to the end of the tick,
    split into the thread's own CPU time, its wait on the CPU run queue (Linux schedstat: another
    thread or process had the core) and the rest (off the CPU though runnable in Python: waiting for
    the GIL or a lock)."""

    def __init__(self) -> None:
        import threading

        self.fd = os.open(f"/proc/self/task/{threading.get_native_id()}/schedstat", os.O_RDONLY)
        self.samples: List[Tuple[float, float, float]] = []
        self._t0 = (0.0, 0.0, 0.0)

    def _runq(self) -> float:
        return int(os.pread(self.fd, 128, 0).split()[1]) * 1e-9

    def begin(self) -> None:
        self._t0 = (time.monotonic(), time.thread_time(), self._runq())

    def end(self) -> None:
        # CPU and run queue first, wall last: the wall interval then contains the other two (read in the
        # opposite order they overhung it by a clock call, and a tick that was all CPU came out with
        # cpu > wall: soak, 0.783 vs 0.782 ms). The two clocks may still disagree by NTP slew (ppm): clamp.
        c, q = time.thread_time(), self._runq()
        w = time.monotonic()
        wall = w - self._t0[0]
        self.samples.append((wall, min(c - self._t0[1], wall), q - self._t0[2]))

    def rows(self) -> List[Tuple[float, float, float]]:
        os.close(self.fd)
        return self.samples


def _breakdown(phases: List[Dict[str, Any]]) -> Dict[str, float]:
    """Where the slowest 1 % of ticks spent their time (ms, means over those ticks)."""
    a = np.asarray([s for p in phases for s in p["probe"]], dtype=float).reshape(-1, 3) * 1e3
    if not len(a):
        return {}
    slow = a[a[:, 0] >= np.percentile(a[:, 0], 99)]
    med = lambda v: round(float(np.median(v)), 3)  # noqa: E731
    return {"ticks": int(len(a)), "tick_p99_ms": round(float(np.percentile(a[:, 0], 99)), 3),
            "slowest_1pct_median_ms": {"wall": med(slow[:, 0]), "cpu": med(slow[:, 1]), "run_queue": med(slow[:, 2]),
                                       "other": med(slow[:, 0] - slow[:, 1] - slow[:, 2])},
            "all_median_cpu_ms": med(a[:, 1])}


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

    if not args.duration > 0 or args.pairs < 1 or not 1.0 <= args.rate <= 1000.0:
        log.error("--duration must be > 0, --pairs >= 1 and --rate in [1, 1000]")
        return 2
    profile = load_profile(args.robot)
    load0 = os.getloadavg()[0]
    tmp = tempfile.mkdtemp(prefix="telemoma-bench-record-")
    phases: Dict[str, List[Dict[str, Any]]] = {"off": [], "on": [], "all": []}
    try:
        sim_args = ["--camera", "--camera-sched", args.camera_sched, "--sched", args.sim_sched]
        with sim_robot(args.robot, "telemoma_bench_record", sim_args=sim_args) as (robot, profile, _):
            for i, mode in enumerate(("off", "on") * args.pairs):
                d = os.path.join(tmp, f"phase{i}")
                idle = d if mode == "off" and args.streams_in_off else ""
                phases[mode].append(_phase(robot, profile, args.rate, args.duration, d if mode == "on" else "",
                                           idle, args.rt_priority))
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
        "load_average_1min": {"start": round(load0, 2), "end": round(os.getloadavg()[0], 2)},
        "streams_in_off": bool(args.streams_in_off),
        "camera_sched": args.camera_sched,
        "sim_sched": args.sim_sched,
        "rt_priority": args.rt_priority,
        "dropped_frames": int(sum(p["dropped"] for p in on)),
        "cpu_percent": round(float(np.mean([p["cpu_percent"] + p["recorder_cpu_percent"] for p in on])), 1),
        "cpu_percent_control_process": round(float(np.mean([p["cpu_percent"] for p in on])), 1),
        "cpu_percent_recorder_process": round(float(np.mean([p["recorder_cpu_percent"] for p in on])), 1),
        "cpu_percent_off": round(float(np.mean([p["cpu_percent"] for p in off])), 1),
        "mb_per_s": round(sum(p["bytes"] for p in on) / sum(p["wall_s"] for p in on) / 1e6, 2),
        "loop_latency_p99_ms": {"off": round(_p99([x for p in off for x in p["latency_ms"]]), 3),
                                "on": round(_p99([x for p in on for x in p["latency_ms"]]), 3)},
        "loop_latency_p99_ms_per_phase": [round(_p99(p["latency_ms"]), 3) for p in phases["all"]],
        "loop_latency_p99_ratio_per_pair": [round(_p99(b["latency_ms"]) / _p99(a["latency_ms"]), 3)
                                            for a, b in zip(off, on)],
        "latency_samples": {"off": sum(len(p["latency_ms"]) for p in off),
                            "on": sum(len(p["latency_ms"]) for p in on)},
        "loop_latency_p50_ms": {m: round(float(np.median([x for p in phases[m] for x in p["latency_ms"]])), 3)
                                for m in ("off", "on")},
        "loop_rate_hz": {"off": round(float(np.mean([p["rate_hz"] for p in off])), 2),
                         "on": round(float(np.mean([p["rate_hz"] for p in on])), 2)},
        "overruns": {"off": sum(p["overruns"] for p in off), "on": sum(p["overruns"] for p in on)},
        "camera_rate_hz": cams,
        "slowest_ticks": {m: _breakdown(phases[m]) for m in ("off", "on")},
        "errors": [p["error"] for p in on if p["error"]],
    }
    print(json.dumps(result) if args.json else json.dumps(result, indent=2))
    return 0
