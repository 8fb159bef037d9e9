"""Everything the teleop node adds on ROS around a session: the parameters in force, /telemoma/status,
/diagnostics, the e-stop/reset services, the end-effector markers and the operator status line."""

import logging
from typing import Any, List, Optional

from .monitor import Monitor
from .params import NodeSettings, PublishedParams

log = logging.getLogger("telemoma.node")


class NodeRuntime:
    def __init__(self, session: Any, settings: NodeSettings, node: str, status_line: Any = None) -> None:
        self.session, self.settings, self.node = session, settings, node
        self.monitor = Monitor(session)
        self.status_line = status_line
        self.params: Optional[PublishedParams] = None
        self.status: Any = None
        self.services: Any = None
        self.markers: Any = None
        self._closers: List[Any] = []

    def start(self) -> None:
        """After the robot connected, before the loop runs."""
        from .markers import PERIOD_S, TargetMarkers
        from .services import SafetyServices
        from .status import StatusPublisher

        s = self.session
        s.loop.add_tick_listener(self.monitor.on_tick)
        if getattr(s.robot, "on_publish", "absent") is None:
            s.robot.on_publish = self.monitor.on_publish
        self.params = PublishedParams(self.settings)
        self.status = StatusPublisher(self.monitor, s, self.node, self.settings.assignment.path)
        self.services = SafetyServices(s.channel)
        self.markers = TargetMarkers(s.robot)
        self.status.add_hook(PERIOD_S, self.markers.publish)
        if self.status_line is not None:
            self.status.add_hook(self.status_line.period, self.status_line.show)
        self.status.start()
        unused_remappings(self.node)
        log.info("status on %s, services %s, end-effector targets on %s", " and ".join(self.status.topics),
                 " and ".join(self.services.names), self.markers.pub.resolved_name)

    def stop(self) -> None:
        for what in (self.status, self.services, self.markers):
            if what is None:
                continue
            try:
                what.stop() if hasattr(what, "stop") else what.close()
            except Exception:
                log.debug("closing %s failed", what, exc_info=True)
        if self.status_line is not None:
            self.status_line.close()
        if self.params is not None:
            self.params.restore()


def unused_remappings(node: str) -> List[str]:
    """Warn about `from:=to` remappings that name nothing this node uses (a typo is otherwise silent)."""
    import rosgraph
    import rospy

    try:
        pubs, subs, srvs = rosgraph.Master(node).getSystemState()
    except Exception:  # information only
        return []
    used = {name for group in (pubs, subs, srvs) for name, nodes in group if node in nodes}
    out = []
    for src, dst in sorted(rospy.names.get_resolved_mappings().items()):
        if src.rsplit("/", 1)[-1].startswith("_") or dst in used:
            continue
        out.append(src)
        log.warning("remapping %s:=%s: this node uses no name %s; the remapping has no effect", src, dst, src)
    return out


class LocalStatus:
    """The status line without ROS (--dry-run): a thread that shows the monitor's snapshot."""

    def __init__(self, session: Any, status_line: Any) -> None:
        import threading

        self.monitor = Monitor(session)
        self.line = status_line
        session.loop.add_tick_listener(self.monitor.on_tick)
        if getattr(session.robot, "on_publish", "absent") is None:
            session.robot.on_publish = self.monitor.on_publish
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="telemoma-statusline", daemon=True)

    def start(self) -> None:
        self.monitor.start_clock()
        self._thread.start()

    def _run(self) -> None:
        import time

        shown = 0.0 if self.line is None or self.line.period < 1.0 else time.monotonic()
        while not self._stop.wait(0.1):
            snap = self.monitor.snapshot()
            self.monitor.warn_changes(snap)
            if self.line is not None and time.monotonic() - shown >= self.line.period:
                shown = time.monotonic()
                self.line.show(snap)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        if self.line is not None:
            self.line.close()
