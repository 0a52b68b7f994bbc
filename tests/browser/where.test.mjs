// Where things land: strokes painted on real meshes are read back from the server's scribble
// file against the *input mesh* (parsed here) and checked against the mouse path, with the
// page's camera and an independent raycast; loaded strokes are drawn on their points; the
// valleys overlay covers the triangles `polychrome analyze --show valleys` marks.
//
// Needs ../shared/data/meshes beside the checkout (skips, saying so, when it is absent).
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import {
  binary, dist3, distanceToPath, dragPath, haveShared, hexRGB, launchBrowser, openApp, pageCamera, parseMesh,
  plyVertexColors, pointOnInput, project, screenRaycaster, settled, sharedMeshes, startServer, stopServer,
} from './harness.mjs';

const skip = haveShared ? false : `${sharedMeshes} is absent: the tests on the shared meshes are skipped`;
if (skip) console.log(`# ${skip}`);

const work = mkdtempSync(join(tmpdir(), 'polychrome-where-'));
let context;
before(async () => { if (!skip) context = await launchBrowser(join(work, 'profile')); });
after(async () => {
  if (context) await context.close();
  rmSync(work, { recursive: true, force: true });
});

/// A horizontal segment through the canvas centre whose ends hit the mesh (found with the
/// test's own raycast, not the page's).
/// A horizontal segment of at most 2·halfWidth pixels near row y0 whose every 4th pixel hits
/// the mesh (found with the test's own raycast, not the page's).
function segmentOnMesh(ray, cam, y0, halfWidth) {
  let best = null;
  for (const dy of [0, 8, -8, 16, -16, 24, -24, 36, -36, 48, -48, 64, -64]) {
    const y = y0 + dy;
    let run = null;
    for (let x = 4; x < cam.width - 4; x += 4) {
      if (ray(x, y)) { run = run || [x, x]; run[1] = x; if (!best || run[1] - run[0] > best[1] - best[0]) best = [...run, y]; }
      else run = null;
    }
    if (best && best[1] - best[0] >= 2 * halfWidth + 16) break;
  }
  if (!best || best[1] - best[0] < 40) throw new Error(`no horizontal segment on the mesh near y=${y0}`);
  const mid = (best[0] + best[1]) / 2, w = Math.min(halfWidth, (best[1] - best[0]) / 2 - 8);
  return [[mid - w, best[2]], [mid + w, best[2]]];
}

/// Each saved point projects within `tol` pixels of `offset` from the drag path, and lies on
/// the surface the test's own ray through that pixel hits first.
function checkWhere(mesh, ray, cam, points, visited, { offset = 0, tol = 2, label, min = 3 }) {
  assert.ok(points.length >= min, `${label}: ${points.length} points`);
  let worst = 0, worstPx = 0;
  for (const p of points) {
    const x = pointOnInput(mesh, p);
    const [px, py] = project(cam, x);
    const d = distanceToPath([px, py], visited);
    worstPx = Math.max(worstPx, Math.abs(d - offset));
    assert.ok(Math.abs(d - offset) <= tol,
      `${label}: point ${JSON.stringify(p)} projects ${d.toFixed(1)} px from the drag (expected ${offset} ± ${tol})`);
    const hit = ray(px, py);
    assert.ok(hit, `${label}: the ray through (${px.toFixed(1)}, ${py.toFixed(1)}) misses the input mesh`);
    const e = dist3(hit.point, x) / mesh.diagonal;
    worst = Math.max(worst, e);
    assert.ok(e < 2e-3, `${label}: point ${JSON.stringify(p)} is ${(100 * e).toFixed(2)}% of the diagonal from the surface seen at its pixel`);
  }
  return { worstPx, worst };
}

const meshes = [
  { file: 'spot.obj', name: 'spot (triangles, 5.9K faces)' },
  { file: 'beast.obj', name: 'beast (quads and polygons, 32K faces)' },
  { file: 'nefertiti.obj', name: 'nefertiti (100K faces, z up)' },
  { file: 'igea.ply', name: 'igea (268K faces, binary PLY triangle strips)' },
];

