// The timeline editor (paper §6: "through a windowed interface, we can create, modify, and delete
// actions and get a global picture of a movement sequence"): the actions as bars on a time axis,
// one track per body part (lanes for overlapping actions, the server's picture), each bar showing
// its weight envelope; drag a bar to move it, its edges to change start or end; the inspector
// edits the selected action's times, weight function, goal profile and label. Transport: play,
// pause, scrub on the ruler, loop, rate. "+ Action" turns the last manipulation into an action at
// the playhead; the macro menu adds shift-weight, step and turn sequences.
//
// All state is the server's: every edit is a request (action.create / update / delete, macro.*,
// clock.*), and the view is redrawn from its answer's picture, or from action.list and clock.get
// after another client's scene.changed (and after the clock stops at the end).

import {DragChannel} from './drag_channel.js';

const kDeg = 180 / Math.PI;
const kTrackHeight = 26;  // px per lane
const kRulerHeight = 22;
const kMinPxPerSecond = 20;
const kMaxPxPerSecond = 800;

const kPartNames = {
  torso: 'Torso', pelvis: 'Pelvis', com: 'Centre of mass', left_foot: 'Left foot',
  right_foot: 'Right foot', right_palm: 'Right hand', left_palm: 'Left hand',
};

function partName(part) {
  return kPartNames[part] || part.replace(/_/g, ' ');
}

function el(tag, attrs = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.appendChild(c);
  return e;
}

export class TimelineEditor {
  /// `root`: the timeline element; `session`: SceneSession; `handles`: HandleController (for
  /// the last manipulation); `toast(error|string, opts)`.
  constructor(root, session, handles, toast) {
    this.root = root;
    this.session = session;
    this.handles = handles;
    this.toast = toast;
    this.timeline = {actions: [], settings: {frame_rate: 60, cross_fade: true}};
    this.picture = {duration: 0, tracks: []};
    this.clock = {mode: 'frozen', t: 0, rate: 1, playing: false, loop: false, loop_begin: 0,
                  loop_end: 0};
    this.clockAt = performance.now();  // when `clock` was read (to extrapolate t while playing)
    this.selected = null;              // action id
    this.pxPerSecond = 120;
    this.available = null;             // whether the server has the timeline methods
    this._build();
    session.on('sync', (ok) => ok && this.refresh());
    session.on('scene', () => this._scheduleRefresh());
  }

  // ---- layout ----

