"""A self-contained offline HTML viewer of one or more shots.

The file holds the trajectory data (JSON in a ``<script type="application/json">`` element) and
a small hand-written canvas-2D renderer: no library, no CDN, no network request; it opens from
``file://`` on a machine with nothing installed. The page shows the character stand-in of
:mod:`cinecam.viz.render` (boxes, head, nose and eyes), the camera path, the current camera
frustum, and a timeline: play/pause, a scrub slider, a frame counter, a "look through the
camera" toggle (the view through the shot's camera, letterboxed to its aspect, with a cross
where the head is asked to be) and, for a batch, a sample picker. Drag to orbit, wheel to zoom.

Data per frame (CONVENTIONS of :mod:`cinecam.geometry.conventions`): world camera position
(metres), quaternion ``[x, y, z, w]`` world_from_camera in glTF camera axes (+X right, +Y up,
looking down -Z, roll included), head centre (metres), heading (radians, facing
(sin psi, 0, cos psi)), the local frame (x, y, z, px, py) and the lens: ``fov_deg`` (vertical
field of view, degrees) and ``roll_deg`` per frame. The bar reads the frame's lens
(``#lens``: fov in degrees, focal length on a ``sensor_height_mm`` = 24 mm vertical aperture,
roll, as :func:`cinecam.viz.render.lens_text`); the frustum is as wide as the frame's fov, and
the look-through view draws the horizon as a thin yellow line, tilted by the roll.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cinecam.atomic import atomic_write_text, check_output_path
from cinecam.data.trajectory import Trajectory
from cinecam.errors import InputError
from cinecam.geometry.character import HEAD_HEIGHT_RATIO
from cinecam.geometry.conventions import SENSOR_HEIGHT_MM
from cinecam.viz.render import CharacterModel


def _shot_data(traj: Trajectory, index: int) -> dict:
    traj.validate(f"trajectory {index}")
    poses, track = traj.world(), traj.character()

    def rounded(a: np.ndarray) -> list:
        return np.round(np.asarray(a, np.float64), 6).tolist()

    return {
        "prompt": traj.prompt or "",
        "fps": float(traj.fps),
        "fov_deg": rounded(traj.fovs),  # (N,) degrees
        "roll_deg": rounded(traj.rolls),  # (N,) degrees
        "aspect": float(traj.aspect),
        "character_height": float(traj.character_height),
        "position": rounded(poses.position),  # (N, 3)
        "quaternion": rounded(poses.quaternion),  # (N, 4) xyzw
        "head": rounded(track.head),  # (N, 3)
        "heading": rounded(track.heading),  # (N,)
        "local": rounded(traj.local),  # (N, 5)
    }


def viewer_html(trajectories: Sequence[Trajectory], title: str | None = None) -> str:
    """The viewer page for ``trajectories`` (one or more shots) as a string."""
    trajectories = list(trajectories)
    if not trajectories:
        raise InputError("no trajectories to view")
    m = CharacterModel()
    data = {
        "sensor_height_mm": SENSOR_HEIGHT_MM,
        "shots": [_shot_data(t, b) for b, t in enumerate(trajectories)],
        "character": {
            "head_radius": m.head_radius,
            "nose_radius": m.nose_radius,
            "eye_radius": m.eye_radius,
            "torso": list(m.torso),
            "torso_y": list(m.torso_y),
            "legs": list(m.legs),
            "feet_y": -HEAD_HEIGHT_RATIO,
        },
    }
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False)
    # "<" occurs only inside JSON strings; escaped, no prompt can end the script element
    payload = payload.replace("<", "\\u003c")
    title = title or trajectories[0].prompt or "cinecam shot"
    return (
        _TEMPLATE.replace("__TITLE__", html.escape(" ".join(title.split())[:200]))
        .replace("__DATA__", payload)
        .replace("__SCRIPT__", _SCRIPT)
    )


def write_viewer(
    trajectories: Sequence[Trajectory] | Trajectory, path, title: str | None = None
) -> Path:
    """Write the offline HTML viewer atomically to ``path`` (.html or .htm); returns the path."""
    path = check_output_path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"{path}: the viewer is an HTML file (use a .html name)")
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    atomic_write_text(path, viewer_html(trajectories, title))
    return path


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>__TITLE__</title>
<style>
  html, body { margin: 0; height: 100%; background: #1c1e24; color: #eee;
               font: 14px system-ui, sans-serif; }
  #wrap { display: flex; flex-direction: column; height: 100%; }
  #prompt { padding: 6px 10px; min-height: 20px; }
  #view { flex: 1; min-height: 200px; width: 100%; display: block; cursor: grab; }
  #bar { display: flex; gap: 10px; align-items: center; padding: 6px 10px; background: #2a2d35; }
  #scrub { flex: 1; }
  button { min-width: 64px; }
  #frame, #lens { font-variant-numeric: tabular-nums; min-width: 150px; }
</style>
</head>
<body>
<div id="wrap">
  <div id="prompt"></div>
  <canvas id="view"></canvas>
  <div id="bar">
    <button id="play" type="button">Play</button>
    <input id="scrub" type="range" min="0" max="0" value="0" step="1" aria-label="frame">
    <span id="frame">frame 1 / 1</span>
    <span id="lens"></span>
    <label><input id="through" type="checkbox"> look through camera</label>
    <label id="sample-label">sample <select id="sample"></select></label>
  </div>
</div>
<script type="application/json" id="cinecam-data">__DATA__</script>
<script>
__SCRIPT__
</script>
</body>
</html>
"""

