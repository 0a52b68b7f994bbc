// The crisp view (GET /api/crisp-geometry: the mesh cut along the region borders, each triangle
// in its region's color) and the uncertainty overlay (GET /api/uncertainty: vertices darker
// where the two leading labels are close, rings around the largest uncertain regions — where
// to scribble next). Both are display only: picking and painting keep using the input mesh.
import * as THREE from 'three';
import { getBinary, getJSON } from './api.js';
import { SRGB_TO_LINEAR, requestRender, showColors } from './scene.js';
import { report } from './status.js';
import { $, app, view } from './state.js';

const UNCOLORED = [128, 128, 128];

/// Decodes GET /api/crisp-geometry: u32[6] {'GEOM', 2, V, T, K, 0}, f32 positions[3V],
/// u32 triangles[3T], u32 triangle_face[T], i32 triangle_label[T], u8 label_rgb[3K].
export function decodeCrisp(buffer) {
  const h = new Uint32Array(buffer, 0, 6);
  if (h[0] !== 0x4d4f4547 || h[1] !== 2) throw new Error('crisp geometry: unknown format');
  const [V, T, K] = [h[2], h[3], h[4]];
  let off = 24;
  const positions = new Float32Array(buffer, off, 3 * V); off += 12 * V;
  const triangles = new Uint32Array(buffer, off, 3 * T); off += 12 * T;
  const triangleFace = new Uint32Array(buffer, off, T); off += 4 * T;
  const triangleLabel = new Int32Array(buffer, off, T); off += 4 * T;
  const labelRGB = new Uint8Array(buffer, off, 3 * K);
  return { V, T, K, positions, triangles, triangleFace, triangleLabel, labelRGB };
}

