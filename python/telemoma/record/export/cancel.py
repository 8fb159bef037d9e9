"""A termination request (SIGTERM) that the writers check once more before they publish their file.

The signal handler raises SystemExit where the export is, so the writer's cleanup removes its
temporary file; but a handler that happens to run inside a finaliser (h5py closes objects in
`__del__`) has its exception swallowed. The flag makes the last step, the rename, see it anyway.
"""

import threading
from typing import Optional

_requested = threading.Event()
_code: Optional[int] = None


def request(code: int) -> None:
    global _code
    _code = code
    _requested.set()


def check() -> None:
    """SystemExit if termination was asked for (call right before the output appears)."""
    if _requested.is_set():
        raise SystemExit(_code if _code is not None else 143)
