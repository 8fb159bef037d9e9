"""Hostile clients against `telemoma remote serve` (a child process, dry-run robot): refused and
logged with their address, while the legitimate operator's session keeps its rate."""

import json
import ssl
import threading
import time

import pytest

from conftest import Processes, wait_for
from remote_rig import Driver, RobotSide
from telemoma.remote import auth


@pytest.fixture(scope="module")
def side(tmp_path_factory):
    procs = Processes()
    tmp = str(tmp_path_factory.mktemp("hostile"))
    try:
        yield RobotSide(procs, tmp, dry_run=True, extra=["--synthetic-camera", "320x240@10"], stdin=True)
    finally:
        procs.stop_all()


def _ctx():
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE
    return ctx


def _connect(side):
    from websockets.sync.client import connect

    return connect(side.url, ssl=_ctx(), open_timeout=5, max_size=2 ** 20, compression=None)


def hostile_hello(side, hello):
    """Connect, answer the challenge with `hello(nonce)`; returns the server's answer (or the close)."""
    from websockets.exceptions import ConnectionClosed

    try:
        with _connect(side) as ws:
            ch = json.loads(ws.recv(5))
            ws.send(hello(ch["nonce"]))
            try:
                return ws.recv(5)
            except ConnectionClosed as exc:
                return f"closed {exc.rcvd.code if exc.rcvd else None}"
    except ConnectionClosed as exc:
        return f"closed {exc.rcvd.code if exc.rcvd else None}"
    except Exception as exc:  # HTTP refusal before the WebSocket
        return f"refused {exc}"


def authed(side, name):
    """An authenticated raw connection (waiting out the per-address connection rate limit)."""
    from websockets.exceptions import InvalidStatus

    token = auth.read_token(side.token_path)
    deadline = time.monotonic() + 15
    while True:
        try:
            ws = _connect(side)
            break
        except InvalidStatus:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)
    ch = json.loads(ws.recv(5))
    ws.send(json.dumps({"type": "hello", "v": 1, "id": name, "name": name,
                        "mac": auth.response(token, ch["nonce"], name)}))
    welcome = json.loads(ws.recv(5))
    return ws, welcome


def test_hostile_clients_are_refused_and_logged_while_the_operator_keeps_its_rate(side):
    link = side.link("legit")
    d = Driver(link)
    try:
        assert link.role == "controller"
        wait_for(lambda: len(link.rtts) > 100, 15, what="the operator's acks")
        seq0, acks0, t0 = link._seq, len(link.rtts), time.monotonic()
        answers = {}
        wrong = auth.response("x" * 43, "n", "evil")
        answers["no token"] = hostile_hello(side, lambda n: json.dumps({"type": "hello", "v": 1, "id": "evil"}))
        answers["wrong token"] = hostile_hello(side, lambda n: json.dumps(
            {"type": "hello", "v": 1, "id": "evil", "mac": auth.response("wrong-token-000000", n, "evil")}))
        answers["stale mac"] = hostile_hello(side, lambda n: json.dumps(
            {"type": "hello", "v": 1, "id": "evil", "mac": wrong}))
        answers["malformed"] = hostile_hello(side, lambda n: "{not json")
        answers["oversized"] = hostile_hello(side, lambda n: "x" * 100000)
        for k in ("no token", "wrong token", "stale mac", "malformed"):
            assert '"fatal":true' in answers[k].replace(" ", ""), (k, answers[k])
        assert answers["oversized"].startswith("closed"), answers["oversized"]

        # an insider with the token floods: its excess is dropped, then it is disconnected
        ws, welcome = authed(side, "flooder")
        assert welcome["role"] == "waiting"
        flood_closed = threading.Event()

        def flood():
            try:
                for k in range(20000):
                    ws.send(json.dumps({"type": "action", "seq": k, "t": time.monotonic(), "base": [1, 0, 0]}))
            except Exception:
                flood_closed.set()

        th = threading.Thread(target=flood, daemon=True)
        th.start()
        # and a connection flood from the same address
        refusals = [hostile_hello(side, lambda n: "{}") for _ in range(25)]
        th.join(30)
        ws.close()
        assert any("429" in r for r in refusals), refusals[-3:]
        elapsed = time.monotonic() - t0
        d.paused.set()  # the window ends; acks still on their way under the attack's load may arrive
        sent = link._seq - seq0
        time.sleep(2.0)
        acked = len(link.rtts) - acks0
        print(f"legit operator during the attacks: {sent / elapsed:.0f} actions/s sent, {acked / elapsed:.0f} acked/s")
        assert link.connected and link.role == "controller"
        assert sent / elapsed > 40  # the operator loop sends 100/s; a 2-3x slower, busy machine still > 40
        assert acked >= 0.95 * sent - 5, (sent, acked)
        text = side.text()
        for reason in ("no token given", "missing or wrong token", "bad hello: not JSON",
                       "larger than 16384 bytes", "too many connection attempts", "flooding"):
            assert any("refused 127.0.0.1:" in ln and reason in ln for ln in text.splitlines()), reason
        assert "sends faster than 200 messages/s" in text
        assert flood_closed.is_set() or "flooding" in text
    finally:
        d.stop()
        link.stop()


