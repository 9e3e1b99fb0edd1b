// End-to-end test of the viewer's first framing, in real headless Debian chromium driven by
// playwright-core: every joint of a newly loaded clip's first frame lies inside the 3D view, for a
// CMU clip (root joint at the hips) and a Character Creator one (its root joint on the floor under
// the hips: the camera used to aim at the root and showed the legs only, the body cut off at the
// waist). Screenshots land in the --out folder.
//
//   node tests/studio/e2e_framing.mjs --server build/.../mamm-studio --web web --data data \
//        --shared ../shared/data --out build/.../e2e_framing
//
// Exits 77 (CTest: skipped) without chromium, playwright-core or ../shared/data.
import fs from 'node:fs';
import path from 'node:path';
import { e2eHarness, openBrowser } from './e2e_harness.mjs';
import { arg, startServer } from './server_process.mjs';

const { bin, webDir, outDir, log, check, fail, finish, chromium } = await e2eHarness('e2e_framing.mjs', 'studio_e2e_framing_out');
const dataDir = path.resolve(arg('--data', path.join(webDir, '..', 'data')));
const sharedDir = path.resolve(arg('--shared', path.join(webDir, '..', '..', 'shared', 'data')));
const clips = [path.join(dataDir, 'cmu_01_01_30fps.bvh'), path.join(sharedDir, 'motion', 'cmu_cc', '002_03.bvh')];
if (!clips.every((c) => fs.existsSync(c))) {
  console.log(`SKIP: needs ${clips.join(' and ')}`);
  process.exit(77);
}

const srv = await startServer(bin, ['--web', webDir]);
let browser;
const pageErrors = [];
try {
  browser = await openBrowser(chromium, 'mamm-e2e-framing-', pageErrors);
  const { page } = browser;
  await page.goto(srv.pageUrl('stages=2&rounds=3&refine=0&live=0'));
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  for (const clip of clips) {
    const name = path.basename(clip);
    await page.setInputFiles('#upload', clip);
    await page.waitForFunction((n) => { const m = window.__mamm.motion; return m && String(m.name).endsWith(n); }, name);
    // Frame 0 of the clip on view, each joint projected through the camera: x and y in [-1, 1]
    // (normalised device coordinates) is inside the view, z in (-1, 1) between the near and far
    // planes.
    const r = await page.evaluate(() => {
      const v = window.__mamm.viewer;
      v.setFrame(0);
      v.camera.updateMatrixWorld();
      const f0 = v.clip.frames[0], P = v.camera.position.constructor;
      let worst = 0, depth = true, top = -Infinity, bottom = Infinity;
      for (let i = 0; i < f0.length; i += 3) {
        const p = new P(f0[i], f0[i + 1], f0[i + 2]).project(v.camera);
        worst = Math.max(worst, Math.abs(p.x), Math.abs(p.y));
        depth = depth && p.z > -1 && p.z < 1;
        top = Math.max(top, p.y);
        bottom = Math.min(bottom, p.y);
      }
      return { worst, depth, top, bottom, joints: f0.length / 3 };
    });
    log(`${name}: ${r.joints} joints, view heights ${r.bottom.toFixed(2)} to ${r.top.toFixed(2)}`);
    check(r.worst < 0.95 && r.depth, `${name}: every joint of the first frame is inside the view (largest |x|, |y| ${r.worst.toFixed(2)} of 1; between the near and far planes: ${r.depth})`);
    check(r.top - r.bottom > 0.4, `${name}: the body fills a good part of the view's height (${(r.top - r.bottom).toFixed(2)} of 2)`);
    await page.screenshot({ path: path.join(outDir, `framing_${name.replace('.bvh', '')}.png`) });
  }
  check(pageErrors.length === 0, `no page errors (${pageErrors.join(' | ')})`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  const r = await srv.stop();
  check(r.code === 0, `the studio stopped cleanly (exit ${r.code})`);
}
finish();
