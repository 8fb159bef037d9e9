"""Episode requests from devices (start / success / failure / discard while a session records).

A device that has an episode key or button calls `episode_request(event, source)`; the recorder
(telemoma.record) registers the handler. Devices depend only on this leaf module, never on record/.
"""

from typing import Callable, Optional, Tuple

EVENTS = ("start", "success", "failure", "discard")
Handler = Callable[[str, str], Tuple[bool, str]]
_handler: Optional[Handler] = None
_status: Optional[Callable[[], str]] = None


def set_handler(handler: Optional[Handler], status: Optional[Callable[[], str]] = None) -> None:
    """The recorder's request handler (None: nothing records) and, optionally, its status line."""
    global _handler, _status
    _handler, _status = handler, (status if handler is not None else None)


def episode_status() -> Optional[str]:
    """The recorder's status line, or None when nothing records in this process."""
    s = _status
    return s() if s is not None and _handler is not None else None


def episode_request(event: str, source: str) -> Tuple[bool, str]:
    """(accepted, what happened). Without a recorder: refused with the reason."""
    h = _handler
    if h is None:
        return False, "not recording (start the session with --record DIR)"
    return h(event, source)
