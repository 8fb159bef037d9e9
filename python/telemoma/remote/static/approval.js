// TeleMoMa robot operator's approval page: the control state over a WebSocket, Approve / Refuse per request.
"use strict";
const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
let ws = null, shownRows = "";

function who(o) { return o ? `${o.name} (${o.peer})` : "nobody"; }
function decide(verb, number) {
  if (ws && ws.readyState === 1) ws.send(JSON.stringify({type: verb, number: number}));
}
function td(tr, text) { const c = document.createElement("td"); c.textContent = text; tr.appendChild(c); return c; }
function button(cell, verb, o) {
  const b = document.createElement("button");
  b.id = `${verb}-${o.number}`; b.className = verb; b.textContent = verb === "approve" ? "Approve" : "Refuse";
  b.addEventListener("click", () => decide(verb, o.number));
  cell.appendChild(b);
}

function onState(s) {
  $("robot").textContent = s.robot;
  $("controller").textContent = s.controller ? who(s.controller) : (s.reserved ? "nobody (kept for the operator whose link dropped)" : "nobody");
  $("estop").classList.toggle("hidden", !s.estop);
  // the rows are rebuilt only when the requests change, so a button never vanishes under the pointer
  const rows = JSON.stringify(s.requests.map((o) => [o.number, o.name, o.peer]));
  const body = $("requests").querySelector("tbody");
  if (rows !== shownRows) {
    shownRows = rows; body.innerHTML = "";
    s.requests.forEach((o) => {
      const tr = document.createElement("tr"); tr.id = `request-${o.number}`; tr.dataset.peer = o.peer;
      td(tr, String(o.number)); td(tr, o.name); td(tr, o.peer); td(tr, "").className = "age";
      const cell = td(tr, ""); button(cell, "approve", o); button(cell, "refuse", o);
      body.appendChild(tr);
    });
  }
  s.requests.forEach((o) => { body.querySelector(`#request-${o.number} .age`).textContent = `${o.waiting_s.toFixed(0)} s`; });
  $("norequest").classList.toggle("hidden", s.requests.length > 0);
  const w = $("waiting"); w.innerHTML = "";
  if (!s.waiting.length) { const li = document.createElement("li"); li.className = "muted"; li.textContent = "nobody"; w.appendChild(li); }
  s.waiting.forEach((o) => {
    const li = document.createElement("li"); li.textContent = who(o) + (o.request === "refused" ? " - request refused" : "");
    w.appendChild(li);
  });
  const ev = $("events"); ev.innerHTML = "";
  s.events.slice().reverse().forEach((e) => { const li = document.createElement("li"); li.textContent = e; ev.appendChild(li); });
}

function connect() {
  ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws?token=${encodeURIComponent(token)}`);
  ws.onopen = () => { $("link").textContent = "connected"; };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "state") onState(m);
    else if (m.type === "result") { $("result").textContent = `${m.verb || ""}: ${m.message}`; $("result").className = m.ok ? "ok" : "bad"; }
  };
  ws.onclose = () => { $("link").textContent = "disconnected: retrying"; setTimeout(connect, 1000); };
}
connect();
