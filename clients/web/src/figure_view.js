// The figure as three.js meshes: one shaded group per segment (capsules from the segment's joint
// to its child joints, or to its farthest site for the hands, head and toes), a sphere at every
// joint, the eyes for a sense of facing. The groups are placed from each frame's `segments`
// (world poses in figure.describe order), so the viewer runs no forward kinematics of its own.

import * as THREE from 'three';

const kDensity = 1000;  // kg/m^3: a segment's radius from its mass and length as a cylinder
const kMinRadius = 0.014;
const kMaxRadius = 0.1;

const kColors = {
  left: new THREE.Color(0x6f9fd8),   // the figure's left side: blue
  right: new THREE.Color(0xd89a6f),  // right side: orange
  axial: new THREE.Color(0xc9c4bb),  // pelvis, spine, neck, head
  joint: new THREE.Color(0x3b3f46),
  highlight: new THREE.Color(0xffe27a),
};

function sideOf(name) {
  if (/(^|_)left($|_)/.test(name)) return 'left';
  if (/(^|_)right($|_)/.test(name)) return 'right';
  return 'axial';
}

/// The body part a segment belongs to (what the handles and the timeline call it).
export function bodyPartOf(segmentName) {
  const side = sideOf(segmentName);
  if (/hand|forearm|upper_arm|clavicle/.test(segmentName)) return `${side}_arm`;
  if (/thigh|shank|foot|toes/.test(segmentName)) return `${side}_leg`;
  if (/head|atlas|neck/.test(segmentName)) return 'head';
  if (segmentName === 'pelvis') return 'pelvis';
  return 'torso';
}

function toVec(a) {
  return new THREE.Vector3(a[0], a[1], a[2]);
}

// Where a segment's capsules end, in its own frame.
function segmentEnds(fig, index) {
  const ends = fig.childJoints[index].map((j) => toVec(j.offset));
  const name = fig.segments[index].name;
  const sites = fig.sitesOn[index];
  if (/^foot_/.test(name)) {
    // ankle to heel as well as to the toes joint: the foot reads as a foot
    const heel = sites.find((s) => /_heel$/.test(s.name));
    if (heel) ends.push(toVec(heel.position));
  }
  if (ends.length === 0 && sites.length > 0) {
    let far = null;
    for (const s of sites) {
      const p = toVec(s.position);
      if (far === null || p.length() > far.length()) far = p;
    }
    ends.push(far);
  }
  if (ends.length === 0) ends.push(toVec(fig.segments[index].com).multiplyScalar(2));
  return ends.filter((e) => e.length() > 1e-3);
}

export class FigureView {
  constructor(scene) {
    this.root = new THREE.Group();
    this.root.name = 'figure';
    scene.add(this.root);
    this.segments = [];   // THREE.Group per segment
    this.meshes = [];     // all body meshes (for picking); userData.segment = index
    this.materials = [];  // per segment
    this.figure = null;
    this.xray = false;
    this._highlighted = new Set();
  }

