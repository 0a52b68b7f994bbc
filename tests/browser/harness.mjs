// Shared fixtures of the browser tests: `polychrome serve` on a mesh, Debian's chromium driven
// by playwright-core, mouse drags in canvas coordinates, and an independent reading of the
// input mesh (OBJ/OFF parsed here, not through the server) to check where things land.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { createInterface } from 'node:readline';

export const root = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const require = createRequire(join(root, 'web', 'package.json'));
const { chromium } = require('playwright-core');
export const binary = process.env.POLYCHROME_BINARY || join(root, 'build', 'polychrome');
export const sharedMeshes = process.env.POLYCHROME_SHARED_MESHES || resolve(root, '..', 'shared', 'data', 'meshes');  // ../shared beside the checkout
export const haveShared = existsSync(sharedMeshes);

/// An icosphere (the icosahedron subdivided `levels` times, on the unit sphere) as OFF text: vertex
/// p is written at p × radius(p) × scale (per axis). Returns {V, F, text}.
export function icosphereOff(levels, { radius = () => 1, scale = [1, 1, 1] } = {}) {
  const t = (1 + Math.sqrt(5)) / 2;
  let v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
    [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  let f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
    [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  const norm = (p) => { const l = Math.hypot(...p); return p.map((x) => x / l); };
  v = v.map(norm);
  for (let l = 0; l < levels; ++l) {
    const mid = new Map();
    const m = (a, b) => {
      const k = a < b ? `${a},${b}` : `${b},${a}`;
      if (!mid.has(k)) { v.push(norm(v[a].map((x, i) => (x + v[b][i]) / 2))); mid.set(k, v.length - 1); }
      return mid.get(k);
    };
    f = f.flatMap(([a, b, c]) => { const ab = m(a, b), bc = m(b, c), ca = m(c, a); return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]; });
  }
  const placed = v.map((p) => { const r = radius(p); return p.map((x, k) => x * r * scale[k]); });
  const text = `OFF\n${v.length} ${f.length} 0\n${placed.map((p) => p.map((x) => x.toFixed(6)).join(' ')).join('\n')}\n${f.map((x) => `3 ${x.join(' ')}`).join('\n')}\n`;
  return { V: v.length, F: f.length, text };
}

/// Starts `polychrome serve MESH --port 0 ...extra`; resolves with {proc, url} once the URL is printed.
export async function startServer(meshPath, extra = [], env = {}) {
  const proc = spawn(binary, ['serve', meshPath, '--port', '0', '--quiet', ...extra],
    { stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, ...env } });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  const first = await new Promise((res, rej) => {
    const rl = createInterface({ input: proc.stdout });
    rl.once('line', res);
    proc.once('exit', (code) => rej(new Error(`polychrome serve exited with ${code}: ${stderr}`)));
    setTimeout(() => rej(new Error(`no URL from polychrome serve after 30 s: ${stderr}`)), 30000);
  });
  assert.match(first, /^http:\/\/127\.0\.0\.1:\d+\/$/, 'the first stdout line is the URL');
  proc.stderrText = () => stderr;
  return { proc, url: first };
}

export async function stopServer(proc) {
  if (!proc || proc.exitCode !== null) return null;
  const done = new Promise((r) => proc.once('exit', r));
  proc.kill('SIGTERM');
  return done;
}

