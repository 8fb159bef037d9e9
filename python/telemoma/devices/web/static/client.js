// TeleMoMa teleop page: the WebSocket link to the teleop node (protocol: docs/phone_protocol.md).
"use strict";

window.Telemoma = (function () {
  const query = new URLSearchParams(window.location.search);
  // The token is in the URL the teleop node showed; keep it in memory only, off the address bar.
  const token = query.get("token") || "";
  if (token && window.history && window.history.replaceState) {
    const rest = new URLSearchParams(window.location.search);
    rest.delete("token");
    const q = rest.toString();
    window.history.replaceState(null, "", window.location.pathname + (q ? "?" + q : ""));
  }

  class Link {
    // role: "phone" | "quest"; arm: "left" | "right" | "auto"; onStatus(text, ok)
    constructor(role, arm, onStatus) {
      this.role = role;
      this.arm = arm;
      this.onStatus = onStatus || function () {};
      this.ws = null;
      this.ready = false;
      this.fatal = false;
      this.seq = 0;
      this.sent = 0;
      this.welcome = null;
      this.lastError = "";
    }

    connect() {
      const scheme = window.location.protocol === "https:" ? "wss://" : "ws://";
      const ws = new WebSocket(scheme + window.location.host + "/ws");
      this.ws = ws;
      this.onStatus("connecting...", false);
      ws.onopen = () => {
        // t: this page's clock when sending; the server measures its offset from this and every
        // later message's t, and drops what arrives too late (a backlog never drives the robot)
        ws.send(JSON.stringify({
          v: 1, type: "hello", role: this.role, arm: this.arm, t: Math.max(0, performance.now()),
          token: token, client: navigator.userAgent.slice(0, 80),
        }));
      };
      ws.onmessage = (ev) => {
        let msg;
        try { msg = JSON.parse(ev.data); } catch (e) { return; }
        if (msg.type === "welcome") {
          this.ready = true;
          this.welcome = msg;
          this.onStatus("connected" + (msg.arm ? " - " + msg.arm + " arm" : ""), true);
        } else if (msg.type === "error") {
          this.lastError = msg.message;
          if (msg.fatal) { this.fatal = true; }
          this.onStatus("teleop says: " + msg.message, false);
        }
      };
      ws.onclose = () => {
        this.ready = false;
        if (!this.fatal) {
          this.onStatus("disconnected - retrying", false);
          setTimeout(() => this.connect(), 1000);
        }
      };
    }

    // Send one message; seq and t are added here. Returns false while not connected.
    send(msg) {
      if (!this.ready || this.ws.readyState !== WebSocket.OPEN) { return false; }
      msg.v = 1;
      msg.seq = this.seq++;
      msg.t = Math.max(0, performance.now());  // send time (ms): the server stamps the message with it
      this.ws.send(JSON.stringify(msg));
      this.sent++;
      return true;
    }
  }

  // Quaternions are [x, y, z, w].
  function qmul(a, b) {
    return [
      a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
      a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
      a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
      a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
    ];
  }

  function axisAngle(axis, rad) {
    const s = Math.sin(rad / 2);
    return [axis[0] * s, axis[1] * s, axis[2] * s, Math.cos(rad / 2)];
  }

  function finite(values) {
    return values.every((v) => typeof v === "number" && isFinite(v));
  }

  return { Link, query, qmul, axisAngle, finite };
})();
