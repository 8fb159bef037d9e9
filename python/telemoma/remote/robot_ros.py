"""The robot operator's controls as ROS services on the robot side (`telemoma remote serve`, not in
--dry-run), beside the stdin commands:

  /telemoma/remote/approve  std_srvs/Trigger  hand control to the first waiting operator
  /telemoma/remote/status   std_srvs/Trigger  who has control, who waits, the e-stop

They are reachable only from the robot's own ROS graph (its master), never from the operator's
network; every call is logged with the calling node.
"""

import logging
import time
from typing import Any, Optional, Tuple

log = logging.getLogger("telemoma.remote")

SERVICE_NS = "/telemoma/remote"


def status_line(server: Any, channel: Any) -> str:
    ctl = server.arbiter.controller
    waiting = ", ".join(o.label for o in server.arbiter.waiting) or "none"
    return f"controller: {ctl.label if ctl else 'none'}; waiting: {waiting}; e-stop: {channel.estopped}"


def approve_and_wait(server: Any, timeout_s: float = 2.0) -> Tuple[bool, str]:
    """Approve a take-over on the server loop and wait for its outcome."""
    waiting = list(server.arbiter.waiting)
    if not waiting:
        return False, "no operator is waiting for control"
    before = server.arbiter.controller
    server.approve()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ctl = server.arbiter.controller
        if ctl is not None and ctl is not before:
            return True, f"control passed to {ctl.label}"
        time.sleep(0.01)
    return False, f"no take-over within {timeout_s:.0f} s"


class RobotOperatorServices:
    def __init__(self, server: Any, channel: Any) -> None:
        import rospy
        from std_srvs.srv import Trigger

        self.server, self.channel = server, channel
        self._services = [rospy.Service(f"{SERVICE_NS}/approve", Trigger, self._approve),
                          rospy.Service(f"{SERVICE_NS}/status", Trigger, self._status)]
        log.info("robot operator services: %s/approve, %s/status", SERVICE_NS, SERVICE_NS)

    @staticmethod
    def _caller(req: Any) -> str:
        header: Optional[dict] = getattr(req, "_connection_header", None)
        return str((header or {}).get("callerid", "unknown node"))

    def _approve(self, req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        ok, msg = approve_and_wait(self.server)
        (log.warning if ok else log.info)("approve from ROS service caller %s: %s", self._caller(req), msg)
        return TriggerResponse(success=ok, message=msg)

    def _status(self, _req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        return TriggerResponse(success=True, message=status_line(self.server, self.channel))

    def close(self) -> None:
        for s in self._services:
            s.shutdown("remote serve ends")
