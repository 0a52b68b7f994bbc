// The toolbar, the keyboard, the labels panel and the exports.
import * as THREE from 'three';
import { buildStrokeOverlay, refreshValleys } from './overlays.js';
import { frameView, renderNow, requestRender, showColors } from './scene.js';
import { message, report } from './status.js';
import { $, PALETTE, app, strokeKey, view } from './state.js';
import { change, refreshLabels, setMethod, step } from './sync.js';
import { setMirror } from './tools.js';
import { setCrisp, setUncertainty } from './views.js';

export function setTool(t) {
  app.tool = t;
  for (const b of document.querySelectorAll('.tool')) b.classList.toggle('active', b.dataset.tool === t);
  view.canvas.style.cursor = t === 'eyedropper' ? 'copy' : 'crosshair';
}

export function setColor(c) {
  app.color = c.toLowerCase();
  $('color').value = app.color;
  for (const s of document.querySelectorAll('.swatch')) s.classList.toggle('active', s.dataset.color === app.color);
  if (app.tool === 'eyedropper' || app.tool === 'eraser' || app.tool === 'feature') setTool('paint');
}
app.setColor = setColor;

export function setBrush(n) {
  app.brush = THREE.MathUtils.clamp(n, 1, 40);
  $('brush').value = app.brush;
  $('brush-value').textContent = app.brush;
}

export async function setFlat(on) {
  app.flat = on;
  $('flat').checked = on;
  try {
    if (on && app.status && app.labelsVersion !== app.status.version) await refreshLabels();
  } catch (e) { report(e); }
  showColors();
}

function download(href, name) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
}

const meshName = () => (app.status ? app.status.mesh.name : 'mesh');

export function screenshot() {
  renderNow();
  view.canvas.toBlob((blob) => {
    const href = URL.createObjectURL(blob);
    download(href, `${meshName()}.png`);
    setTimeout(() => URL.revokeObjectURL(href), 1000);
  }, 'image/png');
}

// ---------------------------------------------------------------- labels panel

const namesKey = () => `polychrome.labels.${app.status && app.status.session ? app.status.session.mesh_hash : ''}`;

function loadNames() {
  try { app.labelNames = JSON.parse(localStorage.getItem(namesKey()) || '{}'); } catch (_) { app.labelNames = {}; }
}

function saveNames() {
  try { localStorage.setItem(namesKey(), JSON.stringify(app.labelNames)); } catch (_) { /* private mode */ }
}

const el = (tag, props = {}, ...children) => {
  const e = Object.assign(document.createElement(tag), props);
  for (const c of children) e.append(c);
  return e;
};

/// The colors in use, in first-appearance order, each with its strokes.
function labelsInUse() {
  const byColor = new Map();
  app.scribbles.strokes.forEach((s, i) => {
    if (!byColor.has(s.color)) byColor.set(s.color, []);
    byColor.get(s.color).push({ stroke: s, index: i, key: strokeKey(s) });
  });
  return byColor;
}

export function renderLabels() {
  const list = $('label-list');
  list.textContent = '';
  const labels = labelsInUse();
  $('labels').classList.toggle('empty', labels.size === 0);
  for (const [color, strokes] of labels) {
    const hidden = app.hiddenColors.has(color);
    const row = el('div', { className: 'label' + (hidden ? ' hidden' : '') });
    row.dataset.color = color;
    const recolor = el('input', { type: 'color', value: color, className: 'recolor', title: 'Recolor every stroke of this label' });
    recolor.addEventListener('change', () => recolorLabel(color, recolor.value.toLowerCase()));
    const name = el('input', { type: 'text', value: app.labelNames[color] || color, className: 'name', title: 'Rename (kept in this browser)' });
    name.addEventListener('change', () => { app.labelNames[color] = name.value.trim() || color; saveNames(); });
    const use = el('button', { className: 'use', textContent: 'paint', title: 'Paint with this color' });
    use.addEventListener('click', () => setColor(color));
    const hide = el('button', { className: 'hide', textContent: hidden ? 'show' : 'hide', title: 'Hide or show its strokes' });
    hide.addEventListener('click', () => { if (hidden) app.hiddenColors.delete(color); else app.hiddenColors.add(color); refreshStrokes(); });
    const del = el('button', { className: 'delete', textContent: '✕', title: 'Delete every stroke of this label' });
    del.addEventListener('click', () => change((s) => ({ ...s, strokes: s.strokes.filter((x) => x.color !== color) }),
      `deleted label ${app.labelNames[color] || color}`));
    const details = el('details', { className: 'strokes' }, el('summary', { textContent: `${strokes.length} stroke${strokes.length > 1 ? 's' : ''}` }));
    if (strokes.some((x) => x.key === app.selected)) details.open = true;
    for (const { stroke, index, key } of strokes) {
      const sel = app.selected === key, off = app.hiddenStrokes.has(key);
      const item = el('div', { className: 'stroke' + (sel ? ' selected' : '') + (off ? ' hidden' : '') });
      item.dataset.index = index;
      const pick = el('button', { className: 'select', textContent: `#${index + 1} · ${stroke.points.length} pts`, title: 'Select (Delete removes it)' });
      pick.addEventListener('click', () => { app.selected = sel ? null : key; refreshStrokes(); });
      const h = el('button', { className: 'hide', textContent: off ? 'show' : 'hide' });
      h.addEventListener('click', () => { if (off) app.hiddenStrokes.delete(key); else app.hiddenStrokes.add(key); refreshStrokes(); });
      const d = el('button', { className: 'delete', textContent: '✕', title: 'Delete this stroke' });
      d.addEventListener('click', () => deleteStroke(key));
      item.append(pick, h, d);
      details.append(item);
    }
    row.append(recolor, name, use, hide, del, details);
    list.append(row);
  }
}

