// Projects: the page's editable document (the drawing with its timestamps, keys, ranges, options,
// the control type), its project file (save / open, docs/studio.md "Project files"), the autosave
// in browser storage, and fitting keys to a new original after an upload.
//
// The document is plain JSON, so that undo (history.js), the project file and the autosave all
// restore exactly the state that was captured: the same document sent from scratch gives the same
// request, and so the same output.
import { FPS, keyId } from './control_canvas.js';

export const FORMAT = 'mamm-studio-project';
export const VERSION = 1;
const MODES = ['sketch', 'wave', 'labels'];
const LABELS = ['A', 'B', 'C', 'D'];

// ---- the document ---------------------------------------------------------------------------------

// The document of `state` (app state) and the option controls (`dom.alpha` … `dom.seconds`, the
// page's inputs). Keys lose their page-local ids; `seconds` is null when "stretch to" is empty.
export function capture(state, dom) {
  const soft = state.keys.soft.map((k) => (k.point ? { frame: k.frame, point: [k.point[0], k.point[1]] }
    : k.value ? { frame: k.frame, value: [k.value[0]], x: k.x ?? null } : { frame: k.frame, time: k.time }));
  return {
    control: state.mode,
    drawing: {
      strokes: state.sketch.map((s) => s.map((p) => [p[0], p[1], p[2]])),  // canvas px, px, seconds
      length: state.length,  // seconds of a waveform or label strip
      wave: state.wave.slice(),
      labels: state.labels.slice(),
    },
    keys: {
      soft,
      hard: state.keys.hard.map((k) => ({ frame: k.frame, time: k.time })),
      negative: state.keys.negative.map((k) => ({ first: k.first, last: k.last })),
    },
    options: {
      alpha: Number(dom.alpha.value), lambda: Number(dom.lambda.value), epsilon: Number(dom.epsilon.value),
      loop: dom.loop.checked, seconds: dom.seconds.value === '' ? null : Number(dom.seconds.value),
    },
  };
}

// Keys of a document as the page holds them (with fresh ids).
export function keysOf(doc) {
  return {
    soft: doc.keys.soft.map((k) => {
      const key = { id: keyId(), frame: k.frame };
      if (k.point) key.point = [k.point[0], k.point[1]];
      else if (k.value) { key.value = [k.value[0]]; if (k.x !== null && k.x !== undefined) key.x = k.x; } else key.time = k.time;
      return key;
    }),
    hard: doc.keys.hard.map((k) => ({ id: keyId(), frame: k.frame, time: k.time })),
    negative: doc.keys.negative.map((k) => ({ id: keyId(), first: k.first, last: k.last })),
  };
}

// ---- fitting keys to an original ------------------------------------------------------------------

// Keys (page keys or document keys) kept where they still mean something for an original of `n`
// frames: soft and hard keys whose pose is one of its frames, negative ranges clipped to 0..n-1
// (dropped when nothing is left). Returns { keys, notes }: notes say, in the page's words, what was
// dropped or moved.
export function fitKeys(keys, n) {
  const notes = [];
  const when = (k) => (k.point ? `at (${k.point[0].toFixed(0)}, ${k.point[1].toFixed(0)})` : k.value ? `at value ${k.value[0].toFixed(2)}`
    : `at ${k.time.toFixed(2)} s`);
  const soft = keys.soft.filter((k) => {
    if (k.frame < n) return true;
    notes.push(`soft key ${when(k)} dropped (pose ${k.frame} is past the last frame, ${n - 1})`);
    return false;
  });
  const hard = keys.hard.filter((k) => {
    if (k.frame < n) return true;
    notes.push(`hard key ${when(k)} dropped (pose ${k.frame} is past the last frame, ${n - 1})`);
    return false;
  });
  const negative = [];
  for (const k of keys.negative) {
    if (k.first > n - 1) { notes.push(`negative range ${k.first}–${k.last} dropped (past the last frame, ${n - 1})`); continue; }
    if (k.last > n - 1) {
      notes.push(`negative range ${k.first}–${k.last} clipped to ${k.first}–${n - 1}`);
      negative.push({ ...k, last: n - 1 });
    } else negative.push(k);
  }
  return { keys: { soft, hard, negative }, notes };
}

// ---- the original's fingerprint -------------------------------------------------------------------

