// Direct manipulation (paper §5): a handle per thing the user moves, dragged with the mouse
// either on the handle itself (free drag) or on the three.js TransformControls gizmo of the
// selected handle (one axis, plane or ring at a time). The orbit camera is off while dragging.
//
//   handle        free drag                          gizmo                 server
//   hand          in the vertical plane facing the   translate             constraint.add (once),
//                 camera                                                   goal.move
//   foot          on the floor; Shift: heading       translate X/Z, or     manipulate.move_foot
//                                                    rotate about Y (E)
//   centre of     on the floor (balance point);      translate (Y: squat   manipulate.move_com
//   mass          Shift: up/down (squat, rise)       or rise)
//   pelvis        x: twist, y: tilt forward;         rotate (local)        manipulate.rotate_pelvis
//                 Shift+x: tilt sideways
//   chest         x: axial, y: bend forward;         rotate (local)        manipulate.bend_torso
//                 Shift+x: bend sideways                                   (chosen distribution)
//   head          click: hold its orientation on/off                       behavior.set head_hold
//
// Drags are sent through a DragChannel (throttled, final commit on release). After each drag the
// last manipulation is remembered (lastManipulation) so the timeline can turn it into an action.

import * as THREE from 'three';
import {TransformControls} from 'three/addons/controls/TransformControls.js';

import {DragChannel} from './drag_channel.js';
import {bodyPartOf} from './figure_view.js';

export const kHandles = [
  {id: 'right_hand', label: 'Right hand', key: '1', kind: 'reach', site: 'right_palm',
   side: 'right', segments: ['hand_right', 'forearm_right', 'upper_arm_right']},
  {id: 'left_hand', label: 'Left hand', key: '2', kind: 'reach', site: 'left_palm', side: 'left',
   segments: ['hand_left', 'forearm_left', 'upper_arm_left']},
  {id: 'right_foot', label: 'Right foot', key: '3', kind: 'foot', foot: 'right', site: 'right_ball',
   side: 'right', segments: ['foot_right', 'toes_right', 'shank_right']},
  {id: 'left_foot', label: 'Left foot', key: '4', kind: 'foot', foot: 'left', site: 'left_ball',
   side: 'left', segments: ['foot_left', 'toes_left', 'shank_left']},
  {id: 'com', label: 'Centre of mass', key: '5', kind: 'com', segments: []},
  {id: 'pelvis', label: 'Pelvis', key: '6', kind: 'pelvis', site: 'pelvis_centre',
   segments: ['pelvis']},
  {id: 'chest', label: 'Chest (bend torso)', key: '7', kind: 'chest', site: 'chest',
   segments: ['T1', 'T2', 'T3', 'T4', 'T5', 'T6', 'T7', 'T8']},
  {id: 'head', label: 'Head (hold)', key: '8', kind: 'head', site: 'head_vertex',
   segments: ['head', 'atlas', 'neck']},
];

// Which handle a click on a body part selects.
const kHandleOfPart = {
  right_arm: 'right_hand', left_arm: 'left_hand', right_leg: 'right_foot', left_leg: 'left_foot',
  pelvis: 'pelvis', torso: 'chest', head: 'head',
};

const kColors = {
  right: 0xff9a55, left: 0x5aa8ff, com: 0xfff07a, pelvis: 0xc58bff, chest: 0x6fe0c8,
  head: 0x9aa3ad, headHeld: 0x7dff9a,
};

const kRotatePerPixel = 0.008;  // rad per pixel of free-drag rotation
const kPickOrder = ['reach', 'com', 'foot', 'head', 'chest', 'pelvis'];

function onTop(material) {
  material.depthTest = false;
  material.depthWrite = false;
  material.transparent = true;
  return material;
}