export async function launchBrowser(profileDir, viewport = { width: 960, height: 640 }) {
  return chromium.launchPersistentContext(profileDir, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport,
    acceptDownloads: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
}

/// Opens the app and waits until the mesh is shown and preprocessed.
export async function openApp(page, url, timeout = 300000) {
  await page.goto(url);
  await page.waitForSelector('body[data-loaded="1"]', { timeout });
  await page.waitForSelector('body[data-state="ready"]', { timeout });
  await settled(page);
}

/// Waits until the app has no change in flight; returns its counters.
export function settled(page) {
  return page.evaluate(async () => {
    await window.polychrome.busy;
    const a = window.polychrome;
    return { strokes: a.scribbles.strokes.length, features: (a.scribbles.feature_lines || []).length,
      colorsVersion: a.colorsVersion, version: a.status.version, error: a.lastError };
  });
}

/// Left-drag (or `button`) through canvas-relative points [[x, y], ...] (pixels from the canvas's
/// top-left corner), `steps` mouse moves per segment. Returns the page coordinates visited.
export async function dragPath(page, points, { steps = 20, button = 'left' } = {}) {
  const b = await page.locator('#canvas').boundingBox();
  const visited = [];
  const at = ([x, y]) => [b.x + x, b.y + y];
  let [px, py] = at(points[0]);
  await page.mouse.move(px, py);
  visited.push([points[0][0], points[0][1]]);
  await page.mouse.down({ button });
  for (let i = 1; i < points.length; ++i) {
    const [qx, qy] = at(points[i]);
    for (let s = 1; s <= steps; ++s) {
      const x = px + ((qx - px) * s) / steps, y = py + ((qy - py) * s) / steps;
      await page.mouse.move(x, y);
      visited.push([x - b.x, y - b.y]);
    }
    [px, py] = [qx, qy];
  }
  await page.mouse.up({ button });
  return visited;
}

/// The page's camera: view and projection matrices (column-major, three.js) and the canvas size.
export function pageCamera(page) {
  return page.evaluate(() => {
    const c = window.polychrome.debug.camera;
    c.updateMatrixWorld();
    const r = document.getElementById('canvas').getBoundingClientRect();
    return { view: c.matrixWorldInverse.elements.slice(), proj: c.projectionMatrix.elements.slice(),
      position: c.position.toArray(), width: r.width, height: r.height };
  });
}

const mul4 = (m, v) => [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);

/// World point → canvas pixels [x, y] (and NDC depth) with the page's camera.
export function project(cam, p) {
  const e = mul4(cam.proj, mul4(cam.view, [p[0], p[1], p[2], 1]));
  return [((e[0] / e[3] + 1) / 2) * cam.width, ((1 - e[1] / e[3]) / 2) * cam.height, e[2] / e[3]];
}

/// Canvas pixel → world ray {origin, dir} with the page's camera (inverting view·proj).
export function pixelRay(cam, x, y) {
  const inv = invert4(mulMat(cam.proj, cam.view));
  const ndc = [(2 * x) / cam.width - 1, 1 - (2 * y) / cam.height];
  const a = mul4(inv, [ndc[0], ndc[1], -1, 1]), b = mul4(inv, [ndc[0], ndc[1], 1, 1]);
  const p0 = a.slice(0, 3).map((v) => v / a[3]), p1 = b.slice(0, 3).map((v) => v / b[3]);
  const d = sub(p1, p0), l = Math.hypot(...d);
  return { origin: p0, dir: d.map((v) => v / l) };
}

function mulMat(a, b) {
  const out = new Array(16).fill(0);
  for (let c = 0; c < 4; ++c) for (let r = 0; r < 4; ++r) for (let k = 0; k < 4; ++k) out[4 * c + r] += a[4 * k + r] * b[4 * c + k];
  return out;
}

function invert4(m) {
  // Gauss-Jordan on a row-major copy.
  const a = [0, 1, 2, 3].map((r) => [0, 1, 2, 3].map((c) => m[4 * c + r]).concat([0, 1, 2, 3].map((k) => (k === r ? 1 : 0))));
  for (let c = 0; c < 4; ++c) {
    let p = c;
    for (let r = c + 1; r < 4; ++r) if (Math.abs(a[r][c]) > Math.abs(a[p][c])) p = r;
    [a[c], a[p]] = [a[p], a[c]];
    const d = a[c][c];
    for (let k = 0; k < 8; ++k) a[c][k] /= d;
    for (let r = 0; r < 4; ++r) if (r !== c) { const f = a[r][c]; for (let k = 0; k < 8; ++k) a[r][k] -= f * a[c][k]; }
  }
  const out = new Array(16);
  for (let r = 0; r < 4; ++r) for (let c = 0; c < 4; ++c) out[4 * c + r] = a[r][4 + c];
  return out;
}

export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const dist3 = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

// ---------------------------------------------------------------- the input mesh, read here

/// {positions: [[x,y,z]...], faces: [[v...]...]} from OBJ or OFF text (polygons kept).
export function parseMesh(path) {
  if (/\.ply$/i.test(path)) return withBounds(parseBinaryPly(readFileSync(path)));
  const text = readFileSync(path, 'utf8');
  const positions = [], faces = [];
  if (/\.off$/i.test(path)) {
    const tok = text.replace(/#.*$/gm, '').split(/\s+/).filter(Boolean);
    let i = 0;
    if (/^[A-Z]*OFF$/.test(tok[0])) ++i;
    const nv = Number(tok[i++]), nf = Number(tok[i++]);
    ++i;
    for (let v = 0; v < nv; ++v) positions.push([Number(tok[i++]), Number(tok[i++]), Number(tok[i++])]);
    for (let f = 0; f < nf; ++f) {
      const n = Number(tok[i++]);
      faces.push(tok.slice(i, i + n).map(Number));
      i += n;
    }
  } else {
    for (const line of text.split('\n')) {
      if (line.startsWith('v ')) {
        const p = line.trim().split(/\s+/);
        positions.push([Number(p[1]), Number(p[2]), Number(p[3])]);
      } else if (line.startsWith('f ')) {
        const idx = line.trim().split(/\s+/).slice(1).map((t) => {
          const k = parseInt(t.split('/')[0], 10);
          return k < 0 ? positions.length + k : k - 1;
        });
        faces.push(idx);
      }
    }
  }
  return withBounds({ positions, faces });
}

function withBounds({ positions, faces }) {
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const p of positions) for (let k = 0; k < 3; ++k) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
  return { positions, faces, diagonal: dist3(lo, hi), lo, hi };
}

/// Binary little-endian PLY with float x y z first in `vertex` (other vertex properties of fixed
/// size skipped) and either `face` or `tristrips` lists of int/uint indices with a uchar/int count.
/// Strips as the PLY convention has them: triangle i is (s_i, s_i+1, s_i+2) with the first two
/// swapped for odd i, -1 restarts, degenerate (glue) triangles dropped; each triangle one face.
function parseBinaryPly(buf) {
  const end = buf.indexOf('end_header\n');
  const header = buf.subarray(0, end).toString('latin1').split('\n').map((l) => l.trim());
  if (!header.some((l) => l === 'format binary_little_endian 1.0')) throw new Error('only binary little-endian PLY');
  const size = { char: 1, uchar: 1, int8: 1, uint8: 1, short: 2, ushort: 2, int16: 2, uint16: 2,
    int: 4, uint: 4, int32: 4, uint32: 4, float: 4, float32: 4, double: 8, float64: 8 };
  const elements = [];
  for (const l of header) {
    const w = l.split(/\s+/);
    if (w[0] === 'element') elements.push({ name: w[1], count: Number(w[2]), props: [] });
    else if (w[0] === 'property') elements.at(-1).props.push(w[1] === 'list' ? { list: true, count: w[2], type: w[3], name: w[4] } : { type: w[1], name: w[2] });
  }
  const dv = new DataView(buf.buffer, buf.byteOffset + end + 'end_header\n'.length);
  let at = 0;
  const read = (t) => {
    let v;
    switch (t) {
      case 'uchar': case 'uint8': v = dv.getUint8(at); break;
      case 'char': case 'int8': v = dv.getInt8(at); break;
      case 'int': case 'int32': v = dv.getInt32(at, true); break;
      case 'uint': case 'uint32': v = dv.getUint32(at, true); break;
      case 'float': case 'float32': v = dv.getFloat32(at, true); break;
      default: throw new Error(`PLY type ${t} not read by the test`);
    }
    at += size[t];
    return v;
  };
  const positions = [], faces = [];
  for (const e of elements) {
    for (let i = 0; i < e.count; ++i) {
      const row = {};
      for (const p of e.props) {
        if (!p.list) { row[p.name] = read(p.type); continue; }
        const n = read(p.count), idx = new Array(n);
        for (let j = 0; j < n; ++j) idx[j] = read(p.type);
        row[p.name] = idx;
      }
      if (e.name === 'vertex') positions.push([row.x, row.y, row.z]);
      else if (e.name === 'face') faces.push(row.vertex_indices ?? row.vertex_index);
      else if (e.name === 'tristrips') {
        let run = 0, w0 = -1, w1 = -1;
        for (const c of row.vertex_indices) {
          if (c === -1) { run = 0; continue; }
          if (run >= 2) {
            const [a, b] = run % 2 === 0 ? [w0, w1] : [w1, w0];
            if (a !== b && b !== c && a !== c) faces.push([a, b, c]);
          }
          w0 = w1; w1 = c; ++run;
        }
      }
    }
  }
  return { positions, faces };
}

/// A scribble point's world position read against the input mesh: face + bary on the face's
/// first three vertices, a vertex, or a free position.
export function pointOnInput(mesh, p) {
  if (p.position) return p.position;
  if (p.vertex !== undefined) return mesh.positions[p.vertex];
  const f = mesh.faces[p.face];
  assert.ok(f, `face ${p.face} exists in the input mesh`);
  const [a, b, c] = [f[0], f[1], f[2]].map((v) => mesh.positions[v]);
  return [0, 1, 2].map((k) => p.bary[0] * a[k] + p.bary[1] * b[k] + p.bary[2] * c[k]);
}

/// First hit of a ray with the input mesh (every face fan-triangulated), brute force
/// (Möller-Trumbore): {t, point, face} or null.
export function raycastInput(mesh, ray) {
  let best = null;
  const { origin: o, dir: d } = ray;
  for (let f = 0; f < mesh.faces.length; ++f) {
    const face = mesh.faces[f];
    for (let k = 1; k + 1 < face.length; ++k) {
      const a = mesh.positions[face[0]], b = mesh.positions[face[k]], c = mesh.positions[face[k + 1]];
      const e1 = sub(b, a), e2 = sub(c, a), pv = cross(d, e2), det = dot(e1, pv);
      if (Math.abs(det) < 1e-14) continue;
      const tv = sub(o, a), u = dot(tv, pv) / det;
      if (u < 0 || u > 1) continue;
      const qv = cross(tv, e1), v = dot(d, qv) / det;
      if (v < 0 || u + v > 1) continue;
      const t = dot(e2, qv) / det;
      if (t > 0 && (!best || t < best.t)) best = { t, face: f };
    }
  }
  if (best) best.point = [0, 1, 2].map((k) => o[k] + best.t * d[k]);
  return best;
}

/// Distance from 2D point p to the polyline through `path`.
export function distanceToPath(p, path) {
  let best = Infinity;
  for (let i = 0; i + 1 < path.length; ++i) {
    const [ax, ay] = path[i], [bx, by] = path[i + 1];
    const dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
    const t = l2 ? Math.max(0, Math.min(1, ((p[0] - ax) * dx + (p[1] - ay) * dy) / l2)) : 0;
    best = Math.min(best, Math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy));
  }
  if (path.length === 1) best = Math.hypot(p[0] - path[0][0], p[1] - path[0][1]);
  return best;
}

