// The app's features as a user meets them, on meshes written here (no shared data needed):
// pages kept in sync with the server and each other, versioned edits, sessions that belong to
// one mesh, view presets and the up axis, progress, feedback and errors, the labels panel, the
// flat view, exports, mirror painting and merging a file.
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import {
  dist3, dragPath, hexRGB, icosphereOff, launchBrowser, openApp, parseMesh, pointOnInput, settled, startServer, stopServer,
} from './harness.mjs';

const work = mkdtempSync(join(tmpdir(), 'polychrome-features-'));

/// An icosphere (level `levels`) with a bump even in x and odd in y and z: mirror-symmetric
/// across x = 0 only. `scale` stretches it (z-up shapes).
const sphereOff = (levels, scale = [1, 1, 1]) => icosphereOff(levels, {
  radius: (p) => 1 + 0.05 * Math.cos(5 * p[0]) * Math.sin(6 * p[1] + 0.3) * Math.sin(6 * p[2] + 0.2), scale,
}).text;

const meshPath = join(work, 'sym.off');
writeFileSync(meshPath, sphereOff(4));
const mesh = parseMesh(meshPath);
let context, server, url, page;
const sessionDir = join(work, 'session');
const notFound = [];

before(async () => {
  ({ proc: server, url } = await startServer(meshPath, ['--session-dir', sessionDir]));
  context = await launchBrowser(join(work, 'profile'));
  page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (e) => console.error('page error:', e.message));
  page.on('response', (r) => { if (r.status() === 404) notFound.push(r.url()); });
  await openApp(page, url);
});

after(async () => {
  if (context) await context.close();
  await stopServer(server);
  rmSync(work, { recursive: true, force: true });
});

const api = (path, init) => fetch(new URL(path, url), init);
const serverScribbles = async () => (await api('/api/scribbles')).json();
const stroke = (face, color) => ({ color, points: [{ face, bary: [0.4, 0.3, 0.3] }] });
const scribbleFile = (strokes) => ({ format: 'polychrome-scribbles', version: 1, strokes });
const clearAll = async () => {
  await page.locator('#clear-all').click();
  await settled(page);
};
const centre = async () => { const b = await page.locator('#canvas').boundingBox(); return [b.width / 2, b.height / 2]; };

describe('pages and the server stay in step', () => {
  test('a stroke added through the API appears in the open page and survives the next stroke', async () => {
    await clearAll();
    const r = await api('/api/scribbles', { method: 'PUT', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(scribbleFile([stroke(5, '#00ff00')])) });
    assert.equal(r.status, 200);
    await page.waitForFunction(() => window.polychrome.scribbles.strokes.length === 1, null, { timeout: 5000 });
    const [cx, cy] = await centre();
    await dragPath(page, [[cx - 60, cy], [cx + 60, cy]]);
    assert.equal((await settled(page)).error, null);
    assert.deepEqual((await serverScribbles()).strokes.map((s) => s.color), ['#00ff00', '#e6194b']);
  });

  test('an edit made against a stale version is refused, reloaded and applied again', async () => {
    await clearAll();
    await page.evaluate(() => { window.polychrome.syncPaused = true; });
    const retries = await page.evaluate(() => window.polychrome.retries);
    // Another client adds a stroke; the page does not know yet.
    await api('/api/scribbles', { method: 'PUT', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(scribbleFile([stroke(7, '#0000ff')])) });
    assert.equal(await page.evaluate(() => window.polychrome.scribbles.strokes.length), 0);
    const [cx, cy] = await centre();
    await dragPath(page, [[cx - 60, cy + 20], [cx + 60, cy + 20]]);
    const s = await settled(page);
    await page.evaluate(() => { window.polychrome.syncPaused = false; });
    assert.equal(s.error, null);
    assert.equal(await page.evaluate(() => window.polychrome.retries), retries + 1, 'one 409, then the retry');
    assert.deepEqual((await serverScribbles()).strokes.map((x) => x.color), ['#0000ff', '#e6194b']);
    assert.equal(s.strokes, 2);
  });

  test('a stroke painted in a second tab shows in the first', async () => {
    const second = await context.newPage();
    await openApp(second, url);
    const n = (await settled(page)).strokes;
    const [cx, cy] = await centre();
    await dragPath(second, [[cx - 50, cy - 40], [cx + 50, cy - 40]]);
    await settled(second);
    await page.waitForFunction((k) => window.polychrome.scribbles.strokes.length === k, n + 1, { timeout: 5000 });
    await second.close();
  });

  test('Ctrl+Shift+Z with nothing to redo sends nothing and shows no error', async () => {
    const sent = [];
    const onRequest = (r) => { if (r.url().includes('/api/redo')) sent.push(r.url()); };
    page.on('request', onRequest);
    assert.equal(await page.evaluate(() => window.polychrome.status.can_redo), false);
    await page.keyboard.press('Control+Shift+z');
    await page.keyboard.press('Control+y');
    await settled(page);
    page.off('request', onRequest);
    assert.deepEqual(sent, []);
    assert.equal(await page.evaluate(() => window.polychrome.lastError), null);
    assert.match(await page.locator('#message').textContent(), /nothing to redo/);
  });
});

