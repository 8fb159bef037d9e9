// TeleMoMa operator console: state and camera frames over a WebSocket, e-stop by button or space bar.
"use strict";
const key = new URLSearchParams(location.search).get("key") || "";
const $ = (id) => document.getElementById(id);
let ws = null, lastState = null, viewSet = false;
const camImgs = {};

function fmt(v, unit, digits) {
  return (v === null || v === undefined) ? "-" : v.toFixed(digits === undefined ? 1 : digits) + (unit || "");
}
function send(obj) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj)); }
function estop() { send({type: "estop"}); $("estop").classList.add("latched"); }

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws?key=${encodeURIComponent(key)}`);
  ws.binaryType = "arraybuffer";
  ws.onmessage = (ev) => { if (typeof ev.data === "string") onState(JSON.parse(ev.data)); else onFrame(ev.data); };
  ws.onclose = () => { $("link").textContent = "console disconnected: retrying"; setTimeout(connect, 1000); };
}

function onFrame(buf) {
  const dv = new DataView(buf);
  const n = dv.getUint32(4);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 8, n)));
  const blob = new Blob([new Uint8Array(buf, 8 + n)], {type: "image/jpeg"});
  const cam = header.camera;
  let el = camImgs[cam];
  if (!el) {
    const div = document.createElement("div"); div.className = "cam";
    const img = document.createElement("img"); img.id = "cam-" + cam; img.alt = cam;
    const cap = document.createElement("span");
    div.appendChild(img); div.appendChild(cap); $("camlist").appendChild(div);
    $("nocam").classList.add("hidden");
    el = camImgs[cam] = {img, cap, url: null, frames: 0};
  }
  const url = URL.createObjectURL(blob);
  el.img.onload = () => { if (el.url) URL.revokeObjectURL(el.url); el.url = url; el.frames += 1;
                          el.img.dataset.frames = String(el.frames); };
  el.img.src = url;
  const enc = header.enc === "png16" ? "depth 16-bit mm" : `q${header.q}`;
  el.img.dataset.enc = header.enc || "jpeg";
  el.cap.textContent = `${cam} ${header.w}x${header.h} ${enc} age ${fmt(header.age_ms, " ms", 0)}`;
}

function cell(tr, text, cls) { const td = document.createElement("td"); td.textContent = text; if (cls) td.className = cls; tr.appendChild(td); }
function yn(v, badWhenTrue) { return v === undefined ? ["-", ""] : v ? ["yes", badWhenTrue ? "bad" : "yes"] : ["no", "muted"]; }

function onState(s) {
  if (s.type !== "state") return;
  lastState = s;
  $("robot").textContent = s.robot; $("mode").textContent = s.mode;
  if (!viewSet) {
    viewSet = true;
    if (s.view_url) { $("view3d").src = s.view_url; } else { $("view3d").classList.add("hidden"); $("noview").classList.remove("hidden"); }
  }
  const l = s.link;
  if (l) {
    $("link").textContent = `${l.connected ? "connected" : "RECONNECTING"} ${s.url} - ${l.role || "-"} (connects ${l.connects})`;
    $("rtt").textContent = `${fmt(l.action_rtt_ms.last, " ms", 1)} (p50 ${fmt(l.action_rtt_ms.p50, "", 1)}, p99 ${fmt(l.action_rtt_ms.p99, "", 1)})`;
    $("offset").textContent = `${fmt(l.offset_ms, " ms", 2)} (server RTT ${fmt(l.server_rtt_ms, " ms", 1)})`;
    const req = {pending: " - waiting for the robot operator's approval", refused: " - the robot operator refused your take-over request"}[l.request] || "";
    $("controller").textContent = `control: ${s.controller || "nobody"}; you are ${l.role || "-"}${req}` +
      (l.reengage && l.reengage.length ? ` - release and re-engage: ${l.reengage.join(", ")}` : "");
    $("controller").dataset.request = l.request || "";
    const ev = $("events"); ev.innerHTML = "";
    (l.events || []).forEach((e) => { const li = document.createElement("li"); li.textContent = e; ev.appendChild(li); });
  } else {
    $("link").textContent = "local session"; $("controller").textContent = "local session";
  }
  const cams = Object.values(s.cameras || {});
  $("age").textContent = cams.length ? cams.map((c) => fmt(c.age_ms, " ms", 0)).join(", ") : "-";
  $("loop").textContent = fmt(s.loop_hz, " Hz", 1);
  $("basevel").textContent = s.base_velocity ? s.base_velocity.map((v) => v.toFixed(3)).join(", ") : "-";
  const body = $("parts").querySelector("tbody"); body.innerHTML = "";
  Object.entries(s.parts || {}).forEach(([p, d]) => {
    const tr = document.createElement("tr");
    cell(tr, p); cell(tr, d.owner || "-");
    const e = yn(d.robot_engaged !== undefined ? d.robot_engaged : d.engaged); cell(tr, e[0], e[1]);
    const st = yn(d.stale || d.robot_stale, true); cell(tr, st[0], st[1]);
    const c = yn(d.clamped || d.robot_clamped, true); cell(tr, c[0], c[1]);
    cell(tr, d.robot_reengage ? "re-engage" : (d.robot_live === undefined ? "-" : d.robot_live ? "live" : "idle"),
         d.robot_reengage ? "bad" : "");
    body.appendChild(tr);
  });
  const latched = s.estop_here || s.estop_robot;
  $("estop").classList.toggle("latched", !!latched);
  const b = $("banner");
  if (latched) { b.textContent = "EMERGENCY STOP latched" + (s.estop_robot ? " on the robot" : "") + ": reset to move again";
                 b.className = ""; }
  else if (l && !l.connected) { b.textContent = "link to the robot lost: the robot has stopped; reconnecting"; b.className = "warn"; }
  else { b.className = "hidden"; }
  const r = s.recording || {};
  $("rec").textContent = r.available ? (r.state || "ready") : (r.note || "recording: not available");
  $("recreply").textContent = r.last ? `${r.last.event}: ${r.last.ok ? "" : "refused: "}${r.last.message}` : "";
  $("recreply").className = r.last && !r.last.ok ? "bad" : "muted";
  document.querySelectorAll("button.rec").forEach((btn) => { btn.disabled = !r.available; });
}

$("estop").addEventListener("click", estop);
document.addEventListener("keydown", (ev) => { if (ev.code === "Space") { ev.preventDefault(); estop(); } });
// The 3-D view is another origin (viser's own server): keys typed while it has the focus would never
// reach this page. Mouse orbiting needs no keyboard focus, so the page takes the focus back at once
// and the space bar keeps working.
window.addEventListener("blur", () => setTimeout(() => {
  if (document.activeElement === $("view3d")) { $("view3d").blur(); $("estop").focus({preventScroll: true}); }
}, 0));
$("reset").addEventListener("click", () => { if (confirm("Reset the emergency stop?")) send({type: "reset"}); });
$("release").addEventListener("click", () => send({type: "release"}));
$("take").addEventListener("click", () => send({type: "take"}));
document.querySelectorAll("button.rec").forEach((btn) => btn.addEventListener("click", () => send({type: "record", what: btn.dataset.what})));
$("videosel").addEventListener("change", (ev) => {
  const v = ev.target.value;
  Object.keys(camImgs).concat(lastState ? Object.keys(lastState.cameras || {}) : []).forEach((cam) => {
    if (v === "off") { send({type: "video", camera: cam, fps: 0}); return; }
    const m = v.match(/(\d+)x(\d+)@(\d+):(\d+)/);
    send({type: "video", camera: cam, width: +m[1], height: +m[2], fps: +m[3], quality: +m[4], adaptive: true});
  });
});
connect();
