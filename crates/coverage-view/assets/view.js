// The live view: draws what the server streams over /ws and sends the
// operator's edits back. No dependencies.
"use strict";

const TRAIL = 60;          // points kept per robot's trail
const HANDLE_PX = 14;      // how close a click must be to a bump's ring
const NEW_BUMP = { width: 0.1, mean: 250 };
const REWEIGHT = 1.25;     // factor per wheel notch

// Everything the page knows; also read by tests (window.coverageView).
const state = {
  info: null, density: null, frame: null, frames: 0, trails: new Map(),
  history: [], connected: false, edits: 0, acks: 0, errors: [], drag: null,
  lastMessage: "", editable: false,
};
window.coverageView = state;

const arena = document.getElementById("arena");
const ctx = arena.getContext("2d");
const heatCanvas = document.createElement("canvas");
const $ = (id) => document.getElementById(id);
let socket = null;

// --- connection -----------------------------------------------------------

function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  // The operator's token comes with the URL the run printed; without it
  // the view is read-only.
  const token = new URLSearchParams(location.search).get("token");
  const query = token ? `?token=${encodeURIComponent(token)}` : "";
  socket = new WebSocket(`${proto}://${location.host}/ws${query}`);
  socket.onopen = () => { state.connected = true; showConn(); };
  socket.onclose = () => { state.connected = false; showConn(); setTimeout(connect, 1000); };
  socket.onmessage = (ev) => receive(JSON.parse(ev.data));
}

function showConn() {
  const c = $("conn");
  c.textContent = state.connected ? (state.info ? state.info.mode : "connected") : "disconnected";
  c.className = state.connected ? "ok" : "bad";
}

function receive(m) {
  switch (m.type) {
    case "hello":
      state.info = m.info;
      state.history = m.history;
      state.editable = !!m.editable;
      if (!state.editable && m.info.mode !== "replay") {
        say("read-only: open the URL the run printed (with its token) to edit");
      }
      $("title").textContent = `coverage swarm · ${m.info.name}`;
      fitCanvas();
      showConn();
      break;
    case "density":
      state.density = m;
      break;
    case "frame":
      onFrame(m);
      break;
    case "ack":
      state.acks += 1;
      say(m.message);
      break;
    case "error":
      state.errors.push(m.message);
      say(m.message);
      break;
  }
  draw();
}

function onFrame(f) {
  if (state.frame && f.tick < state.frame.tick) {
    // A new run (or a replay restarting): forget the trails and charts.
    state.trails.clear();
    state.history = [];
  }
  state.frame = f;
  state.frames += 1;
  for (const r of f.robots) {
    let t = state.trails.get(r.id);
    if (!t) { t = []; state.trails.set(r.id, t); }
    t.push(r.point);
    if (t.length > TRAIL) t.shift();
  }
  const last = state.history[state.history.length - 1];
  if (f.j !== null && (!last || f.time > last[0])) state.history.push([f.time, f.j, f.effort]);
  const versions = f.robots.map((r) => r.density_version);
  const vmin = Math.min(...versions), vmax = Math.max(...versions);
  $("status").textContent =
    `tick ${f.tick}/${f.steps} · t = ${f.time.toFixed(2)} s · J = ${f.j === null ? "–" : f.j.toFixed(4)}` +
    ` · effort = ${f.effort === null ? "–" : f.effort.toFixed(4)} · density v${f.density_version}` +
    ` · ${f.robots.length} robots (computing with v${vmin === vmax ? vmin : vmin + "–" + vmax})`;
}

function say(text) {
  state.lastMessage = text;
  $("message").textContent = text;
}

// --- geometry --------------------------------------------------------------

function fitCanvas() {
  const [x0, x1] = state.info.arena_x, [y0, y1] = state.info.arena_y;
  const width = Math.min(960, window.innerWidth - 380);
  arena.width = Math.max(320, width);
  arena.height = Math.round(arena.width * (y1 - y0) / (x1 - x0));
}

function toPx(p) {
  const [x0, x1] = state.info.arena_x, [y0, y1] = state.info.arena_y;
  return [(p[0] - x0) / (x1 - x0) * arena.width, (y1 - p[1]) / (y1 - y0) * arena.height];
}

function toWorld(px, py) {
  const [x0, x1] = state.info.arena_x, [y0, y1] = state.info.arena_y;
  return [x0 + px / arena.width * (x1 - x0), y1 - py / arena.height * (y1 - y0)];
}

function metresToPx(d) {
  const [x0, x1] = state.info.arena_x;
  return d / (x1 - x0) * arena.width;
}

// --- drawing ---------------------------------------------------------------

// A perceptually ordered dark-to-bright ramp.
const RAMP = [[13, 8, 135], [126, 3, 168], [204, 71, 120], [248, 149, 64], [240, 249, 33]];
function colour(v) {
  const x = v / 255 * (RAMP.length - 1), i = Math.min(Math.floor(x), RAMP.length - 2), f = x - i;
  return RAMP[i].map((c, k) => Math.round(c + f * (RAMP[i + 1][k] - c)));
}

