// Server tests on loopback: the real mamm-studio on a free port, every endpoint's success and
// error answers, access (Host, Origin, token, content types), workspaces, cancel, the body cap, a
// bounded burst of concurrent requests, and a clean shutdown.
//
//   MAMM_STUDIO=build/.../mamm-studio MAMM_WEB=web MAMM_DATA=data node --test tests/studio/server.test.mjs
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { startServer } from './server_process.mjs';

const BIN = process.env.MAMM_STUDIO;
const WEB = process.env.MAMM_WEB || 'web';
const DATA = process.env.MAMM_DATA || 'data';
const SAMPLE = path.join(DATA, 'cmu_01_01_30fps.bvh');
assert.ok(BIN, 'set MAMM_STUDIO to the mamm-studio binary');

let srv;
const url = (p) => `${srv.base}${p}`;
async function get(p, headers = {}) {
  const r = await fetch(url(p), { headers: { ...srv.auth, ...headers } });
  const text = await r.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, text, json, headers: r.headers };
}
async function post(p, body, type = 'application/json', headers = {}) {
  const r = await fetch(url(p), { method: 'POST', body: typeof body === 'string' || Buffer.isBuffer(body) ? body : JSON.stringify(body), headers: { ...srv.auth, 'Content-Type': type, ...headers } });
  const text = await r.text();
  let json = null;
  try { json = JSON.parse(text); } catch { /* not JSON */ }
  return { status: r.status, text, json };
}
// Any method and headers, Host and Origin included (fetch would set those itself).
function raw(method, p, headers = {}, body = null, port = null) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port: port || srv.port, path: p, method, headers }, (res) => {
      let text = '';
      res.setEncoding('utf8');
      res.on('data', (d) => { text += d; });
      res.on('end', () => {
        let json = null;
        try { json = JSON.parse(text); } catch { /* not JSON */ }
        resolve({ status: res.statusCode, text, json, headers: res.headers });
      });
    });
    req.on('error', reject);
    if (body !== null) req.write(body);
    req.end();
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function waitJob(id, { until = ['done', 'failed', 'cancelled'], timeoutMs = 60000 } = {}) {
  const t0 = Date.now();
  for (;;) {
    const s = await get(`/api/jobs/${id}`);
    assert.equal(s.status, 200, s.text);
    if (until.includes(s.json.state)) return s.json;
    assert.ok(Date.now() - t0 < timeoutMs, `job ${id} still ${s.json.state} after ${timeoutMs} ms`);
    await sleep(50);
  }
}

// A quick alignment: a 2-second sine, 1 stage of 2 rounds.
const sine = (n = 60, period = 30) => Array.from({ length: n }, (_, i) => Math.sin((2 * Math.PI * i) / period));
const quick = (extra = {}) => ({ control: { type: 'wave', values: sine() }, options: { stages: 1, rounds: 2, ...extra } });

before(async () => { srv = await startServer(BIN, ['--web', WEB, '--motion', SAMPLE]); });
after(async () => {
  if (!srv) return;
  const r = await srv.stop();
  assert.equal(r.code, 0, `exit ${r.code} signal ${r.signal}\n${srv.stderr}`);
  assert.match(srv.stderr, /mamm-studio: stopped/);
});

describe('command line', () => {
  test('bad usage exits 2 with a message', () => {
    const r = spawnSync(BIN, ['--port', 'abc'], { encoding: 'utf8' });
    assert.equal(r.status, 2);
    assert.match(r.stderr, /option '--port' expects 0 to 65535, got 'abc'/);
  });
  test('an unreadable motion exits 1 naming the file', () => {
    const r = spawnSync(BIN, ['--port', '0', '--web', WEB, '--motion', '/nonexistent/x.bvh'], { encoding: 'utf8' });
    assert.equal(r.status, 1);
    assert.match(r.stderr, /\/nonexistent\/x\.bvh/);
  });
  test('--help lists the options', () => {
    const r = spawnSync(BIN, ['--help'], { encoding: 'utf8' });
    assert.equal(r.status, 0);
    assert.match(r.stdout, /--motion M\.bvh/);
    assert.match(r.stdout, /127\.0\.0\.1/);
  });
});

describe('static files and binding', () => {
  test('serves the page and three.js from node_modules', async () => {
    const page = await get('/');
    assert.equal(page.status, 200);
    assert.match(page.text, /<title>mamm studio<\/title>/);
    const js = await get('/main.js');
    assert.equal(js.status, 200);
    assert.match(js.headers.get('content-type'), /javascript/);
    if (fs.existsSync(path.join(WEB, 'node_modules', 'three'))) {
      const three = await get('/vendor/three/build/three.module.js');
      assert.equal(three.status, 200);
    }
  });
  test('listens on 127.0.0.1 only', () => {
    const hex = srv.port.toString(16).toUpperCase().padStart(4, '0');
    const rows = fs.readFileSync('/proc/net/tcp', 'utf8').split('\n').map((l) => l.trim().split(/\s+/));
    const listening = rows.filter((c) => c[1] && c[1].endsWith(`:${hex}`) && c[3] === '0A');
    assert.ok(listening.length >= 1, 'a listening socket on the port');
    for (const c of listening) assert.equal(c[1], `0100007F:${hex}`);
  });
  test('unknown API routes answer a JSON 404', async () => {
    const r = await get('/api/nothing');
    assert.equal(r.status, 404);
    assert.match(r.json.error, /no route GET \/api\/nothing/);
  });
});

