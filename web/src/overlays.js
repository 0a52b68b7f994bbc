// What is drawn over the mesh: the strokes and feature lines (lifted off the surface), the
// selected stroke, and the valleys.
import * as THREE from 'three';
import { getJSON } from './api.js';
import { pointPosition } from './picking.js';
import { requestRender } from './scene.js';
import { $, FEATURE_COLOR, app, strokeKey, view } from './state.js';

export function strokeVisible(s, i) {
  return !app.erased.has('s' + i) && !app.hiddenColors.has(s.color) && !app.hiddenStrokes.has(strokeKey(s));
}

export function buildStrokeOverlay() {
  const { scene } = view;
  if (view.strokeOverlay) {
    scene.remove(view.strokeOverlay);
    view.strokeOverlay.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  }
  const group = new THREE.Group();
  group.visible = $('show-strokes').checked;
  const lift = view.bboxDiagonal * 0.002;
  const addLine = (points, color, kind, selected) => {
    // Lifted off the surface along its normal so the line is not buried in the mesh.
    const lifted = [], n = new THREE.Vector3();
    for (const p of points) {
      const x = pointPosition(p, n);
      if (x) lifted.push(x.addScaledVector(n, lift));
    }
    if (!lifted.length) return;
    const g = new THREE.BufferGeometry().setFromPoints(lifted);
    const col = new THREE.Color(color);  // Color() converts sRGB hex to linear
    const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: col }));
    line.userData = { color, kind };
    group.add(line);
    group.add(new THREE.Points(g, new THREE.PointsMaterial({
      color: selected ? new THREE.Color('#ffffff') : col, size: selected ? 8 : kind === 'feature' ? 3 : 4, sizeAttenuation: false })));
  };
  app.scribbles.strokes.forEach((s, i) => {
    if (strokeVisible(s, i)) addLine(s.points, s.color, 'stroke', app.selected === strokeKey(s));
  });
  (app.scribbles.feature_lines || []).forEach((l, i) => { if (!app.erased.has('f' + i)) addLine(l.points, FEATURE_COLOR, 'feature', false); });
  scene.add(group);
  view.strokeOverlay = group;
  app.strokesVersion++;
  requestRender();
}

export async function refreshValleys() {
  const { scene } = view;
  if (!$('show-valleys').checked || !view.mesh) {
    if (view.valleyOverlay) view.valleyOverlay.visible = false;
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
  if (view.valleyOverlay) { scene.remove(view.valleyOverlay); view.valleyOverlay.geometry.dispose(); }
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
  view.valleyOverlay = new THREE.Mesh(g, new THREE.MeshBasicMaterial({
    color: 0x0a1a60, transparent: true, opacity: 0.55, side: THREE.DoubleSide, depthWrite: false,
    polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -1 }));
  scene.add(view.valleyOverlay);
  requestRender();
}

/// For the tests: the drawn stroke lines (world positions) and the valley triangles' corners.
export const debugOverlays = {
  strokeLines: () => (view.strokeOverlay ? view.strokeOverlay.children.filter((o) => o.isLine && o.userData.kind === 'stroke')
    .map((o) => ({ color: o.userData.color, points: Array.from({ length: o.geometry.attributes.position.count },
      (_, i) => [0, 1, 2].map((k) => o.geometry.attributes.position.array[3 * i + k])) })) : []),
  valleyPositions: () => (view.valleyOverlay && view.valleyOverlay.visible ? Array.from(view.valleyOverlay.geometry.attributes.position.array) : []),
};
