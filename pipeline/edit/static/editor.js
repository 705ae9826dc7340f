// arlayout edit: the page. Plain JavaScript, no libraries.
// Frames as in scene.json: floor x, y in metres, z up; yaw counter-clockwise, 0 = front towards +y.
// The photo view projects boxes with the preview camera (K, lens distortion, cam_from_floor) and turns
// the cursor into a floor point by undistorting the pixel (fixed-point iteration) and meeting its ray
// with the horizontal plane the piece stands on.
"use strict";

const TOKEN = new URLSearchParams(location.search).get("token") || "";
const STEP_RAD = Math.PI / 12;
let S = null; // the server's state
let selected = null; // id
let drag = null; // {id, view, mode, start: [x, y], pose: [x, y, yaw], base: [x, y, yaw], moved}
let previewWanted = -1;
let busy = 0;

const $ = (id) => document.getElementById(id);

// --- talking to the server -------------------------------------------------------

async function api(path, body) {
  const opts = { headers: { "X-Arlayout-Token": TOKEN } };
  if (body !== undefined) {
    opts.method = "POST";
    opts.headers["Content-Type"] = "application/json";
    opts.body = JSON.stringify(body);
  }
  busy += 1;
  try {
    const r = await fetch(path, opts);
    const data = await r.json().catch(() => ({ error: `HTTP ${r.status}` }));
    if (!r.ok) throw new Error(data.error || `HTTP ${r.status}`);
    return data;
  } finally {
    busy -= 1;
  }
}

function say(text, isError) {
  const el = $("status");
  el.textContent = text;
  el.className = isError ? "error" : "";
}

async function act(path, body, done) {
  try {
    const d = await api(path, body);
    setState(d);
    if (done) say(done(d), false);
  } catch (e) {
    say(e.message, true);
    draw();
  }
}

function setState(d) {
  S = d;
  if (selected && !piece(selected)) selected = null;
  refreshPreview();
  draw();
  lists();
  buttons();
}

function refreshPreview() {
  if (previewWanted === S.version) return;
  previewWanted = S.version;
  $("busy").hidden = false;
  const v = S.version;
  const img = $("preview");
  img.onload = () => {
    if (v !== previewWanted) return;
    $("busy").hidden = true;
    document.body.dataset.previewVersion = String(v);
    sizeOverlay();
  };
  img.onerror = () => { $("busy").hidden = true; say("the preview could not be rendered", true); };
  img.src = `api/preview.jpg?v=${v}&token=${encodeURIComponent(TOKEN)}`;
}

// --- geometry ------------------------------------------------------------------------

function piece(id) { return S.pieces.find((p) => p.id === id) || null; }

function dependents(id) {
  const out = [];
  const frontier = [id];
  while (frontier.length) {
    const cur = frontier.shift();
    for (const p of S.pieces) {
      if (p.support === cur && !out.includes(p.id)) { out.push(p.id); frontier.push(p.id); }
    }
  }
  return out;
}

function corners(p, pose) {
  const [x, y, yaw] = pose || [p.pos_m[0], p.pos_m[1], p.yaw_rad];
  const [w, d] = p.size_m;
  const c = Math.cos(yaw), s = Math.sin(yaw);
  return [[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]].map(([a, b]) => [x + c * a - s * b, y + s * a + c * b]);
}

// a pose carried along with its support's move from `from` to `to` (what synth.caps.piles.rigid_motion does)
function carried(p, from, to) {
  const d = to[2] - from[2], c = Math.cos(d), s = Math.sin(d);
  const rx = p.pos_m[0] - from[0], ry = p.pos_m[1] - from[1];
  return [to[0] + c * rx - s * ry, to[1] + s * rx + c * ry, p.yaw_rad + d];
}

function project(X) {
  const M = S.camera.cam_from_floor, K = S.camera.K, k = S.camera.dist_coeffs;
  const pc = [0, 1, 2].map((i) => M[i][0] * X[0] + M[i][1] * X[1] + M[i][2] * X[2] + M[i][3]);
  if (pc[2] <= 1e-6) return null;
  let x = pc[0] / pc[2], y = pc[1] / pc[2];
  const r2 = x * x + y * y, radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  const xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
  const yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
  return [K[0][0] * xd + K[0][1] * yd + K[0][2], K[1][1] * yd + K[1][2]];
}

