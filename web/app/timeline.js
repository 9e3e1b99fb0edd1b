// The timeline of the original motion: pick a pose (click or drag), mark hard negative ranges
// (frames that must not appear: drag with "negative" on; drag a range to move it, right-click it
// to delete it), and see which original frame the output is playing. A ruler along the bottom gives
// frames and seconds; the grey curve is the root's speed (where the original moves and rests). The
// keyboard picks too: arrows step a frame (Shift: 10), Page Up/Down a second, Home/End the ends.
import { keyId } from './control_canvas.js';

export class Timeline {
  constructor(canvas, state, { onPick, onChange }) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.state = state;
    this.onPick = onPick;
    this.onChange = onChange;
    this.curve = [];      // per original frame: root height, normalised 0..1
    this.playing = null;  // original frame matched by the shown output frame
    this.drag = null;
    canvas.addEventListener('pointerdown', (e) => this.down(e));
    canvas.addEventListener('pointermove', (e) => this.move(e));
    canvas.addEventListener('pointerup', (e) => this.up(e));
    canvas.addEventListener('pointercancel', (e) => this.up(e));
    canvas.addEventListener('keydown', (e) => this.key(e));
    canvas.addEventListener('contextmenu', (e) => {
      e.preventDefault();
      const n = this.negAt(this.frameAt(e));
      if (n) { this.state.keys.negative.splice(this.state.keys.negative.indexOf(n), 1); this.draw(); this.onChange(); }
    });
  }

  key(e) {
    const fps = (this.state.motion && this.state.motion.fps) || 30;
    const step = { ArrowLeft: -1, ArrowRight: 1, ArrowDown: -1, ArrowUp: 1, PageDown: -fps, PageUp: fps }[e.key];
    let f = null;
    if (step !== undefined) f = this.state.picked + step * (e.shiftKey && Math.abs(step) === 1 ? 10 : 1);
    else if (e.key === 'Home') f = 0;
    else if (e.key === 'End') f = this.n - 1;
    if (f === null) return;
    e.preventDefault();
    this.onPick(Math.min(Math.max(Math.round(f), 0), this.n - 1));
  }

  get n() { return this.state.motion ? this.state.motion.frame_count : 1; }

  setMotion(m) {
    // speed of the root per frame: where the motion moves and where it rests
    const f = m.frames;
    const sp = f.map((r, i) => (i ? Math.hypot(r[0] - f[i - 1][0], r[1] - f[i - 1][1], r[2] - f[i - 1][2]) : 0));
    if (sp.length > 1) sp[0] = sp[1];
    const max = Math.max(...sp, 1e-9);
    this.curve = sp.map((v) => v / max);
    this.draw();
  }

  frameAt(e) {
    const r = this.canvas.getBoundingClientRect();
    const u = Math.min(Math.max((e.clientX - r.left) / r.width, 0), 1);
    return Math.min(Math.round(u * (this.n - 1)), this.n - 1);
  }
  xAt(f) { return (f / Math.max(this.n - 1, 1)) * this.canvas.width; }
  negAt(f) { return this.state.keys.negative.find((k) => f >= k.first && f <= k.last); }

  down(e) {
    if (e.button === 2) return;
    this.canvas.setPointerCapture(e.pointerId);
    const f = this.frameAt(e);
    if (this.state.negTool) {
      const hit = this.negAt(f);
      if (hit) this.drag = { type: 'move', key: hit, from: f, first: hit.first, last: hit.last };
      else {
        const key = { id: keyId(), first: f, last: f };
        this.state.keys.negative.push(key);
        this.drag = { type: 'new', key, anchor: f };
      }
    } else {
      this.drag = { type: 'pick' };
      this.onPick(f);
    }
    this.draw();
  }

  move(e) {
    if (!this.drag) return;
    const f = this.frameAt(e);
    const d = this.drag;
    if (d.type === 'pick') this.onPick(f);
    else if (d.type === 'new') { d.key.first = Math.min(d.anchor, f); d.key.last = Math.max(d.anchor, f); }
    else {
      const len = d.last - d.first;
      const first = Math.min(Math.max(d.first + f - d.from, 0), this.n - 1 - len);
      d.key.first = first; d.key.last = first + len;
    }
    this.draw();
  }

  up(e) {
    if (!this.drag) return;
    const d = this.drag;
    this.drag = null;
    try { this.canvas.releasePointerCapture(e.pointerId); } catch (_) { /* released */ }
    if (d.type !== 'pick') this.onChange();
  }

  draw() {
    const { ctx } = this;
    const W = this.canvas.width, H = this.canvas.height;
    ctx.clearRect(0, 0, W, H);
    ctx.fillStyle = '#fafafa'; ctx.fillRect(0, 0, W, H);
    const R = 16;  // the ruler's height, at the bottom
    const top = 14, bottom = H - R - 3;  // the curve between
    ctx.strokeStyle = '#9aa7b4'; ctx.beginPath();
    this.curve.forEach((v, f) => { const x = this.xAt(f), y = bottom - v * (bottom - top); if (f) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
    ctx.stroke();
    ctx.font = '10px system-ui'; ctx.fillStyle = '#6c7a89';
    ctx.fillText('root speed', 4, 11);
    // ruler: a tick every `step` seconds (a round number, at most about 7 labels), each labelled
    // with its frame and its time
    const fps = (this.state.motion && this.state.motion.fps) || 30;
    const secs = (this.n - 1) / fps;
    const step = [0.5, 1, 2, 5, 10, 15, 30, 60, 120, 300].find((s) => secs / s <= 7) || 600;
    ctx.fillStyle = '#f0f0f0'; ctx.fillRect(0, H - R, W, R);
    ctx.strokeStyle = '#bbb'; ctx.beginPath(); ctx.moveTo(0, H - R + 0.5); ctx.lineTo(W, H - R + 0.5); ctx.stroke();
    ctx.fillStyle = '#555';
    for (let k = 0; k * step <= secs + 1e-9; ++k) {
      const f = Math.round(k * step * fps), x = this.xAt(f);
      ctx.fillRect(Math.round(x), H - R, 1, 5);
      const text = `${f} · ${+(k * step).toFixed(1)} s`;
      const w = ctx.measureText(text).width;
      ctx.fillText(text, Math.min(Math.max(x + 3, 0), W - w - 2), H - 4);
    }
    for (const k of this.state.keys.negative) {
      ctx.fillStyle = 'rgba(231, 76, 60, .35)';
      ctx.fillRect(this.xAt(k.first), 0, Math.max(this.xAt(k.last) - this.xAt(k.first), 2), H - R);
    }
    const tick = (f, color, h) => { ctx.fillStyle = color; ctx.fillRect(this.xAt(f) - 1, H - R - h, 3, h); };
    for (const k of this.state.keys.soft) tick(k.frame, '#2f6fb0', 14);
    for (const k of this.state.keys.hard) tick(k.frame, '#c0392b', 14);
    if (this.playing !== null && this.playing !== undefined) tick(this.playing, '#27ae60', H - R);
    ctx.fillStyle = '#111'; ctx.fillRect(this.xAt(this.state.picked) - 1, 0, 2, H - R);
    ctx.font = '11px system-ui';
    const label = `picked ${this.state.picked} · ${(this.state.picked / fps).toFixed(2)} s`;
    const lw = ctx.measureText(label).width;
    const px = this.xAt(this.state.picked);
    ctx.fillText(label, px + 4 + lw < W ? px + 4 : px - 4 - lw, 11);
  }
}
