// three.js reads our BVH files as we do: every BVH under ../shared/data/motion, the bundled clips,
// assimp's Boxing_Toes.bvh (one frame line more than declared) and an alignment output of each
// skeleton family are re-written by `mamm convert` (or written by `mamm align`), loaded with
// three.js' BVHLoader (web/node_modules, the version web/package-lock.json pins), and the world
// position of every joint, on sampled frames, is compared with our forward kinematics of the
// source file (mamm_fk_json): within 1e-4 of the skeleton height (rest extent) on every sampled
// frame. BVHLoader adds a joint's OFFSET to its position channels (Blender replaces it), so this
// fails for a file written with a non-zero OFFSET beside position channels.
//
//   MAMM_CLI=build/ci/apps/mamm/mamm MAMM_FK_JSON=build/ci/tests/io/mamm_fk_json MAMM_WEB=web \
//   MAMM_DATA=data MAMM_SHARED_DATA=../shared/data MAMM_TEST_OUT=/tmp/x node --test tests/io/threejs_bvh.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const CLI = process.env.MAMM_CLI;
const FK = process.env.MAMM_FK_JSON;
const WEB = process.env.MAMM_WEB || 'web';
const DATA = process.env.MAMM_DATA || 'data';
const SHARED = process.env.MAMM_SHARED_DATA || '../shared/data';
const OUT = process.env.MAMM_TEST_OUT || fs.mkdtempSync('/tmp/mamm-threejs-');
const BOXING = '/usr/share/assimp/models/BVH/Boxing_Toes.bvh';
assert.ok(CLI && FK, 'set MAMM_CLI and MAMM_FK_JSON');
const TOLERANCE = 1e-4;  // of the skeleton height
const SAMPLES = 40;      // frames compared per file (first and last included)

const threeDir = path.join(WEB, 'node_modules', 'three');
const haveThree = fs.existsSync(path.join(threeDir, 'examples/jsm/loaders/BVHLoader.js'));
let THREE;
let BVHLoader;
if (haveThree) {
  THREE = await import(pathToFileURL(path.join(threeDir, 'build/three.module.js')).href);
  ({ BVHLoader } = await import(pathToFileURL(path.join(threeDir, 'examples/jsm/loaders/BVHLoader.js')).href));
}

function bvhFiles(dir) {
  if (!fs.existsSync(dir)) return [];
  const out = [];
  for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, e.name);
    if (e.isDirectory()) out.push(...bvhFiles(p));
    else if (e.name.endsWith('.bvh')) out.push(p);
  }
  return out.sort();
}

function run(exe, args) {
  return execFileSync(exe, args, { encoding: 'utf8', maxBuffer: 1 << 30, stdio: ['ignore', 'pipe', 'pipe'] });
}

// Joint world positions in three.js of `text` on the frames `sampled`: the clip's position and
// quaternion tracks applied to the bones (end sites left out), then matrixWorld.
function threePositions(text, sampled, frames) {
  const { skeleton, clip } = new BVHLoader().parse(text);
  const tracks = new Map(clip.tracks.map((t) => [t.name, t]));
  const joints = skeleton.bones.filter((b) => tracks.has(`${b.name}.quaternion`));
  for (const b of joints) {
    assert.equal(tracks.get(`${b.name}.quaternion`).times.length, frames, `${b.name}: frame count`);
  }
  const root = skeleton.bones[0];
  const p = new THREE.Vector3();
  return {
    names: joints.map((b) => b.name),
    rows: sampled.map((f) => {
      for (const b of joints) {
        b.position.fromArray(tracks.get(`${b.name}.position`).values, 3 * f);
        b.quaternion.fromArray(tracks.get(`${b.name}.quaternion`).values, 4 * f);
      }
      root.updateMatrixWorld(true);
      return joints.flatMap((b) => p.setFromMatrixPosition(b.matrixWorld).toArray());
    }),
  };
}

