"""Hostile clients of the phone/Quest server, run as separate processes by tests/test_security_web.py.

    python tests/web_attacker.py drive PORT [TOKEN]       # hello (no/given token) + 2 s of engaged poses
    python tests/web_attacker.py hold PORT N SECONDS [SRC] # N TCP connections that never start TLS
    python tests/web_attacker.py flood PORT TOKEN N        # N engaged poses as fast as the link takes them

Each prints one JSON line with what it saw.
"""

import json
import socket
import ssl
import sys
import time


def _ctx() -> ssl.SSLContext:
    ctx = ssl.create_default_context()
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE
    return ctx


def drive(port: int, token: str) -> dict:
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    seen = []
    sent = 0
    try:
        with connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=5) as ws:
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "arm": "auto", "token": token,
                                "t": time.monotonic() * 1e3}))
            try:
                seen.append(json.loads(ws.recv(timeout=5)))  # welcome, or the refusal
            except TimeoutError:
                pass
            end = time.monotonic() + 2.0
            k = 0
            while time.monotonic() < end:
                ws.send(json.dumps({"v": 1, "type": "pose", "seq": k, "t": time.monotonic() * 1e3,
                                    "tracking": "6dof", "pose": {"p": [0.0, 1.0, -0.002 * k], "q": [0, 0, 0, 1]},
                                    "buttons": {"engage": True}}))
                sent += 1
                k += 1
                try:
                    seen.append(json.loads(ws.recv(timeout=0.02)))
                except TimeoutError:
                    pass
    except (ConnectionClosed, OSError) as exc:
        seen.append({"closed": str(exc)})
    return {"sent": sent, "seen": seen}


def flood(port: int, token: str, n: int) -> dict:
    from websockets.sync.client import connect

    with connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=5) as ws:
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "arm": "right", "token": token,
                            "t": time.monotonic() * 1e3}))
        welcome = json.loads(ws.recv(timeout=5))
        first = time.monotonic()
        for k in range(n):
            ws.send(json.dumps({"v": 1, "type": "pose", "seq": k, "t": time.monotonic() * 1e3, "tracking": "6dof",
                                "pose": {"p": [0.0, 1.0, -0.0005 * k], "q": [0, 0, 0, 1]},
                                "buttons": {"engage": True}}))
        last = time.monotonic()  # (CLOCK_MONOTONIC: the same clock in every process of this machine)
        time.sleep(1.0)  # keep the connection open while the server works through what it got
    return {"welcome": welcome.get("type"), "first_send": first, "last_send": last}


def hold(port: int, n: int, seconds: float, src: str) -> dict:
    socks = []
    failed = 0
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.bind((src, 0))
            s.connect(("127.0.0.1", port))
            s.setblocking(False)
            socks.append(s)
        except OSError:
            failed += 1
            s.close()
    t0 = time.monotonic()
    closed_at = {}
    while time.monotonic() - t0 < seconds and len(closed_at) < len(socks):
        for i, s in enumerate(socks):
            if i in closed_at:
                continue
            try:
                if s.recv(1) == b"":
                    closed_at[i] = time.monotonic() - t0
            except BlockingIOError:
                pass
            except OSError:  # reset by the server
                closed_at[i] = time.monotonic() - t0
        time.sleep(0.01)
    for s in socks:
        s.close()
    times = sorted(closed_at.values())
    return {"opened": len(socks), "failed": failed, "closed_by_server": len(times),
            "open_at_end": len(socks) - len(times), "last_close_s": times[-1] if times else None}


def main() -> int:
    mode, port = sys.argv[1], int(sys.argv[2])
    if mode == "drive":
        out = drive(port, sys.argv[3] if len(sys.argv) > 3 else "")
    elif mode == "flood":
        out = flood(port, sys.argv[3], int(sys.argv[4]))
    elif mode == "hold":
        out = hold(port, int(sys.argv[3]), float(sys.argv[4]), sys.argv[5] if len(sys.argv) > 5 else "127.0.0.1")
    else:
        raise SystemExit(f"unknown mode {mode}")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
