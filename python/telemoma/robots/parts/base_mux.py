"""Base controller behind a cmd_vel mux that forwards one input at a time (Fetch): like Fetch's
joystick teleop, it selects our input on the mux's select service when the base starts moving and
gives the previous input back after `release_s` without base commands (and at stop)."""

import logging
from typing import Any, Optional

import numpy as np

from ..graph import Requirement
from . import Tick
from .base import BaseController

log = logging.getLogger("telemoma.robot.mux")


class MuxService:
    """The mux's select service as something the robot waits for and closes."""

    def __init__(self, transport: Any, name: str) -> None:
        from ...msgs import mux_select_srv
        from ..base import RobotError

        try:
            srv = mux_select_srv()
        except ImportError as exc:
            raise RobotError(str(exc)) from exc
        self.name = name
        self.call = transport.service(name, srv)

    def requirement(self) -> Requirement:
        return Requirement("service", self.name)

    def close(self) -> None:
        close = getattr(self.call, "close", None)
        if close is not None:
            close()


class MuxBaseController(BaseController):
    def __init__(self, host: Any, writer: Any, mapper: Any, reader: Any, service: MuxService, select_topic: str,
                 release_s: float) -> None:
        super().__init__(host, writer, mapper, reader)
        self.service = service
        self.topic = select_topic
        self.release_s = release_s
        self.previous: Optional[str] = None
        self.selected = False
        self._last_live = 0.0

    def _select(self, take: bool) -> None:
        topic = self.topic if take else (self.previous or "/cmd_vel")
        try:
            resp = self.service.call(topic)
        except Exception as exc:  # a service failure must not stop the control loop
            self.host.warn_once("mux", "could not select %s on %s: %s", topic, self.service.name, exc)
            return
        if take:
            prev = getattr(resp, "prev_topic", "")
            self.previous = prev if prev and prev != topic else self.previous
        self.selected = take
        log.info("base mux %s: %s", self.service.name, topic)

    def apply(self, tick: Tick) -> None:
        action, extra = tick.action, tick.base_extra
        t = self.host.clock.now()
        live = ("base" in action.sources and not action.estopped and bool(np.any(action.base))) or bool(
            np.any(extra))
        if live:
            self._last_live = t
            if not self.selected:
                self._select(True)
        elif self.selected and t - self._last_live > self.release_s:
            self._select(False)
        super().apply(tick)

    def stop(self) -> None:
        if self.selected:
            try:
                self.service.call(self.previous or "/cmd_vel")
            except Exception:
                log.debug("mux release at stop failed", exc_info=True)
            self.selected = False
