// End-to-end test of the studio's undo/redo, project files, autosave and uploads with keys, in
// real headless Debian chromium driven by playwright-core (issue 18, items 3-5).
//
//   node tests/studio/e2e_projects.mjs --server build/.../mamm-studio --web web --out build/.../studio_e2e_projects
//
// Draws a zig-zag, keys it, moves a slider; Ctrl+Z, the Undo button, Ctrl+Shift+Z and Ctrl+Y step
// through the exact documents, and each step's output is the one its document gives from scratch;
// a mode change is undone with its keys;
// a reload restores the last project and its output; Save project writes the file, Open project
// reads it back to the same output, warns about another original and refuses malformed files
// naming the field; an upload keeps only the keys and ranges that fit the new clip and lists the
// rest. Screenshots per state into --out. Exits 77 (CTest: skipped) without chromium or
// playwright-core.
import fs from 'node:fs';
import path from 'node:path';
import { e2eHarness, openBrowser } from './e2e_harness.mjs';
import { startServer } from './server_process.mjs';

const { bin, webDir, outDir, log, check, fail, finish, chromium } = await e2eHarness('e2e_projects.mjs', 'studio_e2e_projects_out');

const srv = await startServer(bin, ['--web', webDir]);
log(`server on ${srv.base}`);
let browser;
const pageErrors = [];
try {
  browser = await openBrowser(chromium, 'mamm-e2e-projects-', pageErrors);
  const { page } = browser;
  await page.goto(srv.pageUrl('stages=2&rounds=3&refine=0'));
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  const n = await page.evaluate(() => window.__mamm.motion.frame_count);
  check(await page.evaluate(() => window.__mamm.projects.notice === '' && document.getElementById('undo').disabled),
    `a first visit restores nothing: no notice, Undo off (original of ${n} frames)`);

  const waitDone = async (prevJob) => {
    await page.waitForFunction((prev) => {
      const m = window.__mamm;
      return (m.error && m.jobId !== prev) || (m.jobId && m.jobId !== prev && m.status && m.status.state === 'done' &&
        m.resultJob === m.jobId && m.result && m.result.final);
    }, prevJob);
    return page.evaluate(() => ({
      job: window.__mamm.jobId, error: window.__mamm.error, matches: window.__mamm.result && window.__mamm.result.matches,
      warm: window.__mamm.result && window.__mamm.result.warm_started,
    }));
  };
  const jobNow = () => page.evaluate(() => window.__mamm.jobId);
  const doc = () => page.evaluate(() => JSON.stringify(window.__mamm.projects.capture()));
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
  const shot = async (name) => { await page.screenshot({ path: path.join(outDir, `${name}.png`) }); log(`screenshot ${name}.png`); };

  // A 3 s zig-zag through the pen's code path (canvas pixels, seconds).
  const zigzag = Array.from({ length: 91 }, (_, i) => [150 + 3 * i, 200 + 80 * (Math.floor(i / 15) % 2 ? 1 - (i % 15) / 15 : (i % 15) / 15), i / 30]);
  // (measured again after a notice above the page moved them)
  let box = await page.locator('#sketch').boundingBox();
  let tl = await page.locator('#timeline').boundingBox();
  const onCanvas = (p) => [box.x + (p[0] * box.width) / 600, box.y + (p[1] * box.height) / 420];
  const atFrame = (f) => tl.x + (f / (n - 1)) * tl.width;

  // 1. Undo / redo: A (drawing), B (+ a hard key through the UI), C (+ α moved).
  let prev = await jobNow();
  await page.evaluate((p) => window.__mamm.canvas.drawStroke(p), zigzag);
  const a = await waitDone(prev);
  const docA = await doc();
  await page.mouse.click(atFrame(60), tl.y + tl.height / 2);
  await page.click('input[name=tool][value=hard]');
  const [hx, hy] = onCanvas(zigzag[45]);
  await page.mouse.click(hx, hy);
  const b = await waitDone(a.job);
  const docB = await doc();
  await page.evaluate(() => { const el = document.getElementById('alpha'); el.value = '0.3'; el.dispatchEvent(new Event('input')); el.dispatchEvent(new Event('change')); });
  const c = await waitDone(b.job);
  const docC = await doc();
  check(!a.error && !b.error && !c.error && JSON.parse(docB).keys.hard.length === 1 && JSON.parse(docC).options.alpha === 0.3,
    `three edits aligned: drawing (cold), + hard key pose ${JSON.parse(docB).keys.hard[0]?.frame} (warm ${b.warm}), + α 0.3 (warm ${c.warm})`);

  await page.keyboard.press('Control+z');
  const u1 = await waitDone(c.job);
  check((await doc()) === docB && !u1.error && u1.warm === false, 'Ctrl+Z: back to the keyed drawing with the α of before, aligned from scratch');
  await page.click('#undo');
  const u2 = await waitDone(u1.job);
  check((await doc()) === docA && !u2.error && same(u2.matches, a.matches),
    `Undo button: back to the bare drawing, the same ${u2.matches && u2.matches.length} output frames as its first alignment`);
  await shot('projects_undo');
  await page.keyboard.press('Control+Shift+z');
  const r1 = await waitDone(u2.job);
  check((await doc()) === docB && !r1.error, 'Ctrl+Shift+Z: the hard key is back');
  await page.keyboard.press('Control+y');
  const r2 = await waitDone(r1.job);
  check((await doc()) === docC && !r2.error && r2.warm === false && (await page.evaluate(() => document.getElementById('redo').disabled)),
    'Ctrl+Y: α 0.3 again, aligned from scratch; nothing left to redo');
  const matchesC = r2.matches;
  await shot('projects_redo');

  // 1b. A mode change is a step too: Waveform clears the keys; Ctrl+Z (focus on the mode's radio
  //     button) brings back the sketch, its key, its hint and its output.
  await page.click('input[name=mode][value=wave]');
  const inWave = await page.evaluate(() => ({ mode: window.__mamm.state.mode, keys: window.__mamm.state.keys.hard.length }));
  prev = await jobNow();
  await page.keyboard.press('Control+z');
  const back = await waitDone(prev);
  const view = await page.evaluate(() => ({ mode: document.querySelector('input[name=mode]:checked').value, hint: document.getElementById('hint').textContent }));
  check(inWave.mode === 'wave' && inWave.keys === 0 && (await doc()) === docC && view.mode === 'sketch' && /^Draw a curve/.test(view.hint) && same(back.matches, matchesC),
    'a mode change undone: the sketch, its key and options, its hint and its output are back');

  // 2. A reload restores the last project (autosaved on every change) and aligns it to the same output.
  await page.reload();
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  const re = await waitDone(null);
  const notice = await page.evaluate(() => window.__mamm.projects.notice);
  check((await doc()) === docC && same(re.matches, matchesC) && /restored the last project/.test(notice),
    `reload: the drawing, key and options restored, the same ${re.matches.length} output frames ("${notice}")`);
  await shot('projects_reload');

  // 3. Save project, Clear, Open project: the same document and output.
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#save-project')]);
  const projPath = path.join(outDir, dl.suggestedFilename());
  await dl.saveAs(projPath);
  const saved = JSON.parse(fs.readFileSync(projPath, 'utf8'));
  const dC = JSON.parse(docC);
  check(saved.format === 'mamm-studio-project' && saved.version === 1 && /^[0-9a-f]{64}$/.test(saved.original.sha256) &&
    saved.original.frame_count === n && saved.control === 'sketch' && same(saved.drawing, dC.drawing) && same(saved.keys, dC.keys) && same(saved.options, dC.options),
    `Save project: ${path.basename(projPath)} (${fs.statSync(projPath).size} bytes), format ${saved.format} ${saved.version}, original ${saved.original.name} sha256 ${saved.original.sha256.slice(0, 12)}…`);
  await page.click('#clear');
  check((await page.evaluate(() => window.__mamm.state.sketch.length)) === 0, 'Clear empties the drawing');
  prev = await jobNow();
  await page.setInputFiles('#open-project-file', projPath);
  const op = await waitDone(prev);
  check((await doc()) === docC && same(op.matches, matchesC) && !(await page.evaluate(() => document.getElementById('notice').classList.contains('warn'))),
    'Open project: the saved drawing, key and options, the same output; no warning (the same original)');
  await shot('projects_open');

  // 3b. A project of another original opens with a warning; malformed files are refused by field.
  const otherOriginal = { ...saved, original: { ...saved.original, name: 'other.bvh', sha256: 'f'.repeat(64) } };
  prev = await jobNow();
  await page.setInputFiles('#open-project-file', { name: 'other.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(otherOriginal)) });
  await waitDone(prev);
  const warned = await page.evaluate(() => ({ warn: document.getElementById('notice').classList.contains('warn'), text: window.__mamm.projects.notice }));
  check(warned.warn && /another original \(other\.bvh/.test(warned.text), `another original's project: "${warned.text}"`);
  await shot('projects_other_original');
  const bad = JSON.parse(JSON.stringify(saved));
  bad.keys.hard[0].time = 'soon';
  const before = await doc();
  await page.setInputFiles('#open-project-file', { name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(bad)) });
  await page.waitForFunction(() => /bad\.json was not opened/.test(document.getElementById('status-text').textContent));
  const badText = await page.textContent('#status-text');
  check(/keys\.hard\[0\]\.time: expected seconds ≥ 0, found "soon"/.test(badText) && (await doc()) === before,
    `malformed project refused, the page unchanged: "${badText}"`);
  await shot('projects_bad_file');
  await page.setInputFiles('#open-project-file', { name: 'notjson.json', mimeType: 'application/json', buffer: Buffer.from('{"format": ') });
  await page.waitForFunction(() => /notjson\.json was not opened/.test(document.getElementById('status-text').textContent));
  check(/not a JSON file/.test(await page.textContent('#status-text')), `a file that is not JSON: "${await page.textContent('#status-text')}"`);
  const badVersion = { ...saved, version: 7 };
  await page.setInputFiles('#open-project-file', { name: 'v7.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(badVersion)) });
  await page.waitForFunction(() => /v7\.json was not opened/.test(document.getElementById('status-text').textContent));
  check(/version: expected 1/.test(await page.textContent('#status-text')), `another version: "${await page.textContent('#status-text')}"`);

  // 4. Upload with keys: a soft key on pose 600, a negative range over 100-400, the hard key on
  //    pose ~60; a 150-frame clip keeps the hard key, clips the range, drops the soft key, and says so.
  box = await page.locator('#sketch').boundingBox();
  tl = await page.locator('#timeline').boundingBox();
  await page.mouse.click(atFrame(600), tl.y + tl.height / 2);
  await page.click('input[name=tool][value=soft]');
  await page.mouse.click(...onCanvas([420, 120]));
  await page.click('#neg-tool');
  await page.mouse.move(atFrame(100), tl.y + tl.height / 2);
  await page.mouse.down();
  await page.mouse.move(atFrame(250), tl.y + tl.height / 2, { steps: 4 });
  await page.mouse.move(atFrame(400), tl.y + tl.height / 2, { steps: 4 });
  await page.mouse.up();
  await page.click('#neg-tool');
  const keysBefore = await page.evaluate(() => JSON.parse(JSON.stringify(window.__mamm.state.keys)));
  check(keysBefore.soft.length === 1 && keysBefore.soft[0].frame >= 590 && keysBefore.hard.length === 1 && keysBefore.negative.length === 1 &&
    keysBefore.negative[0].first <= 110 && keysBefore.negative[0].last >= 390,
    `before the upload: soft key pose ${keysBefore.soft[0]?.frame}, hard key pose ${keysBefore.hard[0]?.frame}, negative ${keysBefore.negative[0]?.first}–${keysBefore.negative[0]?.last}`);
  const sample = fs.readFileSync(path.join(path.dirname(webDir), 'data', 'cmu_01_01_30fps.bvh'), 'utf8').split('\n');
  const ft = sample.findIndex((l) => l.startsWith('Frame Time'));
  const clip = [...sample.slice(0, ft - 1), 'Frames: 150', sample[ft], ...sample.slice(ft + 1 + 200, ft + 1 + 350)].join('\n') + '\n';
  prev = await jobNow();
  await page.setInputFiles('#upload', { name: 'clip150.bvh', mimeType: 'application/octet-stream', buffer: Buffer.from(clip) });
  await page.waitForFunction(() => window.__mamm.motion.name === 'clip150.bvh');
  const up = await waitDone(prev);
  const after = await page.evaluate(() => ({ keys: JSON.parse(JSON.stringify(window.__mamm.state.keys)), notice: window.__mamm.projects.notice,
    warn: document.getElementById('notice').classList.contains('warn'), undo: document.getElementById('undo').disabled, n: window.__mamm.motion.frame_count }));
  const neg = keysBefore.negative[0];
  const inRange = (up.matches || []).filter((f) => f >= neg.first && f <= after.n - 1).length;
  check(after.n === 150 && after.keys.soft.length === 0 && after.keys.hard.length === 1 && after.keys.negative.length === 1 &&
    after.keys.negative[0].first === neg.first && after.keys.negative[0].last === 149,
    `upload of a 150-frame clip: hard key kept, soft key dropped, negative range clipped to ${after.keys.negative[0]?.first}–${after.keys.negative[0]?.last}`);
  check(after.warn && new RegExp(`soft key at .* dropped \\(pose ${keysBefore.soft[0].frame} is past the last frame, 149\\)`).test(after.notice) &&
    new RegExp(`negative range ${neg.first}–${neg.last} clipped to ${neg.first}–149`).test(after.notice),
    `the page lists what went: "${after.notice}"`);
  check(!up.error && inRange === 0 && after.undo, `re-aligned on the clip without the clipped range's frames (error: ${up.error}); the undo history starts again`);
  await shot('projects_upload_keys');
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  const stop = await srv.stop();
  check(stop.code === 0, `server stopped cleanly (exit ${stop.code}, signal ${stop.signal})`);
}
check(pageErrors.length === 0, `no errors in the page${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
finish();
