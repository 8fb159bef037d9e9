"""The phone page and the Quest page in Debian's headless Chromium (Selenium, the Debian chromedriver;
selenium-manager never runs), against the real server and a real Channel."""

import math
import time
from typing import Any, Dict

import numpy as np
import pytest

from browser_rig import chromium, needs_chromium
from conftest import free_port, wait_for
from quest_rig import recording_quest
from telemoma.channel.assignment import parse_assignment
from telemoma.channel.consolidate import Channel
from telemoma.devices.phone import PhoneDevice
from telemoma.devices.quest_web import QuestWebDevice
from telemoma.robots import load_profile

pytestmark = needs_chromium


@pytest.fixture(scope="module")
def browser():
    yield from chromium("--disable-gpu", "--ignore-certificate-errors", "--window-size=400,800")


def session(tmp: str, kind: str) -> Dict[str, Any]:
    port = free_port()
    if kind == "phone":
        text = f"""
devices:
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {{port: {port}, cert_dir: {tmp}, silence_ms: 300}}
"""
    else:
        text = f"""
devices:
  quest:
    type: quest_web
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params: {{port: {port}, cert_dir: {tmp}, silence_ms: 300}}
"""
    a = parse_assignment(text)
    ch = Channel(load_profile("tiago"), a, rate_hz=100.0)
    cls = PhoneDevice if kind == "phone" else QuestWebDevice
    (name, spec), = a.devices.items()
    dev = cls(name, list(spec.parts), spec.params, ch.submit)
    dev.start()
    return {"port": port, "channel": ch, "device": dev}


