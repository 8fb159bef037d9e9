"""Notice a lost ROS master within 2 s and say what it means (the teleop node keeps running).

ROS 1 topics are peer-to-peer: when the master dies, the teleop node's existing connections to the
controllers keep working, so the robot-side behaviour does not change (the robot's own command
timeouts still stop the base if this node stops). What is lost is the graph: no new subscriber, no
reconnect after a controller restarts, no parameters. The operator is told at once, and again when
the master is back. The check runs in its own thread with a socket timeout, never on the control loop.
"""

import logging
import os
import threading
import xmlrpc.client
from typing import Optional

log = logging.getLogger("telemoma.master")

PERIOD_S = 0.5
TIMEOUT_S = 1.0  # PERIOD_S + TIMEOUT_S < 2 s: a dead or unreachable master is noticed within 2 s


class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):  # type: ignore[no-untyped-def]
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def master_alive(uri: str, timeout: float = TIMEOUT_S) -> bool:
    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout)).getPid("/telemoma_watch")
        return code == 1
    except (OSError, xmlrpc.client.Error, ValueError):
        return False


class MasterWatch:
    def __init__(self, uri: Optional[str] = None, period_s: float = PERIOD_S) -> None:
        self.uri = uri or os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
        self.period_s = period_s
        self.alive = True
        self.lost_count = 0
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None

    def start(self) -> "MasterWatch":
        self._thread = threading.Thread(target=self._run, name="master-watch", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2 * TIMEOUT_S)

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            ok = master_alive(self.uri)
            if ok == self.alive:
                continue
            self.alive = ok
            if ok:
                log.warning("the ROS master at %s is back; controllers that restarted meanwhile reconnect now",
                            self.uri)
            else:
                self.lost_count += 1
                log.error("lost the ROS master at %s: commands keep flowing to the controllers already "
                          "connected, but nothing can (re)connect until it is back; the robot's own timeouts "
                          "stop the base if this node stops", self.uri)
