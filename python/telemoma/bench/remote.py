"""Remote link figures: action round trip, camera frame latency and bandwidth at 640x480, 15 fps.

The robot side is a real `telemoma remote serve` process (dry-run robot, synthetic 640x480 camera);
the operator side sends 100 actions/s and asks for the camera stream, in this process on loopback.
With --netem (root and iproute2), the operator side also runs in a network namespace behind a link
with 0/50/150 ms delay each way and 1 %/5 % loss: the kernel's tc netem where it has sch_netem, else
the userspace impairment link (remote/netns.py, impair.py); "netem.impairment" says which.
"""

import argparse
import json
import logging
import os
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, Optional

import numpy as np

log = logging.getLogger("telemoma.remote.bench")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON only")
    p.add_argument("--seconds", type=float, default=10.0, help="measurement time per setting (default 10)")
    p.add_argument("--netem", action="store_true",
                   help="also measure through a namespace link with delay 0/50/150 ms and loss 1/5 %% "
                        "(tc netem, or the userspace impairment link without sch_netem)")
    p.add_argument("--quality", type=int, default=70, help="JPEG quality (default 70)")
    p.add_argument("--rt-priority", type=int, default=0, metavar="N",
                   help="SCHED_RR priority for both sides' network and control threads (remote serve "
                        "--rt-priority; needs root or CAP_SYS_NICE; default 0: normal scheduling)")
    p.add_argument("--client-only", default="", help=argparse.SUPPRESS)  # URL: the measuring side only
    p.add_argument("--token-file", default="", help=argparse.SUPPRESS)
    p.add_argument("--known-hosts", default="", help=argparse.SUPPRESS)
    p.add_argument("--base", type=float, default=0.0, help=argparse.SUPPRESS)  # vx the client commands


def _pct(values: List[float]) -> Dict[str, Optional[float]]:
    if not values:
        return {"p50": None, "p99": None}
    a = np.asarray(values) * 1e3
    return {"p50": round(float(np.percentile(a, 50)), 2), "p99": round(float(np.percentile(a, 99)), 2)}


def measure(url: str, token_file: str, known_hosts: str, seconds: float, quality: int = 70,
            base_vx: float = 0.0, rt_priority: int = 0) -> Dict[str, Any]:
    """The operator side of one measurement (this process)."""
    from ..channel.schema import Action, ArmAction
    from ..remote.auth import read_token
    from ..remote.client import ClientSettings, RemoteLink

    s = ClientSettings(url=url, token=read_token(token_file), name="bench", known_hosts=known_hosts,
                       video=[{"camera": "*", "width": 640, "height": 480, "fps": 15, "quality": quality,
                               "adaptive": False}], rt_priority=rt_priority)
    link = RemoteLink(s)
    link.start()
    if not link.welcomed.wait(20) or link.fatal:
        link.stop()
        raise RuntimeError(link.fatal or f"no welcome from {url}")
    stop = threading.Event()

    def send() -> None:
        from .. import realtime

        realtime.apply(rt_priority, "bench sender")
        nxt = time.monotonic()
        while not stop.is_set():
            a = Action(stamp=time.monotonic(), arms={"left": ArmAction(), "right": ArmAction()},
                       grippers={"left": None, "right": None}, base=np.array([base_vx, 0.0, 0.0]),
                       sources={"base": "bench"} if base_vx else {})
            link.send_action(a)
            nxt += 0.01
            stop.wait(max(0.0, nxt - time.monotonic()))

    th = threading.Thread(target=send, daemon=True)
    th.start()
    nbytes = [0]
    frames: List[float] = []

    def on_frame(f: Any) -> None:
        nbytes[0] += len(f.jpeg)
        frames.append(f.age_s)

    time.sleep(1.5)  # connection, clock offset, first frames
    link.rtts.clear()
    link.on_frame = on_frame
    t0 = time.monotonic()
    time.sleep(seconds)
    elapsed = time.monotonic() - t0
    link.on_frame = None
    rtts = list(link.rtts)
    stop.set()
    th.join(2)
    link.stop()
    return {"action_rtt_ms": _pct(rtts), "frame_latency_ms": _pct(frames),
            "mb_per_s": round(nbytes[0] / elapsed / 1e6, 3), "frames_per_s": round(len(frames) / elapsed, 2),
            "actions_acked_per_s": round(len(rtts) / elapsed, 1), "quality": quality, "size": [640, 480]}


def _serve(tmp: str, host: str, port: int, rt_priority: int = 0) -> subprocess.Popen:
    exe = os.path.join(os.path.dirname(sys.executable), "telemoma")
    args = [exe, "-q", "remote", "serve", "--robot", "tiago", "--dry-run", "--synthetic-camera", "640x480@15",
            "--host", host, "--port", str(port), "--token-file", os.path.join(tmp, "token"),
            "--cert-dir", os.path.join(tmp, "certs"), "--rt-priority", str(rt_priority)]
    env = dict(os.environ, XDG_CONFIG_HOME=tmp)
    p = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    assert p.stdout is not None
    deadline = time.monotonic() + 60
    for line in p.stdout:
        if "listening on" in line:
            break
        if time.monotonic() > deadline:
            break
    threading.Thread(target=lambda: [None for _ in p.stdout], daemon=True).start()  # type: ignore[union-attr]
    return p