  _build() {
    const r = this.root;
    r.innerHTML = '';
    this.playButton = el('button', {class: 'tl-play', title: 'Play / pause  [Space]', text: '▶ Play',
                                    onclick: () => this.togglePlay()});
    this.startButton = el('button', {title: 'To the start  [Home]', text: '|◀',
                                     onclick: () => this.seek(0)});
    this.timeText = el('span', {class: 'tl-time', text: '0.00 s'});
    this.loopBox = el('input', {type: 'checkbox', id: 'tl-loop'});
    this.loopBox.addEventListener('change', () => this.setLoop(this.loopBox.checked));
    this.rateSelect = el('select', {title: 'Playback rate'});
    for (const rate of [0.25, 0.5, 1, 2]) {
      this.rateSelect.appendChild(el('option', {value: String(rate), text: `${rate}×`}));
    }
    this.rateSelect.value = '1';
    this.rateSelect.addEventListener('change', () => this.setRate(Number(this.rateSelect.value)));
    this.modeText = el('span', {class: 'tl-mode', text: 'posing'});
    this.addButton = el('button', {class: 'tl-add', title: 'New action from the last manipulation, at the playhead (or after the last action)  [K]',
                                   text: '+ Action', onclick: () => this.createFromManipulation()});
    this.macroSelect = el('select', {class: 'tl-macro',
                                     title: 'Add a macro at the playhead (or after the last action)'});
    for (const [value, text] of [['', 'Macros…'], ['shift_left', 'Shift weight onto left foot'],
                                 ['shift_right', 'Shift weight onto right foot'],
                                 ['step_left', 'Step forward with left foot'],
                                 ['step_right', 'Step forward with right foot'],
                                 ['step_back_left', 'Step back with left foot'],
                                 ['step_side_right', 'Step sideways with right foot'],
                                 ['turn_left', 'Turn 90° left'], ['turn_right', 'Turn 90° right']]) {
      this.macroSelect.appendChild(el('option', {value, text}));
    }
    this.macroSelect.addEventListener('change', () => {
      const v = this.macroSelect.value;
      this.macroSelect.value = '';
      if (v) this.macro(v);
    });
    this.freezeButton = el('button', {title: 'Stop the timeline and pose interactively  [P]',
                                      text: 'Pose', onclick: () => this.freeze()});
    const toolbar = el('div', {class: 'tl-toolbar'}, [
      this.startButton, this.playButton, this.timeText,
      el('label', {for: 'tl-loop', class: 'tl-check'}, [this.loopBox, el('span', {text: 'Loop'})]),
      this.rateSelect, this.modeText, this.freezeButton,
      el('span', {class: 'tl-spacer'}), this.addButton, this.macroSelect,
    ]);
    this.labels = el('div', {class: 'tl-labels'});
    this.ruler = el('div', {class: 'tl-ruler'});
    this.tracks = el('div', {class: 'tl-tracks'});
    this.playhead = el('div', {class: 'tl-playhead'});
    this.area = el('div', {class: 'tl-area'}, [this.ruler, this.tracks, this.playhead]);
    this.message = el('div', {class: 'tl-message'});
    const body = el('div', {class: 'tl-body'}, [this.labels, this.area]);
    this.inspector = el('div', {class: 'tl-inspector'});
    r.append(toolbar, el('div', {class: 'tl-main'}, [body, this.inspector]), this.message);

    this.ruler.addEventListener('pointerdown', (e) => this._scrubStart(e));
    this.area.addEventListener('wheel', (e) => {
      if (!e.ctrlKey && !e.metaKey) return;
      e.preventDefault();
      const f = e.deltaY < 0 ? 1.2 : 1 / 1.2;
      this.pxPerSecond = Math.min(kMaxPxPerSecond, Math.max(kMinPxPerSecond, this.pxPerSecond * f));
      this.userZoomed = true;
      this.render();
    }, {passive: false});
    this.userZoomed = false;  // until Ctrl+wheel, the time axis fits the sequence
    new ResizeObserver(() => this.render()).observe(this.area);
    this.render();
  }

  // ---- server state ----

  _scheduleRefresh() {
    if (this._refreshTimer) return;
    this._refreshTimer = setTimeout(() => {
      this._refreshTimer = null;
      this.refresh();
    }, 50);
  }

  async refresh() {
    const s = this.session;
    if (!s.conn.isOpen) return;
    const methods = s.conn.hello?.capabilities?.methods || [];
    this.available = methods.includes('action.list') && methods.includes('clock.get');
    if (!this.available) {
      this.message.textContent = 'This server has no timeline methods (action.list, clock.get).';
      this.render();
      return;
    }
    try {
      const [list, clock] = await Promise.all([
        s.conn.request('action.list', {scene: s.sceneId}),
        s.conn.request('clock.get', {scene: s.sceneId}),
      ]);
      this.timeline = {actions: list.actions, settings: list.settings};
      this._apply({picture: list.picture, duration: list.duration, clock: clock.clock});
      this.message.textContent = '';
    } catch (e) {
      this.toast(e);
    }
  }

  // Takes what an answer carries: the picture, the duration, the clock.
  _apply(r) {
    if (r.picture) this.picture = r.picture;
    if (r.duration !== undefined) this.picture = {...this.picture, duration: r.duration};
    if (r.clock) this._setClock(r.clock);
    if (this.selected !== null && !this._action(this.selected)) this.selected = null;
    this.render();
  }

  _setClock(clock) {
    this.clock = clock;
    this.clockAt = performance.now();
    this.playButton.textContent = clock.playing ? '|| Pause' : '▶ Play';
    this.playButton.classList.toggle('on', !!clock.playing);
    this.loopBox.checked = !!clock.loop;
    if ([...this.rateSelect.options].some((o) => o.value === String(clock.rate))) {
      this.rateSelect.value = String(clock.rate);
    }
    this.modeText.textContent = clock.mode === 'running' ? (clock.playing ? 'playing' : 'paused')
                                                         : 'posing';
    this.modeText.className = `tl-mode ${clock.mode}`;
  }