function refreshStrokes() {
  buildStrokeOverlay();
  renderLabels();
}

function recolorLabel(from, to) {
  if (from === to) return;
  if (app.labelNames[from]) { app.labelNames[to] = app.labelNames[from]; saveNames(); }
  change((s) => ({ ...s, strokes: s.strokes.map((x) => (x.color === from ? { ...x, color: to } : x)) }), `recolored ${from} → ${to}`);
}

export function deleteStroke(key) {
  if (app.selected === key) app.selected = null;
  change((s) => {
    const i = s.strokes.findIndex((x) => strokeKey(x) === key);
    if (i < 0) return null;
    s.strokes.splice(i, 1);
    return s;
  }, 'stroke deleted');
}

// ---------------------------------------------------------------- loading a file

async function loadFile(file, merge) {
  let parsed;
  const text = await file.text();
  try {
    parsed = JSON.parse(text);
  } catch (e) {
    throw new Error(`${file.name}: not JSON: ${e.message}`);
  }
  if (!merge) return change(() => parsed, `loaded ${file.name}`, { source: file.name });
  return change((s) => {
    if (!parsed || !Array.isArray(parsed.strokes)) throw new Error(`${file.name}: no "strokes" list`);
    s.strokes = s.strokes.concat(parsed.strokes);
    s.feature_lines = (s.feature_lines || []).concat(parsed.feature_lines || []);
    return s;
  }, `merged ${file.name} (${parsed.strokes.length} strokes)`, { source: file.name });
}

// ---------------------------------------------------------------- wiring

export function initUI() {
  for (const c of PALETTE) {
    const b = el('button', { className: 'swatch', title: c });
    b.style.background = c;
    b.dataset.color = c;
    b.addEventListener('click', () => setColor(c));
    $('palette').appendChild(b);
  }
  for (const b of document.querySelectorAll('.tool')) b.addEventListener('click', () => setTool(b.dataset.tool));
  $('color').addEventListener('input', (e) => setColor(e.target.value));
  $('brush').addEventListener('input', (e) => setBrush(Number(e.target.value)));
  $('undo').addEventListener('click', () => step('undo'));
  $('redo').addEventListener('click', () => step('redo'));
  $('show-strokes').addEventListener('change', () => { if (view.strokeOverlay) view.strokeOverlay.visible = $('show-strokes').checked; requestRender(); });
  $('show-valleys').addEventListener('change', () => refreshValleys().catch(report));
  $('flat').addEventListener('change', (e) => setFlat(e.target.checked));
  $('crisp').addEventListener('change', (e) => setCrisp(e.target.checked));
  $('uncertainty').addEventListener('change', (e) => setUncertainty(e.target.checked));
  $('export-crisp').addEventListener('change', (e) => {  // ?crisp=1 on the formats that have it
    for (const f of ['ply', 'glb', 'obj', '3mf']) $(`download-${f}`).href = `/api/mesh.${f}${e.target.checked ? '?crisp=1' : ''}`;
  });
  $('method').addEventListener('change', (e) => setMethod(e.target.value));
  $('mirror').addEventListener('change', (e) => setMirror(e.target.value));
  $('up').addEventListener('change', (e) => { app.up = e.target.value; frameView('home'); });
  for (const b of document.querySelectorAll('[data-view]')) b.addEventListener('click', () => frameView(b.dataset.view));
  $('screenshot').addEventListener('click', screenshot);
  $('download-scribbles').addEventListener('click', () => {
    const href = URL.createObjectURL(new Blob([JSON.stringify(app.scribbles, null, 1)], { type: 'application/json' }));
    download(href, `${meshName()}.scribbles.json`);
    setTimeout(() => URL.revokeObjectURL(href), 1000);
  });
  for (const [id, merge] of [['load-scribbles', false], ['merge-scribbles', true]])
    $(id).addEventListener('change', async (e) => {
      const file = e.target.files[0];
      e.target.value = '';
      e.target.blur();  // the shortcuts work again at once
      if (file) loadFile(file, merge).catch(report);
    });
  $('clear-all').addEventListener('click', () => change((s) => (s.strokes.length || (s.feature_lines || []).length
    ? { ...s, strokes: [], feature_lines: [] } : null), 'cleared'));
  app.onState = () => {
    if (app.selected && !app.scribbles.strokes.some((s) => strokeKey(s) === app.selected)) app.selected = null;
    renderLabels();
  };

  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
    if (e.target instanceof HTMLSelectElement) return;
    const k = e.key.toLowerCase();
    if ((e.ctrlKey || e.metaKey) && k === 'z') { e.preventDefault(); step(e.shiftKey ? 'redo' : 'undo'); return; }
    if ((e.ctrlKey || e.metaKey) && k === 'y') { e.preventDefault(); step('redo'); return; }
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    if (k === 'p') setTool('paint');
    else if (k === 'f') setTool('feature');
    else if (k === 'e') setTool('eraser');
    else if (k === 'i') setTool('eyedropper');
    else if (k === '[') setBrush(app.brush - 1);
    else if (k === ']') setBrush(app.brush + 1);
    else if (k === '1') frameView('front');
    else if (k === '2') frameView('side');
    else if (k === '3') frameView('top');
    else if (k === 'r' || k === 'home') frameView('home');
    else if (k === 'v') setFlat(!app.flat);
    else if (k === 'c') setCrisp(!app.crisp);
    else if (k === 'u') setUncertainty(!app.uncertaintyOn);
    else if (k === 's') { $('show-strokes').click(); }
    else if ((k === 'delete' || k === 'backspace') && app.selected) deleteStroke(app.selected);
    else if (k === 'escape') { app.selected = null; refreshStrokes(); }
  });
}

export function initLabels() {
  loadNames();
  renderLabels();
}