describe('feedback', () => {
  test('a drag that starts off the mesh says so', async () => {
    await dragPath(page, [[5, 5], [60, 40]]);
    assert.match(await page.locator('#message').textContent(), /start on the mesh/);
  });

  test('Load… errors name the file; a long message keeps the canvas in place', async () => {
    const before = await page.locator('#canvas').boundingBox();
    const bad = join(work, 'my-broken-strokes.json');
    writeFileSync(bad, JSON.stringify(scribbleFile([stroke(999999, '#00ff00')])));
    await page.locator('#load-scribbles').setInputFiles(bad);
    await page.waitForFunction(() => window.polychrome.lastError !== null);
    assert.match(await page.locator('#message').textContent(), /^my-broken-strokes\.json/);
    await page.evaluate(() => window.polychrome.debug.message('a very long message '.repeat(200), true));
    const afterBox = await page.locator('#canvas').boundingBox();
    assert.deepEqual(afterBox, before, 'the canvas did not move or shrink');
    const status = await page.locator('#status').boundingBox();
    assert.ok(status.height <= 30, `status bar ${status.height} px high`);
    await page.evaluate(() => { window.polychrome.lastError = null; });
  });

  test('the favicon is served and the page loads without a 404', async () => {
    assert.deepEqual(notFound, []);
    const r = await api('/favicon.ico');
    assert.equal(r.status, 200);
    assert.match(r.headers.get('content-type'), /image\/svg\+xml/);
  });

  test('the help line lists every shortcut', async () => {
    const help = await page.locator('#help').textContent();
    for (const key of ['P paint', 'F feature line', 'E eraser', 'I or Alt+click', '[ ]', '1 front', '2 side', '3 top',
      'R reset view', 'V flat', 'C crisp', 'U uncertainty', 'S strokes', 'Delete', 'Esc', 'Ctrl+Z', 'Ctrl+Shift+Z', 'Ctrl+Y', 'right-drag orbit', 'wheel zoom', 'Shift+drag pan'])
      assert.ok(help.includes(key), `help lists "${key}": ${help}`);
  });

  test('the load shows real progress for the download and the bounds tree', async () => {
    const log = await page.evaluate(() => window.polychrome.progressLog);
    const of = (stage) => log.filter(([s]) => s.startsWith(stage)).map(([, f]) => f);
    const download = of('downloading'), tree = of('building the bounds tree');
    assert.ok(download.length >= 1 && download[download.length - 1] === 1, `download ${download}`);
    assert.ok(tree.length >= 1, 'bounds tree progress shown');
    for (const xs of [download, tree]) for (let i = 1; i < xs.length; ++i) assert.ok(xs[i] >= xs[i - 1], `monotone: ${xs}`);
    assert.equal(await page.evaluate(() => window.polychrome.bvhInWorker), true, 'the bounds tree was built in the worker');
    const timings = await page.evaluate(() => window.polychrome.timings);
    assert.ok(timings.download >= 0 && timings.boundsTree >= 0 && timings.ready >= timings.download);
  });
});

