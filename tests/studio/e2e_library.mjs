// End-to-end test of library uploads in the studio (issue 19, item 1), in real headless Debian
// chromium driven by playwright-core: two BVH files picked at once in the upload dialog become a
// library original (the clips listed with their frames), a hard key on a pose of the second clip
// goes out naming that clip and its frame and holds in the result, the page shows each clip's share
// of the output and the provenance of the frame on view, and a file on another skeleton is refused
// with the CLI's message naming the file and the joint, the library kept.
//
//   node tests/studio/e2e_library.mjs --server build/.../mamm-studio --web web --out build/.../e2e_library
//
// Exits 77 (CTest: skipped) without chromium or playwright-core.
import fs from 'node:fs';
import path from 'node:path';
import { e2eHarness, openBrowser } from './e2e_harness.mjs';
import { arg, startServer } from './server_process.mjs';

const { bin, webDir, outDir, log, check, fail, finish, chromium } = await e2eHarness('e2e_library.mjs', 'studio_e2e_library_out');
const dataDir = path.resolve(arg('--data', path.join(webDir, '..', 'data')));
const walk = path.join(dataDir, 'cmu_01_01_30fps.bvh'), other = path.join(dataDir, 'cmu_01_03_30fps_12s.bvh');

const srv = await startServer(bin, ['--web', webDir]);
let browser;
const pageErrors = [];
try {
  // the refused upload's 400 is logged by the browser as a failed resource: expected
  browser = await openBrowser(chromium, 'mamm-e2e-library-', pageErrors, (t) => /status of 400/.test(t));
  const { page } = browser;
  await page.goto(srv.pageUrl('stages=2&rounds=3&refine=0&live=0'));
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  const waitDone = async (prevJob) => {
    await page.waitForFunction((prev) => {
      const m = window.__mamm;
      return (m.error && m.jobId !== prev) || (m.jobId && m.jobId !== prev && m.status && m.status.state === 'done' && m.resultJob === m.jobId && m.result && m.result.final);
    }, prevJob);
    return page.evaluate(() => ({ job: window.__mamm.jobId, error: window.__mamm.error }));
  };

  // 1. Two files at once (given in reverse: the page orders them by name).
  await page.setInputFiles('#upload', [other, walk]);
  await page.waitForFunction(() => /loaded a library of 2 clips/.test(document.getElementById('status-text').textContent));
  const clipsText = await page.textContent('#clips');
  const m = await page.evaluate(() => ({ n: window.__mamm.motion.frame_count, clips: window.__mamm.motion.clips.map((c) => [c.name, c.first, c.frames]) }));
  check(JSON.stringify(m.clips) === JSON.stringify([['cmu_01_01_30fps.bvh', 0, 687], ['cmu_01_03_30fps_12s.bvh', 687, 359]]) && m.n === 1046,
    `two uploads are one library original: ${JSON.stringify(m.clips)}, ${m.n} frames`);
  check(/library of 2 clips: cmu_01_01_30fps\.bvh \(687 frames, 0–686\) · cmu_01_03_30fps_12s\.bvh \(359 frames, 687–1045\)/.test(clipsText), `the clips are listed: "${clipsText}"`);

  // 2. A drawing, then a hard key on frame 700 of the timeline (frame 13 of the second clip).
  let prev = await page.evaluate(() => window.__mamm.jobId);
  const zigzag = Array.from({ length: 91 }, (_, i) => [150 + 3 * i, 200 + 80 * (Math.floor(i / 15) % 2 ? 1 - (i % 15) / 15 : (i % 15) / 15), i / 30]);
  await page.evaluate((p) => window.__mamm.canvas.drawStroke(p), zigzag);
  let done = await waitDone(prev);
  check(!done.error, `the drawing aligned to the library (${done.error || 'ok'})`);
  prev = done.job;
  const key = await page.evaluate(() => {
    window.__mamm.pick(700);
    window.__mamm.state.keys.hard.push({ id: 'k-e2e', time: 1, frame: 700 });
    return window.__mamm.buildRequest().keyframes.hard;
  });
  check(JSON.stringify(key) === JSON.stringify([{ time: 1, frame: 13, clip: 1 }]), `the key names its clip and the frame in it: ${JSON.stringify(key)}`);
  await page.evaluate(() => { document.getElementById('show-original').click(); window.__mamm.realign(); });
  done = await waitDone(prev);
  const r = await page.evaluate(() => ({ match: window.__mamm.result.matches[30], pv: window.__mamm.result.provenance }));
  check(!done.error && r.match === 700, `the output at 1 s shows frame 13 of the second clip (timeline frame ${r.match})`);
  check(r.pv && r.pv.share.length === 2 && Math.abs(r.pv.share[0] + r.pv.share[1] - 1) < 1e-3 && r.pv.clip.length === 91, `the result gives provenance and per-clip shares (${r.pv && r.pv.share})`);
  const shareText = await page.textContent('#clips');
  const want = r.pv.share.map((s) => `${Math.round(s * 100)} % of the output`);
  check(want.every((w) => shareText.includes(w)), `the page shows each clip's share: "${shareText}"`);
  await page.evaluate(() => { if (window.__mamm.viewer.playing) document.getElementById('play').click(); window.__mamm.setFrame(30); });
  const prov = await page.textContent('#provenance');
  const c30 = r.pv.clip[30], f30 = r.pv.frame[30];
  check(prov.startsWith(`from ${m.clips[c30][0]} frame ${f30} (`), `the frame on view names the clip it draws from: "${prov}"`);
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_library.png') });

  // 3. A file on another skeleton: refused with the CLI's message, the library kept.
  const renamed = fs.readFileSync(other, 'utf8').replace('ROOT Hips', 'ROOT CC_Base_Hip');
  await page.setInputFiles('#upload', [{ name: 'a_walk.bvh', mimeType: 'text/plain', buffer: fs.readFileSync(walk) }, { name: 'b_cc.bvh', mimeType: 'text/plain', buffer: Buffer.from(renamed) }]);
  await page.waitForFunction(() => /was not loaded/.test(document.getElementById('status-text').textContent));
  const err = await page.textContent('#status-text');
  const kept = await page.evaluate(() => window.__mamm.motion.clips.length);
  check(err === "the library was not loaded: b_cc.bvh: not the same skeleton as a_walk.bvh: joint 0 is 'CC_Base_Hip' here, 'Hips' in a_walk.bvh" && kept === 2,
    `another skeleton is refused naming the file and joint: "${err}" (clips kept: ${kept})`);
  check(pageErrors.length === 0, `no page errors (${pageErrors.join(' | ')})`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  const r = await srv.stop();
  check(r.code === 0, `the studio stopped cleanly (exit ${r.code})`);
}
finish();