const only = process.env.POLYCHROME_MESHES ? process.env.POLYCHROME_MESHES.split(',') : null;
for (const m of meshes.filter((x) => !only || only.includes(x.file))) {
  describe(`where strokes land on ${m.name}`, { skip }, () => {
    let mesh, server, url, page, cam, ray;
    before(async () => {
      mesh = parseMesh(join(sharedMeshes, m.file));
      ({ proc: server, url } = await startServer(join(sharedMeshes, m.file), ['--session-dir', join(work, m.file)]));
      page = await context.newPage();
      page.on('pageerror', (e) => console.error('page error:', e.message));
      await openApp(page, url);
      cam = await pageCamera(page);
      ray = screenRaycaster(mesh, cam);
    });
    after(async () => {
      if (page) await page.close();
      await stopServer(server);
    });

    test('the page and the test read the same mesh', async () => {
      const g = await page.evaluate(() => ({ V: window.polychrome.geometry.V, F: window.polychrome.geometry.F,
        p: Array.from(window.polychrome.geometry.positions.subarray(0, 30)) }));
      assert.equal(g.V, mesh.positions.length);
      assert.equal(g.F, mesh.faces.length);
      for (let i = 0; i < 30; ++i) assert.ok(Math.abs(g.p[i] - mesh.positions[Math.floor(i / 3)][i % 3]) < 1e-4);
    });

    test('painted points lie under the mouse path; the colors there are the stroke colors', async (t) => {
      const red = '#e6194b', blue = '#4363d8';
      const pathA = segmentOnMesh(ray, cam, cam.height * 0.42, cam.width * 0.12);
      const visitedA = await dragPath(page, pathA);
      await page.locator('.swatch[data-color="#4363d8"]').click();
      const pathB = segmentOnMesh(ray, cam, cam.height * 0.62, cam.width * 0.1);
      const visitedB = await dragPath(page, pathB);
      const s = await settled(page);
      assert.equal(s.error, null);
      const saved = await (await fetch(new URL('/api/scribbles', url))).json();
      // A drag that crosses a silhouette is sent as several lines: check every one.
      const ofColor = (c) => saved.strokes.filter((x) => x.color === c);
      assert.deepEqual([...new Set(saved.strokes.map((x) => x.color))], [red, blue]);
      const check = (c, visited) => ofColor(c).map((x) => checkWhere(mesh, ray, cam, x.points, visited, { label: `${c} stroke`, min: 1 }));
      const all = [...check(red, visitedA), ...check(blue, visitedB)];
      const a = { worstPx: Math.max(...all.map((x) => x.worstPx)), worst: Math.max(...all.map((x) => x.worst)) }, b = a;
      t.diagnostic(`worst: ${Math.max(a.worstPx, b.worstPx).toFixed(2)} px, ${(100 * Math.max(a.worst, b.worst)).toFixed(3)}% of the diagonal`);

      // The colors at the painted place: a corner of each point's face has the stroke's color.
      const colors = await page.evaluate(() => Array.from(window.polychrome.colorBytes));
      for (const hex of [red, blue]) {
        const want = hexRGB(hex);
        let ok = 0;
        const pts = ofColor(hex).flatMap((x) => x.points).filter((p) => p.face !== undefined);
        for (const p of pts) {
          const f = mesh.faces[p.face];
          if (f.some((v) => want.every((c, i) => Math.abs(colors[3 * v + i] - c) <= 1))) ++ok;
        }
        assert.ok(pts.length > 0 && ok >= 0.9 * pts.length, `${hex}: ${ok} of ${pts.length} painted faces have a corner in the stroke color`);
      }
      // The page itself shows the same vertex colors as the server.
      const server8 = new Uint8Array(await (await fetch(new URL('/api/colors', url))).arrayBuffer());
      assert.deepEqual(colors, Array.from(server8));
    });

    test('a wide brush puts its side lines at ± brush/2 pixels of the path', async () => {
      const n = (await settled(page)).strokes;
      await page.locator('#brush').fill('24');
      const path = segmentOnMesh(ray, cam, cam.height * 0.5, cam.width * 0.1);
      const visited = await dragPath(page, path);
      await page.locator('#brush').fill('6');
      assert.equal((await settled(page)).error, null);
      const saved = await (await fetch(new URL('/api/scribbles', url))).json();
      const added = saved.strokes.slice(n);
      assert.ok(added.length >= 3, `${added.length} lines`);
      checkWhere(mesh, ray, cam, added[0].points, visited, { label: 'centre line' });
      for (const line of added.slice(1)) if (line.points.length >= 3)
        checkWhere(mesh, ray, cam, line.points, visited, { offset: 12, tol: 3, label: 'side line' });
    });

    test('a feature line lies under the mouse path', async () => {
      const n = (await settled(page)).features;
      await page.keyboard.press('f');
      const path = segmentOnMesh(ray, cam, cam.height * 0.55, cam.width * 0.08);
      const visited = await dragPath(page, path);
      await page.keyboard.press('p');
      assert.equal((await settled(page)).error, null);
      const saved = await (await fetch(new URL('/api/scribbles', url))).json();
      // A drag across a silhouette is sent as several lines: every point of every one is checked.
      const added = saved.feature_lines.slice(n);
      assert.ok(added.reduce((k, l) => k + l.points.length, 0) >= 3, `${added.length} feature lines`);
      for (const line of added) checkWhere(mesh, ray, cam, line.points, visited, { label: 'feature line', min: 1 });
    });

    test('a loaded file is drawn on its points, and the eraser removes the stroke under the cursor', async () => {
      // Three strokes on faces the test finds visible with its own raycast.
      const strokes = [];
      const colors = ['#00ff00', '#ff00ff', '#00ffff'];
      for (let k = 0; k < 3; ++k) {
        const pts = [];
        const [[x0, py], [x1]] = segmentOnMesh(ray, cam, cam.height * (0.4 + 0.1 * k), 30);
        for (let i = 0; i < 6; ++i) {
          const px = x0 + ((x1 - x0) * i) / 5;
          const hit = ray(px, py);
          if (!hit) continue;
          const f = mesh.faces[hit.face];
          // Barycentric coordinates of the hit on the face's first triangle (when it is there).
          const [a, b, c] = [f[0], f[1], f[2]].map((v) => mesh.positions[v]);
          const bary = barycentric(hit.point, a, b, c);
          if (bary.some((w) => w < -1e-6)) pts.push({ position: hit.point });
          else pts.push({ face: hit.face, bary: bary.map((w) => Math.max(0, w)) });
        }
        assert.ok(pts.length >= 3, `stroke ${k} has visible points`);
        strokes.push({ color: colors[k], points: pts });
      }
      const file = join(work, `${m.file}.load.json`);
      writeFileSync(file, JSON.stringify({ format: 'polychrome-scribbles', version: 1, strokes }));
      await page.locator('#load-scribbles').setInputFiles(file);
      await page.waitForFunction((c) => window.polychrome.scribbles.strokes.length === 3 &&
        window.polychrome.scribbles.strokes[2].color === c, colors[2]);
      assert.equal((await settled(page)).error, null);
      const lines = await page.evaluate(() => window.polychrome.debug.strokeLines());
      assert.equal(lines.length, 3);
      const lift = 0.002 * mesh.diagonal;
      for (let k = 0; k < 3; ++k) {
        assert.equal(lines[k].color, colors[k]);
        assert.equal(lines[k].points.length, strokes[k].points.length);
        strokes[k].points.forEach((p, i) => {
          const d = dist3(lines[k].points[i], pointOnInput(mesh, p));
          assert.ok(d <= 1.5 * lift + 1e-4 * mesh.diagonal, `stroke ${k} point ${i} drawn ${(d / mesh.diagonal * 100).toFixed(3)}% of the diagonal away`);
        });
      }
      // Erase the middle stroke by dragging the eraser along its points.
      await page.keyboard.press('e');
      const mid = strokes[1].points.map((p) => project(cam, pointOnInput(mesh, p)).slice(0, 2));
      await dragPath(page, [mid[0], mid[mid.length - 1]], { steps: 10 });
      await page.keyboard.press('p');
      assert.equal((await settled(page)).error, null);
      const left = (await (await fetch(new URL('/api/scribbles', url))).json()).strokes.map((s) => s.color);
      assert.deepEqual(left, [colors[0], colors[2]]);
    });
  });
}