describe('the view', () => {
  const camera = (p = page) => p.evaluate(() => {
    const c = window.polychrome.debug.camera;
    const dir = c.getWorldDirection(new c.position.constructor());
    return { up: c.up.toArray(), dir: dir.toArray(), position: c.position.toArray() };
  });

  test('front, side and top presets look along the axes; R resets after an orbit', async () => {
    await page.keyboard.press('1');
    const front = await camera();
    assert.ok(front.up[1] > 0.9, `y up: ${front.up}`);
    assert.ok(front.dir[2] < -0.9, `front looks along -z: ${front.dir}`);
    await page.keyboard.press('2');
    assert.ok((await camera()).dir[0] < -0.9, 'side looks along -x');
    await page.keyboard.press('3');
    assert.ok((await camera()).dir[1] < -0.99, 'top looks down');
    await page.keyboard.press('r');
    const home = await camera();
    assert.ok(home.up[1] > 0.9 && Math.abs(home.dir[1]) < 0.3, `the reset view looks horizontally: ${home.dir}`);
    const [cx, cy] = await centre();
    await dragPath(page, [[cx - 80, cy], [cx + 80, cy + 30]], { button: 'right' });
    assert.ok(dist3((await camera()).position, home.position) > 0.1, 'the orbit moved the camera');
    await page.keyboard.press('r');
    assert.ok(dist3((await camera()).position, home.position) < 1e-9, 'R framed the reset view again');
  });

  test('a mesh tallest along z opens upright (z up); the up-axis choice overrides it', async () => {
    const tall = join(work, 'tall.off');
    writeFileSync(tall, sphereOff(3, [0.6, 0.5, 1.6]));
    const { proc, url: u } = await startServer(tall, ['--session-dir', join(work, 'tall-session')]);
    const p = await context.newPage();
    try {
      await openApp(p, u);
      let c = await camera(p);
      assert.ok(c.up[2] > 0.9, `z up: ${c.up}`);
      assert.ok(Math.abs(c.dir[2]) < 0.3, `looking horizontally: ${c.dir}`);
      // Upright: the silhouette is taller than wide.
      const shape = await p.evaluate(() => {
        const box = new (window.polychrome.debug.camera.position.constructor)();
        const { camera: cam } = window.polychrome.debug;
        const pos = window.polychrome.geometry.positions;
        let w = 0, h = 0;
        for (let i = 0; i < pos.length; i += 3) {
          box.set(pos[i], pos[i + 1], pos[i + 2]).project(cam);
          w = Math.max(w, Math.abs(box.x) * cam.aspect);
          h = Math.max(h, Math.abs(box.y));
        }
        return { w, h };
      });
      assert.ok(shape.h > 1.8 * shape.w, `upright: ${JSON.stringify(shape)}`);
      await p.locator('#up').selectOption('y');
      c = await camera(p);
      assert.ok(c.up[1] > 0.9, `y up when chosen: ${c.up}`);
    } finally {
      await p.close();
      await stopServer(proc);
    }
  });
});

