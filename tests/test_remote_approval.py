"""The robot operator's approval page of `telemoma remote serve` (a child process, dry-run robot):
a second operator's take-over request is listed with its peer address; Approve passes control, Refuse
keeps the first operator; every decision is logged with the page client's address. Over the page's
WebSocket directly, and in Debian's headless Chromium; a missing or wrong token is refused."""

import os
import re
import socket
import subprocess
import urllib.error
import urllib.request

import pytest

from browser_rig import chromium, needs_chromium
from conftest import ROOT, Processes, wait_for
from remote_rig import PageSocket, RobotSide, no_verify, page_url


@pytest.fixture(scope="module")
def side(tmp_path_factory):
    procs = Processes()
    try:
        yield RobotSide(procs, str(tmp_path_factory.mktemp("approval")), dry_run=True)
    finally:
        procs.stop_all()


def peer(side, name: str) -> str:
    """The address the robot side logged for operator `name`."""
    m = wait_for(lambda: re.search(rf"operator {name} connected from (\S+) as", side.text()), 10,
                 what=f"{name}'s connection logged")
    return m.group(1)


def two_operators(side, first: str, second: str):
    a = side.link(first)
    wait_for(lambda: a.role == "controller", 10, what=f"{first} in control")
    b = side.link(second)
    wait_for(lambda: b.role == "waiting" and b.request == "pending", 10, what=f"{second}'s request pending")
    return a, b


def test_the_page_socket_refuses_and_approves_a_take_over(side):
    url = page_url(side)
    a, b = two_operators(side, "alice", "bob")
    page = PageSocket(url)
    try:
        st = page.state(lambda s: s["requests"], "bob's request on the page")
        assert st["controller"]["name"] == "alice" and st["controller"]["peer"] == peer(side, "alice")
        (req,) = st["requests"]
        assert req["name"] == "bob" and req["peer"] == peer(side, "bob") and req["request"] == "pending"
        # nonsense changes nothing
        for bad in ({"type": "approve", "number": True}, {"type": "delete"}, [1, 2], {"type": "refuse", "number": "1"}):
            assert not page.ask(bad)["ok"]
        r = page.ask({"type": "approve", "number": req["number"] + 1000})
        assert not r["ok"] and "not waiting" in r["message"]
        assert a.role == "controller" and b.role == "waiting"
        # refuse: alice keeps control, bob is told
        r = page.ask({"type": "refuse", "number": req["number"]})
        assert r["ok"] and "alice" in r["message"] and "keeps control" in r["message"], r
        wait_for(lambda: b.request == "refused", 5, what="bob told of the refusal")
        assert a.role == "controller" and b.role == "waiting"
        assert b.summary()["request"] == "refused"  # what bob's console shows
        st = page.state(lambda s: not s["requests"], "the request gone from the page")
        assert st["controller"]["name"] == "alice" and st["waiting"][0]["request"] == "refused"
        assert not page.ask({"type": "refuse", "number": req["number"]})["ok"]  # nothing left to refuse
        wait_for(lambda: re.search(r"refuse from approval page 127\.0\.0\.1:\d+: take-over request of bob",
                                   side.text()), 5, what="the refusal logged with the page's address")
        # bob asks again; approve passes control
        b.send_control("take")
        wait_for(lambda: b.request == "pending", 5, what="bob's new request")
        (req,) = page.state(lambda s: s["requests"], "the new request on the page")["requests"]
        r = page.ask({"type": "approve", "number": req["number"]})
        assert r["ok"] and r["message"].startswith("control passed to bob"), r
        wait_for(lambda: b.role == "controller" and a.role == "waiting", 5, what="the approved take-over")
        assert b.request == "" and a.request == ""  # alice released into waiting: she has not asked
        wait_for(lambda: re.search(r"approve from approval page 127\.0\.0\.1:\d+: control passed to bob",
                                   side.text()), 5, what="the approval logged with the page's address")
        assert "take-over (approved): control passes from alice" in side.text()
    finally:
        page.close()
        b.stop()
        a.stop()


def test_the_page_needs_its_token_and_its_own_origin(side):
    from websockets.exceptions import InvalidStatus

    url = page_url(side)
    base = url.split("/?token=")[0]
    assert b"Take-over requests" in urllib.request.urlopen(url, context=no_verify(), timeout=10).read()
    for bad in (base + "/", base + "/?token=wrong", base + "/?token=", base + "/?tok=" + url.split("token=")[1]):
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(bad, context=no_verify(), timeout=10)
        assert e.value.code == 403
    n = side.text().count("approval page: refused")
    with pytest.raises(InvalidStatus):
        PageSocket(base + "/?token=wrong")
    with pytest.raises(InvalidStatus):
        PageSocket(url, origin="https://evil.example")
    wait_for(lambda: side.text().count("approval page: refused 127.0.0.1:") >= n + 2, 5,
             what="the refusals logged with the peer address")
    with pytest.raises(urllib.error.HTTPError) as e:  # nothing but the page and its two assets
        urllib.request.urlopen(base + "/../token", context=no_verify(), timeout=10)
    assert e.value.code in (403, 404)


