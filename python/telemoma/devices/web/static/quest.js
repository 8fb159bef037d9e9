// TeleMoMa Quest page: a WebXR immersive-vr session streaming the headset and both controllers
// (xr-standard gamepads, or tracked hands) to the teleop node. Space: "local-floor" (y up, -z forward).
"use strict";

(function () {
  const T = window.Telemoma;
  const MAX_HZ = 90;
  const $ = (id) => document.getElementById(id);
  const HAND_JOINTS = { wrist: "wrist", thumb: "thumb-tip", index: "index-finger-tip", middle: "middle-finger-tip" };
  const state = { link: null, session: null, ref: null, lastSent: -1e9, frames: 0 };

  function status(text, ok) {
    const el = $("status");
    el.textContent = text;
    el.className = ok ? "ok" : "bad";
  }

  function poseOf(xrPose) {
    if (!xrPose) { return null; }
    const t = xrPose.transform;
    const p = [t.position.x, t.position.y, t.position.z];
    const q = [t.orientation.x, t.orientation.y, t.orientation.z, t.orientation.w];
    return (T.finite(p) && T.finite(q)) ? { p: p, q: q } : null;
  }

  function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, Number(v) || 0)); }

  function handOf(frame, hand, ref) {
    if (!hand || typeof frame.getJointPose !== "function") { return null; }
    const out = {};
    for (const key of Object.keys(HAND_JOINTS)) {
      const space = hand.get(HAND_JOINTS[key]);
      const pose = space ? poseOf(frame.getJointPose(space, ref)) : null;
      if (!pose) { return null; }
      out[key] = key === "wrist" ? pose : pose.p;
    }
    return out;
  }

  // One XRFrame -> one protocol message (the shape is what WebXR gives; the server maps it).
  function snapshot(frame, ref) {
    const msg = { type: "xr", head: poseOf(frame.getViewerPose(ref)), inputs: {} };
    for (const src of frame.session.inputSources) {
      if (src.handedness !== "left" && src.handedness !== "right") { continue; }
      const input = { pose: src.gripSpace ? poseOf(frame.getPose(src.gripSpace, ref)) : null };
      if (src.gamepad) {
        input.buttons = Array.from(src.gamepad.buttons).slice(0, 16).map((b) => clamp(b.value, 0, 1));
        input.axes = Array.from(src.gamepad.axes).slice(0, 8).map((a) => clamp(a, -1, 1));
      }
      const hand = handOf(frame, src.hand, ref);
      if (hand) { input.hand = hand; }
      msg.inputs[src.handedness] = input;
    }
    return msg;
  }

  function onFrame(time, frame) {
    if (frame.session.requestAnimationFrame) { frame.session.requestAnimationFrame(onFrame); }
    processFrame(time, frame, state.ref);
  }

  function processFrame(time, frame, ref) {
    state.frames++;
    if (time - state.lastSent < 1000 / MAX_HZ - 1) { return false; }
    if (state.link && state.link.send(snapshot(frame, ref))) {
      state.lastSent = time;
      return true;
    }
    return false;
  }

  function connect() {
    if (!state.link) {
      state.link = new T.Link("quest", "auto", status);
      state.link.connect();
    }
  }

  async function enter() {
    connect();
    const session = await navigator.xr.requestSession("immersive-vr", {
      requiredFeatures: ["local-floor"], optionalFeatures: ["hand-tracking"],
    });
    state.session = session;
    const gl = $("gl").getContext("webgl", { xrCompatible: true });
    session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
    state.ref = await session.requestReferenceSpace("local-floor");
    session.addEventListener("end", () => { state.session = null; $("mode").textContent = "VR session ended"; });
    $("mode").textContent = "WebXR: streaming";
    session.requestAnimationFrame(onFrame);
  }

  async function init() {
    let ok = false;
    try { ok = !!(navigator.xr && await navigator.xr.isSessionSupported("immersive-vr")); } catch (e) { ok = false; }
    $("mode").textContent = ok ? "WebXR: ready" : "WebXR immersive-vr is not available in this browser";
    $("enter").disabled = !ok;
  }

  // Episode buttons (outside the VR view, which hides the page): one click = one `episode` message.
  // A click before the link is up waits for it (up to 10 s), so the first click after opening counts.
  function episode(event) {
    connect();
    const until = performance.now() + 10000;
    const trySend = () => {
      if (state.link.send({ type: "episode", event: event })) {
        $("episode_status").textContent = "sent: " + event;
      } else if (performance.now() < until) {
        setTimeout(trySend, 100);
      } else {
        $("episode_status").textContent = "not connected: " + event + " was not sent";
      }
    };
    trySend();
  }
  for (const event of ["start", "success", "failure", "discard"]) {
    $("episode_" + event).addEventListener("click", () => episode(event));
  }
  $("enter").addEventListener("click", () => { enter().catch((e) => { $("mode").textContent = "WebXR: " + e; }); });
  init();
  // Tests and other front ends can feed WebXR-shaped frames through the same path.
  window.telemomaQuest = { state, connect, snapshot, processFrame, episode };
})();
