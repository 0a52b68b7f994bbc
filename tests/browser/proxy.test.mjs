// The app through a proxy (`serve --proxy FACES`): after a stroke the page shows the proxy's
// answer ("preview (proxy)" in the status line; the colors of `colorize --proxy FACES --no-band`),
// then picks up the full-resolution version by its polling (the colors of `colorize --proxy
// FACES`, band included). Where the strokes landed is read with the test's own raycast: every
// face under the drag has a vertex in the stroke's color, in the preview and at full resolution.
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import {
  binary, dragPath, hexRGB, icosphereOff, launchBrowser, openApp, pageCamera, parseMesh, plyVertexColors,
  screenRaycaster, settled, startServer, stopServer,
} from './harness.mjs';

const PROXY = 5000;
const work = mkdtempSync(join(tmpdir(), 'polychrome-proxy-'));
const sphere = icosphereOff(5, { radius: (p) => 1 + 0.08 * Math.sin(5 * p[0]) * Math.cos(4 * p[1]) });  // 20,480 faces
const meshPath = join(work, 'sphere.off');
writeFileSync(meshPath, sphere.text);
let server, url, context, page;

before(async () => {
  // The band of this small mesh is there within 0.2 s, before the page has shown the preview;
  // the server holds each band 3 s (a test hook) so that the preview can be checked.
  ({ proc: server, url } = await startServer(meshPath, ['--session-dir', join(work, 'session'), '--proxy', String(PROXY)],
    { POLYCHROME_TEST_HOLD_BAND_MS: '3000' }));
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

/// `polychrome colorize` on the server's saved scribbles with `extra` options: its vertex colors.
function cliColors(scribbles, extra) {
  const s = join(work, 'saved.json'), out = join(work, 'cli.ply');
  writeFileSync(s, JSON.stringify(scribbles));
  execFileSync(binary, ['colorize', '-q', meshPath, '--scribbles', s, '-o', out, '--no-cache', '--proxy', String(PROXY), ...extra]);
  return plyVertexColors(readFileSync(out)).colors;
}

function maxDifference(a, b) {
  assert.equal(a.length, b.length);
  let d = 0;
  for (let i = 0; i < a.length; ++i) d = Math.max(d, Math.abs(a[i] - b[i]));
  return d;
}

/// Every face the test's ray hits under the drag has a vertex of exactly the stroke color (±1):
/// the paper's rule, the stroke colors the vertex of each crossed face closest to it.
function checkLanded(mesh, ray, visited, colors, hex, label) {
  const want = hexRGB(hex);
  let faces = 0;
  for (const [x, y] of visited) {
    const hit = ray(x, y);
    if (!hit) continue;
    ++faces;
    const ok = mesh.faces[hit.face].some((v) => [0, 1, 2].every((k) => Math.abs(colors[3 * v + k] - want[k]) <= 1));
    assert.ok(ok, `${label}: face ${hit.face} under (${x.toFixed(0)}, ${y.toFixed(0)}) has no vertex in ${hex}`);
  }
  assert.ok(faces >= 10, `${label}: ${faces} faces hit under the drag`);
}

test('a stroke shows the proxy preview, then the full-resolution colors; both where the drag went', async (t) => {
  const mesh = parseMesh(meshPath);
  const cam = await pageCamera(page);
  const ray = screenRaycaster(mesh, cam);
  const st0 = await (await fetch(new URL('/api/status', url))).json();
  assert.equal(st0.proxy.faces, PROXY);
  // Every resolution the page's status shows, in order.
  await page.evaluate(() => {
    window.seenResolutions = [];
    new MutationObserver(() => window.seenResolutions.push(document.body.dataset.resolution))
      .observe(document.body, { attributes: true, attributeFilter: ['data-resolution'] });
  });
  const red = '#e6194b', blue = '#4363d8';
  const cx = cam.width / 2, cy = cam.height / 2, w = cam.width * 0.12;
  const visitedRed = await dragPath(page, [[cx - w, cy - 70], [cx + w, cy - 70]]);
  await page.locator(`.swatch[data-color="${blue}"]`).click();
  const visitedBlue = await dragPath(page, [[cx - w, cy + 70], [cx + w, cy + 70]]);
  const s = await settled(page);
  assert.equal(s.error, null);
  const shown = await page.evaluate(() => ({ resolution: document.body.dataset.resolution, version: Number(document.body.dataset.version),
    status: document.getElementById('status-text').textContent,
    colorsVersion: window.polychrome.colorsVersion, colors: Array.from(window.polychrome.colorBytes) }));
  const saved = await (await fetch(new URL('/api/scribbles', url))).json();
  assert.deepEqual([...new Set(saved.strokes.map((x) => x.color))], [red, blue]);

  // The preview: the status says so, and the colors are the proxy's answer, transferred.
  assert.equal(shown.resolution, 'preview', `the page shows the preview (seen: ${await page.evaluate(() => window.seenResolutions.join(','))})`);
  assert.match(shown.status, /preview \(proxy\)/);
  assert.equal(shown.colorsVersion, shown.version, 'the status line describes the colors shown');
  assert.ok(maxDifference(shown.colors, cliColors(saved, ['--no-band'])) <= 1, 'the preview is the proxy result, transferred');
  checkLanded(mesh, ray, visitedRed, shown.colors, red, 'preview, red');
  checkLanded(mesh, ray, visitedBlue, shown.colors, blue, 'preview, blue');

  // The full-resolution version, picked up by the page's polling.
  await page.waitForFunction(() => document.body.dataset.resolution === 'full' &&
    window.polychrome.colorsVersion === Number(document.body.dataset.version), null, { timeout: 120000 });
  const full = await page.evaluate(() => ({ status: document.getElementById('status-text').textContent,
    colorsVersion: window.polychrome.colorsVersion, colors: Array.from(window.polychrome.colorBytes) }));
  assert.match(full.status, /full resolution/);
  assert.ok(full.colorsVersion > shown.colorsVersion);
  const cli = cliColors(saved, []);
  assert.ok(maxDifference(full.colors, cli) <= 1, 'the page shows colorize --proxy\'s colors');
  assert.ok(maxDifference(full.colors, shown.colors) > 1, 'the band changed the preview');
  t.diagnostic(`full vs preview: ${maxDifference(full.colors, shown.colors)}/255`);
  checkLanded(mesh, ray, visitedRed, full.colors, red, 'full, red');
  checkLanded(mesh, ray, visitedBlue, full.colors, blue, 'full, blue');
});

test('when the band is there before the page has read the preview, the status line says full resolution', async () => {
  // No hold: the band of this mesh follows the preview within about 0.2 s, while the page is
  // still fetching the preview's colors. The page must then describe the colors it shows.
  const { proc, url: url2 } = await startServer(meshPath, ['--session-dir', join(work, 'session2'), '--proxy', String(PROXY)]);
  const ctx = await launchBrowser(join(work, 'profile2'));
  try {
    const p = ctx.pages()[0] || await ctx.newPage();
    await openApp(p, url2);
    const cam = await pageCamera(p);
    for (const dy of [-70, 70]) {
      await dragPath(p, [[cam.width / 2 - 60, cam.height / 2 + dy], [cam.width / 2 + 60, cam.height / 2 + dy]]);
      const s = await settled(p);
      assert.equal(s.error, null);
      const shown = await p.evaluate(() => ({ resolution: document.body.dataset.resolution,
        version: Number(document.body.dataset.version), colorsVersion: window.polychrome.colorsVersion }));
      assert.equal(shown.colorsVersion, shown.version, `status of version ${shown.version} (${shown.resolution}) over colors of version ${shown.colorsVersion}`);
    }
  } finally {
    await ctx.close();
    await stopServer(proc);
  }
});
