"""Real-time scheduling for the latency-critical threads of the remote link (opt-in: --rt-priority).

The action round trip's own work is well under a millisecond; on a busy machine its tail comes from
waiting for a CPU at each wake-up (server loop, control loop, client loop). SCHED_RR at a modest
priority removes that wait. It needs root, CAP_SYS_NICE or an rtprio limit (limits.conf); without
them the thread keeps normal scheduling and the log says why. Threads a real-time thread starts
inherit its policy, so worker pools (JPEG encoding) call `normal()` first.
"""

import logging
import os

log = logging.getLogger("telemoma.remote")

MAX_PRIORITY = 49  # below the kernel's own interrupt threads (50)


def apply(priority: int, what: str) -> bool:
    """SCHED_RR `priority` for the calling thread (0: nothing); False with a log line if refused."""
    if priority <= 0:
        return False
    if priority > MAX_PRIORITY:
        raise ValueError(f"--rt-priority {priority}: expected 1..{MAX_PRIORITY}")
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(priority))  # type: ignore[attr-defined]
    except (AttributeError, OSError) as exc:
        log.warning("%s: real-time priority %d refused (%s): normal scheduling", what, priority, exc)
        return False
    log.info("%s: real-time scheduling (SCHED_RR %d)", what, priority)
    return True


def normal() -> None:
    """Back to normal scheduling for the calling thread (a pool worker started by a real-time thread)."""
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