function barycentric(p, a, b, c) {
  const v0 = [0, 1, 2].map((k) => b[k] - a[k]), v1 = [0, 1, 2].map((k) => c[k] - a[k]), v2 = [0, 1, 2].map((k) => p[k] - a[k]);
  const d = (x, y) => x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
  const d00 = d(v0, v0), d01 = d(v0, v1), d11 = d(v1, v1), d20 = d(v2, v0), d21 = d(v2, v1);
  const den = d00 * d11 - d01 * d01;
  const v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  return [1 - v - w, v, w];
}

describe('the valleys overlay on fandisk', { skip: skip || (only !== null && !only.includes('fandisk.obj')) }, () => {
  test('covers the vertices `polychrome analyze --show valleys` marks', async () => {
    const meshPath = join(sharedMeshes, 'fandisk.obj');
    const mesh = parseMesh(meshPath);
    const out = join(work, 'fandisk-valleys.ply');
    execFileSync(binary, ['analyze', meshPath, '--show', 'valleys', '-o', out, '--quiet']);
    const analyzed = plyVertexColors(readFileSync(out));
    assert.equal(analyzed.V, mesh.positions.length);
    const red = new Set();
    for (let v = 0; v < analyzed.V; ++v) if (analyzed.colors[3 * v] === 0xd6 && analyzed.colors[3 * v + 1] === 0x20) red.add(v);
    assert.ok(red.size > 100, `${red.size} valley vertices`);

    const { proc, url } = await startServer(meshPath, ['--session-dir', join(work, 'fandisk')]);
    const page = await context.newPage();
    try {
      await openApp(page, url);
      await page.locator('#show-valleys').check();
      await page.waitForFunction(() => window.polychrome.debug.valleyPositions().length > 0);
      const pos = await page.evaluate(() => window.polychrome.debug.valleyPositions());
      const key = (p) => p.map((x) => Math.fround(x)).join(',');
      const index = new Map(mesh.positions.map((p, v) => [key(p), v]));
      const shown = new Set();
      for (let i = 0; i < pos.length; i += 3) {
        const v = index.get(key([pos[i], pos[i + 1], pos[i + 2]]));
        assert.ok(v !== undefined, 'an overlay corner is a vertex of the input mesh');
        shown.add(v);
      }
      const missing = [...red].filter((v) => !shown.has(v)), extra = [...shown].filter((v) => !red.has(v));
      assert.equal(missing.length, 0, `${missing.length} valley vertices not covered by the overlay`);
      assert.equal(extra.length, 0, `${extra.length} overlay vertices that analyze does not mark`);
    } finally {
      await page.close();
      await stopServer(proc);
    }
  });
});
