// Keyboard shortcuts and the help overlay that lists them (one table drives both).

import {kHandles} from './handles.js';

const kBalanceModes = ['fixed', 'float', 'off'];

/// [keys shown, description, test(event), run(ctx)]
function shortcutTable() {
  const plain = (key) => (e) => !e.ctrlKey && !e.metaKey && !e.altKey && e.key.toLowerCase() === key;
  const rows = [];
  for (const h of kHandles) {
    rows.push([h.key, `Select ${h.label.toLowerCase()}`, plain(h.key), (c) => {
      if (h.kind === 'head') c.handles.toggleHeadHold();
      c.handles.select(h.id);
    }]);
  }
  rows.push(
      ['Esc', 'Deselect; close this help', (e) => e.key === 'Escape', (c) => c.handles.select(null)],
      ['W / E', 'Foot gizmo: move / turn (heading)', (e) => plain('w')(e) || plain('e')(e),
       (c, e) => c.handles.setFootMode(e.key.toLowerCase() === 'w' ? 'translate' : 'rotate')],
      ['Backspace', "Release the selected hand's goal", (e) => e.key === 'Backspace',
       (c) => c.handles.releaseSelected()],
      ['H', 'Hold the head orientation on/off', plain('h'), (c) => c.handles.toggleHeadHold()],
      ['B', 'Balance mode: fixed → float → off', plain('b'), (c) => {
        const now = c.session.behaviors?.balance?.mode || 'fixed';
        const next = kBalanceModes[(kBalanceModes.indexOf(now) + 1) % kBalanceModes.length];
        c.session.edit('behavior.set', {balance: {mode: next}});
        c.toast(`Balance: ${next}`, {level: 'info', ttlMs: 1500});
      }],
      ['D', 'Switch the dominant foot', plain('d'), (c) => {
        const now = c.session.behaviors?.dominant_foot || 'left';
        c.session.edit('behavior.set', {dominant_foot: now === 'left' ? 'right' : 'left'});
      }],
      ['Ctrl+Z', 'Undo', (e) => (e.ctrlKey || e.metaKey) && !e.shiftKey && e.key.toLowerCase() === 'z',
       (c) => c.actions.undo()],
      ['Ctrl+Shift+Z, Ctrl+Y', 'Redo',
       (e) => (e.ctrlKey || e.metaKey) &&
              ((e.shiftKey && e.key.toLowerCase() === 'z') || e.key.toLowerCase() === 'y'),
       (c) => c.actions.redo()],
      ['Shift+R', 'Reset the pose (standing rest, no goals)',
       (e) => e.shiftKey && !e.ctrlKey && e.key.toLowerCase() === 'r', (c) => c.actions.reset()],
      ['F', 'Frame the figure', plain('f'), (c) => c.actions.frameCamera()],
      ['X', 'X-ray body', plain('x'), (c) => {
        c.panel.model.xray = !c.panel.model.xray;
        c.figureView.setXray(c.panel.model.xray);
        c.panel.refresh();
      }],
      ['Space', 'Timeline: play / pause', (e) => e.key === ' ', (c) => c.timeline.togglePlay()],
      ['Home', 'Timeline: to the start', (e) => e.key === 'Home', (c) => c.timeline.seek(0)],
      ['L', 'Timeline: loop on/off', plain('l'), (c) => c.timeline.setLoop(!c.timeline.clock.loop)],
      ['K', 'Timeline: new action from the last manipulation', plain('k'),
       (c) => c.timeline.createFromManipulation()],
      ['P', 'Timeline: stop and pose interactively', plain('p'), (c) => c.timeline.freeze()],
      ['Delete', 'Timeline: delete the selected action', (e) => e.key === 'Delete',
       (c) => c.timeline.removeSelected()],
      ['?', 'This help', (e) => e.key === '?', null],
  );
  return rows;
}

const kMouse = [
  ['Drag a handle', 'Move it (hands: in the upright plane facing you; feet, centre of mass: on the floor)'],
  ['Shift+drag', 'Feet: turn; centre of mass: up/down (squat, rise); pelvis, chest: sideways'],
  ['Gizmo arrows / rings', 'Move along one axis / turn about one axis'],
  ['Click a body part', 'Select the handle that moves it'],
  ['Drag empty space', 'Orbit the camera (right button: pan, wheel: zoom)'],
  ['Timeline bar', 'Drag to move, drag an edge to change start or end, click to edit'],
  ['Timeline ruler', 'Drag to scrub; Ctrl+wheel zooms the time axis'],
];

export function installShortcuts(ctx) {
  const table = shortcutTable();
  window.addEventListener('keydown', (e) => {
    const t = e.target;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA' ||
              t.isContentEditable)) {
      return;
    }
    if (t && t.tagName === 'BUTTON' && (e.key === ' ' || e.key === 'Enter')) return;
    for (const [, , test, run] of table) {
      if (test(e)) {
        if (run) {
          e.preventDefault();
          run(ctx, e);
        }
        return;
      }
    }
  });
}

export function installHelp(overlay, button) {
  const table = shortcutTable();
  const rows = (list) => list.map(([k, d]) => `<tr><td><kbd>${k}</kbd></td><td>${d}</td></tr>`)
                             .join('');
  overlay.innerHTML = `
    <div class="help-card" role="dialog" aria-label="Help">
      <h2>Stance viewer</h2>
      <p>Pose the figure by dragging its handles: the server solves the whole body under the
      behaviours (feet planted, balance, holds) at every step. Green: the centre of mass is over
      the support polygon (balanced); red: it is not.</p>
      <div class="help-columns">
        <table><thead><tr><th colspan="2">Keys</th></tr></thead><tbody>${rows(table)}</tbody></table>
        <table><thead><tr><th colspan="2">Mouse</th></tr></thead><tbody>${rows(kMouse)}</tbody></table>
      </div>
      <p class="help-units">Units: metres, degrees in the panels (radians on the wire), seconds,
      µs for solve times, mm for balance margins.</p>
      <button class="help-close">Close  [Esc]</button>
    </div>`;
  const toggle = (show) => {
    overlay.hidden = show === undefined ? !overlay.hidden : !show;
  };
  button.addEventListener('click', () => toggle());
  overlay.addEventListener('click', (e) => {
    if (e.target === overlay || e.target.classList.contains('help-close')) toggle(false);
  });
  window.addEventListener('keydown', (e) => {
    const t = e.target;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA')) return;
    if (e.key === '?') toggle();
    if (e.key === 'Escape') toggle(false);
  });
}
