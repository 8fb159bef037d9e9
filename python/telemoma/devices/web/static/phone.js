// TeleMoMa phone page: stream this phone's pose and buttons to the teleop node.
// Pose source: WebXR immersive-ar viewer pose (6-DoF) where the browser has it, DeviceOrientation
// (orientation only) otherwise. Frames: y up, -z forward (WebXR "local"); quaternions [x, y, z, w].
"use strict";

(function () {
  const T = window.Telemoma;
  const SEND_HZ = 30;
  const $ = (id) => document.getElementById(id);
  const state = {
    tracking: "lost", p: [0, 0, 0], q: [0, 0, 0, 1],
    engage: false, gripper: false, gripperClick: false, align: false, alignClick: false,
    source: "none", link: null, timer: null,
    episode: { episode_start: false, episode_success: false, episode_failure: false, episode_discard: false },
  };
  // The earth frame of DeviceOrientation (x east, y north, z up) -> y-up, -z = north.
  const EARTH_TO_XR = [-Math.SQRT1_2, 0, 0, Math.SQRT1_2];

  function status(text, ok) {
    const el = $("status");
    el.textContent = text;
    el.className = ok ? "ok" : "bad";
  }

  function screenAngle() {
    const so = window.screen && window.screen.orientation;
    return ((so && so.angle) || window.orientation || 0) * Math.PI / 180;
  }

  // W3C DeviceOrientation: R = Rz(alpha) Rx(beta) Ry(gamma), degrees, device frame x right, y up the
  // screen, z out of the screen (the back camera looks along -z, like a WebXR viewer).
  function quatFromOrientation(alpha, beta, gamma) {
    const d = Math.PI / 180;
    let q = T.qmul(T.axisAngle([0, 0, 1], alpha * d), T.axisAngle([1, 0, 0], beta * d));
    q = T.qmul(q, T.axisAngle([0, 1, 0], gamma * d));
    q = T.qmul(q, T.axisAngle([0, 0, 1], -screenAngle()));
    return T.qmul(EARTH_TO_XR, q);
  }

  function onOrientation(ev) {
    if (ev.alpha === null || ev.beta === null || ev.gamma === null) { return; }
    const q = quatFromOrientation(ev.alpha, ev.beta, ev.gamma);
    if (!T.finite(q)) { state.tracking = "lost"; return; }
    state.q = q;
    state.p = [0, 0, 0];
    state.tracking = "orientation";
  }

  async function startOrientation() {
    const DOE = window.DeviceOrientationEvent;
    if (DOE && typeof DOE.requestPermission === "function") {  // iOS asks the user
      const answer = await DOE.requestPermission();
      if (answer !== "granted") { status("motion sensors not allowed", false); return; }
    }
    window.addEventListener("deviceorientation", onOrientation);
    state.source = "device orientation (rotation only)";
    $("mode").textContent = "pose source: " + state.source;
  }

  async function startXR() {
    const session = await navigator.xr.requestSession("immersive-ar", {
      requiredFeatures: ["local"], optionalFeatures: ["dom-overlay"], domOverlay: { root: document.body },
    });
    const gl = document.createElement("canvas").getContext("webgl", { xrCompatible: true });
    session.updateRenderState({ baseLayer: new XRWebGLLayer(session, gl) });
    const ref = await session.requestReferenceSpace("local");
    state.source = "WebXR (6-DoF)";
    $("mode").textContent = "pose source: " + state.source;
    session.addEventListener("end", () => { state.tracking = "lost"; });
    const onFrame = (time, frame) => {
      session.requestAnimationFrame(onFrame);
      const pose = frame.getViewerPose(ref);
      if (!pose) { state.tracking = "lost"; return; }
      const t = pose.transform;
      const p = [t.position.x, t.position.y, t.position.z];
      const q = [t.orientation.x, t.orientation.y, t.orientation.z, t.orientation.w];
      if (!T.finite(p) || !T.finite(q)) { state.tracking = "lost"; return; }
      state.p = p;
      state.q = q;
      state.tracking = pose.emulatedPosition ? "orientation" : "6dof";
    };
    session.requestAnimationFrame(onFrame);
  }

  function message() {
    const msg = {
      type: "pose", tracking: state.tracking,
      buttons: { engage: state.engage, gripper: state.gripper || state.gripperClick,
                 align: state.align || state.alignClick, ...state.episode },
    };
    if (state.tracking !== "lost") { msg.pose = { p: state.p, q: state.q }; }
    return msg;
  }

  function tick() {
    if (state.link && state.link.send(message())) {
      // a click shorter than one send period still reaches the robot as one press
      state.gripperClick = false;
      state.alignClick = false;
      for (const k of Object.keys(state.episode)) { state.episode[k] = false; }
    }
  }

  async function start() {
    $("start").disabled = true;
    $("arm").disabled = true;
    state.link = new T.Link("phone", $("arm").value, status);
    state.link.connect();
    let xr = false;
    try {
      xr = !!(navigator.xr && await navigator.xr.isSessionSupported("immersive-ar"));
    } catch (e) { xr = false; }
    try {
      if (xr) { await startXR(); } else { await startOrientation(); }
    } catch (e) {
      $("mode").textContent = "WebXR failed (" + e + "), using device orientation";
      await startOrientation();
    }
    state.timer = setInterval(tick, 1000 / SEND_HZ);
  }

  function hold(el, on, off) {
    el.addEventListener("pointerdown", (e) => { e.preventDefault(); el.setPointerCapture(e.pointerId); on(); });
    for (const ev of ["pointerup", "pointercancel", "lostpointercapture"]) {
      el.addEventListener(ev, () => off());
    }
    el.addEventListener("contextmenu", (e) => e.preventDefault());
  }

  hold($("engage"), () => { state.engage = true; $("engage").classList.add("held"); },
       () => { state.engage = false; $("engage").classList.remove("held"); });
  hold($("gripper"), () => { state.gripper = true; state.gripperClick = true; $("gripper").classList.toggle("closed"); },
       () => { state.gripper = false; });
  hold($("align"), () => { state.align = true; state.alignClick = true; }, () => { state.align = false; });
  // episode buttons (while the session records): one click = one press, sent once
  for (const k of Object.keys(state.episode)) {
    $(k).addEventListener("click", () => { state.episode[k] = true; });
  }
  $("start").addEventListener("click", start);
  // A hidden page stops sending; the server disengages the arm after its silence timeout.
  document.addEventListener("visibilitychange", () => { if (document.hidden) { state.engage = false; } });

  if (T.query.get("arm")) { $("arm").value = T.query.get("arm"); }
  window.telemomaPhone = { state, message, quatFromOrientation };
})();
