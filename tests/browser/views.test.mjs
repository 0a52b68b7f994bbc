// The crisp view, the crisp and 3MF exports, and the uncertainty overlay with its "where next"
// rings, checked against what the server computes: pixels of the crisp view against the label
// of the crisp triangle the test's own ray hits, the 3MF archive unzipped and parsed here, the
// hint's marker against the first region's centre projected with the page's camera.
//
// Uses /work/shared/data/meshes/spot.obj when present, else an icosphere written here.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { inflateRawSync } from 'node:zlib';
import {
  dragPath, haveShared, icosphereOff, launchBrowser, openApp, pageCamera, parseMesh, pointOnInput, project, screenRaycaster, settled,
  distanceToPath, sharedMeshes, startServer, stopServer,
} from './harness.mjs';

const work = mkdtempSync(join(tmpdir(), 'polychrome-views-'));

let meshPath = join(sharedMeshes, 'spot.obj');
if (!haveShared) {
  console.log(`# ${sharedMeshes} is absent: the views tests run on an icosphere written here`);
  meshPath = join(work, 'sphere.off');
  writeFileSync(meshPath, icosphereOff(4).text);
}
const mesh = parseMesh(meshPath);
let context, server, url, page;

before(async () => {
  ({ proc: server, url } = await startServer(meshPath, ['--session-dir', join(work, 'session')]));
  context = await launchBrowser(join(work, 'profile'));
  page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (e) => console.error('page error:', e.message));
  await openApp(page, url);
});

after(async () => {
  if (context) await context.close();
  await stopServer(server);
  rmSync(work, { recursive: true, force: true });
});

const api = (path) => fetch(new URL(path, url));

/// GET /api/crisp-geometry decoded here (the format of web/README.md), as a mesh for the raycaster.
async function crispGeometry() {
  const r = await api('/api/crisp-geometry');
  assert.equal(r.status, 200);
  const buf = Buffer.from(await r.arrayBuffer());
  assert.equal(buf.readUInt32LE(0), 0x4d4f4547);
  assert.equal(buf.readUInt32LE(4), 2);
  const [V, T, K] = [buf.readUInt32LE(8), buf.readUInt32LE(12), buf.readUInt32LE(16)];
  let o = 24;
  const positions = [], faces = [], labels = [], rgb = [];
  for (let v = 0; v < V; ++v, o += 12) positions.push([buf.readFloatLE(o), buf.readFloatLE(o + 4), buf.readFloatLE(o + 8)]);
  for (let t = 0; t < T; ++t, o += 12) faces.push([buf.readUInt32LE(o), buf.readUInt32LE(o + 4), buf.readUInt32LE(o + 8)]);
  o += 4 * T;  // triangle_face
  for (let t = 0; t < T; ++t, o += 4) labels.push(buf.readInt32LE(o));
  for (let k = 0; k < K; ++k, o += 3) rgb.push([buf[o], buf[o + 1], buf[o + 2]]);
  return { V, T, K, positions, faces, labels, rgb, version: Number(r.headers.get('x-polychrome-version')) };
}

/// The entries of a zip archive (stored or deflated), read through its central directory.
function unzip(bytes) {
  let eocd = bytes.length - 22;
  while (eocd >= 0 && bytes.readUInt32LE(eocd) !== 0x06054b50) --eocd;
  assert.ok(eocd >= 0, 'a zip end-of-central-directory record');
  const n = bytes.readUInt16LE(eocd + 10);
  let p = bytes.readUInt32LE(eocd + 16);
  const out = {};
  for (let i = 0; i < n; ++i) {
    assert.equal(bytes.readUInt32LE(p), 0x02014b50, 'a central directory entry');
    const method = bytes.readUInt16LE(p + 10), size = bytes.readUInt32LE(p + 20);
    const nameLen = bytes.readUInt16LE(p + 28), extraLen = bytes.readUInt16LE(p + 30), commentLen = bytes.readUInt16LE(p + 32);
    const local = bytes.readUInt32LE(p + 42);
    const name = bytes.subarray(p + 46, p + 46 + nameLen).toString('utf8');
    const dataAt = local + 30 + bytes.readUInt16LE(local + 26) + bytes.readUInt16LE(local + 28);
    const data = bytes.subarray(dataAt, dataAt + size);
    out[name] = method === 0 ? data : inflateRawSync(data);
    p += 46 + nameLen + extraLen + commentLen;
  }
  return out;
}

/// The label a pixel's color shows: the nearest of `choices` (sRGB) after scaling both to
/// their largest channel (the shading changes brightness, not hue); null for dark pixels.
function nearestChoice(px, choices) {
  const m = Math.max(...px);
  if (m < 40) return null;
  let best = null, bestD = Infinity;
  choices.forEach((c, i) => {
    const cm = Math.max(...c, 1);
    const d = Math.hypot(...[0, 1, 2].map((k) => px[k] / m - c[k] / cm));
    if (d < bestD) { bestD = d; best = i; }
  });
  return best;
}