class Follower:
    """Consolidates like the control loop (100 Hz) and sums what the robot would be told."""

    def __init__(self, ch: Channel) -> None:
        self.ch = ch
        self.moved = {"left": np.zeros(6), "right": np.zeros(6)}
        self.max_vx = 0.0
        self.last: Any = None

    def run(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            act = self.ch.consolidate()
            for side in self.moved:
                self.moved[side] += act.arms[side].delta
            self.max_vx = max(self.max_vx, float(act.base[0]))
            self.last = act
            time.sleep(0.01)


ORIENT_JS = """
const [a, b, g] = arguments;
let ev;
if (typeof DeviceOrientationEvent === 'function') {
  ev = new DeviceOrientationEvent('deviceorientation', {alpha: a, beta: b, gamma: g, absolute: false});
} else {
  ev = new Event('deviceorientation'); Object.assign(ev, {alpha: a, beta: b, gamma: g});
}
window.dispatchEvent(ev);
"""


def test_phone_page_streams_orientation_and_the_arm_follows(browser, tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    s = session(str(tmp_path), "phone")
    ch = s["channel"]
    try:
        browser.get(f"https://127.0.0.1:{s['port']}/phone?arm=right&token={s['device'].server.token}")
        browser.find_element(By.ID, "start").click()
        wait_for(lambda: "connected - right arm" in browser.find_element(By.ID, "status").text, 10,
                 what="the page to connect")
        assert "device orientation" in browser.find_element(By.ID, "mode").text  # no WebXR in headless
        browser.execute_script(ORIENT_JS, 0.0, 90.0, 0.0)  # upright, back camera to the north
        f = Follower(ch)
        f.run(0.2)
        engage = browser.find_element(By.ID, "engage")
        ActionChains(browser).click_and_hold(engage).perform()
        f.run(0.25)
        for k in range(1, 21):  # turn left (counter-clockwise seen from above) by 20 degrees
            browser.execute_script(ORIENT_JS, float(k), 90.0, 0.0)
            f.run(0.03)
        f.run(0.25)
        assert f.last.arms["right"].engaged
        ActionChains(browser).release(engage).perform()
        f.run(0.15)
        assert not f.last.arms["right"].engaged
        browser.execute_script(ORIENT_JS, 60.0, 90.0, 0.0)  # turning while released is not followed
        f.run(0.2)
        assert f.moved["right"][:3] == pytest.approx([0, 0, 0], abs=1e-9)
        assert f.moved["right"][3:] == pytest.approx([0, 0, math.radians(20)], abs=0.01)
        # the gripper button toggles the gripper shut
        browser.find_element(By.ID, "gripper").click()
        wait_for(lambda: ch.consolidate().grippers["right"] == 0.0, 3, what="the gripper to close")
        # closing the page disconnects: the arm is disengaged and stays so
        browser.get("about:blank")
        time.sleep(0.5)
        assert not ch.consolidate().arms["right"].engaged
    finally:
        s["device"].stop()


QUEST_JS = """
// Starts a scripted stream of WebXR-shaped frames through the page's own frame handler; window.__done
// becomes the number of messages sent when it is over.
window.__done = 0;
const Q = window.telemomaQuest;
Q.connect();
const ident = {x: 0, y: 0, z: 0, w: 1};
function tf(p, q) { return {transform: {position: {x: p[0], y: p[1], z: p[2]}, orientation: q || ident}}; }
function pad(values, axes) { return {buttons: values.map(v => ({value: v, pressed: v > 0.5})), axes: axes}; }
const spaces = {left: {name: 'left-grip'}, right: {name: 'right-grip'}};
let k = 0;
const N = 60;                       // 60 frames at 50 Hz: 1.2 s
function frame() {
  const u = Math.min(1, Math.max(0, (k - 5) / 50));
  const grip = k >= 3 ? 1 : 0;
  const poses = {'left-grip': tf([-0.2, 1.0, -0.3]), 'right-grip': tf([0.2, 1.0, -0.3 - 0.1 * u])};
  return {
    session: {inputSources: [
      {handedness: 'left', gripSpace: spaces.left, gamepad: pad([0, 0, 0, 0, 0, 0], [0, 0, 0, -1])},
      {handedness: 'right', gripSpace: spaces.right, gamepad: pad([0.2, grip, 0, 0, 0, 0], [0, 0, 0, 0])},
    ]},
    getViewerPose: () => tf([0, 1.6, 0]),
    getPose: (space) => poses[space.name],
  };
}
function waitReady() {
  if (!(Q.state.link && Q.state.link.ready)) { setTimeout(waitReady, 20); return; }
  const timer = setInterval(() => {
    Q.processFrame(performance.now(), frame(), {});
    k++;
    if (k >= N) { clearInterval(timer); window.__done = Q.state.link.sent; }
  }, 20);
}
waitReady();
"""


def test_quest_page_streams_webxr_frames_and_the_robot_follows(browser, tmp_path):
    from selenium.webdriver.common.by import By

    s = session(str(tmp_path), "quest")
    ch = s["channel"]
    try:
        browser.get(f"https://127.0.0.1:{s['port']}/quest?token={s['device'].server.token}")
        wait_for(lambda: "WebXR" in browser.find_element(By.ID, "mode").text, 5, what="the Quest page")
        f = Follower(ch)
        browser.execute_script(QUEST_JS)
        wait_for(lambda: (f.run(0.05), browser.execute_script("return window.__done"))[1], 10,
                 what="the scripted WebXR stream")
        f.run(0.1)
        sent = browser.execute_script("return window.__done")
        assert 55 <= sent <= 60
        assert f.moved["right"][:3] == pytest.approx([0.10, 0.0, 0.0], abs=3e-3)
        assert f.moved["left"][:3] == pytest.approx([0, 0, 0], abs=1e-9)  # left grip not held
        assert f.max_vx == pytest.approx(0.3, abs=1e-6)  # left stick forward (gamepad y = -1)
        assert ch.consolidate().grippers["right"] == pytest.approx(0.8)  # proportional: 1 - trigger
        f.run(0.45)  # the page stopped sending: silence -> disengaged, base stopped
        assert not f.last.arms["right"].engaged and np.all(f.last.base == 0)
    finally:
        s["device"].stop()


def test_quest_page_episode_buttons_start_and_save_an_episode(browser, tmp_path):
    """The Quest page's Rec and Success buttons (clicked outside the VR view, no WebXR frames sent) reach
    a recording session over the authenticated socket: one episode recorded and saved as success."""
    from selenium.webdriver.common.by import By

    with recording_quest(tmp_path, "silence_ms: 300") as (port, dev, rec):
        browser.get(f"https://127.0.0.1:{port}/quest?token={dev.server.token}")
        wait_for(lambda: "WebXR" in browser.find_element(By.ID, "mode").text, 5, what="the Quest page")
        browser.find_element(By.ID, "episode_start").click()  # connects, then sends once the link is up
        wait_for(lambda: rec.recording, 15, what="Rec to start an episode")
        assert "sent: start" in browser.find_element(By.ID, "episode_status").text
        browser.find_element(By.ID, "episode_success").click()
        wait_for(lambda: not rec.recording, 10, what="Success to end it")
        with rec.finished:
            assert rec.finished.wait_for(lambda: len(rec.episodes) == 1, timeout=30)
    assert [m["outcome"] for m in rec.episodes] == ["success"] and dev.episode_presses == 2