  _action(id) {
    return this.timeline.actions.find((a) => a.id === id) || null;
  }

  get duration() {
    return this.picture.duration || 0;
  }

  /// The current time: the frames' t while running, else the clock's.
  get time() {
    const f = this.session.frame;
    if (this.clock.mode === 'running' && f && Number.isFinite(f.t)) return f.t;
    return this.clock.t || 0;
  }

  // A request whose answer carries the picture and/or the clock; the actions are re-read after
  // an edit of them (the picture does not carry targets and weights).
  async _call(method, params = {}, {relist = true} = {}) {
    const r = await this.session.edit(method, params, {refresh: false});
    if (r) {
      this._apply(r);
      if (relist) this._scheduleRefresh();
    }
    return r;
  }

  // ---- transport (clock changes are not edits: no new revision, nothing to undo) ----

  togglePlay() {
    return this.clock.playing ? this.pause() : this.play();
  }
  play() {
    return this._call('clock.play', {rate: Number(this.rateSelect.value), loop: this.loopBox.checked},
                      {relist: false});
  }
  pause() {
    return this._call('clock.pause', {}, {relist: false});
  }
  /// Back to interactive posing (the timeline's base is the posture posed then).
  freeze() {
    return this._call('clock.freeze', {}, {relist: false});
  }
  seek(t) {
    return this._call('clock.seek', {t: Math.max(0, t)}, {relist: false});
  }
  /// Rate and loop are play's parameters: they apply now when playing, else at the next play.
  setRate(rate) {
    this.rateSelect.value = String(rate);
    return this.clock.playing ? this.play() : null;
  }
  setLoop(on) {
    this.loopBox.checked = on;
    return this.clock.playing ? this.play() : null;
  }
  /// Running (playing, paused or scrubbed): a manipulation must freeze time first.
  get running() {
    return this.clock.mode === 'running';
  }

  _timeAt(clientX) {
    const r = this.area.getBoundingClientRect();
    return Math.max(0, (clientX - r.left + this.area.scrollLeft) / this.pxPerSecond);
  }

  _scrubStart(event) {
    if (event.button !== 0) return;
    const s = this.session;
    const channel = new DragChannel({
      send: async (t) => {
        const r = await s.edit('clock.seek', {t}, {refresh: false});
        if (r && r.clock) this._setClock(r.clock);
        return !!r;
      },
    });
    this.ruler.setPointerCapture(event.pointerId);
    const move = (e) => {
      const t = this._timeAt(e.clientX);
      this._scrubT = t;
      channel.push(t);
      this._drawPlayhead();
    };
    const up = async () => {
      this.ruler.removeEventListener('pointermove', move);
      this.ruler.removeEventListener('pointerup', up);
      await channel.end();
      this._scrubT = undefined;
      this._scheduleRefresh();
    };
    this.ruler.addEventListener('pointermove', move);
    this.ruler.addEventListener('pointerup', up);
    move(event);
  }

  // ---- actions ----

  /// Where a new action starts: the playhead while the timeline runs (the user put it there),
  /// else the end of the sequence (pose, add, pose, add... appends one after the other).
  get insertTime() {
    const t = this.running ? this.time : this.duration;
    return Math.round(t * 100) / 100;
  }

  /// Creates an action from the last manipulation, 1 s long, at insertTime.
  async createFromManipulation() {
    const m = this.handles.lastManipulation;
    if (!m) {
      this.toast('Move a handle (or a slider) first: the new action takes the last manipulation ' +
                 'as its target.', {level: 'info'});
      return null;
    }
    const start = this.insertTime;
    const action = {kind: m.kind, label: m.label, start, end: start + 1,
                    target: m.target, weight: {kind: 'constant', scale: 1},
                    profile: {kind: 'ease_in_out'}};
    if (m.site) action.site = m.site;
    if (m.foot) action.foot = m.foot;
    if (m.distribution) action.distribution = m.distribution;
    const r = await this._call('action.create', action);
    if (r && r.action) {
      this.selected = r.action.id;
      await this.refresh();
    }
    return r;
  }

