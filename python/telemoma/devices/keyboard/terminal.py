"""The terminal side of the keyboard device: key names and escape sequences, cbreak mode restored
on every way out, opening the operator's terminal, and "held" keys from terminal auto-repeat.

Terminals send a key once, then after an initial delay repeat it at a steady rate; a key counts as
held while its repeats keep arriving (`KeyTracker`), so a held key gives a steady command and
releasing it stops the motion. Terminals repeat only the last key pressed, so one DoF moves at a time.
"""

import atexit
import os
import signal
import sys
import termios
import threading
import tty
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

from ..base import DeviceError

NAMED_KEYS: Dict[str, bytes] = {
    "space": b" ", "tab": b"\t", "enter": b"\r", "backspace": b"\x7f", "esc": b"\x1b",
    "up": b"\x1b[A", "down": b"\x1b[B", "right": b"\x1b[C", "left": b"\x1b[D",
    "home": b"\x1b[H", "end": b"\x1b[F", "insert": b"\x1b[2~", "delete": b"\x1b[3~",
    "pageup": b"\x1b[5~", "pagedown": b"\x1b[6~",
}
# Other spellings terminals use for the same keys.
_ALIASES: Dict[bytes, str] = {
    b"\x1bOA": "up", b"\x1bOB": "down", b"\x1bOC": "right", b"\x1bOD": "left", b"\x1bOH": "home",
    b"\x1bOF": "end", b"\x1b[1~": "home", b"\x1b[4~": "end", b"\n": "enter", b"\x08": "backspace",
}
_BY_BYTES: Dict[bytes, str] = {v: k for k, v in NAMED_KEYS.items()}
_BY_BYTES.update(_ALIASES)


def decode_keys(data: bytes, pending: bytes = b"") -> Tuple[List[str], bytes]:
    """Split terminal bytes into key names; returns (keys, an incomplete escape sequence to keep)."""
    buf = pending + data
    keys: List[str] = []
    i = 0
    while i < len(buf):
        c = buf[i:i + 1]
        if c == b"\x1b":
            if i + 1 == len(buf):
                keys.append("esc")  # a lone ESC at the end of a read is the Esc key itself
                i += 1
                continue
            if buf[i + 1:i + 2] in (b"[", b"O"):
                j = i + 2
                while j < len(buf) and not 0x40 <= buf[j] <= 0x7E:
                    j += 1
                if j >= len(buf):
                    return keys, buf[i:]  # the rest of the sequence is in the next read
                seq = buf[i:j + 1]
                keys.append(_BY_BYTES.get(seq, "unknown"))
                i = j + 1
                continue
            keys.append("esc")
            i += 1
            continue
        name = _BY_BYTES.get(c)
        if name is None:
            ch = c.decode("latin-1")
            name = ch if ch.isprintable() else "unknown"
        keys.append(name)
        i += 1
    return keys, b""


def key_label(key: str) -> str:
    return key if key in NAMED_KEYS else repr(key)[1:-1]



# ------------------------------------------------------------------------------------ key hold


@dataclass
class _Held:
    first: float
    last: float
    repeating: bool = False


@dataclass
class KeyTracker:
    """Turns press/auto-repeat events into "held" and "moving" states (see the module docstring)."""

    tap: float
    initial_delay: float
    repeat_timeout: float
    keys: Dict[str, _Held] = field(default_factory=dict)

    def _window(self, h: _Held) -> float:
        return self.repeat_timeout if h.repeating else self.initial_delay

    def event(self, key: str, t: float) -> bool:
        """Record one key event at `t`; True if it is a new press (not an auto-repeat)."""
        h = self.keys.get(key)
        if h is not None and 0.0 <= t - h.last <= self._window(h):
            h.repeating = True
            h.last = t
            return False
        # Terminals repeat only the newest key: from now on no other key can count as held.
        self.keys.clear()
        self.keys[key] = _Held(t, t)
        return True

    def held(self, key: str, t: float) -> bool:
        h = self.keys.get(key)
        return h is not None and t - h.last <= self._window(h)

    def moving(self, key: str, t: float) -> bool:
        h = self.keys.get(key)
        if h is None:
            return False
        return t - h.last <= (self.repeat_timeout if h.repeating else self.tap)

    def expire(self, t: float) -> None:
        for k in [k for k, h in self.keys.items() if t - h.last > self._window(h)]:
            del self.keys[k]

    def clear(self) -> None:
        self.keys.clear()


