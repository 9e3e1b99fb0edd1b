// End-to-end test of the studio in real headless Debian chromium, driven by playwright-core.
//
//   node tests/studio/e2e.mjs --server build/.../mamm-studio --web web --out build/.../studio_e2e
//
// Opens the page, draws a circle with mouse events, waits for the alignment, checks that the bones
// move between two played frames, places a hard keyframe through the UI and checks the output pose
// at that time against the keyed original pose, downloads the BVH and parses it, uploads a bad
// file and the downloaded one through the page, paints a waveform, and saves screenshots into
// --out. Access: the page without the printed token says how to get in; with the printed address
// it works; a second tab gets its own workspace (its upload and results are its own); a page of
// another site (another loopback port) cannot change or read the studio. Issue 18's items 6-8 (one
// delimited block): the readable character, live follow while drawing (lag printed), the keyboard
// path and a 390 px phone viewport, each with a screenshot. Exits 77 (CTest: skipped)
// when chromium or playwright-core is not installed.
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { e2eHarness, openBrowser } from './e2e_harness.mjs';
import { startServer } from './server_process.mjs';

const { bin, webDir, outDir, log, check, fail, finish, chromium } = await e2eHarness('e2e.mjs', 'studio_e2e_out');

const srv = await startServer(bin, ['--web', webDir]);
log(`server on ${srv.base}`);
let browser;
const pageErrors = [];
let expectHttp400 = false;  // the broken upload's 400 is logged by the browser as an error
let expectRefusals = false;  // the 401s of the page without the token, the attacker's failures
try {
  browser = await openBrowser(chromium, 'mamm-e2e-chromium-', pageErrors,
    (text) => (expectHttp400 && /status of 400/.test(text)) || expectRefusals);
  const { ctx, page } = browser;
  // The 3D view's RGBA pixels in rows [top, top + height) as fractions of its height: the WebGL
  // canvas drawn into a 2D one (for the pixel checks of the ground grid and the limb colours).
  await page.addInitScript(() => {
    window.__e2eViewPixels = (top = 0, height = 1) => {
      const src = window.__mamm.viewer.renderer.domElement;
      const c = document.createElement('canvas');
      c.width = src.width; c.height = src.height;
      const g = c.getContext('2d');
      g.drawImage(src, 0, 0);
      return g.getImageData(0, Math.floor(c.height * top), c.width, Math.floor(c.height * height)).data;
    };
  });

  // 0. Without the token (no cookie yet) the page loads but says how to get in.
  expectRefusals = true;
  await page.goto(`${srv.base}/`);
  await page.waitForFunction(() => /could not start/.test(document.getElementById('status-text').textContent));
  const denied = await page.textContent('#status-text');
  check(/open the address mamm-studio printed/.test(denied), `without the token: "${denied}"`);
  expectRefusals = false;

  // A small, fast schedule for the test: 2 stages of 3 rounds, no separate preview; live follow
  // off until its own step (7b). The printed address (with ?token=) sets the cookie and comes back
  // without the token.
  await page.goto(srv.pageUrl('stages=2&rounds=3&refine=0&live=0&follow=align'));
  check(!page.url().includes('token=') && page.url().includes('stages=2&rounds=3&refine=0'), `the token is gone from the address: ${page.url()}`);
  await page.waitForFunction(() => window.__mamm && window.__mamm.ready);
  const motion = await page.evaluate(() => ({ n: window.__mamm.motion.frame_count, extent: window.__mamm.motion.extent }));
  log(`page ready: original ${motion.n} frames`);
  check(await page.evaluate(() => window.__mamm.viewer.webgl), 'three.js renders with WebGL');

  const waitDone = async (prevJob, pg = page) => {
    await pg.waitForFunction((prev) => {
      const m = window.__mamm;
      return (m.error && m.jobId !== prev) || (m.jobId && m.jobId !== prev && m.status && m.status.state === 'done' &&
        m.resultJob === m.jobId && m.result && m.result.final);
    }, prevJob);
    return pg.evaluate(() => ({ job: window.__mamm.jobId, error: window.__mamm.error, frames: window.__mamm.result && window.__mamm.result.frame_count }));
  };

  // 1. Draw a circle with mouse events (about 2.5 s of drawing: an 75-frame control).
  const box = await page.locator('#sketch').boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2, r = Math.min(box.width, box.height) * 0.3;
  const steps = 64;
  await page.mouse.move(cx + r, cy);
  await page.mouse.down();
  for (let i = 1; i <= steps; ++i) {
    const a = (2 * Math.PI * i) / steps;
    await page.mouse.move(cx + r * Math.cos(a), cy + r * Math.sin(a));
    await page.waitForTimeout(35);
  }
  await page.mouse.up();
  const drawn = await page.evaluate(() => ({ frames: window.__mamm.canvas.frames(), points: window.__mamm.canvas.sketchPoints().length }));
  log(`drew a circle: ${drawn.points} points, ${drawn.frames} control frames`);
  const first = await waitDone(null);
  check(!first.error && first.frames === drawn.frames, `alignment done: ${first.frames} output frames (error: ${first.error})`);

  // 2. The bones move between two played frames.
  await page.evaluate(() => { document.getElementById('show-original').checked = false; document.getElementById('show-original').dispatchEvent(new Event('change')); });
  if (!(await page.evaluate(() => window.__mamm.viewer.playing))) await page.click('#play');
  const a = await page.evaluate(() => ({ f: window.__mamm.viewer.frame, p: window.__mamm.jointPositions() }));
  await page.waitForTimeout(500);
  const b = await page.evaluate(() => ({ f: window.__mamm.viewer.frame, p: window.__mamm.jointPositions() }));
  const moved = Math.max(...a.p.map((v, i) => Math.abs(v - b.p[i])));
  check(a.f !== b.f && moved > 0.01 * motion.extent, `playing: frame ${a.f} -> ${b.f}, bones moved up to ${moved.toFixed(3)} units`);
  await page.click('#play');  // pause

  // 3. A hard keyframe through the UI: pick a pose on the timeline, then click on the curve.
  const tl = await page.locator('#timeline').boundingBox();
  await page.mouse.click(tl.x + tl.width * 0.45, tl.y + tl.height / 2);
  const picked = await page.evaluate(() => window.__mamm.state.picked);
  await page.click('input[name=tool][value=hard]');
  await page.mouse.click(cx - r, cy);  // the circle's far side: about half-way through the drawing
  const key = await page.evaluate(() => window.__mamm.state.keys.hard[0]);
  check(key && key.frame === picked, `hard keyframe placed: pose ${picked} at ${key && key.time.toFixed(2)} s`);
  const keyed = await waitDone(first.job);
  check(!keyed.error, `re-aligned with the hard keyframe (job ${keyed.job}, error: ${keyed.error})`);
  check(await page.evaluate(() => window.__mamm.result.warm_started === true),
    'the edit continued from the previous result (warm start)');
  const cmp = await page.evaluate((k) => {
    const m = window.__mamm;
    const cf = Math.round(k.time * 30);
    const out = m.result.frames[cf], orig = m.motion.frames[k.frame];
    let err = 0;
    // The same pose up to a turn about up and a shift (the output's heading is its own): every
    // joint at the same distance from the root.
    const dist = (p, i) => Math.hypot(p[i] - p[0], p[i + 1] - p[1], p[i + 2] - p[2]);
    for (let i = 0; i < out.length; i += 3) err = Math.max(err, Math.abs(dist(out, i) - dist(orig, i)));
    // the same measure against a frame far from the keyed one, for scale
    const other = m.motion.frames[(k.frame + Math.floor(m.motion.frame_count / 3)) % m.motion.frame_count];
    let far = 0;
    for (let i = 0; i < out.length; i += 3) far = Math.max(far, Math.abs(dist(out, i) - dist(other, i)));
    return { cf, err, far };
  }, key);
  check(cmp.err < 0.01, `output frame ${cmp.cf} has the keyed pose ${key.frame} (root-relative error ${cmp.err.toFixed(5)}; an unrelated pose differs by ${cmp.far.toFixed(2)})`);
  check(await page.evaluate(() => window.__mamm.result.suggestions.length > 0 && window.__mamm.result.suggestions.length <= 3),
    'up to three keyframe suggestions offered');
  await page.evaluate((cf) => { window.__mamm.setFrame(cf); }, cmp.cf);
  // The ground is under the feet on every frame of the result, however far the character walks.
  const ground = await page.evaluate(() => {
    const m = window.__mamm, v = m.viewer, r = m.result, ext = r.extent || 1;
    let worstXZ = 0;
    const gaps = [];  // lowest joint above the grid (the clip jumps: judged by the median)
    for (let f = 0; f < r.frames.length; ++f) {
      v.setFrame(f);
      const row = r.frames[f];
      let low = Infinity;
      for (let i = 1; i < row.length; i += 3) low = Math.min(low, row[i]);
      worstXZ = Math.max(worstXZ, Math.hypot(v.grid.position.x - row[0], v.grid.position.z - row[2]) / ext);
      gaps.push(Math.abs(low - v.grid.position.y) / ext);
    }
    gaps.sort((a, b) => a - b);
    return { worstXZ, median: gaps[gaps.length >> 1], atFloor: v.grid.position.y === r.floor };
  });
  check(ground.atFloor && ground.worstXZ < 0.5 && ground.median < 0.03, `the ground stays under the feet: grid at the result's floor, its centre within ${ground.worstXZ.toFixed(2)} extents of the root on every frame, lowest joint a median ${ground.median.toFixed(3)} extents from it`);
  await page.evaluate((cf) => { window.__mamm.setFrame(cf); }, cmp.cf);
  // ... and is drawn there: grey grid pixels in the bottom quarter of the 3D view, below the
  // character's hips (a grid of long lines lost its near part in SwiftShader).
  await page.waitForTimeout(200);
  const greyBelow = await page.evaluate(() => {
    const px = window.__e2eViewPixels(0.75, 0.25);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) {
      const [r, gr, b] = [px[i], px[i + 1], px[i + 2]];
      if (Math.max(r, gr, b) - Math.min(r, gr, b) < 8 && r < 225) ++n;  // grey, darker than the background
    }
    return n;
  });
  check(greyBelow > 200, `the ground grid is drawn below the character: ${greyBelow} grid pixels in the bottom quarter of the view`);
  await page.screenshot({ path: path.join(outDir, 'studio_e2e.png') });
  log(`screenshot ${path.join(outDir, 'studio_e2e.png')}`);

  // 4. Download the result as BVH and parse it.
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download')]);
  const bvhPath = path.join(outDir, 'studio_e2e_result.bvh');
  await download.saveAs(bvhPath);
  const bvh = fs.readFileSync(bvhPath, 'utf8');
  const frames = /MOTION\s+Frames:\s*(\d+)\s+Frame Time:\s*([\d.]+)/.exec(bvh);
  check(bvh.startsWith('HIERARCHY') && frames && Number(frames[1]) === keyed.frames,
    `downloaded BVH: HIERARCHY, MOTION, ${frames && frames[1]} frames at ${frames && (1 / Number(frames[2])).toFixed(1)} fps`);
  const rows = bvh.slice(bvh.indexOf('Frame Time:')).trim().split('\n').slice(1).filter((l) => l.trim());
  check(rows.length === keyed.frames, `downloaded BVH has ${rows.length} frame lines`);
  const [gdl] = await Promise.all([page.waitForEvent('download'), page.click('#download-glb')]);
  const glbPath = path.join(outDir, 'studio_e2e_result.glb');
  await gdl.saveAs(glbPath);
  const glb = fs.readFileSync(glbPath);
  const glbJson = JSON.parse(glb.toString('utf8', 20, 20 + glb.readUInt32LE(12)));
  check(glb.toString('latin1', 0, 4) === 'glTF' && glbJson.animations.length === 1 && glbJson.skins.length === 1,
    `downloaded glTF: ${glb.length} bytes, ${glbJson.nodes.length} nodes, a skin and an animation`);

  // 5. Uploads through the page: a broken file is refused with the parser's message, the
  //    downloaded result is accepted as the new original.
  expectHttp400 = true;
  await page.setInputFiles('#upload', { name: 'broken.bvh', mimeType: 'text/plain', buffer: Buffer.from('HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n') });
  await page.waitForFunction(() => /broken\.bvh:\d+:/.test(document.getElementById('status-text').textContent));
  const msg = await page.textContent('#status-text');
  check(/broken\.bvh:4: /.test(msg), `bad upload refused: "${msg}"`);
  expectHttp400 = false;
  await page.setInputFiles('#upload', bvhPath);
  await page.waitForFunction(() => /^loaded /.test(document.getElementById('status-text').textContent));
  const up = await page.evaluate(() => window.__mamm.motion.frame_count);
  check(Math.abs(up - keyed.frames) <= 10, `downloaded BVH uploaded as the new original: ${up} frames`);
  const reuse = await waitDone(keyed.job);  // the sketch re-aligns on the new original
  check(!reuse.error && reuse.frames === first.frames, `re-aligned on the uploaded original: ${reuse.frames} frames`);

  // 6. Waveform mode: paint a zigzag, get a result as long as the strip.
  const beforeWave = await page.evaluate(() => window.__mamm.jobId);
  await page.click('input[name=mode][value=wave]');
  await page.click('input[name=tool][value=draw]');
  await page.mouse.move(box.x + 2, cy);
  await page.mouse.down();
  for (let i = 1; i <= 24; ++i) await page.mouse.move(box.x + (box.width - 4) * i / 24, cy + (i % 2 ? -1 : 1) * r * 0.8);
  await page.mouse.up();
  const wave = await waitDone(beforeWave);
  const type = await page.evaluate(() => window.__mamm.result.control.type);
  check(!wave.error && type === 'wave' && wave.frames === 8 * 30 + 1, `waveform mode: a ${type} control, ${wave.frames} output frames (error: ${wave.error})`);
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_wave.png') });

  // 6b. Redraws are reproducible: a new stroke starts from scratch, so the same drawing gives the
  //     same output whatever was drawn before (strokes through the canvas's drawStroke hook, the
  //     pen's own code path, so that both drawings are the same points).
  await page.click('input[name=mode][value=sketch]');
  await page.click('input[name=tool][value=draw]');
  const zigzag = Array.from({ length: 91 }, (_, i) => [150 + 3 * i, 200 + 80 * (Math.floor(i / 15) % 2 ? 1 - (i % 15) / 15 : (i % 15) / 15), i / 30]);
  const loop = Array.from({ length: 121 }, (_, i) => [300 + 120 * Math.cos(i / 12), 210 + 120 * Math.sin(i / 12), i / 30]);
  const drawAndWait = async (points) => {
    const prev = await page.evaluate(() => window.__mamm.jobId);
    await page.evaluate((p) => window.__mamm.canvas.drawStroke(p), points);
    const done = await waitDone(prev);
    // this drawing's own result (one frame a point at 30 per second), not an earlier one's
    await page.waitForFunction((n) => { const m = window.__mamm; return m.error || (m.result && m.result.final && m.result.frame_count === n && m.resultJob === m.jobId); }, points.length);
    return { ...done, ...(await page.evaluate(() => ({ matches: window.__mamm.result.matches, warm: window.__mamm.result.warm_started }))) };
  };
  const z1 = await drawAndWait(zigzag);
  const other = await drawAndWait(loop);
  const z2 = await drawAndWait(zigzag);
  check(!z1.error && !other.error && !z2.error && z2.warm === false && JSON.stringify(z1.matches) === JSON.stringify(z2.matches),
    `the same zig-zag drawn again after a circle: the same output (cold: ${z2.warm === false}, ${z2.matches.length} frames, identical: ${JSON.stringify(z1.matches) === JSON.stringify(z2.matches)})`);

  // 6c. A failed request greys out the stale result, clears its suggestions and disables the
  //     downloads until a good result arrives; the message names the page's controls.
  expectHttp400 = true;
  await page.evaluate(() => window.__mamm.canvas.drawStroke([[100, 100, 0], [110, 105, 0.05], [120, 110, 0.1], [130, 115, 0.17]]));
  await page.waitForFunction(() => window.__mamm.stale === true);
  const staleView = await page.evaluate(() => ({
    grey: document.getElementById('view').classList.contains('stale'),
    suggestions: document.querySelectorAll('#suggestions button.suggestion').length,
    download: document.getElementById('download').classList.contains('disabled') && document.getElementById('download-glb').classList.contains('disabled'),
    text: document.getElementById('status-text').textContent,
  }));
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_stale.png') });
  check(staleView.grey && staleView.suggestions === 0 && staleView.download && /stretch to/.test(staleView.text) && !/options\./.test(staleView.text),
    `after a failed request: result greyed ${staleView.grey}, ${staleView.suggestions} suggestions, downloads off ${staleView.download}; "${staleView.text}"`);
  expectHttp400 = false;
  const again = await drawAndWait(zigzag);
  const fresh = await page.evaluate(() => ({ grey: document.getElementById('view').classList.contains('stale'), download: !document.getElementById('download').classList.contains('disabled') }));
  check(!again.error && !fresh.grey && fresh.download, `a good result after it: no longer greyed, downloads on (${again.frames} frames)`);

  // ==== issue 18, items 6-8: a readable character, follow while drawing, keyboard and phone ====
  // 6d. A readable character: left and right limbs in two colours (sides from the joint names,
  //     CMU, Character Creator and SecondLife styles), a facing arrow that points where the
  //     character travels, planted feet marked on the floor, an optional root trail; the keys
  //     listed by time and pose; a hint on every figure.
  const names = await page.evaluate(async () => {
    const { sideOfName } = await import('/viewer.js');
    const n = ['LeftUpLeg', 'RHipJoint', 'LThumb', 'CC_Base_L_Thigh', 'CC_Base_R_Hand', 'lShin', 'rCollar', 'mixamorig:RightFoot', 'Hips', 'LowerBack', 'CC_Base_Spine01', 'Neck'];
    return n.map((x) => `${x}:${sideOfName(x)}`).join(' ');
  });
  check(names === 'LeftUpLeg:left RHipJoint:right LThumb:left CC_Base_L_Thigh:left CC_Base_R_Hand:right lShin:left rCollar:right mixamorig:RightFoot:right Hips:null LowerBack:null CC_Base_Spine01:null Neck:null',
    `sides from joint names: ${names}`);
  const facingCheck = await page.evaluate(async () => {
    // on the bundled original (forward jumps, a turn): where the root travels fast, the arrow
    // points along the travel
    const { facing, pointSides } = await import('/viewer.js');
    const c = await (await fetch('/api/motion')).json();  // the default workspace: the bundled clip
    const sides = pointSides(c);
    const F = c.frames, out = [];
    for (let f = 3; f + 3 < F.length; ++f) {
      const vx = F[f + 3][0] - F[f - 3][0], vz = F[f + 3][2] - F[f - 3][2], sp = Math.hypot(vx, vz);
      const d = facing(F[f], c, sides);
      if (d) out.push({ sp, dot: (d[0] * vx + d[1] * vz) / Math.max(sp, 1e-9) });
    }
    out.sort((a, b) => b.sp - a.sp);
    const fast = out.slice(0, Math.floor(out.length * 0.3));
    return { name: c.name, n: fast.length, along: fast.filter((o) => o.dot > 0.5).length / Math.max(fast.length, 1),
      left: sides.filter((s) => s === 'left').length, right: sides.filter((s) => s === 'right').length };
  });
  check(facingCheck.left >= 10 && facingCheck.left === facingCheck.right && facingCheck.along > 0.8,
    `facing arrow on ${facingCheck.name}: ${facingCheck.left} left and ${facingCheck.right} right points; on the ${facingCheck.n} fastest frames it points along the travel on ${(100 * facingCheck.along).toFixed(0)} %`);
  const feetView = await page.evaluate(() => {
    const m = window.__mamm, v = m.viewer, r = m.result, ext = r.extent || 1;
    let shown = 0, under = 0, wrong = 0;
    const heights = [];  // marked joints above the floor, in extents
    for (let f = 0; f < r.frames.length; ++f) {
      v.setFrame(f);
      const g = v.groundState();
      g.planted.forEach((p, i) => {
        if (p !== (r.feet.frames[f][i] === 1)) ++wrong;
        if (!p) return;
        ++shown;
        const j = r.feet.joints[i], d = v.discs[i].position, row = r.frames[f];
        if (Math.hypot(d.x - row[3 * j], d.z - row[3 * j + 2]) < 1e-6 * ext) ++under;
        heights.push((row[3 * j + 1] - r.floor) / ext);
      });
    }
    heights.sort((a, b) => a - b);
    return { frames: r.frames.length, rows: r.feet.frames.length, shown, under, wrong, arrow: v.arrow.visible, median: heights[heights.length >> 1] };
  });
  check(feetView.rows === feetView.frames && feetView.shown > 0 && feetView.under === feetView.shown && feetView.wrong === 0 && feetView.arrow,
    `planted feet on the ground: ${feetView.shown} foot-frames marked over ${feetView.frames} output frames, each under its joint (${feetView.under}), a median ${feetView.median.toFixed(3)} extents above the floor, none shown where not planted (${feetView.wrong} wrong)`);
  // colours on screen: the left limbs' blue and the right limbs' orange are both drawn; the root
  // trail is found as the pixels that turn purple when it is switched on (playback paused, so the
  // figure stands still between the two pictures)
  const countColours = () => page.evaluate(() => {
    const px = window.__e2eViewPixels();
    let blue = 0, orange = 0;
    const purple = [];
    for (let i = 0; i < px.length; i += 4) {
      const [r, gr, b] = [px[i], px[i + 1], px[i + 2]];
      if (b > 150 && r < 90 && gr > 80 && gr < 160) ++blue;        // #1f77d0
      if (r > 190 && gr > 60 && gr < 130 && b < 60) ++orange;      // #e8590c
      if (b > 120 && r > gr + 30 && b > gr + 50) purple.push(i);   // the trail, #8e44ad
    }
    return { blue, orange, purple };
  });
  const wasPlaying = await page.evaluate(() => window.__mamm.viewer.playing);
  await page.evaluate(() => { window.__mamm.viewer.pause(); window.__mamm.setFrame(Math.floor(window.__mamm.result.frames.length / 2)); });
  await page.waitForTimeout(150);
  const trailOff = await countColours();
  await page.click('#trail');
  await page.waitForTimeout(150);
  const trailOn = await countColours();
  const newPurple = trailOn.purple.filter((i) => !trailOff.purple.includes(i)).length;
  const colours = await page.evaluate(() => {
    // the ribbon follows the root: the middle of its two vertices on frame f is the root's (x, z)
    const v = window.__mamm.viewer, r = window.__mamm.result, pos = v.trail.geometry.attributes.position.array;
    let off = 0, travel = 0;
    for (let f = 0; f < r.frames.length; ++f) {
      off = Math.max(off, Math.hypot((pos[6 * f] + pos[6 * f + 3]) / 2 - r.frames[f][0], (pos[6 * f + 2] + pos[6 * f + 5]) / 2 - r.frames[f][2]));
      if (f > 0) travel += Math.hypot(r.frames[f][0] - r.frames[f - 1][0], r.frames[f][2] - r.frames[f - 1][2]);
    }
    return { trail: v.groundState().trail, off: off / (r.extent || 1), travel: travel / (r.extent || 1), vertices: pos.length / 3, frames: r.frames.length };
  });
  check(trailOn.blue > 20 && trailOn.orange > 20 && colours.trail && newPurple > 10 && colours.vertices === 2 * colours.frames && colours.off < 1e-5,
    `left and right limbs drawn in two colours (${trailOn.blue} blue, ${trailOn.orange} orange pixels); the root trail on: ${newPurple} pixels turned purple for a root that travels ${colours.travel.toFixed(2)} extents, ${colours.vertices} vertices on ${colours.frames} frames, centred on the root within ${colours.off.toExponential(1)} extents`);
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_character.png') });
  await page.locator('#view').screenshot({ path: path.join(outDir, 'studio_e2e_character_view.png') });
  await page.click('#trail');
  if (wasPlaying) await page.evaluate(() => window.__mamm.viewer.play());
  // keys by time and pose: a soft key placed through the UI on the curve
  const beforeSoft = await page.evaluate(() => window.__mamm.jobId);
  await page.click('input[name=tool][value=soft]');
  const zb = await page.locator('#sketch').boundingBox();
  await page.mouse.click(zb.x + (150 + 3 * 45) * zb.width / 600, zb.y + (200 + 80 * 0) * zb.height / 420);
  await page.click('input[name=tool][value=draw]');
  const keyTexts = await page.$$eval('#keyframes li', (l) => l.map((x) => x.textContent));
  check(keyTexts.length >= 1 && keyTexts.every((t) => /pose \d+ \(\d+\.\d\d s\) (at|near) \d+\.\d\d s \(frame \d+\)/.test(t) && !/\(\d+, \d+\)/.test(t)),
    `keys listed by time and pose: ${keyTexts.join(' | ')}`);
  const hints = await page.evaluate(() => ['sketch', 'view', 'timeline', 'quality-hint', 'alpha'].map((id) => {
    const el = document.getElementById(id);
    return (el.title || el.closest('label')?.title || '').length;
  }));
  await waitDone(beforeSoft);  // the soft key's re-alignment
  const statusQ = await page.textContent('#status-text');
  check(hints.every((n) => n > 30) && /structure [\d.]+ \(higher: follows the drawing\), fidelity [\d.]+ \(lower: closer to the original\)/.test(statusQ),
    `hints on every figure (title lengths ${hints.join(', ')}); the status says which way is better: "${statusQ}"`);
  await page.evaluate(() => document.getElementById('clear').click());

  // 7b. Follow while drawing: a 10 s stroke drawn with the mouse in real time; while the pen is
  //     down the character follows it (partial strokes aligned, one request in flight, warm after
  //     the first), with the lag shown on the page; after pen-up the full alignment runs from
  //     scratch and equals the same drawing aligned without live following.
  const lb = await page.locator('#sketch').boundingBox();
  const lcx = lb.x + lb.width / 2, lcy = lb.y + lb.height / 2, lr = Math.min(lb.width, lb.height) * 0.32;
  const liveSteps = 120, liveStart = Date.now();  // a sample every 83 ms: denser samples slowed the loaded page, not the pen
  const liveJobBefore = await page.evaluate(() => window.__mamm.jobId);
  await page.click('#live');  // on (the page's default; the earlier steps ran with ?live=0)
  check(await page.evaluate(() => window.__mamm.live.enabled), '"live" checked turns live follow on');
  await page.mouse.move(lcx + lr, lcy);
  await page.mouse.down();
  let midShot = false, lagText = '';
  for (let i = 1; i <= liveSteps; ++i) {
    const a = (4 * Math.PI * i) / liveSteps;  // two loops of a figure eight
    await page.mouse.move(lcx + lr * Math.cos(a), lcy + lr * 0.6 * Math.sin(2 * a));
    const wait = liveStart + (i * 10000) / liveSteps - Date.now();
    if (wait > 0) await page.waitForTimeout(wait);
    if (!midShot && i >= liveSteps * 0.7) {
      midShot = true;
      lagText = await page.textContent('#live-lag');
      await page.screenshot({ path: path.join(outDir, 'studio_e2e_live.png') });
    }
  }
  const during = await page.evaluate(() => ({ ...window.__mamm.live.summary(), updates: window.__mamm.live.updates, frame: window.__mamm.viewer.frame, n: window.__mamm.result && window.__mamm.result.frame_count }));
  await page.mouse.up();
  const liveFinal = await waitDone(liveJobBefore);
  const lf = await page.evaluate(() => ({ warm: window.__mamm.result.warm_started, matches: window.__mamm.result.matches, sketch: window.__mamm.state.sketch, lag: document.getElementById('live-lag').textContent }));
  const lastShown = during.updates.length ? during.updates[during.updates.length - 1].seconds : 0;
  const lags = during.lags.map((x) => Math.round(x));
  const med = (k) => { const v = during.updates.map((u) => u[k]).sort((x, y) => x - y); return v.length ? Math.round(v[v.length >> 1]) : null; };
  log(`live follow over a ${lastShown.toFixed(1)} s stroke (${(Date.now() - liveStart) / 1000} s wall, load average ${os.loadavg()[0].toFixed(1)}): ${during.updates.length} updates, lag median ${during.median} ms, worst ${during.max} ms (aim: under 250 ms on two cores); medians: ${med('wait')} ms from the sample to the request, ${med('job')} ms the server's job, ${med('show')} ms fetching and showing; lags ${lags.join(' ')}`);
  // Loose bounds: the same check runs under ASan, whose server is several times slower (10 updates,
  // 537 ms median, the newest at 8.5 s there; 4 updates and 1471 ms with a second build beside
  // it), so there (MAMM_SANITIZED, scripts/test-sanitize.sh) only following counts, not how fast;
  // the lag itself is printed and given in the docs.
  const sanitized = process.env.MAMM_SANITIZED === '1';
  const followed = sanitized
    ? during.updates.length >= 2 && during.median !== null && lastShown > 3
    : during.updates.length >= 5 && during.median !== null && during.median < 1000 && lastShown > 7;
  check(followed && /ms behind the pen/.test(lagText),
    `the character follows the pen while drawing: ${during.updates.length} updates, median lag ${during.median} ms, the newest shown at ${lastShown.toFixed(2)} s of the stroke; the page said "${lagText}"`);
  check(during.updates.every((u, i) => !i || u.seconds > during.updates[i - 1].seconds),
    'each live update shows a longer stroke than the one before (newest partial stroke, no stale queue)');
  // the same points aligned from scratch without live following: the same output
  await page.evaluate((pts) => {
    const raw = pts.flat();
    window.__mamm.live.enabled = false;
    window.__mamm.canvas.drawStroke(raw.map(([x, y, t]) => [x, y, t]));
  }, lf.sketch);
  const cold = await waitDone(liveFinal.job);
  const coldM = await page.evaluate(() => window.__mamm.result.matches);
  await page.evaluate(() => { window.__mamm.live.enabled = document.getElementById('live').checked; });
  check(!liveFinal.error && lf.warm === false && JSON.stringify(coldM) === JSON.stringify(lf.matches),
    `after pen-up the full alignment ran from scratch (warm ${lf.warm}) and equals the same drawing aligned without live following (${coldM.length} frames, identical ${JSON.stringify(coldM) === JSON.stringify(lf.matches)}, error: ${liveFinal.error || cold.error}); "${lf.lag}"`);

  // 8. Keyboard: Tab reaches every control (uploads, downloads, both canvases, the 3D view, the
  //    timeline), each visibly focused; the timeline and the view step by arrow keys.
  await page.evaluate(() => { document.activeElement && document.activeElement.blur(); window.scrollTo(0, 0); });
  await page.mouse.click(2, 2);  // focus the document (the header's corner)
  const reached = new Map();
  for (let i = 0; i < 100; ++i) {
    await page.keyboard.press('Tab');
    const f = await page.evaluate(() => {
      const el = document.activeElement;
      if (!el || el === document.body) return null;
      if (el.dataset.tabbed) return { again: true };  // round the page once
      el.dataset.tabbed = '1';
      const id = el.id || (el.name ? `${el.name}=${el.value}` : `${el.tagName}:${el.textContent.trim().slice(0, 16)}`);
      // the visible ring: the element's own outline, or its label's (radios, checkboxes, the file input)
      const ring = (x) => x && getComputedStyle(x).outlineStyle !== 'none' && parseFloat(getComputedStyle(x).outlineWidth) >= 2;
      return { id, ring: ring(el) || ring(el.closest('label')) };
    });
    if (f && f.again) break;
    if (f) reached.set(f.id, f.ring);
  }
  const need = ['upload', 'download', 'download-glb', 'sketch', 'clear', 'alpha', 'lambda', 'epsilon', 'loop', 'seconds', 'view', 'play', 'scrub', 'trail', 'timeline', 'neg-tool', 'live'];
  const missing = need.filter((id) => !reached.has(id));
  const noRing = [...reached].filter(([, ring]) => !ring).map(([id]) => id);
  check(missing.length === 0 && noRing.length === 0, `Tab reaches ${reached.size} controls, each with a focus ring (missing: ${missing.join(', ') || 'none'}; without a ring: ${noRing.join(', ') || 'none'})`);
  await page.focus('#timeline');
  await page.keyboard.press('Home');
  const p0 = await page.evaluate(() => window.__mamm.state.picked);
  await page.keyboard.press('ArrowRight'); await page.keyboard.press('ArrowRight'); await page.keyboard.press('Shift+ArrowRight');
  const p1 = await page.evaluate(() => window.__mamm.state.picked);
  await page.keyboard.press('End');
  const p2 = await page.evaluate(() => window.__mamm.state.picked);
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_focus.png') });
  await page.keyboard.press('Home');
  const p3 = await page.evaluate(() => window.__mamm.state.picked);
  const nOrig = await page.evaluate(() => window.__mamm.motion.frame_count);
  await page.click('#show-original');  // back to the result
  await page.focus('#view');
  const v0 = await page.evaluate(() => { const v = window.__mamm.viewer; if (v.playing) document.getElementById('play').click(); return v.frame; });
  await page.keyboard.press('ArrowRight');
  const v1 = await page.evaluate(() => window.__mamm.viewer.frame);
  check(p1 === Math.min(p0 + 12, nOrig - 1) && p2 === nOrig - 1 && p3 === 0 && v1 === (v0 + 1) % (await page.evaluate(() => window.__mamm.viewer.clip.frames.length)),
    `keys: the timeline picks ${p0} -> ${p1} (→ → Shift+→), End ${p2}, Home ${p3}; the 3D view steps ${v0} -> ${v1}`);

  // 8b. A 390 px phone: the drawing canvas and the character both on screen without scrolling,
  //     above the sliders; nothing wider than the screen.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.waitForTimeout(300);
  const phone = await page.evaluate(() => {
    const r = (sel) => document.querySelector(sel).getBoundingClientRect();
    const s = r('#sketch'), v = r('#view'), sl = r('.sliders');
    return { sketch: [Math.round(s.top), Math.round(s.bottom), Math.round(s.width)], view: [Math.round(v.top), Math.round(v.bottom), Math.round(v.width)], sliders: Math.round(sl.top), width: document.documentElement.scrollWidth, h: innerHeight };
  });
  await page.screenshot({ path: path.join(outDir, 'studio_e2e_phone.png') });
  check(phone.sketch[1] <= phone.h && phone.view[1] <= phone.h && phone.sketch[2] > 300 && phone.view[2] > 300 && phone.sliders >= phone.view[1] && phone.width <= 390,
    `390 × 844 phone: drawing at y ${phone.sketch[0]}–${phone.sketch[1]}, character at y ${phone.view[0]}–${phone.view[1]}, sliders from y ${phone.sliders}, page ${phone.width} px wide`);
  await page.setViewportSize({ width: 1400, height: 900 });
  // ==== end of issue 18, items 6-8 ====

  // 7. A second tab has its own workspace: the bundled original (not tab 1's upload), its own
  //    upload and results, and tab 1 keeps its own.
  await page.evaluate(() => localStorage.clear());  // tab 2 starts without tab 1's autosaved project
  const page2 = await ctx.newPage();
  page2.on('pageerror', (e) => pageErrors.push(String(e)));
  page2.setDefaultTimeout(45000);
  await page2.goto(`${srv.base}/?stages=2&rounds=3&refine=0`);
  await page2.waitForFunction(() => window.__mamm && window.__mamm.ready);
  const ws = [await page.evaluate(() => window.__mamm.workspace), await page2.evaluate(() => window.__mamm.workspace)];
  const n2 = await page2.evaluate(() => window.__mamm.motion.frame_count);
  check(ws[0] && ws[1] && ws[0] !== ws[1] && n2 === motion.n, `tab 2: workspace ${ws[1]} (tab 1: ${ws[0]}), the bundled original of ${n2} frames`);
  const sample = fs.readFileSync(path.join(path.dirname(webDir), 'data', 'cmu_01_01_30fps.bvh'), 'utf8').split('\n');
  const ft = sample.findIndex((l) => l.startsWith('Frame Time'));
  const clip = [...sample.slice(0, ft - 1), 'Frames: 150', sample[ft], ...sample.slice(ft + 1 + 200, ft + 1 + 350)].join('\n') + '\n';
  await page2.setInputFiles('#upload', { name: 'clip150.bvh', mimeType: 'application/octet-stream', buffer: Buffer.from(clip) });
  await page2.waitForFunction(() => /^loaded clip150/.test(document.getElementById('status-text').textContent));
  const box2 = await page2.locator('#sketch').boundingBox();
  const c2 = { x: box2.x + box2.width / 2, y: box2.y + box2.height / 2 };
  await page2.mouse.move(c2.x + r, c2.y);
  await page2.mouse.down();
  for (let i = 1; i <= 48; ++i) {
    await page2.mouse.move(c2.x + r * Math.cos((2 * Math.PI * i) / 48), c2.y + r * Math.sin((2 * Math.PI * i) / 48));
    await page2.waitForTimeout(35);
  }
  await page2.mouse.up();
  const done2 = await waitDone(null, page2);
  const r2 = await page2.evaluate(() => ({ error: window.__mamm.error, n: window.__mamm.motion.frame_count, max: window.__mamm.result ? Math.max(...window.__mamm.result.matches) : -1 }));
  r2.error = r2.error || done2.error;
  check(!r2.error && r2.max < r2.n, `tab 2 aligned to its own ${r2.n}-frame upload (latest original frame used ${r2.max}; error: ${r2.error})`);
  const t1 = await page.evaluate(() => ({ n: window.__mamm.motion.frame_count, name: window.__mamm.motion.name }));
  check(t1.n === up && t1.name !== 'clip150.bvh', `tab 1 still has its own original: ${t1.name}, ${t1.n} frames`);
  await page2.close();

  // 8. A page of another site (another loopback port) cannot drive the studio: its requests
  //    carry its own Origin and no token cookie (SameSite=Strict).
  const evil = http.createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html' });
    res.end('<!doctype html><title>evil</title>');
  });
  await new Promise((ok) => evil.listen(0, '127.0.0.1', ok));
  const evilPage = await ctx.newPage();
  expectRefusals = true;
  evilPage.on('console', () => {});
  await evilPage.goto(`http://127.0.0.1:${evil.address().port}/`);
  const attack = await evilPage.evaluate(async (base) => {
    const out = {};
    // a "simple" request that browsers send without a preflight
    try { await fetch(`${base}/api/motion?name=evil.bvh`, { method: 'POST', mode: 'no-cors', credentials: 'include', headers: { 'Content-Type': 'text/plain' }, body: 'HIERARCHY' }); out.post = 'sent'; } catch (e) { out.post = String(e); }
    try { const r = await fetch(`${base}/api/motion`, { credentials: 'include' }); out.read = r.status; } catch (e) { out.read = `blocked: ${e.message}`; }
    return out;
  }, srv.base);
  expectRefusals = false;
  await evilPage.close();
  evil.close();
  // its POST names no workspace: the default one, which still has the bundled original
  const still = await page.evaluate(async () => (await fetch('/api/motion')).json());
  check(/^blocked/.test(String(attack.read)) && still.name && still.name.endsWith('cmu_01_01_30fps.bvh'),
    `another site's page: its read ${attack.read}; the default workspace's original still ${still.name}`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  const stop = await srv.stop();
  check(stop.code === 0 && /stopped/.test(srv.stderr), `server stopped cleanly (exit ${stop.code}, signal ${stop.signal})`);
}
check(pageErrors.length === 0, `no errors in the page${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
finish();
