// polychrome — the browser app: paint color scribbles on the mesh, the server propagates them
// (Leifman & Tal 2012) and the colors come back after each stroke.
import * as THREE from 'three';
import { acceleratedRaycast, computeBoundsTree } from 'three-mesh-bvh';
import { decodeGeometry, getBinary, getJSON, post, sendJSON } from './api.js';
import { ViewControls } from './controls.js';

THREE.BufferGeometry.prototype.computeBoundsTree = computeBoundsTree;
THREE.Mesh.prototype.raycast = acceleratedRaycast;

const $ = (id) => document.getElementById(id);
const PALETTE = ['#e6194b', '#3cb44b', '#ffe119', '#4363d8', '#f58231', '#911eb4', '#46f0f0', '#f032e6',
  '#bcf60c', '#fabebe', '#008080', '#9a6324', '#ffffff', '#000000'];

// ---------------------------------------------------------------- state

const app = {
  tool: 'paint',
  color: PALETTE[0],
  brush: 6,
  scribbles: { format: 'polychrome-scribbles', version: 1, strokes: [], feature_lines: [] },
  status: null,
  geometry: null,          // decoded /api/geometry
  firstTriangle: null,     // Int32Array #F: the face's first (fan) triangle
  colorBytes: null,        // Uint8Array #V×3, the server's colors
  colorsVersion: -1,
  strokesVersion: 0,       // bumps whenever the overlay is rebuilt
  busy: Promise.resolve(), // changes are sent one after the other
  erased: new Set(),       // stroke keys hidden during an eraser drag
  lastError: null,
};
window.polychrome = app;   // for the browser tests and the curious

// ---------------------------------------------------------------- scene

const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.outputColorSpace = THREE.SRGBColorSpace;
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x30343b);
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
scene.add(camera);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404048, 0.9));
const key = new THREE.DirectionalLight(0xffffff, 1.9);
key.position.set(-0.6, 0.8, 1.0);   // attached to the camera: the relief reads from every side
camera.add(key);
const fill = new THREE.DirectionalLight(0xffffff, 0.45);
fill.position.set(0.8, -0.3, 0.4);
camera.add(fill);

let mesh = null, strokeOverlay = null, cursor = null, valleyOverlay = null, live = null;
let bboxDiagonal = 1;
const controls = new ViewControls(camera, canvas, () => requestRender());

let renderQueued = false;
function requestRender() {
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => {
    renderQueued = false;
    const dist = camera.position.distanceTo(controls.target);
    camera.near = Math.max(dist - 3 * controls.radius, dist * 0.002);
    camera.far = dist + 3 * controls.radius;
    camera.updateProjectionMatrix();
    renderer.render(scene, camera);
  });
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (!w || !h) return;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  requestRender();
}
new ResizeObserver(resize).observe(canvas);

// sRGB bytes → linear floats (three.js shades in linear space and encodes the output as sRGB).
const SRGB_TO_LINEAR = new Float32Array(256).map((_, i) => {
  const c = i / 255;
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
});

function buildMesh(g) {
  const geom = new THREE.BufferGeometry();
  geom.setAttribute('position', new THREE.BufferAttribute(g.positions, 3));
  // The index is a copy and the bounds tree is indirect: three-mesh-bvh's default build reorders
  // the index in place, which would permute app.geometry.triangles against triangleFace. With
  // `indirect: true` every hit's faceIndex is the server's triangle id.
  geom.setIndex(new THREE.BufferAttribute(g.triangles.slice(), 1));
  geom.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * g.V).fill(SRGB_TO_LINEAR[128]), 3));
  geom.computeVertexNormals();
  geom.computeBoundingSphere();
  geom.computeBoundingBox();
  geom.computeBoundsTree({ indirect: true });
  const material = new THREE.MeshStandardMaterial({
    vertexColors: true, roughness: 0.75, metalness: 0.0, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  });
  mesh = new THREE.Mesh(geom, material);
  scene.add(mesh);
  const first = new Int32Array(g.F).fill(-1);
  for (let t = 0; t < g.T; ++t) if (first[g.triangleFace[t]] < 0) first[g.triangleFace[t]] = t;
  app.firstTriangle = first;
  bboxDiagonal = geom.boundingBox.min.distanceTo(geom.boundingBox.max) || 1;
  resize();
  const box = geom.boundingBox;
  controls.frame(box.getCenter(new THREE.Vector3()), geom.boundingSphere.radius, box.getSize(new THREE.Vector3()));

  cursor = new THREE.Mesh(new THREE.RingGeometry(0.8, 1, 32),
    new THREE.MeshBasicMaterial({ color: 0xffffff, depthTest: false, transparent: true, opacity: 0.8 }));
  cursor.visible = false;
  cursor.renderOrder = 10;
  scene.add(cursor);
}

