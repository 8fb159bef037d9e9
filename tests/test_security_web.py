"""The phone/Quest server is secure by default, attacked from separate processes: loopback bind, a
token created and required (never logged), connection caps applied before TLS, a handshake deadline,
refusals logged once per address, and the odd message type answered instead of crashing."""

import io
import json
import logging
import os
import resource
import socket
import subprocess
import sys
import time
from typing import Any, Dict

import numpy as np
import pytest
from websockets.sync.client import connect

from conftest import free_port, wait_for
from telemoma.channel.assignment import parse_assignment
from telemoma.channel.consolidate import Channel
from telemoma.devices.base import DeviceError
from telemoma.devices.phone import PhoneDevice
from telemoma.devices.web.access import announce
from telemoma.devices.web.certs import local_addresses
from telemoma.devices.web.protocol import ProtocolError, parse_message
from telemoma.robots import load_profile
from test_phone_server import _ctx, client_ms, drain, pose, welcome
from web_attacker import connect_admitted

HERE = os.path.dirname(os.path.abspath(__file__))
ATTACKER = os.path.join(HERE, "web_attacker.py")
PY = sys.executable


def phone_session(tmp: str, params: str = "") -> Dict[str, Any]:
    port = free_port()
    a = parse_assignment(f"""
devices:
  phone:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {port}, cert_dir: {tmp}{params}}}
""")
    ch = Channel(load_profile("tiago"), a, rate_hz=100.0)
    spec = a.devices["phone"]
    dev = PhoneDevice("phone", list(spec.parts), spec.params, ch.submit)
    dev.start()
    return {"port": port, "channel": ch, "device": dev, "server": dev.server}


@pytest.fixture
def default_phone(tmp_path):
    s = phone_session(str(tmp_path))
    yield s
    s["device"].stop()


