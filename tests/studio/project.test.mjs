// Unit tests of the page's project and history modules (web/app/project.js, history.js) under
// node's test runner: the project file's field-by-field checks, fitting keys to a new original,
// and undo/redo over documents. The browser side is in e2e_projects.mjs.
import assert from 'node:assert/strict';
import path from 'node:path';
import { test } from 'node:test';
import { fileURLToPath, pathToFileURL } from 'node:url';

const web = process.env.MAMM_WEB || path.join(path.dirname(fileURLToPath(import.meta.url)), '..', '..', 'web');
const project = await import(pathToFileURL(path.join(web, 'app', 'project.js')));
const { History } = await import(pathToFileURL(path.join(web, 'app', 'history.js')));

const n8 = 8 * 30 + 1;
const good = () => ({
  format: 'mamm-studio-project', version: 1, saved: '2026-12-17T12:00:00.000Z',
  original: { name: 'a.bvh', frame_count: 687, sha256: 'a'.repeat(64) },
  control: 'sketch',
  drawing: { strokes: [[[1, 2, 0], [3, 4, 0.5]], [[5, 6, 0.6]]], length: 8, wave: new Array(n8).fill(null), labels: new Array(n8).fill('A') },
  keys: { soft: [{ frame: 3, point: [10, 20] }, { frame: 4, value: [0.5], x: 30 }, { frame: 5, time: 1 }], hard: [{ frame: 7, time: 0.25 }], negative: [{ first: 10, last: 20 }] },
  options: { alpha: 0.5, lambda: 0.05, epsilon: 1, loop: false, seconds: null },
});

test('a good project parses to its document and original', () => {
  const { doc, original } = project.parse(good());
  assert.deepEqual(original, { name: 'a.bvh', frame_count: 687, sha256: 'a'.repeat(64) });
  const g = good();
  assert.deepEqual(doc, { control: g.control, drawing: g.drawing, keys: g.keys, options: g.options });
});

