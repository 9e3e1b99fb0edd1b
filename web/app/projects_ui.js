// The page's side of undo/redo, project files and the autosave (docs/studio.md "Undo, projects
// and autosave"): the Undo / Redo / Save project / Open project buttons, Ctrl+Z, Ctrl+Shift+Z and
// Ctrl+Y, the notice that says what an upload or an opened project dropped or moved, and the
// restore of the last autosaved project when the page loads. main.js calls edited() before every
// re-align, motionLoaded() when an original arrives and restore() once at start.
import { History } from './history.js';
import * as project from './project.js';

export function installProjects({ state, $, canvas, timeline, renderKeys, renderSuggestions, schedule, setStatus }) {
  let applying = false;   // apply() is changing the page: its own events are not edits
  let original = null;    // {name, frame_count, sha256} of the loaded original
  let autosaveNote = null;
  let hashing = Promise.resolve();  // the loaded original's hash, on its way
  let restored = false;  // restore() has read the autosave: from now on every change is saved
  const dom = () => ({ alpha: $('alpha'), lambda: $('lambda'), epsilon: $('epsilon'), loop: $('loop'), seconds: $('seconds') });
  const capture = () => project.capture(state, dom());

  // Makes `doc` the page's document, then aligns it from scratch.
  function apply(doc) {
    applying = true;
    try {
      if (doc.control !== state.mode) {
        // the mode's own hint and tools, as a click on it would (it clears the keys: set below)
        const r = document.querySelector(`input[name=mode][value=${doc.control}]`);
        r.checked = true;
        r.dispatchEvent(new Event('change'));
      }
      state.length = doc.drawing.length;
      $('length').value = String(doc.drawing.length);
      state.sketch = doc.drawing.strokes.map((s) => s.map((p) => [p[0], p[1], p[2]]));
      state.wave = doc.drawing.wave.slice();
      state.labels = doc.drawing.labels.slice();
      state.keys = project.keysOf(doc);
      for (const k of ['alpha', 'lambda', 'epsilon']) {
        $(k).value = String(doc.options[k]);
        $(k).dispatchEvent(new Event('input'));  // the slider's printed value
      }
      $('loop').checked = doc.options.loop;
      $('seconds').value = doc.options.seconds === null ? '' : String(doc.options.seconds);
      state.fresh = true;  // the same document from scratch: the same output as before
      state.suggestions = [];
      renderSuggestions(); renderKeys(); canvas.draw(); timeline.draw();
      schedule();
    } finally {
      applying = false;
    }
  }

  const history = new History({ capture, apply, onChange: () => { buttons(); save(); } });

  // ---- the notice: what was dropped, moved or restored ---------------------------------------------

  const notice = document.createElement('div');
  notice.id = 'notice';
  notice.setAttribute('role', 'status');
  notice.hidden = true;
  notice.innerHTML = '<span class="text"></span> <button type="button" class="dismiss" title="dismiss this message">×</button>';
  notice.querySelector('.dismiss').addEventListener('click', () => { notice.hidden = true; });
  document.querySelector('header').after(notice);
  function say(lines, { warn = false } = {}) {
    const text = lines.filter(Boolean).join(' · ');
    notice.querySelector('.text').textContent = text;
    notice.classList.toggle('warn', warn);
    notice.hidden = !text;
  }

  // ---- buttons and keys ----------------------------------------------------------------------------

  const group = document.createElement('div');
  group.className = 'group';
  group.id = 'project-tools';
  group.innerHTML = `
    <button type="button" id="undo" title="Undo the last edit of the drawing, keys or options (Ctrl+Z)" disabled>↶ Undo</button>
    <button type="button" id="redo" title="Redo (Ctrl+Shift+Z or Ctrl+Y)" disabled>↷ Redo</button>
    <button type="button" id="save-project" title="Save the drawing, keys, ranges and options as a project file (.json)">Save project</button>
    <button type="button" id="open-project" title="Open a project file saved by this page">Open project</button>
    <input id="open-project-file" type="file" accept=".json,application/json" hidden>`;
  $('status').before(group);
  function buttons() {
    $('undo').disabled = !history.canUndo;
    $('redo').disabled = !history.canRedo;
  }
  $('undo').addEventListener('click', () => history.undo());
  $('redo').addEventListener('click', () => history.redo());
  document.addEventListener('keydown', (e) => {
    if (!(e.ctrlKey || e.metaKey) || e.altKey || canvas.drag) return;  // not while the pen is down
    const t = e.target;
    if (t && (t.tagName === 'TEXTAREA' || (t.tagName === 'INPUT' && ['text', 'number'].includes(t.type)))) return;  // the field's own undo
    const key = e.key.toLowerCase();
    if (key === 'z' && !e.shiftKey) { e.preventDefault(); history.undo(); } else if ((key === 'z' && e.shiftKey) || key === 'y') { e.preventDefault(); history.redo(); }
  });

  // ---- project files -------------------------------------------------------------------------------

  const file = () => project.toFile(capture(), original);
  function save() {
    if (!original || applying || !restored) return;
    const err = project.autosave(file());
    if (err !== autosaveNote) { autosaveNote = err; if (err) say([err], { warn: true }); }
  }

  $('save-project').addEventListener('click', () => {
    if (!original) return;
    history.record();
    const blob = new Blob([`${JSON.stringify(file(), null, 1)}\n`], { type: 'application/json' });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `${original.name.replace(/\.bvh$/i, '')}.mamm-project.json`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    setStatus(`saved the project as ${a.download}`);
  });

  $('open-project').addEventListener('click', () => $('open-project-file').click());
  $('open-project-file').addEventListener('change', async () => {
    const f = $('open-project-file').files[0];
    $('open-project-file').value = '';
    if (!f) return;
    let parsed;
    try {
      let obj;
      try { obj = JSON.parse(await f.text()); } catch (e) { throw new Error(`not a JSON file (${e.message})`); }
      parsed = project.parse(obj);
    } catch (e) {
      setStatus(`${f.name} was not opened: ${e.message}`, { error: true });
      say([`${f.name} was not opened: ${e.message}`], { warn: true });
      return;
    }
    open(parsed, `opened ${f.name}`);
    history.record();  // opening is an edit: Undo goes back to the drawing before it
  });

  // Applies a parsed project (file or autosave) to the loaded original, saying what did not fit.
  function open({ doc, original: from }, what) {
    const lines = [what];
    let warn = false;
    if (original && from.sha256 !== original.sha256) {
      warn = true;
      lines.push(`it was made with another original (${from.name}, ${from.frame_count} frames) than the loaded ${original.name} (${original.frame_count} frames): its poses and ranges are frames of that motion; upload it to see the project as it was`);
    }
    const fitted = project.fitKeys(doc.keys, state.motion.frame_count);
    if (fitted.notes.length) { warn = true; lines.push(...fitted.notes); }
    apply({ ...doc, keys: fitted.keys });
    say(lines, { warn });
  }

  // ---- hooks for main.js ---------------------------------------------------------------------------

  return {
    history, capture, apply,
    get notice() { return notice.hidden ? '' : notice.querySelector('.text').textContent; },
    // before every re-align: an edit is complete (not while the pen is down)
    edited() { if (!applying && !canvas.drag) history.record(); },
    // a new original (start or upload): `notes` say which keys did not fit it. Its keys refer to
    // its own frames, so the undo history starts again.
    motionLoaded(m, notes, { upload = false } = {}) {
      original = null;
      history.reset();
      if (upload) say(notes.length ? [`the new original ${m.name} has ${m.frame_count} frames (0–${m.frame_count - 1})`, ...notes] : [], { warn: notes.length > 0 });
      hashing = project.motionHash(m).then((sha256) => {
        if (state.motion !== m) return;  // another upload took over
        original = { name: m.name.split(/[/\\]/).pop(), frame_count: m.frame_count, sha256 };  // the file's name, not the server's path
        save();
      });
      return hashing;
    },
    // once, when the page has its first original: the last autosaved project, if any
    async restore() {
      await hashing;
      const text = project.loadAutosave();
      restored = true;
      if (text === null) return false;
      try {
        const obj = JSON.parse(text);
        open(project.parse(obj), `restored the last project (autosaved ${obj.saved ? new Date(obj.saved).toLocaleString() : 'earlier'})`);
      } catch (e) {
        say([`the autosaved project could not be restored: ${e.message}`], { warn: true });
        return false;
      }
      history.reset();
      return true;
    },
  };
}