  /// Builds the meshes for a figure.describe result (indexed by indexFigure).
  build(fig) {
    this.clear();
    this.figure = fig;
    const unitSphere = new THREE.SphereGeometry(1, 20, 14);
    const jointMaterial = new THREE.MeshStandardMaterial({color: kColors.joint, roughness: 0.6});
    fig.segments.forEach((seg, i) => {
      const group = new THREE.Group();
      group.name = seg.name;
      group.matrixAutoUpdate = true;
      const material = new THREE.MeshStandardMaterial({
        color: kColors[sideOf(seg.name)].clone(),
        roughness: 0.55,
        metalness: 0.05,
      });
      material.userData.base = material.color.clone();
      this.materials.push(material);
      const ends = segmentEnds(fig, i);
      const totalLength = ends.reduce((sum, e) => sum + e.length(), 0) || 0.05;
      let radius = Math.sqrt(seg.mass / (kDensity * Math.PI * totalLength));
      if (/head/.test(seg.name)) radius = Math.max(radius, 0.075);
      radius = Math.min(kMaxRadius, Math.max(kMinRadius, radius));
      if (/^foot_|^toes_/.test(seg.name)) radius = Math.min(radius, 0.03);
      if (/^hand_/.test(seg.name)) radius = Math.min(radius, 0.03);
      for (const end of ends) {
        const length = end.length();
        const geometry = new THREE.CapsuleGeometry(radius, Math.max(1e-3, length - radius), 6, 14);
        const mesh = new THREE.Mesh(geometry, material);
        // a capsule is along +Y, centred: move it to run from the origin to `end`
        mesh.position.copy(end).multiplyScalar(0.5);
        mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), end.clone().normalize());
        mesh.userData.segment = i;
        mesh.castShadow = true;
        group.add(mesh);
        this.meshes.push(mesh);
      }
      // the joint this segment hangs from
      if (seg.joint) {
        const joint = new THREE.Mesh(unitSphere, jointMaterial);
        joint.scale.setScalar(Math.min(0.035, radius * 0.75 + 0.004));
        joint.userData.segment = i;
        joint.userData.joint = seg.joint;
        group.add(joint);
      }
      if (seg.name === 'head') {
        const eyeMaterial = new THREE.MeshStandardMaterial({color: 0x1d2026, roughness: 0.3});
        for (const s of fig.sitesOn[i].filter((x) => /_eye$/.test(x.name))) {
          const eye = new THREE.Mesh(unitSphere, eyeMaterial);
          eye.scale.setScalar(0.012);
          eye.position.copy(toVec(s.position));
          group.add(eye);
        }
      }
      this.root.add(group);
      this.segments.push(group);
    });
    this.setXray(this.xray);
  }

  clear() {
    for (const g of this.segments) this.root.remove(g);
    this.segments = [];
    this.meshes = [];
    this.materials = [];
    this.figure = null;
  }

  /// Places every segment from frame.segments.
  update(frame) {
    if (!frame || !frame.segments || this.segments.length !== frame.segments.length) return;
    for (let i = 0; i < this.segments.length; ++i) {
      const s = frame.segments[i];
      const g = this.segments[i];
      g.position.set(s[0], s[1], s[2]);
      g.quaternion.set(s[3], s[4], s[5], s[6]);
    }
    this.root.visible = true;
  }

  /// A see-through body, the joints showing through it.
  setXray(on) {
    this.xray = on;
    for (const m of this.materials) {
      m.transparent = on;
      m.opacity = on ? 0.35 : 1;
      m.depthWrite = !on;
      m.needsUpdate = true;
    }
  }

  /// Highlights the segments of the given names (the selected handle's body part).
  highlight(names) {
    this._highlighted = new Set(names);
    this.figure?.segments.forEach((seg, i) => {
      const m = this.materials[i];
      m.color.copy(m.userData.base);
      if (this._highlighted.has(seg.name)) m.color.lerp(kColors.highlight, 0.45);
    });
  }

  /// A site's world position and orientation from the current segment poses, or null.
  siteWorld(name) {
    const fig = this.figure;
    if (!fig) return null;
    const site = fig.siteByName.get(name);
    if (!site) return null;
    const g = this.segments[fig.segmentIndex.get(site.segment)];
    if (!g) return null;
    const q = g.quaternion.clone();
    const p = toVec(site.position).applyQuaternion(q).add(g.position);
    const qs = new THREE.Quaternion(site.orientation[0], site.orientation[1], site.orientation[2],
                                    site.orientation[3]);
    return {position: p, quaternion: q.multiply(qs)};
  }

  /// The world position of segment `name`'s origin (its joint), or null.
  segmentWorld(name) {
    const i = this.figure?.segmentIndex.get(name);
    if (i === undefined) return null;
    const g = this.segments[i];
    return {position: g.position.clone(), quaternion: g.quaternion.clone()};
  }
}
