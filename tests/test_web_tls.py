"""The TLS servers (phone/Quest page, `telemoma remote serve`) send no TLS 1.3 session tickets.

Tickets arrive after the handshake, just as a client writes its first request; websockets' sync client
reads in a thread of its own while the caller writes, so OpenSSL's read and write then run on one
connection at once, which OpenSSL does not allow. Seen here: a lost upgrade request (the client waits out
its open timeout) or `[SSL] internal error` on the client's write, about 3 in 1000 connections on a busy
machine with tickets, none in 8000 without. `certs.server_context` therefore sends none; these tests
check that on a real connection, and that the check itself fails for a default server context.
"""

import json
import socket
import ssl
import threading

from telemoma.devices.web.certs import ensure_certificate, server_context


def _client_ctx() -> ssl.SSLContext:
    ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    ctx.check_hostname = False
    ctx.verify_mode = ssl.CERT_NONE  # self-signed
    return ctx


def _ticket_after_first_byte(server_ctx: ssl.SSLContext) -> bool:
    """Connect to a one-shot TLS server that sends one byte; did the client's session get a ticket?"""
    lsock = socket.create_server(("127.0.0.1", 0))
    port = lsock.getsockname()[1]
    errors = []

    def serve() -> None:
        try:
            conn, _ = lsock.accept()
            conn.settimeout(10)
            with server_ctx.wrap_socket(conn, server_side=True) as tls:
                tls.sendall(b"x")
                tls.recv(1)  # wait for the client to finish
        except OSError as exc:  # the test's failure says so below
            errors.append(exc)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=10) as raw:
            with _client_ctx().wrap_socket(raw, server_hostname="localhost") as tls:
                assert tls.version() == "TLSv1.3"
                assert tls.recv(1) == b"x"  # tickets, if any, come before this byte and are read with it
                has = tls.session is not None and tls.session.has_ticket
                tls.sendall(b"y")
        t.join(10)
    finally:
        lsock.close()
    assert not errors, errors
    return has


def test_server_context_sends_no_session_ticket_where_a_default_context_does(tmp_path):
    cert, key = ensure_certificate(str(tmp_path))
    default = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    default.load_cert_chain(cert, key)
    assert _ticket_after_first_byte(default)  # the check can fail: OpenSSL's default sends tickets
    ctx = server_context(cert, key)
    assert ctx.num_tickets == 0 and ctx.minimum_version == ssl.TLSVersion.TLSv1_2
    assert not _ticket_after_first_byte(ctx)


def test_the_phone_page_server_sends_no_session_ticket(tmp_path):
    from websockets.sync.client import connect

    from test_phone_server import client_ms, welcome
    from test_security_web import phone_session

    s = phone_session(str(tmp_path))
    try:
        with connect(f"wss://127.0.0.1:{s['port']}/ws", ssl=_client_ctx(), open_timeout=20) as ws:
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "phone", "token": s["server"].token,
                                "t": client_ms()}))
            welcome(ws)  # the server has written: a ticket, if any, came before its first message
            tls = ws.socket
            assert tls.version() == "TLSv1.3"
            assert not tls.session.has_ticket
    finally:
        s["device"].stop()