function applyColors(bytes, version) {
  const attr = mesh.geometry.getAttribute('color');
  const a = attr.array;
  for (let i = 0; i < a.length; ++i) a[i] = SRGB_TO_LINEAR[bytes[i]];
  attr.needsUpdate = true;
  app.colorBytes = bytes;
  app.colorsVersion = version;
  requestRender();
}

async function refreshColors() {
  const { buffer, version } = await getBinary('/api/colors');
  applyColors(new Uint8Array(buffer), version);
}

// ---------------------------------------------------------------- surface points

const raycaster = new THREE.Raycaster();
raycaster.firstHitOnly = true;
const ndc = new THREE.Vector2();

function pick(clientX, clientY) {
  if (!mesh) return null;
  const r = canvas.getBoundingClientRect();
  ndc.set(((clientX - r.left) / r.width) * 2 - 1, -((clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObject(mesh, false)[0];
  if (!hit) return null;
  return { point: hit.point.clone(), triangle: hit.faceIndex, normal: hit.face.normal.clone(), distance: hit.distance };
}

function triangleVertices(t) {
  const tri = app.geometry.triangles;
  return [tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]];
}

function vertexPosition(v, out = new THREE.Vector3()) {
  const p = app.geometry.positions;
  return out.set(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
}

/// A hit as a scribble point: {"face", "bary"} in the input face (its first three vertices are
/// its first fan triangle's); a point on another fan triangle of a polygon is sent as a position.
function scribblePoint(hit) {
  const f = app.geometry.triangleFace[hit.triangle];
  if (app.firstTriangle[f] !== hit.triangle) return { position: [hit.point.x, hit.point.y, hit.point.z] };
  const [a, b, c] = triangleVertices(hit.triangle).map((v) => vertexPosition(v));
  const bary = new THREE.Triangle(a, b, c).getBarycoord(hit.point, new THREE.Vector3());
  let w = [Math.max(0, bary.x), Math.max(0, bary.y), Math.max(0, bary.z)];
  const s = w[0] + w[1] + w[2] || 1;
  w = w.map((x) => Math.round((x / s) * 1e6) / 1e6);
  w[2] = Math.max(0, Math.round((1 - w[0] - w[1]) * 1e6) / 1e6);
  return { face: f, bary: w };
}

const snapped = new WeakMap();  // position point → its closest surface point

/// World position of a scribble point (for the overlay and the eraser); `normal`, when given,
/// receives the surface normal there (zero for a free position).
function pointPosition(p, normal = null) {
  if (normal) normal.set(0, 0, 0);
  if (p.position) {
    // The server snaps a free position to the closest surface point: show it there too.
    let snap = snapped.get(p);
    if (!snap) {
      const hit = mesh && mesh.geometry.boundsTree.closestPointToPoint(new THREE.Vector3(...p.position));
      snap = hit ? { point: hit.point.clone(), triangle: hit.faceIndex } : { point: new THREE.Vector3(...p.position) };
      snapped.set(p, snap);
    }
    if (normal && snap.triangle !== undefined) {
      const [a, b, c] = triangleVertices(snap.triangle).map((v) => vertexPosition(v));
      new THREE.Triangle(a, b, c).getNormal(normal);
    }
    return snap.point.clone();
  }
  if (p.vertex !== undefined) {
    if (normal && mesh) normal.fromBufferAttribute(mesh.geometry.getAttribute('normal'), p.vertex);
    return vertexPosition(p.vertex);
  }
  const t = app.firstTriangle[p.face];
  if (t === undefined || t < 0) return null;
  const [a, b, c] = triangleVertices(t).map((v) => vertexPosition(v));
  if (normal) new THREE.Triangle(a, b, c).getNormal(normal);
  return a.multiplyScalar(p.bary[0]).addScaledVector(b, p.bary[1]).addScaledVector(c, p.bary[2]);
}

function worldPerPixel(distance) {
  return (2 * distance * Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2)) / (canvas.clientHeight || 1);
}

// ---------------------------------------------------------------- overlays

function hexToLinear(hex) { return new THREE.Color(hex); }  // Color() converts sRGB hex to linear

function buildStrokeOverlay() {
  if (strokeOverlay) {
    scene.remove(strokeOverlay);
    strokeOverlay.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  }
  strokeOverlay = new THREE.Group();
  strokeOverlay.visible = $('show-strokes').checked;
  const lift = bboxDiagonal * 0.002;
  const addLine = (points, color, dashed) => {
    // Lifted off the surface along its normal so the line is not buried in the mesh.
    const lifted = [], n = new THREE.Vector3();
    for (const p of points) {
      const x = pointPosition(p, n);
      if (x) lifted.push(x.addScaledVector(n, lift));
    }
    if (!lifted.length) return;
    const g = new THREE.BufferGeometry().setFromPoints(lifted);
    const col = hexToLinear(color);
    const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: col }));
    line.userData.color = color;
    strokeOverlay.add(line);
    const dots = new THREE.Points(g, new THREE.PointsMaterial({
      color: col, size: dashed ? 3 : 4, sizeAttenuation: false }));
    strokeOverlay.add(dots);
  };
  app.scribbles.strokes.forEach((s, i) => { if (!app.erased.has('s' + i)) addLine(s.points, s.color, false); });
  (app.scribbles.feature_lines || []).forEach((l, i) => { if (!app.erased.has('f' + i)) addLine(l.points, '#111111', true); });
  scene.add(strokeOverlay);
  app.strokesVersion++;
  requestRender();
}

