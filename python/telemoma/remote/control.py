"""Who controls the robot: one controlling operator, others wait; every change is logged.

Control passes only when the controller releases it, when the robot side's operator approves a
waiting operator (its pending take-over request, or any waiting one), or when the controller's link
is gone and it has not come back within the reserve time (the same operator, known by its client id,
gets control back on reconnect). An operator that joins while control is held, or asks for control
(`take`) then, has a pending take-over request until the robot operator approves or refuses it. A new
controller, a reconnect and a lost link all require each arm to be released and engaged again before
it moves.
"""

import logging
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Set

from ..channel.schema import Action, ArmCommand, BaseCommand, Sample

log = logging.getLogger("telemoma.remote")


@dataclass
class Operator:
    """One authenticated connection."""

    peer: str
    client_id: str
    name: str
    ws: Any = None
    role: str = "waiting"  # controller | waiting
    number: int = 0  # the connection's serial number on this server (the approval page names it)
    asked_at: float = 0.0  # when it asked to take over from the controller (0: no pending request)
    answer: str = ""  # "refused" after the robot operator refused its last request
    last_pong: float = 0.0  # when it last answered a ping (server clock)
    signed_off: bool = False
    counts: Dict[str, int] = field(default_factory=lambda: {"actions": 0, "late": 0, "invalid": 0,
                                                             "rate_limited": 0, "replayed": 0, "ignored": 0})

    @property
    def label(self) -> str:
        return f"{self.name} ({self.peer})"

    @property
    def request(self) -> str:
        """What the operator's console shows: "pending" (waiting for approval), "refused" or ""."""
        return "pending" if self.asked_at else self.answer