export const hexRGB = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));

/// Decodes a binary little-endian PLY with float x y z and uchar red green blue per vertex
/// (what the CLI writes): {vertices, colors: Uint8Array 3V}.
export function plyVertexColors(bytes) {
  const end = bytes.indexOf('end_header\n') + 'end_header\n'.length;
  const header = bytes.subarray(0, end).toString('latin1');
  const V = Number(/element vertex (\d+)/.exec(header)[1]);
  const props = [];
  let inVertex = false;
  for (const line of header.split('\n')) {
    if (line.startsWith('element')) inVertex = line.startsWith('element vertex');
    else if (inVertex && line.startsWith('property')) props.push(line.split(' ').slice(1));
  }
  const size = { float: 4, uchar: 1, double: 8, int: 4, uint8: 1, float32: 4 };
  const stride = props.reduce((s, p) => s + size[p[0]], 0);
  const off = {};
  props.reduce((o, p) => { off[p[1]] = o; return o + size[p[0]]; }, 0);
  const colors = new Uint8Array(3 * V);
  const positions = [];
  for (let v = 0; v < V; ++v) {
    const base = end + v * stride;
    colors[3 * v] = bytes[base + off.red];
    colors[3 * v + 1] = bytes[base + off.green];
    colors[3 * v + 2] = bytes[base + off.blue];
    positions.push([bytes.readFloatLE(base + off.x), bytes.readFloatLE(base + off.y), bytes.readFloatLE(base + off.z)]);
  }
  return { V, colors, positions };
}

