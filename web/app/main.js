// mamm studio: wires the control canvas, the 3D viewer, the original's timeline and the HTTP API
// (docs/studio.md). Every edit re-aligns: the previous job is cancelled by the server, a light
// preview is shown as soon as it is ready, then the full schedule's result replaces it.
import { ControlCanvas, FPS, keyId } from './control_canvas.js';
import { Timeline } from './timeline.js';
import { Viewer } from './viewer.js';
import { fitKeys } from './project.js';
import { installProjects } from './projects_ui.js';
import { LiveFollow } from './live.js';
import { LiveStream } from './live_stream.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);

const state = {
  mode: 'sketch', tool: 'draw', brush: 'A', length: 8,
  fresh: true,  // no result to continue from yet (cleared, new mode): the next request asks warm: false
  sketch: [],   // strokes of [x, y, t seconds]
  wave: [],     // one value per frame (null: not painted)
  labels: [],   // one label per frame
  keys: { soft: [], hard: [], negative: [] },
  suggestions: [],
  picked: 0, negTool: false, showOriginal: false,
  motion: null, result: null, resultJob: null, defaults: null,
  jobId: null, status: null, error: null,
  workspace: null,  // this page's own workspace on the server (POST /api/workspaces)
};

// ---- status line ----------------------------------------------------------------------------------

// The library's messages name API fields; the page names its own controls.
function pageWords(msg) {
  return String(msg)
    .replace(/^control: too short: (.*); draw for longer or set options\.seconds$/, 'the drawing is too short ($1): draw for longer, or set "stretch to … s"')
    .replace(/options\.seconds/g, '"stretch to … s"')
    .replace(/options\.alpha/g, 'the α slider').replace(/options\.lambda/g, 'the λ slider').replace(/options\.epsilon/g, 'the ε slider')
    .replace(/options\.loop/g, '"infinite loop"')
    .replace(/keyframes: hard keyframe (\d+)/g, 'hard key $1').replace(/keyframes: soft keyframe (\d+)/g, 'soft key $1')
    .replace(/keyframes: negative keyframe (\d+)/g, 'negative range $1')
    .replace(/the original's frames/g, 'the timeline\'s frames');
}

// A failed request: the result on view no longer matches the drawing. It is greyed out, its
// suggestions go, and the downloads stay off until a good result arrives.
function markStale(message) {
  setStatus(pageWords(message), { error: true, progress: 0 });
  $('view').classList.toggle('stale', !!state.result);
  state.stale = true;
  state.suggestions = [];
  renderSuggestions();
  setDownloads(null);
}

function setStatus(text, { error = false, progress = null } = {}) {
  $('status-text').textContent = text;
  $('status').classList.toggle('error', error);
  if (progress !== null) $('progress-bar').style.width = `${Math.round(progress * 100)}%`;
  state.error = error ? text : null;
}

// Every call names this page's workspace; the token travels in the cookie the studio set when the
// page was opened with the address it printed (…/?token=…).
async function api(path, opts = {}) {
  const headers = { ...(opts.headers || {}) };
  if (state.workspace) headers['X-Mamm-Workspace'] = state.workspace;
  const res = await fetch(path, { ...opts, headers });
  const type = res.headers.get('content-type') || '';
  const body = type.includes('json') ? await res.json() : await res.text();
  if (res.status === 401) {
    throw new Error('this page has no access to the studio: open the address mamm-studio printed when it started (http://127.0.0.1:PORT/?token=…)');
  }
  if (res.status === 410) throw new Error(`${(body && body.error) || 'this tab\'s workspace has expired'}`);
  if (!res.ok) throw new Error((body && body.error) || `${res.status} ${res.statusText}`);
  return body;
}

// ---- widgets ----------------------------------------------------------------------------------------

const viewer = new Viewer($('view'));
const canvas = new ControlCanvas($('sketch'), state, (what) => { if (what === 'keys') renderKeys(); schedule(); });
const timeline = new Timeline($('timeline'), state, {
  onPick: (f) => pick(f),
  onChange: () => { renderKeys(); schedule(); },
});