// SHA-256 (hex) of the original as the studio serves it (GET /api/motion): its fps, skeleton and
// joint positions (rounded to 1e-4 by the server), not its name. The same BVH gives the same hash;
// a renamed copy too.
export async function motionHash(m) {
  const text = JSON.stringify({ fps: m.fps, joints: m.joints, end_sites: m.end_sites, frames: m.frames });
  const digest = await crypto.subtle.digest('SHA-256', new TextEncoder().encode(text));
  return [...new Uint8Array(digest)].map((b) => b.toString(16).padStart(2, '0')).join('');
}

// ---- the project file -----------------------------------------------------------------------------

export function toFile(doc, original) {
  return { format: FORMAT, version: VERSION, saved: new Date().toISOString(), original, ...doc };
}

// A parsed project file (or autosave) checked field by field. Returns { doc, original }; throws an
// Error naming the first bad field and what was expected there.
export function parse(obj) {
  const fail = (field, expected, v) => {
    const found = v === undefined ? 'nothing' : JSON.stringify(v);
    throw new Error(`${field}: expected ${expected}, found ${found && found.length > 40 ? `${found.slice(0, 40)}…` : found}`);
  };
  const isObj = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
  const num = (v, field, what = 'a number') => { if (typeof v !== 'number' || !Number.isFinite(v)) fail(field, what, v); return v; };
  const int = (v, field) => { if (!Number.isInteger(v) || v < 0) fail(field, 'a frame number (an integer ≥ 0)', v); return v; };
  const arr = (v, field, what) => { if (!Array.isArray(v)) fail(field, what, v); return v; };

  if (!isObj(obj)) fail('the file', `a JSON object ({"format": "${FORMAT}", ...})`, obj);
  if (obj.format !== FORMAT) fail('format', `"${FORMAT}"`, obj.format);
  if (obj.version !== VERSION) fail('version', `${VERSION} (the version this page reads)`, obj.version);
  const o = obj.original;
  if (!isObj(o)) fail('original', 'an object {name, frame_count, sha256}', o);
  if (typeof o.name !== 'string') fail('original.name', 'a file name', o.name);
  int(o.frame_count, 'original.frame_count');
  if (typeof o.sha256 !== 'string' || !/^[0-9a-f]{64}$/.test(o.sha256)) fail('original.sha256', '64 hex digits (SHA-256)', o.sha256);
  if (!MODES.includes(obj.control)) fail('control', `one of ${MODES.map((m) => `"${m}"`).join(', ')}`, obj.control);

  const d = obj.drawing;
  if (!isObj(d)) fail('drawing', 'an object {strokes, length, wave, labels}', d);
  arr(d.strokes, 'drawing.strokes', 'a list of strokes');
  d.strokes.forEach((s, i) => {
    arr(s, `drawing.strokes[${i}]`, 'a list of [x, y, t] points');
    if (!s.length) fail(`drawing.strokes[${i}]`, 'at least one point', s);
    let prev = -Infinity;
    s.forEach((p, j) => {
      const f = `drawing.strokes[${i}][${j}]`;
      if (!Array.isArray(p) || p.length !== 3) fail(f, 'a point [x, y, t seconds]', p);
      num(p[0], `${f}[0]`); num(p[1], `${f}[1]`);
      if (num(p[2], `${f}[2]`, 'a time in seconds') < prev) fail(`${f}[2]`, `a time ≥ the previous point's (${prev})`, p[2]);
      prev = p[2];
    });
  });
  num(d.length, 'drawing.length', 'seconds (1 to 120)');
  if (d.length < 1 || d.length > 120) fail('drawing.length', 'seconds (1 to 120)', d.length);
  const n = Math.floor(d.length * FPS) + 1;
  arr(d.wave, 'drawing.wave', `a list of ${n} values or nulls`);
  if (d.wave.length !== n) fail('drawing.wave', `${n} values (one per frame of ${d.length} s at ${FPS} fps)`, `${d.wave.length} values`);
  d.wave.forEach((v, i) => { if (v !== null) num(v, `drawing.wave[${i}]`, 'a number or null'); });
  arr(d.labels, 'drawing.labels', `a list of ${n} labels`);
  if (d.labels.length !== n) fail('drawing.labels', `${n} labels (one per frame of ${d.length} s at ${FPS} fps)`, `${d.labels.length} labels`);
  d.labels.forEach((v, i) => { if (!LABELS.includes(v)) fail(`drawing.labels[${i}]`, 'one of "A", "B", "C", "D"', v); });

  const k = obj.keys;
  if (!isObj(k)) fail('keys', 'an object {soft, hard, negative}', k);
  arr(k.soft, 'keys.soft', 'a list of soft keys');
  k.soft.forEach((s, i) => {
    const f = `keys.soft[${i}]`;
    if (!isObj(s)) fail(f, 'an object {frame, point | value | time}', s);
    int(s.frame, `${f}.frame`);
    if ('point' in s) {
      if (!Array.isArray(s.point) || s.point.length !== 2) fail(`${f}.point`, 'a canvas point [x, y]', s.point);
      num(s.point[0], `${f}.point[0]`); num(s.point[1], `${f}.point[1]`);
    } else if ('value' in s) {
      if (!Array.isArray(s.value) || s.value.length !== 1) fail(`${f}.value`, 'a waveform value [v]', s.value);
      num(s.value[0], `${f}.value[0]`);
      if (s.x !== undefined && s.x !== null) num(s.x, `${f}.x`);
    } else if ('time' in s) {
      if (num(s.time, `${f}.time`, 'seconds ≥ 0') < 0) fail(`${f}.time`, 'seconds ≥ 0', s.time);
    } else fail(f, 'a point, a value or a time', s);
  });
  arr(k.hard, 'keys.hard', 'a list of hard keys');
  k.hard.forEach((h, i) => {
    const f = `keys.hard[${i}]`;
    if (!isObj(h)) fail(f, 'an object {frame, time}', h);
    int(h.frame, `${f}.frame`);
    if (num(h.time, `${f}.time`, 'seconds ≥ 0') < 0) fail(`${f}.time`, 'seconds ≥ 0', h.time);
  });
  arr(k.negative, 'keys.negative', 'a list of negative ranges');
  k.negative.forEach((r, i) => {
    const f = `keys.negative[${i}]`;
    if (!isObj(r)) fail(f, 'an object {first, last}', r);
    int(r.first, `${f}.first`); int(r.last, `${f}.last`);
    if (r.last < r.first) fail(`${f}.last`, `a frame ≥ first (${r.first})`, r.last);
  });

  const op = obj.options;
  if (!isObj(op)) fail('options', 'an object {alpha, lambda, epsilon, loop, seconds}', op);
  for (const [name, lo, hi] of [['alpha', 0, 1], ['lambda', 0, 1], ['epsilon', 0.05, 5]]) {
    if (typeof op[name] !== 'number' || !(op[name] >= lo && op[name] <= hi)) fail(`options.${name}`, `a number from ${lo} to ${hi}`, op[name]);
  }
  if (typeof op.loop !== 'boolean') fail('options.loop', 'true or false', op.loop);
  if (op.seconds !== null && (typeof op.seconds !== 'number' || !(op.seconds >= 0.5 && op.seconds <= 600))) {
    fail('options.seconds', 'null (as drawn) or seconds from 0.5 to 600', op.seconds);
  }

  const doc = {
    control: obj.control,
    drawing: { strokes: d.strokes, length: d.length, wave: d.wave, labels: d.labels },
    keys: { soft: k.soft, hard: k.hard, negative: k.negative },
    options: { alpha: op.alpha, lambda: op.lambda, epsilon: op.epsilon, loop: op.loop, seconds: op.seconds },
  };
  return { doc: JSON.parse(JSON.stringify(doc)), original: { name: o.name, frame_count: o.frame_count, sha256: o.sha256 } };
}

// ---- autosave -------------------------------------------------------------------------------------

// One autosave per studio port (the origin's storage is shared by every studio on 127.0.0.1).
export const storageKey = () => `mamm-studio-project:${location.port || '80'}`;

export function autosave(file) {
  try {
    localStorage.setItem(storageKey(), JSON.stringify(file));
    return null;
  } catch (e) {
    return `autosave failed (${e.name}): save the project to a file instead`;
  }
}

export function loadAutosave() {
  const text = localStorage.getItem(storageKey());
  return text === null ? null : text;
}
