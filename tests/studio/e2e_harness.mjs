// What the studio's Chromium end-to-end scripts (e2e.mjs, e2e_projects.mjs) share: their command
// line (--server MAMM_STUDIO --web WEB_DIR --out OUT_DIR), the skip when chromium or
// playwright-core is missing (exit 77: CTest's "skipped"), a timed log, the pass/fail count and
// the exit status; the browser with a fresh profile and its first page.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { arg } from './server_process.mjs';

export const CHROMIUM = '/usr/bin/chromium';
export const FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

// Reads the command line, exits 77 without the browser and 2 without --server, makes --out, and
// imports playwright-core's chromium.
export async function e2eHarness(script, defaultOut) {
  const bin = arg('--server');
  const webDir = path.resolve(arg('--web', 'web'));
  const outDir = path.resolve(arg('--out', defaultOut));
  const started = Date.now();
  const log = (m) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${m}`);
  const pw = path.join(webDir, 'node_modules', 'playwright-core', 'index.mjs');
  if (!fs.existsSync(CHROMIUM) || !fs.existsSync(pw)) {
    console.log(`SKIP: needs ${CHROMIUM} and ${pw} (run scripts/install-studio-deps.sh)`);
    process.exit(77);
  }
  if (!bin) { console.error(`usage: ${script} --server MAMM_STUDIO --web WEB_DIR --out OUT_DIR`); process.exit(2); }
  fs.mkdirSync(outDir, { recursive: true });
  const { chromium } = await import(pw);
  let failures = 0, passes = 0;
  const check = (cond, what) => {
    if (cond) { passes++; log(`ok: ${what}`); } else { failures++; log(`FAIL: ${what}`); }
    return cond;
  };
  const fail = (e) => { failures++; log(`FAIL: ${e.stack || e}`); };
  // The count, and the exit status: 1 when anything failed.
  const finish = () => { log(`${passes} passed, ${failures} failed`); process.exit(failures ? 1 : 0); };
  return { bin, webDir, outDir, log, check, fail, finish, chromium };
}

// Chromium with a fresh profile (a temporary folder) and its first page, 1400 x 900, downloads
// accepted, a 45 s default timeout. The page's errors and its console errors go into `errors`,
// except console errors for which ignore(text) is true (refusals a step expects). close() ends the
// browser and removes the profile.
export async function openBrowser(chromium, prefix, errors, ignore = () => false) {
  const userDir = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
  const removeProfile = () => fs.rmSync(userDir, { recursive: true, force: true });
  let ctx;
  try {
    ctx = await chromium.launchPersistentContext(userDir, {
      executablePath: CHROMIUM, headless: true, args: FLAGS, viewport: { width: 1400, height: 900 }, acceptDownloads: true,
    });
  } catch (e) {
    removeProfile();
    throw e;
  }
  const page = ctx.pages()[0] || await ctx.newPage();
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error' && !ignore(m.text())) errors.push(m.text()); });
  page.setDefaultTimeout(45000);
  return { ctx, page, close: async () => { await ctx.close(); removeProfile(); } };
}
