// The studio's library uploads (issue 19, item 1): several BVH files as one original of the
// workspace (POST /api/library), the CLI's skeleton-mismatch error, keyframes that name a clip and
// a frame, and the result's per-clip share and provenance. The real mamm-studio on a free port.
//
//   MAMM_STUDIO=build/.../mamm-studio MAMM_WEB=web MAMM_DATA=data node --test tests/studio/library.test.mjs
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { startServer } from './server_process.mjs';

const BIN = process.env.MAMM_STUDIO;
const WEB = process.env.MAMM_WEB || 'web';
const DATA = process.env.MAMM_DATA || 'data';
assert.ok(BIN, 'set MAMM_STUDIO to the mamm-studio binary');
const WALK = fs.readFileSync(path.join(DATA, 'cmu_01_01_30fps.bvh'), 'utf8');      // 688 frames
const OTHER = fs.readFileSync(path.join(DATA, 'cmu_01_03_30fps_12s.bvh'), 'utf8');  // 360 frames
// Another skeleton: the first joint renamed (as a Character Creator export would differ).
const RENAMED = OTHER.replace('ROOT Hips', 'ROOT CC_Base_Hip');

let srv;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function call(method, p, body, headers = {}) {
  const r = await fetch(`${srv.base}${p}`, { method, headers: { ...srv.auth, 'Content-Type': 'application/json', ...headers }, body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body) });
  const text = await r.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, json, text };
}
async function workspace() { return (await call('POST', '/api/workspaces', {})).json.workspace; }
async function align(ws, body) {
  const r = await call('POST', '/api/align', body, { 'X-Mamm-Workspace': ws });
  assert.equal(r.status, 202, r.text);
  for (;;) {
    const s = (await call('GET', `/api/jobs/${r.json.id}`, undefined, { 'X-Mamm-Workspace': ws })).json;
    if (s.state === 'done') break;
    assert.ok(s.state === 'queued' || s.state === 'running', `job ${s.state}: ${s.error}`);
    await sleep(50);
  }
  return (await call('GET', `/api/jobs/${r.json.id}/result.json`, undefined, { 'X-Mamm-Workspace': ws })).json;
}
const sine = Array.from({ length: 150 }, (_, i) => Math.sin(i / 8));
const quick = { stages: 2, rounds: 2 };

before(async () => { srv = await startServer(BIN, ['--web', WEB]); });
after(async () => { if (srv) assert.equal((await srv.stop()).code, 0); });