@pytest.fixture(scope="module")
def browser():
    yield from chromium("--ignore-certificate-errors", "--window-size=900,560", "--force-device-scale-factor=1")


@needs_chromium
def test_approve_and_refuse_by_clicking_in_chromium(side, browser):
    from selenium.common.exceptions import NoSuchElementException, StaleElementReferenceException
    from selenium.webdriver.common.by import By

    url = page_url(side)
    browser.get(url.split("?")[0] + "?token=wrong")
    assert "forbidden" in browser.find_element(By.TAG_NAME, "body").text
    a, b = two_operators(side, "carol", "dave")
    try:
        browser.get(url)

        def row():
            try:
                r = browser.find_element(By.CSS_SELECTOR, "#requests tbody tr")
                return r if r.get_attribute("data-peer") and "dave" in r.text else None
            except (NoSuchElementException, StaleElementReferenceException):
                return None

        r = wait_for(row, 30, what="dave's request listed on the page")
        assert r.get_attribute("data-peer") == peer(side, "dave") and peer(side, "dave") in r.text
        assert "carol" in browser.find_element(By.ID, "controller").text
        art = os.environ.get("TELEMOMA_ARTIFACTS") or side.tmp
        os.makedirs(art, exist_ok=True)
        browser.save_screenshot(os.path.join(art, "remote_approval_page.png"))
        if os.environ.get("TELEMOMA_UPDATE_DOCS"):
            browser.save_screenshot(os.path.join(ROOT, "docs", "remote_approval_page.png"))
        number = r.get_attribute("id").split("-")[1]
        browser.find_element(By.ID, f"refuse-{number}").click()
        wait_for(lambda: b.request == "refused", 30, what="dave told of the refusal")
        assert a.role == "controller" and b.role == "waiting"  # the first operator keeps control
        wait_for(lambda: not browser.find_elements(By.CSS_SELECTOR, "#requests tbody tr"), 10,
                 what="the request gone from the page")
        assert "refused" in browser.find_element(By.ID, "result").text
        b.send_control("take")
        r = wait_for(row, 30, what="dave's new request listed")
        browser.find_element(By.ID, f"approve-{r.get_attribute('id').split('-')[1]}").click()
        wait_for(lambda: b.role == "controller" and a.role == "waiting", 30, what="control passed to dave")
        wait_for(lambda: "dave" in browser.find_element(By.ID, "controller").text, 30, what="the page updated")
        text = side.text()
        assert re.search(r"refuse from approval page 127\.0\.0\.1:\d+: take-over request of dave", text)
        assert re.search(r"approve from approval page 127\.0\.0\.1:\d+: control passed to dave", text)
    finally:
        b.stop()
        a.stop()


def test_where_the_page_listens():
    from telemoma.remote.approval_page import parse_where

    assert parse_where("off") is None
    assert parse_where("0") == ("127.0.0.1", 0)  # loopback by default
    assert parse_where("lo:8766") == ("127.0.0.1", 8766)  # a network interface by name
    for bad in ("nowhere", "127.0.0.1:99999", "127.0.0.1:"):
        with pytest.raises(ValueError, match="--approval-page"):
            parse_where(bad)


def test_a_bad_page_address_stops_remote_serve_with_a_clear_error(procs, tmp_path):
    p = procs.telemoma("remote", "serve", "--robot", "tiago", "--dry-run", "--port", "0", "--token-file",
                       str(tmp_path / "tok"), "--approval-page", "127.0.0.1:http", stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT)
    out = p.communicate(timeout=60)[0]
    assert p.returncode == 1 and "--approval-page 127.0.0.1:http: expected [HOST:]PORT or off" in out, out
    with socket.socket() as taken:  # a page asked for on a port in use: it says so and does not serve
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        p = procs.telemoma("remote", "serve", "--robot", "tiago", "--dry-run", "--port", "0", "--token-file",
                           str(tmp_path / "tok"), "--cert-dir", str(tmp_path / "certs"), "--approval-page",
                           f"127.0.0.1:{port}", stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        out = p.communicate(timeout=60)[0]
    assert p.returncode == 1 and f"cannot serve the approval page on 127.0.0.1:{port}" in out, out