function drawHeat(heat) {
  heatCanvas.width = heat.nx;
  heatCanvas.height = heat.ny;
  const hctx = heatCanvas.getContext("2d");
  const img = hctx.createImageData(heat.nx, heat.ny);
  heat.values.forEach((v, i) => {
    const [r, g, b] = colour(v);
    img.data.set([r, g, b, 255], 4 * i);
  });
  hctx.putImageData(img, 0, 0);
  ctx.imageSmoothingEnabled = true;
  ctx.drawImage(heatCanvas, 0, 0, arena.width, arena.height);
}

function drawFrame(f) {
  drawHeat(f.heat);
  ctx.lineWidth = 1;
  ctx.strokeStyle = "rgba(255,255,255,0.75)";
  for (const cell of f.cells) {
    ctx.beginPath();
    cell.forEach((v, i) => { const [x, y] = toPx(v); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.closePath();
    ctx.stroke();
  }
  drawObstacles();
  for (const r of f.robots) {
    const trail = state.trails.get(r.id) || [];
    ctx.strokeStyle = "rgba(120,220,255,0.8)";
    ctx.beginPath();
    trail.forEach((p, i) => { const [x, y] = toPx(p); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke();
    const [cx, cy] = toPx(r.centroid), [px, py] = toPx(r.point);
    ctx.strokeStyle = "rgba(255,255,255,0.5)";
    ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(cx, cy); ctx.stroke();
    ctx.strokeStyle = "#fff";
    ctx.beginPath(); ctx.moveTo(cx - 4, cy - 4); ctx.lineTo(cx + 4, cy + 4);
    ctx.moveTo(cx - 4, cy + 4); ctx.lineTo(cx + 4, cy - 4); ctx.stroke();
    drawRobot(r);
  }
}

// Obstacles: nothing in them is covered, and no robot enters one.
const OBSTACLE_FILL = "#404040";
function drawObstacles() {
  ctx.fillStyle = OBSTACLE_FILL;
  ctx.strokeStyle = "#bbb";
  for (const poly of state.info.obstacles || []) {
    ctx.beginPath();
    poly.forEach((v, i) => { const [x, y] = toPx(v); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.closePath();
    ctx.fill();
    ctx.stroke();
  }
}

function drawRobot(r) {
  const [x, y] = toPx(r.pose), th = r.pose[2], s = 9;
  ctx.save();
  ctx.translate(x, y);
  ctx.rotate(-th);
  ctx.fillStyle = r.status === 0 ? "#7bd88f" : "#ff6b6b";
  ctx.strokeStyle = "#000";
  ctx.beginPath(); ctx.moveTo(s, 0); ctx.lineTo(-s * 0.7, s * 0.6); ctx.lineTo(-s * 0.7, -s * 0.6);
  ctx.closePath(); ctx.fill(); ctx.stroke();
  ctx.restore();
  ctx.fillStyle = "#fff";
  ctx.font = "11px system-ui";
  ctx.fillText(String(r.id), x + 8, y - 8);
}

function drawHandles() {
  if (!state.density) return;
  state.density.bumps.forEach((b, i) => {
    const moving = state.drag && state.drag.index === i && state.drag.moved;
    const c = moving ? state.drag.to : b.center;
    const [x, y] = toPx(c);
    const r = Math.max(8, metresToPx(Math.sqrt(b.width / 2)));
    ctx.strokeStyle = moving ? "#fff" : "rgba(255,176,0,0.95)";
    ctx.setLineDash(moving ? [4, 4] : []);
    ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(x, y, r, 0, 2 * Math.PI); ctx.stroke();
    ctx.setLineDash([]);
    ctx.lineWidth = 1;
    ctx.fillStyle = "rgba(255,176,0,0.95)";
    ctx.font = "11px system-ui";
    ctx.fillText(`w ${Math.round(b.weight.mean)}`, x + r + 3, y + 4);
  });
}

function drawChart(canvas, title, column) {
  const c = canvas.getContext("2d"), w = canvas.width, h = canvas.height, pad = 28;
  c.clearRect(0, 0, w, h);
  c.fillStyle = "#9aa0a6"; c.font = "12px system-ui";
  c.fillText(title, 8, 14);
  const pts = state.history.filter((p) => p[column] !== null && isFinite(p[column]));
  if (pts.length < 2) return;
  const t0 = pts[0][0], t1 = pts[pts.length - 1][0];
  let lo = Infinity, hi = -Infinity;
  for (const p of pts) { lo = Math.min(lo, p[column]); hi = Math.max(hi, p[column]); }
  if (hi - lo < 1e-12) { hi = lo + 1; }
  c.fillText(hi.toPrecision(3), 8, 28);
  c.fillText(lo.toPrecision(3), 8, h - 6);
  c.fillText(`${t1.toFixed(1)} s`, w - 48, h - 6);
  c.strokeStyle = "#ffb000"; c.beginPath();
  pts.forEach((p, i) => {
    const x = pad + (p[0] - t0) / Math.max(t1 - t0, 1e-9) * (w - pad - 8);
    const y = 20 + (1 - (p[column] - lo) / (hi - lo)) * (h - 40);
    i ? c.lineTo(x, y) : c.moveTo(x, y);
  });
  c.stroke();
}

function draw() {
  if (!state.info) return;
  if (state.frame) drawFrame(state.frame);
  else { ctx.fillStyle = "#000"; ctx.fillRect(0, 0, arena.width, arena.height); drawObstacles(); }
  drawHandles();
  drawChart($("chart-j"), "J(t)", 1);
  drawChart($("chart-effort"), "cumulative effort", 2);
}

// --- operator edits ---------------------------------------------------------

function transition() { return parseFloat($("transition").value); }
$("transition").oninput = () => { $("transition-value").textContent = transition().toFixed(1); };

function sendEdit(bumps, what) {
  if (!socket || socket.readyState !== WebSocket.OPEN || !state.density) return;
  if (!state.editable) {
    const why = state.info && state.info.mode === "replay"
      ? "this view is a replay: it takes no edits"
      : "read-only: open the URL the run printed (with its token) to edit";
    state.errors.push(why);
    say(why);
    return;
  }
  state.edits += 1;
  socket.send(JSON.stringify({ type: "edit", based_on: state.density.version, transition: transition(), bumps }));
  say(`${what}: sent`);
}

function bumpAt(px, py) {
  if (!state.density) return -1;
  let best = -1, bestD = Infinity;
  state.density.bumps.forEach((b, i) => {
    const [x, y] = toPx(b.center);
    const r = Math.max(8, metresToPx(Math.sqrt(b.width / 2)));
    const d = Math.abs(Math.hypot(px - x, py - y) - r);
    const inside = Math.hypot(px - x, py - y) <= r;
    if ((d <= HANDLE_PX || inside) && d < bestD) { best = i; bestD = d; }
  });
  return best;
}

function eventPx(ev) {
  const rect = arena.getBoundingClientRect();
  return [(ev.clientX - rect.left) * arena.width / rect.width, (ev.clientY - rect.top) * arena.height / rect.height];
}

function clampToArena(p) {
  const [x0, x1] = state.info.arena_x, [y0, y1] = state.info.arena_y;
  return [Math.min(Math.max(p[0], x0), x1), Math.min(Math.max(p[1], y0), y1)];
}

function copyBumps() { return state.density.bumps.map((b) => JSON.parse(JSON.stringify(b))); }

arena.addEventListener("mousedown", (ev) => {
  if (!state.info || ev.button !== 0) return;
  const [px, py] = eventPx(ev);
  const i = bumpAt(px, py);
  if (i >= 0 && ev.shiftKey) {
    const bumps = copyBumps(); bumps.splice(i, 1);
    sendEdit(bumps, `removed bump ${i}`);
    return;
  }
  state.drag = { index: i, from: [px, py], to: clampToArena(toWorld(px, py)), moved: false };
});

arena.addEventListener("mousemove", (ev) => {
  if (!state.drag) return;
  const [px, py] = eventPx(ev);
  if (Math.hypot(px - state.drag.from[0], py - state.drag.from[1]) > 4) state.drag.moved = true;
  state.drag.to = clampToArena(toWorld(px, py));
  draw();
});

window.addEventListener("mouseup", () => {
  const d = state.drag;
  state.drag = null;
  if (!d || !state.density) return;
  const bumps = copyBumps();
  if (d.index >= 0 && d.moved) {
    bumps[d.index].center = d.to;
    sendEdit(bumps, `moved bump ${d.index} to (${d.to[0].toFixed(2)}, ${d.to[1].toFixed(2)})`);
  } else if (d.index < 0) {
    bumps.push({ center: d.to, width: NEW_BUMP.width, weight: { mean: NEW_BUMP.mean } });
    sendEdit(bumps, `added a bump at (${d.to[0].toFixed(2)}, ${d.to[1].toFixed(2)})`);
  }
  draw();
});

arena.addEventListener("contextmenu", (ev) => {
  ev.preventDefault();
  const [px, py] = eventPx(ev);
  const i = bumpAt(px, py);
  if (i < 0) return;
  const bumps = copyBumps(); bumps.splice(i, 1);
  sendEdit(bumps, `removed bump ${i}`);
});

let wheelTimer = null, wheelBumps = null;
arena.addEventListener("wheel", (ev) => {
  const [px, py] = eventPx(ev);
  const i = bumpAt(px, py);
  if (i < 0 || !state.density) return;
  ev.preventDefault();
  if (!wheelBumps) wheelBumps = copyBumps();
  const k = ev.deltaY < 0 ? REWEIGHT : 1 / REWEIGHT;
  const w = wheelBumps[i].weight;
  w.mean *= k;
  if (w.amplitude) w.amplitude *= k;
  state.density.bumps[i].weight.mean = w.mean; // shown at once, sent shortly
  draw();
  clearTimeout(wheelTimer);
  wheelTimer = setTimeout(() => {
    sendEdit(wheelBumps, `reweighted bump ${i} to ${Math.round(w.mean)}`);
    wheelBumps = null;
  }, 300);
}, { passive: false });

window.addEventListener("resize", () => { if (state.info) { fitCanvas(); draw(); } });
connect();
