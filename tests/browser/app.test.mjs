// The browser app end to end: `polychrome serve` on a small mesh written here, Debian's
// chromium driven by playwright-core, real mouse and keyboard events.
//
//   POLYCHROME_BINARY=build/polychrome node --test tests/browser/app.test.mjs
//   (tests/browser/run.sh builds web/ first and passes the binary)
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { icosphereOff, launchBrowser, startServer as startServe, stopServer } from './harness.mjs';

// ---------------------------------------------------------------- fixtures

const work = mkdtempSync(join(tmpdir(), 'polychrome-browser-'));
/// An icosphere with a bump field, so the shading shows relief.
const sphere = icosphereOff(3, { radius: (p) => 1 + 0.04 * Math.sin(6 * p[0]) * Math.sin(6 * p[1]) * Math.sin(6 * p[2]) });
const meshPath = join(work, 'sphere.off');
writeFileSync(meshPath, sphere.text);
let server, url, context, page;

const startServer = () => startServe(meshPath, ['--session-dir', join(work, 'session')]);

async function api(path, init) {
  const r = await fetch(new URL(path, url), init);
  return r;
}

before(async () => {
  ({ proc: server, url } = await startServer());
  context = await launchBrowser(join(work, 'profile'));
  page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (e) => console.error('page error:', e.message));
  await page.goto(url);
  await page.waitForSelector('body[data-loaded="1"]', { timeout: 60000 });
  await page.waitForSelector('body[data-state="ready"]', { timeout: 120000 });
});

after(async () => {
  if (context) await context.close();
  await stopServer(server);
  rmSync(work, { recursive: true, force: true });
});

// ---------------------------------------------------------------- helpers

async function canvasBox() {
  return page.locator('#canvas').boundingBox();
}

/// Left-drag from (x0, y0) to (x1, y1) relative to the canvas centre, in small steps.
async function drag(x0, y0, x1, y1, options = {}) {
  const b = await canvasBox();
  const cx = b.x + b.width / 2, cy = b.y + b.height / 2;
  await page.mouse.move(cx + x0, cy + y0);
  await page.mouse.down({ button: options.button || 'left' });
  await page.mouse.move(cx + x1, cy + y1, { steps: 25 });
  await page.mouse.up({ button: options.button || 'left' });
}

/// Waits until the app has settled (no change in flight) and returns its counters.
async function settled() {
  return page.evaluate(async () => {
    await window.polychrome.busy;
    const a = window.polychrome;
    return { strokes: a.scribbles.strokes.length, features: (a.scribbles.feature_lines || []).length,
      colorsVersion: a.colorsVersion, version: a.status.version, error: a.lastError };
  });
}

const colorBytes = () => page.evaluate(() => Array.from(window.polychrome.colorBytes));
const serverScribbles = async () => (await api('/api/scribbles')).json();

// Pixels of a PNG, decoded by the page itself (no image library needed here).
async function pngPixels(png) {
  return page.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    return { width: c.width, height: c.height, data: Array.from(g.getImageData(0, 0, c.width, c.height).data) };
  }, png.toString('base64'));
}

function countPixels(px, predicate) {
  let n = 0;
  for (let i = 0; i < px.data.length; i += 4) if (predicate(px.data[i], px.data[i + 1], px.data[i + 2])) ++n;
  return n;
}

// ---------------------------------------------------------------- tests

test('the page shows the mesh with WebGL and the status line', async () => {
  const status = await page.locator('#status-text').textContent();
  assert.match(status, /ready/);
  assert.match(status, new RegExp(`${sphere.V}\\s*vertices`));
  const gl = await page.evaluate(() => !!document.getElementById('canvas').getContext('webgl2'));
  assert.ok(gl, 'WebGL works');
});

test('a left-drag paints one stroke; colors update; Ctrl+Z removes it; Ctrl+Shift+Z restores it', async () => {
  const before = await colorBytes();
  const v0 = (await settled()).colorsVersion;
  await drag(-80, -20, 80, 10);
  const s = await settled();
  assert.equal(s.error, null);
  assert.equal(s.strokes, 1);
  assert.ok(s.colorsVersion > v0, 'new colors were fetched');

  const onServer = await serverScribbles();
  assert.equal(onServer.strokes.length, 1);
  const pts = onServer.strokes[0].points;
  assert.ok(pts.length >= 5, `a stroke of ${pts.length} points`);
  for (const p of pts) {
    assert.ok(Number.isInteger(p.face) && p.face >= 0 && p.face < sphere.F, `face ${p.face}`);
    assert.equal(p.bary.length, 3);
    assert.ok(Math.abs(p.bary[0] + p.bary[1] + p.bary[2] - 1) < 1e-6);
  }
  assert.equal(onServer.strokes[0].color, '#e6194b');

  const after = await colorBytes();
  assert.notDeepEqual(after, before, 'colors in the page changed after the stroke');
  // With one stroke everything reachable takes its color.
  let exact = 0;
  for (let i = 0; i < after.length; i += 3) if (after[i] === 0xe6 && after[i + 1] === 0x19 && after[i + 2] === 0x4b) ++exact;
  assert.ok(exact > sphere.V / 2, `${exact} vertices in the stroke color`);

  await page.keyboard.press('Control+z');
  assert.equal((await settled()).strokes, 0);
  assert.equal((await serverScribbles()).strokes.length, 0, 'the undo reached the server');
  assert.deepEqual(await colorBytes(), before, 'the colors are back');

  await page.keyboard.press('Control+Shift+z');
  assert.equal((await settled()).strokes, 1);
  assert.equal((await serverScribbles()).strokes.length, 1);
});