test('a bad field is named with what was expected and what was found', () => {
  const cases = [
    [(o) => { o.format = 'x'; }, /^format: expected "mamm-studio-project", found "x"$/],
    [(o) => { o.version = 2; }, /^version: expected 1 \(the version this page reads\), found 2$/],
    [(o) => { delete o.original; }, /^original: expected an object \{name, frame_count, sha256\}, found nothing$/],
    [(o) => { o.original.sha256 = 'abc'; }, /^original\.sha256: expected 64 hex digits/],
    [(o) => { o.control = 'dance'; }, /^control: expected one of "sketch", "wave", "labels", found "dance"$/],
    [(o) => { o.drawing.strokes[0][1] = [3, 4]; }, /^drawing\.strokes\[0\]\[1\]: expected a point \[x, y, t seconds\]/],
    [(o) => { o.drawing.strokes[0][1][2] = -1; }, /^drawing\.strokes\[0\]\[1\]\[2\]: expected a time ≥ the previous point's \(0\), found -1$/],
    [(o) => { o.drawing.strokes[1] = []; }, /^drawing\.strokes\[1\]: expected at least one point/],
    [(o) => { o.drawing.wave.pop(); }, /^drawing\.wave: expected 241 values \(one per frame of 8 s at 30 fps\), found "240 values"$/],
    [(o) => { o.drawing.labels[3] = 'E'; }, /^drawing\.labels\[3\]: expected one of "A", "B", "C", "D", found "E"$/],
    [(o) => { o.keys.soft[1].value = [1, 2]; }, /^keys\.soft\[1\]\.value: expected a waveform value \[v\]/],
    [(o) => { o.keys.soft[2] = { frame: 1 }; }, /^keys\.soft\[2\]: expected a point, a value or a time/],
    [(o) => { o.keys.hard[0].frame = 1.5; }, /^keys\.hard\[0\]\.frame: expected a frame number \(an integer ≥ 0\), found 1\.5$/],
    [(o) => { o.keys.hard[0].time = 'soon'; }, /^keys\.hard\[0\]\.time: expected seconds ≥ 0, found "soon"$/],
    [(o) => { o.keys.negative[0].last = 5; }, /^keys\.negative\[0\]\.last: expected a frame ≥ first \(10\), found 5$/],
    [(o) => { o.options.alpha = 2; }, /^options\.alpha: expected a number from 0 to 1, found 2$/],
    [(o) => { o.options.loop = 'yes'; }, /^options\.loop: expected true or false, found "yes"$/],
    [(o) => { o.options.seconds = 0.1; }, /^options\.seconds: expected null \(as drawn\) or seconds from 0\.5 to 600, found 0\.1$/],
  ];
  for (const [spoil, msg] of cases) {
    const o = good();
    spoil(o);
    assert.throws(() => project.parse(o), (e) => msg.test(e.message), `${msg}`);
  }
  assert.throws(() => project.parse([1]), (e) => /^the file: expected a JSON object/.test(e.message));
});

test('keys are kept where they fit the new original; the notes say what went', () => {
  const keys = {
    soft: [{ frame: 3, point: [10, 20] }, { frame: 150, time: 1.5 }],
    hard: [{ frame: 149, time: 0.5 }, { frame: 600, time: 2 }],
    negative: [{ first: 10, last: 20 }, { first: 100, last: 400 }, { first: 150, last: 160 }],
  };
  const { keys: k, notes } = project.fitKeys(keys, 150);
  assert.deepEqual(k, { soft: [keys.soft[0]], hard: [keys.hard[0]], negative: [{ first: 10, last: 20 }, { first: 100, last: 149 }] });
  assert.deepEqual(notes, [
    'soft key at 1.50 s dropped (pose 150 is past the last frame, 149)',
    'hard key at 2.00 s dropped (pose 600 is past the last frame, 149)',
    'negative range 100–400 clipped to 100–149',
    'negative range 150–160 dropped (past the last frame, 149)',
  ]);
  assert.deepEqual(project.fitKeys(k, 150).notes, []);
});

test('capture and keysOf round-trip a document exactly', () => {
  const { doc } = project.parse(good());
  const state = { mode: doc.control, sketch: doc.drawing.strokes, length: doc.drawing.length, wave: doc.drawing.wave, labels: doc.drawing.labels, keys: project.keysOf(doc) };
  const input = (v) => ({ value: String(v) });
  const dom = { alpha: input(0.5), lambda: input(0.05), epsilon: input(1), loop: { checked: false }, seconds: { value: '' } };
  assert.deepEqual(project.capture(state, dom), doc);
  assert.ok(state.keys.soft.every((k) => Number.isInteger(k.id)), 'page keys get ids');
});

test('history: undo and redo step through recorded documents; a new edit drops the redo steps', () => {
  let doc = { v: 0 };
  const applied = [];
  const h = new History({ capture: () => doc, apply: (d) => { doc = d; applied.push(d.v); }, limit: 3 });
  h.reset();
  assert.equal(h.canUndo, false);
  assert.equal(h.record(), false, 'nothing changed: no step');
  for (const v of [1, 2, 3, 4]) { doc = { v }; assert.equal(h.record(), true); }
  assert.equal(h.undoStack.length, 3, 'the oldest step is forgotten past the limit');
  assert.ok(h.undo()); assert.ok(h.undo());
  assert.deepEqual(doc, { v: 2 });
  assert.ok(h.redo());
  assert.deepEqual(doc, { v: 3 });
  doc = { v: 9 };
  assert.ok(h.undo(), 'an edit not recorded yet is undone first');
  assert.deepEqual(doc, { v: 3 });
  assert.equal(h.canRedo, true);
  doc = { v: 5 };
  h.record();
  assert.equal(h.canRedo, false);
  assert.ok(h.undo()); assert.ok(h.undo()); assert.ok(h.undo());
  assert.equal(h.undo(), false, 'nothing left');
  assert.deepEqual(doc, { v: 1 });
  assert.deepEqual(applied, [3, 2, 3, 3, 3, 2, 1]);
});
