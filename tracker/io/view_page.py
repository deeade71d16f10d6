"""The viewer page's HTML, CSS and JavaScript (:mod:`tracker.io.view` fills in the data).

Everything the page needs is inline: no library, no network. The 3-D drawing is a few
lines of perspective projection on a 2-D ``<canvas>``: an orbit camera (drag to rotate,
wheel to zoom, double-click to reset), painted back to front (floor grid, muscle
cylinders, bones, then the markers sorted by depth). When a frame has been drawn the page
sets ``data-drawn`` (the frame), ``data-markers`` and ``data-bones`` (how many were drawn)
on ``<html>``; a JavaScript error sets ``data-error`` instead, and the page says so, so a
headless browser can tell a drawing from a failure.

Placeholders: ``__TITLE__`` and ``__INFO__`` (HTML, escaped by the caller) and
``__DATA__`` (JSON with ``<`` escaped).
"""

PAGE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>__TITLE__</title>
<script>
window.addEventListener("error", function (e) {
  var msg = String(e.message || e);
  document.documentElement.setAttribute("data-error", msg);
  document.title = "error: " + msg;
  var p = document.getElementById("error");
  if (p) { p.textContent = "The viewer failed: " + msg; p.hidden = false; }
});
</script>
<style>
html, body { margin: 0; height: 100%; font: 13px sans-serif; color: #222; }
body { display: flex; flex-direction: column; }
#info { padding: 4px 8px; border-bottom: 1px solid #ddd; }
#info p { margin: 2px 0; }
#error { color: #b00; font-weight: bold; }
#stage { flex: 1; min-height: 0; position: relative; }
#view { position: absolute; left: 0; top: 0; cursor: grab; background: #fff; }
#bar { display: flex; gap: 8px; align-items: center; padding: 4px 8px;
       border-top: 1px solid #ddd; }
#slider { flex: 1; }
#label { min-width: 28em; font-variant-numeric: tabular-nums; }
.key { display: inline-block; width: 10px; height: 10px; border-radius: 5px;
       vertical-align: middle; }
</style></head>
<body>
<div id="info">__INFO__<p id="error" hidden></p></div>
<div id="stage"><canvas id="view"></canvas></div>
<div id="bar">
<button id="play" type="button">play</button>
<input id="slider" type="range" min="0" max="0" value="0" step="1" aria-label="frame">
<span id="label"></span>
<label>speed <select id="speed"><option value="0.25">0.25x</option>
<option value="0.5">0.5x</option><option value="1" selected>1x</option>
<option value="2">2x</option><option value="4">4x</option></select></label>
<label><input id="follow" type="checkbox"> follow the body</label>
</div>
<script type="application/json" id="bonebench-data">__DATA__</script>
<script>
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("bonebench-data").textContent);
  const $ = (id) => document.getElementById(id);
  const canvas = $("view"), g = canvas.getContext("2d"), stage = $("stage");
  const slider = $("slider"), play = $("play"), label = $("label");
  const follow = $("follow"), speedBox = $("speed");
  const n = D.frames.length, S = D.widths.length, C = D.style;
  const pOff = new Int32Array(n + 1), bOff = new Int32Array(n);
  for (let i = 0, k = 0; i < n; i++) {
    pOff[i + 1] = pOff[i] + D.counts[i];
    bOff[i] = D.tracked[i] ? k : -1;
    if (D.tracked[i]) k += 6 * S;
  }
  // Per frame: the centre the camera follows (the bones' mean, else the points' mean).
  const centre = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    let sum = [0, 0, 0], m = 0;
    if (bOff[i] >= 0) {
      for (let j = 0; j < 2 * S; j++, m++)
        for (let d = 0; d < 3; d++) sum[d] += D.bones[bOff[i] + 3 * j + d];
    } else {
      for (let j = pOff[i]; j < pOff[i + 1]; j++, m++)
        for (let d = 0; d < 3; d++) sum[d] += D.points[3 * j + d];
    }
    for (let d = 0; d < 3; d++) centre[3 * i + d] = m ? sum[d] / m : D.scene.centre[d];
  }
  const HOME = { yaw: -0.7, pitch: 0.35, zoom: 1 };
  let cam = Object.assign({}, HOME), idx = Math.min(Math.max(D.initial, 0), n - 1);
  let playing = false, clock = 0, last = null;
  const hash = /frame=(\d+)/.exec(location.hash);
  if (hash) idx = Math.min(Math.floor(+hash[1] / D.stride), n - 1);
  slider.max = String(n - 1);
  if (n === 1) [play, slider, speedBox.parentNode].forEach((e) => { e.hidden = true; });
  follow.checked = D.scene.follow;

  function projector() {
    const W = canvas.width, H = canvas.height, ratio = window.devicePixelRatio || 1;
    const c = follow.checked ? centre.subarray(3 * idx, 3 * idx + 3) : D.scene.centre;
    const R = follow.checked ? D.scene.body_radius : D.scene.radius;
    const dist = 4 * R, f = cam.zoom * 0.45 * Math.min(W, H) * dist / R;
    const cy = Math.cos(cam.yaw), sy = Math.sin(cam.yaw);
    const cp = Math.cos(cam.pitch), sp = Math.sin(cam.pitch);
    const P = function (x, y, z) {
      const px = x - c[0], py = y - c[1], pz = z - c[2];
      const rx = cy * px - sy * py, ry = sy * px + cy * py;
      const depth = ry * cp - pz * sp, up = ry * sp + pz * cp;
      const w = dist + depth;
      if (w < 0.05 * R) return null; // behind the camera
      return [W / 2 + rx * f / w, H / 2 - up * f / w, depth];
    };
    P.ratio = ratio; P.centre = c; P.R = R;
    return P;
  }

  function line(P, a, b) {
    const p = P(a[0], a[1], a[2]), q = P(b[0], b[1], b[2]);
    if (!p || !q) return false;
    g.beginPath(); g.moveTo(p[0], p[1]); g.lineTo(q[0], q[1]); g.stroke();
    return true;
  }

  function floor(P) {
    if (!D.scene.floor) return;
    const span = 2 * P.R, step = span > 4000 ? 1000 : 500;
    const x0 = Math.floor((P.centre[0] - span) / step) * step;
    const y0 = Math.floor((P.centre[1] - span) / step) * step;
    const m = Math.ceil(2 * span / step) + 1;
    g.strokeStyle = C.floor; g.lineWidth = P.ratio;
    for (let k = 0; k <= m; k++) {
      line(P, [x0 + k * step, y0, 0], [x0 + k * step, y0 + m * step, 0]);
      line(P, [x0, y0 + k * step, 0], [x0 + m * step, y0 + k * step, 0]);
    }
  }

  function cylinder(P, a, b, r) {
    const ax = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const len = Math.hypot(ax[0], ax[1], ax[2]) || 1;
    for (let d = 0; d < 3; d++) ax[d] /= len;
    const ab = ax.map(Math.abs), h = [0, 0, 0];
    h[ab.indexOf(Math.min(ab[0], ab[1], ab[2]))] = 1;
    const cross = (p, q) => [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2],
                             p[0] * q[1] - p[1] * q[0]];
    let u = cross(ax, h);
    const un = Math.hypot(u[0], u[1], u[2]);
    u = u.map((v) => v / un);
    const v = cross(ax, u), N = 12, ring = [[], []];
    for (let k = 0; k < N; k++) {
      const t = 2 * Math.PI * k / N, co = r * Math.cos(t), si = r * Math.sin(t);
      [a, b].forEach(function (e, j) {
        ring[j].push(P(e[0] + co * u[0] + si * v[0], e[1] + co * u[1] + si * v[1],
                       e[2] + co * u[2] + si * v[2]));
      });
    }
    if (ring[0].some((p) => !p) || ring[1].some((p) => !p)) return;
    g.fillStyle = C.muscle_fill;
    for (let k = 0; k < N; k++) {
      const k2 = (k + 1) % N;
      g.beginPath(); g.moveTo(ring[0][k][0], ring[0][k][1]);
      g.lineTo(ring[0][k2][0], ring[0][k2][1]); g.lineTo(ring[1][k2][0], ring[1][k2][1]);
      g.lineTo(ring[1][k][0], ring[1][k][1]); g.closePath(); g.fill();
    }
    g.strokeStyle = C.muscle_line; g.lineWidth = P.ratio;
    ring.forEach(function (rg) {
      g.beginPath(); g.moveTo(rg[0][0], rg[0][1]);
      for (let k = 1; k <= N; k++) g.lineTo(rg[k % N][0], rg[k % N][1]);
      g.stroke();
    });
  }

  function resize() {
    const ratio = window.devicePixelRatio || 1;
    canvas.style.width = stage.clientWidth + "px";
    canvas.style.height = stage.clientHeight + "px";
    canvas.width = Math.max(1, Math.round(stage.clientWidth * ratio));
    canvas.height = Math.max(1, Math.round(stage.clientHeight * ratio));
  }

  function draw() {
    const P = projector(), i = idx;
    g.fillStyle = C.background; g.fillRect(0, 0, canvas.width, canvas.height);
    floor(P);
    let bones = 0;
    if (bOff[i] >= 0) {
      const B = D.bones, o = bOff[i];
      const at = (j) => [B[o + 3 * j], B[o + 3 * j + 1], B[o + 3 * j + 2]];
      for (let s = 0; s < S; s++) cylinder(P, at(2 * s), at(2 * s + 1), D.widths[s]);
      g.strokeStyle = C.bone; g.lineWidth = 3 * P.ratio; g.lineCap = "round";
      for (let s = 0; s < S; s++) if (line(P, at(2 * s), at(2 * s + 1))) bones++;
    }
    const dots = [];
    let labelled = 0;
    for (let j = pOff[i]; j < pOff[i + 1]; j++) {
      if (D.ids[j] >= 0) labelled++;
      const p = P(D.points[3 * j], D.points[3 * j + 1], D.points[3 * j + 2]);
      if (!p) continue;
      const id = D.ids[j];
      dots.push([p[2], p[0], p[1], id >= 0 ? D.colours[id % D.colours.length] : C.unlabeled,
                 (id >= 0 ? 4.5 : 3.5) * P.ratio]);
    }
    dots.sort((a, b) => b[0] - a[0]);
    g.strokeStyle = C.outline; g.lineWidth = P.ratio;
    for (const d of dots) {
      g.fillStyle = d[3]; g.beginPath(); g.arc(d[1], d[2], d[4], 0, 2 * Math.PI);
      g.fill(); g.stroke();
    }
    const f = D.frames[i];
    const state = D.tracked[i] ? "tracked"
      : (f < D.start_frame ? "before the start frame " + D.start_frame : "not tracked");
    label.textContent = "frame " + f + " of " + D.n_frames + ", t = " +
      (f / D.rate).toFixed(3) + " s, " + state + "; " + D.counts[i] +
      " observations, " + labelled + " labelled";
    const root = document.documentElement;
    root.setAttribute("data-drawn", String(f));
    root.setAttribute("data-markers", String(dots.length));
    root.setAttribute("data-bones", String(bones));
  }

  function show(i) {
    idx = Math.min(Math.max(i, 0), n - 1);
    slider.value = String(idx);
    draw();
  }

  function tick(ts) {
    if (!playing) { last = null; return; }
    if (last !== null) clock += (ts - last) / 1000 * D.rate * Number(speedBox.value);
    last = ts;
    let i = Math.floor(clock / D.stride);
    if (i >= n) { clock = 0; i = 0; }
    if (i !== idx) show(i);
    requestAnimationFrame(tick);
  }

  function toggle() {
    playing = !playing;
    play.textContent = playing ? "pause" : "play";
    if (playing) {
      if (idx === n - 1) idx = 0;
      clock = D.frames[idx];
      requestAnimationFrame(tick);
    }
  }

  play.addEventListener("click", toggle);
  slider.addEventListener("input", function () { show(Number(slider.value)); });
  follow.addEventListener("change", draw);
  let drag = null;
  canvas.addEventListener("pointerdown", function (e) {
    drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    cam.yaw += (e.clientX - drag[0]) * 0.01;
    cam.pitch = Math.min(1.55, Math.max(-1.55, cam.pitch + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    draw();
  });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    cam.zoom = Math.min(50, Math.max(0.05, cam.zoom * Math.exp(-e.deltaY * 0.001)));
    draw();
  }, { passive: false });
  canvas.addEventListener("dblclick", function () { cam = Object.assign({}, HOME); draw(); });
  document.addEventListener("keydown", function (e) {
    if (e.target.tagName === "INPUT" && e.target.type !== "range") return;
    if (e.key === " ") { e.preventDefault(); toggle(); }
    else if (e.key === "ArrowRight" && e.target !== slider) show(idx + 1);
    else if (e.key === "ArrowLeft" && e.target !== slider) show(idx - 1);
  });
  window.addEventListener("resize", function () { resize(); draw(); });
  resize();
  show(idx);
})();
</script>
</body></html>
"""