  async modify(id, patch) {
    return this._call('action.update', {action: id, ...patch});
  }

  async remove(id) {
    const r = await this._call('action.delete', {action: id});
    if (r && this.selected === id) this.selected = null;
    return r;
  }

  async macro(which) {
    const start = this.insertTime;
    const [name, ...rest] = which.split('_');
    let method;
    let params;
    if (name === 'shift') {
      method = 'macro.shift_weight';
      params = {foot: rest[0], start, duration: 0.8};
    } else if (name === 'step') {
      const direction = rest.length === 2 ? rest[0] : 'front';
      const foot = rest[rest.length - 1];
      method = 'macro.step';
      params = {foot, direction, distance: direction === 'side' ? 0.2 : 0.3, start, duration: 2};
    } else {
      method = 'macro.turn';
      params = {angle: (rest[0] === 'left' ? 1 : -1) * Math.PI / 2, start, duration: 4};
    }
    return this._call(method, params);
  }

  // ---- drawing ----

  render() {
    const tracks = this.picture.tracks || [];
    if (!this.userZoomed && this.area.clientWidth > 0) {
      const fit = (this.area.clientWidth - 24) / Math.max(3, this.duration * 1.1);
      this.pxPerSecond = Math.min(kMaxPxPerSecond, Math.max(kMinPxPerSecond, fit));
    }
    const span = Math.max(this.area.clientWidth / this.pxPerSecond, this.duration + 1);
    const width = span * this.pxPerSecond;
    this.labels.innerHTML = '';
    this.tracks.innerHTML = '';
    this.labels.appendChild(el('div', {class: 'tl-label-ruler', text: 'Body part'}));
    this._drawRuler(span, width);
    let y = 0;
    for (const track of tracks) {
      const lanes = Math.max(1, track.lanes || 1);
      const h = lanes * kTrackHeight;
      this.labels.appendChild(el('div', {class: 'tl-label', style: `height:${h}px`,
                                         text: partName(track.body_part)}));
      const row = el('div', {class: 'tl-track', style: `height:${h}px;width:${width}px`});
      for (const item of track.items) row.appendChild(this._bar(item));
      this.tracks.appendChild(row);
      y += h;
    }
    if (tracks.length === 0) {
      const hint = this.available === false
                       ? 'Timeline unavailable on this server.'
                       : 'No actions yet: move a handle, then press “+ Action” (K), or pick a macro.';
      this.tracks.appendChild(el('div', {class: 'tl-empty', style: `width:${width}px`, text: hint}));
      y = kTrackHeight;
    }
    this.tracks.style.height = `${y}px`;
    this.playhead.style.height = `${y + kRulerHeight}px`;
    this._drawPlayhead();
    this._drawInspector();
    const enabled = this.available !== false;
    for (const b of [this.playButton, this.startButton, this.addButton, this.macroSelect,
                     this.rateSelect, this.loopBox, this.freezeButton]) {
      b.disabled = !enabled;
    }
  }

  _drawRuler(span, width) {
    this.ruler.innerHTML = '';
    this.ruler.style.width = `${width}px`;
    const step = this.pxPerSecond >= 200 ? 0.25 : this.pxPerSecond >= 60 ? 0.5 : 1;
    for (let t = 0; t <= span + 1e-9; t += step) {
      const major = Math.abs(t - Math.round(t)) < 1e-9;
      const tick = el('div', {class: `tl-tick${major ? ' major' : ''}`,
                              style: `left:${t * this.pxPerSecond}px`});
      if (major) tick.appendChild(el('span', {text: `${Math.round(t)} s`}));
      this.ruler.appendChild(tick);
    }
    if (this.clock.loop && this.clock.loop_end > this.clock.loop_begin) {
      this.ruler.appendChild(el('div', {
        class: 'tl-loop-range',
        style: `left:${this.clock.loop_begin * this.pxPerSecond}px;` +
               `width:${(this.clock.loop_end - this.clock.loop_begin) * this.pxPerSecond}px`,
      }));
    }
  }