function makeMarker(handle) {
  const group = new THREE.Group();
  group.name = `handle:${handle.id}`;
  let mesh;
  switch (handle.kind) {
    case 'reach': {
      const color = kColors[handle.side];
      mesh = new THREE.Mesh(new THREE.SphereGeometry(0.035, 24, 16),
                            onTop(new THREE.MeshBasicMaterial({color, opacity: 0.85})));
      const ring = new THREE.Mesh(new THREE.TorusGeometry(0.05, 0.005, 8, 32),
                                  onTop(new THREE.MeshBasicMaterial({color, opacity: 0.6})));
      group.add(ring);
      break;
    }
    case 'foot': {
      const color = kColors[handle.side];
      const shape = new THREE.Shape();
      shape.moveTo(0, 0.09);
      shape.lineTo(0.045, -0.03);
      shape.lineTo(0, -0.01);
      shape.lineTo(-0.045, -0.03);
      shape.closePath();
      const g = new THREE.ShapeGeometry(shape).rotateX(Math.PI / 2);  // +shape y -> +Z
      mesh = new THREE.Mesh(g, onTop(new THREE.MeshBasicMaterial(
                                   {color, opacity: 0.85, side: THREE.DoubleSide})));
      mesh.position.y = 0.01;
      break;
    }
    case 'com':
      mesh = new THREE.Mesh(new THREE.OctahedronGeometry(0.06),
                            onTop(new THREE.MeshBasicMaterial({color: kColors.com, wireframe: true})));
      break;
    case 'pelvis':
      mesh = new THREE.Mesh(new THREE.TorusGeometry(0.17, 0.01, 8, 48).rotateX(Math.PI / 2),
                            onTop(new THREE.MeshBasicMaterial({color: kColors.pelvis, opacity: 0.8})));
      // a nose showing which way the pelvis faces
      group.add(new THREE.Mesh(new THREE.ConeGeometry(0.02, 0.06, 12).rotateX(Math.PI / 2)
                                   .translate(0, 0, 0.2),
                               onTop(new THREE.MeshBasicMaterial({color: kColors.pelvis}))));
      break;
    case 'chest':
      mesh = new THREE.Mesh(new THREE.TorusGeometry(0.15, 0.009, 8, 48).rotateX(Math.PI / 2)
                                .translate(0, 0, -0.09),
                            onTop(new THREE.MeshBasicMaterial({color: kColors.chest, opacity: 0.8})));
      group.add(new THREE.Mesh(new THREE.ConeGeometry(0.018, 0.05, 12).rotateX(Math.PI / 2)
                                   .translate(0, 0, 0.09),
                               onTop(new THREE.MeshBasicMaterial({color: kColors.chest}))));
      break;
    case 'head':
      mesh = new THREE.Mesh(new THREE.TorusGeometry(0.06, 0.012, 8, 32).rotateX(Math.PI / 2),
                            onTop(new THREE.MeshBasicMaterial({color: kColors.head, opacity: 0.9})));
      mesh.position.y = 0.05;
      break;
    default:
      throw new Error(`unknown handle kind ${handle.kind}`);
  }
  group.add(mesh);
  if (handle.kind === 'pelvis' || handle.kind === 'chest' || handle.kind === 'head') {
    // a solid knob at the grab point (the rings are hollow)
    const color = handle.kind === 'head' ? kColors.head : kColors[handle.kind];
    const knob = new THREE.Mesh(new THREE.SphereGeometry(0.025, 16, 12),
                                onTop(new THREE.MeshBasicMaterial({color, opacity: 0.9})));
    knob.position.copy(mesh.position);
    knob.userData.knob = true;
    group.add(knob);
  }
  group.traverse((o) => {
    o.renderOrder = 10;
    o.userData.handle = handle.id;
  });
  return group;
}

// Euler 'YXZ' of a rotation as the server's (twist/axial about +Y, forward about +X, lateral
// about -Z): R = Ry(a) Rx(f) R-z(l).
export function anglesOf(q) {
  const e = new THREE.Euler().setFromQuaternion(q, 'YXZ');
  return {forward: e.x, lateral: -e.z, axial: e.y};
}
export function quaternionOf({forward, lateral, axial}) {
  return new THREE.Quaternion().setFromEuler(new THREE.Euler(forward, axial, -lateral, 'YXZ'));
}
const kYAxis = new THREE.Vector3(0, 1, 0);
function yaw(angle) {
  return new THREE.Quaternion().setFromAxisAngle(kYAxis, angle);
}

