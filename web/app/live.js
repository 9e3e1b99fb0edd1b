// Follow while drawing (docs/studio.md, "Live follow"): while the pen is down in Sketch mode, the
// stroke so far is aligned again and again, and the character shows the output frame for the
// pen's newest sample. At most one request is in flight: when its result is shown, the partial
// stroke up to the pen's next sample goes next (the samples drawn meanwhile replace any that would
// have queued). The
// first request of a stroke runs cold; later ones continue from the one before (the server's warm
// start, `options.warm`: the plan rows mapped onto the longer control). When the pen lifts, the
// page's own alignment runs as before — from scratch for a new stroke (state.fresh, which this
// module never touches), so a drawing's final result does not depend on what was shown live.
//
// Lag: from a pen sample's time (the pointer event's timeStamp, performance.now() milliseconds)
// to the animation frame in which the output frame for that sample is first on screen.
import { FPS } from './control_canvas.js';

const MIN_SECONDS = 0.6;  // shorter strokes are too short to align (the server refuses them)

export class LiveFollow {
  // hooks: { api(path, opts), buildRequest(), begin(), show(result, jobId), end(summary) }:
  // begin when a stroke starts (drop the old drawing's result and job), show a live result,
  // end when the pen lifts (summary: {updates, median, max} lags in ms).
  constructor(canvas, hooks, lagEl) {
    this.canvas = canvas;
    this.hooks = hooks;
    this.lagEl = lagEl;
    this.enabled = new URLSearchParams(location.search).get('live') !== '0';  // ?live=0: off
    this.active = false;
    this.busy = false;
    this.stroke = 0;
    this.lags = [];     // ms per shown update of the current (or last) stroke
    this.updates = [];  // {seconds: stroke time shown, lag, wait, job, show: ms}
    this.warmOk = new URLSearchParams(location.search).get('warm') !== '0';
    canvas.onPen = (what) => this[what]();
  }

  down() {
    if (!this.enabled) return;
    this.active = true;
    this.stroke += 1;
    this.sentSeconds = -1;
    this.done = 0;
    this.lags = [];
    this.updates = [];
    this.hooks.begin();
    this.say('live: draw for a moment…');
  }

  move() { if (this.active) this.pump(); }

  up() {
    if (!this.active) return;
    this.active = false;
    const s = this.summary();
    this.say(s.updates ? `live: followed the pen ${s.median} ms behind (median of ${s.updates} updates, worst ${s.max} ms)` : 'live: no update while drawing');
    this.hooks.end(s);
  }

  summary() {
    const l = [...this.lags].sort((a, b) => a - b);
    return { updates: l.length, median: l.length ? Math.round(l[l.length >> 1]) : null, max: l.length ? Math.round(l[l.length - 1]) : null, lags: this.lags.slice() };
  }

  say(text) { if (this.lagEl) this.lagEl.textContent = text; }

  // The newest sample of the drawing: its time on the control (seconds from the first sample) and
  // on the page's clock (ms).
  newest() {
    const strokes = this.canvas.state.sketch;
    if (!strokes.length) return null;
    const first = strokes[0][0], last = strokes[strokes.length - 1].at(-1);
    return { seconds: last[2] - first[2], wall: (this.canvas.strokeT0 + last[2]) * 1000 };
  }

  async pump() {
    if (this.busy || !this.active) return;
    const n = this.newest();
    if (!n || n.seconds < MIN_SECONDS || n.seconds - this.sentSeconds < 1 / FPS) return;
    const body = this.hooks.buildRequest();
    if (!body) return;
    body.options.refine = false;  // no preview: the full run of a short control is the fast answer
    body.options.warm = this.done > 0 && this.warmOk;
    this.busy = true;
    this.sentSeconds = n.seconds;
    const stroke = this.stroke;
    const t0 = performance.now();
    try {
      const r = await this.run(body, stroke);
      if (r && this.active && stroke === this.stroke) {
        this.hooks.show(r.result, r.id);
        this.done += 1;
        await new Promise((ok) => requestAnimationFrame(() => ok()));  // the frame is drawn in this tick
        const lag = performance.now() - n.wall;
        this.lags.push(lag);
        // where the time went: before the request left, the server's job (post to done, polled
        // every 10 ms), fetching and showing the result
        this.updates.push({ seconds: n.seconds, lag, wait: t0 - n.wall, job: r.doneAt - t0, show: performance.now() - r.doneAt });
        if (this.active) this.say(`live: ${Math.round(lag)} ms behind the pen`);
      }
    } catch (e) {
      if (this.active) this.say(`live: ${e.message}`);  // the pen-up alignment reports errors
    } finally {
      // A breath between requests (half the last round trip, 30-300 ms): on two cores a server
      // aligning without pause starves the browser, which then takes the pen's events late.
      await new Promise((ok) => setTimeout(ok, Math.min(Math.max((performance.now() - t0) / 2, 30), 300)));
      this.busy = false;
    }
    // The next request waits for the pen's next sample (move() pumps): sending the newest one
    // already here would send a sample that has aged through the breath.
  }

  // One alignment: post, poll, fetch the result; null when it was cancelled (the pen lifted and
  // the page's alignment took over) or the stroke changed.
  async run(body, stroke) {
    const { api } = this.hooks;
    const job = await api('/api/align', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
    for (;;) {
      if (!this.active || stroke !== this.stroke) return null;
      const s = await api(`/api/jobs/${job.id}`);
      if (s.state === 'done') break;
      if (s.state === 'failed') throw new Error(s.error || 'alignment failed');
      if (s.state === 'cancelled') return null;
      await new Promise((ok) => setTimeout(ok, 10));
    }
    const doneAt = performance.now();
    const result = await api(`/api/jobs/${job.id}/result.json`);
    return { id: job.id, result, doneAt };
  }
}