describe('GET /api/defaults and /api/motion', () => {
  test('defaults come from the library', async () => {
    const r = await get('/api/defaults');
    assert.equal(r.status, 200);
    assert.deepEqual([r.json.options.alpha, r.json.options.lambda, r.json.options.epsilon, r.json.options.stages], [0.8, 0.05, 1, 6]);
    assert.equal(r.json.options.library_budget, 4000);
    assert.equal(r.json.max_body_bytes, 8 * 1024 * 1024);
  });
  test('the bundled motion: skeleton, joint positions per frame, fps', async () => {
    const r = await get('/api/motion');
    assert.equal(r.status, 200);
    const m = r.json;
    assert.equal(m.fps, 30);
    assert.equal(m.joints.names.length, 31);
    assert.equal(m.joints.names[0], 'Hips');
    assert.equal(m.joints.parents[0], -1);
    assert.ok(m.joints.parents.every((p, j) => p < j));
    assert.equal(m.frame_count, m.frames.length);
    assert.equal(m.source.frames, 688);
    assert.equal(m.frame_count, 688 - m.source.trimmed);
    const width = 3 * (m.joints.names.length + m.end_sites.parents.length);
    assert.ok(m.frames.every((f) => f.length === width && f.every(Number.isFinite)));
  });
  test('the bundled motion: its feet, and on which frames each is planted on the floor', async () => {
    const m = (await get('/api/motion')).json;
    assert.deepEqual(m.feet.joints.map((j) => m.joints.names[j]), ['LeftFoot', 'LeftToeBase', 'RightFoot', 'RightToeBase']);
    assert.deepEqual(m.feet.sides, ['left', 'left', 'right', 'right']);
    assert.equal(m.feet.frames.length, m.frame_count);
    assert.ok(m.feet.frames.every((r) => r.length === 4 && r.every((c) => c === 0 || c === 1)));
    // planted: at most 3 % of the skeleton's height above the floor (Y up), as detect_contacts says
    let planted = 0;
    m.feet.frames.forEach((r, f) => r.forEach((c, i) => {
      if (!c) return;
      ++planted;
      const y = m.frames[f][3 * m.feet.joints[i] + 1];
      assert.ok(y - m.floor <= 0.03 * m.extent + 1e-3, `frame ${f}, ${m.joints.names[m.feet.joints[i]]} at ${y} over the floor ${m.floor}`);
    }));
    const share = planted / (4 * m.frame_count);
    assert.ok(share > 0.1 && share < 0.9, `planted on ${(100 * share).toFixed(0)} % of joint-frames`);
  });
});

describe('POST /api/motion', () => {
  test('a malformed BVH: 400 with the parser\'s FILE:LINE: message', async () => {
    const r = await post('/api/motion?name=broken.bvh', 'HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n', 'application/octet-stream');
    assert.equal(r.status, 400);
    assert.equal(r.json.error, 'broken.bvh:4: OFFSET needs 3 numbers, found 2');
    const unnamed = await post('/api/motion', 'not a bvh', 'application/octet-stream');
    assert.equal(unnamed.status, 400);
    assert.match(unnamed.json.error, /^upload\.bvh:1: /);
  });
  test('an empty body and a motion too short to align are refused', async () => {
    assert.match((await post('/api/motion', '', 'application/octet-stream')).json.error, /body: expected the text of a BVH file/);
    const text = fs.readFileSync(SAMPLE, 'utf8');
    const head = text.slice(0, text.indexOf('MOTION'));
    const line = text.slice(text.indexOf('Frame Time')).split('\n')[1];
    const short = `${head}MOTION\nFrames: 3\nFrame Time: 0.0333333\n${line}\n${line}\n${line}\n`;
    const r = await post('/api/motion?name=short.bvh', short, 'application/octet-stream');
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^short\.bvh: too short/);
  });
  test('a valid BVH becomes the original', async () => {
    const text = fs.readFileSync(SAMPLE, 'utf8');
    const lines = text.split('\n');
    const start = lines.findIndex((l) => l.startsWith('Frame Time'));
    const cut = [...lines.slice(0, start - 1), 'Frames: 200', lines[start], ...lines.slice(start + 1, start + 201)].join('\n') + '\n';
    const r = await post('/api/motion?name=cut.bvh', cut, 'application/octet-stream');
    assert.equal(r.status, 200, r.text);
    assert.equal(r.json.name, 'cut.bvh');
    assert.equal((await get('/api/motion')).json.frame_count, r.json.frame_count);
    assert.deepEqual(r.json.warnings, []);
    // more frame lines than "Frames:" declares: read as three.js does, with the reader's warning
    const extra = cut.replace('Frames: 200', 'Frames: 199');
    const w = await post('/api/motion?name=extra.bvh', extra, 'application/octet-stream');
    assert.equal(w.status, 200, w.text);
    assert.equal(w.json.source.frames, 199);
    assert.equal(w.json.warnings.length, 1);
    assert.match(w.json.warnings[0], /^extra\.bvh:\d+: 1 more frame line than 'Frames: 199' declares/);
    // back to the full sample for the other tests
    assert.equal((await post('/api/motion?name=cmu_01_01_30fps.bvh', text, 'application/octet-stream')).status, 200);
  });
});