// Undo/redo, project files, the autosave and the upload notice (projects_ui.js).
const projects = installProjects({ state, $, canvas, timeline, renderKeys, renderSuggestions, schedule, setStatus });
// Follow while drawing (live.js): partial strokes aligned while the pen is down; their results
// are shown but never downloaded, and the pen-up alignment replaces them.
// The default is the stream (live_stream.js: the server's align::Stream, frames pushed as they
// become final, their planted feet held still), with the page's soft keys, hard keys and
// negative ranges; ?follow=align keeps the request-based follow (live.js).
const liveHooksStream = {
  api,
  fetchRaw: (path, opts = {}) => fetch(path, { ...opts, headers: { ...(opts.headers || {}), ...(state.workspace ? { 'X-Mamm-Workspace': state.workspace } : {}) } }),
  options: () => ({ alpha: Number($('alpha').value), lambda: Number($('lambda').value), epsilon: Number($('epsilon').value), keyframes: liveKeys() }),
  motion: () => state.motion,
  begin: () => {
    state.jobId = null; setDownloads(null); state.suggestions = []; renderSuggestions(); if (viewer.playing) togglePlay();
    setStatus('drawing: the character moves with the pen (live stream); the full alignment runs when the pen lifts', { progress: 0 });
  },
  show: (clip, f) => {
    if (viewer.clip !== clip) viewer.setClip(clip);
    viewer.setFrame(f);
  },
  end: () => {},
};
const live = params.get('follow') === 'align' ? new LiveFollow(canvas, {
  api, buildRequest: () => buildRequest(),
  begin: () => {
    state.jobId = null; setDownloads(null); state.suggestions = []; renderSuggestions(); if (viewer.playing) togglePlay();
    setStatus('drawing: the character follows the pen (live); the full alignment runs when the pen lifts', { progress: 0 });
  },
  show: (r, id) => {
    putOnView(r, id);
    viewer.setFrame(r.frames.length - 1);  // the frame of the pen's newest sample
  },
  end: () => { if (!viewer.playing && state.result) togglePlay(); },
}, $('live-lag')) : new LiveStream(canvas, liveHooksStream, $('live-lag'));
$('live').checked = live.enabled;
$('live').addEventListener('change', () => { live.enabled = $('live').checked; });
$('trail').addEventListener('change', () => viewer.setTrail($('trail').checked));
// The 3D view by keys: arrows step a frame (Shift: 10), space plays and pauses.
$('view').addEventListener('keydown', (e) => {
  const step = { ArrowLeft: -1, ArrowRight: 1 }[e.key];
  if (step) { e.preventDefault(); if (viewer.playing) togglePlay(); viewer.setFrame(viewer.frame + step * (e.shiftKey ? 10 : 1)); }
  else if (e.code === 'Space') { e.preventDefault(); togglePlay(); }
});

function pick(f) {
  state.picked = f;
  $('picked').textContent = `picked frame ${f}`;
  if (!state.showOriginal) { state.showOriginal = true; $('show-original').checked = true; showClip(); }
  viewer.setFrame(f);
  timeline.draw();
}

function showClip() {
  const clip = state.showOriginal || !state.result ? state.motion : state.result;
  if (!clip) return;
  viewer.setClip(clip);
  $('scrub').max = clip.frames.length - 1;
  if (state.showOriginal) viewer.setFrame(state.picked);
}

viewer.onFrame = (f) => {
  const clip = viewer.clip;
  $('scrub').value = f;
  $('frame-label').textContent = `${f} / ${clip ? clip.frames.length - 1 : 0}${state.showOriginal ? ' (original)' : ''}`;
  // a library's provenance: the clip and frame output frame f draws most from
  const pv = !state.showOriginal && clip === state.result && state.result.provenance;
  const clips = state.motion && state.motion.clips;
  if (state.showOriginal && clips && clips.length > 1) {
    const c = clipOf(f);
    $('provenance').textContent = `${clips[c].name} frame ${f - clips[c].first}`;
  } else {
    $('provenance').textContent = pv && f < pv.clip.length ? `from ${clips[pv.clip[f]].name} frame ${pv.frame[f]} (${Math.round(pv.weight[f] * 100)} %)` : '';
  }
  const showingResult = !state.showOriginal && state.result;
  if (showingResult && state.result.matches) timeline.playing = state.result.matches[f];
  else timeline.playing = null;
  // the playhead on the control, on the drawn clock
  if (showingResult) {
    const out = (state.result.frame_count - 1) / FPS;
    const ratio = out > 0 ? canvas.duration() / out : 1;
    canvas.playhead = f * ratio;
  } else canvas.playhead = null;
  canvas.draw();
  timeline.draw();
};