def test_the_remote_server_sends_no_tls_session_ticket(side):
    """A ticket would arrive as the client writes its first message: see tests/test_web_tls.py."""
    with _connect(side) as ws:
        json.loads(ws.recv(5))  # the challenge: the server has written
        assert ws.socket.version() == "TLSv1.3"
        assert not ws.socket.session.has_ticket


def test_replayed_and_late_actions_are_dropped(side):
    ws, welcome = authed(side, "replayer")
    try:
        assert welcome["role"] == "controller"
        # answer pings so the server has a clock offset, then send one fresh action
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            m = json.loads(ws.recv(5))
            if m["type"] == "ping":
                ws.send(json.dumps({"type": "pong", "id": m["id"], "ts": m["ts"], "tc": time.monotonic()}))
                break
        fresh = {"type": "action", "seq": 5, "t": time.monotonic(), "base": [0.1, 0, 0]}
        ws.send(json.dumps(fresh))
        ws.send(json.dumps(fresh))  # the same message again
        ws.send(json.dumps(dict(fresh, seq=6, t=time.monotonic() - 2.0)))  # produced 2 s ago
        ws.send('{"type":"action","seq":7,"t":1,"base":[NaN,0,0]}')  # not JSON numbers
        ws.send(json.dumps(dict(fresh, seq=8, base=[9.0, 0, 0], t=time.monotonic())))  # beyond the sanity bound
        acks, errors = [], []
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline and (len(errors) < 3 or not acks):
            m = json.loads(ws.recv(5))
            if m["type"] == "ack":
                acks.append(m["seq"])
            elif m["type"] == "error":
                errors.append(m["message"])
        assert acks == [5], (acks, errors)
        assert any("replayed" in e for e in errors), errors
        assert any("not JSON" in e or "NaN" in e for e in errors), errors
        assert any("exceeds the sanity bound" in e for e in errors), errors
        wait_for(lambda: "action 6 is" in side.text() and "ms old" in side.text(), 5, what="the late drop logged")
    finally:
        ws.send(json.dumps({"type": "bye"}))  # signed off: control is free for the next test
        ws.close()


def test_the_robot_operator_approves_a_take_over(side):
    a = side.link("first")
    b = side.link("second")
    try:
        wait_for(lambda: a.role == "controller" and b.role == "waiting", 10, what="roles")
        side.command("status")
        wait_for(lambda: "controller: first" in side.text(), 5, what="the status line")
        side.command("approve")
        wait_for(lambda: b.role == "controller" and a.role == "waiting", 10, what="the approved take-over")
        assert "take-over (approved): control passes from first" in side.text()
        a.send_control("take")
        wait_for(lambda: a.request == "pending", 5, what="first's take-over request")
        side.command("refuse")
        wait_for(lambda: a.request == "refused", 5, what="the refusal from the terminal")
        assert b.role == "controller" and a.role == "waiting"
        wait_for(lambda: "refuse from the robot operator's terminal: take-over request of first" in side.text(), 5,
                 what="the refusal logged")
    finally:
        a.stop()
        b.stop()


def test_the_operator_side_runs_without_ros(side, procs, tmp_path):
    """`telemoma teleop --remote` with every ROS module made unimportable still drives the robot."""
    import subprocess
    import sys

    from conftest import free_port

    code = ("import sys\n"
            "for m in ('rospy', 'rosbag', 'rosgraph', 'roslib', 'genpy', 'std_msgs', 'sensor_msgs',"
            " 'geometry_msgs', 'nav_msgs', 'actionlib', 'tf2_ros'):\n"
            "    sys.modules[m] = None\n"
            "from telemoma.cli import main\n"
            f"sys.exit(main(['teleop', '--remote', '{side.url}', '--config', 'scripted', '--token-file',"
            f" '{side.token_path}', '--operator', 'noros', '--console', '127.0.0.1:{free_port()}',"
            " '--duration', '4']))\n")
    r = subprocess.run([sys.executable, "-c", code], env=dict(__import__("os").environ,
                       XDG_CONFIG_HOME=str(tmp_path)), capture_output=True, text=True, timeout=90)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert "operator console: http://127.0.0.1:" in r.stdout
    wait_for(lambda: "operator noros connected" in side.text(), 5, what="the operator logged")
    assert "base=[0.1 0.  0.1]" in side.text(), "the scripted base twist reached the robot side"