async function refreshValleys() {
  if (!$('show-valleys').checked || !mesh) {
    if (valleyOverlay) valleyOverlay.visible = false;
    requestRender();
    return;
  }
  let reply;
  try {
    reply = await getJSON('/api/valleys');
  } catch (e) {
    if (e.status === 503) return;  // still preprocessing: asked again once ready
    throw e;
  }
  if (valleyOverlay) { scene.remove(valleyOverlay); valleyOverlay.geometry.dispose(); }
  const tris = reply.triangles;
  const pos = new Float32Array(9 * tris.length);
  const src = app.geometry.positions, tri = app.geometry.triangles;
  for (let i = 0; i < tris.length; ++i)
    for (let k = 0; k < 3; ++k) {
      const v = tri[3 * tris[i] + k];
      pos.set(src.subarray(3 * v, 3 * v + 3), 9 * i + 3 * k);
    }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  valleyOverlay = new THREE.Mesh(g, new THREE.MeshBasicMaterial({
    color: 0x0a1a60, transparent: true, opacity: 0.55, side: THREE.DoubleSide, depthWrite: false,
    polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -1 }));
  scene.add(valleyOverlay);
  requestRender();
}

// ---------------------------------------------------------------- status line

function fmtSeconds(s) { return s === undefined || s === null ? '–' : s < 1 ? `${(s * 1000).toFixed(0)} ms` : `${s.toFixed(2)} s`; }

function showStatus(st) {
  const previous = app.status;
  app.status = st;
  document.body.dataset.state = st.state;
  document.body.dataset.version = st.version;
  const m = st.mesh;
  const parts = [];
  if (st.state === 'preprocessing') {
    $('progress').value = st.progress || 0;
    parts.push(`preprocessing: ${st.stage} ${(100 * (st.progress || 0)).toFixed(0)}% (${fmtSeconds(st.timings.elapsed)})`);
  } else if (st.state === 'error') {
    parts.push(`preprocessing failed: ${st.error}`);
  } else {
    parts.push('ready');
  }
  parts.push(`${m.name}: ${m.vertices.toLocaleString()} vertices, ${m.faces.toLocaleString()} faces`);
  parts.push(`${st.strokes} strokes, ${st.feature_lines} feature lines, ${st.labels} colors`);
  if (st.uncolored_vertices && st.strokes) parts.push(`${st.uncolored_vertices} unreached`);
  if (st.state === 'ready') parts.push(`preprocess ${fmtSeconds(st.timings.preprocess)} · solve ${fmtSeconds(st.timings.solve)}`);
  parts.push(`${st.method} method`);
  if (st.solve_error) parts.push(`solve error: ${st.solve_error}`);
  if (st.session && st.session.save_error) parts.push(`NOT SAVED: ${st.session.save_error}`);
  $('status-text').textContent = parts.join(' · ');
  $('undo').disabled = !st.can_undo;
  $('redo').disabled = !st.can_redo;
  $('method').value = st.method;
  if (previous && previous.state === 'preprocessing' && st.state === 'ready') {
    refreshColors().catch(report);
    refreshValleys().catch(report);
  }
}

