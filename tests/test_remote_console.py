"""The operator console in Debian's headless Chromium (Selenium + the Debian chromedriver), against a
real remote link: `telemoma sim --camera` and `telemoma remote serve` are child processes, the
operator side (devices, channel, RemoteRobot, console) runs in the test process."""

import os
import shutil
import threading
import time

import numpy as np
import pytest

from browser_rig import chromium, needs_chromium
from conftest import ROOT, Processes, free_port, wait_for
from remote_rig import Odometry, PageSocket, RobotSide, page_url, start_sim

pytestmark = needs_chromium
SCRIPT = """
devices:
  script:
    type: scripted
    parts: [base]
    params: {rate_hz: 50, base_twist: [0.15, 0.0, 0.0]}
"""


@pytest.fixture(scope="module")
def browser():
    yield from chromium("--window-size=1500,1000", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                        "--force-device-scale-factor=1")


@pytest.fixture(scope="module")
def operator(ros_node, tmp_path_factory):
    pytest.importorskip("viser")
    from telemoma.channel.assignment import parse_assignment
    from telemoma.remote.console import ConsoleServer, RemoteConsoleSource
    from telemoma.remote.operator_side import RemoteRobot
    from telemoma.robots import load_profile
    from telemoma.teleop import TeleopSession

    procs = Processes()
    tmp = str(tmp_path_factory.mktemp("console"))
    stop = threading.Event()
    try:
        start_sim(procs, camera=True)
        side = RobotSide(procs, tmp, extra=["--depth"])  # the simulator's head depth too
        odom = Odometry()
        link = side.link("console-op", video=[{"camera": "*", "width": 320, "height": 240, "fps": 5}])
        profile = load_profile(link.robot)
        session = TeleopSession(parse_assignment(SCRIPT), profile, RemoteRobot(profile, link), 100.0)
        console = ConsoleServer(RemoteConsoleSource(session, link), f"127.0.0.1:{free_port()}")
        console.start()
        session.start()
        th = threading.Thread(target=session.run, kwargs={"stop": stop}, daemon=True)
        th.start()
        yield {"console": console, "odom": odom, "link": link, "session": session, "tmp": tmp, "side": side}
        stop.set()
        th.join(5)
        session.stop()
        console.stop()
        odom.close()
    finally:
        procs.stop_all()


def _png(driver):
    import cv2

    return cv2.imdecode(np.frombuffer(driver.get_screenshot_as_png(), np.uint8), cv2.IMREAD_COLOR)


def _crop(img, rect):
    x, y, w, h = (int(rect[k]) for k in ("x", "y", "width", "height"))
    return img[y:y + h, x:x + w].astype(np.int16)