# ------------------------------------------------------------------------------------ terminal


class TerminalMode:
    """cbreak mode on a terminal fd, restored exactly once on restore(), at exit and on signals."""

    SIGNALS = (signal.SIGTERM, signal.SIGHUP)

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.saved: Optional[List[Any]] = None
        self._prev_handlers: Dict[int, Any] = {}
        self._lock = threading.Lock()

    def enter(self) -> None:
        self.saved = termios.tcgetattr(self.fd)
        atexit.register(self.restore)
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._prev_handlers[sig] = signal.signal(sig, self._on_signal)
        tty.setcbreak(self.fd, termios.TCSANOW)  # keeps ISIG: Ctrl-C still stops the session

    def restore(self) -> None:
        with self._lock:
            saved, self.saved = self.saved, None
        if saved is None:
            return
        try:
            termios.tcsetattr(self.fd, termios.TCSANOW, saved)
        except termios.error:
            pass  # the terminal is gone (SSH closed): nothing left to restore
        atexit.unregister(self.restore)
        if threading.current_thread() is threading.main_thread():
            for sig, prev in self._prev_handlers.items():
                if signal.getsignal(sig) == self._on_signal:
                    signal.signal(sig, prev)
            self._prev_handlers.clear()

    def _on_signal(self, signum: int, frame: Any) -> None:
        prev = self._prev_handlers.get(signum, signal.SIG_DFL)
        self.restore()
        if callable(prev):
            prev(signum, frame)
        elif prev == signal.SIG_DFL:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)


def std_fd(stream: Any, default: int) -> int:
    """The fd behind sys.stdin/stderr, or the process's own when they were replaced (e.g. by pytest)."""
    try:
        return int(stream.fileno())
    except (AttributeError, ValueError, OSError):
        return default


def open_terminal(tty_path: Optional[str], who: str) -> Tuple[int, bool]:
    """(fd, opened here) of the terminal the operator types into: `tty_path` or stdin. DeviceError
    when it is not a terminal or teleop runs in its background."""
    if tty_path:
        try:
            fd = os.open(tty_path, os.O_RDWR | os.O_NOCTTY)
        except OSError as exc:
            raise DeviceError(f"{who}: cannot open terminal {tty_path}: {exc}") from exc
        own = True
    else:
        fd, own = std_fd(sys.stdin, 0), False
    try:
        if not os.isatty(fd):
            raise DeviceError(f"{who}: {'stdin' if not tty_path else tty_path} is not a terminal; run teleop in "
                              "a terminal (ssh -t works), under roslaunch give launch_prefix:=\"xterm -e\", or set "
                              "params.tty to one")
        try:
            background = os.tcgetpgrp(fd) != os.getpgrp()
        except OSError:  # not our controlling terminal (a pty given in params.tty): no job control
            background = False
        if background:
            raise DeviceError(f"{who}: teleop runs in the background of its terminal; the keyboard needs it in "
                              "the foreground (no trailing &, or `fg`)")
    except DeviceError:
        if own:
            os.close(fd)
        raise
    return fd, own


def show(fd: int, text: str) -> None:
    """Write on the terminal the operator types into (a terminal fd is normally open read-write)."""
    data = text.encode("utf-8", errors="replace")
    try:
        os.write(fd, data)
    except OSError:
        try:
            os.write(std_fd(sys.stderr, 2), data)
        except OSError:
            pass
