// The studio's live stream on loopback (docs/studio.md, "Live stream"): the real mamm-studio on a
// free port; a sketch's samples go in by POST /api/live/{id}/samples, the final output frames come
// back as server-sent events on GET /api/live/{id}/events. Checks: count and order of the frames,
// frames that never change (the same samples in other chunks give the same frames), each frame
// released within the lookahead, bad samples refused by name with the stream going on, a page
// that disconnects mid-stream, the idle close, one stream per workspace and the studio's cap,
// access (Origin, Host, token), and a clean stop with an events channel open.
//
//   MAMM_STUDIO=build/.../mamm-studio MAMM_WEB=web MAMM_DATA=data node --test tests/studio/live.test.mjs
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import path from 'node:path';
import { startServer } from './server_process.mjs';

const BIN = process.env.MAMM_STUDIO;
const WEB = process.env.MAMM_WEB || 'web';
const DATA = process.env.MAMM_DATA || 'data';
const SAMPLE = path.join(DATA, 'cmu_01_01_30fps.bvh');
assert.ok(BIN, 'set MAMM_STUDIO to the mamm-studio binary');
const IDLE_S = 2;  // the server's --live-idle for this test

let srv;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// One HTTP request with any headers; resolves {status, json, text}.
function request(method, p, { headers = {}, body = null, auth = true } = {}) {
  return new Promise((resolve, reject) => {
    const h = { ...(auth ? srv.auth : {}), ...headers };
    if (body !== null) h['Content-Type'] = h['Content-Type'] || 'application/json';
    const req = http.request({ host: '127.0.0.1', port: srv.port, path: p, method, headers: h }, (res) => {
      let text = '';
      res.setEncoding('utf8');
      res.on('data', (d) => { text += d; });
      res.on('end', () => {
        let json = null;
        try { json = JSON.parse(text); } catch { /* not JSON */ }
        resolve({ status: res.statusCode, json, text, headers: res.headers });
      });
    });
    req.on('error', reject);
    if (body !== null) req.write(typeof body === 'string' ? body : JSON.stringify(body));
    req.end();
  });
}

async function workspace() {
  const r = await request('POST', '/api/workspaces');
  assert.equal(r.status, 201, r.text);
  return r.json.workspace;
}

// Opens the events channel: events arrive in `events` ({name, data, at: ms}); `done` resolves
// when the response ends; `destroy()` drops the connection as a closed tab would.
function events(id, ws, headers = {}) {
  const out = { events: [], status: null };
  out.opened = new Promise((resolveOpen, rejectOpen) => {
    out.done = new Promise((resolveDone) => {
      const req = http.request({ host: '127.0.0.1', port: srv.port, path: `/api/live/${id}/events`, method: 'GET', headers: { ...srv.auth, 'X-Mamm-Workspace': ws, ...headers } }, (res) => {
        out.status = res.statusCode;
        out.type = res.headers['content-type'];
        resolveOpen(res.statusCode);
        let buf = '';
        res.setEncoding('utf8');
        res.on('data', (d) => {
          buf += d;
          let cut;
          while ((cut = buf.indexOf('\n\n')) >= 0) {
            const block = buf.slice(0, cut);
            buf = buf.slice(cut + 2);
            const name = (/^event: (.*)$/m.exec(block) || [])[1];
            const data = (/^data: (.*)$/m.exec(block) || [])[1];
            if (name) out.events.push({ name, data: JSON.parse(data), at: performance.now() });
            else out.body = (out.body || '') + block;
          }
        });
        res.on('end', () => resolveDone());
        res.on('close', () => resolveDone());
        res.on('error', () => resolveDone());
      });
      req.on('error', (e) => { rejectOpen(e); resolveDone(); });
      req.end();
      out.destroy = () => req.destroy();
    });
  });
  return out;
}

// A figure eight drawn for `seconds` at 60 samples a second: [x, y, t] canvas points.
function figureEight(seconds = 6, t0 = 12.5) {
  const n = Math.round(seconds * 60);
  return Array.from({ length: n + 1 }, (_, i) => {
    const a = (2 * Math.PI * i) / (n / 2);
    return [Math.round((300 + 150 * Math.sin(a)) * 1000) / 1000, Math.round((200 + 100 * Math.sin(2 * a)) * 1000) / 1000, t0 + i / 60];
  });
}

async function openStream(ws, body = {}) {
  const r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body });
  assert.equal(r.status, 201, r.text);
  return r.json;
}