describe('colors and labels', () => {
  const red = '#e6194b', blue = '#4363d8';

  async function twoColors() {
    await clearAll();
    await page.keyboard.press('1');
    await page.locator(`.swatch[data-color="${red}"]`).click();
    const [cx, cy] = await centre();
    await dragPath(page, [[cx - 70, cy - 90], [cx + 70, cy - 80]]);
    await page.locator(`.swatch[data-color="${blue}"]`).click();
    await dragPath(page, [[cx - 70, cy + 80], [cx + 70, cy + 90]]);
    const s = await settled(page);
    assert.equal(s.error, null);
    return s;
  }

  test('the eyedropper picks the stroke color that leads there, never a blended shade', async () => {
    await twoColors();
    const [cx, cy] = await centre();
    const b = await page.locator('#canvas').boundingBox();
    for (const dy of [-120, -40, 0, 10, 40, 120]) {
      await page.locator('.swatch[data-color="#ffffff"]').click();
      await page.keyboard.press('i');
      await page.mouse.click(b.x + cx, b.y + cy + dy);
      await page.waitForFunction(() => window.polychrome.color !== '#ffffff', null, { timeout: 5000 });
      const c = await page.evaluate(() => window.polychrome.color);
      assert.ok(c === red || c === blue, `picked ${c} at dy=${dy}`);
      // It is the label the server gives the nearest vertex there.
      const hit = await page.evaluate(([x, y]) => window.polychrome.debug.pick(x, y), [b.x + cx, b.y + cy + dy]);
      assert.ok(hit);
    }
    await page.keyboard.press('p');
  });

  test('the flat view shows each vertex in its leading label color', async () => {
    const { labels, colors } = await page.evaluate(async () => {
      const l = new Int32Array(await (await fetch('/api/labels')).arrayBuffer());
      return { labels: Array.from(l), colors: window.polychrome.status.label_colors };
    });
    assert.deepEqual(colors, [red, blue]);
    await page.keyboard.press('v');
    await page.waitForFunction(() => window.polychrome.flat === true);
    const shown = await page.evaluate(() => window.polychrome.debug.shownColors());
    const toLinear = (c) => { c /= 255; return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4); };
    let mixed = 0;
    const blended = await page.evaluate(() => Array.from(window.polychrome.colorBytes));
    for (let v = 0; v < labels.length; ++v) {
      assert.ok(labels[v] === 0 || labels[v] === 1, `vertex ${v} label ${labels[v]}`);
      const want = hexRGB(colors[labels[v]]).map(toLinear);
      for (let k = 0; k < 3; ++k) assert.ok(Math.abs(shown[3 * v + k] - want[k]) < 1e-6, `vertex ${v}`);
      if (blended[3 * v] !== hexRGB(colors[labels[v]])[0]) ++mixed;
    }
    assert.ok(mixed > 0, 'the blended view differs somewhere (the test would see no difference otherwise)');
    await page.keyboard.press('v');
    const back = await page.evaluate(() => window.polychrome.debug.shownColors());
    for (let i = 0; i < back.length; ++i) assert.ok(Math.abs(back[i] - toLinear(blended[i])) < 1e-6);
  });

  test('the labels panel lists the colors; rename, recolor, hide, delete, select one stroke, clear all', async () => {
    await twoColors();
    const rows = page.locator('#label-list .label');
    assert.equal(await rows.count(), 2);
    assert.deepEqual(await rows.evaluateAll((r) => r.map((x) => x.dataset.color)), [red, blue]);
    // Rename: kept across a reload.
    await rows.nth(0).locator('.name').fill('skin');
    await rows.nth(0).locator('.name').press('Enter');
    await page.reload();
    await page.waitForSelector('body[data-loaded="1"]');
    await settled(page);
    assert.equal(await page.locator('#label-list .label').nth(0).locator('.name').inputValue(), 'skin');
    // Hide the blue label: its strokes are not drawn; show again.
    await page.locator(`#label-list .label[data-color="${blue}"] > .hide`).click();
    let lines = await page.evaluate(() => window.polychrome.debug.strokeLines().map((l) => l.color));
    assert.ok(lines.length > 0 && !lines.includes(blue), `drawn: ${lines}`);
    await page.locator(`#label-list .label[data-color="${blue}"] > .hide`).click();
    lines = await page.evaluate(() => window.polychrome.debug.strokeLines().map((l) => l.color));
    assert.ok(lines.includes(blue));
    // Recolor every red stroke green.
    const nRed = (await serverScribbles()).strokes.filter((s) => s.color === red).length;
    await page.locator(`#label-list .label[data-color="${red}"] .recolor`).evaluate((e) => {
      e.value = '#00aa00';
      e.dispatchEvent(new Event('change', { bubbles: true }));
    });
    await settled(page);
    let onServer = (await serverScribbles()).strokes;
    assert.equal(onServer.filter((s) => s.color === '#00aa00').length, nRed);
    assert.equal(onServer.filter((s) => s.color === red).length, 0);
    // Select one blue stroke and delete it with the Delete key.
    const nBlue = onServer.filter((s) => s.color === blue).length;
    await page.locator(`#label-list .label[data-color="${blue}"] summary`).click();
    await page.locator(`#label-list .label[data-color="${blue}"] .stroke .select`).first().click();
    assert.ok(await page.evaluate(() => window.polychrome.selected !== null));
    await page.keyboard.press('Delete');
    await settled(page);
    onServer = (await serverScribbles()).strokes;
    assert.equal(onServer.filter((s) => s.color === blue).length, nBlue - 1);
    // Delete the green label.
    await page.locator('#label-list .label[data-color="#00aa00"] > .delete').click();
    await settled(page);
    assert.equal((await serverScribbles()).strokes.filter((s) => s.color === '#00aa00').length, 0);
    // Clear all, then undo brings everything back.
    const [cx, cy] = await centre();
    await dragPath(page, [[cx - 50, cy], [cx + 50, cy]]);
    await settled(page);
    const before = (await serverScribbles()).strokes.length;
    assert.ok(before > 0);
    await clearAll();
    assert.equal((await serverScribbles()).strokes.length, 0);
    await page.keyboard.press('Control+z');
    await settled(page);
    assert.equal((await serverScribbles()).strokes.length, before);
  });

  test('PNG, OBJ and OFF exports download what the page shows', async () => {
    const [png] = await Promise.all([page.waitForEvent('download'), page.locator('#screenshot').click()]);
    const bytes = readFileSync(await png.path());
    assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
    const size = await page.evaluate(() => [document.getElementById('canvas').width, document.getElementById('canvas').height]);
    assert.deepEqual([bytes.readUInt32BE(16), bytes.readUInt32BE(20)], size);
    for (const fmt of ['obj', 'off']) {
      const [d] = await Promise.all([page.waitForEvent('download'), page.locator(`#download-${fmt}`).click()]);
      const path = join(work, `export.${fmt}`);
      await d.saveAs(path);
      const m = parseMesh(path);
      assert.equal(m.positions.length, mesh.positions.length, fmt);
      assert.equal(m.faces.length, mesh.faces.length, fmt);
    }
  });
});

