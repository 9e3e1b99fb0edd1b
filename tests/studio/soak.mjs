// Load and soak test of the studio on loopback (bounded: --seconds, default 40; --clients, default
// 4). Each client has its own workspace and loops over a fixed, seeded mix of requests: aligns
// (polled to the end, the result checked against the request and the client's current original),
// uploads (two clips in turn), cancels (DELETE), reads, and bad requests (foreign Host, no token,
// wrong content type, invalid JSON, unknown job). Every answer is checked; a 5xx or a wrong answer
// fails. Memory: at 12 checkpoints the clients pause between steps (no request in flight, no job
// running) and the server's resident memory is read; what a session retains shows there without
// the swings of the alignments in flight. After the warm-up (the first 3 checkpoints) it must be
// steady: the median of the last 3 within 10 % of the highest of the 3 after the warm-up (what the
// allocator keeps swings by about ±8 % from one checkpoint to the next with no trend, see
// docs/studio.md; a leak climbs past that). Samples every 250 ms give the peak. Prints p50/p99 latencies per kind of request and the memory figures.
//
//   node tests/studio/soak.mjs --server build/.../mamm-studio --web web --data data [--seconds 40] [--clients 4]
//                              [--memory-check on|off]
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { arg, startServer } from './server_process.mjs';

const bin = arg('--server');
const web = path.resolve(arg('--web', 'web'));
const data = path.resolve(arg('--data', 'data'));
const seconds = Number(arg('--seconds', '40'));
const clients = Number(arg('--clients', '4'));
const memoryCheck = arg('--memory-check', 'on') !== 'off';  // off under ASan (its allocator keeps memory)
if (!bin || !(seconds > 0 && seconds <= 1800) || !(clients >= 1 && clients <= 32)) {
  console.error('usage: soak.mjs --server MAMM_STUDIO [--web WEB] [--data DATA] [--seconds 1..1800] [--clients 1..32]');
  process.exit(2);
}

// Two clips of one size cut from the sample (so that a workspace's memory does not swing with
// which one it holds), uploaded in turn.
const sample = fs.readFileSync(path.join(data, 'cmu_01_01_30fps.bvh'), 'utf8');
const lines = sample.split('\n');
const ft = lines.findIndex((l) => l.startsWith('Frame Time'));
const cut = (first) => [...lines.slice(0, ft - 1), 'Frames: 300', lines[ft], ...lines.slice(ft + 1 + first, ft + 1 + first + 300)].join('\n') + '\n';
const clips = [{ name: 'first300.bvh', text: cut(0) }, { name: 'second300.bvh', text: cut(300) }];

const srv = await startServer(bin, ['--web', web, '--motion', path.join(data, 'cmu_01_01_30fps.bvh')]);
const agent = new http.Agent({ keepAlive: true, maxSockets: 2 * clients });
const failures = [];
const latencies = {};
const fail = (what) => { if (failures.length < 50) failures.push(what); };

function request(kind, method, p, { headers = {}, body = null, ws = null } = {}) {
  const h = { Host: `127.0.0.1:${srv.port}`, ...srv.auth, ...(ws ? { 'X-Mamm-Workspace': ws } : {}), ...headers };
  if (body !== null) h['Content-Length'] = Buffer.byteLength(body);
  const t0 = performance.now();
  return new Promise((resolve) => {
    const req = http.request({ host: '127.0.0.1', port: srv.port, path: p, method, headers: h, agent }, (res) => {
      let text = '';
      res.setEncoding('utf8');
      res.on('data', (d) => { text += d; });
      res.on('end', () => {
        (latencies[kind] ||= []).push(performance.now() - t0);
        let json = null;
        try { json = JSON.parse(text); } catch { /* checked by the caller */ }
        if (res.statusCode >= 500) fail(`${kind}: ${res.statusCode} ${text.slice(0, 200)}`);
        resolve({ status: res.statusCode, json, text });
      });
    });
    req.on('error', (e) => { fail(`${kind}: ${e.message}`); resolve({ status: 0, json: null, text: '' }); });
    if (body !== null) req.write(body);
    req.end();
  });
}
const expect = (cond, what) => { if (!cond) fail(what); return cond; };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A small deterministic generator per client (xorshift32), so the mix is the same on every run.
const rng = (seed) => () => { seed ^= seed << 13; seed ^= seed >>> 17; seed ^= seed << 5; return (seed >>> 0) / 4294967296; };
const wave = (n, period) => Array.from({ length: n }, (_, i) => Math.sin((2 * Math.PI * i) / period));

