"""The robot operator's controls as ROS services on the robot side (`telemoma remote serve`, not in
--dry-run), beside the stdin commands:

  /telemoma/remote/approve  std_srvs/Trigger  hand control to the oldest take-over request (else the
                                              first waiting operator)
  /telemoma/remote/refuse   std_srvs/Trigger  refuse the oldest take-over request (the controller keeps it)
  /telemoma/remote/status   std_srvs/Trigger  who has control, who waits, the e-stop

They are reachable only from the robot's own ROS graph (its master), never from the operator's
network; every call is logged with the calling node, by the same code as the approval page's
buttons (desk.py).
"""

import logging
from typing import Any, Optional

from .desk import decide_and_wait, status_line

log = logging.getLogger("telemoma.remote")

SERVICE_NS = "/telemoma/remote"


class RobotOperatorServices:
    def __init__(self, server: Any, channel: Any) -> None:
        import rospy
        from std_srvs.srv import Trigger

        self.server, self.channel = server, channel
        self._services = [rospy.Service(f"{SERVICE_NS}/approve", Trigger, lambda r: self._decide("approve", r)),
                          rospy.Service(f"{SERVICE_NS}/refuse", Trigger, lambda r: self._decide("refuse", r)),
                          rospy.Service(f"{SERVICE_NS}/status", Trigger, self._status)]
        log.info("robot operator services: %s/approve, %s/refuse, %s/status", SERVICE_NS, SERVICE_NS, SERVICE_NS)

    @staticmethod
    def _caller(req: Any) -> str:
        header: Optional[dict] = getattr(req, "_connection_header", None)
        return str((header or {}).get("callerid", "unknown node"))

    def _decide(self, verb: str, req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        ok, msg = decide_and_wait(self.server, verb, None, f"ROS service caller {self._caller(req)}")
        return TriggerResponse(success=ok, message=msg)

    def _status(self, _req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        return TriggerResponse(success=True, message=status_line(self.server, self.channel))

    def close(self) -> None:
        for s in self._services:
            s.shutdown("remote serve ends")
