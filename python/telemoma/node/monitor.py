"""What the operator needs to know about a running session, gathered without slowing the loop.

`Monitor.on_tick` runs in the control thread after every tick and only records (a few dict writes);
`snapshot()` runs in the status thread and turns that into per-part state, the measured rate and
the e-stop latch. `warn_changes()` logs each condition when it starts and when it ends.
"""

import logging
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Deque, Dict, List, Optional, Tuple

from ..channel.schema import Action, now
from .conditions import Condition, Conditions

log = logging.getLogger("telemoma.status")


_FALLBACK = {"base": "the base stops", "left_arm": "the arm holds", "right_arm": "the arm holds",
             "left_gripper": "the gripper keeps its opening", "right_gripper": "the gripper keeps its opening"}


@dataclass
class PartState:
    part: str
    owner: str = ""
    source: str = ""
    engaged: bool = False
    stale: bool = False
    clamped: bool = False
    silent_s: float = -1.0


@dataclass
class Snapshot:
    stamp: float
    ticks: int
    overruns: int
    rate_hz: float
    nominal_hz: float
    estopped: bool
    estop_source: str
    latency_ms: float
    parts: List[PartState] = field(default_factory=list)
    recording: str = ""


class Monitor:
    def __init__(self, session: Any) -> None:
        self.session = session
        self.parts: Tuple[str, ...] = tuple(session.profile.parts)
        self.owner: Dict[str, str] = {p: session.assignment.owner.get(p, "") for p in self.parts}
        self._latest: Optional[Action] = None
        self._stale: Dict[str, bool] = {}
        self._seen: Dict[str, float] = {}
        self._clamped: Dict[str, bool] = {}
        self.tick_event = threading.Event()
        self._rate_window: Deque[Tuple[float, int]] = deque()
        self._latency_ms = -1.0
        self.stale = Conditions(log, "%s", "%s: commands again after %.1f s without")
        self.estop = Condition(log, "e-stop latched by %s: nothing moves until a reset",
                               "e-stop released (%s) after %.1f s", level=logging.ERROR, end_level=logging.WARNING)
        self.slow = Condition(log, "control loop is slow: %s", "control loop back to its rate (%s) after %.1f s")
        self._replays_done: set = set()

    # ------------------------------------------------------------------ control thread (cheap)
    def on_tick(self, action: Action) -> None:
        for p in action.stale:
            self._stale[p] = True
        t = action.stamp
        for p in action.sources:
            self._seen[p] = t
            if p in self._stale:
                self._stale[p] = False
        self._latest = action
        self.tick_event.set()

    def on_publish(self, part: str, stamp: float) -> None:
        """The robot published a command that carries a device sample stamped `stamp`."""
        ms = (now() - stamp) * 1e3
        self._latency_ms = ms if self._latency_ms < 0 else 0.9 * self._latency_ms + 0.1 * ms

    # ------------------------------------------------------------------ status thread
    def _channel_has_sample(self, part: str) -> bool:
        """A part whose stream came back but is not yet commanding (an arm not engaged) is not stale."""
        ch = self.session.channel
        try:
            if part.endswith("_arm"):
                return ch._arms[part[:-4]].last is not None
            if part.endswith("_gripper"):
                return ch._grippers[part[:-8]] is not None
            return {"base": ch._base, "torso": ch._torso_last, "head": ch._head_last}.get(part) is not None
        except (AttributeError, KeyError):
            return False

    def measured_rate(self, t: float, ticks: int) -> float:
        w = self._rate_window
        w.append((t, ticks))
        while len(w) > 2 and t - w[1][0] >= 1.0:
            w.popleft()
        if len(w) < 2 or w[-1][0] - w[0][0] <= 0:
            return 0.0
        return (w[-1][1] - w[0][1]) / (w[-1][0] - w[0][0])

    def snapshot(self) -> Snapshot:
        s = self.session
        stats = s.loop.stats
        t = now()
        ticks = stats.ticks
        a = self._latest
        parts: List[PartState] = []
        for p in self.parts:
            st = PartState(p, owner=self.owner.get(p, ""))
            if self._stale.get(p) and self._channel_has_sample(p):
                self._stale[p] = False
            st.stale = bool(self._stale.get(p))
            seen = self._seen.get(p)
            st.silent_s = -1.0 if seen is None else max(0.0, t - seen)
            if a is not None:
                st.source = a.sources.get(p, "")
                if p.endswith("_arm"):
                    arm = a.arms.get(p[:-4])
                    st.engaged = bool(arm is not None and arm.engaged)
                    st.clamped = bool(arm is not None and arm.clamped)
                else:
                    st.engaged = bool(st.source)
            parts.append(st)
        ch = s.channel
        return Snapshot(stamp=t, ticks=ticks, overruns=stats.overruns, rate_hz=self.measured_rate(t, ticks),
                        nominal_hz=s.rate_hz, estopped=bool(ch.estopped),
                        estop_source=str(getattr(ch, "_estop_source", "")) if ch.estopped else "",
                        latency_ms=self._latency_ms, parts=parts, recording=str(getattr(s, "recording", "") or ""))

    def warn_changes(self, snap: Snapshot) -> None:
        for st in snap.parts:
            if st.stale != self.stale.active(st.part):
                who = st.owner or "its device"
                what = f"{st.part} ({who})"
                fallback = _FALLBACK.get(st.part, "it holds")
                detail = f"{what}: its stream went silent: {fallback}" if st.stale else what
                self.stale.update(st.part, st.stale, detail)
        self.estop.update(snap.estopped, snap.estop_source or "reset")
        running = time.monotonic() - getattr(self, "_t0", time.monotonic()) > 2.0 and snap.ticks > 0
        slow = running and snap.rate_hz < 0.8 * snap.nominal_hz
        self.slow.update(slow, f"{snap.rate_hz:.1f} Hz of {snap.nominal_hz:.0f} Hz, {snap.overruns} overruns")
        for rep in getattr(self.session, "replayers", []):
            if rep.finished.is_set() and id(rep) not in self._replays_done:
                self._replays_done.add(id(rep))
                log.warning("device %s: the recording %s has been replayed to its end (%d messages); the robot "
                            "holds. Stop the node (Ctrl-C) or restart it to replay again.", rep.device.name,
                            getattr(rep, "path", "?"), rep.delivered)

    def start_clock(self) -> None:
        self._t0 = time.monotonic()