// Checkpoints: clients wait at the top of their loop while `pause` is set.
const checkpoints = 12;
let pause = null, paused = 0;
async function maybePause() {
  if (!pause) return;
  ++paused;
  await pause.promise;
  --paused;
}

async function client(c, until) {
  const rand = rng(0x9e3779b9 ^ (c * 2654435761));
  const made = await request('workspace', 'POST', '/api/workspaces', { headers: { 'Content-Type': 'application/json' }, body: '{}' });
  if (!expect(made.status === 201, `client ${c}: workspace ${made.status} ${made.text}`)) return 0;
  const ws = made.json.workspace;
  let frames = (await request('motion', 'GET', '/api/motion', { ws })).json.frame_count;
  let count = 0;
  const poll = async (id, what) => {
    for (const t0 = Date.now(); Date.now() - t0 < 60000; await sleep(20)) {
      const s = await request('poll', 'GET', `/api/jobs/${id}`, { ws });
      if (!expect(s.status === 200, `${what}: poll ${s.status} ${s.text}`)) return null;
      if (!['queued', 'running'].includes(s.json.state)) return s.json;
    }
    fail(`${what}: job ${id} did not finish in 60 s`);
    return null;
  };
  while (Date.now() < until) {
    await maybePause();
    if (Date.now() >= until) break;
    const x = rand();
    ++count;
    if (x < 0.35) {  // align, poll, result
      const n = 60;  // one size for every result, so that what the workspaces keep is the same size
      const body = JSON.stringify({ control: { type: 'wave', values: wave(n, 15 + Math.floor(rand() * 20)) }, options: { stages: 1, rounds: 2 } });
      const r = await request('align', 'POST', '/api/align', { ws, headers: { 'Content-Type': 'application/json' }, body });
      if (!expect(r.status === 202 && r.json.frames === n, `client ${c}: align ${r.status} ${r.text}`)) continue;
      const s = await poll(r.json.id, `client ${c} align`);
      if (!s || !expect(s.state === 'done', `client ${c}: job ${r.json.id} ${s.state} ${s.error || ''}`)) continue;
      const j = await request('result', 'GET', `/api/jobs/${r.json.id}/result.json`, { ws });
      expect(j.status === 200 && j.json.frame_count === n && j.json.matches.every((f) => f >= 0 && f < frames),
        `client ${c}: result of job ${r.json.id}: ${j.status}, ${j.json && j.json.frame_count} frames, original of ${frames}`);
    } else if (x < 0.45) {  // upload the other clip
      const k = clips[count % 2];
      const r = await request('upload', 'POST', `/api/motion?name=${k.name}`, { ws, headers: { 'Content-Type': 'application/octet-stream' }, body: k.text });
      if (expect(r.status === 200 && r.json.name === k.name, `client ${c}: upload ${r.status} ${r.text.slice(0, 200)}`)) frames = r.json.frame_count;
    } else if (x < 0.55) {  // a long job, cancelled
      const body = JSON.stringify({ control: { type: 'wave', values: wave(60, 20) } });  // the full schedule: seconds
      const r = await request('align', 'POST', '/api/align', { ws, headers: { 'Content-Type': 'application/json' }, body });
      if (!expect(r.status === 202, `client ${c}: align ${r.status} ${r.text}`)) continue;
      await sleep(Math.floor(rand() * 100));
      const d = await request('cancel', 'DELETE', `/api/jobs/${r.json.id}`, { ws });
      expect(d.status === 200, `client ${c}: DELETE ${d.status} ${d.text}`);
      const s = await poll(r.json.id, `client ${c} cancel`);
      expect(s && (s.state === 'done' || (s.state === 'cancelled' && s.error === 'cancelled by the client')),
        `client ${c}: cancelled job ${r.json.id}: ${s && s.state} ${s && s.error}`);
    } else if (x < 0.75) {  // reads
      const m = await request('motion', 'GET', '/api/motion', { ws });
      expect(m.status === 200 && m.json.frame_count === frames, `client ${c}: motion ${m.status}, ${m.json && m.json.frame_count} frames, expected ${frames}`);
      const d = await request('defaults', 'GET', '/api/defaults', { ws });
      expect(d.status === 200 && d.json.fps === 30, `client ${c}: defaults ${d.status}`);
    } else {  // bad requests, each with its own answer
      const cases = [
        ['foreign host', 'GET', '/api/motion', { Host: 'attacker.test' }, null, 403],
        ['no token', 'GET', '/api/motion', { Authorization: '' }, null, 401],
        ['wrong type', 'POST', '/api/align', { 'Content-Type': 'text/plain' }, '{}', 415],
        ['invalid json', 'POST', '/api/align', { 'Content-Type': 'application/json' }, '{"control": [', 400],
        ['unknown job', 'GET', '/api/jobs/999999999', {}, null, 404],
        ['form body', 'POST', '/api/motion', { 'Content-Type': 'application/x-www-form-urlencoded' }, 'a='.padEnd(9000, 'b'), 415],
      ];
      const [what, method, p, headers, body, status] = cases[Math.floor(rand() * cases.length)];
      const r = await request('bad', method, p, { ws, headers, body });
      expect(r.status === status && r.json && typeof r.json.error === 'string', `client ${c}: ${what}: ${r.status} (expected ${status}) ${r.text.slice(0, 200)}`);
    }
  }
  return count;
}

