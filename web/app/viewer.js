// The 3D preview: a stick figure (bones as line segments, joints as points) from the joint
// positions the API returns, an orbit camera, a ground grid, and loop playback.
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
    this.boneMat = new THREE.LineBasicMaterial({ color: 0x1f3b5a });
    this.jointMat = new THREE.PointsMaterial({ color: 0xc0392b, size: 4, sizeAttenuation: false });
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
    this.lines = new THREE.LineSegments(lg, this.boneMat);
    this.lines.frustumCulled = false;
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(n * 3), 3));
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
    if (frameCamera || !this.framed) {
      const p = this.root(0);
      this.controls.target.set(p[0], p[1] * 0.8, p[2]);
      this.camera.position.set(p[0] + ext * 1.3, ext * 0.9, p[2] + ext * 1.3);
      this.framed = true;
    }
    this.update();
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