function message(text, isError = false) {
  const el = $('message');
  el.textContent = text;
  el.classList.toggle('error', isError);
}

function report(e) {
  app.lastError = e.message || String(e);
  message(app.lastError, true);
}

async function pollStatus() {
  try {
    const st = await getJSON('/api/status');
    showStatus(st);
    if (st.state === 'preprocessing') setTimeout(pollStatus, 250);
  } catch (e) {
    report(e);
    setTimeout(pollStatus, 1000);
  }
}

// ---------------------------------------------------------------- changes

/// Sends a change (a function returning the server's reply), then shows the new state.
function change(send, note) {
  app.busy = app.busy.then(async () => {
    try {
      const reply = await send();
      const { scribbles, ...status } = reply;
      const featureChanged = JSON.stringify(scribbles.feature_lines || []) !==
        JSON.stringify(app.scribbles.feature_lines || []);
      app.scribbles = scribbles;
      app.erased.clear();
      showStatus(status);
      buildStrokeOverlay();
      await refreshColors();
      if (featureChanged || note === 'method') await refreshValleys();
      message(note && note !== 'method' ? note : '');
      app.lastError = null;
    } catch (e) {
      app.erased.clear();
      buildStrokeOverlay();
      report(e);
    }
  });
  return app.busy;
}

function putScribbles(s, note) {
  return change(() => sendJSON('PUT', '/api/scribbles', s), note);
}

const undo = () => change(() => post('/api/undo'), 'undone');
const redo = () => change(() => post('/api/redo'), 'redone');

// ---------------------------------------------------------------- painting

let stroke = null;  // the drag in progress

function startStroke(e, hit) {
  stroke = { tool: app.tool, lines: [[scribblePoint(hit)]], last: hit, lastScreen: [e.clientX, e.clientY],
    side: [[], []], sideLast: [null, null] };
  updateLive();
}

/// Rays at ±brush/2 pixels across the motion make a wide brush (two more polylines).
function sideHits(e, dx, dy) {
  if (app.brush < 8 || stroke.tool !== 'paint') return [null, null];
  const len = Math.hypot(dx, dy) || 1;
  const nx = -dy / len, ny = dx / len, r = app.brush / 2;
  return [pick(e.clientX + nx * r, e.clientY + ny * r), pick(e.clientX - nx * r, e.clientY - ny * r)];
}

function extendStroke(e) {
  const [lx, ly] = stroke.lastScreen;
  const dx = e.clientX - lx, dy = e.clientY - ly;
  if (Math.hypot(dx, dy) < 3) return;
  const hit = pick(e.clientX, e.clientY);
  stroke.lastScreen = [e.clientX, e.clientY];
  const jumpLimit = (h, prev) => Math.max(8 * Math.hypot(dx, dy) * worldPerPixel(h.distance), bboxDiagonal * 0.01)
    >= h.point.distanceTo(prev.point);
  const current = stroke.lines[stroke.lines.length - 1];
  if (!hit) {
    if (current.length) stroke.lines.push([]);  // off the surface: the stroke continues as a new one
    stroke.last = null;
  } else {
    // A jump across a silhouette would walk over unrelated surface: start a new polyline.
    if (stroke.last && !jumpLimit(hit, stroke.last) && current.length) stroke.lines.push([]);
    stroke.lines[stroke.lines.length - 1].push(scribblePoint(hit));
    stroke.last = hit;
  }
  const sides = sideHits(e, dx, dy);
  for (let k = 0; k < 2; ++k) {
    const h = sides[k], lines = stroke.side[k];
    if (!h) { if (lines.length && lines[lines.length - 1].length) lines.push([]); stroke.sideLast[k] = null; continue; }
    if (!lines.length || (stroke.sideLast[k] && !jumpLimit(h, stroke.sideLast[k]))) lines.push([]);
    lines[lines.length - 1].push(scribblePoint(h));
    stroke.sideLast[k] = h;
  }
  updateLive();
}