const RED = '#e6194b', BLUE = '#4363d8', GREEN = '#3cb44b';
const GRAY = [128, 128, 128];

async function paint(color, from, to) {
  await page.evaluate((c) => window.polychrome.setColor(c), color);
  const visited = await dragPath(page, [from, to]);
  assert.equal((await settled(page)).error, null);
  return visited;
}

/// A grid of canvas pixels, `step` apart.
async function grid(step) {
  const b = await page.locator('#canvas').boundingBox();
  const pts = [];
  for (let y = step / 2; y < b.height; y += step) for (let x = step / 2; x < b.width; x += step) pts.push([x, y]);
  return pts;
}

const pixels = (pts) => page.evaluate((p) => window.polychrome.debug.pixels(p), pts);
const press = async (key) => { await page.mouse.move(1, 1); await page.keyboard.press(key); await settled(page); };

describe('the crisp view', () => {
  test('two strokes: every sampled pixel shows the region color of the crisp triangle under it', async () => {
    const cam = await pageCamera(page);
    const ray = screenRaycaster(mesh, cam);
    const [cx, cy] = [cam.width / 2, cam.height / 2];
    for (const x of [cx - 70, cx - 20, cx + 20, cx + 70]) assert.ok(ray(x, cy), `the mesh is under (${x}, ${cy})`);
    await paint(RED, [cx - 70, cy], [cx - 20, cy]);
    await paint(BLUE, [cx + 20, cy], [cx + 70, cy]);
    await page.locator('#show-strokes').uncheck();  // the strokes' lines would cover pixels
    const pts = await grid(10);
    const before = await pixels(pts);

    await press('c');
    await page.waitForFunction(() => window.polychrome.debug.crispShown() && window.polychrome.crispVersion === window.polychrome.colorsVersion);
    const crisp = await crispGeometry();
    assert.equal(crisp.K, 2);
    const crispRay = screenRaycaster(crisp, cam);
    const shown = await pixels(pts);
    const choices = [...crisp.rgb, GRAY];
    let checked = 0, wrong = [];
    const seen = new Set();
    pts.forEach(([x, y], i) => {
      const hit = crispRay(x, y);
      if (!hit) return;
      const label = crisp.labels[hit.face];
      // Away from the region borders and the silhouette (antialiasing): the neighbours agree.
      for (const [dx, dy] of [[-3, 0], [3, 0], [0, -3], [0, 3]]) {
        const h = crispRay(x + dx, y + dy);
        if (!h || crisp.labels[h.face] !== label) return;
      }
      const got = nearestChoice(shown[i], choices);
      if (got === null) return;
      ++checked;
      seen.add(label);
      const want = label >= 0 ? label : crisp.K;
      if (got !== want) wrong.push(`(${x}, ${y}) shows ${shown[i]}, the crisp triangle ${hit.face} has label ${label}`);
    });
    assert.ok(checked >= 200, `${checked} pixels checked`);
    assert.ok(seen.has(0) && seen.has(1), `both regions are on screen (${[...seen]})`);
    assert.ok(wrong.length <= 0.02 * checked, `${wrong.length} of ${checked} pixels in the wrong color:\n${wrong.slice(0, 10).join('\n')}`);

    await press('c');
    assert.equal(await page.evaluate(() => window.polychrome.debug.crispShown()), false);
    const after = await pixels(pts);
    const worst = Math.max(...after.map((p, i) => Math.max(...[0, 1, 2].map((k) => Math.abs(p[k] - before[i][k])))));
    assert.ok(worst <= 2, `turning the crisp view off restores the blended view (largest channel difference ${worst})`);
    await page.locator('#show-strokes').check();
  });

  test('painting in the crisp view lands on the input mesh and the crisp mesh follows the new colors', async () => {
    await press('c');
    await page.waitForFunction(() => window.polychrome.debug.crispShown());
    const cam = await pageCamera(page);
    const [cx, cy] = [cam.width / 2, cam.height / 2];
    const visited = await paint(GREEN, [cx - 20, cy + 40], [cx + 20, cy + 40]);
    const scribbles = await (await api('/api/scribbles')).json();
    const green = scribbles.strokes.filter((s) => s.color === GREEN);
    assert.equal(green.length, 1);
    for (const p of green[0].points) {
      const [px, py] = project(cam, pointOnInput(mesh, p));
      assert.ok(distanceToPath([px, py], visited) <= 2, `point ${JSON.stringify(p)} projects onto the drag`);
    }
    await page.waitForFunction(() => window.polychrome.crispVersion === window.polychrome.status.version);
    const crisp = await crispGeometry();
    assert.equal(crisp.K, 3);
    const pageT = await page.evaluate(() => window.polychrome.crispGeometry.T);
    assert.equal(pageT, crisp.T, 'the page shows the current crisp mesh');
    await press('c');
  });
});