describe('POST /api/align: errors name the field', () => {
  const cases = [
    ['invalid JSON', '{"control": {"type": "wave",\n "values": [1, 2', /^body: invalid JSON at line 2/],
    ['not an object', '[1, 2]', /^body: expected an object/],
    ['no control', {}, /^control: missing$/],
    ['deeply nested arrays', '['.repeat(1000000) + ']'.repeat(1000000), /^body: expected an object, got an array of 1 items$/],
    ['a deeply nested control', `{"control": ${'['.repeat(500000)}${']'.repeat(500000)}}`, /^control: expected an object, got an array of 1 items$/],
    ['unknown member', { control: { type: 'wave', values: sine() }, extra: 1 }, /^extra: unknown field$/],
    ['unknown type', { control: { type: 'audio' } }, /^control\.type: expected "sketch", "wave" or "labels", got "audio"$/],
    ['alpha out of range', quick({ alpha: 3 }), /^options\.alpha: expected a number from 0 to 1, got 3$/],
    ['epsilon zero', quick({ epsilon: 0 }), /^options\.epsilon: expected a number above 0/],
    ['lambda negative', quick({ lambda: -1 }), /^options\.lambda: expected a number from 0 to/],
    ['loop not a bool', quick({ loop: 'yes' }), /^options\.loop: expected true or false, got 'yes'$/],
    ['even patch', quick({ patch: 4 }), /^options\.patch: expected an odd number, got 4$/],
    ['stages too many', quick({ stages: 13 }), /^options\.stages: expected a whole number from 1 to 12, got 13$/],
    ['fractional rounds', quick({ rounds: 2.5 }), /^options\.rounds: expected a whole number from 1 to 1000, got 2\.5$/],
    ['unknown option', quick({ speed: 2 }), /^options\.speed: unknown field$/],
    ['a field name with a NUL (fuzz finding 6)', '{"\\u0000contro\\u0000l": 1}', /^"\\u0000contro\\u0000l": unknown field$/],
    ['a long non-ASCII field name', quick({ ['é'.repeat(50)]: 1 }), /^options\."(\\u00e9){6}\.\.\.: unknown field$/],
    ['wave value not a number', { control: { type: 'wave', values: [0, 1, 'x'] } }, /^control\.values\[2\]: expected a number, got "x"$/],
    ['control too short', { control: { type: 'wave', values: [0, 1, 0] } }, /^control: too short: 3 frames at 30 fps .* need at least 12 .*; draw for longer or set options\.seconds$/],
    ['sketch point malformed', { control: { type: 'sketch', points: [[0, 0, 0], [1]] } }, /^control\.points\[1\]: expected \[x, y\] or \[x, y, t\]/],
    ['sketch time going back', { control: { type: 'sketch', points: [[0, 0, 0], [1, 1, 0.5], [2, 2, 0.2]] } }, /^control\.points\[2\]: time 0\.2 s goes back \(previous 0\.5 s\)$/],
    ['sketch mixed timing', { control: { type: 'sketch', points: [[0, 0, 0], [1, 1]] } }, /^control\.points\[1\]: either every point has a time t or none does$/],
    ['label not a string', { control: { type: 'labels', labels: ['a', {}, 'b'] } }, /^control\.labels\[1\]: expected a string or a whole number/],
    ['hard keyframe past the original', { ...quick(), keyframes: { hard: [{ frame: 99999, control_frame: 10 }] } }, /^keyframes: hard keyframe 1: frame 99999 is outside the original's frames 0\.\.686$/],
    ['hard keyframe past the control', { ...quick(), keyframes: { hard: [{ frame: 10, control_frame: 60 }] } }, /^keyframes: hard keyframe 1: control frame 60 is outside the control's frames 0\.\.59$/],
    ['two hard keyframes on one frame', { ...quick(), keyframes: { hard: [{ frame: 1, time: 1 }, { frame: 2, control_frame: 30 }] } }, /^keyframes: hard keyframe 2: control frame already keyed by hard keyframe 1$/],
    ['soft keyframe without a control side', { ...quick(), keyframes: { soft: [{ frame: 3 }] } }, /^keyframes\.soft\[0\]: needs "output_frame" \(a frame of the output\) or "output_time" \(seconds\)$/],
    ['canvas point on a wave', { ...quick(), keyframes: { soft: [{ frame: 3, point: [1, 2] }] } }, /^keyframes: soft keyframe 1: control value needs 1 finite numbers \(got 2\)$/],
    ['soft value of the wrong size', { ...quick(), keyframes: { soft: [{ frame: 3, value: [1, 2] }] } }, /^keyframes: soft keyframe 1: control value needs 1 finite numbers \(got 2\)$/],
    ['negative range backwards', { ...quick(), keyframes: { negative: [{ first: 50, last: 40 }] } }, /^keyframes: negative keyframe 1: frames 50\.\.40 are not a range within the original's frames 0\.\.686$/],
    ['negative ranges covering everything', { ...quick(), keyframes: { negative: [{ first: 0, last: 686 }] } }, /^keyframes: the negative ranges leave no 13 consecutive original frames/],
  ];
  for (const [name, body, message] of cases) {
    test(name, async () => {
      const r = await post('/api/align', body);
      assert.equal(r.status, 400, r.text);
      assert.match(r.json.error, message);
    });
  }
});

describe('the body cap (8 MiB)', () => {
  const cap = 8 * 1024 * 1024;
  test('a body over the cap: 413 with a JSON message', async () => {
    const big = `{"control": {"type": "wave", "values": [${'0,'.repeat(cap / 2)}0]}}`;
    const r = await post('/api/align', big);
    assert.equal(r.status, 413);
    assert.match(r.json.error, /larger than the 8388608-byte limit/);
    const m = await post('/api/motion', 'x'.repeat(cap + 1), 'application/octet-stream');
    assert.equal(m.status, 413);
  });
  test('a body just under the cap is read', async () => {
    const body = JSON.stringify(quick());
    const padded = body.slice(0, -1) + ' '.repeat(cap - body.length - 16) + '}';
    assert.ok(padded.length < cap);
    const r = await post('/api/align', padded);
    assert.equal(r.status, 202, r.text);
    await waitJob(r.json.id);
  });
});

describe('jobs', () => {
  test('GET /api/jobs/{id} of an unknown job: 404', async () => {
    const r = await get('/api/jobs/424242');
    assert.equal(r.status, 404);
    assert.match(r.json.error, /no job 424242/);
    assert.equal((await get('/api/jobs/424242/result.json')).status, 404);
  });
  test('a wave alignment: status, result.json and result.bvh', async () => {
    const r = await post('/api/align', quick());
    assert.equal(r.status, 202);
    assert.match(r.json.id, /^\d+$/);
    assert.equal(r.json.frames, 60);
    const s = await waitJob(r.json.id);
    assert.equal(s.state, 'done', s.error);
    assert.equal(s.progress, 1);
    const j = await get(`/api/jobs/${r.json.id}/result.json`);
    assert.equal(j.status, 200);
    assert.equal(j.json.final, true);
    assert.equal(j.json.frame_count, 60);
    assert.equal(j.json.frames.length, 60);
    assert.equal(j.json.matches.length, 60);
    assert.equal(j.json.feet.joints.length, 4);
    assert.equal(j.json.feet.frames.length, 60, 'the output\'s planted feet, one row per output frame');
    assert.ok(j.json.feet.frames.some((r) => r.some((c) => c === 1)));
    assert.ok(j.json.suggestions.length >= 1 && j.json.suggestions.length <= 3);
    for (const g of j.json.suggestions) assert.ok(g.output_frame >= 0 && g.output_frame < 60 && g.original_frame >= 0 && g.original_frame < 687 && g.entropy > 0);
    assert.ok(Number.isFinite(j.json.quality.structure));
    const b = await get(`/api/jobs/${r.json.id}/result.bvh`);
    assert.equal(b.status, 200);
    assert.match(b.headers.get('content-disposition'), /attachment; filename="mamm_job\d+\.bvh"/);
    assert.ok(b.text.startsWith('HIERARCHY\nROOT Hips'));
    assert.match(b.text, /MOTION\nFrames: 60\nFrame Time: 0\.0333333333/);
    const glb = await fetch(url(`/api/jobs/${r.json.id}/result.glb`), { headers: srv.auth });
    assert.equal(glb.status, 200);
    assert.equal(glb.headers.get('content-type'), 'model/gltf-binary');
    assert.match(glb.headers.get('content-disposition'), /attachment; filename="mamm_job\d+\.glb"/);
    const bytes = Buffer.from(await glb.arrayBuffer());
    assert.equal(bytes.toString('latin1', 0, 4), 'glTF');
    assert.equal(bytes.readUInt32LE(4), 2, 'glTF version 2');
    assert.equal(bytes.readUInt32LE(8), bytes.length, 'the header gives the file length');
    const gltf = await get(`/api/jobs/${r.json.id}/result.gltf`);
    assert.equal(gltf.status, 200);
    assert.equal(gltf.headers.get('content-type'), 'model/gltf+json');
    assert.equal(gltf.json.asset.version, '2.0');
    assert.equal(gltf.json.animations.length, 1);
  });
  test('a sketch with a hard keyframe: the keyed output frame has the original pose', async () => {
    const points = Array.from({ length: 90 }, (_, i) => [200 + 100 * Math.cos(i / 10), 200 + 100 * Math.sin(i / 10), i / 30]);
    const r = await post('/api/align', { control: { type: 'sketch', points }, options: { stages: 2, rounds: 2 },
      keyframes: { hard: [{ time: 1.5, frame: 300 }], soft: [{ point: [150, 150], frame: 100 }], negative: [{ first: 500, last: 600 }] } });
    assert.equal(r.status, 202, r.text);
    assert.equal((await waitJob(r.json.id)).state, 'done');
    const out = (await get(`/api/jobs/${r.json.id}/result.json`)).json.frames[45];
    const orig = (await get('/api/motion')).json.frames[300];
    // The same pose up to a turn about up and a shift (the output's heading is its own): every
    // joint at the same distance from the root.
    const dist = (p, i) => Math.hypot(p[i] - p[0], p[i + 1] - p[1], p[i + 2] - p[2]);
    for (let i = 0; i < out.length; i += 3) assert.ok(Math.abs(dist(out, i) - dist(orig, i)) < 1e-3, `joint ${i / 3}`);
    const sugg = (await get(`/api/jobs/${r.json.id}/result.json`)).json.suggestions;
    assert.ok(sugg.every((g) => Array.isArray(g.point) && g.point.length === 2), 'sketch suggestions carry a canvas point');
  });
  test('labels, a loop, a stretched control', async () => {
    const labels = [...Array(30).fill('walk'), ...Array(30).fill('jump'), ...Array(30).fill('walk')];
    const r = await post('/api/align', { control: { type: 'labels', labels }, options: { stages: 1, rounds: 2, loop: true, seconds: 4 } });
    assert.equal(r.status, 202, r.text);
    assert.equal(r.json.frames, 120);
    assert.equal((await waitJob(r.json.id)).state, 'done');
    assert.equal((await get(`/api/jobs/${r.json.id}/result.json`)).json.frame_count, 120);
  });
  test('refine: a preview first, then the full schedule', async () => {
    const r = await post('/api/align', { control: { type: 'wave', values: sine(150, 40) }, options: { refine: true, stages: 3, rounds: 4 } });
    assert.equal(r.status, 202);
    const s = await waitJob(r.json.id);
    assert.equal(s.state, 'done');
    assert.equal(s.preview_ready, true);
    const j = await get(`/api/jobs/${r.json.id}/result.json`);
    assert.equal(j.json.final, true);
    assert.equal(j.json.frame_count, 150);
  });
  test('warm: an edit continues from the previous result when the shapes fit', async () => {
    const curve = (bump) => Array.from({ length: 150 }, (_, i) => {
      const t = i / 30, a = (2 * Math.PI * t) / 2.5;
      return [300 + 100 * Math.cos(a), 200 + 100 * Math.sin(a) + (i >= 60 && i < 80 ? bump * Math.sin((Math.PI * (i - 60)) / 20) : 0), t];
    });
    const align = async (bump, options) => {
      const r = await post('/api/align', { control: { type: 'sketch', points: curve(bump) }, options: { stages: 2, rounds: 3, ...options } });
      assert.equal(r.status, 202, r.text);
      const s = await waitJob(r.json.id);
      assert.equal(s.state, 'done', s.error);
      return (await get(`/api/jobs/${r.json.id}/result.json`)).json;
    };
    const first = await align(0, {});
    assert.equal(first.warm_started, false);
    assert.equal(first.stages, 2);
    const edited = await align(25, { warm: true });
    assert.equal(edited.warm_started, true);
    assert.equal(edited.stages, 1);  // only the final stage runs
    assert.equal(edited.frame_count, 150);
    assert.ok(edited.quality.structure > 0.5, `structure ${edited.quality.structure}`);
    let moved = 0;  // the edit changed the output
    for (let f = 0; f < 150; ++f) moved = Math.max(moved, Math.abs(edited.frames[f][1] - first.frames[f][1]));
    assert.ok(moved > 1e-3, `largest change ${moved}`);
    // A loop changes the plan's shape: the full schedule runs instead.
    const looped = await align(25, { warm: true, loop: true });
    assert.equal(looped.warm_started, false);
    assert.equal(looped.stages, 2);
    // Without warm (the default) a request never depends on the ones before it.
    const cold = await align(25, {});
    assert.equal(cold.warm_started, false);
    const bad = await post('/api/align', { control: { type: 'sketch', points: curve(0) }, options: { warm: 'yes' } });
    assert.equal(bad.status, 400);
    assert.equal(bad.json.error, 'options.warm: expected true or false, got "yes"');
  });
  test('a new request cancels the running job; a result not ready is a 409', async () => {
    // The exact schedule (about 10 s here): still running when the next request comes. The fast
    // one (0.25 s since its small stages use both threads) could finish first.
    const slow = await post('/api/align', { control: { type: 'wave', values: sine(300, 45) }, options: { schedule: 'exact' } });
    assert.equal(slow.status, 202);
    await waitJob(slow.json.id, { until: ['running'] });
    const early = await get(`/api/jobs/${slow.json.id}/result.json`);
    assert.equal(early.status, 409);
    assert.match(early.json.error, /has no result \(state running\)/);
    const t0 = Date.now();
    const next = await post('/api/align', quick());
    const s = await waitJob(slow.json.id);
    assert.equal(s.state, 'cancelled');
    assert.equal(s.error, `replaced by job ${next.json.id}`);
    assert.ok(Date.now() - t0 < 5000, `cancelled within ${Date.now() - t0} ms`);
    assert.equal((await get(`/api/jobs/${slow.json.id}/result.bvh`)).status, 409);
    assert.equal((await waitJob(next.json.id)).state, 'done');
  });
  test('a bounded number of finished jobs is kept', async () => {
    const first = await post('/api/align', quick());
    const ids = [first.json.id];
    for (let i = 0; i < 18; ++i) ids.push((await post('/api/align', quick())).json.id);
    await waitJob(ids[ids.length - 1]);
    assert.equal((await get(`/api/jobs/${ids[0]}`)).status, 404, 'the oldest job is forgotten');
    assert.equal((await get(`/api/jobs/${ids[ids.length - 1]}`)).json.state, 'done');
    const states = await Promise.all(ids.slice(-10, -1).map(async (id) => (await get(`/api/jobs/${id}`)).json.state));
    assert.ok(states.every((x) => x === 'cancelled' || x === 'done'), states.join(','));
  });
});

describe('access: Host, Origin, token and content types', () => {
  const own = () => ({ Host: `127.0.0.1:${srv.port}`, ...srv.auth });
  test('a foreign Host is refused (403), on the API and the page alike', async () => {
    for (const p of ['/api/defaults', '/api/motion', '/']) {
      const r = await raw('GET', p, { ...own(), Host: `attacker.test:${srv.port}` });
      assert.equal(r.status, 403, p);
      assert.match(r.json.error, /^Host 'attacker\.test:\d+' is not this studio's address \(127\.0\.0\.1:\d+, localhost:\d+ or \[::1\]:\d+\)/);
    }
    for (const host of [`localhost:${srv.port}`, `[::1]:${srv.port}`, `LOCALHOST:${srv.port}`]) {
      assert.equal((await raw('GET', '/api/defaults', { ...own(), Host: host })).status, 200, host);
    }
    assert.equal((await raw('GET', '/api/defaults', { ...own(), Host: `127.0.0.1:${srv.port + 1}` })).status, 403, 'another port');
  });
  test('the cross-site "simple" request of the issue changes nothing', async () => {
    const before = (await get('/api/motion')).json.name;
    const bvh = fs.readFileSync(SAMPLE, 'utf8').replace(/Hips/g, 'Hacked');
    for (const headers of [{ Host: 'attacker.test', Origin: 'http://attacker.test' }, { Host: `127.0.0.1:${srv.port}`, Origin: 'http://attacker.test' }]) {
      const r = await raw('POST', '/api/motion?name=evil.bvh', { ...headers, 'Content-Type': 'text/plain' }, bvh);
      assert.equal(r.status, 403, JSON.stringify(headers));
    }
    assert.equal((await get('/api/motion')).json.name, before);
  });
  test('a foreign Origin gets 403 on a POST and on the API; the own origin passes', async () => {
    const body = JSON.stringify(quick());
    const foreign = await raw('POST', '/api/align', { ...own(), Origin: 'http://attacker.test', 'Content-Type': 'application/json' }, body);
    assert.equal(foreign.status, 403);
    assert.match(foreign.json.error, /^Origin 'http:\/\/attacker\.test' is not this studio's page/);
    assert.equal((await raw('GET', '/api/motion', { ...own(), Origin: 'http://attacker.test' })).status, 403);
    assert.equal((await raw('POST', '/api/align', { ...own(), Origin: 'null', 'Content-Type': 'application/json' }, body)).status, 403);
    const mine = await raw('POST', '/api/align', { ...own(), Origin: `http://localhost:${srv.port}`, 'Content-Type': 'application/json' }, body);
    assert.equal(mine.status, 202, mine.text);
    await waitJob(mine.json.id);
  });
  test('no token: 401 on every API route; static files load without it', async () => {
    const host = { Host: `127.0.0.1:${srv.port}` };
    const routes = [['GET', '/api/defaults'], ['GET', '/api/motion'], ['GET', '/api/jobs/1'], ['DELETE', '/api/jobs/1'],
      ['POST', '/api/align'], ['POST', '/api/motion'], ['POST', '/api/workspaces'], ['GET', '/api/nothing']];
    for (const [method, p] of routes) {
      const r = await raw(method, p, { ...host, 'Content-Type': 'application/json' }, method === 'POST' ? '{}' : null);
      assert.equal(r.status, 401, `${method} ${p}`);
      assert.match(r.json.error, /^missing token: open the address mamm-studio printed when it started \(http:\/\/127\.0\.0\.1:\d+\/\?token=\.\.\.\)/);
    }
    const wrong = await raw('GET', '/api/defaults', { ...host, Authorization: 'Bearer 0123' });
    assert.equal(wrong.status, 401);
    assert.match(wrong.json.error, /^wrong token/);
    assert.equal((await raw('GET', '/api/defaults', { ...host, Cookie: `mamm-token-${srv.port}=nope` })).status, 401);
    assert.equal((await raw('GET', '/api/defaults', { ...host, Cookie: `mamm-token-${srv.port + 1}=${srv.token}` })).status, 401, 'another port\'s cookie');
    for (const p of ['/', '/main.js', '/style.css']) assert.equal((await raw('GET', p, host)).status, 200, p);
    assert.match(srv.token, /^[0-9a-f]{32}$/, 'a 128-bit token by default');
  });
  test('the printed address sets the token cookie and shows the page without the token', async () => {
    const r = await raw('GET', `/?token=${srv.token}&stages=2&refine=0`, { Host: `127.0.0.1:${srv.port}` });
    assert.equal(r.status, 303);
    assert.equal(r.headers.location, '/?stages=2&refine=0');
    const cookie = r.headers['set-cookie'][0];
    assert.equal(cookie, `mamm-token-${srv.port}=${srv.token}; Path=/; HttpOnly; SameSite=Strict`);
    const ok = await raw('GET', '/api/defaults', { Host: `127.0.0.1:${srv.port}`, Cookie: `other=1; ${cookie.split(';')[0]}` });
    assert.equal(ok.status, 200);
    const bad = await raw('GET', '/?token=wrong', { Host: `127.0.0.1:${srv.port}` });
    assert.equal(bad.status, 401);
    assert.match(bad.json.error, /^wrong token in the address/);
  });
  test('content types: JSON endpoints take application/json, the upload its own types (415 otherwise)', async () => {
    const bvh = fs.readFileSync(SAMPLE, 'utf8');
    const cases = [
      ['/api/align', 'text/plain', JSON.stringify(quick()), /^Content-Type 'text\/plain' is not accepted by POST \/api\/align: send application\/json$/],
      ['/api/align', '', JSON.stringify(quick()), /^Content-Type 'none' is not accepted/],
      ['/api/motion', 'application/json', bvh, /^Content-Type 'application\/json' is not accepted by POST \/api\/motion: send application\/octet-stream or application\/x-bvh$/],
      ['/api/motion', 'text/plain', bvh, /not accepted by POST \/api\/motion/],
      ['/api/workspaces', 'text/plain', '{}', /send application\/json/],
      ['/api/motion', 'multipart/form-data; boundary=x', '--x\r\nContent-Disposition: form-data; name="f"\r\n\r\n1\r\n--x--\r\n', /multipart\/form-data' is not accepted/],
    ];
    for (const [p, type, body, message] of cases) {
      const r = await raw('POST', p, { ...own(), ...(type ? { 'Content-Type': type } : {}) }, body);
      assert.equal(r.status, 415, `${p} ${type}: ${r.text}`);
      assert.match(r.json.error, message);
    }
    const upload = await raw('POST', '/api/motion?name=x.bvh', { ...own(), 'Content-Type': 'application/x-bvh' }, bvh);
    assert.equal(upload.status, 200, upload.text);
    assert.equal((await raw('POST', '/api/align', { ...own(), 'Content-Type': 'application/json; charset=utf-8' }, JSON.stringify(quick()))).status, 202);
  });
  test('a 9 KB form body is refused for its type, not its size; 8 MiB + 1 is refused for its size; the connection stays usable', async () => {
    const agent = new http.Agent({ keepAlive: true, maxSockets: 1 });
    const send = (method, p, headers, body) => new Promise((resolve, reject) => {
      const req = http.request({ host: '127.0.0.1', port: srv.port, path: p, method, headers, agent }, (res) => {
        let text = '';
        res.on('data', (d) => { text += d; });
        res.on('end', () => resolve({ status: res.statusCode, json: JSON.parse(text), headers: res.headers }));
      });
      req.on('error', reject);
      if (body) req.write(body);
      req.end();
    });
    const form = await send('POST', '/api/align', { ...own(), 'Content-Type': 'application/x-www-form-urlencoded' }, 'a=' + 'b'.repeat(9 * 1024));
    assert.equal(form.status, 415);
    assert.match(form.json.error, /application\/x-www-form-urlencoded' is not accepted by POST \/api\/align/);
    const next = await send('GET', '/api/defaults', own());
    assert.equal(next.status, 200, 'the next request on the same connection');
    const big = await send('POST', '/api/motion', { ...own(), 'Content-Type': 'application/octet-stream' }, Buffer.alloc(8 * 1024 * 1024 + 1, 'x'));
    assert.equal(big.status, 413);
    assert.match(big.json.error, /larger than the 8388608-byte limit/);
    const formBig = await send('POST', '/api/align', { ...own(), 'Content-Type': 'application/x-www-form-urlencoded' }, Buffer.alloc(8 * 1024 * 1024 + 1, 'x'));
    assert.equal(formBig.status, 413, JSON.stringify(formBig.json));
    agent.destroy();
  });
  test('--token chooses the token; a bad one is refused', () => {
    const r = spawnSync(BIN, ['--port', '0', '--token', 'a b'], { encoding: 'utf8' });
    assert.equal(r.status, 2);
    assert.match(r.stderr, /option '--token' expects 1 to 256 letters, digits or -\._~/);
  });
});

describe('workspaces: one per page', () => {
  const newWorkspace = async () => {
    const r = await post('/api/workspaces', {});
    assert.equal(r.status, 201, r.text);
    assert.match(r.json.workspace, /^w[0-9a-f]{6}-\d+$/);
    return r.json.workspace;
  };
  test('two workspaces upload different clips and each gets its own result', async () => {
    const text = fs.readFileSync(SAMPLE, 'utf8');
    const lines = text.split('\n');
    const start = lines.findIndex((l) => l.startsWith('Frame Time'));
    const cut = [...lines.slice(0, start - 1), 'Frames: 120', lines[start], ...lines.slice(start + 1 + 300, start + 1 + 420)].join('\n') + '\n';
    const [a, b] = [await newWorkspace(), await newWorkspace()];
    assert.notEqual(a, b);
    const defaultName = (await get('/api/motion')).json.name;
    const up = await post('/api/motion?name=cut.bvh', cut, 'application/octet-stream', { 'X-Mamm-Workspace': b });
    assert.equal(up.status, 200, up.text);
    assert.equal((await get('/api/motion', { 'X-Mamm-Workspace': a })).json.frame_count, 687);
    assert.equal((await get('/api/motion', { 'X-Mamm-Workspace': b })).json.name, 'cut.bvh');
    assert.equal((await get('/api/motion')).json.name, defaultName, 'the default workspace is untouched');
    const ja = await post('/api/align', quick(), 'application/json', { 'X-Mamm-Workspace': a });
    const jb = await post('/api/align', quick(), 'application/json', { 'X-Mamm-Workspace': b });
    assert.equal(ja.status, 202);
    assert.equal(jb.status, 202);
    const wait = async (id, ws) => {
      for (const t0 = Date.now(); Date.now() - t0 < 60000; await sleep(50)) {
        const s = await get(`/api/jobs/${id}`, { 'X-Mamm-Workspace': ws });
        assert.equal(s.status, 200, s.text);
        if (!['queued', 'running'].includes(s.json.state)) return s.json;
      }
      throw new Error(`job ${id} did not finish`);
    };
    // one request does not replace the other's job: both finish
    assert.equal((await wait(ja.json.id, a)).state, 'done');
    assert.equal((await wait(jb.json.id, b)).state, 'done');
    const ra = (await get(`/api/jobs/${ja.json.id}/result.json`, { 'X-Mamm-Workspace': a })).json;
    const rb = (await get(`/api/jobs/${jb.json.id}/result.json`, { 'X-Mamm-Workspace': b })).json;
    assert.ok(ra.matches.some((f) => f >= 120), 'a draws from the whole sample');
    assert.ok(rb.matches.every((f) => f < 120), 'b draws from its 120-frame clip only');
    const dl = await get(`/api/jobs/${jb.json.id}/result.bvh?workspace=${b}`);
    assert.equal(dl.status, 200, 'a download link names its workspace in the query');
    assert.equal((await get(`/api/jobs/${jb.json.id}`, { 'X-Mamm-Workspace': a })).status, 404, 'a job of another workspace');
    const unknown = await get('/api/motion', { 'X-Mamm-Workspace': 'w000000-99' });
    assert.equal(unknown.status, 410);
    assert.match(unknown.json.error, /^no workspace w000000-99 \(reload the page/);
  });
  test('workspaces expire when idle and are bounded in number; the tab is told why', async () => {
    const small = await startServer(BIN, ['--web', WEB, '--motion', SAMPLE, '--max-workspaces', '2', '--workspace-idle', '2']);
    try {
      const call = (method, p, ws, body = null) => raw(method, p, { Host: `127.0.0.1:${small.port}`, ...small.auth, 'Content-Type': 'application/json', ...(ws ? { 'X-Mamm-Workspace': ws } : {}) }, body, small.port);
      const ids = [];
      for (let i = 0; i < 3; ++i) ids.push((await call('POST', '/api/workspaces', null, '{}')).json.workspace);
      const first = await call('GET', '/api/motion', ids[0]);
      assert.equal(first.status, 410);
      assert.match(first.json.error, new RegExp(`^workspace ${ids[0]} has expired: the studio keeps at most 2 workspaces \\(one per open page\\) and this was the least recently used; reload the page`));
      assert.equal((await call('GET', '/api/motion', ids[2])).status, 200);
      const d = await call('GET', '/api/defaults', null);
      assert.deepEqual(d.json.workspaces, { max: 2, idle_seconds: 2, max_bytes: 2 * 1024 * 1024 * 1024 });
      await sleep(2600);
      const idle = await call('GET', '/api/motion', ids[1]);
      assert.equal(idle.status, 410);
      assert.match(idle.json.error, /has expired: unused for more than 2 s; reload the page/);
      assert.equal((await call('GET', '/api/motion', null)).status, 200, 'the default workspace never expires');
    } finally {
      const r = await small.stop();
      assert.equal(r.code, 0, small.stderr);
    }
  });
});

describe('DELETE /api/jobs/{id}', () => {
  test('cancels a running job; a finished one stays as it is; an unknown one is 404', async () => {
    const slow = await post('/api/align', { control: { type: 'wave', values: sine(300, 45) } });
    assert.equal(slow.status, 202);
    await waitJob(slow.json.id, { until: ['running'] });
    const r = await raw('DELETE', `/api/jobs/${slow.json.id}`, { Host: `127.0.0.1:${srv.port}`, ...srv.auth });
    assert.equal(r.status, 200, r.text);
    const s = await waitJob(slow.json.id);
    assert.equal(s.state, 'cancelled');
    assert.equal(s.error, 'cancelled by the client');
    const done = await post('/api/align', quick());
    assert.equal((await waitJob(done.json.id)).state, 'done');
    const again = await raw('DELETE', `/api/jobs/${done.json.id}`, { Host: `127.0.0.1:${srv.port}`, ...srv.auth });
    assert.equal(again.status, 200);
    assert.equal(again.json.state, 'done');
    const unknown = await raw('DELETE', '/api/jobs/987654', { Host: `127.0.0.1:${srv.port}`, ...srv.auth });
    assert.equal(unknown.status, 404);
    assert.match(unknown.json.error, /^no job 987654 in this workspace/);
  });
});

describe('a burst of concurrent requests', () => {
  test('20 parallel GET /api/motion and 5 parallel align posts, every answer correct', async () => {
    const expected = (await get('/api/motion')).text;
    const gets = Array.from({ length: 20 }, () => get('/api/motion'));
    const posts = Array.from({ length: 5 }, (_, i) => post('/api/align', { control: { type: 'wave', values: sine(60 + i, 20 + i) }, options: { stages: 1, rounds: 2 } }));
    const [g, p] = await Promise.all([Promise.all(gets), Promise.all(posts)]);
    for (const r of g) {
      assert.equal(r.status, 200);
      assert.equal(r.text, expected);
    }
    const ids = p.map((r) => { assert.equal(r.status, 202, r.text); return r.json.id; });
    assert.equal(new Set(ids).size, 5, 'distinct ids');
    const finals = await Promise.all(ids.map((id) => waitJob(id)));
    for (const s of finals) assert.ok(s.state === 'done' || s.state === 'cancelled', `${s.id}: ${s.state} ${s.error || ''}`);
    const newest = ids.map(Number).reduce((a, b) => Math.max(a, b)).toString();
    assert.equal(finals.find((s) => s.id === newest).state, 'done', 'the newest request wins');
    // every finished job's result matches its own request's length
    for (let i = 0; i < 5; ++i) {
      if (finals[i].state !== 'done') continue;
      const j = await get(`/api/jobs/${ids[i]}/result.json`);
      assert.equal(j.json.frame_count, 60 + i);
    }
  });
});

// One pipeline behind every front end: the studio's result for a sketch is the CLI's, byte for
// byte, for the same drawing, keyframes and options.
describe('the studio and the CLI give the same output', () => {
  test('a sketch with canvas, hard and negative keyframes', { skip: !process.env.MAMM_CLI }, async () => {
    const points = Array.from({ length: 120 }, (_, i) => [300 + 120 * Math.cos(i / 9), 200 + 90 * Math.sin(i / 6), i / 30]);
    const keyframes = {
      soft: [{ control: [420, 200], original_frame: 100 }],
      hard: [{ output_frame: 60, original_frame: 300 }],
      negative: [{ original_frames: [500, 560] }],
    };
    const options = { stages: 2, rounds: 3, alpha: 0.7, loop: true };
    const r = await post('/api/align', { control: { type: 'sketch', points }, options, keyframes });
    assert.equal(r.status, 202, r.text);
    assert.equal((await waitJob(r.json.id)).state, 'done');
    const studio = (await get(`/api/jobs/${r.json.id}/result.bvh`)).text;

    const dir = fs.mkdtempSync(path.join(process.env.TMPDIR || '/tmp', 'mamm-parity-'));
    fs.writeFileSync(path.join(dir, 'sketch.json'), JSON.stringify({ points }));
    fs.writeFileSync(path.join(dir, 'keys.json'), JSON.stringify(keyframes));
    const out = path.join(dir, 'cli.bvh');
    const cli = spawnSync(process.env.MAMM_CLI, ['align', '--motion', SAMPLE, '--control', path.join(dir, 'sketch.json'),
      '--keyframes', path.join(dir, 'keys.json'), '--out', out, '--stages', '2', '--rounds', '3', '--alpha', '0.7', '--loop'],
    { encoding: 'utf8' });
    assert.equal(cli.status, 0, cli.stderr);
    assert.equal(studio, fs.readFileSync(out, 'utf8'));
    // glTF too: the studio's download is the CLI's --out X.glb, byte for byte
    const glb = Buffer.from(await (await fetch(url(`/api/jobs/${r.json.id}/result.glb`), { headers: srv.auth })).arrayBuffer());
    const cliGlb = spawnSync(process.env.MAMM_CLI, ['align', '--motion', SAMPLE, '--control', path.join(dir, 'sketch.json'),
      '--keyframes', path.join(dir, 'keys.json'), '--out', path.join(dir, 'cli.glb'), '--stages', '2', '--rounds', '3', '--alpha', '0.7', '--loop'],
    { encoding: 'utf8' });
    assert.equal(cliGlb.status, 0, cliGlb.stderr);
    assert.ok(glb.equals(fs.readFileSync(path.join(dir, 'cli.glb'))), 'the same .glb bytes');
    fs.rmSync(dir, { recursive: true, force: true });
  });
});
