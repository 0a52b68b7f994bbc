// The three.js scene: renderer, camera and lights, the mesh with its bounds tree, the colors,
// and the view (framing, presets, up axis).
import * as THREE from 'three';
import { MeshBVH, acceleratedRaycast } from 'three-mesh-bvh';
import { ViewControls } from './controls.js';
import { $, app, view } from './state.js';

THREE.Mesh.prototype.raycast = acceleratedRaycast;

export function initScene() {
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
  key.position.set(-0.6, 0.8, 1.0);  // attached to the camera: the relief reads from every side
  camera.add(key);
  const fill = new THREE.DirectionalLight(0xffffff, 0.45);
  fill.position.set(0.8, -0.3, 0.4);
  camera.add(fill);
  Object.assign(view, { canvas, renderer, scene, camera });
  view.controls = new ViewControls(camera, canvas, () => requestRender());
  new ResizeObserver(resize).observe(canvas);
}

let renderQueued = false;
export function requestRender() {
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => {
    renderQueued = false;
    renderNow();
  });
}

export function renderNow() {
  const { camera, controls } = view;
  const dist = camera.position.distanceTo(controls.target);
  camera.near = Math.max(dist - 3 * controls.radius, dist * 0.002);
  camera.far = dist + 3 * controls.radius;
  camera.updateProjectionMatrix();
  view.renderer.render(view.scene, camera);
}

export function resize() {
  const { canvas, camera } = view;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (!w || !h) return;
  view.renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  requestRender();
}

// sRGB bytes → linear floats (three.js shades in linear space and encodes the output as sRGB).
export const SRGB_TO_LINEAR = new Float32Array(256).map((_, i) => {
  const c = i / 255;
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
});

/// The bounds tree, built in a worker (progress reported, the page stays responsive); in this
/// thread when workers are unavailable. Indirect: the geometry's index is never reordered, so
/// a hit's faceIndex is the server's triangle id (see picking.js).
function buildBoundsTree(geom, onProgress) {
  return new Promise((resolve) => {
    let worker;
    const inThread = () => { app.bvhInWorker = false; resolve(new MeshBVH(geom, { indirect: true })); };
    try {
      worker = new Worker(new URL('bvh-worker.js', document.baseURI), { type: 'module' });
    } catch (_) {
      return inThread();
    }
    worker.onerror = () => { worker.terminate(); inThread(); };
    worker.onmessage = ({ data }) => {
      if (data.progress !== undefined) return onProgress(data.progress);
      worker.terminate();
      if (data.error) return inThread();
      app.bvhInWorker = true;
      resolve(MeshBVH.deserialize(data.serialized, geom, { setIndex: false }));
    };
    worker.postMessage({ position: geom.attributes.position.array.slice(), index: geom.index.array.slice() });
  });
}

export async function buildMesh(g, onProgress = () => {}) {
  const geom = new THREE.BufferGeometry();
  geom.setAttribute('position', new THREE.BufferAttribute(g.positions, 3));
  // The index is a copy: nothing may reorder app.geometry.triangles against triangleFace.
  geom.setIndex(new THREE.BufferAttribute(g.triangles.slice(), 1));
  geom.setAttribute('color', new THREE.BufferAttribute(new Float32Array(3 * g.V).fill(SRGB_TO_LINEAR[128]), 3));
  geom.computeVertexNormals();
  geom.computeBoundingSphere();
  geom.computeBoundingBox();
  const t0 = performance.now();
  geom.boundsTree = await buildBoundsTree(geom, onProgress);
  app.timings.boundsTree = (performance.now() - t0) / 1000;
  const material = new THREE.MeshStandardMaterial({
    vertexColors: true, roughness: 0.75, metalness: 0.0, side: THREE.DoubleSide,
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  });
  view.mesh = new THREE.Mesh(geom, material);
  view.scene.add(view.mesh);
  const first = new Int32Array(g.F).fill(-1);
  for (let t = 0; t < g.T; ++t) if (first[g.triangleFace[t]] < 0) first[g.triangleFace[t]] = t;
  app.firstTriangle = first;
  view.bboxDiagonal = geom.boundingBox.min.distanceTo(geom.boundingBox.max) || 1;
  resize();
  frameView('home');

  const cursor = new THREE.Mesh(new THREE.RingGeometry(0.8, 1, 32),
    new THREE.MeshBasicMaterial({ color: 0xffffff, depthTest: false, transparent: true, opacity: 0.8 }));
  cursor.visible = false;
  cursor.renderOrder = 10;
  view.scene.add(cursor);
  view.cursor = cursor;
}

/// The up axis: the user's choice, else z when the box is tallest along z (scans such as
/// Nefertiti are stored z-up), else y.
export function upAxis() {
  if (app.up === 'y' || app.up === 'z') return app.up;
  const s = view.mesh.geometry.boundingBox.getSize(new THREE.Vector3());
  return s.z > 1.15 * Math.max(s.x, s.y) ? 'z' : 'y';
}

/// The reset view: the front or the side, whichever shows the larger silhouette (the camera
/// looks along the thinner horizontal axis).
function homePreset() {
  const s = view.mesh.geometry.boundingBox.getSize(new THREE.Vector3());
  return upAxis() === 'z' ? (s.x < s.y ? 'side' : 'front') : (s.x < s.z ? 'side' : 'front');
}

/// Frames the mesh from a preset direction: 'home' (the reset view), 'front', 'side', 'top', 'back'.
export function frameView(preset = 'home') {
  if (preset === 'home') preset = homePreset();
  const box = view.mesh.geometry.boundingBox;
  const up = upAxis();
  // Directions toward the camera, and the camera's up, for each preset and up axis.
  const Y = {
    front: [[0, 0.25, 1], [0, 1, 0]], back: [[0, 0.25, -1], [0, 1, 0]], side: [[1, 0.25, 0], [0, 1, 0]],
    top: [[0, 1, 0.0001], [0, 0, -1]],
  };
  const Z = {
    front: [[0, -1, 0.25], [0, 0, 1]], back: [[0, 1, 0.25], [0, 0, 1]], side: [[1, 0, 0.25], [0, 0, 1]],
    top: [[0, 0.0001, 1], [0, 1, 0]],
  };
  const [dir, camUp] = (up === 'z' ? Z : Y)[preset] || (up === 'z' ? Z : Y).front;
  view.controls.frameBox(box, new THREE.Vector3(...dir).normalize(), new THREE.Vector3(...camUp), app.geometry.positions);
  app.viewPreset = preset;
}

/// Shows the colors: the server's blend, or in the flat view each vertex's leading label color,
/// or the uncertainty overlay's margins (views.js).
export function showColors() {
  if (!view.mesh || !app.colorBytes) return;
  const attr = view.mesh.geometry.getAttribute('color');
  const a = attr.array;
  const overlay = app.uncertaintyOn && app.uncertaintyBytes && app.uncertaintyBytes.length === a.length;
  const bytes = overlay ? app.uncertaintyBytes : app.colorBytes;  // the uncertainty overlay's colors
  const flat = !overlay && app.flat && app.labels && app.status && app.status.label_colors;
  const rgb = flat ? app.status.label_colors.map((c) => [1, 3, 5].map((i) => parseInt(c.slice(i, i + 2), 16))) : null;
  for (let v = 0, n = a.length / 3; v < n; ++v) {
    const l = flat ? app.labels[v] : -1;
    for (let k = 0; k < 3; ++k) a[3 * v + k] = SRGB_TO_LINEAR[l >= 0 ? rgb[l][k] : bytes[3 * v + k]];
  }
  attr.needsUpdate = true;
  requestRender();
}
