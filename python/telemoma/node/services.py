"""/telemoma/estop and /telemoma/reset (std_srvs/Trigger): the same safety signals a device e-stop
button and reset send, submitted to the channel, so they behave exactly like them (the latch, the
base stopped on the next tick; after a reset each arm must be released and engaged again and every
other input brought back to neutral)."""

import logging
from typing import Any, List

from ..channel.schema import SafetySignal

log = logging.getLogger("telemoma.services")

ESTOP_SERVICE = "/telemoma/estop"
RESET_SERVICE = "/telemoma/reset"


class SafetyServices:
    def __init__(self, channel: Any) -> None:
        import rospy
        from std_srvs.srv import Trigger

        self.channel = channel
        self.source = "service " + rospy.resolve_name(ESTOP_SERVICE)
        self._srvs: List[Any] = [rospy.Service(ESTOP_SERVICE, Trigger, self._estop),
                                 rospy.Service(RESET_SERVICE, Trigger, self._reset)]

    @property
    def names(self) -> List[str]:
        return [s.resolved_name for s in self._srvs]

    def _estop(self, _req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        was = self.channel.estopped
        self.channel.submit(SafetySignal(source=self.source, estop=True))
        if was:
            return TriggerResponse(True, "e-stop was already latched; it stays latched until /telemoma/reset")
        return TriggerResponse(self.channel.estopped, "e-stop latched: all motion stopped until /telemoma/reset")

    def _reset(self, _req: Any) -> Any:
        from std_srvs.srv import TriggerResponse

        if not self.channel.estopped:
            return TriggerResponse(True, "no e-stop latched: nothing to reset")
        source = "service " + self._srvs[1].resolved_name
        self.channel.submit(SafetySignal(source=source, reset=True))
        if self.channel.estopped:
            return TriggerResponse(False, "the e-stop is still latched")
        return TriggerResponse(True, "e-stop released: each arm moves again once released and engaged, every "
                                     "other part once its input is back to neutral")

    def close(self) -> None:
        for s in self._srvs:
            s.shutdown("teleop stopping")
