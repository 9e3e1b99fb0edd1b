// The left canvas: draw the control (a 2-D sketch, a 1-D waveform or a painted label strip) with
// pointer events (mouse, touch and pen; timestamps kept), and place, move and delete keyframes.
export const FPS = 30;
export const LABEL_COLORS = { A: '#4e79a7', B: '#f28e2b', C: '#59a14f', D: '#e15759' };

let nextKeyId = 1;
export function keyId() { return nextKeyId++; }

// Position on a timed polyline [[x, y, t], ...] at time t (clamped to its ends).
export function pointAtTime(points, t) {
  if (!points.length) return null;
  if (t <= points[0][2]) return points[0];
  for (let i = 1; i < points.length; ++i) {
    if (points[i][2] >= t) {
      const a = points[i - 1], b = points[i];
      const w = b[2] > a[2] ? (t - a[2]) / (b[2] - a[2]) : 1;
      return [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), t];
    }
  }
  return points[points.length - 1];
}

export class ControlCanvas {
  constructor(canvas, state, onChange) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.state = state;        // shared app state (mode, tool, control data, keyframes, …)
    this.onChange = onChange;  // (what) => void, what = 'control' | 'keys'
    this.drag = null;
    this.playhead = null;      // output frame shown by the viewer, or null
    this.onPen = null;         // (what) => void, what = 'down' | 'move' | 'up': the pen drawing a sketch stroke (live.js)
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('pointercancel', (e) => this.up(e));
    canvas.addEventListener('contextmenu', (e) => { e.preventDefault(); this.deleteAt(this.pos(e)); });
    this.draw();
  }

  get W() { return this.canvas.width; }
  get H() { return this.canvas.height; }

  pos(e) {
    const r = this.canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * this.W / r.width, (e.clientY - r.top) * this.H / r.height];
  }

  // ---- the control's own coordinates ------------------------------------------------------------

  duration() {
    const s = this.state;
    if (s.mode === 'sketch') {
      const p = s.sketch.flat();
      return p.length > 1 ? p[p.length - 1][2] - p[0][2] : 0;
    }
    return s.length;
  }
  frames() { return Math.floor(this.duration() * FPS + 1e-6) + 1; }
  timeAtX(x) { return Math.min(Math.max(x / this.W, 0), 1) * this.state.length; }
  xAtTime(t) { return (t / this.state.length) * this.W; }
  valueAtY(y) { return 1 - 2 * Math.min(Math.max(y / this.H, 0), 1); }
  yAtValue(v) { return (1 - v) / 2 * this.H; }
  sketchPoints() {
    const p = this.state.sketch.flat();
    const t0 = p.length ? p[0][2] : 0;
    return p.map(([x, y, t]) => [x, y, t - t0]);
  }

  // Where a keyframe is drawn.
  keyPos(k, kind) {
    const s = this.state;
    if (kind === 'soft' && k.point) return k.point;
    if (kind === 'soft' && k.value) return [k.x ?? this.W / 2, this.yAtValue(k.value[0])];
    if (s.mode === 'sketch') {
      const p = pointAtTime(this.sketchPoints(), k.time);
      return p ? [p[0], p[1]] : [0, 0];
    }
    return [this.xAtTime(k.time), s.mode === 'wave' ? this.yAtValue(this.waveValue(k.time)) : this.H / 2];
  }

  // Where a keyframe sits on the control, in the words of the keys list: its time in seconds and
  // control frame (a sketch's soft key by the nearest point of the curve), and the original pose
  // it asks for, by frame and time (`fps`: the original's).
  describeKey(k, fps = FPS) {
    const pose = `pose ${k.frame} (${(k.frame / fps).toFixed(2)} s)`;
    let t = k.time, near = false;
    if (k.point && this.state.mode === 'sketch') { t = this.timeNear(k.point, Infinity); near = true; }
    if (k.value && t === undefined) return `${pose} at value ${k.value[0].toFixed(2)}`;
    if (t === null || t === undefined) return pose;
    return `${pose} ${near ? 'near' : 'at'} ${t.toFixed(2)} s (frame ${Math.round(t * FPS)})`;
  }

  // Nearest time on the control to a canvas point (for hard keyframes); null when the curve is
  // farther than `maxDist` canvas pixels.
  timeNear(p, maxDist = 40) {
    const s = this.state;
    if (s.mode !== 'sketch') return this.timeAtX(p[0]);
    let best = null, bd = Infinity;
    const pts = this.sketchPoints();
    for (let i = 0; i + 1 < pts.length; ++i) {
      const a = pts[i], b = pts[i + 1];
      const dx = b[0] - a[0], dy = b[1] - a[1];
      const l2 = dx * dx + dy * dy;
      const w = l2 > 0 ? Math.min(Math.max(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2, 0), 1) : 0;
      const qx = a[0] + w * dx, qy = a[1] + w * dy;
      const d = Math.hypot(p[0] - qx, p[1] - qy);
      if (d < bd) { bd = d; best = a[2] + w * (b[2] - a[2]); }
    }
    return bd <= maxDist ? best : null;
  }

  waveValue(t) {
    const v = this.waveSamples();
    const f = Math.min(Math.max(Math.round(t * FPS), 0), v.length - 1);
    return v[f] ?? 0;
  }

  // Wave samples with the unpainted ones filled by linear interpolation (0 when none is painted).
  waveSamples() {
    const w = this.state.wave;
    const out = w.slice();
    const set = [];
    w.forEach((v, i) => { if (v !== null && v !== undefined) set.push(i); });
    if (!set.length) return out.fill(0);
    for (let i = 0; i < out.length; ++i) {
      if (out[i] !== null && out[i] !== undefined) continue;
      const after = set.find((j) => j > i), before = [...set].reverse().find((j) => j < i);
      if (before === undefined) out[i] = w[after];
      else if (after === undefined) out[i] = w[before];
      else out[i] = w[before] + (w[after] - w[before]) * (i - before) / (after - before);
    }
    return out;
  }

  hitKey(p) {
    const k = this.state.keys;
    for (const kind of ['hard', 'soft']) {
      for (const key of k[kind]) {
        const q = this.keyPos(key, kind);
        if (Math.hypot(q[0] - p[0], q[1] - p[1]) <= 12) return { kind, key };
      }
    }
    return null;
  }

  deleteAt(p) {
    const hit = this.hitKey(p);
    if (!hit) return;
    const list = this.state.keys[hit.kind];
    list.splice(list.indexOf(hit.key), 1);
    this.draw();
    this.onChange('keys');
  }

  // ---- pointer handling -------------------------------------------------------------------------

  down(e) {
    if (e.button === 2) return;
    const p = this.pos(e);
    const s = this.state;
    this.canvas.setPointerCapture(e.pointerId);
    const hit = this.hitKey(p);
    if (hit) {  // move a keyframe (any tool)
      this.drag = { type: 'key', ...hit, moved: false, t0: e.timeStamp };
      // a long press without moving deletes it (touch has no right button)
      this.longPress = setTimeout(() => { if (this.drag && !this.drag.moved) { this.drag = null; this.deleteAt(p); } }, 700);
      return;
    }
    if (s.tool === 'soft') {
      const key = { id: keyId(), frame: s.picked };
      if (s.mode === 'sketch') key.point = [p[0], p[1]];
      else if (s.mode === 'wave') { key.value = [this.valueAtY(p[1])]; key.x = p[0]; }
      else key.time = this.timeAtX(p[0]);
      s.keys.soft.push(key);
      this.draw();
      this.onChange('keys');
      return;
    }
    if (s.tool === 'hard') {
      const t = this.timeNear(p);
      if (t === null) { this.flash('click on the curve to place a hard keyframe'); return; }
      s.keys.hard.push({ id: keyId(), time: t, frame: s.picked });
      this.draw();
      this.onChange('keys');
      return;
    }
    // draw
    if (s.mode === 'sketch') {
      this.beginStroke(p, e.timeStamp / 1000, e.shiftKey);
      if (this.onPen) this.onPen('down');
    } else {
      this.paintFrom = p;
      this.paint(p, p);
    }
    this.drag = { type: 'draw' };
    this.draw();
  }

  move(e) {
    if (!this.drag) return;
    const s = this.state;
    const events = e.getCoalescedEvents ? e.getCoalescedEvents() : [e];
    const list = events.length ? events : [e];
    if (this.drag.type === 'key') {
      const p = this.pos(e);
      const { kind, key } = this.drag;
      const q = this.keyPos(key, kind);
      if (!this.drag.moved && Math.hypot(q[0] - p[0], q[1] - p[1]) < 3) return;
      this.drag.moved = true;
      clearTimeout(this.longPress);
      if (kind === 'soft' && key.point) key.point = p;
      else if (kind === 'soft' && key.value) { key.value = [this.valueAtY(p[1])]; key.x = p[0]; }
      else { const t = this.timeNear(p); if (t !== null) key.time = t; }
      this.draw();
      return;
    }
    for (const ev of list) {
      const p = this.pos(ev);
      if (s.mode === 'sketch') {
        this.extendStroke(p, ev.timeStamp / 1000);
      } else {
        this.paint(this.paintFrom, p);
        this.paintFrom = p;
      }
    }
    this.draw();
    if (s.mode === 'sketch' && this.onPen) this.onPen('move');
  }

  up(e) {
    if (!this.drag) return;
    clearTimeout(this.longPress);
    const d = this.drag;
    this.drag = null;
    try { this.canvas.releasePointerCapture(e.pointerId); } catch (_) { /* already released */ }
    if (d.type === 'key') { if (d.moved) this.onChange('keys'); return; }
    if (this.state.mode === 'sketch' && this.onPen) this.onPen('up');
    this.endStroke();
  }

  // A stroke, from the pointer events or from drawStroke: `t` in seconds on any clock. A stroke
  // without Shift is a new drawing: the next alignment starts from scratch (state.fresh), so the
  // same drawing gives the same output whatever was drawn before; Shift extends the drawing, an
  // edit that continues from the previous result.
  beginStroke(p, t, extend) {
    const s = this.state;
    if (!extend || !s.sketch.length) {
      s.sketch = [];
      s.fresh = true;
    }
    const last = s.sketch.flat().pop();
    this.strokeT0 = t - (last ? last[2] + 0.1 : 0);
    s.sketch.push([[p[0], p[1], last ? last[2] + 0.1 : 0]]);
  }

  extendStroke(p, t) {
    const s = this.state;
    const stroke = s.sketch[s.sketch.length - 1];
    const dt = t - this.strokeT0;
    const prev = stroke[stroke.length - 1];
    if (dt >= prev[2] && (p[0] !== prev[0] || p[1] !== prev[1] || dt > prev[2])) stroke.push([p[0], p[1], dt]);
  }

  endStroke() {
    if (this.state.mode === 'sketch') {
      // keep hard keyframes inside the new curve's duration
      const dur = this.duration();
      for (const k of this.state.keys.hard) k.time = Math.min(k.time, dur);
    }
    this.draw();
    this.onChange('control');
  }

  // Draws a stroke of [x, y, t seconds] canvas points as the pen would (for tests and the console:
  // the same points give the same control).
  drawStroke(points, { extend = false } = {}) {
    this.beginStroke([points[0][0], points[0][1]], points[0][2], extend);
    for (const [x, y, t] of points.slice(1)) this.extendStroke([x, y], t);
    this.endStroke();
  }

  // Paints the waveform (value from y) or the label strip (the brush) between two canvas points.
  paint(a, b) {
    const s = this.state;
    const n = s.mode === 'wave' ? s.wave.length : s.labels.length;
    let f0 = Math.round(this.timeAtX(a[0]) * FPS), f1 = Math.round(this.timeAtX(b[0]) * FPS);
    const v0 = this.valueAtY(a[1]), v1 = this.valueAtY(b[1]);
    const lo = Math.max(Math.min(f0, f1), 0), hi = Math.min(Math.max(f0, f1), n - 1);
    for (let f = lo; f <= hi; ++f) {
      if (s.mode === 'wave') {
        const w = f1 !== f0 ? (f - f0) / (f1 - f0) : 1;
        s.wave[f] = v0 + w * (v1 - v0);
      } else {
        s.labels[f] = s.brush;
      }
    }
  }

  flash(text) {
    this.message = text;
    clearTimeout(this.flashTimer);
    this.flashTimer = setTimeout(() => { this.message = null; this.draw(); }, 1500);
    this.draw();
  }

  // ---- rendering --------------------------------------------------------------------------------

  draw() {
    const { ctx, W, H } = this;
    const s = this.state;
    ctx.clearRect(0, 0, W, H);
    ctx.strokeStyle = '#eee';
    ctx.lineWidth = 1;
    for (let x = 0; x <= W; x += 50) { ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, H); ctx.stroke(); }
    for (let y = 0; y <= H; y += 50) { ctx.beginPath(); ctx.moveTo(0, y); ctx.lineTo(W, y); ctx.stroke(); }
    if (s.mode === 'sketch') this.drawSketch();
    else if (s.mode === 'wave') this.drawWave();
    else this.drawLabels();
    // suggestions: dashed rings
    ctx.setLineDash([4, 3]);
    for (const g of s.suggestions) {
      const q = this.suggestionPos(g);
      if (!q) continue;
      ctx.strokeStyle = '#8e44ad';
      ctx.beginPath(); ctx.arc(q[0], q[1], 9, 0, 2 * Math.PI); ctx.stroke();
    }
    ctx.setLineDash([]);
    for (const k of s.keys.soft) {
      const q = this.keyPos(k, 'soft');
      ctx.fillStyle = '#2f6fb0';
      ctx.beginPath(); ctx.arc(q[0], q[1], 7, 0, 2 * Math.PI); ctx.fill();
      this.label(q, `soft ${k.frame}`, '#2f6fb0');
    }
    for (const k of s.keys.hard) {
      const q = this.keyPos(k, 'hard');
      ctx.fillStyle = '#c0392b';
      ctx.fillRect(q[0] - 6, q[1] - 6, 12, 12);
      this.label(q, `hard ${k.frame} @${k.time.toFixed(2)}s`, '#c0392b');
    }
    if (this.playhead !== null && this.frames() > 1) {
      const t = this.playhead / FPS;
      const q = this.keyPos({ time: t }, 'hard');
      ctx.strokeStyle = '#111'; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(q[0], q[1], 5, 0, 2 * Math.PI); ctx.stroke();
      ctx.lineWidth = 1;
    }
    if (this.message) {
      ctx.fillStyle = 'rgba(0,0,0,.7)'; ctx.fillRect(10, H - 34, W - 20, 24);
      ctx.fillStyle = '#fff'; ctx.font = '13px system-ui'; ctx.fillText(this.message, 18, H - 17);
    }
  }

  suggestionPos(g) {
    if (this.state.mode === 'sketch' && g.point) return g.point;
    return this.keyPos({ time: g.output_time }, 'hard');
  }

  label(q, text, color) {
    const ctx = this.ctx;
    ctx.font = '11px system-ui';
    ctx.fillStyle = color;
    ctx.fillText(text, q[0] + 9, q[1] - 8);
  }

  drawSketch() {
    const ctx = this.ctx;
    const strokes = this.state.sketch;
    if (!strokes.length) {
      ctx.fillStyle = '#aaa'; ctx.font = '16px system-ui';
      ctx.fillText('draw here (mouse, touch or pen)', this.W / 2 - 110, this.H / 2);
      return;
    }
    const all = strokes.flat();
    const t0 = all[0][2], t1 = all[all.length - 1][2] || 1;
    ctx.lineWidth = 3; ctx.lineCap = 'round';
    for (const st of strokes) {
      for (let i = 1; i < st.length; ++i) {
        const u = (st[i][2] - t0) / Math.max(t1 - t0, 1e-6);
        ctx.strokeStyle = `hsl(${210 - 180 * u}, 60%, 45%)`;  // colour = time
        ctx.beginPath(); ctx.moveTo(st[i - 1][0], st[i - 1][1]); ctx.lineTo(st[i][0], st[i][1]); ctx.stroke();
      }
    }
    ctx.lineWidth = 1;
    ctx.fillStyle = '#555'; ctx.font = '12px system-ui';
    ctx.fillText(`${(t1 - t0).toFixed(2)} s, ${this.frames()} frames`, 8, 16);
  }

  drawWave() {
    const ctx = this.ctx;
    const v = this.waveSamples();
    ctx.strokeStyle = '#bbb'; ctx.beginPath(); ctx.moveTo(0, this.H / 2); ctx.lineTo(this.W, this.H / 2); ctx.stroke();
    ctx.strokeStyle = '#2f6fb0'; ctx.lineWidth = 3; ctx.beginPath();
    v.forEach((y, f) => { const x = this.xAtTime(f / FPS), yy = this.yAtValue(y); if (f) ctx.lineTo(x, yy); else ctx.moveTo(x, yy); });
    ctx.stroke(); ctx.lineWidth = 1;
    ctx.fillStyle = '#555'; ctx.font = '12px system-ui';
    ctx.fillText(`waveform: ${this.state.length} s, paint values left to right`, 8, 16);
  }

  drawLabels() {
    const ctx = this.ctx;
    const l = this.state.labels;
    const top = this.H * 0.3, h = this.H * 0.4;
    l.forEach((lab, f) => {
      ctx.fillStyle = LABEL_COLORS[lab] || '#999';
      const x0 = this.xAtTime(f / FPS), x1 = this.xAtTime((f + 1) / FPS);
      ctx.fillRect(x0, top, x1 - x0 + 0.5, h);
    });
    ctx.fillStyle = '#555'; ctx.font = '12px system-ui';
    ctx.fillText(`label strip: ${this.state.length} s, paint with the brush`, 8, 16);
  }
}
