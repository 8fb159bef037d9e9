"""Phone / Quest / VR input latency: WebSocket message -> channel sample over local TLS, and the VR
raw-stream parser's cost per message. Prints JSON.

    python -m telemoma.bench.web [--messages 300] [--json]
"""

import argparse
import json
import os
import ssl
import tempfile
import threading
import time
from typing import Any, Dict, List

import numpy as np

from ..channel.loop import percentile_summary


def _ctx() -> ssl.SSLContext:
    ctx = ssl.create_default_context()
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE  # our own self-signed certificate
    return ctx


def _ws_latency(kind: str, n: int, cert_dir: str) -> Dict[str, Any]:
    """Send n messages one at a time; time from send() until the device hands the arm sample over."""
    from websockets.sync.client import connect

    from ..devices.phone import PhoneDevice
    from ..devices.quest_web import QuestWebDevice

    got = threading.Event()

    def emit(sample: Any) -> None:
        if getattr(sample, "part", "") == "right_arm":
            got.set()

    params = {"port": 0, "cert_dir": cert_dir, "max_rate_hz": 1000.0, "burst": 1000.0}
    cls = PhoneDevice if kind == "phone" else QuestWebDevice
    dev = cls(kind, ["right_arm", "right_gripper"], params, emit)
    dev.start()
    assert dev.server is not None
    lat: List[float] = []
    try:
        with connect(f"wss://127.0.0.1:{dev.server.port}/ws", ssl=_ctx()) as ws:
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "quest" if kind == "quest" else "phone",
                                "arm": "right", "token": dev.server.token, "t": time.monotonic() * 1e3}))
            ws.recv(timeout=5)
            for k in range(n):
                p = [0.0, 1.0, -0.3 - 0.001 * k]
                if kind == "phone":
                    msg = {"v": 1, "type": "pose", "seq": k, "t": time.monotonic() * 1e3, "tracking": "6dof",
                           "pose": {"p": p, "q": [0, 0, 0, 1]}, "buttons": {"engage": True}}
                else:
                    msg = {"v": 1, "type": "xr", "seq": k, "t": time.monotonic() * 1e3,
                           "head": {"p": [0, 1.6, 0], "q": [0, 0, 0, 1]},
                           "inputs": {"right": {"pose": {"p": p, "q": [0, 0, 0, 1]}, "buttons": [0.0, 1.0, 0, 0, 0, 0],
                                                "axes": [0, 0, 0, 0]}}}
                text = json.dumps(msg)
                got.clear()
                t0 = time.perf_counter()
                ws.send(text)
                if got.wait(1.0):
                    lat.append(time.perf_counter() - t0)
                time.sleep(0.002)
    finally:
        dev.stop()
    ms = [x * 1e3 for x in lat]
    return {"messages": n, "delivered": len(lat), "latency_ms": percentile_summary(ms)}


def _vr_parse_cost(n_rounds: int) -> Dict[str, Any]:
    from ..devices.vr import OpenVRDevice
    from ..devices.vr_msgs import joy_msg, pose_msg

    dev = OpenVRDevice("vr", ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"], {},
                       lambda s: None)
    msgs = []
    path = list(range(100)) + list(range(100, 0, -1))  # there and back: rounds join without a jump
    for k in path:
        for side in ("left", "right"):
            msgs.append((f"{side}/joy", joy_msg([0.1, 1.0, 0.2, 0.3], [1, 0, 0, 0, 0, 0])))
            msgs.append((f"{side}/pose", pose_msg([0.0, 1.0, -0.001 * k], [0, 0, 0, 1])))
    t_us: List[float] = []
    stamp = 1.0
    for _ in range(n_rounds):
        for topic, m in msgs:
            stamp += 0.0025
            t0 = time.perf_counter()
            dev.handle_raw(topic, m, stamp)
            t_us.append((time.perf_counter() - t0) * 1e6)
    return {"messages": len(t_us), "per_message_us": percentile_summary(t_us),
            "per_frame_both_controllers_us": float(np.median(t_us) * 4)}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--messages", type=int, default=300, help="messages per WebSocket latency run")
    p.add_argument("--json", action="store_true", help="print JSON only")


def run(args: argparse.Namespace) -> int:
    if args.messages < 10:
        print("error: --messages must be >= 10")
        return 2
    with tempfile.TemporaryDirectory(prefix="telemoma-bench-") as tmp:
        out = {
            "phone_ws_to_sample": _ws_latency("phone", args.messages, os.path.join(tmp, "c")),
            "quest_ws_to_sample": _ws_latency("quest", args.messages, os.path.join(tmp, "c")),
            "vr_raw_parse": _vr_parse_cost(3),
        }
    print(json.dumps(out, indent=None if args.json else 2))
    return 0


if __name__ == "__main__":
    import sys

    parser = argparse.ArgumentParser(description=__doc__.strip().split("\n\n")[0])
    add_arguments(parser)
    sys.exit(run(parser.parse_args()))
