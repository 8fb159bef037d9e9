"""The userspace impairment link (impair.py, netns.py kind "userspace"): settings validation always;
with root, a real TCP echo across three namespaces sees the configured delay and loss. Runs the
userspace link even where the kernel has netem, so CI covers it either way."""

import contextlib
import math
import socket
import subprocess
import sys
import threading

import pytest

from telemoma.remote import netns, offload
from telemoma.remote.impair import Impairment, parse_settings

NO_NETNS = netns.available()


@pytest.mark.parametrize("msg,why", [
    ({"delay_ms": -1}, ">= 0"),
    ({"delay_ms": math.nan}, "finite"),
    ({"loss_pct": math.inf}, "finite"),
    ({"loss_pct": 101}, "<= 100"),
    ({"delay_ms": 20000}, "<= 10000"),
    ({"delay_ms": "50"}, "finite number"),
    ({"delay": 50}, "unknown keys"),
    ({"seed": 1.5}, "integer"),
])
def test_bad_settings_are_refused(msg, why):
    with pytest.raises(ValueError, match=why):
        parse_settings(msg)


def test_settings_parse():
    imp, seed = parse_settings({"delay_ms": 50, "jitter_ms": 5, "loss_pct": 1, "seed": 3})
    assert imp == Impairment(50.0, 5.0, 1.0) and seed == 3


ECHO_CLIENT = r"""
import socket, sys, time
s = socket.create_connection((sys.argv[1], int(sys.argv[2])), timeout=float(sys.argv[4]))
s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
rtts = []
for i in range(int(sys.argv[3])):
    t = time.monotonic()
    s.sendall(b"x" * 3000)  # three packets each way
    n = 0
    while n < 3000:
        n += len(s.recv(65536))
    rtts.append(time.monotonic() - t)
print(min(rtts) * 1e3, sorted(rtts)[len(rtts) // 2] * 1e3)
"""


@pytest.fixture
def link():
    if NO_NETNS:
        pytest.skip(f"network namespaces unavailable here: {NO_NETNS}")
    srv = socket.socket()
    pair = netns.NetnsPair(kind="userspace")
    pair.create()
    try:
        srv.bind((pair.server_addr, 0))
        srv.listen()

        def echo() -> None:
            while True:
                try:
                    c, _ = srv.accept()
                except OSError:
                    return
                c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                # a client that goes away (or a timeout some other code set as the default) ends this
                # connection, not the thread with an unhandled exception pytest reports in a later test
                with c, contextlib.suppress(OSError):
                    while True:
                        d = c.recv(65536)
                        if not d:
                            break
                        c.sendall(d)

        threading.Thread(target=echo, daemon=True).start()
        yield pair, srv.getsockname()[1]
    finally:
        srv.close()
        pair.destroy()


def _echo(pair, port, n=20, timeout=10.0):
    r = subprocess.run(pair.exec_prefix() + [sys.executable, "-c", ECHO_CLIENT, pair.server_addr, str(port), str(n),
                                             str(timeout)], capture_output=True, text=True, timeout=120)
    return r


def test_delay_and_loss_reach_tcp(link):
    pair, port = link
    assert "userspace" in pair.describe()
    assert not any(offload.features(pair.server_dev).values())  # one frame = one wire packet
    r = _echo(pair, port)
    assert r.returncode == 0, r.stderr
    fastest0, _ = map(float, r.stdout.split())
    pair.impair(delay_ms=40)
    r = _echo(pair, port)
    assert r.returncode == 0, r.stderr
    fastest, median = map(float, r.stdout.split())
    print(f"TCP echo round trip: {fastest0:.2f} ms without delay; {fastest:.1f} ms fastest, {median:.1f} ms median "
          f"with 40 ms each way")
    assert fastest >= 80.0  # no round trip can beat twice the delay
    st = pair.stats()
    assert st["lost"] == 0 and st["forwarded"] > 0 and st["send_errors"] == 0

    pair.impair(delay_ms=40, jitter_ms=20, seed=5)  # 20-60 ms each way, order kept
    r = _echo(pair, port)
    assert r.returncode == 0, r.stderr
    fastest, _ = map(float, r.stdout.split())
    assert fastest >= 40.0

    pair.impair(loss_pct=10, seed=7)
    before = pair.stats()
    r = _echo(pair, port, n=40, timeout=60)
    assert r.returncode == 0, r.stderr  # TCP retransmits through the losses
    after = pair.stats()
    seen, lost = after["received"] - before["received"], after["lost"] - before["lost"]
    assert abs(lost - 0.1 * seen) <= 6 * (seen * 0.1 * 0.9) ** 0.5 + 2, (seen, lost)
    assert lost > 0

    pair.impair(loss_pct=100)
    r = _echo(pair, port, n=1, timeout=1.5)
    assert r.returncode != 0 and "timed out" in r.stderr  # nothing crosses


def test_a_bad_control_message_changes_nothing(link):
    pair, _port = link
    pair.impair(delay_ms=5)
    with pytest.raises(ValueError, match="loss_pct must be <= 100"):
        pair._ask({"loss_pct": 200})
    st = pair._ask({"stats": True})
    assert st["delay_ms"] == 5.0 and st["loss_pct"] == 0.0