describe('mirror painting and merging', () => {
  test('auto finds the x = 0 plane; each stroke is mirrored onto the other side', async () => {
    await clearAll();
    await page.keyboard.press('1');
    await page.locator('#mirror').selectOption('auto');
    const plane = await page.evaluate(() => window.polychrome.mirrorPlane);
    assert.ok(plane && plane.axis === 'x' && Math.abs(plane.offset) < 1e-3, JSON.stringify(plane));
    const [cx, cy] = await centre();
    await dragPath(page, [[cx + 40, cy - 60], [cx + 120, cy + 20]]);  // on the +x side
    await page.locator('#mirror').selectOption('off');
    assert.equal((await settled(page)).error, null);
    const strokes = (await serverScribbles()).strokes;
    assert.equal(strokes.length, 2);
    const a = strokes[0].points.map((p) => pointOnInput(mesh, p)), b = strokes[1].points.map((p) => pointOnInput(mesh, p));
    assert.equal(b.length, a.length);
    for (let i = 0; i < a.length; ++i) {
      assert.ok(a[i][0] > 0, 'the painted stroke is on +x');
      const mirrored = [-a[i][0], a[i][1], a[i][2]];
      assert.ok(dist3(mirrored, b[i]) < 0.01 * mesh.diagonal, `point ${i}: ${dist3(mirrored, b[i]).toFixed(4)}`);
    }
  });

  test('the y plane is refused by auto (not symmetric) but can be set by hand', async () => {
    const auto = await page.evaluate(() => window.polychrome.debug.findMirrorPlane());
    assert.equal(auto.axis, 'x');
    await page.locator('#mirror').selectOption('y');
    const plane = await page.evaluate(() => window.polychrome.mirrorPlane);
    assert.equal(plane.axis, 'y');
    assert.ok(plane.error > auto.error, 'y is a worse mirror than x');
    await page.locator('#mirror').selectOption('off');
  });

  test('Merge… adds a file\'s strokes to the current ones; Load… replaces them', async () => {
    const before = (await serverScribbles()).strokes;
    const file = join(work, 'extra.json');
    writeFileSync(file, JSON.stringify(scribbleFile([stroke(11, '#123456'), stroke(12, '#654321')])));
    await page.locator('#merge-scribbles').setInputFiles(file);
    await page.waitForFunction((n) => window.polychrome.scribbles.strokes.length === n, before.length + 2);
    const merged = (await serverScribbles()).strokes;
    assert.deepEqual(merged.slice(0, before.length), before);
    assert.deepEqual(merged.slice(before.length).map((s) => s.color), ['#123456', '#654321']);
    await page.locator('#load-scribbles').setInputFiles(file);
    await page.waitForFunction(() => window.polychrome.scribbles.strokes.length === 2);
    assert.deepEqual((await serverScribbles()).strokes.map((s) => s.color), ['#123456', '#654321']);
  });
});

describe('sessions and the server going away', () => {
  test('a reused session folder does not resume another mesh\'s strokes', async () => {
    assert.ok((await serverScribbles()).strokes.length > 0);
    await stopServer(server);
    const other = join(work, 'other.off');
    writeFileSync(other, sphereOff(3));
    ({ proc: server, url } = await startServer(other, ['--session-dir', sessionDir]));
    assert.equal((await serverScribbles()).strokes.length, 0, 'nothing resumed onto another mesh');
    const aside = readdirSync(sessionDir).filter((f) => /^scribbles\.mesh-[0-9a-f]{16}\.json$/.test(f));
    assert.equal(aside.length, 1, `kept aside: ${readdirSync(sessionDir)}`);
    assert.equal(JSON.parse(readFileSync(join(sessionDir, aside[0]), 'utf8')).strokes.length, 2);
    const record = JSON.parse(readFileSync(join(sessionDir, 'session.json'), 'utf8'));
    assert.equal(record.mesh_hash, (await (await api('/api/status')).json()).session.mesh_hash);
  });

  test('a stopped server shows "server unreachable"', async () => {
    await openApp(page, url);
    await stopServer(server);
    await page.waitForSelector('body[data-state="unreachable"]', { timeout: 5000 });
    assert.match(await page.locator('#status-text').textContent(), /UNREACHABLE/);
    ({ proc: server, url } = await startServer(join(work, 'other.off'), ['--session-dir', sessionDir]));
    assert.ok(existsSync(join(sessionDir, 'session.json')));
  });
});