describe('exports', () => {
  const download = async (id) => {
    const [d] = await Promise.all([page.waitForEvent('download'), page.locator(`#${id}`).click()]);
    return readFileSync(await d.path());
  };
  const modelTriangles = (bytes) => {
    const files = unzip(bytes);
    assert.ok(files['3D/3dmodel.model'], `3D/3dmodel.model in ${Object.keys(files)}`);
    const xml = files['3D/3dmodel.model'].toString('utf8');
    return [...xml.matchAll(/<triangle\b([^>]*)\/?>/g)].map((m) => ({
      paint: (/\bpaint_color="([^"]*)"/.exec(m[1]) || [])[1], mmu: (/\bslic3rpe:mmu_segmentation="([^"]*)"/.exec(m[1]) || [])[1] }));
  };

  test('the crisp 3MF holds the crisp triangles, each painted with its region\'s extruder', async () => {
    await page.locator('#export-crisp').check();
    const crisp = await crispGeometry();
    const tris = modelTriangles(await download('download-3mf'));
    assert.equal(tris.length, crisp.T);
    const code = new Map();  // label → its paint code, one each
    tris.forEach((t, i) => {
      const l = crisp.labels[i];
      if (l < 0) { assert.equal(t.paint, undefined); return; }
      assert.ok(t.paint && t.paint === t.mmu, `triangle ${i}: paint_color ${t.paint}, mmu_segmentation ${t.mmu}`);
      if (!code.has(l)) code.set(l, t.paint);
      assert.equal(t.paint, code.get(l), `triangle ${i} (label ${l}) has its label's code`);
    });
    assert.equal(code.size, crisp.K);
    assert.equal(new Set(code.values()).size, crisp.K, 'one code per label');

    const ply = await download('download-ply');
    const header = ply.subarray(0, ply.indexOf('end_header')).toString('latin1');
    assert.equal(Number(/element face (\d+)/.exec(header)[1]), crisp.T, 'the crisp PLY has the crisp triangles');
    const obj = (await download('download-obj')).toString('utf8');
    assert.equal((obj.match(/^f /gm) || []).length, crisp.T, 'the crisp OBJ has the crisp triangles');
    assert.equal((await download('download-glb')).readUInt32LE(0), 0x46546c67, 'glTF binary');

    await page.locator('#export-crisp').uncheck();
    const plain = modelTriangles(await download('download-3mf'));
    const inputT = mesh.faces.reduce((s, f) => s + f.length - 2, 0);
    assert.equal(plain.length, inputT, 'without crisp: the input triangles');
    assert.ok(plain.every((t) => t.paint), 'every input triangle painted');
  });
});