describe('library uploads', () => {
  let ws;
  test('several files become one original with its clips', async () => {
    ws = await workspace();
    const r = await call('POST', '/api/library', { files: [{ name: 'walk.bvh', bvh: WALK }, { name: 'other.bvh', bvh: OTHER }] }, { 'X-Mamm-Workspace': ws });
    assert.equal(r.status, 200, r.text);
    const m = r.json;
    assert.deepEqual(m.clips.map((c) => [c.name, c.first, c.frames]), [['walk.bvh', 0, 687], ['other.bvh', 687, 359]]);
    assert.deepEqual(m.clips.map((c) => c.source.frames), [688, 360]);
    assert.equal(m.frame_count, 687 + 359);
    assert.equal(m.frames.length, m.frame_count);
    assert.match(m.name, /^library of 2 clips/);
    // the workspace's original now, and only this workspace's
    const got = (await call('GET', '/api/motion', undefined, { 'X-Mamm-Workspace': ws })).json;
    assert.equal(got.frame_count, 1046);
    assert.equal((await call('GET', '/api/motion')).json.clips.length, 1);
  });

  test('a skeleton that differs is refused naming the file and the joint, the original kept', async () => {
    const w = await workspace();
    const r = await call('POST', '/api/library', { files: [{ name: 'walk.bvh', bvh: WALK }, { name: 'cc.bvh', bvh: RENAMED }] }, { 'X-Mamm-Workspace': w });
    assert.equal(r.status, 400);
    assert.equal(r.json.error, "cc.bvh: not the same skeleton as walk.bvh: joint 0 is 'CC_Base_Hip' here, 'Hips' in walk.bvh");
    assert.equal((await call('GET', '/api/motion', undefined, { 'X-Mamm-Workspace': w })).json.clips.length, 1);
  });

  test('bad bodies are refused by field', async () => {
    const w = { 'X-Mamm-Workspace': await workspace() };
    let r = await call('POST', '/api/library', { files: [] }, w);
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^files: expected 1 to 64 BVH files, got 0$/);
    r = await call('POST', '/api/library', { files: [{ name: 'a.bvh', bvh: WALK }, { name: 'a.bvh', bvh: OTHER }] }, w);
    assert.match(r.json.error, /^files\[1\]\.name: "a\.bvh" is the name of files\[0\] too/);
    r = await call('POST', '/api/library', { files: [{ name: 'a.bvh', bvh: WALK }, { name: 'b.bvh' }] }, w);
    assert.match(r.json.error, /^files\[1\]\.bvh: expected the text of a BVH file$/);
    r = await call('POST', '/api/library', { files: [{ name: 'a.bvh', bvh: WALK }, { name: 'broken.bvh', bvh: 'HIERARCHY\nROOT Hips\n{\n' }] }, w);
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^broken\.bvh:\d+: /);
    r = await call('POST', '/api/library', { files: [{ name: 'a.bvh', bvh: WALK }] }, { ...w, Origin: 'http://evil.example' });
    assert.equal(r.status, 403);
    r = await call('POST', '/api/library', 'files=1', { ...w, 'Content-Type': 'application/x-www-form-urlencoded' });
    assert.equal(r.status, 415);
  });

  test('keyframes name a clip and a frame; the result gives provenance and per-clip shares', async () => {
    const h = { 'X-Mamm-Workspace': ws };
    // without a clip the key is refused, as the CLI refuses it
    const bad = await call('POST', '/api/align', { control: { type: 'wave', values: sine }, options: quick, keyframes: { hard: [{ output_frame: 20, frame: 30 }] } }, h);
    assert.equal(bad.status, 400);
    assert.match(bad.json.error, /needs "clip": the original is a library of 2 clips \(walk\.bvh, other\.bvh/);
    const outside = await call('POST', '/api/align', { control: { type: 'wave', values: sine }, options: quick, keyframes: { hard: [{ output_frame: 20, clip: 'other.bvh', frame: 400 }] } }, h);
    assert.equal(outside.status, 400);
    assert.match(outside.json.error, /outside clip "other\.bvh"'s frames 0\.\.358/);
    const r = await align(ws, { control: { type: 'wave', values: sine }, options: quick, keyframes: { hard: [{ output_frame: 20, clip: 'other.bvh', frame: 30 }, { output_frame: 100, clip: 0, frame: 200 }] } });
    assert.equal(r.matches[20], 687 + 30, 'the hard key on clip other.bvh frame 30');
    assert.equal(r.matches[100], 200, 'the hard key on clip 0 frame 200');
    const p = r.provenance;
    assert.equal(p.clip.length, r.frame_count);
    assert.equal(p.frame.length, r.frame_count);
    assert.equal(p.share.length, 2);
    assert.ok(Math.abs(p.share[0] + p.share[1] - 1) < 1e-3, `shares ${p.share}`);
    for (let f = 0; f < r.frame_count; ++f) {
      assert.ok(p.frame[f] >= 0 && p.frame[f] < [687, 359][p.clip[f]], `frame ${f}: clip ${p.clip[f]} frame ${p.frame[f]}`);
      assert.ok(p.weight[f] > 0.5 - 1e-9 && p.weight[f] <= 1, `frame ${f}: weight ${p.weight[f]}`);
    }
  });

  test('a clip ruled out by a negative range supplies nothing', async () => {
    const r = await align(ws, { control: { type: 'wave', values: sine }, options: quick, keyframes: { negative: [{ clip: 'walk.bvh', first: 0, last: 686 }] } });
    assert.deepEqual(r.provenance.share, [0, 1]);
    assert.ok(r.provenance.clip.every((c) => c === 1));
    assert.ok(r.matches.every((f) => f >= 687), 'every output frame from other.bvh');
  });

  test('the library schedule runs without the dense preview', async () => {
    const h = { 'X-Mamm-Workspace': ws };
    // The same request with and without the library schedule: a preview first (refine) only
    // for the dense one; the library one still gives provenance over both clips.
    const finished = async (options) => {
      const r = await call('POST', '/api/align', { control: { type: 'wave', values: sine }, options }, h);
      assert.equal(r.status, 202, r.text);
      for (;;) {
        const s = (await call('GET', `/api/jobs/${r.json.id}`, undefined, h)).json;
        if (s.state === 'done') return { s, r: (await call('GET', `/api/jobs/${r.json.id}/result.json`, undefined, h)).json };
        assert.ok(s.state === 'queued' || s.state === 'running', `job ${s.state}: ${s.error}`);
        assert.notEqual(s.phase === 'preview' && options.schedule === 'library', true, 'a preview under the library schedule');
        await sleep(20);
      }
    };
    const dense = await finished({ ...quick, warm: false, refine: true });
    assert.equal(dense.s.preview_ready, true);
    const lib = await finished({ ...quick, warm: false, refine: true, schedule: 'library', library_budget: 400 });
    assert.equal(lib.s.preview_ready, false);
    assert.equal(lib.r.frame_count, 150);
    assert.equal(lib.r.provenance.share.length, 2);
  });

  test('a single file through /api/library is an ordinary original (no provenance)', async () => {
    const w = await workspace();
    const r = await call('POST', '/api/library', { files: [{ name: 'walk.bvh', bvh: WALK }] }, { 'X-Mamm-Workspace': w });
    assert.equal(r.status, 200);
    assert.equal(r.json.frame_count, 687);
    assert.equal(r.json.name, 'walk.bvh');
    const out = await align(w, { control: { type: 'wave', values: sine }, options: quick });
    assert.equal(out.provenance, undefined);
  });
});