class ControlArbiter:
    """Controller / waiting list / reservation. Called on the server's event loop only."""

    def __init__(self, arms: List[str], reserve_s: float = 10.0) -> None:
        self.arms = list(arms)
        self.reserve_s = reserve_s
        self.controller: Optional[Operator] = None
        self.waiting: List[Operator] = []
        self.reserved_for = ""  # client id of a controller whose link dropped
        self.reserved_until = 0.0
        self.need_release: Set[str] = set()
        self.events: List[str] = []  # recent control changes, for the status line

    def _event(self, msg: str, *args: object) -> None:
        text = msg % args
        log.warning("%s", text)
        self.events = (self.events + [text])[-5:]

    def join(self, op: Operator, t: float) -> str:
        """The new connection's role."""
        reserved = self.reserved_for and t < self.reserved_until and self.reserved_for != op.client_id
        if self.controller is not None and self.controller.client_id == op.client_id:
            old = self.controller
            self._event("operator %s reconnected from %s: its old connection (%s) is closed", op.name, op.peer,
                        old.peer)
            self._make_controller(op)
            return "replaced:" + old.peer
        if self.controller is None and not reserved:
            self._make_controller(op)
            log.info("operator %s has control", op.label)
            return "controller"
        holder = self.controller.label if self.controller else f"the operator whose link dropped ({self.reserved_for})"
        self.waiting.append(op)
        op.role, op.asked_at = "waiting", t
        self._event("operator %s waits: control is held by %s (it passes when that operator releases it "
                    "or the robot operator approves)", op.label, holder)
        return "waiting"

    @property
    def requests(self) -> List[Operator]:
        """Waiting operators with a pending take-over request, oldest first."""
        return sorted((o for o in self.waiting if o.asked_at), key=lambda o: o.asked_at)

    def _make_controller(self, op: Operator) -> None:
        if op in self.waiting:
            self.waiting.remove(op)
        self.controller = op
        op.role, op.asked_at, op.answer = "controller", 0.0, ""
        self.reserved_for = ""
        self.need_release = set(self.arms)

    def leave(self, op: Operator, t: float, signed_off: bool = False) -> bool:
        """A connection closed; True if it was the controller (the robot must stop now). Control is
        kept for a controller whose link dropped, not for one that signed off."""
        if op in self.waiting:
            self.waiting.remove(op)
            return False
        if self.controller is not op:
            return False
        self.controller = None
        self.need_release = set(self.arms)
        if signed_off:
            log.info("controlling operator %s signed off: base stopped, arms hold; control is free", op.label)
            return True
        self.reserved_for, self.reserved_until = op.client_id, t + self.reserve_s
        log.warning("controlling operator %s disconnected: base stopped, arms hold; control is kept for it "
                    "for %.0f s", op.label, self.reserve_s)
        return True

    def release(self, op: Operator, by: str, to: Optional[Operator] = None) -> Optional[Operator]:
        """The controller gives control up to `to` or the first waiting operator (or the robot operator
        approves one)."""
        if self.controller is not op:
            return None
        nxt = to if to in self.waiting else (self.requests or self.waiting or [None])[0]
        self.controller = None
        self.reserved_for = ""
        op.role, op.asked_at = "waiting", 0.0
        self.waiting.append(op)  # still connected: it may get control back the same way
        if nxt is not None:
            self._make_controller(nxt)
            self._event("take-over (%s): control passes from %s to %s", by, op.label, nxt.label)
        else:
            self.need_release = set(self.arms)
            self._event("operator %s released control (%s); nobody has it now", op.label, by)
        return nxt

    def approve(self, t: float, op: Optional[Operator] = None) -> Optional[Operator]:
        """The robot operator hands control to `op`, or else to the oldest pending request, or else
        to the first waiting operator."""
        if op is not None and op not in self.waiting:
            log.warning("approve: %s is not waiting for control", op.label)
            return None
        if not self.waiting:
            log.warning("approve: no operator is waiting for control")
            return None
        nxt = op or (self.requests or self.waiting)[0]
        if self.controller is not None:
            return self.release(self.controller, "approved", nxt)
        self._make_controller(nxt)
        self._event("take-over (approved by the robot operator): %s has control", nxt.label)
        return nxt

    def refuse(self, op: Operator) -> bool:
        """The robot operator refuses `op`'s pending take-over request; the controller keeps control."""
        if op not in self.waiting or not op.asked_at:
            return False
        op.asked_at, op.answer = 0.0, "refused"
        holder = self.controller.label if self.controller else "nobody"
        self._event("take-over request of %s refused by the robot operator; control stays with %s", op.label,
                    holder)
        return True

    def take(self, op: Operator, t: float) -> bool:
        """A waiting operator asks for control: it gets control that nobody holds; control that someone
        holds (or that is reserved) becomes a take-over request for the robot operator (False)."""
        reserved = self.reserved_for and t < self.reserved_until and self.reserved_for != op.client_id
        if op not in self.waiting:
            return False
        if self.controller is not None or reserved:
            if not op.asked_at:
                op.asked_at, op.answer = t, ""
                holder = self.controller.label if self.controller else "the operator whose link dropped"
                self._event("operator %s asks to take over from %s: waiting for the robot operator's approval",
                            op.label, holder)
            return False
        self._make_controller(op)
        self._event("operator %s took control (nobody held it)", op.label)
        return True

    def expire(self, t: float) -> Optional[Operator]:
        """A reservation that ran out hands control to the first waiting operator."""
        if self.controller is None and self.reserved_for and t >= self.reserved_until:
            self.reserved_for = ""
            if self.waiting:
                nxt = self.waiting[0]
                self._make_controller(nxt)
                self._event("take-over: the previous operator did not come back within %.0f s; %s has control",
                            self.reserve_s, nxt.label)
                return nxt
        return None

    def gate(self, samples: List[Sample]) -> List[Sample]:
        """Arms that must be released first are held until their operator sends a release."""
        if not self.need_release:
            return samples
        out: List[Sample] = []
        for s in samples:
            if isinstance(s, ArmCommand) and s.side in self.need_release:
                if s.engaged:
                    s = ArmCommand(s.side, s.source, delta=[0.0] * 6, engaged=False, stamp=s.stamp)
                else:
                    self.need_release.discard(s.side)
            out.append(s)
        return out

    def stop_samples(self, source: str, t: float) -> List[Sample]:
        """What makes the robot stop at once: zero twist, every arm disengaged."""
        out: List[Sample] = [BaseCommand([0.0, 0.0, 0.0], source, stamp=t)]
        out += [ArmCommand(side, source, delta=[0.0] * 6, engaged=False, stamp=t) for side in self.arms]
        return out


def part_state(action: Optional[Action], arbiter: ControlArbiter) -> Dict[str, Dict[str, Any]]:
    if action is None:
        return {}
    out: Dict[str, Dict[str, Any]] = {}
    for side, a in action.arms.items():
        out[f"{side}_arm"] = {"engaged": a.engaged, "clamped": a.clamped, "stale": f"{side}_arm" in action.stale,
                              "reengage": side in arbiter.need_release, "src": a.source}
    out["base"] = {"live": "base" in action.sources, "stale": "base" in action.stale,
                   "cmd": [round(float(x), 4) for x in action.base], "src": action.sources.get("base", "")}
    for p in ("torso", "head", "left_gripper", "right_gripper"):
        if p in action.sources or p in action.stale:
            out[p] = {"live": p in action.sources, "stale": p in action.stale, "src": action.sources.get(p, "")}
    return out