  _bar(item) {
    const left = item.start * this.pxPerSecond;
    const w = Math.max(4, (item.end - item.start) * this.pxPerSecond);
    const bar = el('div', {
      class: `tl-bar kind-${item.kind}${item.id === this.selected ? ' selected' : ''}`,
      style: `left:${left}px;width:${w}px;top:${(item.lane || 0) * kTrackHeight + 2}px;` +
             `height:${kTrackHeight - 4}px`,
      title: `${item.label || item.kind}: ${item.start.toFixed(2)}–${item.end.toFixed(2)} s`,
      'data-id': String(item.id),
    });
    // the weight envelope (cross-fade included), 0 at the bottom, the peak at the top
    const weights = item.weight || [];
    if (weights.length >= 2) {
      const peak = Math.max(...weights, 1e-9);
      const pts = weights.map((v, i) => `${(i / (weights.length - 1)) * 100},${100 - (v / peak) * 100}`);
      const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
      svg.setAttribute('viewBox', '0 0 100 100');
      svg.setAttribute('preserveAspectRatio', 'none');
      svg.classList.add('tl-envelope');
      const poly = document.createElementNS('http://www.w3.org/2000/svg', 'polygon');
      poly.setAttribute('points', `0,100 ${pts.join(' ')} 100,100`);
      svg.appendChild(poly);
      bar.appendChild(svg);
    }
    bar.appendChild(el('span', {class: 'tl-bar-label', text: item.label || item.kind}));
    const left_ = el('div', {class: 'tl-edge left'});
    const right_ = el('div', {class: 'tl-edge right'});
    bar.append(left_, right_);
    bar.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      e.stopPropagation();
      const mode = e.target === left_ ? 'start' : e.target === right_ ? 'end' : 'move';
      this._barDrag(e, bar, item, mode);
    });
    return bar;
  }

  _barDrag(event, bar, item, mode) {
    bar.setPointerCapture(event.pointerId);
    const x0 = event.clientX;
    let start = item.start;
    let end = item.end;
    let moved = false;
    const snap = (t) => Math.round(t * 20) / 20;  // 50 ms
    const move = (e) => {
      const dt = (e.clientX - x0) / this.pxPerSecond;
      if (Math.abs(e.clientX - x0) > 3) moved = true;
      if (!moved) return;
      if (mode === 'move') {
        start = Math.max(0, snap(item.start + dt));
        end = start + (item.end - item.start);
      } else if (mode === 'start') {
        start = Math.min(item.end - 0.05, Math.max(0, snap(item.start + dt)));
      } else {
        end = Math.max(item.start + 0.05, snap(item.end + dt));
      }
      bar.style.left = `${start * this.pxPerSecond}px`;
      bar.style.width = `${Math.max(4, (end - start) * this.pxPerSecond)}px`;
    };
    const up = async () => {
      bar.removeEventListener('pointermove', move);
      bar.removeEventListener('pointerup', up);
      this.selected = item.id;
      if (moved && (start !== item.start || end !== item.end)) {
        await this.modify(item.id, {start, end});
      } else {
        this.render();
      }
    };
    bar.addEventListener('pointermove', move);
    bar.addEventListener('pointerup', up);
  }

  _drawPlayhead() {
    const t = this._scrubT !== undefined ? this._scrubT : this.time;
    this.playhead.style.left = `${t * this.pxPerSecond}px`;
    this.timeText.textContent = `${t.toFixed(2)} / ${this.duration.toFixed(2)} s`;
  }

  /// Per animation frame: moves the playhead.
  tick() {
    this._drawPlayhead();
  }

  _drawInspector() {
    const box = this.inspector;
    box.innerHTML = '';
    const a = this.selected !== null ? this._action(this.selected) : null;
    if (!a) {
      box.appendChild(el('div', {class: 'tl-hint',
                                 text: 'Select an action to edit its times and weight function.'}));
      return;
    }
    const form = el('form', {class: 'tl-form'});
    form.noValidate = true;  // the server validates and names the bad field
    const row = (label, input, cls = '') =>
        form.appendChild(el('label', cls ? {class: cls} : {}, [el('span', {text: label}), input]));
    const num = (name, value, step, min, max) => {
      const i = el('input', {type: 'number', name, step: String(step), value: String(value)});
      if (min !== undefined) i.min = String(min);
      if (max !== undefined) i.max = String(max);
      return i;
    };
    const select = (name, options, value) => {
      const s = el('select', {name});
      for (const o of options) s.appendChild(el('option', {value: o, text: o.replace(/_/g, ' ')}));
      s.value = value;
      return s;
    };
    form.appendChild(el('h3', {text: `${a.label || a.kind}  (#${a.id}, ${a.kind.replace(/_/g, ' ')})`}));
    row('Label', el('input', {type: 'text', name: 'label', value: a.label || ''}), 'wide');
    row('Start (s)', num('start', a.start, 0.05, 0));
    row('End (s)', num('end', a.end, 0.05, 0));
    row('Weight', select('weight_kind', ['constant', 'increase', 'decrease', 'ease_in_out'],
                         a.weight.kind));
    row('Peak', num('weight_scale', a.weight.scale, 0.1, 0));
    row('Low (×peak)', num('weight_low', a.weight.low, 0.05, 0, 1));
    row('Ramp (×life)', num('weight_ramp', a.weight.ramp, 0.05, 0, 0.5));
    row('Goal motion', select('profile_kind', ['linear', 'ease_in_out'], a.profile.kind));
    if (a.kind === 'bend_torso') {
      row('Distribution', select('distribution',
                                 ['whole_spine', 'lower_back', 'upper_back', 'neck_curl'],
                                 a.distribution));
    }
    form.appendChild(el('div', {class: 'tl-target', text: targetSummary(a)}));
    const buttons = el('div', {class: 'tl-buttons'}, [
      el('button', {type: 'submit', text: 'Apply'}),
      el('button', {type: 'button', class: 'danger', text: 'Delete  [Del]',
                    onclick: () => this.remove(a.id)}),
    ]);
    form.appendChild(buttons);
    form.addEventListener('submit', (e) => {
      e.preventDefault();
      const f = new FormData(form);
      const patch = {
        label: String(f.get('label')),
        start: Number(f.get('start')),
        end: Number(f.get('end')),
        weight: {kind: f.get('weight_kind'), scale: Number(f.get('weight_scale')),
                 low: Number(f.get('weight_low')), ramp: Number(f.get('weight_ramp'))},
        profile: {kind: f.get('profile_kind')},
      };
      if (f.get('distribution')) patch.distribution = f.get('distribution');
      this.modify(a.id, patch);
    });
    box.appendChild(form);
  }

  /// Deletes the selected action (Del key).
  removeSelected() {
    if (this.selected !== null) return this.remove(this.selected);
    return null;
  }
}