_SCRIPT = r"""
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("cinecam-data").textContent);
  const CH = DATA.character;
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const ui = {
    play: document.getElementById("play"), scrub: document.getElementById("scrub"),
    frame: document.getElementById("frame"), through: document.getElementById("through"),
    lens: document.getElementById("lens"),
    sample: document.getElementById("sample"), prompt: document.getElementById("prompt"),
  };
  const state = { shot: 0, frame: 0, playing: false, t0: 0, f0: 0,
                  yaw: 0.8, pitch: 0.45, dist: 6, target: [0, 1, 0] };
  window.cinecamViewer = state;

  // --- small vector helpers -----------------------------------------------------------
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                           a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => mul(a, 1 / Math.hypot(a[0], a[1], a[2]));

  // R_world_from_camera (columns: camera right, up, back) from a quaternion [x, y, z, w]
  function quatToCols(q) {
    const [x, y, z, w] = q;
    return [[1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)],
            [2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)],
            [2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)]];
  }
  // a roll-free camera at eye looking at target (glTF axes: looks down -Z)
  function lookAt(eye, target) {
    const back = norm(sub(eye, target));
    let right = cross([0, 1, 0], back);
    if (Math.hypot(...right) < 1e-9) right = [1, 0, 0];
    right = norm(right);
    return [right, cross(back, right), back];
  }

  // --- the renderer: camera = {pos, cols, tv, th, x0, y0, w, h} -------------------------
  const NEAR = 0.01;
  function toCam(cam, p) {
    const d = sub(p, cam.pos);
    return [dot(d, cam.cols[0]), dot(d, cam.cols[1]), dot(d, cam.cols[2])];
  }
  function toPix(cam, pc) {
    const depth = -pc[2];
    const px = pc[0] / depth / cam.th, py = -pc[1] / depth / cam.tv;
    return [cam.x0 + (px + 1) / 2 * cam.w, cam.y0 + (py + 1) / 2 * cam.h];
  }
  function clipPoly(pts) {
    const out = [];
    for (let i = 0; i < pts.length; i++) {
      const a = pts[i], b = pts[(i + 1) % pts.length];
      const da = -a[2] - NEAR, db = -b[2] - NEAR;
      if (da >= 0) out.push(a);
      if ((da >= 0) !== (db >= 0)) out.push(add(a, mul(sub(b, a), da / (da - db))));
    }
    return out;
  }
  function polyline(cam, pts, color, width) {
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
    for (let i = 0; i + 1 < pts.length; i++) {
      let a = toCam(cam, pts[i]), b = toCam(cam, pts[i + 1]);
      const da = -a[2] - NEAR, db = -b[2] - NEAR;
      if (da < 0 && db < 0) continue;
      if (da < 0) a = add(a, mul(sub(b, a), da / (da - db)));
      else if (db < 0) b = add(b, mul(sub(a, b), db / (db - da)));
      const pa = toPix(cam, a), pb = toPix(cam, b);
      ctx.moveTo(pa[0], pa[1]); ctx.lineTo(pb[0], pb[1]);
    }
    ctx.stroke();
  }
  function fillPoly(cam, pc, color, outline) {
    const px = pc.map((p) => toPix(cam, p));
    ctx.beginPath(); ctx.moveTo(px[0][0], px[0][1]);
    for (let i = 1; i < px.length; i++) ctx.lineTo(px[i][0], px[i][1]);
    ctx.closePath(); ctx.fillStyle = color; ctx.fill();
    if (outline) { ctx.strokeStyle = outline; ctx.lineWidth = 1; ctx.stroke(); }
  }
  function characterAxes(psi) {
    return [[-Math.cos(psi), 0, Math.sin(psi)], [0, 1, 0], [Math.sin(psi), 0, Math.cos(psi)]];
  }
  function drawCharacter(cam, head, psi, h) {
    const [R, U, F] = characterAxes(psi);
    const at = (x, y, z) => add(head, mul(add(add(mul(R, x), mul(U, y)), mul(F, z)), h));
    const items = [];
    const boxes = [[CH.torso, CH.torso_y, "#3c60a0", "#6e96d7"],
                   [CH.legs, [CH.torso_y[1], CH.feet_y], "#464654", "#464654"]];
    for (const [[w, dp], [top, bot], color, front] of boxes) {
      const c = (ix, iy, iz) => at((ix - 0.5) * w, iy ? bot : top, (iz - 0.5) * dp);
      const centre = at(0, (top + bot) / 2, 0);
      const faces = [
        [[c(0,0,1), c(1,0,1), c(1,1,1), c(0,1,1)], front], [[c(0,0,0), c(1,0,0), c(1,1,0), c(0,1,0)], color],
        [[c(1,0,0), c(1,0,1), c(1,1,1), c(1,1,0)], color], [[c(0,0,0), c(0,0,1), c(0,1,1), c(0,1,0)], color],
        [[c(0,0,0), c(1,0,0), c(1,0,1), c(0,0,1)], color], [[c(0,1,0), c(1,1,0), c(1,1,1), c(0,1,1)], color]];
      for (const [quad, col] of faces) {
        const fc = mul(quad.reduce(add), 0.25);
        if (dot(sub(fc, centre), sub(cam.pos, fc)) <= 0) continue;
        const pc = clipPoly(quad.map((p) => toCam(cam, p)));
        if (pc.length >= 3) items.push([Math.max(...pc.map((p) => -p[2])), "poly", pc, col]);
      }
    }
    const r = CH.head_radius;
    const spheres = [[head, h * r, "#ecbc96"], [at(0, -0.15 * r, 0.95 * r), h * CH.nose_radius, "#c8463c"],
                     [at(0.38 * r, 0.25 * r, 0.85 * r), h * CH.eye_radius, "#1e1e28"],
                     [at(-0.38 * r, 0.25 * r, 0.85 * r), h * CH.eye_radius, "#1e1e28"]];
    let headKey = null;
    spheres.forEach(([c, rad, col], i) => {
      const pc = toCam(cam, c), depth = -pc[2];
      if (depth <= NEAR + rad) return;
      let key = depth - rad;
      if (i === 0) headKey = key;
      else {
        if (dot(sub(c, head), sub(cam.pos, head)) <= 0) return;
        if (headKey !== null) key = Math.min(key, headKey - 1e-9);
      }
      const rpx = rad / Math.sqrt(Math.max(depth * depth - rad * rad, 1e-12)) / cam.tv * cam.h / 2;
      items.push([key, "disc", toPix(cam, pc), Math.min(rpx, 1e5), col]);
    });
    items.sort((a, b) => b[0] - a[0]);
    for (const it of items) {
      if (it[1] === "poly") fillPoly(cam, it[2], it[3], "#282832");
      else { ctx.beginPath(); ctx.arc(it[2][0], it[2][1], it[3], 0, 2 * Math.PI);
             ctx.fillStyle = it[4]; ctx.fill(); }
    }
  }
  function drawScene(cam, shot, i, overlays) {
    const g = ctx.createLinearGradient(0, cam.y0, 0, cam.y0 + cam.h);
    g.addColorStop(0, "#96bae2"); g.addColorStop(1, "#dee9f4");
    ctx.fillStyle = g; ctx.fillRect(cam.x0, cam.y0, cam.w, cam.h);
    ctx.save(); ctx.beginPath(); ctx.rect(cam.x0, cam.y0, cam.w, cam.h); ctx.clip();
    const head = shot.head[i];
    const cx = Math.floor(head[0]), cz = Math.floor(head[2]), E = 40;
    const ground = clipPoly([[cx - E, 0, cz - E], [cx + E, 0, cz - E], [cx + E, 0, cz + E],
                             [cx - E, 0, cz + E]].map((p) => toCam(cam, p)));
    if (ground.length >= 3) fillPoly(cam, ground, "#c4beb0", null);
    for (let k = -10; k <= 10; k++) {
      polyline(cam, [[cx + k, 0, cz - 10], [cx + k, 0, cz + 10]], "#a09a8c", 1);
      polyline(cam, [[cx - 10, 0, cz + k], [cx + 10, 0, cz + k]], "#a09a8c", 1);
    }
    drawCharacter(cam, head, shot.heading[i], shot.character_height);
    if (overlays) overlays();
    ctx.restore();
  }
  function frustumLines(shot, i, depth) {
    const cols = quatToCols(shot.quaternion[i]), p = shot.position[i];
    const tv = Math.tan(shot.fov_deg[i] * Math.PI / 360), th = tv * shot.aspect;
    const w = (x, y) => add(p, mul(add(add(mul(cols[0], x * th), mul(cols[1], y * tv)), mul(cols[2], -1)), depth));
    const c = [w(-1, 1), w(1, 1), w(1, -1), w(-1, -1)];
    return [[p, c[0]], [p, c[1]], [p, c[2]], [p, c[3]], [c[0], c[1], c[2], c[3], c[0]],
            [w(-0.3, 1), w(0, 1.5), w(0.3, 1)]];
  }

  // --- scene setup and drawing ------------------------------------------------------------
  function frameView(shot) {
    const pts = shot.position.concat(shot.head);
    const lo = [0, 1, 2].map((k) => Math.min(...pts.map((p) => p[k])));
    const hi = [0, 1, 2].map((k) => Math.max(...pts.map((p) => p[k])));
    state.target = mul(add(lo, hi), 0.5);
    state.dist = Math.max(2.5, 1.6 * Math.hypot(...sub(hi, lo)) + 1.0);
  }
  function draw() {
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, Math.floor(canvas.clientWidth * dpr));
    const H = Math.max(1, Math.floor(canvas.clientHeight * dpr));
    if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
    ctx.fillStyle = "#111"; ctx.fillRect(0, 0, W, H);
    const shot = DATA.shots[state.shot], i = state.frame;
    if (ui.through.checked) {
      let w = W, h = Math.round(W / shot.aspect);
      if (h > H) { h = H; w = Math.round(H * shot.aspect); }
      const tv = Math.tan(shot.fov_deg[i] * Math.PI / 360);
      const cam = { pos: shot.position[i], cols: quatToCols(shot.quaternion[i]), tv: tv,
                    th: tv * shot.aspect, x0: (W - w) / 2, y0: (H - h) / 2, w: w, h: h };
      drawScene(cam, shot, i, () => {
        // the horizon: camera rays (px th, -py tv, -1) whose world y is 0 (roll tilts it)
        const r = [cam.cols[0][1], cam.cols[1][1], cam.cols[2][1]];
        if (Math.abs(r[1]) * cam.tv > 1e-9) {
          const hy = (px) => (r[0] * px * cam.th - r[2]) / (r[1] * cam.tv);
          const pix = (px) => [cam.x0 + (px + 1) / 2 * w, cam.y0 + (hy(px) + 1) / 2 * h];
          const a = pix(-1), b = pix(1);
          if (Math.abs(a[1]) < 1e5 && Math.abs(b[1]) < 1e5) {
            ctx.strokeStyle = "#fadc3c"; ctx.lineWidth = 1; ctx.beginPath();
            ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
          }
        }
        const [px, py] = shot.local[i].slice(3, 5);
        const u = cam.x0 + (px + 1) / 2 * w, v = cam.y0 + (py + 1) / 2 * h, s = 8;
        ctx.strokeStyle = "#fff"; ctx.lineWidth = 1; ctx.beginPath();
        ctx.moveTo(u - s, v); ctx.lineTo(u + s, v); ctx.moveTo(u, v - s); ctx.lineTo(u, v + s);
        ctx.stroke();
      });
    } else {
      const dir = [Math.cos(state.pitch) * Math.sin(state.yaw), Math.sin(state.pitch),
                   Math.cos(state.pitch) * Math.cos(state.yaw)];
      const eye = add(state.target, mul(dir, state.dist));
      const tv = Math.tan(50 * Math.PI / 360);
      const cam = { pos: eye, cols: lookAt(eye, state.target), tv: tv, th: tv * W / H,
                    x0: 0, y0: 0, w: W, h: H };
      const depth = 0.1 * Math.max(1, state.dist / 3);
      drawScene(cam, shot, i, () => {
        DATA.shots.forEach((s, b) => {
          if (b !== state.shot) polyline(cam, s.position, "rgba(90,90,100,0.5)", 1);
        });
        polyline(cam, shot.position, "#5a5a64", 1.5);
        polyline(cam, shot.position.slice(0, i + 1), "#eb8c1e", 3);
        for (const l of frustumLines(shot, i, depth)) polyline(cam, l, "#d21e28", 2);
      });
    }
    const n = shot.position.length;
    ui.frame.textContent = "frame " + (i + 1) + " / " + n + "  " + (i / shot.fps).toFixed(2) + " s";
    const fov = shot.fov_deg[i], roll = shot.roll_deg[i], sensor = DATA.sensor_height_mm;
    const mm = sensor / 2 / Math.tan(fov * Math.PI / 360);
    ui.lens.textContent = "fov " + fov.toFixed(1) + "\u00b0 (" + mm.toFixed(1) + " mm on " + sensor +
      " mm) roll " + (roll >= 0 ? "+" : "") + roll.toFixed(1) + "\u00b0";
    ui.scrub.value = String(i);
  }

  function setShot(b) {
    state.shot = b; const shot = DATA.shots[b];
    state.frame = Math.min(state.frame, shot.position.length - 1);
    ui.scrub.max = String(shot.position.length - 1);
    ui.prompt.textContent = shot.prompt || "(no prompt)";
    frameView(shot); draw();
  }
  function setPlaying(p) {
    state.playing = p; ui.play.textContent = p ? "Pause" : "Play";
    if (p) {
      const n = DATA.shots[state.shot].position.length;
      if (state.frame >= n - 1) state.frame = 0;
      state.t0 = performance.now(); state.f0 = state.frame; requestAnimationFrame(tick);
    }
  }
  function tick(now) {
    if (!state.playing) return;
    const shot = DATA.shots[state.shot], n = shot.position.length;
    // a frame's timestamp can precede the click that started playback: never step back
    const f = state.f0 + Math.max(0, Math.floor((now - state.t0) / 1000 * shot.fps));
    state.frame = Math.min(f, n - 1);
    draw();
    if (f >= n - 1) { setPlaying(false); return; }
    requestAnimationFrame(tick);
  }

  DATA.shots.forEach((s, b) => {
    const o = document.createElement("option"); o.value = String(b);
    o.textContent = String(b + 1); ui.sample.appendChild(o);
  });
  if (DATA.shots.length < 2) document.getElementById("sample-label").style.display = "none";
  ui.sample.addEventListener("change", () => setShot(Number(ui.sample.value)));
  ui.play.addEventListener("click", () => setPlaying(!state.playing));
  ui.scrub.addEventListener("input", () => { setPlaying(false); state.frame = Number(ui.scrub.value); draw(); });
  ui.through.addEventListener("change", draw);
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    state.yaw -= (e.clientX - drag[0]) * 0.01;
    state.pitch = Math.max(-0.2, Math.min(1.5, state.pitch + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY]; draw();
  });
  canvas.addEventListener("wheel", (e) => { e.preventDefault(); state.dist *= Math.exp(e.deltaY * 0.001); draw(); },
                          { passive: false });
  document.addEventListener("keydown", (e) => { if (e.code === "Space" && e.target === document.body) { e.preventDefault(); setPlaying(!state.playing); } });
  window.addEventListener("resize", draw);
  setShot(0);
})();
"""
