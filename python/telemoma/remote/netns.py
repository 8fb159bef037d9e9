"""Network namespaces for real network faults (root only): the operator in its own namespace,
joined to the robot side (this, the root namespace) by veth pairs, with delay and loss.

    with NetnsPair() as n:                 # the operator: n.client_ns at n.client_addr
        n.impair(delay_ms=50, loss_pct=1)  # each way
        n.cut(); n.reconnect()

The robot side stays in the root namespace so that it reaches the ROS master and the simulator on
loopback as usual; only the operator's traffic crosses the link. Each pair has its own 10.77.N.0/24
(n.server_addr, n.client_addr), so that two runs at once do not share a route. The delay and loss come from
  - "netem": the kernel's `tc netem` on both ends of one veth pair, where the kernel has sch_netem;
  - "userspace" otherwise: a third namespace (the router) between two veth pairs, where
    `python -m telemoma.remote.impair` forwards every frame with AF_PACKET sockets after the delay,
    or loses it (impair.py). Offloads are off on these veths so that a frame is one wire packet.
`TELEMOMA_IMPAIR=netem|userspace` forces one; `kind` and `describe()` say which is in use.

Used by the network-fault tests and `telemoma bench remote --netem`; `available()` /
`impairment_available()` say why not when the machine does not allow it.
"""

import json
import os
import shutil
import subprocess
import sys
import uuid
from typing import Any, Dict, List, Optional, Sequence

SERVER_ADDR, CLIENT_ADDR = "10.77.0.1", "10.77.0.2"  # the first pair's; each pair has its own /24 (see below)
KINDS = ("netem", "userspace")