// ---- modes, tools, sliders -------------------------------------------------------------------------

function resetStrip() {
  const n = Math.floor(state.length * FPS) + 1;
  state.wave = new Array(n).fill(null);
  state.labels = new Array(n).fill('A');
}

document.querySelectorAll('input[name=mode]').forEach((r) => r.addEventListener('change', () => {
  state.mode = r.value;
  state.fresh = true;
  state.keys.soft = [];  // keys live in the mode's own space
  state.keys.hard = [];
  state.suggestions = [];
  $('brushes').hidden = state.mode !== 'labels';
  $('length-wrap').hidden = state.mode === 'sketch';
  $('hint').textContent = {
    sketch: 'Draw a curve: the character moves as your pen moves. Drag a keyframe to move it; right-click (or long-press) it to delete it.',
    wave: 'Paint a waveform from left to right (y is the value). Keyframes as in sketch mode.',
    labels: 'Paint the label strip with a brush: frames with the same label get similar poses.',
  }[state.mode];
  renderKeys();
  canvas.draw();
  schedule();
}));
$('length-wrap').hidden = true;
document.querySelectorAll('input[name=tool]').forEach((r) => r.addEventListener('change', () => { state.tool = r.value; }));
document.querySelectorAll('.brush').forEach((b) => b.addEventListener('click', () => {
  state.brush = b.dataset.label;
  document.querySelectorAll('.brush').forEach((x) => x.classList.toggle('active', x === b));
}));
$('length').addEventListener('change', () => {
  const v = Number($('length').value);
  if (v >= 1 && v <= 120) { state.length = v; resetStrip(); canvas.draw(); schedule(); }
});
$('clear').addEventListener('click', () => {
  state.fresh = true;  // a new drawing: the next alignment starts cold, not from the old plan
  state.sketch = []; resetStrip();
  state.keys = { soft: [], hard: [], negative: [] };
  state.suggestions = [];
  renderKeys(); canvas.draw(); timeline.draw();
  projects.edited();
});
$('neg-tool').addEventListener('change', () => { state.negTool = $('neg-tool').checked; });
$('show-original').addEventListener('change', () => { state.showOriginal = $('show-original').checked; showClip(); });
$('follow').addEventListener('change', () => { viewer.follow = $('follow').checked; });
$('play').addEventListener('click', () => togglePlay());
$('scrub').addEventListener('input', () => { viewer.pause(); $('play').textContent = '▶'; viewer.setFrame(Number($('scrub').value)); });
document.addEventListener('keydown', (e) => { if (e.code === 'Space' && e.target === document.body) { e.preventDefault(); togglePlay(); } });
function togglePlay() {
  if (viewer.playing) { viewer.pause(); $('play').textContent = '▶'; } else { viewer.play(); $('play').textContent = '❚❚'; }
}

function setupSliders(defaults) {
  const fmt = { alpha: (v) => v.toFixed(2), lambda: (v) => v.toFixed(3), epsilon: (v) => v.toFixed(2) };
  for (const k of ['alpha', 'lambda', 'epsilon']) {
    const el = $(k), out = el.nextElementSibling;
    el.value = defaults.options[k];
    out.textContent = fmt[k](Number(el.value));
    el.addEventListener('input', () => { out.textContent = fmt[k](Number(el.value)); });
    el.addEventListener('change', () => schedule());
  }
  $('loop').checked = defaults.options.loop;
  $('loop').addEventListener('change', () => schedule());
  $('seconds').addEventListener('change', () => schedule());
}

