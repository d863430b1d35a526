// The Stance viewer: wires the connection, the scene model, the 3D view (figure, balance,
// handles), the panels, the timeline and the keyboard together. window.stance exposes the parts
// for the browser test and for the console.

import * as THREE from 'three';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

import {BalanceView} from './balance_view.js';
import {FigureView} from './figure_view.js';
import {HandleController, kHandles} from './handles.js';
import {installHelp, installShortcuts} from './keyboard.js';
import {BehaviorPanel, ConnectionStatus, SolveReport, Toasts} from './panels.js';
import {Connection, defaultUrl} from './rpc.js';
import {SceneSession} from './scene_session.js';
import {TimelineEditor} from './timeline.js';
import './style.css';

const query = new URLSearchParams(window.location.search);
const toasts = new Toasts(document.getElementById('toasts'));
const toast = (e, opts) => toasts.show(e, opts);

const conn = new Connection(defaultUrl());
const session = new SceneSession(conn, query.get('scene') || 'default');
session.onError = (e) => {
  if (e && e.code === 0 && e.message === 'connection lost') return;  // the status pill says so
  console.warn(e);
  toast(e);
};

// ---- the 3D view (the panels work without it when WebGL is unavailable) ----

const viewport = document.getElementById('viewport');
const webgl = {ok: false, reason: ''};
let renderer = null;
try {
  renderer = new THREE.WebGLRenderer({antialias: true});
  webgl.ok = true;
  webgl.renderer = renderer.getContext().getParameter(renderer.getContext().VERSION);
} catch (e) {
  webgl.reason = String(e && e.message ? e.message : e);
  const box = document.getElementById('webgl-error');
  box.hidden = false;
  box.textContent = `WebGL is unavailable in this browser (${webgl.reason}): the figure cannot be ` +
                    'drawn, but the panels and the timeline still work.';
}

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1e23);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
camera.position.set(-1.7, 1.5, 2.6);
const view = {scene, camera, renderer, orbit: null};
const figureView = new FigureView(scene);
const balanceView = new BalanceView(scene);
let handles = null;
let panel = null;
let timeline = null;

