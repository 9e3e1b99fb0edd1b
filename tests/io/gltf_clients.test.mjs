// glTF export through the real clients (node --test): for one clip of each skeleton family, and for
// align outputs, `mamm convert` / `mamm align` write .glb and .gltf; the Khronos glTF-Validator
// (npm gltf-validator) must report no error and no warning, and three.js's GLTFLoader must load
// the file into a skinned armature whose joint and End Site world positions, with the animation
// applied at every frame time (AnimationMixer), match our forward kinematics (mamm_fk_json,
// converted by the documented unit and axis change) within 1e-4 of the skeleton's height.
// Environment: MAMM_CLI, MAMM_FK_JSON (the binaries), MAMM_WEB (web/, for node_modules),
// MAMM_DATA (the repo's data/), MAMM_SHARED_DATA (../shared/data; its clips are skipped when
// absent), MAMM_OUT (a scratch folder).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { test } from 'node:test';
import { pathToFileURL } from 'node:url';

const env = (name) => {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set`);
  return v;
};
const cli = env('MAMM_CLI');
const fkTool = env('MAMM_FK_JSON');
const web = env('MAMM_WEB');
const data = env('MAMM_DATA');
const shared = env('MAMM_SHARED_DATA');
const out = env('MAMM_OUT');
fs.mkdirSync(out, { recursive: true });

const THREE = await import(pathToFileURL(path.join(web, 'node_modules/three/build/three.module.js')));
const { GLTFLoader } = await import(
  pathToFileURL(path.join(web, 'node_modules/three/examples/jsm/loaders/GLTFLoader.js'))
);
// three's FileLoader (which GLTFLoader uses for the .gltf's data: URI, through node's fetch) reports
// progress with the DOM's ProgressEvent, which node lacks.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) {
    super(type);
    Object.assign(this, { lengthComputable: false, loaded: 0, total: 0, ...init });
  }
};
const validator = createRequire(path.join(web, 'package.json'))('gltf-validator');

// glTF's axes from the file's up axis, as include/mamm/io/write_gltf.hpp documents gltf_axes:
// p -> A p with up going to +Y.
function axes(up) {
  const s = up[0] === '-' ? -1 : 1;
  switch (up[1]) {
    case 'x': return ([x, y, z]) => [-s * y, s * x, z];
    case 'z': return ([x, y, z]) => [x, s * z, -s * y];
    default: return ([x, y, z]) => [x, s * y, s * z];
  }
}

const run = (args) => execFileSync(cli, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
const fkOf = (bvh) =>
  JSON.parse(execFileSync(fkTool, [bvh], { encoding: 'utf8', maxBuffer: 1 << 30 }));

async function validate(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: () => Promise.reject(new Error('no external resources expected')),
  });
  const bad = report.issues.messages.filter((m) => m.severity <= 1);
  assert.deepEqual(bad, [], `${file}: validator errors/warnings`);
  assert.equal(report.issues.numErrors, 0);
  assert.equal(report.issues.numWarnings, 0);
  return report;
}

function parse(file) {
  const b = fs.readFileSync(file);
  const buffer = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
  return new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
}

// Loads `file` in three.js and compares every joint and End Site world position on every frame
// with `fk` (file units; `up` and `scale` the conversion the file should have used). Returns the
// largest error relative to the height.
async function compare(file, fk, { up, scale }) {
  const gltf = await parse(file);
  const json = gltf.parser.json;
  assert.equal(json.asset.extras.file_up_axis, up, `${file}: up axis`);
  assert.equal(json.asset.extras.metres_per_file_unit, scale, `${file}: scale`);
  const nj = fk.joints.length;
  const ne = fk.end_sites.length;
  assert.equal(json.skins[0].joints.length, nj + ne);
  const nodes = [];
  for (let i = 0; i < nj + ne; ++i) nodes.push(await gltf.parser.getDependency('node', i));
  nodes.slice(0, nj).forEach((n, i) => assert.equal(json.nodes[i].name, fk.joints[i]));
  let skinned = null;
  gltf.scene.traverse((o) => { if (o.isSkinnedMesh) skinned = o; });
  assert.ok(skinned, `${file}: a SkinnedMesh`);
  assert.equal(skinned.skeleton.bones.length, nj + ne);
  for (const n of nodes) assert.ok(n.isBone, `${file}: node ${n.name} is a Bone`);

  const toGltf = axes(up);
  const height = fk.rest_extent * scale;
  const mixer = new THREE.AnimationMixer(gltf.scene);
  assert.equal(gltf.animations.length, 1);
  const action = mixer.clipAction(gltf.animations[0]);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const times = json.accessors[json.animations[0].samplers[0].input];
  assert.equal(times.count, fk.frames);
  let worst = 0;
  const p = new THREE.Vector3();
  for (let f = 0; f < fk.frames; ++f) {
    mixer.setTime(Math.fround(f / fk.fps));
    gltf.scene.updateMatrixWorld(true);
    const check = (node, xyz, what) => {
      node.getWorldPosition(p);
      const e = toGltf(xyz).map((v) => v * scale);
      const err = Math.hypot(p.x - e[0], p.y - e[1], p.z - e[2]) / height;
      worst = Math.max(worst, err);
      if (!(err <= 1e-4)) {
        assert.fail(`${file}: frame ${f}, ${what}: three.js ${p.toArray()} vs FK ${e} ` +
                    `(${err.toExponential(2)} of the height)`);
      }
    };
    const row = fk.positions[f];
    for (let j = 0; j < nj; ++j) check(nodes[j], row.slice(3 * j, 3 * j + 3), fk.joints[j]);
    const ends = fk.end_site_positions[f];
    for (let k = 0; k < ne; ++k)
      check(nodes[nj + k], ends.slice(3 * k, 3 * k + 3), `${fk.joints[fk.end_sites[k]]} End Site`);
  }
  return { worst, height };
}

// One clip per skeleton family: CMU cgspeed (ASF units, Y-up), Character Creator (cm, Y-up), the
// Character Creator library, Poser/Second Life (metres), a 30 fps decimation, the bundled sample,
// and the bundled sample turned Z-up as Blender exports it (no Z-up file is in the data).
const zUp = path.join(out, 'bundled_z_up.bvh');
execFileSync(fkTool, ['--z-up', path.join(data, 'cmu_01_01_30fps.bvh'), zUp]);
const clips = [
  { name: 'bundled_z_up', file: zUp, up: '+z' },
  { name: 'bundled', file: path.join(data, 'cmu_01_01_30fps.bvh'), up: '+y' },
  { name: 'cmu_mb', file: path.join(shared, 'motion/cmu_mb/131_01.bvh'), up: '+y' },
  { name: 'cmu_cc', file: path.join(shared, 'motion/cmu_cc/001_01.bvh'), up: '+y' },
  { name: 'cmu_cc_library', file: path.join(shared, 'motion/cmu_cc_library/001_08.bvh'), up: '+y' },
  { name: 'cmu_sl', file: path.join(shared, 'motion/cmu_sl/60_10_scaled.bvh'), up: '+y' },
  { name: 'derived_30fps', file: path.join(shared, 'motion/derived_30fps/002_01_30fps.bvh'), up: '+y' },
];

for (const clip of clips) {
  test(`convert ${clip.name} to .glb and .gltf`, { skip: !fs.existsSync(clip.file) && 'no data' },
       async () => {
    const fk = fkOf(clip.file);
    assert.equal(fk.up, clip.up, 'the up axis guessed');
    const height = fk.rest_extent * fk.gltf_scale;
    assert.ok(height > 1.0 && height < 2.2, `${clip.name}: ${height} m is a human's size`);
    for (const ext of ['glb', 'gltf']) {
      const file = path.join(out, `${clip.name}.${ext}`);
      run(['convert', clip.file, file]);
      const report = await validate(file);
      const r = await compare(file, fk, { up: fk.up, scale: fk.gltf_scale });
      console.log(`${clip.name}.${ext}: ${fk.frames} frames, ${fs.statSync(file).size} bytes, ` +
                  `height ${r.height.toFixed(3)} m, worst ${r.worst.toExponential(2)} of it; ` +
                  `validator infos ${report.issues.numInfos}, hints ${report.issues.numHints}`);
    }
  });
}