// the floor-frame point at height z seen at pixel (u, v); null above the horizon
function unproject(u, v, z) {
  const M = S.camera.cam_from_floor, K = S.camera.K, k = S.camera.dist_coeffs;
  const yd = (v - K[1][2]) / K[1][1], xd = (u - K[0][2] - K[0][1] * yd) / K[0][0];
  let x = xd, y = yd;
  for (let i = 0; i < 12; i++) { // invert the distortion: x = (xd - tangential) / radial
    const r2 = x * x + y * y, radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
    x = (xd - (2 * k[2] * x * y + k[3] * (r2 + 2 * x * x))) / radial;
    y = (yd - (k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y)) / radial;
  }
  // camera centre and ray direction in the floor frame: C = -R^T t, dir = R^T (x, y, 1)
  const R = [0, 1, 2].map((i) => [M[i][0], M[i][1], M[i][2]]), t = [M[0][3], M[1][3], M[2][3]];
  const C = [0, 1, 2].map((j) => -(R[0][j] * t[0] + R[1][j] * t[1] + R[2][j] * t[2]));
  const dir = [0, 1, 2].map((j) => R[0][j] * x + R[1][j] * y + R[2][j]);
  if (Math.abs(dir[2]) < 1e-9) return null;
  const s = (z - C[2]) / dir[2];
  if (s <= 0) return null;
  return [C[0] + s * dir[0], C[1] + s * dir[1]];
}

function hull(pts) {
  const p = pts.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const lower = [], upper = [];
  for (const q of p) { while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop(); lower.push(q); }
  for (const q of p.reverse()) { while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0) upper.pop(); upper.push(q); }
  return lower.slice(0, -1).concat(upper.slice(0, -1));
}

function inside(poly, q) {
  let hit = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i], [xj, yj] = poly[j];
    if ((yi > q[1]) !== (yj > q[1]) && q[0] < ((xj - xi) * (q[1] - yi)) / (yj - yi) + xi) hit = !hit;
  }
  return hit;
}

function area(poly) {
  let a = 0;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) a += (poly[j][0] + poly[i][0]) * (poly[j][1] - poly[i][1]);
  return Math.abs(a) / 2;
}

function boxPixels(p, pose) {
  const z0 = p.pos_m[2], z1 = z0 + p.size_m[2];
  const fp = corners(p, pose);
  const pts = fp.map((c) => project([c[0], c[1], z0])).concat(fp.map((c) => project([c[0], c[1], z1])));
  return pts.some((q) => q === null) ? null : pts;
}

// the poses shown while dragging: the dragged piece, and its pile when it stands on the floor
// (a small object comes out from under its pile, which the server re-settles on the drop)
function livePoses() {
  const out = {};
  if (!drag || !drag.moved) return out;
  const p = piece(drag.id);
  const from = [p.pos_m[0], p.pos_m[1], p.yaw_rad];
  out[p.id] = drag.pose;
  if (!p.support || p.support === "floor") {
    for (const d of dependents(p.id)) out[d] = carried(piece(d), from, drag.pose);
  }
  return out;
}

// --- the photo view ----------------------------------------------------------------------

function sizeOverlay() {
  const c = $("photo-overlay");
  const [w, h] = S.camera.size_wh;
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  drawPhoto();
}

function pixelOf(ev) {
  const c = $("photo-overlay"), r = c.getBoundingClientRect();
  return [((ev.clientX - r.left) / r.width) * c.width, ((ev.clientY - r.top) / r.height) * c.height];
}

function drawBox(g, pts, color, width) {
  const edges = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];
  g.strokeStyle = color;
  g.lineWidth = width;
  g.beginPath();
  for (const [a, b] of edges) { g.moveTo(pts[a][0], pts[a][1]); g.lineTo(pts[b][0], pts[b][1]); }
  g.stroke();
}