// ---- keyframes and suggestions lists ----------------------------------------------------------------

function renderKeys() {
  const ul = $('keyframes');
  ul.textContent = '';
  const item = (kind, text, onDelete, key) => {
    const li = document.createElement('li');
    li.innerHTML = `<span class="kind ${kind}">${kind}</span><span class="what"></span>`;
    li.querySelector('.what').textContent = text;
    if (key && 'frame' in key) {
      const use = document.createElement('button');
      use.textContent = 'use picked pose';
      use.title = 'set this keyframe\'s pose to the frame picked on the timeline';
      use.addEventListener('click', () => { key.frame = state.picked; renderKeys(); canvas.draw(); timeline.draw(); schedule(); });
      li.appendChild(use);
    }
    const del = document.createElement('button');
    del.textContent = '×'; del.title = 'delete'; del.className = 'delete';
    del.addEventListener('click', () => { onDelete(); renderKeys(); canvas.draw(); timeline.draw(); schedule(); });
    li.appendChild(del);
    ul.appendChild(li);
  };
  const drop = (list, k) => () => list.splice(list.indexOf(k), 1);
  // by time on the control and by pose (seconds and frames), never canvas pixels
  const fps = (state.motion && state.motion.fps) || FPS;
  const at = (k) => (k.point && state.mode === 'sketch' ? canvas.timeNear(k.point, Infinity) : k.time) ?? 0;
  for (const k of [...state.keys.soft].sort((a, b) => at(a) - at(b))) item('soft', canvas.describeKey(k, fps), drop(state.keys.soft, k), k);
  for (const k of [...state.keys.hard].sort((a, b) => a.time - b.time)) item('hard', canvas.describeKey(k, fps), drop(state.keys.hard, k), k);
  for (const k of state.keys.negative) item('negative', `frames ${k.first}–${k.last} (${(k.first / fps).toFixed(2)}–${(k.last / fps).toFixed(2)} s)`, drop(state.keys.negative, k));
  if (!ul.children.length) ul.innerHTML = '<li class="hint">none yet: pick a pose on the timeline, then use the soft or hard tool</li>';
  timeline.draw();
}

function renderSuggestions() {
  const ul = $('suggestions');
  ul.textContent = '';
  for (const g of state.suggestions) {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.textContent = `+ pose ${g.original_frame} at ${g.output_time.toFixed(2)} s`;
    b.className = 'suggestion';
    b.addEventListener('click', () => acceptSuggestion(g));
    li.appendChild(b);
    ul.appendChild(li);
  }
  if (!ul.children.length) ul.innerHTML = '<li class="hint">after an alignment</li>';
}

function acceptSuggestion(g) {
  const out = state.result ? (state.result.frame_count - 1) / FPS : 0;
  const t = out > 0 ? g.output_time * canvas.duration() / out : g.output_time;  // output clock -> drawn clock
  const key = { id: keyId(), frame: g.original_frame };
  if (state.mode === 'sketch' && g.point) key.point = g.point;
  else key.time = t;
  state.keys.soft.push(key);
  state.suggestions = state.suggestions.filter((x) => x !== g);
  renderKeys(); renderSuggestions(); canvas.draw(); schedule();
}

// ---- the align request ------------------------------------------------------------------------------

const r3 = (v) => Math.round(v * 1000) / 1000;

