// The panels: behaviours (lil-gui: balance mode and method, dominant foot, holds, torso bend,
// pelvis, heels, view options), the solve report and the connection state (plain DOM, so they
// read as status rather than controls). Behaviour controls write through behavior.set or the
// manipulate.* methods; sliders stream their values while moved (DragChannel) and commit on
// release. Every control shows the server's state after each edit (refresh from scene.get).

import GUI from 'lil-gui';

import {DragChannel} from './drag_channel.js';
import {pelvisAngles, pelvisOrientation, spineTotals} from './handles.js';

const kDeg = 180 / Math.PI;
export const kDistributions = ['whole_spine', 'lower_back', 'upper_back', 'neck_curl'];

function fmt(x, digits = 1) {
  return Number.isFinite(x) ? x.toFixed(digits) : '—';
}

export class BehaviorPanel {
  /// `session`: SceneSession; `handles`: HandleController; `actions`: {undo, redo, reset,
  /// frameCamera, setXray(on), setShowCom(on)}.
  constructor(container, session, handles, actions) {
    this.session = session;
    this.handles = handles;
    this.gui = new GUI({container, title: 'Behaviours', width: 300});
    this.gui.domElement.id = 'behaviour-panel';
    const m = this.model = {
      dominant_foot: 'left', mode: 'fixed', method: 'exact', weight: 0.5, hold_height: false,
      pelvis_hold: true, torso_hold: false, head_hold: false,
      distribution: 'whole_spine', bend_forward: 0, bend_lateral: 0, bend_axial: 0,
      pelvis_forward: 0, pelvis_lateral: 0, pelvis_twist: 0,
      heel_left: 0, heel_right: 0, rise: 3,
      xray: false, show_com: true,
    };
    this.controllers = [];
    this._active = null;  // the controller being moved (not overwritten by refreshes)
    const set = (patch) => session.edit('behavior.set', patch);

    const bal = this.gui.addFolder('Balance');
    this._add(bal.add(m, 'mode', ['fixed', 'float', 'off']).name('Balance mode'))
        .onChange((v) => set({balance: {mode: v}}));
    this._add(bal.add(m, 'method', ['exact', 'fixed_point']).name('Method'))
        .onChange((v) => set({balance: {method: v}}));
    this._add(bal.add(m, 'weight', 0, 1, 0.01).name('Float: weight on right'))
        .onFinishChange((v) => set({balance: {weight: v}}));
    this._add(bal.add(m, 'hold_height').name('Hold COM height'))
        .onChange((v) => set({balance: {hold_height: v}}));
    this._add(bal.add(m, 'dominant_foot', ['left', 'right']).name('Dominant foot'))
        .onChange((v) => set({dominant_foot: v}));

    const holds = this.gui.addFolder('Holds');
    this._add(holds.add(m, 'pelvis_hold').name('Pelvis orientation'))
        .onChange((v) => set({pelvis_hold: v}));
    this._add(holds.add(m, 'torso_hold').name('Torso orientation'))
        .onChange((v) => set({torso_hold: v}));
    this._add(holds.add(m, 'head_hold').name('Head orientation  [H]'))
        .onChange((v) => set({head_hold: v}));

    const bend = this.gui.addFolder('Torso bend (°)');
    this._add(bend.add(m, 'distribution', kDistributions).name('Distribution'));
    const sendBend = () => ({forward: m.bend_forward / kDeg, lateral: m.bend_lateral / kDeg,
                             axial: m.bend_axial / kDeg, distribution: m.distribution});
    this._slider(bend.add(m, 'bend_forward', -90, 120, 1).name('Forward'),
                 'manipulate.bend_torso', sendBend, 'bend_torso');
    this._slider(bend.add(m, 'bend_lateral', -60, 60, 1).name('Lateral (+ left)'),
                 'manipulate.bend_torso', sendBend, 'bend_torso');
    this._slider(bend.add(m, 'bend_axial', -90, 90, 1).name('Axial (+ left)'),
                 'manipulate.bend_torso', sendBend, 'bend_torso');
    bend.add({straighten: () => {
      m.bend_forward = m.bend_lateral = m.bend_axial = 0;
      session.edit('manipulate.bend_torso', sendBend());
    }}, 'straighten').name('Straighten');

    const pelvis = this.gui.addFolder('Pelvis (°)');
    const sendPelvis = () => ({forward: m.pelvis_forward / kDeg, lateral: m.pelvis_lateral / kDeg,
                               twist: m.pelvis_twist / kDeg});
    this._slider(pelvis.add(m, 'pelvis_forward', -60, 60, 1).name('Tilt forward'),
                 'manipulate.rotate_pelvis', sendPelvis, 'rotate_pelvis');
    this._slider(pelvis.add(m, 'pelvis_lateral', -40, 40, 1).name('Tilt left'),
                 'manipulate.rotate_pelvis', sendPelvis, 'rotate_pelvis');
    this._slider(pelvis.add(m, 'pelvis_twist', -90, 90, 1).name('Twist left'),
                 'manipulate.rotate_pelvis', sendPelvis, 'rotate_pelvis');

    const feet = this.gui.addFolder('Feet');
    for (const foot of ['left', 'right']) {
      const key = `heel_${foot}`;
      this._slider(feet.add(m, key, 0, 68, 1).name(`Raise ${foot} heel (°)`),
                   'manipulate.raise_heel', () => ({foot, angle: m[key] / kDeg}), 'raise_heel');
    }
    feet.add(m, 'rise', 0.5, 15, 0.5).name('Rise onto toes (cm)');
    feet.add({rise: () => session.edit('manipulate.rise_onto_toes', {rise: m.rise / 100})},
             'rise').name('Rise onto toes');

    const scene = this.gui.addFolder('Scene');
    scene.add(actions, 'undo').name('Undo  [Ctrl+Z]');
    scene.add(actions, 'redo').name('Redo  [Ctrl+Shift+Z]');
    scene.add(actions, 'reset').name('Reset pose');
    scene.add(actions, 'frameCamera').name('Frame figure  [F]');
    scene.add(actions, 'exportBvh').name('Export timeline as BVH');
    this._add(scene.add(m, 'xray').name('X-ray body  [X]')).onChange((v) => actions.setXray(v));
    this._add(scene.add(m, 'show_com').name('Show centre of mass'))
        .onChange((v) => actions.setShowCom(v));

    session.on('behaviors', () => this.refresh());
    session.on('scene', () => this.refresh());
  }

