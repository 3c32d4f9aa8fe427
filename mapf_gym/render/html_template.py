"""The page of the HTML replay (markup, style and script), kept as a Python string constant.

``save_html`` substitutes ``__TITLE__`` (HTML-escaped) and ``__DATA__`` (JSON with ``<``
escaped). The script decodes the embedded data (base64, optionally zlib-deflated, values
delta-coded along time), draws on a ``<canvas>`` and mirrors its state in ``data-*``
attributes of ``<body>`` (``data-status``, ``data-frame``, ``data-frames``, ``data-time``,
``data-playing``, ``data-robots-drawn``, ``data-finished``, ``data-scale`` (pixels per
metre), ``data-canvas-left``/``-top`` (page pixels); with ``#probe`` in the URL also
``data-robot-pixels`` and ``data-robots-visible`` sampled from the canvas) so that headless
browsers can check it. URL hash options: ``#paused``, ``#play``, ``#frame=K``, ``#t=S``,
``#speed=X``, ``#probe`` (combine with ``&``).
"""

from __future__ import annotations

PAGE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{margin:0;font:14px system-ui,sans-serif;background:#1d2026;color:#e8e8e8}
#bar{display:flex;gap:10px;align-items:center;padding:6px 10px;flex-wrap:wrap}
#slider{flex:1;min-width:180px}
#view{display:block;margin:0 10px}
#time,#info{font-family:ui-monospace,monospace;white-space:pre}
#info{padding:4px 10px;min-height:1.3em}
h1{font-size:15px;margin:0;font-weight:600}
button,select{font:inherit}
</style></head>
<body data-status="loading">
<div id="bar"><h1 id="title">__TITLE__</h1>
<button id="play" type="button" title="play / pause (space)">Play</button>
<input id="slider" type="range" min="0" max="0" value="0" step="1" aria-label="time">
<label>speed <select id="speed"></select></label><span id="time">loading</span></div>
<canvas id="view" width="16" height="16"></canvas>
<div id="info"></div>
<script type="application/json" id="replay-data">__DATA__</script>
<script>
(function () {
"use strict";
const body = document.body, $ = (id) => document.getElementById(id);
const canvas = $("view"), ctx = canvas.getContext("2d");
const playBtn = $("play"), slider = $("slider"), speedSel = $("speed");
const SPEEDS = [0.25, 0.5, 1, 2, 4, 8, 16, 32, 64];
let D, F, N, T, pos, ang, fin, q, scale = 1, radiusPx = 2, bg = null;
let frame = -1, simT = 0, playing = false, speed = 1, last = 0, timer = null, probe = false;
let hover = -1;

function fail(msg) {
  body.setAttribute("data-status", "error");
  body.setAttribute("data-error", String(msg));
  $("info").textContent = "Error: " + msg;
}
function b64(s) {
  const bin = atob(s), out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}
async function blob(s) {
  const raw = b64(s);
  if (!D.compressed) return raw;
  if (typeof DecompressionStream === "undefined")
    throw new Error("this browser lacks DecompressionStream; export with compress=False");
  const st = new Blob([raw]).stream().pipeThrough(new DecompressionStream("deflate"));
  return new Uint8Array(await new Response(st).arrayBuffer());
}
function undelta(a, len) {  // prefix sums of each row of length len (typed arrays wrap)
  for (let s = 0; s < a.length; s += len)
    for (let k = s + 1; k < s + len; k++) a[k] = a[k] + a[k - 1];
  return a;
}
function copyBuf(u8) { return u8.buffer.slice(u8.byteOffset, u8.byteOffset + u8.byteLength); }

function layout() {
  const wm = D.width * D.cellSize, hm = D.height * D.cellSize;
  const aw = Math.max(160, window.innerWidth - 20);
  const ah = Math.max(120, window.innerHeight - $("bar").offsetHeight - 40);
  scale = Math.max(1, Math.min(48, aw / wm, ah / hm));
  canvas.width = Math.max(1, Math.round(wm * scale));
  canvas.height = Math.max(1, Math.round(hm * scale));
  radiusPx = Math.max(D.radius * scale, 2.5);
  bg = document.createElement("canvas");
  bg.width = canvas.width; bg.height = canvas.height;
  const g = bg.getContext("2d"), c = D.cellSize * scale, free = D.freeMask;
  g.fillStyle = D.style.free; g.fillRect(0, 0, bg.width, bg.height);
  if (c >= 6) {
    g.fillStyle = D.style.grid;
    for (let x = 0; x < D.width; x++) g.fillRect(Math.round(x * c), 0, 1, bg.height);
    for (let y = 0; y < D.height; y++) g.fillRect(0, Math.round(y * c), bg.width, 1);
  }
  g.fillStyle = D.style.blocked;
  for (let y = 0; y < D.height; y++) for (let x = 0; x < D.width; x++) {
    if (free[y * D.width + x]) continue;
    const x0 = Math.round(x * c), y0 = Math.round(y * c);
    g.fillRect(x0, y0, Math.round((x + 1) * c) - x0, Math.round((y + 1) * c) - y0);
  }
  if (D.goals) {
    const h = Math.max(2, 0.32 * c);
    g.lineWidth = Math.max(1, c / 16);
    for (let i = 0; i < N; i++) {
      g.strokeStyle = D.goalColors[i];
      const gx = (D.goals[2 * i] + 0.5) * c, gy = (D.goals[2 * i + 1] + 0.5) * c;
      g.strokeRect(gx - h, gy - h, 2 * h, 2 * h);
    }
  }
  frame = -1;
  const box = canvas.getBoundingClientRect();
  body.setAttribute("data-scale", String(scale));
  body.setAttribute("data-canvas-left", String(box.left + window.scrollX));
  body.setAttribute("data-canvas-top", String(box.top + window.scrollY));
}

function frameAt(t) {  // last frame with times[f] <= t
  let lo = 0, hi = F - 1;
  while (lo < hi) { const m = (lo + hi + 1) >> 1; if (T[m] <= t + 1e-9) lo = m; else hi = m - 1; }
  return lo;
}
function pose(i, f) {
  const x = pos[2 * i * F + f] * q, y = pos[(2 * i + 1) * F + f] * q;
  return [x, y, ang[i * F + f] * (Math.PI / 128), fin ? fin[i * F + f] !== 0 : false];
}

function draw(f) {
  ctx.drawImage(bg, 0, 0);
  const r = radiusPx, W = canvas.width, H = canvas.height, TAU = 2 * Math.PI;
  const head = new Path2D(), headFin = new Path2D();
  let drawn = 0, done = 0;
  ctx.lineWidth = Math.max(1, r / 6);
  for (let i = 0; i < N; i++) {
    const [xm, ym, a, isFin] = pose(i, f);
    if (isFin) done++;
    const x = xm * scale, y = ym * scale;
    if (x < -r || y < -r || x > W + r || y > H + r) continue;
    drawn++;
    ctx.beginPath(); ctx.arc(x, y, r, 0, TAU);
    ctx.fillStyle = isFin ? D.finColors[i] : D.colors[i]; ctx.fill();
    if (r >= 4) { ctx.strokeStyle = isFin ? D.finOutlines[i] : D.outlines[i]; ctx.stroke(); }
    const p = isFin ? headFin : head;
    p.moveTo(x, y); p.lineTo(x + r * Math.cos(a), y + r * Math.sin(a));
  }
  ctx.lineWidth = Math.max(1, r / 5);
  ctx.strokeStyle = D.style.heading; ctx.stroke(head);
  ctx.strokeStyle = D.style.finHeading; ctx.stroke(headFin);
  if (hover >= 0) {
    const [xm, ym] = pose(hover, f);
    ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(xm * scale, ym * scale, r + 3, 0, TAU); ctx.stroke();
  }
  frame = f;
  slider.value = String(f);
  const fmt = (v) => v.toFixed(2).padStart(8);
  $("time").textContent = "t =" + fmt(T[f]) + " s /" + fmt(T[F - 1]) + " s  frame " +
    String(f + 1).padStart(String(F).length) + "/" + F + "  finished " + done + "/" + N;
  body.setAttribute("data-frame", String(f));
  body.setAttribute("data-time", T[f].toFixed(3));
  body.setAttribute("data-robots-drawn", String(drawn));
  body.setAttribute("data-finished", String(done));
  body.setAttribute("data-playing", playing ? "1" : "0");
  if (probe) runProbe(f);
  showHover();
}

function runProbe(f) {  // count robot-coloured pixels and robots visible at their pose
  const px = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
  const want = new Set(), W = canvas.width;
  const key = (h) => parseInt(h.slice(1), 16);
  for (let i = 0; i < N; i++) { want.add(key(D.colors[i])); want.add(key(D.finColors[i])); }
  let count = 0;
  for (let k = 0; k < px.length; k += 4)
    if (want.has((px[k] << 16) | (px[k + 1] << 8) | px[k + 2])) count++;
  let visible = 0;
  for (let i = 0; i < N; i++) {
    const [xm, ym, a, isFin] = pose(i, f);
    const x = Math.floor(xm * scale - 0.5 * radiusPx * Math.cos(a));
    const y = Math.floor(ym * scale - 0.5 * radiusPx * Math.sin(a));
    if (x < 0 || y < 0 || x >= W || y >= canvas.height) continue;
    const k = 4 * (y * W + x), c = key(isFin ? D.finColors[i] : D.colors[i]);
    const d = Math.abs(px[k] - (c >> 16)) + Math.abs(px[k + 1] - ((c >> 8) & 255)) +
      Math.abs(px[k + 2] - (c & 255));
    if (d <= 6) visible++;
  }
  body.setAttribute("data-robot-pixels", String(count));
  body.setAttribute("data-robots-visible", String(visible));
}

function showHover() {
  if (hover < 0) { $("info").textContent = ""; return; }
  const [x, y, a, isFin] = pose(hover, frame);
  let s = "robot " + hover + "  (" + x.toFixed(2) + ", " + y.toFixed(2) + ") m  heading " +
    (a * 180 / Math.PI).toFixed(0) + " deg";
  if (D.goals) s += "  goal (" + D.goals[2 * hover] + ", " + D.goals[2 * hover + 1] + ")";
  $("info").textContent = s + (isFin ? "  finished" : "");
}

function setPlaying(on) {
  playing = on;
  playBtn.textContent = on ? "Pause" : "Play";
  body.setAttribute("data-playing", on ? "1" : "0");
  if (on) {
    if (simT >= T[F - 1] - 1e-9) simT = T[0];
    last = performance.now();
    if (timer === null) timer = setTimeout(tick, 16);
  }
}
function tick() {
  timer = null;
  if (!playing) return;
  const now = performance.now();
  simT += (now - last) / 1000 * speed;
  last = now;
  if (simT >= T[F - 1]) { simT = T[F - 1]; setPlaying(false); }
  const f = frameAt(simT);
  if (f !== frame) draw(f);
  if (playing) timer = setTimeout(tick, 16);
}
function seek(f) { f = Math.max(0, Math.min(F - 1, f)); simT = T[f]; draw(f); }

function controls(opts) {
  for (const s of SPEEDS) {
    const o = document.createElement("option");
    o.value = String(s); o.textContent = s + "x"; speedSel.appendChild(o);
  }
  speed = opts.has("speed") ? Math.max(0.01, parseFloat(opts.get("speed")) || 1) : 1;
  if (!SPEEDS.includes(speed)) {
    const o = document.createElement("option");
    o.value = String(speed); o.textContent = speed + "x"; speedSel.appendChild(o);
  }
  speedSel.value = String(speed);
  speedSel.onchange = () => { speed = parseFloat(speedSel.value); };
  slider.max = String(F - 1);
  slider.oninput = () => seek(parseInt(slider.value, 10));
  playBtn.onclick = () => setPlaying(!playing);
  document.addEventListener("keydown", (e) => {
    if (e.target === speedSel) return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!playing); }
    else if (e.key === "ArrowRight") { setPlaying(false); seek(frame + 1); }
    else if (e.key === "ArrowLeft") { setPlaying(false); seek(frame - 1); }
  });
  canvas.addEventListener("mousemove", (e) => {
    const b = canvas.getBoundingClientRect();
    const mx = (e.clientX - b.left) / scale, my = (e.clientY - b.top) / scale;
    let best = -1, bd = Math.pow(2.5 * radiusPx / scale, 2);
    for (let i = 0; i < N; i++) {
      const [x, y] = pose(i, frame), d = (x - mx) * (x - mx) + (y - my) * (y - my);
      if (d < bd) { bd = d; best = i; }
    }
    if (best !== hover) { hover = best; draw(frame); }
  });
  canvas.addEventListener("mouseleave", () => { if (hover >= 0) { hover = -1; draw(frame); } });
  window.addEventListener("resize", () => { const f = frame; layout(); draw(Math.max(f, 0)); });
}

async function main() {
  D = JSON.parse($("replay-data").textContent);
  F = D.frames; N = D.robots; q = D.quantum;
  T = new Float32Array(copyBuf(b64(D.times)));
  D.freeMask = await blob(D.free);
  pos = undelta(new Int16Array(copyBuf(await blob(D.pos))), F);
  ang = undelta(await blob(D.ang), F);
  fin = D.fin ? undelta(await blob(D.fin), F) : null;
  if (pos.length !== N * 2 * F || ang.length !== N * F) throw new Error("corrupt replay data");
  const opts = new URLSearchParams(location.hash.slice(1));
  probe = opts.has("probe");
  controls(opts);
  layout();
  let f = 0;
  if (opts.has("frame")) f = parseInt(opts.get("frame"), 10) || 0;
  else if (opts.has("t")) f = frameAt(parseFloat(opts.get("t")) || 0);
  seek(f);
  body.setAttribute("data-frames", String(F));
  body.setAttribute("data-robots", String(N));
  body.setAttribute("data-status", "ready");
  const autoplay = opts.has("play") || (D.autoplay && !opts.has("paused"));
  if (autoplay && F > 1) setPlaying(true);
}
main().catch((e) => fail(e && e.message ? e.message : e));
})();
</script>
</body></html>
"""
