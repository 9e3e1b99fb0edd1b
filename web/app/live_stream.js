// Live stream while drawing (docs/studio.md, "Live stream"): the page's default live mode. When
// the pen goes down in Sketch mode the page opens a stream on the server (POST /api/live:
// align::Stream over the original), sends the pen's samples as they arrive (POST
// /api/live/{id}/samples, one request in flight, the samples drawn meanwhile in the next), and
// reads the final output frames from one server-sent-events response (GET
// /api/live/{id}/events) as align::Stream releases them. The frames are played as they come: the
// character moves while the user draws. When the pen lifts the last samples go with `end`, the
// stream is closed, and the page's own alignment runs as before (the stream touches neither the
// drawing nor state.fresh, so the final result is the one the same drawing gives without it).
//
// Latency: output frame k is the pen at stroke time t0 + k / FPS; its pen sample time is that time
// on the page's clock (pointer-event timeStamp, performance.now() milliseconds), and its latency
// runs to the animation frame in which it is first on screen. By design it holds the lookahead
// (the stream makes frame k final once the pen has gone lookahead frames further).
import { FPS } from './control_canvas.js';

const HOLD_MS = 50;  // the pen held still this long: its position is sent again at the current time

function median(a) {
  if (!a.length) return null;
  const s = [...a].sort((x, y) => x - y);
  return s[s.length >> 1];
}

export class LiveStream {
  // hooks: { api(path, opts), fetchRaw(path, opts), options(), motion(), begin(), show(clip, f),
  // end(summary) }: begin when a stroke starts, show frame f of the growing live clip, end when
  // the pen lifts.
  constructor(canvas, hooks, lagEl) {
    this.canvas = canvas;
    this.hooks = hooks;
    this.lagEl = lagEl;
    this.mode = 'stream';
    this.enabled = new URLSearchParams(location.search).get('live') !== '0';  // ?live=0: off
    this.active = false;
    this.stroke = 0;
    this.frames = [];   // {frame, received, arrived: ms} of the current (or last) stroke
    this.shown = [];    // {frame, lag: ms, penDown} the first time each frame was on screen
    this.errors = [];
    this.lookahead = null;  // seconds, from the server
    canvas.onPen = (what) => this[what]();
  }

  say(text) { if (this.lagEl) this.lagEl.textContent = text; }

  // The drawing's points in order, each [x, y, t] (t seconds from strokeT0).
  points() { return this.canvas.state.sketch.flat(); }