def attacker(*args: str, timeout: float = 60) -> Dict[str, Any]:
    p = subprocess.run([PY, ATTACKER, *args], capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_default_server_binds_loopback_only(default_phone):
    srv = default_phone["server"]
    assert srv.settings.host == "127.0.0.1"
    others = [a for a in local_addresses() if not a.startswith("127.")]
    if not others:
        pytest.skip("this machine has no non-loopback IPv4 address to try")
    with pytest.raises(OSError):
        socket.create_connection((others[0], default_phone["port"]), timeout=2).close()


def test_default_server_requires_a_token_and_an_attacker_without_it_moves_nothing(default_phone):
    ch = default_phone["channel"]
    assert len(default_phone["server"].token) >= 20
    drain(ch)
    out = attacker("drive", str(default_phone["port"]))  # another process, no token
    moved = drain(ch)["right"]
    errors = [m for m in out["seen"] if m.get("type") == "error"]
    assert errors and errors[0]["fatal"] and "token" in errors[0]["message"], out
    assert not any(m.get("type") == "welcome" for m in out["seen"])
    assert np.allclose(moved, 0.0) and not ch.consolidate().arms["right"].engaged
    assert default_phone["server"].stats["messages"] == 0
    # the same attack with a guessed token fails the same way; with the real one it drives
    assert any(m.get("type") == "error" for m in attacker("drive", str(default_phone["port"]), "x" * 24)["seen"])
    good = attacker("drive", str(default_phone["port"]), default_phone["server"].token)
    assert any(m.get("type") == "welcome" for m in good["seen"]), good


def test_the_token_is_never_logged_and_is_shown_once(tmp_path, caplog):
    with caplog.at_level(logging.DEBUG):
        s = phone_session(str(tmp_path))
        try:
            token = s["server"].token
            with connect(f"wss://127.0.0.1:{s['port']}/ws", ssl=_ctx(), open_timeout=5) as ws:
                ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": token, "t": client_ms()}))
                welcome(ws)
                ws.send(pose(0, [0, 0, 0]))
        finally:
            s["device"].stop()
    # (the test's own client library may log the frames it sends at DEBUG: that is not the server)
    server_side = [r for r in caplog.records if not r.name.startswith("websockets.client")]
    leaked = [f"{r.name}: {r.getMessage()}" for r in server_side if token in r.getMessage()]
    assert server_side and not leaked, leaked
    assert "?token=..." in caplog.text and "page-url.txt" in caplog.text, caplog.text
    url_file = tmp_path / "page-url.txt"
    assert (url_file.stat().st_mode & 0o777) == 0o600 and f"?token={token}" in url_file.read_text()
    term = io.StringIO()
    announce(["https://10.0.0.5:8443/phone"], token, str(tmp_path), "AB:CD")
    announce(["https://10.0.0.5:8443/phone"], token, str(tmp_path), "AB:CD", out=term)
    assert f"https://10.0.0.5:8443/phone?token={token}" in term.getvalue()


def test_token_none_is_explicit_and_warned_at_every_start(tmp_path, caplog):
    for _ in range(2):
        with caplog.at_level(logging.WARNING, logger="telemoma.web"):
            caplog.clear()
            s = phone_session(str(tmp_path), ", token: none")
            try:
                assert s["server"].token == ""
                assert "NO token" in caplog.text
                with connect(f"wss://127.0.0.1:{s['port']}/ws", ssl=_ctx(), open_timeout=5) as ws:
                    ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone"}))
                    welcome(ws)
            finally:
                s["device"].stop()
    for bad in ("short", "has space inside", ""):
        if bad:
            with pytest.raises(DeviceError, match="params.token: a token must be 8-256 printable"):
                phone_session(str(tmp_path), f", token: '{bad}'")


def test_host_names_an_interface_or_address(tmp_path):
    s = phone_session(str(tmp_path), ", host: lo")
    try:
        assert s["server"].settings.host == "127.0.0.1"
    finally:
        s["device"].stop()
    with pytest.raises(DeviceError, match="no IPv4|cannot serve"):
        phone_session(str(tmp_path), ", host: 192.0.2.77")  # not this machine's: a clear error


def test_connection_caps_hold_against_a_flood_from_another_process(tmp_path, caplog):
    """300 TCP connections that never start TLS, from one address: at most 8 are admitted (the rest are
    closed before any TLS work), the admitted ones are closed at the handshake deadline, the refusals
    are logged once, and a phone from another address gets in meanwhile."""
    s = phone_session(str(tmp_path), ", handshake_ms: 800")
    srv = s["server"]
    try:
        with caplog.at_level(logging.WARNING, logger="telemoma.web"):
            flood = subprocess.Popen([PY, ATTACKER, "hold", str(s["port"]), "300", "6", "127.0.0.1"],
                                     stdout=subprocess.PIPE, text=True)
            try:
                wait_for(lambda: srv.admission.refused >= 200, 20, what="the flood to be refused")
                assert srv.admission.open_by_address.get("127.0.0.1", 0) <= 8
                # a phone from another address (127.0.0.2 is loopback too) is welcomed during the flood
                sock = socket.socket()
                sock.bind(("127.0.0.2", 0))
                sock.settimeout(5)
                sock.connect(("127.0.0.1", s["port"]))
                t0 = time.monotonic()
                with connect(f"wss://127.0.0.1:{s['port']}/ws", sock=sock, ssl=_ctx(), open_timeout=5) as ws:
                    ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": srv.token,
                                        "t": client_ms()}))
                    welcome(ws)
                assert time.monotonic() - t0 < 3.0
            finally:
                out, _ = flood.communicate(timeout=60)
        res = json.loads(out.strip().splitlines()[-1])
        assert res["opened"] >= 250 and res["closed_by_server"] == res["opened"], res  # none left hanging
        assert res["last_close_s"] < 0.8 + 3.0, res  # the deadline (+ a loaded machine's margin)
        lines = [r for r in caplog.records if "refusing connections from 127.0.0.1" in r.getMessage()]
        assert len(lines) == 1, [r.getMessage() for r in lines]
        wait_for(lambda: srv.admission.open_total == 0, 5, what="every slot to be given back")
    finally:
        s["device"].stop()


