// polychrome — the browser app: paint color scribbles on the mesh, the server propagates them
// (Leifman & Tal 2012) and the colors come back after each stroke.
//
//   state.js     the app's state (one place)          api.js      the server's API
//   scene.js     renderer, camera, mesh, view presets controls.js  orbit / pan / zoom
//   picking.js   mouse → surface → scribble points    overlays.js strokes and valleys drawn
//   sync.js      versioned edits, polling, undo/redo  tools.js    paint, eraser, eyedropper, mirror
//   status.js    the status line and messages         ui.js       toolbar, keys, labels, exports
//   views.js     the crisp view, the uncertainty overlay and its "where next" rings
import { decodeGeometry, getBinary, getJSON } from './api.js';
import { debugOverlays } from './overlays.js';
import { pick } from './picking.js';
import { buildMesh, frameView, initScene, renderNow, resize, showColors } from './scene.js';
import { message, report, showProgress, showStatus } from './status.js';
import { PALETTE, app, view } from './state.js';
import { reloadState, startPolling } from './sync.js';
import { findMirrorPlane, initPointer } from './tools.js';
import { initLabels, initUI, setBrush, setColor, setTool } from './ui.js';

initScene();
initUI();
initPointer();
app.debug = {
  get camera() { return view.camera; }, get scene() { return view.scene; }, get renderer() { return view.renderer; },
  pick, frameView, findMirrorPlane, showColors, message, ...debugOverlays,
  shownColors: () => Array.from(view.mesh.geometry.getAttribute('color').array),
  /// Renders and reads the canvas's pixels at canvas-relative CSS points [[x, y], ...]: [[r, g, b], ...].
  pixels(points) {
    renderNow();
    const c = view.canvas, s = c.width / c.clientWidth;
    const ctx = Object.assign(document.createElement('canvas'), { width: c.width, height: c.height }).getContext('2d');
    ctx.drawImage(c, 0, 0);
    const img = ctx.getImageData(0, 0, c.width, c.height).data;
    return points.map(([x, y]) => { const i = 4 * (Math.floor(y * s) * c.width + Math.floor(x * s)); return [img[i], img[i + 1], img[i + 2]]; });
  },
  crispShown: () => !!(view.crispMesh && view.crispMesh.visible && !view.mesh.visible),
};

async function start() {
  setColor(PALETTE[0]);
  setTool('paint');
  setBrush(6);
  const t0 = performance.now();
  try {
    const mb = (n) => (n / 1048576).toFixed(1);
    const geomBin = await getBinary('/api/geometry', (got, total) => showProgress(`downloading the mesh ${mb(got)} of ${mb(total)} MB`, got / total));
    app.timings.download = (performance.now() - t0) / 1000;
    app.geometry = decodeGeometry(geomBin.buffer);
    showProgress('building the bounds tree', 0);
    await buildMesh(app.geometry, (p) => showProgress('building the bounds tree', p));
    resize();
    const st = await getJSON('/api/status');
    showStatus(st);
    await reloadState();
    initLabels();
    app.timings.ready = (performance.now() - t0) / 1000;
    app.loaded = true;
    document.body.dataset.loaded = '1';
    startPolling();
  } catch (e) {
    report(e);
    document.body.dataset.state = 'error';
  }
}
start();
