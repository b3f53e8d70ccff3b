// The dashboard page: Server-Sent Events from scripts/dashboard.py, drawn on canvases. No libraries.
"use strict";

const WINDOW_S = 10;          // strip charts: the last 10 s of daemon time
const COLORS = { cart: "#1f77b4", pivot: "#ff7f0e", bob: "#d62728", pole: "#495057",
                 run: "#1971c2", paper: "#868e96", grid: "#e9ecef", axis: "#adb5bd" };

const state = {
  info: null,          // daemon Info (backend, mode, dt, U, limits, pole length)
  samples: [],         // recent telemetry samples, oldest first
  latest: null,
  received: 0,
  run: null,
  paper: null,
};

const $ = (id) => document.getElementById(id);
const deg = (rad) => rad * 180 / Math.PI;
const wrapDeg = (d) => { let w = ((d + 180) % 360 + 360) % 360 - 180; return w === -180 ? 180 : w; };
const fmt = (v, digits) => (v === null || v === undefined || !isFinite(v)) ? "—" : v.toFixed(digits);

// ---- events ----

function connect() {
  const es = new EventSource("/events");
  es.addEventListener("open", () => setConnection(true, "live"));
  es.addEventListener("error", () => setConnection(false, "disconnected, retrying…"));
  es.addEventListener("telemetry", (e) => onTelemetry(JSON.parse(e.data)));
  es.addEventListener("daemon", (e) => onDaemon(JSON.parse(e.data)));
  es.addEventListener("run", (e) => { state.run = JSON.parse(e.data); drawCurves(); });
  es.addEventListener("paper", (e) => { state.paper = JSON.parse(e.data); drawCurves(); });
}

function setConnection(on, text) {
  const el = $("connection");
  el.textContent = text;
  el.className = "pill " + (on ? "on" : "off");
}

function onTelemetry(msg) {
  for (const s of msg.samples) {
    const last = state.samples[state.samples.length - 1];
    if (last && s.t < last.t) state.samples = [];  // the daemon restarted
    state.samples.push(s);
  }
  const newest = state.samples[state.samples.length - 1];
  while (state.samples.length && newest.t - state.samples[0].t > WINDOW_S) state.samples.shift();
  state.latest = newest;
  state.received = msg.received;
  showReadouts(newest);
}

function showReadouts(s) {
  $("theta").textContent = fmt(wrapDeg(deg(s.theta)), 1) + "°";
  $("thetadot").textContent = fmt(s.thetadot, 2) + " rad/s";
  $("x").textContent = fmt(s.x, 3) + " m";
  $("xdot").textContent = fmt(s.xdot, 3) + " m/s";
  $("voltage").textContent = fmt(s.u, 2) + " V";
  $("sequence").textContent = String(s.seq);
  for (const name of ["fault_latched", "watchdog_fired", "limit_reached", "clipped_command", "resetting"]) {
    $("flag-" + name).classList.toggle("lit", !!s.flags[name]);
  }
  $("fault-banner").hidden = !s.flags.fault_latched;
  $("lease").textContent = s.flags.lease_held ? "held by a controller" : "free";
  $("stat-received").textContent = String(state.received);
}

function onDaemon(d) {
  if (!d.connected) {
    $("daemon-line").textContent = "daemon not answering: " + (d.error || "");
    return;
  }
  state.info = d.info;
  const i = d.info;
  $("daemon-line").textContent = `pendulum-lli ${i.version} · ${i.backend}, ${i.mode} · Δt ${i.dt} s · ` +
      `U ${i.U} V · watchdog ${i.watchdog_ticks} ticks · lease timeout ${i.lease_timeout_ms} ms`;
  const s = d.stats;
  $("stat-ticks").textContent = String(s.ticks);
  $("stat-overruns").textContent = String(s.overruns);
  $("stat-watchdog_fired").textContent = String(s.watchdog_fired);
  $("stat-max_tick_latency_ns").textContent = (s.max_tick_latency_ns / 1e6).toFixed(3) + " ms";
  $("stat-requests").textContent = `${s.requests} / ${s.errors}`;
  $("stat-leases").textContent = `${s.leases_granted} / ${s.leases_lost}`;
  $("stat-commands_superseded").textContent = String(s.commands_superseded);
}

// ---- drawing ----

function fit(canvas) {
  const w = canvas.clientWidth;
  if (w > 0 && canvas.width !== w) canvas.width = w;
}