/// The feet's mean heading (rad), which rotate_pelvis measures its angles from.
export function facingOf(behaviors) {
  return behaviors ? 0.5 * (behaviors.feet.left.heading + behaviors.feet.right.heading) : 0;
}

/// rotate_pelvis's angles {forward, lateral, twist} of a world pelvis orientation [x, y, z, w].
export function pelvisAngles(behaviors, orientation) {
  const q = new THREE.Quaternion(...orientation);
  const a = anglesOf(yaw(facingOf(behaviors)).invert().multiply(q));
  return {forward: a.forward, lateral: a.lateral, twist: a.axial};
}

/// The world pelvis orientation [x, y, z, w] rotate_pelvis gives for {forward, lateral, twist}.
export function pelvisOrientation(behaviors, {forward, lateral, twist}) {
  return yaw(facingOf(behaviors)).multiply(quaternionOf({forward, lateral, axial: twist}))
      .toArray();
}

/// The total spine bend of a posture: the sums of the vertebral DOFs (rad).
export function spineTotals(figure, q) {
  const totals = {forward: 0, lateral: 0, axial: 0};
  if (!figure || !q) return totals;
  figure.dof_order.forEach((name, i) => {
    const m = /^v\d+\.(flexion|lateral_bend|axial_rotation)$/.exec(name);
    if (!m) return;
    const key = m[1] === 'flexion' ? 'forward' : m[1] === 'lateral_bend' ? 'lateral' : 'axial';
    totals[key] += q[i];
  });
  return totals;
}

export class HandleController {
  /// `view`: {scene, camera, renderer, orbit}; `session`: SceneSession; `figureView`:
  /// FigureView; `ui`: {distribution() -> name, toast(error), changed(handleId)}.
  constructor(view, session, figureView, ui) {
    this.view = view;
    this.session = session;
    this.figureView = figureView;
    this.ui = ui;
    this.dom = view.renderer.domElement;
    this.group = new THREE.Group();
    this.group.name = 'handles';
    view.scene.add(this.group);
    this.markers = new Map();
    for (const h of kHandles) {
      const m = makeMarker(h);
      m.visible = false;  // until the figure is there
      this.markers.set(h.id, m);
      this.group.add(m);
    }
    // a line from a hand to its goal when they differ
    this.goalLines = new Map();
    for (const h of kHandles.filter((x) => x.kind === 'reach')) {
      const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(
                                      [new THREE.Vector3(), new THREE.Vector3()]),
                                  onTop(new THREE.LineBasicMaterial({color: kColors[h.side]})));
      line.renderOrder = 9;
      line.visible = false;
      this.goalLines.set(h.id, line);
      this.group.add(line);
    }
    this.selected = null;   // handle id
    this.drag = null;       // {handle, channel, ...} while dragging
    this.dragCount = 0;     // drags committed (tests)
    this.lastManipulation = null;
    this.busy = 0;          // drags still being committed
    this.raycaster = new THREE.Raycaster();

