"""Two network namespaces joined by a veth pair, with `tc netem` on both ends (root only).

    with NetnsPair() as n:           # robot side: this (root) namespace, 10.77.0.1;
        n.netem(delay_ms=50, loss_pct=1)   # the operator: n.client_ns, 10.77.0.2 (needs sch_netem)
        n.cut(); n.reconnect()

The robot side stays in the root namespace so that it reaches the ROS master and the simulator on
loopback as usual; only the operator's traffic crosses the veth pair.

Used by the network-fault tests and `telemoma bench remote`; `available()` / `netem_available()` say
why not when the machine does not allow it (not root, no iproute2, a kernel without netns or netem).
"""

import os
import shutil
import subprocess
import uuid
from typing import List, Optional, Sequence

SERVER_ADDR, CLIENT_ADDR = "10.77.0.1", "10.77.0.2"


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


class NetnsPair:
    def __init__(self) -> None:
        tag = uuid.uuid4().hex[:6]
        self.client_ns = f"tmcli{tag}"
        self.server_dev, self.client_dev = f"vs{tag}", f"vc{tag}"
        self._up = False

    def __enter__(self) -> "NetnsPair":
        self.create()
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()

    def _in(self, side: str) -> List[str]:
        return [] if side == "server" else ["ip", "netns", "exec", self.client_ns]

    def create(self) -> None:
        c = self.client_ns
        _run(["ip", "netns", "add", c])
        self._up = True
        _run(["ip", "link", "add", self.server_dev, "type", "veth", "peer", "name", self.client_dev])
        _run(["ip", "link", "set", self.client_dev, "netns", c])
        for side, dev, addr in (("server", self.server_dev, SERVER_ADDR), ("client", self.client_dev, CLIENT_ADDR)):
            _run(self._in(side) + ["ip", "addr", "add", f"{addr}/24", "dev", dev])
            _run(self._in(side) + ["ip", "link", "set", dev, "up"])
        _run(self._in("client") + ["ip", "link", "set", "lo", "up"])

    def exec_prefix(self, side: str = "client") -> List[str]:
        return self._in(side)

    def _qdisc(self, args: Sequence[str]) -> None:
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            _run(self._in(side) + ["tc", "qdisc", "del", "dev", dev, "root"], check=False)
            if args:
                _run(self._in(side) + ["tc", "qdisc", "add", "dev", dev, "root", "netem", *args])

    def netem(self, delay_ms: float = 0.0, loss_pct: float = 0.0) -> None:
        """The same netem on both directions (the round trip gets twice the delay)."""
        args = ["delay", f"{delay_ms}ms"] if delay_ms else []
        if loss_pct:
            args += ["loss", f"{loss_pct}%"]
        self._qdisc(args)

    def cut(self) -> None:
        """The cable is pulled: both ends of the veth pair go down; no connection is told."""
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            _run(self._in(side) + ["ip", "link", "set", dev, "down"])

    def reconnect(self) -> None:
        for side, dev in (("server", self.server_dev), ("client", self.client_dev)):
            _run(self._in(side) + ["ip", "link", "set", dev, "up"])

    def restore(self) -> None:
        self.netem(0.0, 0.0)

    def destroy(self) -> None:
        if self._up:
            _run(["ip", "link", "del", self.server_dev], check=False)  # takes its peer with it
            _run(["ip", "netns", "del", self.client_ns], check=False)
            self._up = False
