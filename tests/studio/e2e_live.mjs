// End-to-end test of the studio's live stream (issue 20, item 3), in real headless Debian chromium
// driven by playwright-core: a 6 s figure eight drawn with the mouse in real time. While the pen is
// down the page streams its samples (POST /api/live/{id}/samples) and plays the final frames the
// server pushes (GET /api/live/{id}/events, server-sent events): frames must arrive and be shown
// while the pen is down, the latency figure must be on the page, and after pen-up the full
// alignment runs from scratch and equals the same drawing aligned with live off. Prints the
// latency (pen sample to frame on screen) and the load average.
//
//   node tests/studio/e2e_live.mjs --server build/.../mamm-studio --web web --out build/.../e2e_live
//
// Exits 77 (CTest: skipped) without chromium or playwright-core.
import os from 'node:os';
import path from 'node:path';
import { e2eHarness, openBrowser } from './e2e_harness.mjs';
import { startServer } from './server_process.mjs';

const { bin, webDir, outDir, log, check, fail, finish, chromium } = await e2eHarness('e2e_live.mjs', 'studio_e2e_live_out');

const srv = await startServer(bin, ['--web', webDir]);
log(`server on ${srv.base}, load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')}`);
let browser;
const pageErrors = [];
try {
  browser = await openBrowser(chromium, 'mamm-e2e-live-', pageErrors);
  const { page } = browser;
  await page.goto(srv.pageUrl('stages=2&rounds=3&refine=0'));
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  check(await page.evaluate(() => window.__mamm.live.mode === 'stream' && window.__mamm.live.enabled),
    'the live stream is the default live mode');

  const waitDone = async (prevJob) => {
    await page.waitForFunction((prev) => {
      const m = window.__mamm;
      return (m.error && m.jobId !== prev) || (m.jobId && m.jobId !== prev && m.status && m.status.state === 'done' &&
        m.resultJob === m.jobId && m.result && m.result.final);
    }, prevJob);
    return page.evaluate(() => ({ job: window.__mamm.jobId, error: window.__mamm.error, matches: window.__mamm.result && window.__mamm.result.matches, warm: window.__mamm.result && window.__mamm.result.warm_started }));
  };

  const b = await page.locator('#sketch').boundingBox();
  const cx = b.x + b.width / 2, cy = b.y + b.height / 2, r = Math.min(b.width, b.height) * 0.32;
  const steps = 90, seconds = 6, start = Date.now();  // a sample every 67 ms (each move is a round trip to the page)
  const before = await page.evaluate(() => window.__mamm.jobId);
  await page.mouse.move(cx + r, cy);
  await page.mouse.down();
  let lagText = '', mid = null, midAt = 0, poses = [];
  for (let i = 1; i <= steps; ++i) {
    const a = (4 * Math.PI * i) / steps;
    await page.mouse.move(cx + r * Math.cos(a), cy + r * 0.6 * Math.sin(2 * a));
    const wait = start + (i * seconds * 1000) / steps - Date.now();
    if (wait > 0) await page.waitForTimeout(wait);
    if (i % 22 === 0) poses.push(await page.evaluate(() => ({ frame: window.__mamm.viewer.frame, hips: window.__mamm.jointPositions().slice(0, 3) })));
    if (!mid && i >= steps * 0.75) {
      midAt = (Date.now() - start) / 1000;
      lagText = await page.textContent('#live-lag');
      mid = await page.evaluate(() => window.__mamm.live.frames.length);
      await page.screenshot({ path: path.join(outDir, 'studio_e2e_live_stream.png') });
    }
  }
  const during = await page.evaluate(() => ({ ...window.__mamm.live.summary(), shown: window.__mamm.live.shown.filter((s) => s.penDown).length, errors: window.__mamm.live.errors }));
  await page.mouse.up();
  const upText = await page.textContent('#live-lag');
  const fin = await waitDone(before);
  const sketch = await page.evaluate(() => window.__mamm.state.sketch);
  const strokeSeconds = sketch.flat().at(-1)[2];
  log(`live stream over a ${strokeSeconds.toFixed(2)} s stroke (load average ${os.loadavg()[0].toFixed(2)}): ${during.received} frames received, ${during.shown} shown while the pen was down; pen sample to screen median ${during.median} ms (to the frame's event reaching the page ${during.arrival} ms), p99 ${during.p99} ms, worst ${during.max} ms (lookahead ${during.lookahead * 1000} ms); errors ${JSON.stringify(during.errors)}`);
  check(during.errors.length === 0, `no stream errors (${JSON.stringify(during.errors)})`);
  check(mid >= 30 && during.shown >= 60, `frames arrived and were shown while the pen was down (${mid} by ${midAt.toFixed(1)} s, ${during.shown} shown)`);
  check(/frame \d+ on screen \d+ ms after its pen sample \(lookahead 500 ms\)/.test(lagText), `the latency is on the page while drawing: "${lagText}"`);
  check(/frames streamed while drawing, \d+ ms from pen to screen/.test(upText), `and its summary after pen-up: "${upText}"`);
  check(during.median !== null && during.median >= 400 && during.median < 2000,
    `latency median ${during.median} ms: at least the lookahead, under 2 s`);
  const moved = poses.length >= 2 && Math.hypot(poses.at(-1).hips[0] - poses[0].hips[0], poses.at(-1).hips[2] - poses[0].hips[2]) > 1;
  check(moved && poses.every((p, i) => !i || p.frame > poses[i - 1].frame), `the character moved while drawing (shown frames ${poses.map((p) => p.frame).join(', ')})`);

  // After pen-up: the full alignment, from scratch, the same as the drawing aligned with live off.
  await page.evaluate((pts) => {
    window.__mamm.live.enabled = false;
    window.__mamm.canvas.drawStroke(pts.flat().map(([x, y, t]) => [x, y, t]));
  }, sketch);
  const cold = await waitDone(fin.job);
  check(!fin.error && !cold.error && fin.warm === false && JSON.stringify(cold.matches) === JSON.stringify(fin.matches),
    `after pen-up the full alignment ran from scratch (warm ${fin.warm}) and equals the drawing aligned without live (${fin.matches && fin.matches.length} frames)`);

  // The page's soft keys (a time and a canvas point), hard keys and negative ranges go with
  // POST /api/live, and the stream runs with them while another stroke is drawn.
  const liveBodies = [];
  page.on('request', (q) => { if (q.method() === 'POST' && new URL(q.url()).pathname === '/api/live') liveBodies.push(JSON.parse(q.postData() || '{}')); });
  await page.evaluate(() => {
    const s = window.__mamm.state;
    s.keys.hard = [{ id: 'e2e-hard', time: 2, frame: 600 }, { id: 'e2e-early', time: 0.05, frame: 10 }];
    s.keys.negative = [{ id: 'e2e-neg', first: 0, last: 449 }];
    s.keys.soft = [{ id: 'e2e-soft', time: 1, frame: 100 }, { id: 'e2e-point', point: [0.25, 0.5], frame: 200 }];
    window.__mamm.live.enabled = true;
  });
  await page.mouse.move(cx - r, cy);
  await page.mouse.down();
  for (let i = 1; i <= 30; ++i) {
    await page.mouse.move(cx - r + (2 * r * i) / 30, cy + r * 0.3 * Math.sin(i / 3));
    await page.waitForTimeout(67);
  }
  const keyed = await page.evaluate(() => ({ frames: window.__mamm.live.frames.length, errors: window.__mamm.live.errors }));
  await page.mouse.up();
  const body = liveBodies.at(-1) || {};
  check(JSON.stringify(body.keyframes) === JSON.stringify({ soft: [{ time: 1, frame: 100 }, { point: [0.25, 0.5], frame: 200 }], hard: [{ time: 2, frame: 600 }], negative: [{ first: 0, last: 449 }] }),
    `POST /api/live carries the soft keys, the hard keys (the one within half a patch of the start left out) and negative ranges: ${JSON.stringify(body.keyframes)}`);
  check(keyed.errors.length === 0 && keyed.frames > 0, `the stream ran with the keys (${keyed.frames} frames, errors ${JSON.stringify(keyed.errors)})`);
  check(pageErrors.length === 0, `no page errors (${pageErrors.join(' | ')})`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  const r = await srv.stop();
  check(r.code === 0, `the studio stopped cleanly (exit ${r.code})`);
}
finish();