def test_total_cap_and_out_of_file_descriptors_in_a_teleop_process(tmp_path):
    """A teleop node limited to 64 file descriptors with caps above that: 400 connections from many
    addresses neither make it log a traceback per attempt nor keep it from serving afterwards."""
    port = free_port()
    cfg = tmp_path / "phone.yaml"
    cfg.write_text(f"""
devices:
  phone:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {port}, cert_dir: {tmp_path / "c"}, max_connections: 5000,
              max_connections_per_address: 5000, handshake_ms: 1500}}
""")

    def low_fds() -> None:
        resource.setrlimit(resource.RLIMIT_NOFILE, (64, 64))

    node = subprocess.Popen([os.path.join(os.path.dirname(PY), "telemoma"), "teleop", "--robot", "tiago",
                             "--config", str(cfg), "--dry-run", "--duration", "25"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, preexec_fn=low_fds)
    try:
        url_file = tmp_path / "c" / "page-url.txt"
        wait_for(url_file.exists, 20, what="the teleop node to serve")
        token = url_file.read_text().split("?token=")[1].split()[0]
        res = [attacker("hold", str(port), "100", "2", f"127.0.0.{10 + i}") for i in range(4)]
        assert sum(r["opened"] for r in res) > 0
        deadline = time.monotonic() + 10
        while True:  # the node serves again once the flood is gone
            try:
                with connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=3) as ws:
                    ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": token, "t": client_ms()}))
                    welcome(ws)
                    break
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
    finally:
        node.send_signal(2)
        out, _ = node.communicate(timeout=30)
    assert out.count("Traceback") == 0, out[-3000:]
    assert out.count("refusing connections") <= 8, out[-3000:]  # once per address (and reason)


def test_a_list_as_message_type_is_a_protocol_error_not_a_crash(default_phone):
    for text in ('{"v":1,"type":[1]}', '{"v":1,"type":{"a":1}}', '{"v":true,"type":"pose"}', '{"v":[1]}'):
        with pytest.raises(ProtocolError):
            parse_message(text)
    srv = default_phone["server"]
    with connect_admitted(f"wss://127.0.0.1:{default_phone['port']}/ws", ssl=_ctx(), open_timeout=5) as ws:
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": srv.token, "t": client_ms()}))
        welcome(ws)
        for _ in range(3):
            ws.send('{"v":1,"type":[1]}')
            msg = json.loads(ws.recv(timeout=5))
            assert msg["type"] == "error" and "unknown message type [1]" in msg["message"]
        ws.send(pose(1, [0, 0, 0]))  # the connection is still open and served
        wait_for(lambda: srv.stats["messages"] >= 1, 5, what="the good message")


def test_bundled_configs_are_secure_by_default_and_host_can_be_overridden():
    from telemoma.channel.assignment import load_assignment
    from telemoma.devices.web.endpoint import override_host

    for name in ("only_phone", "only_quest_web"):
        a = load_assignment(name)
        for spec in a.devices.values():
            assert spec.params.get("host", "127.0.0.1") == "127.0.0.1", name
            assert spec.params.get("token", "") != "none", name
        b = override_host(a, "wlan0")
        assert all(s.params["host"] == "wlan0" for s in b.devices.values())
        assert all(s.params.get("host", "127.0.0.1") == "127.0.0.1" for s in a.devices.values())  # a copy


def test_wrong_token_attempts_are_logged_once_per_address_per_minute(default_phone, caplog):
    port = default_phone["port"]
    with caplog.at_level(logging.WARNING, logger="telemoma.web"):
        for k in range(20):
            # generous client timeouts: twenty TLS handshakes in a row on a loaded machine
            with connect_admitted(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=30) as ws:
                ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": f"guess-{k:04d}-xxxx"}))
                assert json.loads(ws.recv(timeout=30))["fatal"]
    lines = [r for r in caplog.records if "refused WebSocket client" in r.getMessage()]
    assert len(lines) == 1 and default_phone["server"].stats["rejected"] == 20
