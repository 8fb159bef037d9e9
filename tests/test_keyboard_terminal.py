"""The keyboard on a real pseudo-terminal: cbreak mode while running, restored on stop, on an
uncaught exception and on SIGTERM; key bytes written into the master side drive commands."""

import os
import re
import signal
import subprocess
import sys
import termios
import textwrap
import time
from typing import List

import pytest

from conftest import wait_for
from telemoma.channel.schema import BaseCommand, SafetySignal
from telemoma.devices.base import DeviceError
from telemoma.devices.keyboard import KeyboardDevice


@pytest.fixture
def pty_pair():
    master, slave = os.openpty()
    yield master, slave, os.ttyname(slave)
    for fd in (master, slave):
        try:
            os.close(fd)
        except OSError:
            pass


def lflag(fd: int) -> int:
    return termios.tcgetattr(fd)[3]


def cbreak(fd: int) -> bool:
    lf = lflag(fd)
    return not lf & termios.ICANON and not lf & termios.ECHO and bool(lf & termios.ISIG)


def drain(fd: int) -> bytes:
    import select

    out = b""
    while select.select([fd], [], [], 0.05)[0]:
        try:
            out += os.read(fd, 4096)
        except OSError:
            break
    return out


def test_live_terminal_keys_drive_the_base_and_mode_is_restored(pty_pair) -> None:
    master, slave, path = pty_pair
    before = termios.tcgetattr(slave)
    assert not cbreak(slave)
    samples: List[object] = []
    dev = KeyboardDevice("keys", ["base"], {"tty": path, "rate_hz": 100}, samples.append)
    dev.start()
    try:
        assert cbreak(slave)
        printed = drain(master).decode()
        assert "base.vx+" in printed and "estop" in printed  # the key map is shown at start
        os.write(master, b"w")
        wait_for(lambda: any(isinstance(s, BaseCommand) and s.twist[0] > 0 for s in samples), 3, what="forward")
        # a held key: repeats every 33 ms keep it moving steadily
        written = []
        for _ in range(15):
            os.write(master, b"w")
            written.append(time.monotonic())
            time.sleep(0.033)

        def base():
            return [s for s in samples if isinstance(s, BaseCommand)]

        wait_for(lambda: base()[-1].stamp >= written[-1] and base()[-1].twist[0] > 0, 3, what="still moving")
        # released: stopped once no repeat came within repeat_timeout (0.15 s) after the last one; if this
        # test thread was descheduled between two repeats for longer than that, the last key counts as a
        # new press, held up to initial_delay (0.7 s). Never before repeat_timeout; bounds + two 100 Hz ticks.
        stop = wait_for(lambda: next((s for s in base() if s.stamp > written[-1] and s.twist[0] == 0.0), None), 3,
                        what="the base to stop after the key was released")
        gap = max(b - a for a, b in zip(written, written[1:]))
        hold = 0.15 if gap < 0.15 else 0.7
        assert 0.15 - 0.02 <= stop.stamp - written[-1] <= hold + 0.02 + 0.1, (stop.stamp - written[-1], gap)
        os.write(master, b" ")
        wait_for(lambda: any(isinstance(s, SafetySignal) and s.estop for s in samples), 3, what="e-stop")
    finally:
        dev.stop()
    assert termios.tcgetattr(slave) == before


def test_not_a_terminal_is_a_clear_error() -> None:
    dev = KeyboardDevice("keys", ["base"], {"tty": "/dev/null"}, lambda s: None)
    with pytest.raises(DeviceError, match="/dev/null is not a terminal"):
        dev.start()
    dev2 = KeyboardDevice("keys", ["base"], {"tty": "/nonexistent/tty"}, lambda s: None)
    with pytest.raises(DeviceError, match="cannot open terminal"):
        dev2.start()


CHILD = textwrap.dedent("""
    import sys, time
    from telemoma.devices.keyboard import KeyboardDevice
    dev = KeyboardDevice("keys", ["base"], {"tty": sys.argv[1]}, lambda s: None)
    dev.start()
    print("ready", flush=True)
    if sys.argv[2] == "raise":
        time.sleep(0.3)
        raise RuntimeError("operator code crashed")
    time.sleep(30)
""")


@pytest.mark.parametrize("how", ["raise", "sigterm", "sighup"])
def test_terminal_restored_when_the_process_dies(pty_pair, how: str) -> None:
    master, slave, path = pty_pair
    before = termios.tcgetattr(slave)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-c", CHILD, path, how], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        assert cbreak(slave)
        if how == "sigterm":
            p.send_signal(signal.SIGTERM)
        elif how == "sighup":
            p.send_signal(signal.SIGHUP)
        rc = p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    if how == "raise":
        assert rc == 1 and "operator code crashed" in p.stderr.read()
    else:
        assert rc == -(signal.SIGTERM if how == "sigterm" else signal.SIGHUP)  # the signal still ends it
    assert termios.tcgetattr(slave) == before


def test_teleop_with_the_keyboard_on_a_terminal(pty_pair) -> None:
    """`telemoma teleop` (dry-run robot) with its stdin on a pty: the key map is shown on that terminal,
    keys drive the base, and the terminal is left as it was found."""
    master, slave, path = pty_pair
    before = termios.tcgetattr(slave)
    exe = os.path.join(os.path.dirname(sys.executable), "telemoma")
    p = subprocess.Popen([exe, "teleop", "--robot", "tiago", "--config", "only_keyboard", "--dry-run",
                          "--duration", "2.5"], stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 20
        while not cbreak(slave):
            assert time.monotonic() < deadline and p.poll() is None, "teleop never set cbreak mode"
            time.sleep(0.02)
        shown = drain(master).decode()  # the key map, printed on the terminal the operator types into
        end = time.monotonic() + 1.6
        while time.monotonic() < end:  # hold w: a press, then repeats
            os.write(master, b"w")
            time.sleep(0.033)
        out, _ = p.communicate(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, out
    assert "w  base.vx+" in shown and "space  estop" in shown
    assert re.search(r"base=\[0\.25 +0\. +0\. *\]", out), out  # the dry-run robot's log while w was held
    assert termios.tcgetattr(slave) == before


def test_background_job_is_refused_and_foreground_works() -> None:
    """On its controlling terminal, a teleop started in the background (`&`) would be stopped by
    SIGTTIN; the keyboard says so instead. In the foreground it starts."""
    import pty

    for background in (True, False):
        pid, master = pty.fork()
        if pid == 0:  # child: a session leader with the pty as its controlling terminal
            code = 3
            try:
                if background:
                    grandchild = os.fork()
                    if grandchild:
                        _, st = os.waitpid(grandchild, 0)
                        os._exit(os.WEXITSTATUS(st))
                    os.setpgid(0, 0)  # a new process group that is not the terminal's foreground
                dev = KeyboardDevice("keys", ["base"], {}, lambda s: None)
                try:
                    dev.start()
                    os.write(1, b"\r\nSTARTED\r\n")
                    dev.stop()
                    code = 0
                except DeviceError as exc:
                    os.write(1, f"\r\nREFUSED {exc}\r\n".encode())
                    code = 0
            except Exception as exc:
                os.write(1, f"\r\nFAILED {exc!r}\r\n".encode())
            finally:
                os._exit(code)
        out = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                break
            if not chunk:
                break
            out += chunk
        _, status = os.waitpid(pid, 0)
        os.close(master)
        assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, out
        if background:
            assert b"REFUSED" in out and b"runs in the background" in out, out
        else:
            assert b"STARTED" in out and b"base.vx+" in out, out
