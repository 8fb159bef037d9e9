"""A userspace impairment link: forwards Ethernet frames between two interfaces with a configured
delay (optional jitter) and random loss per frame, for kernels without `sch_netem`.

Run in its own network namespace (the "router") whose two interfaces are veth peers of the robot's
and the operator's interfaces; it is a transparent L2 bridge, so the two ends share a subnet and ARP
crosses it like any other frame:

    ip netns exec ROUTER python -m telemoma.remote.impair --a vr1 --b vr2

Frames are read and written with AF_PACKET raw sockets, so real TCP/TLS sees real delay and loss.
Control is one JSON object per line on stdin; each gets one JSON line on stdout:
    {"delay_ms": 50, "jitter_ms": 0, "loss_pct": 1, "seed": 1}   -> {"ok": true, ...the settings}
    {"stats": true}                                             -> {"ok": true, "forwarded": N, ...}
Frames keep their order (a jittered frame never overtakes an earlier one). Both directions get the
same delay and loss, so a round trip gets twice the delay. EOF on stdin ends the program.
"""

import argparse
import collections
import json
import os
import random
import select
import socket
import sys
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any, Deque, Dict, List, Optional, Tuple

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4
MAX_QUEUED = 20000  # frames per direction; beyond that a frame is dropped (counted), never an unbounded queue


@dataclass(frozen=True)
class Impairment:
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    loss_pct: float = 0.0

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not isinstance(v, (int, float)) or v != v or v < 0 or v == float("inf"):
                raise ValueError(f"{k} must be a finite number >= 0, got {v!r}")
        if self.loss_pct > 100:
            raise ValueError(f"loss_pct must be <= 100, got {self.loss_pct}")
        if self.delay_ms > 10000 or self.jitter_ms > 10000:
            raise ValueError("delay_ms and jitter_ms must be <= 10000")


def parse_settings(msg: Dict[str, Any]) -> Tuple[Impairment, Optional[int]]:
    """The impairment in one control message; ValueError on unknown keys or bad values."""
    unknown = set(msg) - {"delay_ms", "jitter_ms", "loss_pct", "seed"}
    if unknown:
        raise ValueError(f"unknown keys {sorted(unknown)}")
    seed = msg.get("seed")
    if seed is not None and not isinstance(seed, int):
        raise ValueError("seed must be an integer")
    imp = Impairment(**{k: float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
                        for k, v in msg.items() if k != "seed"})
    return imp, seed


class Direction:
    """Frames read on one interface, waiting for their time to leave on the other."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.queue: Deque[Tuple[float, bytes]] = collections.deque()
        self.last_due = 0.0
        self.counts = {"received": 0, "forwarded": 0, "lost": 0, "overflow": 0, "send_errors": 0}
        self.late_max_s = 0.0  # how much later than due a frame left, at most


class Forwarder:
    def __init__(self, dev_a: str, dev_b: str) -> None:
        self.socks: List[socket.socket] = []
        for dev in (dev_a, dev_b):
            s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
            s.bind((dev, ETH_P_ALL))
            s.setblocking(False)
            self.socks.append(s)
        self.dirs = [Direction(f"{dev_a}->{dev_b}"), Direction(f"{dev_b}->{dev_a}")]
        self.imp = Impairment()
        self.rng = random.Random()
        self.lock = threading.Lock()
        self.stopped = False

    def configure(self, imp: Impairment, seed: Optional[int]) -> None:
        with self.lock:
            self.imp = imp
            if seed is not None:
                self.rng.seed(seed)

    def stats(self) -> Dict[str, Any]:
        with self.lock:
            out: Dict[str, Any] = {d.name: dict(d.counts, queued=len(d.queue)) for d in self.dirs}
            out["late_max_ms"] = round(max(d.late_max_s for d in self.dirs) * 1e3, 2)
            for k in self.dirs[0].counts:
                out[k] = sum(d.counts[k] for d in self.dirs)
            out.update(asdict(self.imp))
            return out

    def _receive(self, i: int, now: float) -> None:
        d = self.dirs[i]
        while True:
            try:
                frame, addr = self.socks[i].recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ENETDOWN once after the peer's link went down
                return
            if addr[2] == PACKET_OUTGOING:  # our own sends on this interface
                continue
            with self.lock:
                d.counts["received"] += 1
                imp = self.imp
                if imp.loss_pct and self.rng.random() * 100.0 < imp.loss_pct:
                    d.counts["lost"] += 1
                    continue
                if len(d.queue) >= MAX_QUEUED:
                    d.counts["overflow"] += 1
                    continue
                delay = imp.delay_ms
                if imp.jitter_ms:
                    delay = max(0.0, delay + self.rng.uniform(-imp.jitter_ms, imp.jitter_ms))
                due = max(now + delay / 1e3, d.last_due)  # in order, like a cable
                d.last_due = due
                d.queue.append((due, frame))

    def _send_due(self, now: float) -> float:
        """Sends what is due; returns the time until the next frame is due (or 0.05 s)."""
        wait = 0.05
        for i, d in enumerate(self.dirs):
            out = self.socks[1 - i]
            while d.queue and d.queue[0][0] <= now:
                due, frame = d.queue.popleft()
                d.late_max_s = max(d.late_max_s, now - due)
                try:
                    out.send(frame)
                    d.counts["forwarded"] += 1
                except OSError:  # the far end is down, or a frame larger than the MTU
                    d.counts["send_errors"] += 1
            if d.queue:
                wait = min(wait, d.queue[0][0] - now)
        return max(0.0, wait)

    def run(self) -> None:
        wait = 0.05
        while not self.stopped:
            ready, _, _ = select.select(self.socks, [], [], wait)
            now = time.monotonic()
            for s in ready:
                self._receive(self.socks.index(s), now)
            wait = self._send_due(time.monotonic())


def _control(fwd: Forwarder) -> None:
    for line in sys.stdin:
        line = line.strip()
        if not line:
            continue
        try:
            msg = json.loads(line)
            if not isinstance(msg, dict):
                raise ValueError("a control message is a JSON object")
            if msg.get("stats"):
                reply: Dict[str, Any] = dict(fwd.stats(), ok=True)
            else:
                imp, seed = parse_settings(msg)
                fwd.configure(imp, seed)
                reply = dict(asdict(imp), ok=True)
        except ValueError as e:
            reply = {"ok": False, "error": str(e)}
        print(json.dumps(reply), flush=True)
    fwd.stopped = True


def _realtime() -> str:
    """A wire does not wait for a CPU: round-robin real-time priority where allowed (root), so that
    a busy machine adds little to the configured delay. The loop sleeps in select() between frames."""
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(10))  # type: ignore[attr-defined]
        return "SCHED_RR 10"
    except (AttributeError, OSError, PermissionError):
        return "normal"


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m telemoma.remote.impair", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--a", required=True, help="first interface")
    p.add_argument("--b", required=True, help="second interface")
    args = p.parse_args(argv)
    try:
        fwd = Forwarder(args.a, args.b)
    except OSError as e:
        print(json.dumps({"ok": False, "error": f"cannot open the interfaces: {e}"}), flush=True)
        return 1
    threading.Thread(target=_control, args=(fwd,), daemon=True).start()
    print(json.dumps({"ok": True, "ready": [args.a, args.b], "scheduling": _realtime()}), flush=True)
    fwd.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