function updateLive() {
  if (live) { scene.remove(live); live.geometry.dispose(); }
  const pts = [];
  for (const line of [...stroke.lines, ...stroke.side[0], ...stroke.side[1]]) for (const p of line) {
    const x = pointPosition(p);
    if (x) pts.push(x);
  }
  const g = new THREE.BufferGeometry().setFromPoints(pts);
  const color = stroke.tool === 'feature' ? '#111111' : app.color;
  live = new THREE.Points(g, new THREE.PointsMaterial({ color: hexToLinear(color), size: Math.max(3, app.brush / 2),
    sizeAttenuation: false, depthTest: false }));
  live.renderOrder = 5;
  scene.add(live);
  requestRender();
}

function finishStroke() {
  if (live) { scene.remove(live); live.geometry.dispose(); live = null; }
  const lines = [...stroke.lines, ...stroke.side[0], ...stroke.side[1]].filter((l) => l.length > 0);
  const tool = stroke.tool;
  stroke = null;
  requestRender();
  if (!lines.length) return;
  const s = structuredClone(app.scribbles);
  s.feature_lines = s.feature_lines || [];
  if (tool === 'feature') for (const points of lines) s.feature_lines.push({ points });
  else for (const points of lines) s.strokes.push({ color: app.color, points });
  const n = lines.length;
  putScribbles(s, tool === 'feature' ? `feature line added` : `stroke added${n > 1 ? ` (${n} lines)` : ''}`);
}

// ---------------------------------------------------------------- eraser and eyedropper

function eraseAt(hit) {
  const radius = Math.max(app.brush, 4) * worldPerPixel(hit.distance);
  let changed = false;
  const near = (points) => points.some((p) => { const x = pointPosition(p); return x && x.distanceTo(hit.point) <= radius; });
  app.scribbles.strokes.forEach((s, i) => { if (!app.erased.has('s' + i) && near(s.points)) { app.erased.add('s' + i); changed = true; } });
  (app.scribbles.feature_lines || []).forEach((l, i) => { if (!app.erased.has('f' + i) && near(l.points)) { app.erased.add('f' + i); changed = true; } });
  if (changed) buildStrokeOverlay();
}

function finishErase() {
  if (!app.erased.size) return;
  const s = structuredClone(app.scribbles);
  const n = app.erased.size;
  s.strokes = s.strokes.filter((_, i) => !app.erased.has('s' + i));
  s.feature_lines = (s.feature_lines || []).filter((_, i) => !app.erased.has('f' + i));
  putScribbles(s, `${n} erased`);
}

function toHex(r, g, b) { return '#' + [r, g, b].map((x) => Math.round(x).toString(16).padStart(2, '0')).join(''); }

function pickColor(hit) {
  if (!app.colorBytes) return;
  const [a, b, c] = triangleVertices(hit.triangle);
  const bary = new THREE.Triangle(vertexPosition(a), vertexPosition(b), vertexPosition(c))
    .getBarycoord(hit.point, new THREE.Vector3());
  const w = [bary.x, bary.y, bary.z], vs = [a, b, c];
  const rgb = [0, 1, 2].map((k) => vs.reduce((acc, v, i) => acc + w[i] * app.colorBytes[3 * v + k], 0));
  setColor(toHex(...rgb.map((x) => THREE.MathUtils.clamp(x, 0, 255))));
  message(`picked ${app.color}`);
}

// ---------------------------------------------------------------- pointer

app.debug = { renderer, scene, camera, pick: (x, y) => pick(x, y),
  strokeLines: () => strokeOverlay.children.filter((o) => o.isLine).map((o) => ({ color: o.userData.color,
    points: Array.from({ length: o.geometry.attributes.position.count }, (_, i) => [0, 1, 2].map((k) => o.geometry.attributes.position.array[3 * i + k])) })),
  valleyPositions: () => (valleyOverlay && valleyOverlay.visible ? Array.from(valleyOverlay.geometry.attributes.position.array) : []),
};

canvas.addEventListener('pointerdown', (e) => {
  canvas.setPointerCapture(e.pointerId);
  if (controls.begin(e)) return;
  if (e.button !== 0) return;
  const hit = pick(e.clientX, e.clientY);
  if (!hit) return;
  if (app.tool === 'eyedropper' || e.altKey) return pickColor(hit);
  if (app.tool === 'eraser') { app.erasing = true; return eraseAt(hit); }
  startStroke(e, hit);
});