def _free_port(host: str = "127.0.0.1") -> int:
    import socket

    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _stop(p: subprocess.Popen) -> None:
    import signal

    if p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)


SCENARIOS = ((0.0, 0.0), (50.0, 0.0), (150.0, 0.0), (0.0, 1.0), (0.0, 5.0))  # delay ms each way, loss %


def _netem_figures(tmp: str, seconds: float, quality: int) -> Dict[str, Any]:
    """The issue's delay/loss runs through a namespace link: tc netem where the kernel has it, else the
    userspace impairment link (remote/netns.py)."""
    from ..remote import netns

    why = netns.impairment_available()
    if why:
        return {"skipped": why}
    runs: List[Dict[str, Any]] = []
    with netns.NetnsPair() as n:
        port = _free_port()
        srv = _serve(tmp, n.server_addr, port)
        try:
            for delay, loss in SCENARIOS:
                n.impair(delay_ms=delay, loss_pct=loss, seed=14)
                before = n.stats()
                cmd = n.exec_prefix() + [sys.executable, "-m", "telemoma.cli", "bench", "remote", "--json",
                                         "--seconds", str(seconds), "--quality", str(quality),
                                         "--client-only", f"wss://{n.server_addr}:{port}",
                                         "--token-file", os.path.join(tmp, "token"),
                                         "--known-hosts", os.path.join(tmp, "known_netem")]
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 90)
                after = n.stats()
                row: Dict[str, Any] = {"delay_ms_each_way": delay, "loss_pct": loss}
                if r.returncode != 0:
                    row["failed"] = f"client in the namespace: {r.stdout[-300:]} {r.stderr[-300:]}"
                else:
                    row.update(json.loads(r.stdout.strip().splitlines()[-1]))
                row["link_packets"] = after["received"] - before["received"]
                row["link_lost"] = after["lost"] - before["lost"]
                runs.append(row)
                log.info("delay %.0f ms, loss %.0f %%: %s", delay, loss, row.get("action_rtt_ms", row.get("failed")))
        finally:
            _stop(srv)
        return {"impairment": n.describe(), "kind": n.kind, "runs": runs}


def run(args: argparse.Namespace) -> int:
    if args.client_only:
        print(json.dumps(measure(args.client_only, args.token_file, args.known_hosts, args.seconds, args.quality,
                                 args.base, args.rt_priority)))
        return 0
    from .. import realtime

    try:
        realtime.check(args.rt_priority)
    except ValueError as exc:
        log.error("%s", exc)
        return 1
    with tempfile.TemporaryDirectory(prefix="telemoma-bench-remote-") as tmp:
        port = _free_port()
        srv = _serve(tmp, "127.0.0.1", port, args.rt_priority)
        try:
            out = measure(f"wss://127.0.0.1:{port}", os.path.join(tmp, "token"), os.path.join(tmp, "known"),
                          args.seconds, args.quality, rt_priority=args.rt_priority)
        finally:
            _stop(srv)
        out["transport"] = "websockets over TLS (loopback)"
        out["scheduling"] = f"SCHED_RR {args.rt_priority} (--rt-priority)" if args.rt_priority else "normal"
        out["load_avg_1min"] = round(os.getloadavg()[0], 2)
        out["cpus"] = os.cpu_count()
        if args.netem:
            imp = _netem_figures(tmp, args.seconds, args.quality)
            out["netem"] = imp
            at50 = [r for r in imp.get("runs", []) if r["delay_ms_each_way"] == 50.0 and not r["loss_pct"]]
            out["netem_50ms"] = at50[0] if at50 else {"skipped": imp.get("skipped", "no 50 ms run")}
    if args.json:
        print(json.dumps(out))
    else:
        print(json.dumps(out, indent=2))
        _table(out.get("netem", {}))
    return 0


def _table(imp: Dict[str, Any]) -> None:
    if not imp.get("runs"):
        return
    print(f"\nthrough {imp['impairment']}:")
    print("delay/way  loss  RTT p50  RTT p99  frames/s  frame p50  frame p99  packets lost")
    for r in imp["runs"]:
        rtt, fl = r.get("action_rtt_ms", {}), r.get("frame_latency_ms", {})
        print(f"{r['delay_ms_each_way']:6.0f} ms {r['loss_pct']:4.0f}% {rtt.get('p50') or 0:7.1f}  "
              f"{rtt.get('p99') or 0:7.1f}  {r.get('frames_per_s', 0):8.1f}  {fl.get('p50') or 0:9.1f}  "
              f"{fl.get('p99') or 0:9.1f}  {r['link_packets']:7d} {r['link_lost']:4d}"
              + (" FAILED" if "failed" in r else ""))