    // Pointer order: these listeners first (a press on a handle itself is a free drag, and
    // keeps the gizmo out of it), then the gizmo's (a press on one of its axes or rings), then
    // the orbit camera's (made after this), which is off while either drags.
    this.dom.addEventListener('pointerdown', (e) => this._pointerDown(e));
    this.dom.addEventListener('pointermove', (e) => this._pointerMove(e));
    this.dom.addEventListener('pointerup', (e) => this._pointerUp(e));
    this.dom.addEventListener('pointercancel', (e) => this._pointerUp(e));
    this.gizmo = new TransformControls(view.camera);
    this.gizmo.setSize(0.7);
    this.gizmoHelper = this.gizmo.getHelper();
    view.scene.add(this.gizmoHelper);
    this.gizmo.addEventListener('dragging-changed', (e) => {
      view.orbit.enabled = !e.value;
      if (e.value) {
        this._beginDrag(this.selected, {source: 'gizmo', axis: this.gizmo.axis});
      } else {
        this._endDrag();
      }
    });
    this.gizmo.addEventListener('objectChange', () => {
      if (this.drag && this.drag.source === 'gizmo') this._changed();
    });
    this.gizmo.connect(this.dom);
    this._pressed = null;  // {x, y, id} a press that may become a click
    this.footMode = 'translate';
  }

  handle(id) {
    return kHandles.find((h) => h.id === id) || null;
  }

  // ---- following the figure ----

  /// Places every handle not being dragged where its goal or body part is now.
  update() {
    const s = this.session;
    const f = s.frame;
    if (!f || !this.figureView.figure) return;
    for (const h of kHandles) {
      const m = this.markers.get(h.id);
      if (this.drag && this.drag.handle.id === h.id) continue;
      const pose = this._currentPose(h);
      if (!pose) {
        m.visible = false;
        continue;
      }
      m.visible = true;
      m.position.copy(pose.position);
      m.quaternion.copy(pose.quaternion);
    }
    for (const [id, line] of this.goalLines) {
      const h = this.handle(id);
      const site = this.figureView.siteWorld(h.site);
      const goal = this.markers.get(id).position;
      const c = s.constraintOn(h.site);
      const dragged = !!this.drag && this.drag.handle.id === id;
      line.visible = !!site && (!!c || dragged) && site.position.distanceTo(goal) > 0.01;
      if (line.visible) {
        const pos = line.geometry.attributes.position;
        pos.setXYZ(0, site.position.x, site.position.y, site.position.z);
        pos.setXYZ(1, goal.x, goal.y, goal.z);
        pos.needsUpdate = true;
        line.geometry.computeBoundingSphere();
      }
    }
    const held = !!(s.behaviors && s.behaviors.head_hold);
    for (const c of this.markers.get('head').children) {
      c.material.color.set(held ? kColors.headHeld : kColors.head);
    }
  }

  _currentPose(h) {
    const s = this.session;
    const fv = this.figureView;
    switch (h.kind) {
      case 'reach': {
        const c = s.constraintOn(h.site);
        if (c && c.target && c.target.position) {
          const site = fv.siteWorld(h.site);
          return {position: new THREE.Vector3(...c.target.position),
                  quaternion: site ? site.quaternion : new THREE.Quaternion()};
        }
        return fv.siteWorld(h.site);
      }
      case 'foot': {
        const site = fv.siteWorld(h.site);
        if (!site) return null;
        // heading: the foot's yaw (its +Z projected on the floor)
        const fwd = new THREE.Vector3(0, 0, 1).applyQuaternion(site.quaternion);
        const heading = Math.atan2(fwd.x, fwd.z);
        return {position: new THREE.Vector3(site.position.x, 0, site.position.z),
                quaternion: yaw(heading)};
      }
      case 'com': {
        const c = s.frame.com;
        return c ? {position: new THREE.Vector3(...c), quaternion: new THREE.Quaternion()} : null;
      }
      case 'pelvis':
      case 'chest':
      case 'head':
        return fv.siteWorld(h.site);
      default:
        return null;
    }
  }

  // ---- selection ----

  select(id) {
    if (this.drag) return;
    const h = id ? this.handle(id) : null;
    this.selected = h ? h.id : null;
    this.figureView.highlight(h ? h.segments : []);
    if (!h || h.kind === 'head') {
      this.gizmo.detach();
    } else {
      this.gizmo.attach(this.markers.get(h.id));
      this._configureGizmo(h);
    }
    this.ui.changed?.('selection');
  }

  _configureGizmo(h) {
    const g = this.gizmo;
    g.showX = g.showY = g.showZ = true;
    g.setSpace('world');
    switch (h.kind) {
      case 'reach':
      case 'com':
        g.setMode('translate');
        break;
      case 'foot':
        if (this.footMode === 'rotate') {
          g.setMode('rotate');
          g.showX = g.showZ = false;
        } else {
          g.setMode('translate');
          g.showY = false;
        }
        break;
      case 'pelvis':
      case 'chest':
        g.setMode('rotate');
        g.setSpace('local');
        break;
      default:
        break;
    }
  }

  /// Feet: gizmo moves ('translate') or turns ('rotate') the selected foot.
  setFootMode(mode) {
    this.footMode = mode;
    const h = this.selected ? this.handle(this.selected) : null;
    if (h && h.kind === 'foot') this._configureGizmo(h);
  }

  // ---- pointer ----

  _ndc(event) {
    const r = this.dom.getBoundingClientRect();
    return new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1,
                             -((event.clientY - r.top) / r.height) * 2 + 1);
  }

  _pick(event) {
    this.raycaster.setFromCamera(this._ndc(event), this.view.camera);
    const visible = [...this.markers.values()].filter((m) => m.visible);
    const hits = this.raycaster.intersectObjects(visible, true);
    if (hits.length > 0) {
      // overlapping handles: the selected one, then points before rings
      const rank = (id) => (id === this.selected ? -1 : kPickOrder.indexOf(this.handle(id).kind));
      let best = hits[0];
      for (const h of hits) {
        if (rank(h.object.userData.handle) < rank(best.object.userData.handle)) best = h;
      }
      return {handle: best.object.userData.handle, point: best.point};
    }
    const body = this.raycaster.intersectObjects(this.figureView.meshes, false);
    if (body.length > 0) {
      const seg = this.figureView.figure.segments[body[0].object.userData.segment];
      return {body: seg.name, point: body[0].point};
    }
    return null;
  }

  _pointerDown(event) {
    if (event.button !== 0 || this.drag) return;
    const hit = this._pick(event);
    this._pressed = {x: event.clientX, y: event.clientY, hit};
    if (!hit || !hit.handle) return;
    const h = this.handle(hit.handle);
    this.view.orbit.enabled = false;  // before OrbitControls sees this press
    if (this.selected !== h.id) this.select(h.id);
    if (h.kind === 'head') return;    // a click, handled on release
    this.gizmo.enabled = false;       // this press is the handle's, not the gizmo's
    this.dom.setPointerCapture(event.pointerId);
    this._beginDrag(h.id, {source: 'free', event});
    event.preventDefault();
  }

  _pointerMove(event) {
    this._hover(event);
    if (!this.drag || this.drag.source !== 'free') return;
    const d = this.drag;
    const m = this.markers.get(d.handle.id);
    const dx = event.clientX - d.startX;
    const dy = event.clientY - d.startY;
    const kind = d.handle.kind;
    if (kind === 'pelvis' || kind === 'chest') {
      const a = {...d.startAngles};
      if (event.shiftKey) {
        a.lateral -= dx * kRotatePerPixel;
      } else {
        a.axial += dx * kRotatePerPixel;
        a.forward += dy * kRotatePerPixel;
      }
      d.angles = a;
      m.quaternion.copy(d.frameQ).multiply(quaternionOf(a));
      this._changed();
      return;
    }
    if (kind === 'foot' && event.shiftKey) {
      m.quaternion.copy(yaw(d.startHeading - dx * kRotatePerPixel));
      d.turned = true;
      this._changed();
      return;
    }
    this.raycaster.setFromCamera(this._ndc(event), this.view.camera);
    let plane = d.plane;
    if (kind === 'com' && event.shiftKey) {
      // vertical: a plane through the COM facing the camera horizontally
      const n = new THREE.Vector3().subVectors(this.view.camera.position, d.startPosition);
      n.y = 0;
      if (n.lengthSq() < 1e-9) n.set(0, 0, 1);
      plane = new THREE.Plane().setFromNormalAndCoplanarPoint(n.normalize(), m.position);
      d.vertical = true;
    }
    const p = new THREE.Vector3();
    if (!this.raycaster.ray.intersectPlane(plane, p)) return;
    if (kind === 'com' && event.shiftKey) {
      m.position.y = p.y - (d.grabOffset ? d.grabOffset.y : 0);
    } else {
      p.sub(d.grabOffset);
      if (kind === 'foot' || kind === 'com') p.y = m.position.y;
      m.position.copy(p);
    }
    this._changed();
  }

  _pointerUp(event) {
    const pressed = this._pressed;
    this._pressed = null;
    if (this.drag && this.drag.source === 'free') {
      if (this.dom.hasPointerCapture(event.pointerId)) this.dom.releasePointerCapture(event.pointerId);
      this._endDrag();
      this.view.orbit.enabled = true;
      this.gizmo.enabled = true;
      return;
    }
    this.gizmo.enabled = true;
    if (!this.gizmo.dragging) this.view.orbit.enabled = true;
    if (!pressed || Math.hypot(event.clientX - pressed.x, event.clientY - pressed.y) > 4) return;
    const hit = pressed.hit;
    if (hit && hit.handle === 'head') {
      this.toggleHeadHold();
    } else if (hit && hit.body && !this.gizmo.dragging) {
      const part = bodyPartOf(hit.body);
      this.select(kHandleOfPart[part] || null);
    } else if (!hit && !this.gizmo.axis) {
      this.select(null);
    }
  }

  _hover(event) {
    if (this.drag) return;
    const tip = this.ui.tooltip;
    if (!tip) return;
    const hit = this._pick(event);
    if (hit && hit.handle) {
      const h = this.handle(hit.handle);
      tip(`${h.label}  [${h.key}]`, event.clientX, event.clientY);
      this.dom.style.cursor = h.kind === 'head' ? 'pointer' : 'grab';
    } else {
      tip(null);
      this.dom.style.cursor = '';
    }
  }

  // ---- drags ----

  _beginDrag(id, {source, event = null, axis = null}) {
    const h = this.handle(id);
    if (!h || h.kind === 'head' || this.drag) return;
    const m = this.markers.get(h.id);
    const d = {handle: h, source, axis, startPosition: m.position.clone(),
               startQuaternion: m.quaternion.clone(), vertical: false, turned: false};
    if (event) {
      d.startX = event.clientX;
      d.startY = event.clientY;
      this.raycaster.setFromCamera(this._ndc(event), this.view.camera);
      if (h.kind === 'foot' || h.kind === 'com') {
        d.plane = new THREE.Plane(new THREE.Vector3(0, 1, 0), -m.position.y);
      } else {
        // a vertical plane facing the camera: up on the screen is up in the world (the view
        // plane itself when looking nearly straight down)
        const n = new THREE.Vector3();
        this.view.camera.getWorldDirection(n);
        const horizontal = new THREE.Vector3(n.x, 0, n.z);
        if (horizontal.lengthSq() > 0.05) n.copy(horizontal.normalize());
        d.plane = new THREE.Plane().setFromNormalAndCoplanarPoint(n.negate(), m.position);
      }
      const p = new THREE.Vector3();
      d.grabOffset = this.raycaster.ray.intersectPlane(d.plane, p) ? p.sub(m.position)
                                                                   : new THREE.Vector3();
    }
    if (h.kind === 'foot') {
      const fwd = new THREE.Vector3(0, 0, 1).applyQuaternion(m.quaternion);
      d.startHeading = Math.atan2(fwd.x, fwd.z);
      d.floorY = this._footGoalY(h.foot);
    }
    if (h.kind === 'pelvis') {
      // relative to the feet's mean heading, as rotate_pelvis takes it
      d.frameQ = yaw(facingOf(this.session.behaviors));
      d.startAngles = anglesOf(d.frameQ.clone().invert().multiply(m.quaternion));
    }
    if (h.kind === 'chest') {
      const b = this.session.behaviors;
      const start = b && b.bend && b.bend.active
                        ? {forward: b.bend.forward, lateral: b.bend.lateral, axial: b.bend.axial}
                        : spineTotals(this.session.figure, this.session.frame.q);
      d.startAngles = start;
      // the marker turns by the change of bend, in the chest's own frame at the start
      d.frameQ = m.quaternion.clone().multiply(quaternionOf(start).invert());
      d.distribution = this.ui.distribution ? this.ui.distribution() : 'whole_spine';
    }
    d.channel = this._channelFor(h, d);
    this.drag = d;
    this.ui.changed?.('drag');
  }

  _footGoalY(foot) {
    const b = this.session.behaviors;
    return b && b.feet && b.feet[foot] ? b.feet[foot].position[1] : 0;
  }

  _channelFor(h, d) {
    // a manipulation poses the interactive figure: a running timeline is frozen first
    const before = this.ui.beforeManipulate ? this.ui.beforeManipulate() : null;
    const channel = this._channelOf(h, d);
    if (before && channel) channel.waitFor(before);
    return channel;
  }

  _channelOf(h, d) {
    const s = this.session;
    const toast = (e) => this.ui.toast?.(e);
    const request = (method) => async (params) => {
      try {
        const r = await s.conn.request(method, {scene: s.sceneId, ...params});
        if (r && r.frame) s._mergeFrame(r.frame);
        return true;
      } catch (e) {
        toast(e);
        return false;
      }
    };
    switch (h.kind) {
      case 'reach': {
        let id = s.constraintOn(h.site)?.id ?? null;
        const prepare = id !== null ? null : async () => {
          const r = await s.edit('constraint.add', {
            kind: 'position', site: h.site, name: h.label.toLowerCase(),
            target: {position: d.startPosition.toArray()}}, {refresh: false});
          if (!r) return false;
          id = r.constraint.id;
          s.constraints = [...s.constraints, r.constraint];
          return true;
        };
        const move = request('goal.move');
        return new DragChannel({
          mode: 'notify', prepare, minIntervalMs: 16,
          send: async (position, final) => {
            const params = {constraint: id, position};
            if (!final) return s.conn.notify('goal.move', {scene: s.sceneId, ...params});
            const ok = await move(params);
            // the goal as the server now has it, until the refresh brings the list
            if (ok) {
              s.constraints = s.constraints.map(
                  (c) => (c.id === id ? {...c, target: {...c.target, position}} : c));
            }
            return ok;
          },
        });
      }
      case 'foot': {
        const move = request('manipulate.move_foot');
        return new DragChannel({send: (v) => move(v)});
      }
      case 'com': {
        const move = request('manipulate.move_com');
        return new DragChannel({send: (v) => move(v)});
      }
      case 'pelvis': {
        const rotate = request('manipulate.rotate_pelvis');
        return new DragChannel({send: (v) => rotate(v)});
      }
      case 'chest': {
        const bend = request('manipulate.bend_torso');
        return new DragChannel({send: (v) => bend(v)});
      }
      default:
        return null;
    }
  }

  // The value the drag stands for now, in the form its method takes.
  _value() {
    const d = this.drag;
    const m = this.markers.get(d.handle.id);
    const s = this.session;
    switch (d.handle.kind) {
      case 'reach':
        return m.position.toArray();
      case 'foot': {
        const v = {foot: d.handle.foot, position: [m.position.x, d.floorY, m.position.z]};
        const rotating = d.turned || (d.source === 'gizmo' && this.gizmo.mode === 'rotate');
        if (rotating) {
          const fwd = new THREE.Vector3(0, 0, 1).applyQuaternion(m.quaternion);
          v.heading = Math.atan2(fwd.x, fwd.z);
          d.turned = true;
        }
        return v;
      }
      case 'com': {
        // the gizmo's Y arrow and vertical planes squat or rise; its centre (XYZ) moves on the floor
        const vertical = d.vertical ||
                         (d.source === 'gizmo' && ['Y', 'XY', 'YZ'].includes(d.axis));
        d.vertical = vertical;
        if (!vertical) m.position.y = d.startPosition.y;
        // a horizontal move sends the COM's own height, which the server takes as "no change"
        const y = vertical ? m.position.y : (s.frame && s.frame.com ? s.frame.com[1] : m.position.y);
        return {position: [m.position.x, y, m.position.z]};
      }
      case 'pelvis': {
        const a = d.source === 'free' ? d.angles
                                      : anglesOf(d.frameQ.clone().invert().multiply(m.quaternion));
        return {forward: a.forward, lateral: a.lateral, twist: a.axial};
      }
      case 'chest': {
        let a = d.angles;
        if (d.source !== 'free') {
          const delta = anglesOf(d.startQuaternion.clone().invert().multiply(m.quaternion));
          a = {forward: d.startAngles.forward + delta.forward,
               lateral: d.startAngles.lateral + delta.lateral,
               axial: d.startAngles.axial + delta.axial};
        }
        return {forward: a.forward, lateral: a.lateral, axial: a.axial,
                distribution: d.distribution};
      }
      default:
        return null;
    }
  }

  _changed() {
    const d = this.drag;
    if (!d || !d.channel) return;
    d.value = this._value();
    d.channel.push(d.value);
  }

  async _endDrag() {
    const d = this.drag;
    if (!d) return;
    this.drag = null;
    this.busy += 1;
    try {
      const ok = d.channel ? await d.channel.end() : false;
      if (ok && d.value !== undefined) {
        this.dragCount += 1;
        this.lastManipulation = this._manipulation(d);
      }
    } finally {
      this.busy -= 1;
      this.session.scheduleRefresh(0);
      this.ui.changed?.('drag');
    }
  }

  // What the drag did, as an action kind and target (timeline.js turns it into an action).
  _manipulation(d) {
    const h = d.handle;
    const v = d.value;
    switch (h.kind) {
      case 'reach':
        return {kind: 'reach', label: `${h.label} reach`, site: h.site, part: h.site,
                target: {position: v}};
      case 'foot': {
        const target = {position: v.position};
        if (v.heading !== undefined) target.heading = v.heading;
        return {kind: 'move_foot', label: `Move ${h.foot} foot`, foot: h.foot,
                part: `${h.foot}_foot`, target};
      }
      case 'com':
        return {kind: 'move_com', label: d.vertical ? 'Squat / rise' : 'Shift balance',
                part: 'com', target: {position: v.position, com_height: d.vertical}};
      case 'pelvis': {
        const m = this.markers.get(h.id);
        return {kind: 'rotate_pelvis', label: 'Rotate pelvis', part: 'pelvis',
                target: {orientation: m.quaternion.toArray()}};
      }
      case 'chest':
        return {kind: 'bend_torso', label: 'Bend torso', part: 'torso',
                distribution: v.distribution,
                target: {bend: {forward: v.forward, lateral: v.lateral, axial: v.axial}}};
      default:
        return null;
    }
  }

  /// Records a manipulation made from a panel (e.g. raise heel) for the timeline.
  remember(manipulation) {
    this.lastManipulation = manipulation;
  }

  // ---- commands ----

  async toggleHeadHold() {
    const b = this.session.behaviors;
    const on = !(b && b.head_hold);
    const r = await this.session.edit('behavior.set', {head_hold: on});
    if (r) this.ui.changed?.('behaviors');
  }

  /// Removes the selected hand's goal (the hand stays where it is).
  async releaseSelected() {
    const h = this.selected ? this.handle(this.selected) : null;
    if (!h || h.kind !== 'reach') return false;
    const c = this.session.constraintOn(h.site);
    if (!c) return false;
    const r = await this.session.edit('constraint.remove', {constraint: c.id});
    return !!r;
  }

  /// The screen position (CSS pixels, page coordinates) of a handle, for tests and tooltips.
  screenPosition(id) {
    const m = this.markers.get(id);
    if (!m || !m.visible) return null;
    const mesh = m.children[m.children.length - 1];  // the knob, or the handle's own mesh
    const p = new THREE.Vector3();
    mesh.getWorldPosition(p);
    p.project(this.view.camera);
    const r = this.dom.getBoundingClientRect();
    return {x: r.left + (p.x + 1) / 2 * r.width, y: r.top + (1 - p.y) / 2 * r.height};
  }
}
