// The app's state, in one place: what the user chose, what the server sent, and the scene
// objects the modules share. Every module reads and writes it here.
export const PALETTE = ['#e6194b', '#3cb44b', '#ffe119', '#4363d8', '#f58231', '#911eb4', '#46f0f0', '#f032e6',
  '#bcf60c', '#fabebe', '#008080', '#9a6324', '#ffffff', '#000000'];

export const FEATURE_COLOR = '#111111';

export const $ = (id) => document.getElementById(id);

export const app = {
  // what the user chose
  tool: 'paint',
  color: PALETTE[0],
  brush: 6,
  flat: false,              // flat view: each vertex in its leading label's color
  crisp: false,             // crisp view: the mesh cut along the region borders (views.js)
  uncertaintyOn: false,     // uncertainty overlay: margins and the "where next" rings
  mirror: 'off',            // 'off' | 'auto' | 'x' | 'y' | 'z'
  mirrorPlane: null,        // {axis, offset, error} found or set
  up: 'auto',               // 'auto' | 'y' | 'z'
  hiddenColors: new Set(),  // labels whose strokes are not drawn
  hiddenStrokes: new Set(), // strokeKey()s not drawn
  selected: null,           // strokeKey() of the selected stroke
  labelNames: {},           // color → name (kept in localStorage per mesh)
  // what the server sent
  scribbles: { format: 'polychrome-scribbles', version: 1, strokes: [], feature_lines: [] },
  status: null,
  geometry: null,           // decoded /api/geometry
  firstTriangle: null,      // Int32Array #F: the face's first (fan) triangle
  colorBytes: null,         // Uint8Array #V×3, the server's colors
  colorsVersion: -1,
  labels: null,             // Int32Array #V, the leading label per vertex (/api/labels)
  labelsVersion: -1,
  crispGeometry: null,      // decoded /api/crisp-geometry
  crispVersion: -1,
  uncertainty: null,        // /api/uncertainty
  uncertaintyBytes: null,   // its per-vertex colors
  online: true,             // false while the server does not answer
  // in flight
  strokesVersion: 0,        // bumps whenever the overlay is rebuilt
  busy: Promise.resolve(),  // changes are sent one after the other
  erased: new Set(),        // stroke keys hidden during an eraser drag
  drawing: false,           // a drag is in progress (the sync waits)
  lastError: null,
  loaded: false,
  timings: {},              // page-side timings (download, bounds tree), seconds
  progressLog: [],          // [stage, fraction] as shown, for the tests
  retries: 0,               // edits applied again after a 409 (the page was behind)
  syncPaused: false,        // tests: stop the version polling
};

/// The scene objects (set by scene.js and overlays.js).
export const view = {
  renderer: null, scene: null, camera: null, controls: null, canvas: null,
  mesh: null, crispMesh: null, hint: null, strokeOverlay: null, valleyOverlay: null, cursor: null, live: null,
  bboxDiagonal: 1,
};

/// A stroke's identity across server replies (the objects are replaced on every change).
export function strokeKey(s) {
  return `${s.color}|${s.points.length}|${JSON.stringify(s.points[0])}|${JSON.stringify(s.points[s.points.length - 1])}`;
}

window.polychrome = app;  // for the browser tests and the curious