def test_console_shows_camera_robot_and_its_estop_stops_the_base(browser, operator):
    from selenium.webdriver.common.by import By

    console, odom = operator["console"], operator["odom"]
    browser.get(console.url)
    wait_for(lambda: browser.find_element(By.ID, "robot").text == "tiago", 20, what="the page to load")
    # a camera frame from the simulator's head camera
    width = wait_for(lambda: browser.execute_script(  # (read in the same call: the next frame may be loading)
        "const i = document.getElementById('cam-head'); return i && +(i.dataset.frames || 0) >= 2 && i.naturalWidth;"),
        30, what="a camera frame in the page")
    assert width == 320
    # the 3-D view draws the robot: the view with the robot differs from the view without it
    frame = browser.find_element(By.ID, "view3d")
    rect = frame.rect
    wait_for(lambda: console.scene.server.get_clients(), 30, what="the 3-D view to connect")
    art = os.environ.get("TELEMOMA_ARTIFACTS") or operator["tmp"]
    os.makedirs(art, exist_ok=True)

    def robot_pixels():
        """Share of the view's pixels that change when the robot is hidden (the software renderer on a
        busy machine takes a while to draw the first frames: retried until the deadline)."""
        browser.save_screenshot(os.path.join(art, "remote_console_view.png"))
        with_robot = _crop(_png(browser), rect)
        for f in console.scene.frames.values():
            f.visible = False
        time.sleep(1.5)
        without = _crop(_png(browser), rect)
        for f in console.scene.frames.values():
            f.visible = True
        time.sleep(1.5)
        return float(np.mean(np.abs(with_robot - without).max(axis=2) > 30))

    changed = wait_for(lambda: robot_pixels() > 0.01, 60, interval=0.5, what="the robot drawn in the 3-D view")
    browser.save_screenshot(os.path.join(art, "remote_console_view.png"))
    changed = robot_pixels()
    print(f"3-D view: {changed * 100:.1f} % of its pixels are the robot")
    assert changed > 0.01, "the robot is not drawn in the 3-D view"
    wait_for(lambda: "connected" in browser.find_element(By.ID, "link").text, 10, what="the link state")
    wait_for(lambda: odom.vx() > 0.1, 20, what="the base to move (scripted 0.15 m/s)")
    browser.save_screenshot(os.path.join(art, "remote_console.png"))
    if os.environ.get("TELEMOMA_UPDATE_DOCS"):
        shutil.copy(os.path.join(art, "remote_console.png"), os.path.join(ROOT, "docs", "remote_console.png"))
    # the e-stop button stops the simulated base, and the latch holds
    t0 = time.monotonic()
    browser.find_element(By.ID, "estop").click()
    # when the page's press reached the console (the browser's own event latency under software WebGL on a
    # busy machine is not the system's)
    t_press = wait_for(lambda: console.estop_at if console.estop_at >= t0 else None, 10,
                       what="the press to reach the console")
    wait_for(lambda: odom.stopped_since(t_press) is not None and time.monotonic() - t_press > 0.8, 5,
             what="the stop")
    stop_s = odom.stopped_since(t_press)
    print(f"console e-stop: click -> console {(t_press - t0) * 1e3:.0f} ms, console -> base at rest at the "
          f"odometry {stop_s * 1e3:.0f} ms")
    assert stop_s <= 0.25 + 0.02  # the goal, plus one odometry period of measurement resolution
    assert operator["session"].channel.estopped
    wait_for(lambda: "EMERGENCY STOP" in browser.find_element(By.ID, "banner").text, 5, what="the latch shown")
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    browser.find_element(By.ID, "robot").click()  # focus on the page, not in the 3-D view
    ActionChains(browser).send_keys(Keys.SPACE).perform()
    wait_for(lambda: console.estops == 2, 10, what="the space bar to press the e-stop")
    # ... and while the focus went into the 3-D view (another origin) with a click
    ActionChains(browser).move_to_element(frame).click().perform()
    wait_for(lambda: browser.execute_script("return document.hasFocus() && document.activeElement.id === 'estop'"),
             5, what="the page to take the keyboard focus back from the 3-D view")
    ActionChains(browser).send_keys(Keys.SPACE).perform()
    wait_for(lambda: console.estops == 3, 10, what="the space bar after a click into the 3-D view")
    time.sleep(0.5)
    assert abs(odom.vx()) < 1e-3
    # recording: this remote console has no recorder, and says so; its buttons are off
    rec = browser.find_element(By.ID, "rec").text
    assert "not recording" in rec and "--remote" in rec, rec
    assert all(not b.is_enabled() for b in browser.find_elements(By.CSS_SELECTOR, "button.rec"))


def page_without_3d_view(browser, url):
    """The console with its 3-D view emptied: these tests do not look at it, and its software-rendered WebGL
    would take the CPU from the page on a busy machine."""
    from selenium.webdriver.common.by import By

    browser.get(url)
    wait_for(lambda: browser.find_element(By.ID, "robot").text == "tiago", 30, what="the page to load")
    browser.execute_script("document.getElementById('view3d').src = 'about:blank';")


DEPTH_PIXELS_JS = """
const i = document.getElementById('cam-head_depth');
if (!i || +(i.dataset.frames || 0) < 2 || !i.complete || !i.naturalWidth) return null;
const c = document.createElement('canvas'); c.width = i.naturalWidth; c.height = i.naturalHeight;
const g = c.getContext('2d'); g.drawImage(i, 0, 0);
const d = g.getImageData(0, 0, c.width, c.height).data, out = [];
for (let y = 0; y < c.height; y += 4) for (let x = 0; x < c.width; x += 4) {
  const k = 4 * (y * c.width + x); out.push(d[k], d[k + 1], d[k + 2]);
}
return {w: c.width, h: c.height, enc: i.dataset.enc, rgb: out};
"""


