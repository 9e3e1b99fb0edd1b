// Undo and redo over the page's document (project.js capture(): the drawing, keys, ranges,
// options and control type). Each edit that re-aligns records the document once it is complete
// (a stroke when the pen lifts, a key when it is dropped, a slider when it is let go); undo and
// redo put back the exact document recorded before, which the page then aligns from scratch, so
// the output is the one that document gives from scratch.
export class History {
  // capture(): the current document; apply(doc): make it the page's (and re-align);
  // onChange(history): after every record, undo, redo or reset (buttons, autosave).
  constructor({ capture, apply, onChange = () => {}, limit = 200 }) {
    this.capture = capture;
    this.apply = apply;
    this.onChange = onChange;
    this.limit = limit;   // undo steps kept (the oldest are forgotten)
    this.undoStack = [];  // JSON texts of earlier documents
    this.redoStack = [];
    this.current = null;  // JSON text of the document on view
  }

  get canUndo() { return this.undoStack.length > 0; }
  get canRedo() { return this.redoStack.length > 0; }

  // Forget every step: the document on view is the first one.
  reset() {
    this.undoStack = [];
    this.redoStack = [];
    this.current = JSON.stringify(this.capture());
    this.onChange(this);
  }

  // Records the document on view when it differs from the last recorded one; returns whether it did.
  record() {
    const now = JSON.stringify(this.capture());
    if (now === this.current) return false;
    if (this.current !== null) this.undoStack.push(this.current);
    if (this.undoStack.length > this.limit) this.undoStack.shift();
    this.redoStack.length = 0;  // in place: step() holds the stacks
    this.current = now;
    this.onChange(this);
    return true;
  }

  undo() { return this.step(this.undoStack, this.redoStack); }
  redo() { return this.step(this.redoStack, this.undoStack); }

  step(from, to) {
    this.record();  // an edit not recorded yet (a slider moved, no re-align yet) is a step of its own
    if (!from.length) return false;
    to.push(this.current);
    this.current = from.pop();
    this.apply(JSON.parse(this.current));
    this.onChange(this);
    return true;
  }
}