const rss = () => {
  const m = /VmRSS:\s+(\d+) kB/.exec(fs.readFileSync(`/proc/${srv.proc.pid}/status`, 'utf8'));
  return m ? Number(m[1]) / 1024 : NaN;
};
const started = Date.now();
const until = started + seconds * 1000;
const warmEnd = started + 0.3 * seconds * 1000;
const samples = [];
const sampler = setInterval(() => samples.push({ t: Date.now(), mb: rss() }), 250);
const quiet = [];  // resident memory at each checkpoint (MiB)
let running = clients;
const coordinator = (async () => {
  for (let k = 1; k <= checkpoints; ++k) {
    const at = started + (k * seconds * 1000) / (checkpoints + 1);
    while (Date.now() < at) await sleep(50);
    let release;
    pause = { promise: new Promise((r) => { release = r; }) };
    while (paused < running) await sleep(10);
    await sleep(300);  // a cancelled job notices within one solve
    quiet.push(rss());
    pause = null;
    release();
  }
})();
let total = 0;
try {
  const counts = await Promise.all(Array.from({ length: clients }, (_, c) => client(c, until).finally(() => { --running; })));
  total = counts.reduce((a, b) => a + b, 0);
  await coordinator;
} finally {
  clearInterval(sampler);
  agent.destroy();
}
const stop = await srv.stop();
if (stop.code !== 0) fail(`server exit ${stop.code} signal ${stop.signal}: ${srv.stderr.slice(-500)}`);

const med3 = (a) => [...a].sort((x, y) => x - y)[1];
const early = Math.max(...quiet.slice(3, 6)), late = med3(quiet.slice(-3));
const peak = Math.max(...samples.map((x) => x.mb));
const q = (a, p) => { const s = [...a].sort((x, y) => x - y); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };
console.log(`${clients} clients for ${seconds} s: ${total} client steps, ${Object.values(latencies).reduce((a, l) => a + l.length, 0)} requests`);
for (const [kind, l] of Object.entries(latencies).sort()) {
  console.log(`  ${kind.padEnd(9)} ${String(l.length).padStart(6)} requests   p50 ${q(l, 0.5).toFixed(1).padStart(7)} ms   p99 ${q(l, 0.99).toFixed(1).padStart(7)} ms`);
}
console.log(`resident memory between steps (MiB): ${quiet.map((x) => x.toFixed(1)).join(' ')}; peak ${peak.toFixed(1)} MiB (sampled every 250 ms)`);
console.log(`steady after the warm-up: at most ${early.toFixed(1)} MiB at checkpoints 4-6, a median ${late.toFixed(1)} MiB at the last 3`);
if (memoryCheck && !(quiet.length === checkpoints && late <= 1.1 * early)) fail(`resident memory grew after the warm-up: ${early.toFixed(1)} -> ${late.toFixed(1)} MiB (more than 10 %; ${quiet.length} checkpoints)`);
for (const f of failures) console.log(`FAIL: ${f}`);
console.log(`${failures.length ? 0 : 1} passed, ${failures.length ? 1 : 0} failed`);
process.exit(failures.length ? 1 : 0);