def test_console_shows_the_depth_stream_decoded_and_false_coloured(browser, operator):
    """The simulator's head depth (16-bit PNG over the link, false-coloured on the operator side): the
    page's depth picture, read back from a canvas, is the robot's depth frame in colour, not a blank."""

    from telemoma.remote.depth import colorize, decode_png16

    page_without_3d_view(browser, operator["console"].url)
    shown = wait_for(lambda: browser.execute_script(DEPTH_PIXELS_JS), 30, what="a decoded depth picture")
    assert shown["enc"] == "png16" and (shown["w"], shown["h"]) == (320, 240)
    rgb = np.array(shown["rgb"], np.int16).reshape(60, 80, 3)
    lit = rgb.max(axis=2) > 40
    print(f"depth view: {lit.mean() * 100:.0f} % of the pixels coloured, channel spread "
          f"{np.ptp(rgb.reshape(-1, 3), axis=0).tolist()}")
    assert lit.mean() > 0.5  # readings everywhere but in gaps: not a black (blank or undecoded) picture
    assert (np.ptp(rgb.reshape(-1, 3), axis=0) > 100).all()  # colours vary: near and far differ
    f = operator["link"].frames["head_depth"]
    mm = decode_png16(f.jpeg)
    assert mm is not None and mm.shape == (240, 320)
    want = colorize(mm)[::4, ::4].astype(np.int16)
    err, blank = np.abs(rgb - want).mean(), np.abs(want).mean()
    print(f"depth view vs the robot's depth frame coloured here: mean error {err:.1f} / 255 (a black picture: "
          f"{blank:.0f})")
    assert err < 20 < blank, (err, blank)  # the same picture, up to the page's JPEG


def test_viser_panel_stays_folded_away_from_the_3d_view(browser, operator):
    """viser's own panel (scene tree, buttons) is minimised to its title bar: it only is when the view
    is wider than viser's phone layout (576 px), where it would be a sheet over the view."""
    from selenium.webdriver.common.by import By

    console = operator["console"]
    browser.get(console.url)
    wait_for(lambda: browser.find_element(By.ID, "view3d").get_attribute("src"), 20, what="the 3-D view's address")
    frame = browser.find_element(By.ID, "view3d")
    assert frame.rect["width"] > 576
    browser.switch_to.frame(frame)
    try:
        wait_for(lambda: "Connected" in browser.execute_script("return document.body.innerText"), 60,
                 what="the 3-D view to connect")
        time.sleep(1.0)  # the panel placement follows the connection
        text = browser.execute_script("return document.body.innerText")
        assert "Scene tree" not in text and "Reset View" not in text, text[:500]  # the panel body is hidden
    finally:
        browser.switch_to.default_content()


def test_console_shows_its_take_over_request_waiting_for_the_robot_operator(browser, operator):
    """Another operator gets control (approved on the robot's approval page); "take control" on this
    console then waits for the robot operator, and the console says so, then that it was refused."""
    from selenium.webdriver.common.by import By

    side, link = operator["side"], operator["link"]
    page_without_3d_view(browser, operator["console"].url)
    shown = browser.find_element(By.ID, "controller")
    wait_for(lambda: "you are controller" in shown.text, 30, what="this console in control")
    other = side.link("other")
    page = PageSocket(page_url(side))
    try:
        (req,) = page.state(lambda s: s["requests"], "the other operator's request")["requests"]
        assert req["name"] == "other" and page.ask({"type": "approve", "number": req["number"]})["ok"]
        wait_for(lambda: link.role == "waiting" and other.role == "controller", 10, what="the hand-over")
        wait_for(lambda: "control: other (" in shown.text and "you are waiting" in shown.text
                 and shown.get_attribute("data-request") == "", 30,
                 what="the console waiting, without a request, with the other operator in control")
        browser.find_element(By.ID, "take").click()
        try:
            wait_for(lambda: link.request == "pending", 30, what="the console's take-over request at the robot")
        except BaseException:
            print("page:", browser.find_element(By.ID, "link").text, "|", shown.text)
            print("server log (tail):\n" + "\n".join(side.text().splitlines()[-40:]))
            raise
        wait_for(lambda: "waiting for the robot operator's approval" in shown.text, 30,
                 what="the console's request pending shown")
        assert shown.get_attribute("data-request") == "pending" and other.role == "controller"
        (req,) = page.state(lambda s: s["requests"], "this console's request on the page")["requests"]
        assert req["name"] == "console-op"
        assert page.ask({"type": "refuse", "number": req["number"]})["ok"]
        wait_for(lambda: "refused your take-over request" in shown.text, 30, what="the refusal on the console")
        assert other.role == "controller" and link.role == "waiting"
    finally:
        page.close()
        other.stop()  # signs off: control is free again