function drawPhoto() {
  const c = $("photo-overlay"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  if (!S) return;
  const live = livePoses();
  for (const p of S.pieces) {
    const isSel = p.id === selected, pose = live[p.id];
    if (!isSel && !pose) continue;
    if (pose) {
      const old = boxPixels(p);
      if (old) drawBox(g, old, "rgba(255,255,255,0.45)", 1);
    }
    const pts = boxPixels(p, pose);
    if (pts) drawBox(g, pts, pose ? "#ffcc00" : "#00b0ff", 2);
  }
}

// camera depth of a piece's box centre, metres
function depth(p) {
  const M = S.camera.cam_from_floor, X = [p.pos_m[0], p.pos_m[1], p.pos_m[2] + p.size_m[2] / 2];
  return M[2][0] * X[0] + M[2][1] * X[1] + M[2][2] * X[2] + M[2][3];
}

// the piece under the pixel: of the boxes drawn there, those within half a metre of the nearest one,
// and of these the smallest on the picture (a book on a table rather than the table)
function pickOnPhoto(q) {
  const hits = [];
  for (const p of S.pieces) {
    const pts = boxPixels(p);
    if (!pts) continue;
    const h = hull(pts);
    if (inside(h, q)) hits.push({ p, a: area(h), z: depth(p) });
  }
  if (!hits.length) return null;
  const near = Math.min(...hits.map((h) => h.z));
  return hits.filter((h) => h.z <= near + 0.5).sort((x, y) => x.a - y.a)[0].p;
}

// --- the plan view ----------------------------------------------------------------------

let plan = null; // {s, x0, y1, m}

function planFrame() {
  const c = $("plan");
  const pts = S.floor.exterior.concat(...S.pieces.map((p) => corners(p)));
  const xs = pts.map((q) => q[0]), ys = pts.map((q) => q[1]);
  const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  const m = 24, s = Math.min((c.width - 2 * m) / Math.max(x1 - x0, 1e-3), (c.height - 2 * m) / Math.max(y1 - y0, 1e-3));
  plan = { s, x0, y1, m };
}

const toPlan = (q) => [plan.m + (q[0] - plan.x0) * plan.s, plan.m + (plan.y1 - q[1]) * plan.s];
const fromPlan = (q) => [plan.x0 + (q[0] - plan.m) / plan.s, plan.y1 - (q[1] - plan.m) / plan.s];

function planPoint(ev) {
  const c = $("plan"), r = c.getBoundingClientRect();
  return fromPlan([((ev.clientX - r.left) / r.width) * c.width, ((ev.clientY - r.top) / r.height) * c.height]);
}

function path(g, pts) {
  g.beginPath();
  pts.forEach((q, i) => { const [u, v] = toPlan(q); if (i) g.lineTo(u, v); else g.moveTo(u, v); });
  g.closePath();
}

function handleOf(p, pose) {
  const [x, y, yaw] = pose || [p.pos_m[0], p.pos_m[1], p.yaw_rad];
  const r = p.size_m[1] / 2 + 0.25;
  return [x - Math.sin(yaw) * r, y + Math.cos(yaw) * r];
}

function drawPlan() {
  const c = $("plan"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  if (!S) return;
  planFrame();
  g.fillStyle = "#ece6da";
  path(g, S.floor.exterior);
  g.fill();
  for (const h of S.floor.holes) { g.fillStyle = "#fff"; path(g, h); g.fill(); }
  const ext = S.floor.exterior;
  ext.forEach((a, i) => {
    const b = ext[(i + 1) % ext.length], wall = S.floor.edge_types[i] === "wall";
    g.strokeStyle = wall ? "#333" : "#aaa";
    g.lineWidth = wall ? 4 : 1;
    g.setLineDash(wall ? [] : [5, 4]);
    g.beginPath(); g.moveTo(...toPlan(a)); g.lineTo(...toPlan(b)); g.stroke();
  });
  g.setLineDash([]);
  for (const z of S.floor.forbidden) { g.fillStyle = "rgba(200,0,0,0.15)"; path(g, z); g.fill(); }
  if (S.board) { g.strokeStyle = "#777"; g.lineWidth = 1; path(g, S.board); g.stroke(); }
  const live = livePoses();
  const bad = new Set(S.collisions.flat());
  const order = S.pieces.slice().sort((a, b) => a.pos_m[2] - b.pos_m[2]);
  for (const p of order) {
    const pose = live[p.id], fp = corners(p, pose);
    g.fillStyle = p.color;
    g.globalAlpha = p.support === "floor" ? 0.85 : 0.95;
    path(g, fp); g.fill();
    g.globalAlpha = 1;
    g.strokeStyle = p.id === selected ? "#00b0ff" : bad.has(p.id) ? "#d00" : "#333";
    g.lineWidth = p.id === selected || bad.has(p.id) ? 2.5 : 1;
    path(g, fp); g.stroke();
    if (p.support === "floor") {
      const [x, y, yaw] = pose || [p.pos_m[0], p.pos_m[1], p.yaw_rad];
      const f = [x - Math.sin(yaw) * p.size_m[1] / 2, y + Math.cos(yaw) * p.size_m[1] / 2];
      g.strokeStyle = "#fff"; g.lineWidth = 2;
      g.beginPath(); g.moveTo(...toPlan([x, y])); g.lineTo(...toPlan(f)); g.stroke();
      g.fillStyle = "#111"; g.font = "11px system-ui, sans-serif"; g.textAlign = "center";
      const [u, v] = toPlan([x, y]);
      g.fillText(p.id, u, v - 4);
    }
    if (p.id === selected && p.support === "floor") {
      const [hu, hv] = toPlan(handleOf(p, pose));
      g.fillStyle = "#00b0ff";
      g.beginPath(); g.arc(hu, hv, 6, 0, 2 * Math.PI); g.fill();
    }
  }
}

function pickOnPlan(q) {
  const order = S.pieces.slice().sort((a, b) => b.pos_m[2] - a.pos_m[2] || area(corners(a)) - area(corners(b)));
  return order.find((p) => inside(corners(p), q)) || null;
}

// --- dragging -----------------------------------------------------------------------------

function startDrag(view, ev) {
  if (!S || ev.button !== 0) return;
  let p = null, mode = "move", start = null;
  if (view === "plan") {
    const q = planPoint(ev);
    const sel = selected && piece(selected);
    if (sel && sel.support === "floor") {
      const [hu, hv] = toPlan(handleOf(sel)), [u, v] = toPlan(q);
      if (Math.hypot(hu - u, hv - v) < 9) { p = sel; mode = "turn"; }
    }
    if (!p) p = pickOnPlan(q);
    start = q;
  } else {
    const px = pixelOf(ev);
    p = pickOnPhoto(px);
    if (p) start = unproject(px[0], px[1], p.pos_m[2]);
  }
  selected = p ? p.id : null;
  drag = p && start ? { id: p.id, view, mode, start, base: [p.pos_m[0], p.pos_m[1], p.yaw_rad], pose: null, moved: false } : null;
  if (drag) drag.pose = drag.base.slice();
  ev.preventDefault();
  draw();
}

function moveDrag(ev) {
  if (!drag) return;
  const p = piece(drag.id);
  let q;
  if (drag.view === "plan") q = planPoint(ev);
  else { const px = pixelOf(ev); q = unproject(px[0], px[1], p.pos_m[2]); }
  if (!q) return;
  if (drag.mode === "turn") {
    drag.pose = [drag.base[0], drag.base[1], Math.atan2(q[1] - drag.base[1], q[0] - drag.base[0]) - Math.PI / 2];
  } else {
    drag.pose = [drag.base[0] + q[0] - drag.start[0], drag.base[1] + q[1] - drag.start[1], drag.base[2]];
  }
  drag.moved = Math.hypot(drag.pose[0] - drag.base[0], drag.pose[1] - drag.base[1]) > 1e-3 || Math.abs(drag.pose[2] - drag.base[2]) > 1e-3;
  draw();
}

function endDrag() {
  if (!drag) return;
  const d = drag;
  drag = null;
  if (d.moved) {
    say(`re-solving with ${d.id} pinned…`, false);
    act("api/drop", { id: d.id, xy_m: [d.pose[0], d.pose[1]], yaw_rad: d.pose[2] }, (r) => `moved ${r.moved.join(", ") || "nothing"}`);
  }
  draw();
}

function turn(sign, step) {
  const p = selected && piece(selected);
  if (!p) { say("select a piece first", true); return; }
  act("api/drop", { id: p.id, xy_m: [p.pos_m[0], p.pos_m[1]], yaw_rad: p.yaw_rad + sign * step }, () => `turned ${p.id}`);
}

function remove() {
  if (!selected) { say("select a piece first", true); return; }
  act("api/delete", { id: selected }, (r) => `removed ${r.removed.join(", ")}`);
}

// --- the rest of the page ------------------------------------------------------------------

function draw() { drawPhoto(); drawPlan(); selectedInfo(); }

function selectedInfo() {
  const p = selected && piece(selected);
  $("selected").textContent = p
    ? `${p.id} (${p.class}) at (${p.pos_m[0].toFixed(2)}, ${p.pos_m[1].toFixed(2)}) m, ${(p.yaw_rad * 180 / Math.PI).toFixed(0)}°, on ${p.support}`
    : "";
}

function fillList(el, lines, none) {
  el.replaceChildren();
  if (!lines.length) { const li = document.createElement("li"); li.className = "none"; li.textContent = none; el.append(li); }
  for (const t of lines) { const li = document.createElement("li"); li.textContent = t; el.append(li); }
}

function lists() {
  fillList($("unmet"), S.unmet, S.constraints_checked ? `all ${S.constraints.length} met` : "not checked: the furniture list was not found (start with --furniture)");
  fillList($("problems"), S.problems, "none: no overlaps, everything on the floor");
}

function buttons() {
  $("undo").disabled = !S.can_undo;
  $("redo").disabled = !S.can_redo;
  $("save").textContent = S.saved ? "Saved" : "Save";
}

function setup() {
  const ov = $("photo-overlay"), pl = $("plan");
  ov.addEventListener("pointerdown", (e) => { ov.setPointerCapture(e.pointerId); startDrag("photo", e); });
  pl.addEventListener("pointerdown", (e) => { pl.setPointerCapture(e.pointerId); startDrag("plan", e); });
  for (const el of [ov, pl]) {
    el.addEventListener("pointermove", moveDrag);
    el.addEventListener("pointerup", endDrag);
    el.addEventListener("pointercancel", () => { drag = null; draw(); });
  }
  $("undo").onclick = () => act("api/undo", {}, () => "undone");
  $("redo").onclick = () => act("api/redo", {}, () => "redone");
  $("rot-left").onclick = () => turn(+1, STEP_RAD);
  $("rot-right").onclick = () => turn(-1, STEP_RAD);
  $("delete").onclick = remove;
  $("add").onclick = () => act("api/add", { class: $("catalogue").value }, (r) => `added ${r.added}`);
  $("save").onclick = () => {
    say("saving at full resolution…", false);
    act("api/save", {}, (r) => `saved ${r.save.written.length} files in ${r.save.seconds} s`);
  };
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "SELECT") return;
    const step = e.shiftKey ? Math.PI / 36 : STEP_RAD;
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === "z") { e.preventDefault(); act(e.shiftKey ? "api/redo" : "api/undo", {}); }
    else if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === "y") { e.preventDefault(); act("api/redo", {}); }
    else if (e.key === "[" || e.key === "{") turn(+1, step);
    else if (e.key === "]" || e.key === "}") turn(-1, step);
    else if (e.key === "Delete" || e.key === "Backspace") { e.preventDefault(); remove(); }
    else if (e.key === "Escape") { selected = null; drag = null; draw(); }
  });
  window.addEventListener("resize", draw);
  api("api/state").then((d) => {
    const sel = $("catalogue");
    for (const c of d.catalogue) { const o = document.createElement("option"); o.value = c; o.textContent = c; sel.append(o); }
    setState(d);
    sizeOverlay();
    say(`editing ${d.pieces.length} pieces` + (d.furniture ? ` of ${d.furniture}` : ""), false);
  }).catch((e) => say(e.message, true));
}

document.addEventListener("DOMContentLoaded", setup);