  _add(c) {
    this.controllers.push(c);
    return c;
  }

  // A slider that streams `method` with params() while moved and commits on release.
  _slider(controller, method, params, kind) {
    this._add(controller);
    let channel = null;
    const s = this.session;
    const send = async (p) => {
      try {
        const r = await s.conn.request(method, {scene: s.sceneId, ...p});
        if (r && r.frame) s._mergeFrame(r.frame);
        return true;
      } catch (e) {
        s.onError(e);
        return false;
      }
    };
    controller.onChange(() => {
      this._active = controller;
      if (!channel) channel = new DragChannel({send});
      channel.push(params());
    });
    controller.onFinishChange(async () => {
      const c = channel;
      channel = null;
      this._active = null;
      if (c && (await c.end())) {
        this.handles.remember(this._manipulation(kind, params()));
      }
      s.scheduleRefresh(0);
    });
  }

  _manipulation(kind, p) {
    switch (kind) {
      case 'bend_torso':
        return {kind, label: 'Bend torso', distribution: p.distribution, part: 'torso',
                target: {bend: {forward: p.forward, lateral: p.lateral, axial: p.axial}}};
      case 'rotate_pelvis': {
        // the orientation rotate_pelvis gives, for an action's target
        return {kind, label: 'Rotate pelvis', part: 'pelvis',
                target: {orientation: pelvisOrientation(this.session.behaviors, p)}};
      }
      case 'raise_heel':
        return {kind, label: `Raise ${p.foot} heel`, foot: p.foot, part: `${p.foot}_foot`,
                target: {angle: p.angle}};
      default:
        return null;
    }
  }

  /// Shows the server's behaviours.
  refresh() {
    const b = this.session.behaviors;
    if (!b) return;
    const m = this.model;
    m.dominant_foot = b.dominant_foot;
    m.mode = b.balance.mode;
    m.method = b.balance.method;
    m.weight = b.balance.weight;
    m.hold_height = b.balance.hold_height;
    m.pelvis_hold = b.pelvis_hold;
    m.torso_hold = b.torso_hold;
    m.head_hold = b.head_hold;
    if (this._active === null) {
      const bend = b.bend.active ? b.bend
                                 : spineTotals(this.session.figure, this.session.frame?.q);
      m.bend_forward = Math.round(bend.forward * kDeg);
      m.bend_lateral = Math.round(bend.lateral * kDeg);
      m.bend_axial = Math.round(bend.axial * kDeg);
      const pelvis = pelvisAngles(b, b.pelvis_orientation);
      m.pelvis_forward = Math.round(pelvis.forward * kDeg);
      m.pelvis_lateral = Math.round(pelvis.lateral * kDeg);
      m.pelvis_twist = Math.round(pelvis.twist * kDeg);
      m.heel_left = Math.round(b.feet.left.heel_raise * kDeg);
      m.heel_right = Math.round(b.feet.right.heel_raise * kDeg);
    }
    for (const c of this.controllers) {
      if (c !== this._active) c.updateDisplay();
    }
  }
}