  async down() {
    if (!this.enabled) return;
    this.active = true;
    const stroke = ++this.stroke;
    this.frames = [];
    this.shown = [];
    this.errors = [];
    this.sent = 0;
    this.lastT = -Infinity;
    this.busy = false;
    this.ending = false;
    this.id = null;
    this.clip = null;
    this.showing = -1;
    this.lastShow = undefined;
    if (this.raf) cancelAnimationFrame(this.raf);
    this.raf = null;
    // frames before this stroke's first point (an extended drawing's earlier strokes) were drawn
    // long ago: they are shown but not counted in the latency
    const pts = this.points();
    this.fromFrame = pts.length ? Math.ceil((pts.at(-1)[2] - pts[0][2]) * FPS) : 0;
    this.hooks.begin();
    this.say('live: opening the stream…');
    const m = this.hooks.motion();
    try {
      const r = await this.hooks.api('/api/live', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(this.hooks.options()) });
      if (stroke !== this.stroke) { this.hooks.api(`/api/live/${r.stream}`, { method: 'DELETE' }).catch(() => {}); return; }
      this.id = r.stream;
      this.lookahead = r.lookahead_seconds;
      this.clip = { fps: FPS, joints: m.joints, end_sites: m.end_sites, extent: m.extent, floor: m.floor, frames: [] };
      this.abort = new AbortController();
      this.read(stroke, r.stream, this.abort.signal);
      this.timer = setInterval(() => this.hold(), 33);
      this.raf = requestAnimationFrame((t) => this.play(t));
      this.say(`live: streaming (lookahead ${Math.round(this.lookahead * 1000)} ms)…`);
      this.pump();
    } catch (e) {
      this.errors.push(e.message);
      this.say(`live: ${e.message}`);
    }
  }

  move() { if (this.active) this.pump(); }

  up() {
    if (!this.active) return;
    this.active = false;
    clearInterval(this.timer);
    this.ending = true;
    this.pump();
    // the pen-up alignment takes the view: the stream's last frames are read, not played
    if (this.raf) cancelAnimationFrame(this.raf);
    this.raf = null;
    const s = this.summary();
    this.say(s.frames ? `live: ${s.frames} frames streamed while drawing, ${s.median} ms from pen to screen (median; lookahead ${Math.round((this.lookahead || 0) * 1000)} ms, worst ${s.max} ms)` : 'live: no frame while drawing');
    this.hooks.end(s);
  }

  // Latencies of the frames shown while the pen was down (ms): median, p99, worst; `arrival`: the
  // median to the frame's event reaching the page (the rest is the wait to be played and drawn).
  summary() {
    const lags = this.shown.filter((x) => x.penDown).map((x) => x.lag);
    const arrival = median(this.frames.filter((x) => x.penDown && x.frame >= this.fromFrame).map((x) => x.lag));
    const l = [...lags].sort((a, b) => a - b);
    return {
      frames: l.length, received: this.frames.length,
      median: l.length ? Math.round(median(l)) : null, max: l.length ? Math.round(l[l.length - 1]) : null,
      p99: l.length ? Math.round(l[Math.min(l.length - 1, Math.floor(0.99 * l.length))]) : null,
      lookahead: this.lookahead, arrival: arrival === null ? null : Math.round(arrival),
    };
  }

  // The pen held still sends no pointer events; its position at the current time goes instead,
  // so the stream keeps releasing frames (a held pen is a control that stays put).
  hold() {
    if (!this.active || this.busy || !this.id) return;
    const pts = this.points();
    const last = pts.at(-1);
    if (!last) return;
    const now = performance.now() / 1000 - this.canvas.strokeT0;
    if (this.sent >= pts.length && (now - Math.max(last[2], this.lastT)) * 1000 > HOLD_MS) this.send([[last[0], last[1], now]], false);
  }

  // Sends the samples not sent yet (one request in flight; the next takes what came meanwhile).
  pump() {
    if (this.busy || !this.id) return;
    const pts = this.points();
    const fresh = pts.slice(this.sent);
    this.sent = pts.length;
    if (!fresh.length && !this.ending) return;
    this.send(fresh.map((p) => [p[0], p[1], p[2]]), this.ending);
  }

  async send(points, end) {
    const id = this.id, stroke = this.stroke;
    // times never go back: a held pen's sample may be later than a queued pointer event's
    for (const p of points) { p[2] = Math.max(p[2], this.lastT); this.lastT = p[2]; }
    this.busy = true;
    try {
      await this.hooks.api(`/api/live/${id}/samples`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ points, end }) });
    } catch (e) {
      if (stroke === this.stroke) { this.errors.push(e.message); if (this.active) this.say(`live: ${e.message}`); }
      if (end || stroke !== this.stroke) this.stop();
      this.busy = false;
      return;
    }
    this.busy = false;
    if (end) return;
    if (stroke === this.stroke && (this.sent < this.points().length || this.ending)) this.pump();
  }

  // The server-sent events: start, one frame event per final output frame, then end or error.
  async read(stroke, id, signal) {
    try {
      const res = await this.hooks.fetchRaw(`/api/live/${id}/events`, { signal });
      if (!res.ok) throw new Error(((await res.json().catch(() => null)) || {}).error || `events: ${res.status}`);
      const reader = res.body.getReader();
      const dec = new TextDecoder();
      let buf = '';
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buf += dec.decode(value, { stream: true });
        let cut;
        while ((cut = buf.indexOf('\n\n')) >= 0) {
          const block = buf.slice(0, cut);
          buf = buf.slice(cut + 2);
          const name = (/^event: (.*)$/m.exec(block) || [])[1];
          const data = (/^data: (.*)$/m.exec(block) || [])[1];
          if (!name || stroke !== this.stroke) continue;
          const d = JSON.parse(data);
          if (name === 'frame') {
            const arrived = performance.now();
            this.frames.push({ frame: d.frame, received: d.received, arrived, lag: arrived - this.sampleAt(d.frame), penDown: this.active });
            this.clip.frames.push(d.positions);
          } else if (name === 'error') {
            this.errors.push(d.error);
            if (this.active) this.say(`live: ${d.error}`);
          }
        }
      }
    } catch (e) {
      if (e.name !== 'AbortError' && stroke === this.stroke) { this.errors.push(e.message); if (this.active) this.say(`live: ${e.message}`); }
    }
    if (stroke === this.stroke) this.stop();
  }

  stop() {
    clearInterval(this.timer);
    if (this.abort) this.abort.abort();
  }

  // When the pen was at output frame f's time: the first sample's page time + f / FPS (ms).
  sampleAt(f) {
    const first = this.points()[0];
    return (this.canvas.strokeT0 + (first ? first[2] : 0) + f / FPS) * 1000;
  }

  // Plays the frames as they come, one per display frame at most FPS a second; a backlog of more
  // than 10 frames is skipped to the newest. The latency of a frame is taken when it is first shown.
  play(t) {
    this.raf = null;
    const n = this.clip ? this.clip.frames.length : 0;
    if (n > 0 && this.showing < n - 1 && (this.lastShow === undefined || t - this.lastShow >= 1000 / FPS - 4 || n - 1 - this.showing > 10)) {
      const next = n - 1 - this.showing > 10 ? n - 1 : this.showing + 1;
      this.showing = next;
      this.lastShow = t;
      this.hooks.show(this.clip, next);
      const lag = performance.now() - this.sampleAt(next);
      if (next >= this.fromFrame) this.shown.push({ frame: next, lag, penDown: this.active });
      if (this.active && next >= this.fromFrame) this.say(`live: frame ${next} on screen ${Math.round(lag)} ms after its pen sample (lookahead ${Math.round(this.lookahead * 1000)} ms)`);
    }
    if (this.active) this.raf = requestAnimationFrame((tt) => this.play(tt));
  }
}
