// Latency of the studio's live stream over its own channel, as a page sees it: a figure eight's
// pen samples sent in real time (60 a second, each POST /api/live/{id}/samples carrying what came
// since the last answer, one in flight, as live_stream.js sends them) and the final frames read
// from GET /api/live/{id}/events. A frame's latency runs from the time the pen was at that frame
// (the sample's own time) to its event's arrival; it holds the lookahead by design. Prints the
// median, p95, p99 and worst, and the load average before and after; never fails on time (it
// exits 1 only when frames are missing or out of order).
//
//   node tests/studio/live_latency.mjs --server build/.../mamm-studio [--web web] [--seconds 60] [--latency 0.5]
import os from 'node:os';
import path from 'node:path';
import http from 'node:http';
import { arg, startServer } from './server_process.mjs';

const bin = arg('--server');
const seconds = Number(arg('--seconds', '60'));
const latency = Number(arg('--latency', '0.5'));
if (!bin) { console.error('usage: live_latency.mjs --server MAMM_STUDIO [--web WEB] [--seconds S] [--latency S]'); process.exit(2); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const q = (s, p) => s[Math.min(s.length - 1, Math.floor(p * s.length))];
const load = () => os.loadavg().map((x) => x.toFixed(2)).join(' ');

const loadBefore = load();
const srv = await startServer(bin, ['--web', path.resolve(arg('--web', 'web'))]);
let failed = false;
try {
  const headers = { ...srv.auth, 'Content-Type': 'application/json' };
  const s = await (await fetch(`${srv.base}/api/live`, { method: 'POST', headers, body: JSON.stringify({ latency }) })).json();
  const arrivals = [];  // frame -> ms (performance.now)
  let ended;
  const done = new Promise((resolve) => { ended = resolve; });
  http.get({ host: '127.0.0.1', port: srv.port, path: `/api/live/${s.stream}/events`, headers: srv.auth }, (res) => {
    let buf = '';
    res.setEncoding('utf8');
    res.on('data', (d) => {
      const now = performance.now();
      buf += d;
      let cut;
      while ((cut = buf.indexOf('\n\n')) >= 0) {
        const block = buf.slice(0, cut);
        buf = buf.slice(cut + 2);
        if (block.startsWith('event: frame')) arrivals.push([JSON.parse(block.slice(block.indexOf('data: ') + 6)).frame, now]);
      }
    });
    res.on('end', ended);
  });
  const t0 = performance.now();
  const n = Math.round(seconds * 60);
  const point = (i) => {
    const a = (2 * Math.PI * i) / 300;
    return [400 + 200 * Math.sin(a), 300 + 120 * Math.sin(2 * a), i / 60];
  };
  let sent = 0, posts = 0;
  while (sent <= n) {
    const due = Math.min(n, Math.floor((performance.now() - t0) / (1000 / 60)));
    if (due < sent) { await sleep(Math.max(0, t0 + (sent * 1000) / 60 - performance.now())); continue; }
    const batch = [];
    for (; sent <= due; ++sent) batch.push(point(sent));
    const r = await fetch(`${srv.base}/api/live/${s.stream}/samples`, { method: 'POST', headers, body: JSON.stringify({ points: batch, end: sent > n }) });
    if (r.status !== 200) throw new Error(`samples: ${r.status} ${await r.text()}`);
    posts += 1;
  }
  await done;
  const frames = arrivals.length;
  const expected = Math.floor(seconds * 30 + 1e-9) + 1;
  if (frames !== expected || arrivals.some(([f], i) => f !== i)) {
    failed = true;
    console.log(`FAIL: ${frames} frames, expected ${expected} in order`);
  }
  // frames released by finish() at the end of the stream are not the live latency
  const lags = arrivals.filter(([f]) => f < expected - s.lookahead_frames - 5).map(([f, at]) => at - (t0 + (f * 1000) / 30)).sort((a, b) => a - b);
  console.log(`live stream over HTTP (${seconds} s sketch, samples at 60 Hz in ${posts} posts, lookahead ${s.lookahead_frames} frames = ${s.lookahead_seconds * 1000} ms): ` +
    `pen sample -> frame event median ${q(lags, 0.5).toFixed(0)} ms, p95 ${q(lags, 0.95).toFixed(0)} ms, p99 ${q(lags, 0.99).toFixed(0)} ms, max ${lags.at(-1).toFixed(0)} ms over ${lags.length} frames; ` +
    `load average before ${loadBefore}, after ${load()}`);
} catch (e) {
  failed = true;
  console.log(`FAIL: ${e.stack || e}`);
} finally {
  await srv.stop();
}
process.exit(failed ? 1 : 0);
