// Surface points: rays from the mouse onto the mesh, scribble points ({face, bary} in the
// input face, or a position), and back to world positions. The bounds tree is indirect, so a
// hit's faceIndex is the server's triangle id: app.geometry.triangles[3t..3t+2] and
// app.geometry.triangleFace[t] describe the triangle that was hit.
import * as THREE from 'three';
import { app, view } from './state.js';

const raycaster = new THREE.Raycaster();
raycaster.firstHitOnly = true;
const ndc = new THREE.Vector2();

export function pick(clientX, clientY) {
  if (!view.mesh) return null;
  const r = view.canvas.getBoundingClientRect();
  ndc.set(((clientX - r.left) / r.width) * 2 - 1, -((clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, view.camera);
  const hit = raycaster.intersectObject(view.mesh, false)[0];
  if (!hit) return null;
  return { point: hit.point.clone(), triangle: hit.faceIndex, distance: hit.distance };
}

export function triangleVertices(t) {
  const tri = app.geometry.triangles;
  return [tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]];
}

export function vertexPosition(v, out = new THREE.Vector3()) {
  const p = app.geometry.positions;
  return out.set(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
}

/// A surface point on triangle `t` as a scribble point: {"face", "bary"} in the input face (its
/// first three vertices are its first fan triangle's); on another fan triangle of a polygon it
/// is sent as a position.
export function surfaceScribblePoint(point, t) {
  const f = app.geometry.triangleFace[t];
  if (app.firstTriangle[f] !== t) return { position: [point.x, point.y, point.z] };
  const [a, b, c] = triangleVertices(t).map((v) => vertexPosition(v));
  const bary = new THREE.Triangle(a, b, c).getBarycoord(point, new THREE.Vector3());
  let w = [Math.max(0, bary.x), Math.max(0, bary.y), Math.max(0, bary.z)];
  const s = w[0] + w[1] + w[2] || 1;
  w = w.map((x) => Math.round((x / s) * 1e6) / 1e6);
  w[2] = Math.max(0, Math.round((1 - w[0] - w[1]) * 1e6) / 1e6);
  return { face: f, bary: w };
}

export const scribblePoint = (hit) => surfaceScribblePoint(hit.point, hit.triangle);

/// The closest surface point to a world position: {point, triangle} (null without a mesh).
export function closestSurfacePoint(p) {
  const hit = view.mesh && view.mesh.geometry.boundsTree.closestPointToPoint(p);
  return hit ? { point: hit.point.clone(), triangle: hit.faceIndex, distance: hit.distance } : null;
}

const snapped = new WeakMap();  // position point → its closest surface point

/// World position of a scribble point (for the overlay and the eraser); `normal`, when given,
/// receives the surface normal there (zero for a free position).
export function pointPosition(p, normal = null) {
  if (normal) normal.set(0, 0, 0);
  if (p.position) {
    // The server snaps a free position to the closest surface point: show it there too.
    let snap = snapped.get(p);
    if (!snap) {
      snap = closestSurfacePoint(new THREE.Vector3(...p.position)) || { point: new THREE.Vector3(...p.position) };
      snapped.set(p, snap);
    }
    if (normal && snap.triangle !== undefined) {
      const [a, b, c] = triangleVertices(snap.triangle).map((v) => vertexPosition(v));
      new THREE.Triangle(a, b, c).getNormal(normal);
    }
    return snap.point.clone();
  }
  if (p.vertex !== undefined) {
    if (normal && view.mesh) normal.fromBufferAttribute(view.mesh.geometry.getAttribute('normal'), p.vertex);
    return vertexPosition(p.vertex);
  }
  const t = app.firstTriangle[p.face];
  if (t === undefined || t < 0) return null;
  const [a, b, c] = triangleVertices(t).map((v) => vertexPosition(v));
  if (normal) new THREE.Triangle(a, b, c).getNormal(normal);
  return a.multiplyScalar(p.bary[0]).addScaledVector(b, p.bary[1]).addScaledVector(c, p.bary[2]);
}

export function worldPerPixel(distance) {
  return (2 * distance * Math.tan(THREE.MathUtils.degToRad(view.camera.fov) / 2)) / (view.canvas.clientHeight || 1);
}