function drawScene() {
  const c = $("scene"); fit(c);
  const g = c.getContext("2d");
  const W = c.width, H = c.height;
  g.clearRect(0, 0, W, H);
  const info = state.info || {};
  const track = info.track_limit || Math.max(0.45, (info.soft_limit || 0.4) * 1.1);
  const scale = (W - 40) / (2 * track);       // px per m
  const X = (x) => W / 2 + x * scale;
  const railY = H * 0.48;
  // track, soft limit, task limit (0.36 m)
  g.strokeStyle = COLORS.axis; g.lineWidth = 3;
  g.beginPath(); g.moveTo(X(-track), railY + 16); g.lineTo(X(track), railY + 16); g.stroke();
  g.lineWidth = 1; g.setLineDash([4, 4]);
  g.font = "10px sans-serif";
  for (const [v, color, name, dy] of [[info.soft_limit, "#f08c00", "soft limit", -34], [0.36, "#868e96", "x_max", -46]]) {
    if (!v) continue;
    g.strokeStyle = color; g.fillStyle = color;
    for (const s of [-1, 1]) {
      g.beginPath(); g.moveTo(X(s * v), railY - 30); g.lineTo(X(s * v), railY + 26); g.stroke();
      g.textAlign = s < 0 ? "left" : "right"; g.fillText(name, X(s * v), railY + dy + 0);
    }
  }
  g.textAlign = "left";
  g.setLineDash([]);
  const s = state.latest;
  if (!s) { g.fillStyle = COLORS.axis; g.font = "14px sans-serif"; g.fillText("waiting for telemetry…", 20, 30); return; }
  const cx = X(s.x), cy = railY;
  const L = Math.min((info.pole_length || 0.41) * scale, H * 0.44);
  const bx = cx + L * Math.sin(s.theta), by = cy + L * Math.cos(s.theta);  // θ = 0 hangs down
  g.fillStyle = s.flags.fault_latched ? "#c92a2a" : COLORS.cart;
  g.fillRect(cx - 30, cy - 12, 60, 24);
  g.strokeStyle = COLORS.pole; g.lineWidth = 4;
  g.beginPath(); g.moveTo(cx, cy); g.lineTo(bx, by); g.stroke();
  g.fillStyle = COLORS.pivot; g.beginPath(); g.arc(cx, cy, 6, 0, 2 * Math.PI); g.fill();
  g.fillStyle = COLORS.bob; g.beginPath(); g.arc(bx, by, 11, 0, 2 * Math.PI); g.fill();
  // the voltage as an arrow under the cart
  const u = s.u / ((info.max_voltage || info.U || 12));
  if (Math.abs(u) > 1e-3) {
    g.strokeStyle = "#2f9e44"; g.lineWidth = 3;
    g.beginPath(); g.moveTo(cx, cy + 30); g.lineTo(cx + 50 * u, cy + 30); g.stroke();
    g.beginPath(); g.moveTo(cx + 50 * u, cy + 30); g.lineTo(cx + 50 * u - 8 * Math.sign(u), cy + 25);
    g.lineTo(cx + 50 * u - 8 * Math.sign(u), cy + 35); g.closePath(); g.fillStyle = "#2f9e44"; g.fill();
  }
}

function drawStrip(id, label, unit, value, lo, hi, bands, wraps) {
  const c = $(id); fit(c);
  const g = c.getContext("2d"), W = c.width, H = c.height;
  g.clearRect(0, 0, W, H);
  const left = 64, right = W - 10, top = 6, bottom = H - 6;
  const Y = (v) => bottom - (Math.max(lo, Math.min(hi, v)) - lo) / (hi - lo) * (bottom - top);
  g.fillStyle = "#495057"; g.font = "12px sans-serif";
  g.fillText(label, 4, 18); g.fillStyle = "#868e96"; g.fillText(unit, 4, 34);
  g.font = "10px sans-serif"; g.textAlign = "right";
  g.fillText(String(hi), left - 4, top + 8); g.fillText(String(lo), left - 4, bottom);
  g.textAlign = "left";
  g.strokeStyle = COLORS.grid; g.lineWidth = 1;
  for (const v of [lo, (lo + hi) / 2, hi, ...(bands || [])]) { g.beginPath(); g.moveTo(left, Y(v)); g.lineTo(right, Y(v)); g.stroke(); }
  const n = state.samples.length;
  if (n < 2) return;
  const t1 = state.samples[n - 1].t, t0 = t1 - WINDOW_S;
  const T = (t) => left + (t - t0) / WINDOW_S * (right - left);
  g.strokeStyle = COLORS.run; g.lineWidth = 1.5; g.beginPath();
  let prev = null;
  for (const s of state.samples) {
    const v = value(s);
    if (wraps && prev !== null && Math.abs(v - prev) > (hi - lo) / 2) g.moveTo(T(s.t), Y(v));  // θ wrapping
    else g.lineTo(T(s.t), Y(v));
    prev = v;
  }
  g.stroke();
}