test('the eyedropper picks the color under the cursor', async () => {
  await page.locator('.swatch[data-color="#3cb44b"]').click();
  assert.equal(await page.evaluate(() => window.polychrome.color), '#3cb44b');
  await page.keyboard.press('i');
  const b = await canvasBox();
  await page.mouse.click(b.x + b.width / 2, b.y + b.height / 2);
  await page.waitForFunction(() => window.polychrome.color === '#e6194b', null, { timeout: 10000 });
  assert.equal(await page.locator('#color').inputValue(), '#e6194b');
  await page.keyboard.press('p');
});

test('right-drag orbits without painting, shift-drag pans without painting', async () => {
  const n = (await settled()).strokes;
  const cam0 = await page.evaluate(() => 0);
  void cam0;
  const snap = () => page.evaluate(() => document.getElementById('canvas').toDataURL());
  const a = await snap();
  await drag(-60, 0, 60, 0, { button: 'right' });
  const b = await snap();
  assert.notEqual(a, b, 'the view changed');
  await page.keyboard.down('Shift');
  await drag(0, 0, 40, 40);
  await page.keyboard.up('Shift');
  await drag(60, 0, -60, 0, { button: 'right' });  // back roughly where it was
  assert.equal((await settled()).strokes, n, 'no stroke was added');
});

test('a second color, then the screenshot shows both stroke colors; PLY export has every vertex', async (t) => {
  // Back to a known view: reload frames the mesh again.
  await page.reload();
  await page.waitForSelector('body[data-loaded="1"]');
  // Red over the upper half, blue over the lower half: the propagation then leaves clearly
  // red and clearly blue regions (a featureless sphere with only two short strokes mixes them).
  await drag(-90, -110, 90, -100);
  await page.locator('.swatch[data-color="#4363d8"]').click();
  await drag(-70, 60, 70, 80);
  await drag(-60, 140, 60, 145);
  const s = await settled();
  assert.equal(s.error, null);
  assert.equal(s.strokes, 4);
  const labels = (await (await api('/api/status')).json()).labels;
  assert.equal(labels, 2);

  // The mesh's own colors, without the stroke overlay drawn in the same colors.
  await page.locator('#show-strokes').uncheck();
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const shot = await page.screenshot({ type: 'png' });
  await page.locator('#show-strokes').check();
  const px = await pngPixels(shot);
  // The lit mesh modulates brightness, not hue: count clearly red and clearly blue pixels.
  const red = countPixels(px, (r, g, b) => r > 90 && r > g + 50 && r > b + 30);
  const blue = countPixels(px, (r, g, b) => b > 90 && b > r + 40 && b > g + 15);
  t.diagnostic(`${red} red and ${blue} blue pixels of ${px.width * px.height}`);
  if (process.env.POLYCHROME_SHOTS) writeFileSync(join(process.env.POLYCHROME_SHOTS, 'two-colors.png'), shot);
  assert.ok(red > 2000, `${red} red pixels`);
  assert.ok(blue > 2000, `${blue} blue pixels`);

  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#download-ply').click()]);
  const bytes = readFileSync(await download.path());
  const headerEnd = bytes.indexOf('end_header\n') + 'end_header\n'.length;
  const header = bytes.subarray(0, headerEnd).toString('latin1');
  assert.match(header, /^ply\nformat binary_little_endian 1\.0\n/);
  assert.match(header, new RegExp(`element vertex ${sphere.V}\\n`));
  assert.match(header, new RegExp(`element face ${sphere.F}\\n`));
  assert.match(header, /property uchar red/);
  // x y z float, r g b uchar per vertex; a uchar count and 3 ints per triangle.
  assert.equal(bytes.length, headerEnd + sphere.V * 15 + sphere.F * 13);
  // The PLY's colors are the page's colors.
  const page8 = await colorBytes();
  for (let v = 0; v < sphere.V; ++v)
    for (let k = 0; k < 3; ++k) assert.equal(bytes[headerEnd + 15 * v + 12 + k], page8[3 * v + k]);

  const glb = Buffer.from(await (await api('/api/mesh.glb')).arrayBuffer());
  assert.equal(glb.subarray(0, 4).toString('latin1'), 'glTF');
  assert.ok(glb.includes('COLOR_0'));
});

