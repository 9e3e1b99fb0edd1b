// The 3D preview: a stick figure (bones as line segments, joints as points) from the joint
// positions the API returns, the character's left limbs in one colour and its right in another, a
// facing arrow and the planted feet on the ground, an optional root trail, an orbit camera, a
// ground grid, and loop playback. Positions are Y up (the API's frames), in file units.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

// Segments (a, b) of point indices: every joint to its parent, every end site to its joint.
export function boneSegments(clip) {
  const parents = clip.joints.parents;
  const segs = [];
  for (let j = 0; j < parents.length; ++j) if (parents[j] >= 0) segs.push([parents[j], j]);
  clip.end_sites.parents.forEach((j, e) => segs.push([j, parents.length + e]));
  return segs;
}

// The root's path on the ground as a flat ribbon `width` wide (file units), not a line: WebGL
// draws lines one pixel wide whatever is asked, too thin to see behind the figure. Two vertices
// per frame at (x, 0, z) of the root, either side of the path; the side is the normal of the
// path through the neighbouring frames, kept from the last frame that moved while the root
// stands still. Triangles join frame f to f + 1.
export function trailRibbon(frames, width) {
  const n = frames.length, pos = new Float32Array(6 * n), index = [];
  let nx = 1, nz = 0;
  for (let f = 0; f < n; ++f) {
    const a = frames[Math.max(f - 1, 0)], b = frames[Math.min(f + 1, n - 1)];
    const dx = b[0] - a[0], dz = b[2] - a[2], len = Math.hypot(dx, dz);
    if (len > 1e-9 * width) { nx = -dz / len; nz = dx / len; }
    const x = frames[f][0], z = frames[f][2], h = width / 2;
    pos.set([x + h * nx, 0, z + h * nz, x - h * nx, 0, z - h * nz], 6 * f);
    if (f + 1 < n) index.push(2 * f, 2 * f + 1, 2 * f + 2, 2 * f + 1, 2 * f + 3, 2 * f + 2);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  g.setIndex(index);
  return g;
}

// The character's side a joint name says: 'left', 'right' or null (the middle). Words as in
// motion::find_feet (src/motion/feet.cpp): split at _ . : - and spaces and at case changes
// ("LeftUpLeg" -> left up leg, "LThumb" -> l thumb, "CC_Base_L_Thigh" -> cc base l thigh,
// "lShin" -> l shin, "mixamorig:RightHand" -> mixamorig right hand); "left"/"l" is left,
// "right"/"r" is right.
export function sideOfName(name) {
  const words = String(name)
    .replace(/([a-z0-9])([A-Z])/g, '$1 $2').replace(/([A-Z]+)([A-Z][a-z])/g, '$1 $2')
    .toLowerCase().split(/[\s_.:\-]+/).filter(Boolean);
  for (const w of words) {
    if (w === 'left' || w === 'l') return 'left';
    if (w === 'right' || w === 'r') return 'right';
  }
  return null;
}

// Side per point of a clip's frame rows (joints, then end sites): a joint's from its own name, else
// the nearest named ancestor's (a "LeftHandIndex1" chain stays left); an end site its joint's.
export function pointSides(clip) {
  const names = clip.joints.names || [], parents = clip.joints.parents;
  const sides = parents.map((_, j) => sideOfName(names[j] || ''));
  for (let j = 0; j < parents.length; ++j) if (!sides[j] && parents[j] >= 0 && sides[parents[j]]) sides[j] = sides[parents[j]];
  return [...sides, ...clip.end_sites.parents.map((j) => sides[j])];
}

// The character's heading in the ground plane (Y up): the mean of its left chains' first two joints
// (hip joint and thigh, clavicle and upper arm: the first joints of a side, whose parents are in the
// middle, may sit on the spine, as CMU's LHipJoint does) minus the right's, turned a quarter about
// +Y, gives forward ([-dz, dx]; a BVH facing +Z has its left at +X). Null when the names say no
// sides or the two sides coincide. `row`: one frame's flat positions; `sides`: pointSides(clip).
export function facing(row, clip, sides) {
  const parents = clip.joints.parents;
  const acc = { left: [0, 0, 0], right: [0, 0, 0] };
  const depth = [];  // 1 for a side's first joint, 2 for its child, ...
  for (let j = 0; j < parents.length; ++j) {
    const s = sides[j], p = parents[j];
    depth[j] = !s ? 0 : p >= 0 && sides[p] === s ? depth[p] + 1 : 1;
    if (!s || depth[j] > 2) continue;
    acc[s][0] += row[3 * j]; acc[s][1] += row[3 * j + 2]; acc[s][2] += 1;
  }
  if (!acc.left[2] || !acc.right[2]) return null;
  const dx = acc.left[0] / acc.left[2] - acc.right[0] / acc.right[2];
  const dz = acc.left[1] / acc.left[2] - acc.right[1] / acc.right[2];
  const n = Math.hypot(dx, dz);
  return n > 1e-3 * (clip.extent || 1) ? [-dz / n, dx / n] : null;
}

export const SIDE_COLORS = { left: 0x1f77d0, right: 0xe8590c, middle: 0x3a3a3a };

// A ground grid of `divisions` cells across `size`, in the XZ plane, as short segments (one per
// cell side) rather than GridHelper's lines across the whole grid: a line that passes behind the
// camera is dropped whole by some WebGL implementations (headless Chromium's SwiftShader drew only
// the far part of the grid, so the ground looked as if it lay at hip height); short segments
// are clipped one by one. The two centre lines are darker.
export function groundGrid(size, divisions) {
  const half = size / 2, step = size / divisions;
  const pos = [], col = [];
  const dark = [0.6, 0.6, 0.6], light = [0.8, 0.8, 0.8];
  for (let i = 0; i <= divisions; ++i) {
    const u = -half + i * step;
    const c = i === divisions / 2 ? dark : light;
    for (let k = 0; k < divisions; ++k) {
      const a = -half + k * step, b = a + step;
      pos.push(u, 0, a, u, 0, b, a, 0, u, b, 0, u);
      for (let n = 0; n < 4; ++n) col.push(...c);
    }
  }
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
  geo.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
  const grid = new THREE.LineSegments(geo, new THREE.LineBasicMaterial({ vertexColors: true, toneMapped: false }));
  grid.frustumCulled = false;
  return grid;
}

export class Viewer {
  constructor(container) {
    this.container = container;
    this.clip = null;       // {fps, frames: [[x, y, z, ...]], joints, end_sites, extent}
    this.frame = 0;
    this.playing = false;
    this.follow = true;
    this.onFrame = () => {};
    this.time = 0;
    this.webgl = true;
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      this.webgl = false;
      container.textContent = 'WebGL is not available in this browser: the 3D view is off (' + e.message + ')';
      const loop = (t) => { this.tick(t); requestAnimationFrame(loop); };
      requestAnimationFrame(loop);
      return;
    }
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xeef1f4);
    this.camera = new THREE.PerspectiveCamera(45, 4 / 3, 0.1, 10000);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.grid = null;
    this.boneMat = new THREE.LineBasicMaterial({ vertexColors: true, toneMapped: false });
    this.jointMat = new THREE.PointsMaterial({ vertexColors: true, size: 5, sizeAttenuation: false, toneMapped: false });
    this.showTrail = false;  // the root's path over the whole clip, on the ground
    this.ground = new THREE.Group();  // facing arrow, planted-feet discs and trail, at the floor
    this.ground.renderOrder = 1;
    this.scene.add(this.ground);
    this.lines = null;
    this.points = null;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    const loop = (t) => { this.tick(t); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
  }

  resize() {
    if (!this.webgl) return;
    const w = this.container.clientWidth || 400, h = this.container.clientHeight || 300;
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Shows a clip (the original or a result); keeps the camera unless `frameCamera`.
  setClip(clip, frameCamera = false) {
    this.clip = clip;
    this.segments = boneSegments(clip);
    this.frame = Math.min(this.frame, clip.frames.length - 1);
    if (!this.webgl) { this.onFrame(this.frame); return; }
    const n = clip.frames[0].length / 3;
    if (this.lines) { this.scene.remove(this.lines); this.lines.geometry.dispose(); }
    if (this.points) { this.scene.remove(this.points); this.points.geometry.dispose(); }
    const lg = new THREE.BufferGeometry();
    lg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(this.segments.length * 6), 3));
    // Colours: a bone takes its child's side (left blue, right orange, the middle dark grey).
    this.sides = pointSides(clip);
    const rgb = (side) => new THREE.Color(SIDE_COLORS[side || 'middle']);
    const lc = new Float32Array(this.segments.length * 6);
    this.segments.forEach(([, b], i) => { const c = rgb(this.sides[b]); lc.set([c.r, c.g, c.b, c.r, c.g, c.b], 6 * i); });
    lg.setAttribute('color', new THREE.BufferAttribute(lc, 3));
    this.lines = new THREE.LineSegments(lg, this.boneMat);
    this.lines.frustumCulled = false;
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(n * 3), 3));
    const pc = new Float32Array(n * 3);
    for (let i = 0; i < n; ++i) { const c = rgb(this.sides[i]); pc.set([c.r, c.g, c.b], 3 * i); }
    pg.setAttribute('color', new THREE.BufferAttribute(pc, 3));
    this.points = new THREE.Points(pg, this.jointMat);
    this.points.frustumCulled = false;
    this.scene.add(this.lines, this.points);
    const ext = clip.extent || 1;
    if (!this.grid || this.gridExtent !== ext) {
      if (this.grid) { this.scene.remove(this.grid); this.grid.geometry.dispose(); }
      this.grid = groundGrid(ext * 12, 24);
      this.gridExtent = ext;
      this.scene.add(this.grid);
    }
    // The floor at the original's lowest foot height (the API's `floor`, along +Y), so a viewer
    // sees at once whether the character floats or sinks.
    this.grid.position.y = Number.isFinite(clip.floor) ? clip.floor : 0;
    this.buildGround(clip, ext);
    if (frameCamera || !this.framed) {
      // Aimed at the middle of the body's height on the first frame, not at the root joint:
      // Character Creator and Blender rigs have their root on the floor under the hips (the
      // camera looked at the feet and cut the body off at the waist).
      const p = this.root(0), f0 = clip.frames[0];
      let lo = Infinity, hi = -Infinity;
      for (let i = 1; i < f0.length; i += 3) { lo = Math.min(lo, f0[i]); hi = Math.max(hi, f0[i]); }
      const mid = Number.isFinite(lo) ? 0.5 * (lo + hi) : p[1];
      this.controls.target.set(p[0], mid, p[2]);
      this.camera.position.set(p[0] + ext * 1.3, mid + ext * 0.35, p[2] + ext * 1.3);
      this.framed = true;
    }
    this.update();
  }

  // The ground marks of a clip: a flat arrow (the facing), one disc per contact joint (shown on
  // the frames the API's `feet.frames` marks it planted, in its side's colour) and the root's
  // path. All lie a hair above the floor so that the grid does not hide them.
  buildGround(clip, ext) {
    for (const o of [...this.ground.children]) { this.ground.remove(o); o.geometry.dispose(); o.material.dispose(); }
    this.ground.position.y = (Number.isFinite(clip.floor) ? clip.floor : 0) + 0.004 * ext;
    const flat = (geo, color, opacity = 1) => {
      const m = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ color, side: THREE.DoubleSide, transparent: opacity < 1, opacity, depthWrite: false, toneMapped: false }));
      m.rotation.x = -Math.PI / 2;  // the XY shape onto the XZ ground
      m.frustumCulled = false;
      return m;
    };
    // arrow pointing +Y in its shape, so after the rotation it points -Z; turned by rotation.z
    const a = new THREE.Shape();
    const L = 0.32 * ext, W = 0.05 * ext, H = 0.12 * ext;
    a.moveTo(-W / 2, 0); a.lineTo(W / 2, 0); a.lineTo(W / 2, L - H); a.lineTo(H * 0.6, L - H);
    a.lineTo(0, L); a.lineTo(-H * 0.6, L - H); a.lineTo(-W / 2, L - H); a.closePath();
    this.arrow = flat(new THREE.ShapeGeometry(a), 0x2e7d32, 0.85);
    this.ground.add(this.arrow);
    const feet = clip.feet || { joints: [], sides: [], frames: [] };
    this.feet = feet.frames.length === clip.frames.length ? feet : { joints: [], sides: [], frames: [] };
    this.discs = this.feet.joints.map((j, i) => {
      const d = flat(new THREE.RingGeometry(0.025 * ext, 0.05 * ext, 24), SIDE_COLORS[this.feet.sides[i]] || SIDE_COLORS.middle, 0.9);
      this.ground.add(d);
      return d;
    });
    this.trail = new THREE.Mesh(trailRibbon(clip.frames, 0.015 * ext),
      new THREE.MeshBasicMaterial({ color: 0x8e44ad, side: THREE.DoubleSide, transparent: true, opacity: 0.95, depthWrite: false, toneMapped: false }));
    this.trail.renderOrder = 1;  // over the arrow and the discs, which lie along the same path
    this.trail.frustumCulled = false;
    this.trail.visible = this.showTrail;
    this.ground.add(this.trail);
  }

  setTrail(on) { this.showTrail = on; if (this.trail) this.trail.visible = on; }

  // What the ground shows on the current frame (for tests): the facing [x, z] or null, and per
  // contact joint whether its disc is shown.
  groundState() {
    return { facing: this.facingNow, planted: (this.discs || []).map((d) => d.visible), trail: !!(this.trail && this.trail.visible) };
  }

  root(f) { const r = this.clip.frames[f]; return [r[0], r[1], r[2]]; }

  // Joint and end-site positions of the shown frame (flat [x, y, z, ...]); for tests too.
  positions() { return this.clip ? this.clip.frames[this.frame].slice() : []; }

  setFrame(f) {
    if (!this.clip) return;
    const n = this.clip.frames.length;
    this.frame = ((Math.round(f) % n) + n) % n;
    this.time = this.frame / (this.clip.fps || 30);
    this.update();
  }

  update() {
    if (!this.clip) return;
    const row = this.clip.frames[this.frame];
    if (this.webgl) {
      const lp = this.lines.geometry.attributes.position.array;
      this.segments.forEach(([a, b], i) => {
        for (let k = 0; k < 3; ++k) { lp[6 * i + k] = row[3 * a + k]; lp[6 * i + 3 + k] = row[3 * b + k]; }
      });
      this.lines.geometry.attributes.position.needsUpdate = true;
      this.points.geometry.attributes.position.array.set(row);
      this.points.geometry.attributes.position.needsUpdate = true;
      // The ground stays under the character however far it walks (a clip that leaves a fixed
      // grid shows it floating against a distant horizon); snapped to whole cells, so its lines
      // stand still on the ground while the character moves over them.
      const cell = (this.gridExtent * 12) / 24;
      this.grid.position.x = Math.round(row[0] / cell) * cell;
      this.grid.position.z = Math.round(row[2] / cell) * cell;
      this.facingNow = facing(row, this.clip, this.sides);
      this.arrow.visible = !!this.facingNow;
      if (this.facingNow) {
        this.arrow.position.set(row[0], 0, row[2]);
        // the shape's +Y became -Z; rotation.z (about the shape's normal, now +Y) turns it
        this.arrow.rotation.z = Math.atan2(-this.facingNow[0], -this.facingNow[1]);
      }
      const planted = this.feet.frames[this.frame] || [];
      this.discs.forEach((d, i) => {
        const j = this.feet.joints[i];
        d.visible = planted[i] === 1;
        d.position.set(row[3 * j], 0, row[3 * j + 2]);
      });
      if (this.follow) {
        const dx = row[0] - this.controls.target.x, dz = row[2] - this.controls.target.z;
        this.controls.target.x += dx; this.controls.target.z += dz;
        this.camera.position.x += dx; this.camera.position.z += dz;
      }
    }
    this.onFrame(this.frame);
  }

  play() { this.playing = true; this.last = undefined; }
  pause() { this.playing = false; }

  tick(t) {
    if (this.playing && this.clip) {
      if (this.last !== undefined) {
        this.time += (t - this.last) / 1000;
        const n = this.clip.frames.length;
        const f = Math.floor(this.time * (this.clip.fps || 30)) % n;  // loop playback
        if (f !== this.frame) { this.frame = f; this.update(); }
      }
      this.last = t;
    }
    if (this.webgl) {
      this.controls.update();
      this.renderer.render(this.scene, this.camera);
    }
  }
}