describe('a library at start (--motion repeated or a folder)', () => {
  test('two --motion files are the start original, in the given order', async () => {
    const s = await startServer(BIN, ['--web', WEB, '--motion', path.join(DATA, 'cmu_01_03_30fps_12s.bvh'),
      '--motion', path.join(DATA, 'cmu_01_01_30fps.bvh')]);
    try {
      const r = await fetch(`${s.base}/api/motion`, { headers: s.auth });
      const m = await r.json();
      assert.equal(r.status, 200);
      assert.deepEqual(m.clips.map((c) => [path.basename(c.name), c.first, c.frames]),
        [['cmu_01_03_30fps_12s.bvh', 0, 359], ['cmu_01_01_30fps.bvh', 359, 687]]);
      assert.equal(m.frame_count, 1046);
    } finally {
      assert.deepEqual(await s.stop(), { code: 0, signal: null });
    }
  });

  test('a file on another skeleton stops the start with the file and the joint named', async () => {
    const dir = fs.mkdtempSync(path.join(process.env.TMPDIR || '/tmp', 'mamm-lib-'));
    fs.writeFileSync(path.join(dir, 'a.bvh'), WALK);
    fs.writeFileSync(path.join(dir, 'b.bvh'), RENAMED);
    await assert.rejects(startServer(BIN, ['--web', WEB, '--motion', dir]),
      (e) => /exited with 1/.test(e.message) && e.message.includes(`${path.join(dir, 'b.bvh')}: not the same skeleton as ${path.join(dir, 'a.bvh')}: joint 0 is 'CC_Base_Hip' here, 'Hips' in`));
    fs.rmSync(dir, { recursive: true });
  });
});