function buildRequest() {
  const dur = canvas.duration();
  let control;
  if (state.mode === 'sketch') {
    const pts = canvas.sketchPoints();
    if (pts.length < 2) return null;
    let i = 0;
    const strokes = state.sketch.map((s) => s.map(() => { const p = pts[i++]; return [r3(p[0]), r3(p[1]), r3(p[2])]; }));
    control = strokes.length === 1 ? { type: 'sketch', points: strokes[0] } : { type: 'sketch', strokes };
  } else if (state.mode === 'wave') {
    if (!state.wave.some((v) => v !== null)) return null;
    control = { type: 'wave', values: canvas.waveSamples().map(r3), fps: FPS };
  } else {
    control = { type: 'labels', labels: state.labels, fps: FPS };
  }
  const options = {
    alpha: Number($('alpha').value), lambda: Number($('lambda').value), epsilon: Number($('epsilon').value),
    loop: $('loop').checked, refine: params.get('refine') !== '0',
    // An edit continues from the previous result (server-side warm start) unless the drawing was
    // cleared or ?warm=0 is given.
    warm: !state.fresh && params.get('warm') !== '0',
  };
  const seconds = Number($('seconds').value);
  if ($('seconds').value !== '' && seconds >= 0.5) options.seconds = seconds;
  for (const k of ['stages', 'rounds', 'iterations', 'patch']) if (params.has(k)) options[k] = Number(params.get(k));
  const clampT = (t) => Math.min(Math.max(t, 0), dur);
  const soft = state.keys.soft.map((k) => (k.point ? { point: k.point.map(r3), frame: k.frame }
    : k.value ? { value: k.value.map(r3), frame: k.frame } : { time: r3(clampT(k.time)), frame: k.frame }));
  for (const k of soft) Object.assign(k, clipFrame(k.frame));
  return { control, options, keyframes: { soft, ...hardAndNegativeKeys(clampT) } };
}

// The page's hard keys (one per control frame, times through `timeOf`) and negative ranges in the
// server's keyframe fields (a library names each key's clip and its frame in the clip).
function hardAndNegativeKeys(timeOf) {
  const seen = new Set();
  const hard = [];
  for (const k of state.keys.hard) {
    const f = Math.round(timeOf(k.time) * FPS);
    if (seen.has(f)) continue;  // one hard keyframe per control frame
    seen.add(f);
    hard.push({ time: r3(timeOf(k.time)), frame: k.frame });
  }
  const negative = [];
  for (const k of state.keys.negative) negative.push(...clipRange(k.first, k.last));
  for (const k of hard) Object.assign(k, clipFrame(k.frame));
  return { hard, negative };
}

// The live stream's keys: its control is the pen as drawn (not stretched to the seconds box), so
// keys keep their times and a soft key's point is a canvas point like the pen's samples; hard keys
// within half a patch of the start are left out (the stream's first rows cannot be pinned); a
// wave's value keys do not apply (the stream follows the pen).
function liveKeys() {
  const half = Math.floor((params.has('patch') ? Number(params.get('patch')) : 11) / 2);
  const { hard, negative } = hardAndNegativeKeys((t) => Math.max(t, 0));
  const soft = [];
  for (const k of state.keys.soft) {
    if (k.point) soft.push({ point: k.point.map(r3), frame: k.frame });
    else if (!k.value) soft.push({ time: r3(Math.max(k.time, 0)), frame: k.frame });
  }
  for (const k of soft) Object.assign(k, clipFrame(k.frame));
  return { soft, hard: hard.filter((k) => Math.round(k.time * FPS) >= half), negative };
}

// ---- libraries -----------------------------------------------------------------------------------

// The clip (index) holding timeline frame f of the original.
function clipOf(f) {
  const clips = (state.motion && state.motion.clips) || [];
  let c = 0;
  while (c + 1 < clips.length && clips[c + 1].first <= f) c += 1;
  return c;
}

// A timeline frame as the keyframe fields: {frame} for one clip, {clip, frame in it} for a library.
function clipFrame(f) {
  const clips = (state.motion && state.motion.clips) || [];
  if (clips.length < 2) return { frame: f };
  const c = clipOf(f);
  return { clip: c, frame: f - clips[c].first };
}

// A negative range of timeline frames, split at the clips' ends for a library.
function clipRange(first, last) {
  const clips = (state.motion && state.motion.clips) || [];
  if (clips.length < 2) return [{ first, last }];
  const out = [];
  for (let c = clipOf(first); c < clips.length && clips[c].first <= last; ++c) {
    const a = Math.max(first, clips[c].first), b = Math.min(last, clips[c].first + clips[c].frames - 1);
    if (a <= b) out.push({ clip: c, first: a - clips[c].first, last: b - clips[c].first });
  }
  return out;
}