/// The input mesh's triangles binned by their screen bounding box with the page's camera, so
/// rays through pixels test only the triangles over that pixel (exact 3D tests, as raycastInput).
export function screenRaycaster(mesh, cam, cell = 16) {
  const cols = Math.ceil(cam.width / cell) + 1, rows = Math.ceil(cam.height / cell) + 1;
  const bins = Array.from({ length: cols * rows }, () => []);
  const proj = mesh.positions.map((p) => project(cam, p));
  mesh.faces.forEach((face, f) => {
    for (let k = 1; k + 1 < face.length; ++k) {
      const q = [face[0], face[k], face[k + 1]].map((v) => proj[v]);
      const x0 = Math.max(0, Math.floor(Math.min(...q.map((p) => p[0])) / cell)), x1 = Math.min(cols - 1, Math.floor(Math.max(...q.map((p) => p[0])) / cell));
      const y0 = Math.max(0, Math.floor(Math.min(...q.map((p) => p[1])) / cell)), y1 = Math.min(rows - 1, Math.floor(Math.max(...q.map((p) => p[1])) / cell));
      for (let y = y0; y <= y1; ++y) for (let x = x0; x <= x1; ++x) bins[y * cols + x].push([f, k]);
    }
  });
  return (px, py) => {
    const cx = Math.floor(px / cell), cy = Math.floor(py / cell);
    if (cx < 0 || cy < 0 || cx >= cols || cy >= rows) return null;
    const { origin: o, dir: d } = pixelRay(cam, px, py);
    let best = null;
    for (const [f, k] of bins[cy * cols + cx]) {
      const face = mesh.faces[f];
      const a = mesh.positions[face[0]], b = mesh.positions[face[k]], c = mesh.positions[face[k + 1]];
      const e1 = sub(b, a), e2 = sub(c, a), pv = cross(d, e2), det = dot(e1, pv);
      if (Math.abs(det) < 1e-14) continue;
      const tv = sub(o, a), u = dot(tv, pv) / det;
      if (u < 0 || u > 1) continue;
      const qv = cross(tv, e1), v = dot(d, qv) / det;
      if (v < 0 || u + v > 1) continue;
      const t = dot(e2, qv) / det;
      if (t > 0 && (!best || t < best.t)) best = { t, face: f };
    }
    if (best) best.point = [0, 1, 2].map((k) => o[k] + best.t * d[k]);
    return best;
  };
}
