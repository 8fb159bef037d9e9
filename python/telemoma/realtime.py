"""Real-time scheduling for the latency-critical threads (opt-in: --rt-priority): the control loop of a
local or remote session, the remote link's server and client loops.

Their own work is well under a millisecond a tick; on a busy machine the tail comes from waiting for a CPU
at each wake-up (measured with `telemoma bench record` on two cores: the slowest ticks held 0.4 ms of CPU
and waited 2-9 ms on the run queue while the recorder and the camera streams ran). SCHED_RR at a modest
priority removes that wait. It needs root, CAP_SYS_NICE or an rtprio limit (limits.conf); without them the
thread keeps normal scheduling and the log says why. Only the calling thread changes, with
SCHED_RESET_ON_FORK: threads and processes it starts (rospy's, a pool's) begin normal. A whole process
under a real-time class is not safe: rospy's threads poll for each other and livelock (seen with
`chrt -f` on a bench: two cores at 88 % for 20 minutes).
"""

import argparse
import logging
import os

log = logging.getLogger("telemoma.realtime")

MAX_PRIORITY = 49  # below the kernel's own interrupt threads (50)


def apply(priority: int, what: str) -> bool:
    """SCHED_RR `priority` for the calling thread (0: nothing); False with a log line if refused."""
    if priority <= 0:
        return False
    if priority > MAX_PRIORITY:
        raise ValueError(f"--rt-priority {priority}: expected 1..{MAX_PRIORITY}")
    try:
        policy = os.SCHED_RR | getattr(os, "SCHED_RESET_ON_FORK", 0)  # type: ignore[attr-defined]
        os.sched_setscheduler(0, policy, os.sched_param(priority))  # type: ignore[attr-defined]
    except (AttributeError, OSError) as exc:
        log.warning("%s: real-time priority %d refused (%s): normal scheduling", what, priority, exc)
        return False
    log.info("%s: real-time scheduling (SCHED_RR %d)", what, priority)
    return True


def normal() -> None:
    """Back to normal scheduling for the calling thread (after a measured phase; a pool worker)."""
    try:
        if os.sched_getscheduler(0) != os.SCHED_OTHER:  # type: ignore[attr-defined]
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))  # type: ignore[attr-defined]
    except (AttributeError, OSError):
        pass


def check(priority: int) -> int:
    """Validates --rt-priority (0 = off); ValueError with the reason."""
    if not 0 <= priority <= MAX_PRIORITY:
        raise ValueError(f"--rt-priority {priority}: expected 0 (off) or 1..{MAX_PRIORITY}")
    return priority


def add_argument(p: "argparse._ActionsContainer", what: str = "the control thread") -> None:
    p.add_argument("--rt-priority", type=_priority_arg, default=0, metavar="N",
                   help=f"real-time priority (SCHED_RR 1-{MAX_PRIORITY}) for {what} alone (needs root, "
                        "CAP_SYS_NICE or an rtprio limit, else normal scheduling and a log line; default 0: normal)")


def _priority_arg(text: str) -> int:
    try:
        return check(int(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc) if "rt-priority" in str(exc) else
                                         f"expected an integer 0..{MAX_PRIORITY}, got {text!r}") from None