test('convert --up and --gltf-scale override the guesses', async () => {
  const src = path.join(data, 'cmu_01_01_30fps.bvh');
  const fk = fkOf(src);
  const file = path.join(out, 'bundled_forced.glb');
  run(['convert', src, file, '--up', '-x', '--gltf-scale', '0.02']);
  await validate(file);
  await compare(file, fk, { up: '-x', scale: 0.02 });
});

// align outputs: --out X.glb writes the same motion as --out X.bvh (the FK reference).
const aligned = [
  { name: 'bundled', file: path.join(data, 'cmu_01_03_30fps_12s.bvh') },
  { name: 'cmu_cc_library', file: path.join(shared, 'motion/cmu_cc_library/002_07.bvh') },
  { name: 'bundled_z_up', file: zUp },
];
for (const clip of aligned) {
  test(`align ${clip.name} --out .glb`, { skip: !fs.existsSync(clip.file) && 'no data' }, async () => {
    const common = ['align', '--motion', clip.file, '--control', path.join(data, 'wave_chirp.json'),
                    '--seconds', '4', '--stages', '2', '--rounds', '4'];
    const bvh = path.join(out, `align_${clip.name}.bvh`);
    const glb = path.join(out, `align_${clip.name}.glb`);
    run([...common, '--out', bvh]);
    run([...common, '--out', glb]);
    const fk = fkOf(bvh);
    await validate(glb);
    const r = await compare(glb, fk, { up: fk.up, scale: fk.gltf_scale });
    console.log(`align ${clip.name}: ${fk.frames} frames, worst ${r.worst.toExponential(2)}`);
  });
}
