// The status line: state, progress, counts, timings; one-line messages (full text in the
// tooltip, never wrapping or moving the canvas).
import { $, app } from './state.js';

export function fmtSeconds(s) { return s === undefined || s === null ? '–' : s < 1 ? `${(s * 1000).toFixed(0)} ms` : `${s.toFixed(2)} s`; }

/// Page-side progress (download, bounds tree): a stage name and a fraction.
export function showProgress(stage, fraction) {
  app.progressLog.push([stage.replace(/ [\d.]+ of [\d.]+ MB$/, ''), fraction]);
  document.body.dataset.state = 'loading';
  $('progress').value = fraction;
  setStatusText(`${stage} ${(100 * fraction).toFixed(0)}%`);
}

function setStatusText(text) {
  const el = $('status-text');
  el.textContent = text;
  el.title = text;
}

export function showStatus(st) {
  app.status = st;
  document.body.dataset.state = app.online ? st.state : 'unreachable';
  document.body.dataset.version = st.version;
  // Through a proxy (serve --proxy): "preview" while the full-resolution answer is computed.
  document.body.dataset.resolution = st.resolution || 'full';
  const m = st.mesh;
  const parts = [];
  if (!app.online) parts.push('SERVER UNREACHABLE — retrying');
  else if (st.state === 'preprocessing') {
    $('progress').value = st.progress || 0;
    app.progressLog.push([st.stage, st.progress || 0]);
    parts.push(`preprocessing: ${st.stage} ${(100 * (st.progress || 0)).toFixed(0)}% (${fmtSeconds(st.timings.elapsed)})`);
  } else if (st.state === 'error') {
    parts.push(`preprocessing failed: ${st.error}`);
  } else {
    parts.push('ready');
    if (st.proxy && st.strokes) {
      parts.push(st.resolution === 'preview' ? `preview (proxy) — ${st.proxy.faces.toLocaleString()}-face proxy, full resolution follows` : 'full resolution');
    }
  }
  parts.push(`${m.name}: ${m.vertices.toLocaleString()} vertices, ${m.faces.toLocaleString()} faces`);
  parts.push(`${st.strokes} strokes, ${st.feature_lines} feature lines, ${st.labels} colors`);
  if (st.uncolored_vertices && st.strokes) parts.push(`${st.uncolored_vertices} unreached`);
  if (st.state === 'ready') parts.push(`preprocess ${fmtSeconds(st.timings.preprocess)} · solve ${fmtSeconds(st.timings.solve)}`);
  parts.push(`${st.method} method`);
  if (st.solve_error) parts.push(`solve error: ${st.solve_error}`);
  if (st.session && st.session.save_error) parts.push(`NOT SAVED: ${st.session.save_error}`);
  setStatusText(parts.join(' · '));
  $('undo').disabled = !st.can_undo;
  $('redo').disabled = !st.can_redo;
  $('method').value = st.method;
}

export function showUnreachable() {
  app.online = false;
  document.body.dataset.state = 'unreachable';
  setStatusText('SERVER UNREACHABLE — is `polychrome serve` still running? Retrying…');
}

export function message(text, isError = false) {
  const el = $('message');
  el.textContent = text;
  el.title = text;
  el.classList.toggle('error', isError);
}

export function report(e) {
  app.lastError = e.message || String(e);
  if (e.unreachable) showUnreachable();
  message(app.lastError, true);
}