def _run(args: Sequence[str], check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(list(args), check=check, capture_output=True, text=True, timeout=20)


def available() -> Optional[str]:
    """None if namespaces + veth pairs work here, else the reason they do not."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if not shutil.which("ip"):
        return "iproute2 (ip) is not installed"
    probe = f"tmprobe{uuid.uuid4().hex[:6]}"
    r = _run(["ip", "netns", "add", probe], check=False)
    if r.returncode != 0:
        return f"ip netns add failed: {r.stderr.strip()[:200]}"
    _run(["ip", "netns", "del", probe], check=False)
    return None


def netem_available() -> Optional[str]:
    """None if `tc netem` works here, else why not (e.g. a kernel without sch_netem)."""
    why = available()
    if why:
        return why
    if not shutil.which("tc"):
        return "tc (iproute2) is not installed"
    probe = f"tmprobe{uuid.uuid4().hex[:6]}"
    try:
        _run(["ip", "netns", "add", probe])
        r = _run(["ip", "netns", "exec", probe, "tc", "qdisc", "add", "dev", "lo", "root", "netem", "delay", "1ms"],
                 check=False)
        return None if r.returncode == 0 else f"tc netem does not work here: {r.stderr.strip()[:200]}"
    finally:
        _run(["ip", "netns", "del", probe], check=False)


def choose_kind() -> str:
    """`TELEMOMA_IMPAIR` if set, else netem where the kernel has it, else the userspace link."""
    forced = os.environ.get("TELEMOMA_IMPAIR", "")
    if forced:
        if forced not in KINDS:
            raise ValueError(f"TELEMOMA_IMPAIR must be one of {KINDS}, got {forced!r}")
        return forced
    return "netem" if netem_available() is None else "userspace"


def impairment_available() -> Optional[str]:
    """None if delay and loss can be put on a namespace link here (netem or the userspace link)."""
    why = available()
    if why:
        return why
    if choose_kind() == "netem":
        return netem_available()
    try:
        import socket

        socket.socket(socket.AF_PACKET, socket.SOCK_RAW, 0).close()
    except (OSError, AttributeError) as e:
        return f"no AF_PACKET raw sockets for the userspace impairment link: {e}"
    return None


class NetnsPair:
    def __init__(self, kind: str = "") -> None:
        tag = uuid.uuid4().hex[:6]
        self.kind = kind or choose_kind()
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        self.client_ns, self.router_ns = f"tmcli{tag}", f"tmrtr{tag}"
        self.server_dev, self.client_dev = f"vs{tag}", f"vc{tag}"
        self.router_devs = (f"ra{tag}", f"rb{tag}")  # peers of server_dev and client_dev
        self._router: Optional[subprocess.Popen] = None
        self._up = False
        self.settings: Dict[str, float] = {"delay_ms": 0.0, "jitter_ms": 0.0, "loss_pct": 0.0}
        # a subnet of its own (10.77.N.0/24): two runs at once on one machine must not share a route
        net = 1 + int(tag, 16) % 250
        self.server_addr, self.client_addr = f"10.77.{net}.1", f"10.77.{net}.2"

    def __enter__(self) -> "NetnsPair":
        self.create()
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()

    def _in(self, side: str) -> List[str]:
        return {"server": [], "client": ["ip", "netns", "exec", self.client_ns],
                "router": ["ip", "netns", "exec", self.router_ns]}[side]

    def describe(self) -> str:
        if self.kind == "netem":
            return "tc netem (kernel sch_netem) on a veth pair"
        return (f"userspace impairment link (python -m telemoma.remote.impair, AF_PACKET bridge in namespace "
                f"{self.router_ns}; this kernel {'has' if netem_available() is None else 'lacks'} sch_netem)")

    def create(self) -> None:
        from . import offload

        c = self.client_ns
        _run(["ip", "netns", "add", c])
        self._up = True
        if self.kind == "netem":
            _run(["ip", "link", "add", self.server_dev, "type", "veth", "peer", "name", self.client_dev])
        else:
            _run(["ip", "netns", "add", self.router_ns])
            ra, rb = self.router_devs
            _run(["ip", "link", "add", self.server_dev, "type", "veth", "peer", "name", ra])
            _run(["ip", "link", "add", self.client_dev, "type", "veth", "peer", "name", rb])
            for dev in (self.server_dev, self.client_dev, ra, rb):
                still_on = [k for k, v in offload.disable(dev).items() if v]
                if still_on:
                    raise RuntimeError(f"offloads still on for {dev}: {still_on}")
            for dev in (ra, rb):
                _run(["ip", "link", "set", dev, "netns", self.router_ns])
                _run(self._in("router") + ["ip", "link", "set", dev, "promisc", "on", "up"])
            _run(self._in("router") + ["sysctl", "-qw", "net.ipv6.conf.all.disable_ipv6=1"], check=False)
        _run(["ip", "link", "set", self.client_dev, "netns", c])
        for side, dev, addr in (("server", self.server_dev, self.server_addr),
                                ("client", self.client_dev, self.client_addr)):
            _run(self._in(side) + ["ip", "addr", "add", f"{addr}/24", "dev", dev])
            _run(self._in(side) + ["ip", "link", "set", dev, "up"])
        _run(self._in("client") + ["ip", "link", "set", "lo", "up"])
        if self.kind == "userspace":
            self._start_router()

    def _start_router(self) -> None:
        ra, rb = self.router_devs
        self._router = subprocess.Popen(
            self._in("router") + [sys.executable, "-m", "telemoma.remote.impair", "--a", ra, "--b", rb],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, start_new_session=True)
        hello = self._reply()
        if not hello.get("ok"):
            raise RuntimeError(f"the userspace impairment link did not start: {hello}")

    def _reply(self) -> Dict[str, Any]:
        assert self._router is not None and self._router.stdout is not None
        line = self._router.stdout.readline()
        if not line:
            raise RuntimeError(f"the userspace impairment link exited (code {self._router.poll()})")
        return dict(json.loads(line))

    def _ask(self, msg: Dict[str, Any]) -> Dict[str, Any]:
        assert self._router is not None and self._router.stdin is not None
        self._router.stdin.write(json.dumps(msg) + "\n")
        self._router.stdin.flush()
        r = self._reply()
        if not r.get("ok"):
            raise ValueError(f"impairment link refused {msg}: {r.get('error')}")
        return r

    def exec_prefix(self, side: str = "client") -> List[str]:
        return self._in(side)

    def impair(self, delay_ms: float = 0.0, loss_pct: float = 0.0, jitter_ms: float = 0.0,
               seed: Optional[int] = None) -> None:
        """The same delay and loss on both directions (the round trip gets twice the delay)."""
        if self.kind == "userspace":
            msg: Dict[str, Any] = {"delay_ms": delay_ms, "jitter_ms": jitter_ms, "loss_pct": loss_pct}
            if seed is not None:
                msg["seed"] = seed
            self._ask(msg)
        else:
            args = ["delay", f"{delay_ms}ms"] + ([f"{jitter_ms}ms"] if jitter_ms else []) if delay_ms else []
            if loss_pct:
                args += ["loss", f"{loss_pct}%"]
            for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
                _run(self._in(side) + ["tc", "qdisc", "del", "dev", dev, "root"], check=False)
                if args:
                    _run(self._in(side) + ["tc", "qdisc", "add", "dev", dev, "root", "netem", *args])
        self.settings = {"delay_ms": float(delay_ms), "jitter_ms": float(jitter_ms), "loss_pct": float(loss_pct)}

    netem = impair  # the older name

    def stats(self) -> Dict[str, int]:
        """Frames seen and lost by the impairment so far (both directions): {"received", "lost", ...}."""
        if self.kind == "userspace":
            r = self._ask({"stats": True})
            return {k: int(r[k]) for k in ("received", "forwarded", "lost", "overflow", "send_errors")}
        sent = dropped = 0
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            words = _run(self._in(side) + ["tc", "-s", "qdisc", "show", "dev", dev]).stdout.replace(",", " ").split()
            for i, w in enumerate(words[:-1]):
                if w == "Sent" and i + 3 < len(words):
                    sent += int(words[i + 3])
                elif w == "(dropped":
                    dropped += int(words[i + 1])
        return {"received": sent + dropped, "forwarded": sent, "lost": dropped, "overflow": 0, "send_errors": 0}

    def cut(self) -> None:
        """The cable is pulled: the operator's and the robot's ends go down; no connection is told."""
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            _run(self._in(side) + ["ip", "link", "set", dev, "down"])

    def reconnect(self) -> None:
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            _run(self._in(side) + ["ip", "link", "set", dev, "up"])

    def restore(self) -> None:
        self.impair(0.0, 0.0)

    def destroy(self) -> None:
        if self._router is not None:
            try:
                assert self._router.stdin is not None
                self._router.stdin.close()  # EOF ends it
                self._router.wait(5)
            except (OSError, subprocess.TimeoutExpired):
                self._router.kill()
                self._router.wait(5)
            self._router = None
        if self._up:
            _run(["ip", "link", "del", self.server_dev], check=False)  # takes its peer with it
            _run(["ip", "netns", "exec", self.client_ns, "ip", "link", "del", self.client_dev], check=False)
            _run(["ip", "netns", "del", self.client_ns], check=False)
            if self.kind == "userspace":
                _run(["ip", "netns", "del", self.router_ns], check=False)
            self._up = False
