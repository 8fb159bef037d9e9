"""End to end: `telemoma teleop --dry-run` with a phone config serves the page, a phone client drives the
(dry-run) robot's right arm, hostile input does not stop the node, and it exits cleanly."""

import json
import re
import time

import pytest
from websockets.sync.client import connect

from conftest import free_port
from test_phone_server import _ctx


def test_teleop_node_with_a_phone(procs, tmp_path):
    port = free_port()
    cfg = tmp_path / "phone.yaml"
    cfg.write_text(f"""
devices:
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {port}, cert_dir: {tmp_path / "certs"}}}
""")
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", str(cfg), "--dry-run", "--duration", "6")
    deadline = time.monotonic() + 15
    ws = None
    while ws is None:
        try:
            ws = connect(f"wss://127.0.0.1:{port}/ws", ssl=_ctx(), open_timeout=2)
        except OSError:
            if p.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"teleop did not serve the page: {p.stdout.read() if p.stdout else ''}")
            time.sleep(0.2)
    # the token is never logged: the teleop node puts the page URL (with its token) in a 0600 file
    url_file = tmp_path / "certs" / "page-url.txt"
    assert oct(url_file.stat().st_mode & 0o777) == "0o600"
    token = url_file.read_text().split("?token=")[1].split()[0]
    with ws:
        ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "arm": "right", "token": token}))
        assert json.loads(ws.recv(timeout=5))["type"] == "welcome"
        for k in range(50):  # forward 2 mm per message while engaged -> +0.098 m after the anchor frame
            ws.send(json.dumps({"v": 1, "type": "pose", "seq": k, "t": time.monotonic() * 1e3, "tracking": "6dof",
                                "pose": {"p": [0.0, 1.2, -0.002 * k], "q": [0, 0, 0, 1]},
                                "buttons": {"engage": True}}))
            time.sleep(0.02)
        ws.send('{"v": 1, "type": "pose", "seq": 99, "pose": {"p": [NaN, 0, 0]}}')
        assert json.loads(ws.recv(timeout=5))["type"] == "error"
    out, _ = p.communicate(timeout=20)
    assert p.returncode == 0, out
    assert re.search(rf"open https://127.0.0.1:{port}/phone\?token=\.\.\. ", out), out  # loopback by default
    assert token not in out
    assert "invalid message" in out and "disconnected" in out
    xs = re.findall(r"'right': \('\w+', \[([-\d.]+),", out)
    assert xs, out
    assert float(xs[-1]) == pytest.approx(0.4 + 0.098, abs=2e-3)