function targetSummary(a) {
  const t = a.target || {};
  const v = (p) => `(${p.map((x) => x.toFixed(2)).join(', ')}) m`;
  switch (a.kind) {
    case 'reach':
      return `Moves ${a.site} to ${t.position ? v(t.position) : '—'}`;
    case 'move_foot':
      return `Moves the ${a.foot} foot's ball to ${t.position ? v(t.position) : '—'}` +
             (t.heading !== undefined ? `, heading ${(t.heading * kDeg).toFixed(0)}°` : '');
    case 'move_com':
      return `Balance point to ${t.position ? v(t.position) : '—'}` +
             (t.com_height ? ' (with the COM height)' : '');
    case 'rotate_pelvis':
      return 'Turns the pelvis to the recorded orientation';
    case 'bend_torso':
      return `Bends the torso to forward ${((t.bend?.forward || 0) * kDeg).toFixed(0)}°, ` +
             `lateral ${((t.bend?.lateral || 0) * kDeg).toFixed(0)}°, ` +
             `axial ${((t.bend?.axial || 0) * kDeg).toFixed(0)}°`;
    case 'raise_heel':
      return `Raises the ${a.foot} heel to ${((t.angle || 0) * kDeg).toFixed(0)}°`;
    default:
      return '';
  }
}