const push = (id, ws, points, end = false) => request('POST', `/api/live/${id}/samples`, { headers: { 'X-Mamm-Workspace': ws }, body: { points, end } });

// Streams `points` in chunks of `chunk` and returns the events and the answers.
async function streamAll(points, chunk, body = {}) {
  const ws = await workspace();
  const s = await openStream(ws, body);
  const ev = events(s.stream, ws);
  assert.equal(await ev.opened, 200);
  const answers = [];
  for (let i = 0; i < points.length; i += chunk) {
    const last = i + chunk >= points.length;
    const r = await push(s.stream, ws, points.slice(i, i + chunk), last);
    assert.equal(r.status, 200, r.text);
    answers.push({ ...r.json, at: performance.now(), upTo: Math.min(i + chunk, points.length) });
  }
  await ev.done;
  return { s, ws, ev, answers };
}

before(async () => { srv = await startServer(BIN, ['--web', WEB, '--motion', SAMPLE, '--live-idle', String(IDLE_S)]); });
after(async () => {
  if (!srv) return;
  const r = await srv.stop();
  assert.equal(r.code, 0, `exit ${r.code} signal ${r.signal}\n${srv.stderr}`);
});

describe('live stream', () => {
  const points = figureEight(6);
  const expected = Math.floor((points.at(-1)[2] - points[0][2]) * 30 + 1e-9) + 1;  // frames at 30 fps
  let a;

  test('streams a sketch: every output frame once, in order, each within the lookahead', async () => {
    a = await streamAll(points, 4);
    assert.equal(a.s.lookahead_frames, 15);
    assert.equal(a.s.lookahead_seconds, 0.5);
    assert.equal(a.ev.type, 'text/event-stream');
    const names = a.ev.events.map((e) => e.name);
    assert.equal(names[0], 'start');
    assert.equal(names.at(-1), 'end');
    const frames = a.ev.events.filter((e) => e.name === 'frame').map((e) => e.data);
    assert.equal(frames.length, expected, 'one frame per control frame at 30 fps');
    assert.deepEqual(frames.map((f) => f.frame), [...Array(expected).keys()], 'frames in order, none twice');
    assert.equal(a.ev.events.at(-1).data.frames, expected);
    // 31 joints and their end sites, 3 coordinates each, as GET /api/motion's frames
    const m = (await request('GET', '/api/motion')).json;
    for (const f of frames) assert.equal(f.positions.length, m.frames[0].length);
    // Finality: frame k is final once control frame k + lookahead has come (k + 16 frames
    // received; steps every hop = 5 frames); `received` is counted after the whole batch, which
    // adds up to one frame here (4 samples at 60 Hz are 2 frames at 30). Frames that finish()
    // released at the end are not counted.
    const received = a.answers.at(-2).received;
    for (const f of frames) {
      if (f.frame < received - 15) assert.ok(f.received <= f.frame + 15 + 2, `frame ${f.frame} released at ${f.received} control frames`);
    }
    // Most frames left while the pen was still drawing (before the end request).
    const beforeEnd = frames.filter((f) => f.received < expected).length;
    assert.ok(beforeEnd >= expected - 20, `${beforeEnd} of ${expected} frames before the end`);
    // The character moves: the root travels between the first and the last frame.
    const r0 = frames[0].positions, r1 = frames.at(-1).positions;
    assert.ok(Math.hypot(r1[0] - r0[0], r1[2] - r0[2]) > 1, 'the root moves');
  });

  test('frames never change: the same samples in other chunks give the same frames', async () => {
    const b = await streamAll(points, 37);
    const fa = a.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    const fb = b.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    assert.equal(fb.length, fa.length);
    assert.deepEqual(fb, fa);
  });

  test("the page's hard keys and negative ranges hold in the stream", async () => {
    const m = (await request('GET', '/api/motion')).json;
    // A pose up to heading and position: each joint's distance from the root.
    const shape = (p) => {
      const out = [];
      for (let j = 0; j < p.length; j += 3) out.push(Math.hypot(p[j] - p[0], p[j + 1] - p[1], p[j + 2] - p[2]));
      return out;
    };
    const gap = (p, q) => Math.max(...shape(p).map((v, i) => Math.abs(v - shape(q)[i])));
    const free = a.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    // A hard key at 2 s of the stream (control frame 60) on the original's frame 300: output
    // frame 60 is that pose; without the key it is not.
    // (The lock moves the legs of a keyed frame like any other: off here, so the pose is exact.)
    const keyed = await streamAll(points, 16, { foot_lock: false, speed_limit: 0, keyframes: { hard: [{ time: 2, frame: 300 }] } });
    assert.equal(keyed.s.hard_keys, 1);
    assert.equal(keyed.ev.events[0].data.hard_keys, 1);
    const fk = keyed.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    assert.equal(fk.length, free.length);
    const tol = 1e-3 * m.extent;
    assert.ok(gap(fk[60], m.frames[300]) < tol, `keyed frame off the key's pose by ${gap(fk[60], m.frames[300])}`);
    assert.ok(gap(free[60], m.frames[300]) > 10 * tol, 'the unkeyed stream is already at the pose');
    // A negative range over the original's frames 0..449 (two thirds of it): the output's
    // stretches of 11 frames (a patch) are much more often nearest a stretch of the original after
    // it than without the range (nearest: the least sum of squared differences of the poses;
    // blends of patches are no original stretch, so not all are: measured 0.53 against 0.12).
    const neg = await streamAll(points, 16, { keyframes: { negative: [{ first: 0, last: 449 }] } });
    assert.equal(neg.s.negative_ranges, 1);
    const fn = neg.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    const orig = m.frames.map(shape);
    const nearest = (out, k) => {
      let best = -1, bestCost = Infinity;
      for (let f = 5; f + 5 < orig.length; ++f) {
        let cost = 0;
        for (let t = -5; t <= 5 && cost < bestCost; ++t) {
          const o = out[k + t], q = orig[f + t];
          for (let i = 0; i < o.length; ++i) cost += (o[i] - q[i]) ** 2;
        }
        if (cost < bestCost) { bestCost = cost; best = f; }
      }
      return best;
    };
    const share = (frames) => {
      const out = frames.map(shape);
      let n = 0, allowed = 0;
      for (let k = 5; k + 5 < out.length; k += 2, ++n) if (nearest(out, k) >= 450) ++allowed;
      return allowed / n;
    };
    const masked = share(fn), unmasked = share(free);
    assert.ok(masked >= 0.4 && masked >= 2.5 * unmasked, `${masked} of the stretches nearest allowed ones, ${unmasked} without the range`);
    // A soft key at 2 s on the original's frame 300 draws the frames around it towards that pose
    // (the summed gap over frames 55..65: 0.77x the unkeyed one here), as the pen-up alignment's
    // soft keys do.
    const soft = await streamAll(points, 16, { keyframes: { soft: [{ time: 2, frame: 300 }] } });
    assert.equal(soft.ev.events[0].data.soft_keys, 1);
    const fs = soft.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    const around = (frames) => { let d = 0; for (let k = 55; k <= 65; ++k) d += gap(frames[k], m.frames[300]); return d; };
    assert.ok(around(fs) < 0.9 * around(free), `soft key: gap ${around(fs)} keyed, ${around(free)} without`);
    // Bad keys are refused by name before a stream opens.
    const ws = await workspace();
    let r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { keyframes: { negative: [{ first: 5, last: 99999 }] } } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^keyframes: negative keyframe 1: frames 5\.\.99999 are not a range within the original's frames 0\.\.\d+$/);
    r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { keyframes: { hard: [{ time: 2, frame: 300 }], negative: [{ first: 0, last: 449 }] } } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^keyframes: hard keyframe 1: original frame 300 is within half a patch/);
    r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { keyframes: { hard: [{ time: 'x', frame: 3 }] } } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^keyframes\.hard\[0\]\.time: /);
    r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { keyframes: { soft: [{ time: 1, frame: 3, weight: 0 }] } } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^keyframes\.soft\[0\]\.weight: /);
    r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { foot_lock: 'maybe' } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^foot_lock: /);
  });

  test('the live frames hold planted feet still, as mamm stream writes its lines', async () => {
    const m = (await request('GET', '/api/motion')).json;
    assert.equal(a.ev.events[0].data.foot_lock, true);
    const loose = await streamAll(points, 4, { foot_lock: false, speed_limit: 0 });
    assert.equal(loose.ev.events[0].data.foot_lock, false);
    assert.equal(loose.s.foot_lock, false);
    assert.equal(a.s.foot_lock, true);
    // Foot skate as ALGORITHM.md §7 has it, on the joints /api/motion names as feet: the mean
    // ground-plane speed of a foot joint over frame pairs with both heights within 3 % of the
    // extent above the floor.
    const up = 'xyz'.indexOf(m.up.at(-1)), sign = m.up.startsWith('-') ? -1 : 1;
    const skate = (frames) => {
      let sum = 0, n = 0;
      for (const j of m.feet.joints) {
        for (let f = 1; f < frames.length; ++f) {
          const p = frames[f - 1].slice(3 * j, 3 * j + 3), q = frames[f].slice(3 * j, 3 * j + 3);
          const band = (v) => sign * v[up] - m.floor <= 0.03 * m.extent;
          if (!band(p) || !band(q)) continue;
          let d2 = 0;
          for (let c = 0; c < 3; ++c) if (c !== up) d2 += (q[c] - p[c]) ** 2;
          sum += Math.sqrt(d2); ++n;
        }
      }
      return n ? sum / n : 0;
    };
    const frames = (run) => run.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    const original = skate(m.frames), locked = skate(frames(a)), unlocked = skate(frames(loose));
    console.log(`foot skate: locked ${locked / original}x the original's, unlocked ${unlocked / original}x`);
    assert.ok(locked < 0.6 * unlocked, `foot skate locked ${locked}, unlocked ${unlocked}`);
  });

  test('a bad sample is refused by name and the stream goes on', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    const ev = events(s.stream, ws);
    await ev.opened;
    assert.equal((await push(s.stream, ws, points.slice(0, 30))).status, 200);
    let r = await push(s.stream, ws, [points[30], [1, 2, points[29][2] - 1]]);
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^points\[1\]: time [0-9.]+ s goes back \(previous [0-9.]+ s\)$/);
    r = await push(s.stream, ws, [[1, 'x', 99]]);
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^points\[0\]\[1\]: expected a finite number, got "x"$/);
    r = await push(s.stream, ws, [[1, 2]]);
    assert.match(r.json.error, /^points\[0\]: expected \[x, y, t\]/);
    r = await request('POST', `/api/live/${s.stream}/samples`, { headers: { 'X-Mamm-Workspace': ws }, body: '{"points": [' });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^body: invalid JSON/);
    r = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: { latency: 9 } });
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^latency: expected seconds from 0\.1 to 2, got 9$/);
    // the refused batches left nothing behind: the rest streams as if they had not come
    r = await push(s.stream, ws, points.slice(30), true);
    assert.equal(r.status, 200, r.text);
    await ev.done;
    const frames = ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    const whole = a.ev.events.filter((e) => e.name === 'frame').map((e) => e.data.positions);
    assert.deepEqual(frames, whole);
  });

  test('a stream too short to align ends with a clear error', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    const ev = events(s.stream, ws);
    await ev.opened;
    const r = await push(s.stream, ws, points.slice(0, 5), true);
    assert.equal(r.status, 400);
    assert.match(r.json.error, /^stream: /);
    await ev.done;
    assert.equal(ev.events.at(-1).name, 'error');
  });

  test('a page that disconnects mid-stream: the stream closes, the server goes on', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    const ev = events(s.stream, ws);
    await ev.opened;
    assert.equal((await push(s.stream, ws, points.slice(0, 120))).status, 200);
    await sleep(100);
    assert.ok(ev.events.some((e) => e.name === 'frame'), 'frames before the disconnect');
    ev.destroy();
    // the server notices at its next write (a ping each second without frames)
    let r;
    const t0 = Date.now();
    for (;;) {
      r = await push(s.stream, ws, points.slice(120, 121));
      if (r.status !== 200 || Date.now() - t0 > 8000) break;
      await sleep(200);
    }
    assert.equal(r.status, 404, r.text);
    assert.match(r.json.error, /events channel disconnected/);
    // the studio still answers, and the same page opens a new stream
    assert.equal((await request('GET', '/api/defaults')).status, 200);
    const again = await streamAll(points.slice(0, 60), 10);
    assert.equal(again.ev.events.filter((e) => e.name === 'frame').length, 30);
  });

  test('a client that drops the samples request mid-body does not hang the stream', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    await new Promise((resolve) => {
      const req = http.request({ host: '127.0.0.1', port: srv.port, path: `/api/live/${s.stream}/samples`, method: 'POST', headers: { ...srv.auth, 'X-Mamm-Workspace': ws, 'Content-Type': 'application/json', 'Content-Length': '1000' } });
      req.on('error', () => resolve());
      req.write('{"points": [[1, 2, 3], ');
      setTimeout(() => { req.destroy(); resolve(); }, 100);
    });
    const r = await push(s.stream, ws, points.slice(0, 40), true);
    assert.equal(r.status, 200, r.text);
    assert.equal(r.json.emitted, 20);
  });

  test('a stream without samples is closed by the server', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    assert.equal(s.idle_seconds, IDLE_S);
    const ev = events(s.stream, ws);
    await ev.opened;
    assert.equal((await push(s.stream, ws, points.slice(0, 10))).status, 200);
    const t0 = Date.now();
    await ev.done;
    const waited = Date.now() - t0;
    assert.ok(waited >= IDLE_S * 1000 - 300 && waited < IDLE_S * 1000 + 3000, `closed after ${waited} ms`);
    assert.equal(ev.events.at(-1).name, 'error');
    assert.match(ev.events.at(-1).data.error, new RegExp(`no samples for ${IDLE_S} s`));
    const r = await push(s.stream, ws, points.slice(10, 20));
    assert.equal(r.status, 404);
    assert.match(r.json.error, /is gone \(closed: no samples for 2 s\)/);
  });

  test('one stream per workspace, one events channel per stream, at most 4 in the studio', async () => {
    const ws = await workspace();
    const first = await openStream(ws);
    const ev = events(first.stream, ws);
    assert.equal(await ev.opened, 200);
    const second = events(first.stream, ws);
    assert.equal(await second.opened, 409);
    const other = await openStream(ws);
    await ev.done;
    assert.match(ev.events.at(-1).data.error, new RegExp(`replaced by live stream ${other.stream}`));
    // another workspace cannot use it
    const r = await push(other.stream, await workspace(), points.slice(0, 5));
    assert.equal(r.status, 404);
    assert.match(r.json.error, /no live stream/);
    const more = [];
    for (let i = 0; i < 3; ++i) more.push(await workspace());
    for (const w of more) await openStream(w);
    const full = await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': await workspace() }, body: {} });
    assert.equal(full.status, 503);
    assert.match(full.json.error, /4 live streams are open/);
    // closing one makes room
    assert.equal((await request('DELETE', `/api/live/${other.stream}`, { headers: { 'X-Mamm-Workspace': ws } })).status, 200);
    assert.equal((await request('POST', '/api/live', { headers: { 'X-Mamm-Workspace': ws }, body: {} })).status, 201);
    await sleep(IDLE_S * 1000 + 600);  // the idle close empties the slots for the next tests
  });

  test('other sites are refused: Origin, Host, token', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    const evil = { Origin: 'http://evil.example', 'X-Mamm-Workspace': ws };
    let r = await request('POST', '/api/live', { headers: evil, body: {} });
    assert.equal(r.status, 403);
    assert.match(r.json.error, /Origin 'http:\/\/evil\.example' is not this studio's page/);
    r = await request('POST', `/api/live/${s.stream}/samples`, { headers: evil, body: { points: points.slice(0, 5) } });
    assert.equal(r.status, 403);
    r = await request('GET', `/api/live/${s.stream}/events`, { headers: evil });
    assert.equal(r.status, 403);
    r = await request('GET', `/api/live/${s.stream}/events`, { headers: { Host: 'evil.example', 'X-Mamm-Workspace': ws } });
    assert.equal(r.status, 403);
    r = await request('POST', `/api/live/${s.stream}/samples`, { headers: { 'X-Mamm-Workspace': ws }, body: { points: [] }, auth: false });
    assert.equal(r.status, 401);
    r = await request('POST', `/api/live/${s.stream}/samples`, { headers: { 'X-Mamm-Workspace': ws, 'Content-Type': 'text/plain' }, body: '{"points": []}' });
    assert.equal(r.status, 415);
    // the page's own origin is let in, and the refused requests changed nothing
    r = await push(s.stream, ws, points.slice(0, 60), true);
    assert.equal(r.status, 200, r.text);
    assert.equal(r.json.emitted, 30);
  });

  test('the studio stops cleanly with an events channel open', async () => {
    const ws = await workspace();
    const s = await openStream(ws);
    const ev = events(s.stream, ws);
    await ev.opened;
    await push(s.stream, ws, points.slice(0, 60));
    const stopped = srv.stop();
    await ev.done;
    const r = await stopped;
    srv = null;
    assert.equal(r.code, 0, `exit ${r.code} signal ${r.signal}`);
  });
});