/// The crisp mesh as drawn: unindexed, each triangle flat in its label's color.
function buildCrispMesh(c) {
  const pos = new Float32Array(9 * c.T), col = new Float32Array(9 * c.T);
  for (let t = 0; t < c.T; ++t) {
    const l = c.triangleLabel[t];
    const rgb = l >= 0 ? [c.labelRGB[3 * l], c.labelRGB[3 * l + 1], c.labelRGB[3 * l + 2]] : UNCOLORED;
    for (let k = 0; k < 3; ++k) {
      const v = c.triangles[3 * t + k];
      pos.set(c.positions.subarray(3 * v, 3 * v + 3), 9 * t + 3 * k);
      for (let j = 0; j < 3; ++j) col[9 * t + 3 * k + j] = SRGB_TO_LINEAR[rgb[j]];
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setAttribute('color', new THREE.BufferAttribute(col, 3));
  g.computeVertexNormals();  // unindexed: the face normals (flat shading)
  const m = new THREE.Mesh(g, new THREE.MeshStandardMaterial({
    vertexColors: true, roughness: 0.75, metalness: 0.0, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  }));
  m.raycast = () => {};  // display only: picks go to the input mesh
  return m;
}

/// What the mesh shows: the crisp mesh (crisp view on, overlay off), else the input mesh.
function applyVisibility() {
  const crispShown = app.crisp && !app.uncertaintyOn && view.crispMesh;
  if (view.crispMesh) view.crispMesh.visible = !!crispShown;
  if (view.mesh) view.mesh.visible = !crispShown;  // hidden, still raycast (picking)
  if (view.hint) view.hint.visible = app.uncertaintyOn;
  requestRender();
}

function dropCrispMesh() {
  if (!view.crispMesh) return;
  view.scene.remove(view.crispMesh);
  view.crispMesh.geometry.dispose();
  view.crispMesh.material.dispose();
  view.crispMesh = null;
  app.crispGeometry = null;
}

export async function refreshCrisp() {
  if (!app.crisp || !view.mesh) return applyVisibility();
  if (app.crispVersion === app.colorsVersion && view.crispMesh) return applyVisibility();
  let got;
  try {
    got = await getBinary('/api/crisp-geometry');
  } catch (e) {
    if (e.status !== 503) throw e;
    // No propagation (no strokes yet, or preprocessing): the input mesh's colors are shown.
    dropCrispMesh();
    app.crispVersion = -1;
    return applyVisibility();
  }
  dropCrispMesh();
  app.crispGeometry = decodeCrisp(got.buffer);
  app.crispVersion = got.version;
  view.crispMesh = buildCrispMesh(app.crispGeometry);
  view.scene.add(view.crispMesh);
  applyVisibility();
}

export async function setCrisp(on) {
  app.crisp = on;
  $('crisp').checked = on;
  try { await refreshCrisp(); } catch (e) { report(e); }
}

// ---------------------------------------------------------------- uncertainty

/// Margin → sRGB bytes: dark red where uncertain (margin 0), light yellow where settled.
function marginColor(m, scale) {
  if (m === null || m === undefined) return UNCOLORED;
  const s = Math.min(1, Math.max(0, m / scale));
  return [Math.round(60 + 195 * s), Math.round(10 + 230 * s), Math.round(20 + 160 * s * s)];
}

/// The per-vertex colors of the overlay (sRGB bytes, #V×3), for showColors(): the margin
/// scaled by the largest one.
function uncertaintyColors(margin) {
  let scale = 1e-9;
  for (const m of margin) if (m !== null && m > scale) scale = m;
  const out = new Uint8Array(3 * margin.length);
  margin.forEach((m, v) => out.set(marginColor(m, scale), 3 * v));
  return out;
}

export const HINT_FIRST = '#ff00ff', HINT_OTHER = '#00e5ff', HINT_DOT = '#ffffff';

/// Rings of each region's radius (at most an eighth of the box diagonal: a larger ring would
/// leave the surface) around its centre, in the surface's tangent plane, and a white dot at the
/// centre; the first (largest) region's ring in magenta, the next two in cyan.
function buildHint(regions) {
  if (view.hint) { view.scene.remove(view.hint); view.hint.traverse((o) => { if (o.geometry) o.geometry.dispose(); }); }
  const group = new THREE.Group();
  const normals = view.mesh.geometry.getAttribute('normal');
  regions.slice(0, 3).forEach((r, i) => {
    const color = new THREE.Color(i === 0 ? HINT_FIRST : HINT_OTHER);
    const c = new THREE.Vector3(...r.center);
    const n = new THREE.Vector3().fromBufferAttribute(normals, r.vertex).normalize();
    const radius = THREE.MathUtils.clamp(r.radius, view.bboxDiagonal * 0.01, view.bboxDiagonal / 8);
    const ring = new THREE.Mesh(new THREE.RingGeometry(0.85 * radius, radius, 48),
      new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide, depthTest: false, transparent: true, opacity: 0.9 }));
    ring.position.copy(c);
    ring.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), n);
    ring.renderOrder = 11;
    ring.userData = { region: i, center: r.center };
    const dot = new THREE.Points(new THREE.BufferGeometry().setFromPoints([c]),
      new THREE.PointsMaterial({ color: HINT_DOT, size: i === 0 ? 12 : 8, sizeAttenuation: false, depthTest: false }));
    dot.renderOrder = 12;
    group.add(ring, dot);
  });
  view.scene.add(group);
  view.hint = group;
}

export async function refreshUncertainty() {
  if (!app.uncertaintyOn || !view.mesh) return applyVisibility();
  let u;
  try {
    u = await getJSON('/api/uncertainty');
  } catch (e) {
    if (e.status === 503) return applyVisibility();
    throw e;
  }
  app.uncertainty = u;
  app.uncertaintyBytes = u.margin.length ? uncertaintyColors(u.margin) : null;
  buildHint(u.regions || []);
  showColors();
  applyVisibility();
}

export async function setUncertainty(on) {
  app.uncertaintyOn = on;
  $('uncertainty').checked = on;
  try {
    if (on) await refreshUncertainty();
    else { showColors(); applyVisibility(); }
    if (!on && app.crisp) await refreshCrisp();
  } catch (e) { report(e); }
}
