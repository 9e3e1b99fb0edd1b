// Re-alignment latency through the HTTP API, as the page sees it: the first 300-frame sketch with
// "refine": true (preview, then the full schedule); then edits with "warm": true, as the page sends
// them (POST, poll until done, fetch result.json; each continues from the one before); then cold
// edits with refine for comparison (until the preview's result.json is fetched). Prints medians;
// never fails on time.
//
//   node tests/studio/http_latency.mjs --server build/.../mamm-studio [--web web] [--reps 7]
import path from 'node:path';
import { arg, startServer } from './server_process.mjs';

const bin = arg('--server');
const reps = Number(arg('--reps', '7'));
if (!bin) { console.error('usage: http_latency.mjs --server MAMM_STUDIO [--web WEB] [--reps N]'); process.exit(2); }
const median = (v) => { const s = [...v].sort((a, b) => a - b); const n = s.length; return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2; };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A 10-second figure-eight at 30 points per second; `bump` moves 20 points (the edit).
function sketch(bump) {
  return Array.from({ length: 300 }, (_, i) => {
    const t = i / 30, a = (2 * Math.PI * t) / 5;
    let y = 300 + 120 * Math.sin(2 * a);
    if (i >= 140 && i < 160) y += bump * Math.sin((Math.PI * (i - 140)) / 20);
    return [400 + 200 * Math.sin(a), y, t];
  });
}

const srv = await startServer(bin, ['--web', path.resolve(arg('--web', 'web'))]);
try {
  const run = async (bump, waitFull, warm = false) => {
    const t0 = performance.now();
    const r = await fetch(`${srv.base}/api/align`, { method: 'POST', headers: { ...srv.auth, 'Content-Type': 'application/json' }, body: JSON.stringify({ control: { type: 'sketch', points: sketch(bump) }, options: { refine: true, warm } }) });
    const { id } = await r.json();
    let preview = null;
    for (;;) {
      const s = await (await fetch(`${srv.base}/api/jobs/${id}`, { headers: srv.auth })).json();
      if (s.preview_ready && preview === null) {
        await (await fetch(`${srv.base}/api/jobs/${id}/result.json`, { headers: srv.auth })).json();
        preview = performance.now() - t0;
        if (!waitFull) return { preview };
      }
      if (s.state === 'done') {
        const j = await (await fetch(`${srv.base}/api/jobs/${id}/result.json`, { headers: srv.auth })).json();
        return { preview, full: performance.now() - t0, warm: j.warm_started };
      }
      if (s.state === 'failed' || s.state === 'cancelled') throw new Error(`job ${id} ${s.state}: ${s.error}`);
      await sleep(5);
    }
  };
  const first = await run(0, true);
  console.log(`first alignment over HTTP: preview shown after ${first.preview.toFixed(0)} ms, full result after ${first.full.toFixed(0)} ms`);
  const warms = [];
  for (let i = 0; i < reps; ++i) {
    const w = await run(10 + i, true, true);
    if (!w.warm) throw new Error('the edit did not start from the previous result');
    warms.push(w.full);
  }
  console.log(`re-alignment after an edit over HTTP, warm start (POST -> result.json fetched): median ${median(warms).toFixed(1)} ms over ${reps} edits`);
  const previews = [];
  for (let i = 0; i < reps; ++i) previews.push((await run(10 + i, false)).preview);  // each edit cancels the last refine
  console.log(`re-alignment after an edit over HTTP (POST -> preview result.json fetched): median ${median(previews).toFixed(1)} ms over ${reps} edits`);
  const last = await run(30, true);
  console.log(`re-alignment after an edit over HTTP, full refine: ${last.full.toFixed(0)} ms`);
} finally {
  await srv.stop();
}