canvas.addEventListener('pointermove', (e) => {
  if (controls.move(e)) return;
  const hit = pick(e.clientX, e.clientY);
  if (cursor) {
    cursor.visible = !!hit;
    if (hit) {
      const r = Math.max(app.brush / 2, 2) * worldPerPixel(hit.distance);
      cursor.position.copy(hit.point);
      cursor.quaternion.copy(camera.quaternion);
      cursor.scale.setScalar(r);
    }
    requestRender();
  }
  if (stroke) extendStroke(e);
  else if (app.erasing && hit) eraseAt(hit);
});

function pointerUp() {
  if (controls.end()) return;
  if (stroke) finishStroke();
  if (app.erasing) { app.erasing = false; finishErase(); }
}
canvas.addEventListener('pointerup', pointerUp);
canvas.addEventListener('pointercancel', pointerUp);
canvas.addEventListener('pointerleave', () => { if (cursor) { cursor.visible = false; requestRender(); } });

// ---------------------------------------------------------------- toolbar

function setTool(t) {
  app.tool = t;
  for (const b of document.querySelectorAll('.tool')) b.classList.toggle('active', b.dataset.tool === t);
  canvas.style.cursor = t === 'eyedropper' ? 'copy' : 'crosshair';
}

function setColor(c) {
  app.color = c.toLowerCase();
  $('color').value = app.color;
  for (const s of document.querySelectorAll('.swatch')) s.classList.toggle('active', s.dataset.color === app.color);
  if (app.tool === 'eyedropper' || app.tool === 'eraser' || app.tool === 'feature') setTool('paint');
}

function setBrush(n) {
  app.brush = THREE.MathUtils.clamp(n, 1, 40);
  $('brush').value = app.brush;
  $('brush-value').textContent = app.brush;
}

for (const c of PALETTE) {
  const b = document.createElement('button');
  b.className = 'swatch';
  b.style.background = c;
  b.dataset.color = c;
  b.title = c;
  b.addEventListener('click', () => setColor(c));
  $('palette').appendChild(b);
}
for (const b of document.querySelectorAll('.tool')) b.addEventListener('click', () => setTool(b.dataset.tool));
$('color').addEventListener('input', (e) => setColor(e.target.value));
$('brush').addEventListener('input', (e) => setBrush(Number(e.target.value)));
$('undo').addEventListener('click', undo);
$('redo').addEventListener('click', redo);
$('show-strokes').addEventListener('change', () => { if (strokeOverlay) strokeOverlay.visible = $('show-strokes').checked; requestRender(); });
$('show-valleys').addEventListener('change', () => refreshValleys().catch(report));
$('method').addEventListener('change', (e) => change(() => sendJSON('PUT', '/api/method', { method: e.target.value }), 'method'));
$('download-scribbles').addEventListener('click', async () => {
  const text = JSON.stringify(app.scribbles, null, 1);
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type: 'application/json' }));
  a.download = `${app.status ? app.status.mesh.name : 'mesh'}.scribbles.json`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
});
$('load-scribbles').addEventListener('change', async (e) => {
  const file = e.target.files[0];
  e.target.value = '';
  e.target.blur();  // the shortcuts work again at once
  if (!file) return;
  const text = await file.text();
  change(() => sendJSON('PUT', '/api/scribbles', text), `loaded ${file.name}`);
});

window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
  const k = e.key.toLowerCase();
  if ((e.ctrlKey || e.metaKey) && k === 'z') { e.preventDefault(); (e.shiftKey ? redo : undo)(); return; }
  if ((e.ctrlKey || e.metaKey) && k === 'y') { e.preventDefault(); redo(); return; }
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (k === 'p') setTool('paint');
  else if (k === 'f') setTool('feature');
  else if (k === 'e') setTool('eraser');
  else if (k === 'i') setTool('eyedropper');
  else if (k === '[') setBrush(app.brush - 1);
  else if (k === ']') setBrush(app.brush + 1);
});

// ---------------------------------------------------------------- start

async function start() {
  setColor(PALETTE[0]);
  setTool('paint');
  setBrush(6);
  try {
    const [geomBin, st, scribbles] = await Promise.all([
      getBinary('/api/geometry'), getJSON('/api/status'), getJSON('/api/scribbles')]);
    app.geometry = decodeGeometry(geomBin.buffer);
    buildMesh(app.geometry);
    resize();
    app.scribbles = scribbles;
    showStatus(st);
    buildStrokeOverlay();
    await refreshColors();
    if (st.state === 'preprocessing') pollStatus();
    app.loaded = true;
    document.body.dataset.loaded = '1';
  } catch (e) {
    report(e);
  }
}
start();