// The clips under the timeline (names, frames), with each one's share of the output once a
// library's result is in.
function renderClips() {
  const clips = (state.motion && state.motion.clips) || [];
  const share = state.result && state.result.provenance && state.result.provenance.share;
  $('clips').textContent = clips.length < 2 ? '' : `library of ${clips.length} clips: ` + clips.map((c, i) =>
    `${c.name} (${c.frames} frames, ${c.first}–${c.first + c.frames - 1}${share ? `, ${Math.round(share[i] * 100)} % of the output` : ''})`).join(' · ');
}

let timer = null;
function schedule() {
  projects.edited();  // undo step and autosave
  clearTimeout(timer);
  timer = setTimeout(realign, 120);
}

async function realign() {
  const body = buildRequest();
  if (!body) return;
  setStatus('aligning…', { progress: 0 });
  state.requests = (state.requests || 0) + 1;
  state.lastRequest = { type: body.control.type, at: performance.now() };
  let job;
  // This request uses up `fresh` now, not when it is answered: a new stroke begun while it is on
  // its way sets fresh again, and that must survive this answer (else the new drawing went warm).
  const wasFresh = state.fresh;
  state.fresh = false;
  try {
    job = await api('/api/align', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  } catch (e) {
    if (wasFresh) state.fresh = true;  // nothing to continue from yet
    state.jobId = null;
    markStale(e.message);
    return;
  }
  state.jobId = job.id;
  state.lastRequest.id = job.id;
  state.status = { id: job.id, state: 'queued', progress: 0 };
  // The new job's own status from now on: an earlier failure's message (and state.error, which
  // tests wait on) belongs to a request that is over.
  setStatus('queued…', { progress: 0 });
  setDownloads(null);
  poll(job.id, false);
}

async function poll(id, previewShown) {
  while (state.jobId === id) {
    let s;
    try { s = await api(`/api/jobs/${id}`); } catch (e) { markStale(e.message); return; }
    if (state.jobId !== id) return;  // a newer edit took over
    state.status = s;
    if (s.state === 'queued' || s.state === 'running') {
      setStatus(`${s.phase === 'preview' ? 'preview' : s.phase === 'full' ? 'refining' : s.phase === 'warm' ? 're-aligning' : s.state}… ${Math.round(s.progress * 100)}%`, { progress: s.progress });
      if (s.preview_ready && !previewShown) {
        previewShown = true;
        await showResult(id);
      }
      await new Promise((r) => setTimeout(r, 80));
      continue;
    }
    if (s.state === 'done') {
      await showResult(id);
      if (state.jobId !== id) return;
      const q = state.result.quality;
      setStatus(`done in ${s.seconds.toFixed(2)} s${state.result.warm_started ? ' (from the previous result)' : ''} · ${state.result.frame_count} frames` +
        (q ? ` · structure ${q.structure.toFixed(2)} (higher: follows the drawing), fidelity ${q.fidelity.toFixed(2)} (lower: closer to the original)` : ''), { progress: 1 });
      setDownloads(id);
    } else if (s.state === 'failed') {
      markStale(s.error || 'alignment failed');
    } else {
      setStatus('cancelled', { progress: 0 });
    }
    return;
  }
}

// The result's downloads (BVH and glTF) of job `id`, or none (disabled) while there is none.
function setDownloads(id) {
  for (const [el, ext] of [[$('download'), 'bvh'], [$('download-glb'), 'glb']]) {
    el.setAttribute('aria-disabled', String(id === null));  // still reachable by Tab, said to be off
    if (id === null) { el.classList.add('disabled'); el.removeAttribute('href'); continue; }
    el.href = `/api/jobs/${id}/result.${ext}?workspace=${encodeURIComponent(state.workspace)}`;
    el.classList.remove('disabled');
  }
}

async function showResult(id) {
  let r;
  try { r = await api(`/api/jobs/${id}/result.json`); } catch (e) { setStatus(e.message, { error: true }); return; }
  if (state.jobId !== id) return;
  const first = !state.result || !state.resultJob;
  state.suggestions = r.suggestions || [];
  renderSuggestions();
  const f = viewer.frame;
  putOnView(r, id);
  viewer.setFrame(Math.min(f, r.frames.length - 1));
  if (first && !viewer.playing) togglePlay();
}

// Result `r` of job `id` on view, no longer greyed out; a new result (an edit asked for it, or a
// live update) is shown even when a picked pose of the original was on view.
function putOnView(r, id) {
  state.result = r;
  renderClips();
  state.resultJob = id;
  state.stale = false;
  $('view').classList.remove('stale');
  if (state.showOriginal) { state.showOriginal = false; $('show-original').checked = false; }
  showClip();
}

// ---- upload -----------------------------------------------------------------------------------------

$('upload').addEventListener('change', async () => {
  const files = [...$('upload').files];
  const file = files[0];
  if (!file) return;
  if (files.length > 1) {
    // several files: one library original (POST /api/library), the clips in name order
    files.sort((a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
    setStatus(`uploading a library of ${files.length} files…`);
    try {
      const body = JSON.stringify({ files: await Promise.all(files.map(async (f) => ({ name: f.name, bvh: await f.text() }))) });
      const m = await api('/api/library', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
      setMotion(m);
      setStatus(`loaded a library of ${m.clips.length} clips: ${m.frame_count} frames at ${m.fps} fps` + ((m.warnings || []).length ? ` · warning: ${m.warnings.join('; ')}` : ''));
      schedule();
    } catch (e) {
      setStatus(`the library was not loaded: ${e.message}`, { error: true });
    }
    $('upload').value = '';
    renderClips();
    return;
  }
  setStatus(`uploading ${file.name}…`);
  try {
    const m = await api(`/api/motion?name=${encodeURIComponent(file.name)}`, { method: 'POST', headers: { 'Content-Type': 'application/octet-stream' }, body: await file.text() });
    setMotion(m);
    setStatus(`loaded ${file.name}: ${m.frame_count} frames at ${m.fps} fps` + ((m.warnings || []).length ? ` · warning: ${m.warnings.join('; ')}` : ''));
    schedule();
  } catch (e) {
    setStatus(`${file.name} was not loaded: ${e.message}`, { error: true });
  }
  $('upload').value = '';
  renderClips();
});

function setMotion(m) {
  state.motion = m;
  const n = m.frame_count;
  state.picked = Math.min(state.picked, n - 1);
  $('picked').textContent = `picked frame ${state.picked}`;
  // keys and ranges kept where they still fit the new clip; the notice says what went
  const fitted = fitKeys(state.keys, n);
  state.keys = fitted.keys;
  projects.motionLoaded(m, fitted.notes, { upload: !!state.workspaceReady });
  state.result = null; state.resultJob = null; state.suggestions = [];
  setDownloads(null);
  timeline.setMotion(m);
  renderKeys(); renderSuggestions();
  renderClips();
  viewer.framed = false;
  showClip();
}

// ---- start ------------------------------------------------------------------------------------------

async function start() {
  try {
    state.workspace = (await api('/api/workspaces', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{}' })).workspace;
    state.defaults = await api('/api/defaults');
    setupSliders(state.defaults);
    resetStrip();
    setMotion(await api('/api/motion'));
    setStatus(`original: ${state.motion.name} (${state.motion.frame_count} frames at ${state.motion.fps} fps) · draw on the left`);
    state.workspaceReady = true;  // later originals are uploads
    await projects.restore();  // the last autosaved project, re-aligned
    window.__mamm.ready = true;
  } catch (e) {
    setStatus(`could not start: ${e.message}`, { error: true });
  }
}

// Hooks for tests and the console.
window.__mamm = {
  ready: false, state, viewer, canvas, timeline, live,
  get jobId() { return state.jobId; },
  get status() { return state.status; },
  get result() { return state.result; },
  get resultJob() { return state.resultJob; },
  get motion() { return state.motion; },
  get error() { return state.error; },
  get workspace() { return state.workspace; },
  get stale() { return state.stale; },
  jointPositions: () => viewer.positions(),
  setFrame: (f) => viewer.setFrame(f),
  pick, realign, buildRequest,
  get projects() { return projects; },
};
start();
