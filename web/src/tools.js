// The tools under the mouse: paint (with the wide brush and the mirror), feature line,
// eraser, eyedropper; and the mirror plane.
import * as THREE from 'three';
import { buildStrokeOverlay, strokeVisible } from './overlays.js';
import { closestSurfacePoint, pick, pointPosition, scribblePoint, surfaceScribblePoint, triangleVertices, vertexPosition, worldPerPixel } from './picking.js';
import { requestRender } from './scene.js';
import { message } from './status.js';
import { FEATURE_COLOR, app, view } from './state.js';
import { change, refreshLabels } from './sync.js';

// ---------------------------------------------------------------- mirror plane

const AXES = ['x', 'y', 'z'];

/// How far the mesh is from its mirror image across the plane `axis = offset`: the mean
/// distance from mirrored vertices (an even sample) to the surface, over the box diagonal.
function mirrorError(axis, offset) {
  const p = app.geometry.positions, n = app.geometry.V, k = AXES.indexOf(axis);
  const step = Math.max(1, Math.floor(n / 1500));
  let sum = 0, count = 0;
  const q = new THREE.Vector3();
  for (let v = 0; v < n; v += step) {
    q.set(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
    q.setComponent(k, 2 * offset - q.getComponent(k));
    const hit = closestSurfacePoint(q);
    if (hit) { sum += hit.distance; ++count; }
  }
  return count ? sum / count / view.bboxDiagonal : Infinity;
}

/// The best of the three axis planes through the box centre, when the mesh is near-symmetric
/// across it (mean mirror error under 0.5% of the diagonal); null otherwise.
export function findMirrorPlane() {
  const c = view.mesh.geometry.boundingBox.getCenter(new THREE.Vector3());
  let best = null;
  for (const axis of AXES) {
    const offset = c[axis], error = mirrorError(axis, offset);
    if (!best || error < best.error) best = { axis, offset, error };
  }
  return best && best.error < 0.005 ? best : null;
}

/// Sets the mirror mode ('off' | 'auto' | 'x' | 'y' | 'z'); returns the plane (or null).
export function setMirror(mode) {
  app.mirror = mode;
  if (mode === 'off' || !view.mesh) app.mirrorPlane = null;
  else if (mode === 'auto') {
    app.mirrorPlane = findMirrorPlane();
    message(app.mirrorPlane ? `mirror plane ${app.mirrorPlane.axis} = ${app.mirrorPlane.offset.toPrecision(4)} (error ${(100 * app.mirrorPlane.error).toFixed(2)}%)`
      : 'no mirror plane found: the mesh is not symmetric across x, y or z (choose one)', !app.mirrorPlane);
  } else {
    const c = view.mesh.geometry.boundingBox.getCenter(new THREE.Vector3());
    app.mirrorPlane = { axis: mode, offset: c[mode], error: mirrorError(mode, c[mode]) };
    message(`mirror plane ${mode} = ${c[mode].toPrecision(4)}`);
  }
  return app.mirrorPlane;
}

/// A line mirrored across the plane, each point snapped onto the surface.
function mirrorLine(points) {
  const { axis, offset } = app.mirrorPlane, k = AXES.indexOf(axis);
  const out = [];
  for (const p of points) {
    const x = pointPosition(p);
    if (!x) continue;
    x.setComponent(k, 2 * offset - x.getComponent(k));
    const hit = closestSurfacePoint(x);
    if (hit) out.push(surfaceScribblePoint(hit.point, hit.triangle));
  }
  return out;
}

// ---------------------------------------------------------------- painting

let stroke = null;  // the drag in progress

function startStroke(e, hit) {
  stroke = { tool: app.tool, lines: [[scribblePoint(hit)]], last: hit, lastScreen: [e.clientX, e.clientY],
    side: [[], []], sideLast: [null, null] };
  app.drawing = true;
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
  const jumpLimit = (h, prev) => Math.max(8 * Math.hypot(dx, dy) * worldPerPixel(h.distance), view.bboxDiagonal * 0.01)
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
  const { scene } = view;
  if (view.live) { scene.remove(view.live); view.live.geometry.dispose(); }
  const pts = [];
  for (const line of [...stroke.lines, ...stroke.side[0], ...stroke.side[1]]) for (const p of line) {
    const x = pointPosition(p);
    if (x) pts.push(x);
  }
  const g = new THREE.BufferGeometry().setFromPoints(pts);
  const color = stroke.tool === 'feature' ? FEATURE_COLOR : app.color;
  view.live = new THREE.Points(g, new THREE.PointsMaterial({ color: new THREE.Color(color), size: Math.max(3, app.brush / 2),
    sizeAttenuation: false, depthTest: false }));
  view.live.renderOrder = 5;
  scene.add(view.live);
  requestRender();
}

function finishStroke() {
  if (view.live) { view.scene.remove(view.live); view.live.geometry.dispose(); view.live = null; }
  let lines = [...stroke.lines, ...stroke.side[0], ...stroke.side[1]].filter((l) => l.length > 0);
  const tool = stroke.tool, color = app.color;
  stroke = null;
  app.drawing = false;
  requestRender();
  if (!lines.length) return;
  if (app.mirrorPlane && tool === 'paint') lines = lines.concat(lines.map(mirrorLine).filter((l) => l.length > 0));
  const n = lines.length;
  change((s) => {
    s.feature_lines = s.feature_lines || [];
    if (tool === 'feature') for (const points of lines) s.feature_lines.push({ points });
    else for (const points of lines) s.strokes.push({ color, points });
    return s;
  }, tool === 'feature' ? 'feature line added' : `stroke added${n > 1 ? ` (${n} lines)` : ''}`);
}

// ---------------------------------------------------------------- eraser and eyedropper

let erasing = false;

function eraseAt(hit) {
  const radius = Math.max(app.brush, 4) * worldPerPixel(hit.distance);
  let changed = false;
  const near = (points) => points.some((p) => { const x = pointPosition(p); return x && x.distanceTo(hit.point) <= radius; });
  app.scribbles.strokes.forEach((s, i) => { if (strokeVisible(s, i) && near(s.points)) { app.erased.add('s' + i); changed = true; } });
  (app.scribbles.feature_lines || []).forEach((l, i) => { if (!app.erased.has('f' + i) && near(l.points)) { app.erased.add('f' + i); changed = true; } });
  if (changed) buildStrokeOverlay();
}

function finishErase() {
  if (!app.erased.size) return;
  // The erased lines by content: the edit still removes them if another page changed the list.
  const json = (x) => JSON.stringify(x);
  const strokes = new Set(app.scribbles.strokes.filter((_, i) => app.erased.has('s' + i)).map(json));
  const lines = new Set((app.scribbles.feature_lines || []).filter((_, i) => app.erased.has('f' + i)).map(json));
  const n = app.erased.size;
  change((s) => {
    s.strokes = s.strokes.filter((x) => !strokes.has(json(x)));
    s.feature_lines = (s.feature_lines || []).filter((x) => !lines.has(json(x)));
    return s;
  }, `${n} erased`);
}

const hexRGB = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
const toHex = (rgb) => '#' + rgb.map((x) => Math.round(THREE.MathUtils.clamp(x, 0, 255)).toString(16).padStart(2, '0')).join('');

/// The color under the cursor as a stroke color: the leading label of the nearest corner (not
/// the blended shade, which is no stroke's color); the nearest stroke color to the shade when
/// labels are unknown; the shade itself when there are no strokes.
async function pickColor(hit) {
  if (!app.colorBytes) return;
  const vs = triangleVertices(hit.triangle);
  const bary = new THREE.Triangle(...vs.map((v) => vertexPosition(v))).getBarycoord(hit.point, new THREE.Vector3());
  const w = [bary.x, bary.y, bary.z];
  const nearest = vs[w.indexOf(Math.max(...w))];
  const shade = [0, 1, 2].map((k) => vs.reduce((acc, v, i) => acc + w[i] * app.colorBytes[3 * v + k], 0));
  const labelColors = (app.status && app.status.label_colors) || [];
  let color = toHex(shade);
  if (labelColors.length) {
    if (app.labelsVersion !== app.status.version) await refreshLabels();
    const l = app.labels ? app.labels[nearest] : -1;
    if (l >= 0 && l < labelColors.length) color = labelColors[l];
    else {
      const d = (c) => hexRGB(c).reduce((acc, x, k) => acc + (x - shade[k]) ** 2, 0);
      color = labelColors.reduce((a, b) => (d(b) < d(a) ? b : a));
    }
  }
  app.setColor(color);
  message(`picked ${app.color}`);
}

// ---------------------------------------------------------------- pointer

export function initPointer() {
  const { canvas, controls } = view;
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    if (controls.begin(e)) return;
    if (e.button !== 0) return;
    const hit = pick(e.clientX, e.clientY);
    if (!hit) {
      message(app.tool === 'eyedropper' || e.altKey ? 'click on the mesh to pick a color'
        : 'start on the mesh: a drag that begins off the surface paints nothing (right-drag orbits)', true);
      app.lastError = null;
      return;
    }
    if (app.tool === 'eyedropper' || e.altKey) return pickColor(hit);
    if (app.tool === 'eraser') { erasing = true; app.drawing = true; return eraseAt(hit); }
    startStroke(e, hit);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (controls.move(e)) return;
    const hit = pick(e.clientX, e.clientY);
    const { cursor } = view;
    if (cursor) {
      cursor.visible = !!hit;
      if (hit) {
        const r = Math.max(app.brush / 2, 2) * worldPerPixel(hit.distance);
        cursor.position.copy(hit.point);
        cursor.quaternion.copy(view.camera.quaternion);
        cursor.scale.setScalar(r);
      }
      requestRender();
    }
    if (stroke) extendStroke(e);
    else if (erasing && hit) eraseAt(hit);
  });
  const up = () => {
    if (controls.end()) return;
    if (stroke) finishStroke();
    if (erasing) { erasing = false; app.drawing = false; finishErase(); }
  };
  canvas.addEventListener('pointerup', up);
  canvas.addEventListener('pointercancel', up);
  canvas.addEventListener('pointerleave', () => { if (view.cursor) { view.cursor.visible = false; requestRender(); } });
}
