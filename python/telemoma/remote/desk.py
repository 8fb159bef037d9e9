"""The robot side's operator: approve or refuse take-over requests, and what to show about control.

One code path for every place the robot operator acts from: the `approve` line on `remote serve`'s
standard input, the ROS services (robot_ros.py) and the approval page (approval_page.py). A decision
runs on the remote server's event loop (where the arbiter lives) and is logged there with who made it
and from where ("approve from approval page 127.0.0.1:50312: control passed to ..."); callers on other
threads get its outcome as a future, so nobody waits on the control path.
"""

import concurrent.futures
import logging
from typing import TYPE_CHECKING, Any, Dict, Optional, Tuple

from ..channel.schema import now

if TYPE_CHECKING:
    from .control import Operator
    from .server import RemoteServer

log = logging.getLogger("telemoma.remote")

VERBS = ("approve", "refuse")
DECISION_TIMEOUT_S = 2.0


def _find(server: "RemoteServer", number: int) -> "Optional[Operator]":
    return next((o for o in server.arbiter.waiting if o.number == number), None)


def decide(server: "RemoteServer", verb: str, number: Optional[int], by: str) -> Tuple[bool, str]:
    """Approve or refuse; on the server loop. `number` names a waiting operator (None: approve the
    oldest request, else the first waiting operator; refuse the oldest request)."""
    arb = server.arbiter
    if verb not in VERBS:
        ok, msg = False, f"unknown decision {verb!r} (expected approve or refuse)"
    elif number is not None and _find(server, number) is None:
        ok, msg = False, f"operator #{number} is not waiting for control (gone, or it has control)"
    elif verb == "approve":
        if not arb.waiting:
            ok, msg = False, "no operator is waiting for control"
        else:
            new = arb.approve(now(), _find(server, number) if number is not None else None)
            server.control_changed(new)
            ok, msg = (True, f"control passed to {new.label}") if new is not None else (False, "nothing changed")
    else:
        op = _find(server, number) if number is not None else next(iter(arb.requests), None)
        if op is None or not arb.refuse(op):
            ok, msg = False, "no take-over request to refuse" if op is None else f"{op.label} has not asked for control"
        else:
            server.tell_role(op)
            ctl = arb.controller
            ok, msg = True, f"take-over request of {op.label} refused; {ctl.label if ctl else 'nobody'} keeps control"
    (log.warning if ok else log.info)("%s from %s: %s", verb, by, msg)
    return ok, msg


def submit(server: "RemoteServer", verb: str, number: Optional[int],
           by: str) -> "Optional[concurrent.futures.Future[Any]]":
    """decide() on the server loop, from any thread; None when the server is not running."""
    return server.submit(lambda: decide(server, verb, number, by))


def decide_and_wait(server: "RemoteServer", verb: str, number: Optional[int], by: str,
                    timeout_s: float = DECISION_TIMEOUT_S) -> Tuple[bool, str]:
    """For threads that may wait (a ROS service call, the terminal): the decision's outcome."""
    fut = submit(server, verb, number, by)
    if fut is None:
        return False, "the remote server is not running"
    try:
        return fut.result(timeout_s)
    except concurrent.futures.TimeoutError:
        fut.cancel()
        log.warning("%s from %s: no answer from the remote server within %.0f s", verb, by, timeout_s)
        return False, f"no answer from the remote server within {timeout_s:.0f} s"


def _who(op: "Operator", t: float) -> Dict[str, Any]:
    d = {"number": op.number, "name": op.name, "peer": op.peer, "request": op.request}
    if op.asked_at:
        d["waiting_s"] = round(max(0.0, t - op.asked_at), 1)
    return d


def snapshot(server: "RemoteServer", estopped: bool) -> Dict[str, Any]:
    """Who controls, who asks, who waits (on the server loop)."""
    arb, t = server.arbiter, now()
    requests = arb.requests
    return {"robot": server.robot_name,
            "controller": _who(arb.controller, t) if arb.controller else None,
            "requests": [_who(o, t) for o in requests],
            "waiting": [_who(o, t) for o in arb.waiting if o not in requests],
            "reserved": bool(arb.reserved_for and t < arb.reserved_until),
            "events": list(arb.events), "estop": bool(estopped)}


def status_line(server: "RemoteServer", channel: Any) -> str:
    ctl = server.arbiter.controller
    waiting = ", ".join(o.label + (" (asks for control)" if o.asked_at else "") for o in server.arbiter.waiting)
    return f"controller: {ctl.label if ctl else 'none'}; waiting: {waiting or 'none'}; e-stop: {channel.estopped}"