def test_console_refuses_a_websocket_without_its_key(operator):
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    console = operator["console"]
    with pytest.raises(InvalidStatus):
        connect(f"ws://127.0.0.1:{console.port}/ws?key=wrong", open_timeout=5)
    with pytest.raises(InvalidStatus):
        connect(f"ws://127.0.0.1:{console.port}/ws?key={console.key}", open_timeout=5,
                origin="http://evil.example")


def test_local_console_episode_buttons_drive_the_recorder(procs, tmp_path):
    """`telemoma teleop --console --record DIR --wait-start` (dry run): start and success from the
    console's WebSocket make a bag; a refused request (success while idle) says why."""
    import json
    import re

    from websockets.sync.client import connect

    port = free_port()
    out_dir = str(tmp_path / "episodes")
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--console",
                       f"127.0.0.1:{port}", "--duration", "90", "--record", out_dir, "--wait-start")

    def url():
        m = re.search(r"operator console: (http://\S+)", p.stdout.readline())
        return m.group(1) if m else None

    key = wait_for(url, 60, interval=0.0, what="the console URL").split("key=")[1]

    def state_until(ws, pred, what):
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            m = ws.recv(10)
            if isinstance(m, str):
                st = json.loads(m)
                if st.get("type") == "state" and pred(st["recording"]):
                    return st["recording"]
        raise AssertionError(f"no state with {what}")

    with connect(f"ws://127.0.0.1:{port}/ws?key={key}", open_timeout=10) as ws:
        r = state_until(ws, lambda r: r["available"], "the recorder available")
        assert "idle" in r["state"]
        ws.send(json.dumps({"type": "record", "what": "success"}))
        r = state_until(ws, lambda r: r["last"], "the refusal")
        assert r["last"] == {"event": "success", "ok": False, "message": "no episode is recording (start one first)"}
        ws.send(json.dumps({"type": "record", "what": "start"}))
        r = state_until(ws, lambda r: "recording episode" in r["state"], "an episode recording")
        assert r["last"]["ok"] and "started by console" in r["last"]["message"]
        time.sleep(0.5)
        ws.send(json.dumps({"type": "record", "what": "success"}))
        state_until(ws, lambda r: "idle" in r["state"] and "1 episodes finished" in r["state"], "the episode saved")
        ws.send(json.dumps({"type": "record", "what": "pickle"}))
        deadline, err = time.monotonic() + 10, {}
        while err.get("type") != "error" and time.monotonic() < deadline:
            m = ws.recv(10)
            err = json.loads(m) if isinstance(m, str) else err
        assert "unknown episode event 'pickle'" in err.get("message", ""), err
    bags = wait_for(lambda: [f for f in os.listdir(out_dir) if f.endswith(".bag")], 20, what="the saved bag")
    assert len(bags) == 1


def test_local_teleop_serves_the_console_and_its_estop_latches(procs):
    """`telemoma teleop --console` (one node, dry-run robot): the page, its state and its e-stop."""
    import json
    import re
    import urllib.request

    from websockets.sync.client import connect

    port = free_port()
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", "scripted", "--dry-run", "--console",
                       f"127.0.0.1:{port}", "--duration", "60")
    lines = []

    def url():
        line = p.stdout.readline()
        lines.append(line)
        m = re.search(r"operator console: (http://\S+)", line)
        return m.group(1) if m else None

    page = wait_for(url, 60, interval=0.0, what="the console URL")
    html = urllib.request.urlopen(page, timeout=10).read().decode()
    assert "E-STOP" in html and "console.js" in html
    key = page.split("key=")[1]
    with connect(f"ws://127.0.0.1:{port}/ws?key={key}", open_timeout=10) as ws:
        st = json.loads(ws.recv(10))
        assert st["type"] == "state" and st["mode"] == "local" and st["robot"] == "tiago"
        assert st["parts"]["base"]["owner"] == "script" and not st["estop_here"]
        ws.send(json.dumps({"type": "estop"}))
        deadline = time.monotonic() + 10
        while not st.get("estop_here") and time.monotonic() < deadline:
            m = ws.recv(10)
            st = json.loads(m) if isinstance(m, str) else st
        assert st["estop_here"]
    out = []
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and not any("estop=True" in ln for ln in out):
        out.append(p.stdout.readline())
    assert any("estop=True" in ln for ln in out), "".join(lines + out)[-2000:]