describe('the uncertainty overlay', () => {
  /// The centroid of the canvas's pixels near `rgb` (the first region's magenta ring, the
  /// white dots at the centres), in CSS pixels, and their count.
  const pixelsLike = (rgb) => page.evaluate((want) => {
    window.polychrome.debug.pixels([]);  // renders
    const c = document.getElementById('canvas'), s = c.width / c.clientWidth;
    const ctx = Object.assign(document.createElement('canvas'), { width: c.width, height: c.height }).getContext('2d');
    ctx.drawImage(c, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let n = 0, sx = 0, sy = 0;
    for (let i = 0; i < d.length; i += 4)
      if (Math.abs(d[i] - want[0]) < 40 && Math.abs(d[i + 1] - want[1]) < 40 && Math.abs(d[i + 2] - want[2]) < 40) { ++n; sx += (i / 4) % c.width; sy += Math.floor(i / 4 / c.width); }
    return n ? { n, x: sx / n / s, y: sy / n / s } : { n };
  }, rgb);
  const magenta = () => pixelsLike([255, 0, 255]);

  test('dark where uncertain, the marker at the first region\'s centre, refreshed after a change, restored when off', async () => {
    await page.locator('#show-strokes').uncheck();
    const before = await page.evaluate(() => window.polychrome.debug.shownColors());
    assert.equal((await magenta()).n, 0, 'no hint before the overlay is on');
    await press('u');
    await page.waitForFunction(() => window.polychrome.uncertainty && window.polychrome.uncertainty.version === window.polychrome.status.version);
    let u = await (await api('/api/uncertainty')).json();
    assert.ok(u.regions.length >= 1, 'an uncertain region');

    const shown = await page.evaluate(() => window.polychrome.debug.shownColors());
    let lo = -1, hi = -1;
    u.margin.forEach((m, v) => { if (m === null) return; if (lo < 0 || m < u.margin[lo]) lo = v; if (hi < 0 || m > u.margin[hi]) hi = v; });
    const lum = (v) => shown[3 * v] + shown[3 * v + 1] + shown[3 * v + 2];
    assert.ok(lum(lo) < 0.5 * lum(hi), `the least certain vertex is darker (${lum(lo)}) than the most certain (${lum(hi)})`);

    const checkMarker = async () => {
      const cam = await pageCamera(page);
      const [px, py] = project(cam, u.regions[0].center);
      const m = await magenta();
      if (process.env.VIEWS_SHOT) await page.screenshot({ path: process.env.VIEWS_SHOT });
      assert.ok(m.n > 20, `the first region's ring is drawn (${m.n} pixels)`);
      // The dots: the first region's (12 px) alone near its centre, the others (8 px) elsewhere.
      const dots = await page.evaluate(([x0, y0]) => {
        window.polychrome.debug.pixels([]);
        const c = document.getElementById('canvas'), s = c.width / c.clientWidth;
        const ctx = Object.assign(document.createElement('canvas'), { width: c.width, height: c.height }).getContext('2d');
        ctx.drawImage(c, 0, 0);
        const r = Math.ceil(16 * s), d = ctx.getImageData(Math.round(x0 * s) - r, Math.round(y0 * s) - r, 2 * r, 2 * r).data;
        let n = 0, sx = 0, sy = 0;
        for (let i = 0; i < d.length; i += 4)
          if (d[i] > 240 && d[i + 1] > 240 && d[i + 2] > 240) { ++n; sx += (i / 4) % (2 * r); sy += Math.floor(i / 4 / (2 * r)); }
        return { n, x: (Math.round(x0 * s) - r + sx / n) / s, y: (Math.round(y0 * s) - r + sy / n) / s };
      }, [px, py]);
      assert.ok(dots.n >= 50, `the marker is drawn near the region's centre (${dots.n} white pixels within 16 px)`);
      assert.ok(Math.hypot(dots.x - px, dots.y - py) <= 2,
        `the marker's centre (${dots.x.toFixed(1)}, ${dots.y.toFixed(1)}) is at the region's centre (${px.toFixed(1)}, ${py.toFixed(1)})`);
    };
    await checkMarker();

    // A change: the overlay and the hint follow the new propagation.
    const cam = await pageCamera(page);
    const ray = screenRaycaster(mesh, cam);
    const [cx, cy] = [cam.width / 2, cam.height / 2];
    const y = [cy + 90, cy + 70, cy - 50, cy - 70].find((yy) => [-20, -10, 0, 10, 20].every((dx) => ray(cx + dx, yy)));
    assert.ok(y !== undefined, 'a row on the mesh for the next stroke');
    const strokesBefore = (await settled(page)).strokes;
    await paint(RED, [cx - 20, y], [cx + 20, y]);
    assert.equal((await settled(page)).strokes, strokesBefore + 1, 'the stroke was added');
    await page.waitForFunction(() => window.polychrome.uncertainty.version === window.polychrome.status.version);
    u = await (await api('/api/uncertainty')).json();
    const pageRegion = await page.evaluate(() => window.polychrome.uncertainty.regions[0].center);
    assert.deepEqual(pageRegion, u.regions[0].center);
    await checkMarker();

    await press('u');
    assert.equal((await magenta()).n, 0, 'the hint is gone');
    await page.evaluate(() => window.polychrome.debug.pixels([]));
    const restored = await page.evaluate(() => window.polychrome.debug.shownColors());
    const blended = await page.evaluate(() => { const b = window.polychrome.colorBytes; return Array.from(b); });
    // Off: the blend of the current colors again (the change above altered them since `before`).
    assert.equal(restored.length, before.length);
    const srgb = (x) => (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055) * 255;
    const worst = Math.max(...restored.map((x, i) => Math.abs(srgb(x) - blended[i])));
    assert.ok(worst <= 1, `the blended colors are shown again (worst ${worst})`);
  });
});

describe('the crisp view after clearing', () => {
  test('no region colors are left on the crisp mesh', async () => {
    await press('c');
    await page.waitForFunction(() => window.polychrome.debug.crispShown());
    await page.locator('#clear-all').click();
    await settled(page);
    await page.waitForFunction(() => window.polychrome.status.strokes === 0 && window.polychrome.crispVersion === window.polychrome.status.version);
    const crisp = await crispGeometry();
    assert.equal(crisp.K, 0);
    const shown = await page.evaluate(() => ({ K: window.polychrome.crispGeometry.K, T: window.polychrome.crispGeometry.T }));
    assert.deepEqual(shown, { K: 0, T: crisp.T });
    const cam = await pageCamera(page);
    const px = await pixels([[cam.width / 2, cam.height / 2]]);
    assert.ok(Math.max(...px[0]) - Math.min(...px[0]) <= 6, `the mesh is gray (${px[0]})`);
    await press('c');
  });
});