// Compares three.js' reading of `written` with our FK of `source`; returns the worst error as a
// fraction of the skeleton height.
function compare(source, written) {
  const fk = JSON.parse(run(FK, [source, '--frames', String(SAMPLES)]));
  const three = threePositions(fs.readFileSync(written, 'utf8'), fk.sampled, fk.frames);
  assert.deepEqual(three.names, fk.joints.map((n) => n.split(/\s+/)[0]), `${written}: joint names`);
  let worst = 0;
  let where = '';
  fk.sampled.forEach((f, i) => {
    const a = fk.positions[i];
    const b = three.rows[i];
    for (let j = 0; j < fk.joints.length; ++j) {
      const d = Math.hypot(a[3 * j] - b[3 * j], a[3 * j + 1] - b[3 * j + 1], a[3 * j + 2] - b[3 * j + 2]) / fk.rest_extent;
      if (d > worst) { worst = d; where = `frame ${f}, joint ${fk.joints[j]}`; }
    }
  });
  assert.ok(worst <= TOLERANCE, `${written}: three.js is ${worst.toExponential(2)} skeleton heights from our FK at ${where}`);
  return worst;
}

const skip = !haveThree ? `three.js missing in ${threeDir} (scripts/install-studio-deps.sh)` : false;

// Position channels on non-root joints, as a Blender re-export writes them: 'Chest' repeats its
// OFFSET up to rounding (the writer drops them), 'Arm' moves (the writer keeps them, OFFSET 0 0 0).
const BLENDER_LIKE = `HIERARCHY
ROOT Hips
{
  OFFSET 0 95 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 20 1
    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    JOINT Arm
    {
      OFFSET 15 10 0
      CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 25 0 0
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
1 90 2 10 20 30 0.000001 20 0.999999 5 0 0 15 10 0 0 0 45
2 91 3 20 30 40 0 20.000001 1 0 5 0 16 11 1 0 45 0
3 92 4 30 40 50 0 20 1 0 0 5 17 12 2 45 0 0
`;

test('every shared and bundled BVH, re-written by mamm convert, reads the same in three.js', { skip }, () => {
  fs.mkdirSync(OUT, { recursive: true });
  const blender = path.join(OUT, 'blender_like.bvh');
  fs.writeFileSync(blender, BLENDER_LIKE);
  const files = [...bvhFiles(path.join(SHARED, 'motion')), ...bvhFiles(DATA), blender];
  if (fs.existsSync(BOXING)) files.push(BOXING);
  let worst = 0;
  for (const [i, f] of files.entries()) {
    const out = path.join(OUT, `convert_${i}.bvh`);
    run(CLI, ['convert', f, out]);
    worst = Math.max(worst, compare(f, out));
    if (f === blender) {
      const text = fs.readFileSync(out, 'utf8');
      assert.match(text, /JOINT Chest\n\t\{\n\t\tOFFSET 0 20 1\n\t\tCHANNELS 3 /, text);
      assert.match(text, /JOINT Arm\n\t\t\{\n\t\t\tOFFSET 0 0 0\n\t\t\tCHANNELS 6 /, text);
    }
    fs.rmSync(out);
  }
  console.log(`# ${files.length} files, worst ${worst.toExponential(2)} skeleton heights`);
});

// One alignment per skeleton family that is present: the bundled CMU clip (cgspeed skeleton, Y up,
// root OFFSET 0), a Character Creator library clip (root OFFSET 0 105 0 beside position channels)
// and the SecondLife-skeleton clip; a short sine control, one stage.
test('alignment outputs of each skeleton family read the same in three.js', { skip }, () => {
  const families = [
    path.join(DATA, 'cmu_01_01_30fps.bvh'),
    path.join(SHARED, 'motion/cmu_cc_library/001_08.bvh'),
    path.join(SHARED, 'motion/cmu_sl/60_10_scaled.bvh'),
  ].filter((f) => fs.existsSync(f));
  assert.ok(families.length > 0, `no clip found (${DATA}, ${SHARED})`);
  fs.mkdirSync(OUT, { recursive: true });
  const control = path.join(OUT, 'sine.csv');
  fs.writeFileSync(control, Array.from({ length: 90 }, (_, i) => Math.sin((2 * Math.PI * i) / 30).toFixed(6)).join('\n') + '\n');
  for (const [i, f] of families.entries()) {
    const out = path.join(OUT, `align_${i}.bvh`);
    run(CLI, ['align', '--motion', f, '--control', control, '--control-type', 'wave', '--out', out,
      '--stages', '1', '--rounds', '2']);
    compare(out, out);
  }
});