/// The solve report of the last frame: status, iterations, time, energy, balance margin.
export class SolveReport {
  constructor(element) {
    this.el = element;
    this.el.innerHTML = `
      <h2>Solve</h2>
      <dl>
        <dt>Status</dt><dd data-k="status">—</dd>
        <dt>Iterations</dt><dd data-k="iterations">—</dd>
        <dt>Balance loops</dt><dd data-k="outer">—</dd>
        <dt>Restart from rest</dt><dd data-k="restart">—</dd>
        <dt>Time</dt><dd data-k="micros">—</dd>
        <dt>Energy</dt><dd data-k="energy">—</dd>
        <dt>Margin</dt><dd data-k="margin">—</dd>
        <dt>Balance error</dt><dd data-k="error">—</dd>
      </dl>`;
    this.fields = {};
    for (const dd of this.el.querySelectorAll('dd')) this.fields[dd.dataset.k] = dd;
  }

  update(frame) {
    if (!frame) return;
    const f = this.fields;
    const s = frame.solve;
    if (s) {
      f.status.textContent = s.status;
      f.status.className = s.status === 'converged' ? 'ok' : s.status === 'minimum' ? 'warn' : 'bad';
      f.iterations.textContent = String(s.iterations);
      f.outer.textContent = String(s.outer_iterations);
      f.restart.textContent = s.restart ?? '—';
      f.restart.className = s.restart === 'kept' ? 'warn' : '';
      f.micros.textContent = `${fmt(s.micros, 0)} µs`;
      f.energy.textContent = Number.isFinite(s.energy) ? s.energy.toExponential(2) : '—';
    }
    const b = frame.balance;
    if (b) {
      const sign = b.margin >= 0 ? '+' : '';
      f.margin.textContent = `${sign}${fmt(b.margin * 1000)} mm ${b.inside ? '(inside)' : '(outside)'}`;
      f.margin.className = b.inside ? 'ok' : 'bad';
      f.error.textContent = `${fmt(b.error * 1000, 2)} mm`;
    }
  }
}

/// The connection pill: state, server, revision, latency; a click reconnects.
export class ConnectionStatus {
  constructor(element, connection, session) {
    this.el = element;
    this.conn = connection;
    this.session = session;
    this.el.addEventListener('click', () => connection.reconnectNow());
    this.el.title = 'Click to reconnect now';
    this._timer = setInterval(() => this.update(), 250);
    connection.on('state', () => this.update());
    session.on('sync', () => this.update());
    this.update();
  }

  update() {
    const c = this.conn;
    const s = this.session;
    let text;
    let cls;
    switch (c.state) {
      case 'open':
        cls = s.synced ? 'ok' : 'warn';
        text = s.synced ? `Connected · scene ${s.sceneId} · rev ${s.rev}` : 'Connected · syncing…';
        if (Number.isFinite(c.latencyMs)) text += ` · ${c.latencyMs.toFixed(0)} ms`;
        break;
      case 'reconnecting': {
        const wait = Math.max(0, (c.retryAt - Date.now()) / 1000);
        cls = 'bad';
        text = `Disconnected${c.lastError ? ` (${c.lastError})` : ''} · retrying in ${wait.toFixed(1)} s`;
        break;
      }
      case 'connecting':
        cls = 'warn';
        text = 'Connecting…';
        break;
      default:
        cls = 'bad';
        text = 'Closed';
    }
    this.el.className = `status ${cls}`;
    this.el.dataset.state = c.state;
    this.el.querySelector('.text').textContent = text;
  }
}

/// Error toasts: the server's message, the field it names and the method.
export class Toasts {
  constructor(element) {
    this.el = element;
    this.count = 0;
  }

  show(error, {level = 'error', ttlMs = 7000} = {}) {
    const div = document.createElement('div');
    div.className = `toast ${level}`;
    const message = error && error.message ? error.message : String(error);
    const field = error && error.field ? error.field : '';
    const method = error && error.method ? error.method : '';
    div.innerHTML = '<div class="msg"></div><div class="meta"></div>';
    div.querySelector('.msg').textContent = message;
    const meta = [];
    if (method) meta.push(method);
    if (field) meta.push(`field: ${field}`);
    if (error && error.code) meta.push(`code ${error.code}`);
    div.querySelector('.meta').textContent = meta.join(' · ');
    div.addEventListener('click', () => div.remove());
    this.el.appendChild(div);
    this.count += 1;
    setTimeout(() => div.remove(), ttlMs);
    while (this.el.children.length > 5) this.el.firstChild.remove();
  }
}
