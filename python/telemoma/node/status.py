"""/telemoma/status (telemoma_msgs/Status, every control tick and at least at 10 Hz) and /diagnostics
(diagnostic_msgs/DiagnosticArray at 1 Hz, one entry per device and per part, named like the
standard aggregator expects: "telemoma_teleop: device vr", "telemoma_teleop: part left_arm").

Everything runs in its own thread: the control loop only signals that a tick happened.
"""

import logging
import threading
from typing import Any, Callable, List, Optional

from .monitor import Monitor, Snapshot

log = logging.getLogger("telemoma.status")

STATUS_TOPIC = "/telemoma/status"
DIAGNOSTICS_TOPIC = "/diagnostics"
MIN_PERIOD_S = 0.1  # at least 10 Hz, also when the loop runs slower
DIAG_PERIOD_S = 1.0


def status_message(msgs: Any, snap: Snapshot, node: str, robot: str, config: str) -> Any:
    import rospy

    m = msgs.Status()
    m.header.stamp = rospy.Time.now()
    m.node, m.robot, m.config = node, robot, config
    m.nominal_rate_hz, m.rate_hz = snap.nominal_hz, snap.rate_hz
    m.ticks, m.overruns = snap.ticks, snap.overruns
    m.estopped, m.estop_source = snap.estopped, snap.estop_source
    m.latency_ms = snap.latency_ms
    m.recording = snap.recording
    for st in snap.parts:
        m.parts.append(msgs.PartStatus(part=st.part, owner=st.owner, source=st.source, engaged=st.engaged,
                                       stale=st.stale, clamped=st.clamped, silent_s=st.silent_s))
    return m


def diagnostics_message(snap: Snapshot, session: Any, node: str) -> Any:
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    ok, warn, err = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
    name = node.lstrip("/")
    arr = DiagnosticArray()
    arr.header.stamp = rospy.Time.now()

    def status(what: str, level: int, message: str, hw: str, **values: Any) -> None:
        arr.status.append(DiagnosticStatus(level=level, name=f"{name}: {what}", message=message, hardware_id=hw,
                                           values=[KeyValue(k, str(v)) for k, v in values.items()]))

    slow = snap.ticks > 0 and snap.rate_hz < 0.8 * snap.nominal_hz
    level = err if snap.estopped else warn if slow else ok
    msg = f"E-STOP latched by {snap.estop_source}" if snap.estopped else (
        f"slow: {snap.rate_hz:.1f} Hz" if slow else f"running at {snap.rate_hz:.1f} Hz")
    status("control loop", level, msg, session.profile.name, rate_hz=f"{snap.rate_hz:.1f}",
           nominal_hz=f"{snap.nominal_hz:.0f}", ticks=snap.ticks, overruns=snap.overruns,
           estopped=snap.estopped, latency_ms=f"{snap.latency_ms:.2f}")
    by_part = {st.part: st for st in snap.parts}
    for dev in session.devices.values():
        mine = [by_part[p] for p in sorted(dev.parts) if p in by_part]
        stale = [st.part for st in mine if st.stale]
        active = [st.part for st in mine if st.source]
        finished = any(r.device is dev and r.finished.is_set() for r in getattr(session, "replayers", []))
        if finished:
            level, message = warn, "recording replayed to its end"
        elif stale:
            level, message = warn, f"silent: {', '.join(stale)} fell back"
        else:
            level, message = ok, (f"commanding {', '.join(active)}" if active else
                                  "safety device" if not dev.parts else "idle (operator not engaged)")
        status(f"device {dev.name}", level, message, dev.kind, type=dev.kind, parts=" ".join(sorted(dev.parts)))
    for st in snap.parts:
        level = warn if st.stale else ok
        message = "stale: fell back" if st.stale else ("engaged" if st.engaged else
                                                      "commanded" if st.source else "holding")
        if st.clamped:
            message += ", step clamped"
        status(f"part {st.part}", level, message, session.profile.name, owner=st.owner or "-",
               source=st.source or "-", engaged=st.engaged, stale=st.stale, clamped=st.clamped,
               silent_s=f"{st.silent_s:.2f}")
    return arr


class StatusPublisher:
    """The status thread: Status every tick (>= 10 Hz), diagnostics at 1 Hz, extra periodic hooks."""

    def __init__(self, monitor: Monitor, session: Any, node: str, config: str) -> None:
        import rospy

        from ..msgs import telemoma_msgs

        self.monitor, self.session, self.node, self.config = monitor, session, node, config
        self._msgs = telemoma_msgs()
        from diagnostic_msgs.msg import DiagnosticArray

        # queued: the status thread never blocks on a slow subscriber, and the loop never waits on it
        self.status_pub = rospy.Publisher(STATUS_TOPIC, self._msgs.Status, queue_size=5)
        self.diag_pub = rospy.Publisher(DIAGNOSTICS_TOPIC, DiagnosticArray, queue_size=2)
        self.hooks: List[Any] = []  # (period_s, fn(snapshot)) pairs: markers, the status line
        self.last: Optional[Snapshot] = None
        self.published = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="telemoma-status", daemon=True)

    @property
    def topics(self) -> List[str]:
        return [self.status_pub.resolved_name, self.diag_pub.resolved_name]

    def add_hook(self, period_s: float, fn: Callable[[Snapshot], None]) -> None:
        import time

        # slow hooks (the status line in a log) first run one period in, not at once
        self.hooks.append([period_s, fn, time.monotonic() if period_s >= 1.0 else 0.0])

    def start(self) -> None:
        self.monitor.start_clock()
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.monitor.tick_event.set()
        self._thread.join(2.0)
        for pub in (self.status_pub, self.diag_pub):
            pub.unregister()

    def _run(self) -> None:
        import time

        last_diag = 0.0
        while not self._stop.is_set():
            self.monitor.tick_event.wait(MIN_PERIOD_S)
            self.monitor.tick_event.clear()
            if self._stop.is_set():
                break
            try:
                snap = self.monitor.snapshot()
                self.last = snap
                self.monitor.warn_changes(snap)
                self.status_pub.publish(status_message(self._msgs, snap, self.node, self.session.profile.name,
                                                       self.config))
                self.published += 1
                t = time.monotonic()
                if t - last_diag >= DIAG_PERIOD_S:
                    last_diag = t
                    self.diag_pub.publish(diagnostics_message(snap, self.session, self.node))
                for hook in self.hooks:
                    if t - hook[2] >= hook[0]:
                        hook[2] = t
                        hook[1](snap)
            except Exception:  # status must never take the session down
                log.exception("status publishing failed")
                self._stop.wait(1.0)