scene.add(new THREE.HemisphereLight(0xdfe6f0, 0x30343a, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(-2, 4, 3);
scene.add(sun);

const tooltip = document.getElementById('tooltip');
function showTooltip(text, x, y) {
  if (!text) {
    tooltip.hidden = true;
    return;
  }
  tooltip.hidden = false;
  tooltip.textContent = text;
  const r = viewport.getBoundingClientRect();
  tooltip.style.left = `${x - r.left + 14}px`;
  tooltip.style.top = `${y - r.top + 14}px`;
}

const uiHooks = {
  toast,
  tooltip: showTooltip,
  distribution: () => panel ? panel.model.distribution : 'whole_spine',
  beforeManipulate: () => (timeline && timeline.running ? timeline.freeze() : null),
  changed: () => {
    updateHandleList();
    needsRender = true;
  },
};

if (renderer) {
  renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
  renderer.domElement.id = 'view';
  viewport.prepend(renderer.domElement);
  // handles first: their pointer listeners must run before the orbit camera's
  handles = new HandleController(view, session, figureView, uiHooks);
  view.orbit = new OrbitControls(camera, renderer.domElement);
  view.orbit.target.set(0, 0.95, 0);
  view.orbit.enableDamping = true;
  view.orbit.dampingFactor = 0.12;
  view.orbit.update();
} else {
  // no 3D view: a stand-in with the same interface for the panels and the timeline
  handles = {lastManipulation: null, selected: null, busy: 0, dragCount: 0, remember(m) {
    this.lastManipulation = m;
  }, select() {}, update() {}, toggleHeadHold: () => session.edit('behavior.set',
      {head_hold: !(session.behaviors && session.behaviors.head_hold)}),
  releaseSelected: async () => false, setFootMode() {}, screenPosition: () => null};
}

function resize() {
  const r = viewport.getBoundingClientRect();
  camera.aspect = Math.max(0.1, r.width / Math.max(1, r.height));
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(r.width, r.height, true);
}
new ResizeObserver(resize).observe(viewport);
resize();

function frameCamera() {
  const com = session.frame && session.frame.com ? session.frame.com : [0, 0.95, 0];
  const target = new THREE.Vector3(com[0], 0.9, com[2]);
  const offset = camera.position.clone().sub(view.orbit ? view.orbit.target : target);
  offset.setLength(4.2);
  if (view.orbit) view.orbit.target.copy(target);
  camera.position.copy(target).add(offset);
  view.orbit?.update();
}

// ---- panels and timeline ----

const actions = {
  undo: () => session.edit('scene.undo'),
  redo: () => session.edit('scene.redo'),
  reset: () => session.edit('manipulate.reset'),
  frameCamera,
  // the timeline played at 30 frames/s as BVH text (scene.export), saved as a file
  exportBvh: async () => {
    const r = await session.read('scene.export', {format: 'bvh'});
    if (!r) return;
    const url = URL.createObjectURL(new Blob([r.text], {type: 'text/plain'}));
    const a = document.createElement('a');
    a.href = url;
    a.download = `stance-${session.sceneId}.bvh`;
    a.click();
    setTimeout(() => URL.revokeObjectURL(url), 1000);
    toast(`Exported ${r.frames} frames at ${r.fps} fps (${r.from}–${r.to} s)`, {level: 'info'});
  },
  setXray: (on) => {
    figureView.setXray(on);
    requestRender();
  },
  setShowCom: (on) => {
    balanceView.showCom = on;
    balanceView.update(session.frame);
    requestRender();
  },
};
panel = new BehaviorPanel(document.getElementById('gui-container'), session, handles, actions);
const report = new SolveReport(document.getElementById('solve-report'));
new ConnectionStatus(document.getElementById('status'), conn, session);
timeline = new TimelineEditor(document.getElementById('timeline'), session, handles, toast);

// The handle list: one button per handle (its key), the selected one lit, a release button for
// a hand that has a goal.
const handleList = document.getElementById('handle-list');
function updateHandleList() {
  if (!handleList.dataset.built) {
    handleList.dataset.built = '1';
    for (const h of kHandles) {
      const b = document.createElement('button');
      b.className = 'handle-button';
      b.dataset.handle = h.id;
      b.innerHTML = `<kbd>${h.key}</kbd><span></span>`;
      b.querySelector('span').textContent = h.label;
      b.addEventListener('click', () => {
        if (h.kind === 'head') handles.toggleHeadHold();
        handles.select(h.id);
      });
      handleList.appendChild(b);
    }
    const release = document.createElement('button');
    release.id = 'release-hand';
    release.textContent = 'Release hand goal  [Backspace]';
    release.addEventListener('click', () => handles.releaseSelected());
    handleList.appendChild(release);
  }
  for (const b of handleList.querySelectorAll('.handle-button')) {
    b.classList.toggle('selected', b.dataset.handle === handles.selected);
    const h = kHandles.find((x) => x.id === b.dataset.handle);
    const goal = h.kind === 'reach' && session.constraintOn(h.site);
    const held = h.kind === 'head' && session.behaviors && session.behaviors.head_hold;
    b.classList.toggle('active', !!goal || !!held);
  }
  const sel = handles.selected ? kHandles.find((x) => x.id === handles.selected) : null;
  document.getElementById('release-hand').hidden =
      !(sel && sel.kind === 'reach' && session.constraintOn(sel.site));
  document.getElementById('selection-hint').textContent = sel ? hintFor(sel) : 
      'Drag a handle to pose the figure · click a body part to select it · ? for help';
}

function hintFor(h) {
  switch (h.kind) {
    case 'reach':
      return `${h.label}: drag the ball (upright plane facing you) or a gizmo arrow; Backspace releases it`;
    case 'foot':
      return `${h.label}: drag on the floor; Shift+drag turns it; W/E: gizmo move/turn`;
    case 'com':
      return 'Centre of mass: drag on the floor moves the balance point; Shift+drag or the Y arrow squats/rises';
    case 'pelvis':
      return 'Pelvis: drag sideways to twist, up/down to tilt forward, Shift+drag to tilt sideways; or the rings';
    case 'chest':
      return 'Chest: drag to bend the torso (distribution in Behaviours › Torso bend); or the rings';
    case 'head':
      return 'Head: click toggles holding its orientation';
    default:
      return '';
  }
}

session.on('constraints', updateHandleList);
session.on('behaviors', updateHandleList);
session.on('figure', (fig) => {
  figureView.build(fig);
  figureView.highlight([]);
});

// ---- the loop ----

// Draws only when something changed (a frame arrived, the camera or a handle moved, the window
// or a view option changed), so an idle viewer costs nothing and a software renderer keeps up.
let drawnFrame = null;
let reportAt = 0;
let needsRender = true;
let renders = 0;
const requestRender = () => {
  needsRender = true;
};
function animate(now) {
  requestAnimationFrame(animate);
  const f = session.frame;
  if (f !== drawnFrame && f) {
    drawnFrame = f;
    figureView.update(f);
    balanceView.update(f);
    needsRender = true;
  }
  if (now - reportAt > 100) {
    reportAt = now;
    report.update(f);
  }
  timeline.tick();
  if (renderer) {
    if (view.orbit.update()) needsRender = true;
    if (needsRender) {
      needsRender = false;
      handles.update();
      renderer.render(scene, camera);
      renders += 1;
    }
  }
}
requestAnimationFrame(animate);
if (renderer) {
  for (const type of ['pointermove', 'pointerdown', 'pointerup', 'wheel']) {
    renderer.domElement.addEventListener(type, requestRender, {passive: true});
  }
  view.orbit.addEventListener('change', requestRender);
  handles.gizmo.addEventListener('change', requestRender);
}
window.addEventListener('keydown', requestRender);
new ResizeObserver(requestRender).observe(viewport);
for (const e of ['constraints', 'behaviors', 'figure', 'sync']) session.on(e, requestRender);

installShortcuts({session, handles, timeline, panel, actions, figureView, toast});
installHelp(document.getElementById('help'), document.getElementById('help-button'));
updateHandleList();
conn.connect();

// ---- for tests and the console ----

window.stance = {
  conn, session, handles, timeline, view, figureView, balanceView, webgl,
  /// Connected, figure described, a frame with segment poses received.
  ready: () => conn.isOpen && session.synced && !!session.figure && !!session.frame &&
               !!session.frame.segments,
  /// No drag being committed and no request waiting.
  idle: () => (handles.busy || 0) === 0 && !(handles.drag) && conn.pendingCount === 0,
  handleScreen: (id) => handles.screenPosition(id),
  /// The page position (CSS pixels) of a world point.
  project: (p) => {
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    const r = viewport.getBoundingClientRect();
    return {x: r.left + (v.x + 1) / 2 * r.width, y: r.top + (1 - v.y) / 2 * r.height};
  },
  renders: () => renders,
  cameraPose: () => ({position: camera.position.toArray(),
                      target: view.orbit ? view.orbit.target.toArray() : null}),
  toasts: () => toasts.count,
};