function drawCurve(id, title, paper, run, runLabel) {
  const c = $(id); fit(c);
  const g = c.getContext("2d"), W = c.width, H = c.height;
  g.clearRect(0, 0, W, H);
  const left = 44, right = W - 10, top = 22, bottom = H - 30;
  const lo = -0.6, hi = 1.0;
  let xmax = 20000;
  if (run && run.length) xmax = Math.max(xmax, run[run.length - 1][0] * 1.15);
  const X = (s) => left + Math.min(s, xmax) / xmax * (right - left);
  const Y = (v) => bottom - (Math.max(lo, Math.min(hi, v)) - lo) / (hi - lo) * (bottom - top);
  g.fillStyle = "#3e4c59"; g.font = "bold 12px sans-serif"; g.fillText(title, left, 14);
  g.font = "10px sans-serif"; g.fillStyle = "#868e96";
  g.strokeStyle = COLORS.grid; g.lineWidth = 1;
  for (const v of [-0.5, 0, 0.5, 1.0]) {
    g.beginPath(); g.moveTo(left, Y(v)); g.lineTo(right, Y(v)); g.stroke();
    g.fillText(v.toFixed(1), 14, Y(v) + 3);
  }
  for (let k = 0; k <= 4; k++) {
    const s = xmax * k / 4;
    g.fillText(s >= 1000 ? (s / 1000).toFixed(0) + "k" : s.toFixed(0), X(s) - 8, bottom + 14);
  }
  g.fillText("training steps", right - 70, bottom + 26);
  const line = (pts, color, width, dots) => {
    if (!pts || !pts.length) return;
    g.strokeStyle = color; g.fillStyle = color; g.lineWidth = width; g.beginPath();
    let started = false;
    for (const [s, v] of pts) {
      if (s > xmax) break;
      if (!started) { g.moveTo(X(s), Y(v)); started = true; } else g.lineTo(X(s), Y(v));
    }
    g.stroke();
    if (dots) for (const [s, v] of pts) if (s <= xmax) { g.beginPath(); g.arc(X(s), Y(v), 3, 0, 2 * Math.PI); g.fill(); }
  };
  line(paper, COLORS.paper, 1.5, false);
  line(run, COLORS.run, 2, run && run.length < 60);
  g.font = "11px sans-serif";
  g.fillStyle = COLORS.paper; g.fillText("— " + (state.paper ? state.paper.label : "authors"), left + 6, top + 12);
  g.fillStyle = COLORS.run; g.fillText("— " + runLabel, left + 6, top + 26);
}

function drawCurves() {
  const run = state.run, paper = state.paper;
  const name = run ? run.dir.split("/").filter(Boolean).pop() : "this run";
  drawCurve("curve-learning", "learning: normalised return, 30-episode mean",
            paper && paper.learning, run && run.learning, name);
  drawCurve("curve-inference", "inference: mean normalised return of the greedy episodes (θ0 ±10°)",
            paper && paper.inference, run && run.inference, name);
  if (run) {
    $("run-line").textContent = `${run.dir} · ${run.steps} steps` +
        (run.best !== null ? ` · best score ${run.best.toFixed(3)}` : "");
    $("curve-counts").textContent = `learning: ${run.episodes} episodes · inference: ${run.inference.length} evaluations`;
  }
}

function frame() {
  drawScene();
  const info = state.info || {};
  const vmax = info.max_voltage || info.U || 12;
  drawStrip("chart-theta", "θ", "deg", (s) => wrapDeg(deg(s.theta)), -180, 180, [-90, 90], true);
  drawStrip("chart-x", "x", "m", (s) => s.x, -0.45, 0.45, [-0.36, 0.36]);
  drawStrip("chart-u", "U", "V", (s) => s.u, -vmax, vmax, [0]);
  requestAnimationFrame(frame);
}

connect();
drawCurves();
window.addEventListener("resize", drawCurves);
requestAnimationFrame(frame);
