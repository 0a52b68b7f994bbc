// Keeping the page and the server in step. Every change is an edit made against the version
// the page last saw (?version=N); the server refuses a stale one with 409, and the page then
// reloads the current state and applies the edit again. Open pages poll the version, so a
// stroke added through the API or another tab shows up here (and is never overwritten).
import { getBinary, getJSON, post, sendJSON } from './api.js';
import { buildStrokeOverlay, refreshValleys } from './overlays.js';
import { showColors } from './scene.js';
import { message, report, showStatus, showUnreachable } from './status.js';
import { app } from './state.js';
import { refreshCrisp, refreshUncertainty } from './views.js';

const MAX_RETRIES = 4;
let pending = 0;  // changes queued or in flight

/// Fetches and shows the current colors (or shows `fetched`, an /api/colors answer already in
/// hand, without waiting: the caller's status and these colors then change together).
export async function refreshColors(fetched = null) {
  const { buffer, version } = fetched || await getBinary('/api/colors');
  app.colorBytes = new Uint8Array(buffer);
  app.colorsVersion = version;
  if (app.flat) await refreshLabels();
  if (app.uncertaintyOn) await refreshUncertainty();
  showColors();
  if (app.crisp) await refreshCrisp();
}

export async function refreshLabels() {
  const { buffer, version } = await getBinary('/api/labels');
  app.labels = new Int32Array(buffer);
  app.labelsVersion = version;
}

/// Takes a server state (a change's reply, or status + scribbles) into the page. When the
/// colors that arrive are of a newer version than `status` (the proxied session's
/// full-resolution answer, or another client's change, published in between), the page takes
/// that version's status and scribbles too, so the status line never describes other colors.
async function applyState(status, scribbles, { valleys = false, depth = 0 } = {}) {
  const colors = await getBinary('/api/colors');
  if (colors.version > status.version && depth < 3) return reloadState(depth + 1);
  const featureChanged = JSON.stringify(scribbles.feature_lines || []) !== JSON.stringify(app.scribbles.feature_lines || []);
  // From here to the colors' assignment nothing waits: the status line and the colors change
  // in the same task, so the page never shows one version's status over another's colors.
  app.scribbles = scribbles;
  app.erased.clear();
  showStatus(status);
  buildStrokeOverlay();
  await refreshColors(colors);
  if (featureChanged || valleys) await refreshValleys();
  if (app.onState) app.onState();
}

/// Reloads the server's current state (after a 409, or when another client changed it).
export async function reloadState(depth = 0) {
  const [status, scribbles] = await Promise.all([getJSON('/api/status'), getJSON('/api/scribbles')]);
  await applyState(status, scribbles, { depth });
}

const versionParam = () => `version=${app.status ? app.status.version : 0}`;

/// Queues a change. `edit(scribbles)` returns the new scribbles (null: nothing to do); it is
/// applied to the current state and applied again after a reload when the server says the page
/// was behind. `options.source` names the body in the server's error messages.
export function change(edit, note, options = {}) {
  const t0 = performance.now();
  return queue(async () => {
    for (let attempt = 0; ; ++attempt) {
      const next = edit(structuredClone(app.scribbles));
      if (!next) return;
      const q = `${versionParam()}${options.source ? `&source=${encodeURIComponent(options.source)}` : ''}`;
      try {
        const tSend = performance.now();
        const reply = await sendJSON('PUT', `/api/scribbles?${q}`, next);
        app.timings.lastPut = (performance.now() - tSend) / 1000;  // the server's answer (solve included)
        const { scribbles, ...status } = reply;
        await applyState(status, scribbles);
        app.timings.lastChange = (performance.now() - t0) / 1000;  // sent → colors shown
        message(note || '');
        return;
      } catch (e) {
        if (e.status !== 409 || attempt >= MAX_RETRIES) throw e;
        ++app.retries;
        await reloadState();  // someone else changed the scribbles: apply the edit to theirs
      }
    }
  });
}

/// Undo / redo ('undo' | 'redo') of the server's history; nothing is sent when there is
/// nothing to undo or redo.
export function step(which) {
  const can = app.status && (which === 'undo' ? app.status.can_undo : app.status.can_redo);
  if (!can) {
    message(`nothing to ${which}`);
    return app.busy;
  }
  return queue(async () => {
    for (let attempt = 0; ; ++attempt) {
      try {
        const reply = await post(`/api/${which}?${versionParam()}`);
        const { scribbles, ...status } = reply;
        await applyState(status, scribbles);
        message(which === 'undo' ? 'undone' : 'redone');
        return;
      } catch (e) {
        if (e.status !== 409 || !/changed elsewhere/.test(e.message) || attempt >= MAX_RETRIES) throw e;
        ++app.retries;
        await reloadState();
        if (!(which === 'undo' ? app.status.can_undo : app.status.can_redo)) return message(`nothing to ${which}`);
      }
    }
  });
}

export function setMethod(method) {
  return queue(async () => {
    const reply = await sendJSON('PUT', '/api/method', { method });
    const { scribbles, ...status } = reply;
    await applyState(status, scribbles, { valleys: true });
    message('');
  });
}

function queue(task) {
  ++pending;
  app.busy = app.busy.then(async () => {
    try {
      await task();
      app.lastError = null;
    } catch (e) {
      app.erased.clear();
      buildStrokeOverlay();
      report(e);
    } finally {
      --pending;
    }
  });
  return app.busy;
}

/// Polls the status: progress while preprocessing, then the version (another tab or a script
/// changed the scribbles: reload them), and whether the server still answers.
export function startPolling() {
  let wasPreprocessing = app.status && app.status.state === 'preprocessing';
  const tick = async () => {
    if (app.syncPaused) { setTimeout(tick, 200); return; }
    let st = null;
    try {
      st = await getJSON('/api/status');
    } catch (e) {
      if (e.unreachable) showUnreachable();
      setTimeout(tick, 1000);
      return;
    }
    const wasOffline = !app.online;
    app.online = true;
    if (wasOffline) message('the server answers again');
    const stale = app.status && st.version < app.status.version;  // asked before our last change
    const changedElsewhere = app.status && st.version > app.status.version && !pending && !app.drawing;
    // A newer version's status is shown by reloadState, together with its colors.
    const newer = app.status && st.version > app.status.version;
    if (!pending && !stale && !newer) showStatus(st);
    if (wasPreprocessing && st.state !== 'preprocessing') {
      wasPreprocessing = false;
      queue(async () => { await reloadState(); await refreshValleys(); });
    } else if (changedElsewhere || (wasOffline && !pending)) {
      queue(reloadState);
    }
    setTimeout(tick, st.state === 'preprocessing' ? 250 : 1000);
  };
  tick();
}
