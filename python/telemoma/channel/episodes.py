"""Episode requests from devices (start / success / failure / discard while a session records).

A device that has an episode key or button calls `episode_request(event, source)`; the recorder
(telemoma.record) registers the handler. Devices depend only on this leaf module, never on record/.
"""

from typing import Callable, Optional, Tuple

EVENTS = ("start", "success", "failure", "discard")
Handler = Callable[[str, str], Tuple[bool, str]]
_handler: Optional[Handler] = None


def set_handler(handler: Optional[Handler]) -> None:
    global _handler
    _handler = handler


def episode_request(event: str, source: str) -> Tuple[bool, str]:
    """(accepted, what happened). Without a recorder: refused with the reason."""
    h = _handler
    if h is None:
        return False, "not recording (start the session with --record DIR)"
    return h(event, source)