test('the eraser removes the stroke under the cursor', async () => {
  const n = (await settled()).strokes;
  await page.keyboard.press('e');
  await drag(-70, 65, 70, 78);  // over the blue stroke
  const s = await settled();
  assert.equal(s.strokes, n - 1);
  assert.equal((await serverScribbles()).strokes.length, n - 1);
  await page.keyboard.press('Control+z');
  assert.equal((await settled()).strokes, n);
  await page.keyboard.press('p');
});

test('a wide brush paints three parallel lines in one undoable step', async () => {
  const n = (await settled()).strokes;
  assert.equal(await page.evaluate(() => window.polychrome.tool), 'paint');
  await page.locator('#brush').fill('24');
  assert.equal(await page.evaluate(() => window.polychrome.brush), 24);
  await drag(-60, -60, 60, -50);
  assert.equal((await settled()).strokes, n + 3);
  await page.keyboard.press('Control+z');
  assert.equal((await settled()).strokes, n);
  await page.locator('#brush').fill('6');
});

test('the feature-line tool adds a feature line; valleys can be shown', async () => {
  await page.keyboard.press('f');
  await drag(-20, -90, 20, 90);
  const s = await settled();
  assert.equal(s.error, null);
  assert.equal(s.features, 1);
  const onServer = await serverScribbles();
  assert.equal(onServer.feature_lines.length, 1);
  const valleys = (await (await api('/api/valleys')).json()).triangles;
  assert.ok(valleys.length > 0, 'the feature line makes valley triangles');
  await page.locator('#show-valleys').check();
  await page.waitForFunction(() => window.polychrome.busy !== undefined);
  await page.keyboard.press('p');
});

test('basic / full switch reaches the server', async () => {
  await page.locator('#method').selectOption('basic');
  await settled();
  assert.equal((await (await api('/api/method')).json()).method, 'basic');
  await page.locator('#method').selectOption('full');
  await settled();
  assert.equal((await (await api('/api/method')).json()).method, 'full');
});

test('loading a scribble file replaces the scribbles; a bad file is refused and shown', async () => {
  const file = join(work, 'two.json');
  writeFileSync(file, JSON.stringify({ format: 'polychrome-scribbles', version: 1, strokes: [
    { color: '#00ff00', points: [{ face: 0, bary: [0.2, 0.3, 0.5] }] },
    { color: '#ff00ff', points: [{ face: 7, bary: [1, 0, 0] }] }] }));
  await page.locator('#load-scribbles').setInputFiles(file);
  await page.waitForFunction(() => window.polychrome.scribbles.strokes.length === 2 &&
    window.polychrome.scribbles.strokes[0].color === '#00ff00');
  assert.equal((await serverScribbles()).strokes[1].color, '#ff00ff');

  const bad = join(work, 'bad.json');
  writeFileSync(bad, JSON.stringify({ format: 'polychrome-scribbles', version: 1, strokes: [
    { color: '#00ff00', points: [{ face: 999999, bary: [1, 0, 0] }] }] }));
  await page.locator('#load-scribbles').setInputFiles(bad);
  await page.waitForFunction(() => window.polychrome.lastError !== null);
  assert.match(await page.locator('#message').textContent(), /strokes\[0\]/);
  assert.equal((await serverScribbles()).strokes.length, 2, 'the previous state was kept');
});

test('the scribbles were saved to the session folder', async () => {
  const saved = JSON.parse(readFileSync(join(work, 'session', 'scribbles.json'), 'utf8'));
  assert.equal(saved.format, 'polychrome-scribbles');
  assert.deepEqual(saved.strokes, (await serverScribbles()).strokes);
});

test('a restarted serve resumes the session', async () => {
  const expected = (await serverScribbles()).strokes;
  server.kill('SIGTERM');
  const code = await new Promise((r) => server.once('exit', r));
  assert.equal(code, 0, 'SIGTERM ends serve with status 0');
  ({ proc: server, url } = await startServer());
  assert.deepEqual((await serverScribbles()).strokes, expected);
  await page.goto(url);
  await page.waitForSelector('body[data-loaded="1"]');
  assert.equal(await page.evaluate(() => window.polychrome.scribbles.strokes.length), expected.length);
});
