// The floor and what the balance behaviour works with (paper §4): a floor grid (1 m lines, 0.1 m
// minor lines), the centre of mass with a plumb line to its floor projection, the support
// polygon (the convex hull of the supporting feet, from the frame) and the balance point, all
// coloured by whether the figure is balanced (the COM projection inside the support polygon).

import * as THREE from 'three';

export const kBalancedColor = new THREE.Color(0x3fbf6f);
export const kUnbalancedColor = new THREE.Color(0xe0533d);

export class BalanceView {
  constructor(scene) {
    this.group = new THREE.Group();
    this.group.name = 'balance';
    scene.add(this.group);

    const minor = new THREE.GridHelper(8, 80, 0x2c3138, 0x2c3138);
    minor.material.transparent = true;
    minor.material.opacity = 0.5;
    const major = new THREE.GridHelper(8, 8, 0x59616d, 0x454c56);
    major.position.y = 0.0005;
    this.group.add(minor, major);
    // +Z forward marker: a short arrow on the floor at the origin
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(0, 0.001, 0),
                                        0.4, 0x59616d, 0.08, 0.05);
    this.group.add(arrow);

    // centre of mass: a sphere, a plumb line, a disc where it meets the floor
    this.comMaterial = new THREE.MeshStandardMaterial({color: kBalancedColor, emissive: 0x111111});
    this.com = new THREE.Mesh(new THREE.SphereGeometry(0.03, 24, 16), this.comMaterial);
    this.com.renderOrder = 2;
    this.plumbGeometry = new THREE.BufferGeometry().setFromPoints(
        [new THREE.Vector3(), new THREE.Vector3()]);
    this.plumbMaterial = new THREE.LineDashedMaterial({color: kBalancedColor, dashSize: 0.03,
                                                       gapSize: 0.02});
    this.plumb = new THREE.Line(this.plumbGeometry, this.plumbMaterial);
    this.projection = new THREE.Mesh(
        new THREE.RingGeometry(0.012, 0.028, 32).rotateX(-Math.PI / 2),
        new THREE.MeshBasicMaterial({color: kBalancedColor, side: THREE.DoubleSide}));
    this.projection.position.y = 0.003;

    // balance point: a cross on the floor
    const crossPoints = [-1, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 1].map((v) => v * 0.045);
    const crossGeometry = new THREE.BufferGeometry();
    crossGeometry.setAttribute('position', new THREE.Float32BufferAttribute(crossPoints, 3));
    this.balancePoint = new THREE.LineSegments(crossGeometry,
                                               new THREE.LineBasicMaterial({color: kBalancedColor}));
    this.balancePoint.position.y = 0.004;

    // support polygon: an outline and a translucent fill
    this.polygonLine = new THREE.LineLoop(new THREE.BufferGeometry(),
                                          new THREE.LineBasicMaterial({color: kBalancedColor}));
    this.polygonFill = new THREE.Mesh(
        new THREE.BufferGeometry(),
        new THREE.MeshBasicMaterial({color: kBalancedColor, transparent: true, opacity: 0.18,
                                     side: THREE.DoubleSide, depthWrite: false}));
    this.polygonLine.position.y = 0.002;
    this.polygonFill.position.y = 0.0015;

    this.group.add(this.com, this.plumb, this.projection, this.balancePoint, this.polygonLine,
                   this.polygonFill);
    this.showCom = true;
    this.balanced = true;
  }

  update(frame) {
    if (!frame) return;
    const balanced = !!(frame.balance && frame.balance.inside);
    this.balanced = balanced;
    const color = balanced ? kBalancedColor : kUnbalancedColor;
    for (const m of [this.comMaterial, this.plumbMaterial, this.projection.material,
                     this.balancePoint.material, this.polygonLine.material,
                     this.polygonFill.material]) {
      m.color.copy(color);
    }
    if (frame.com) {
      const [x, y, z] = frame.com;
      this.com.position.set(x, y, z);
      this.projection.position.set(x, 0.003, z);
      const pos = this.plumbGeometry.attributes.position;
      pos.setXYZ(0, x, y, z);
      pos.setXYZ(1, x, 0.003, z);
      pos.needsUpdate = true;
      this.plumbGeometry.computeBoundingSphere();
      this.plumb.computeLineDistances();
    }
    this.com.visible = this.plumb.visible = this.showCom && !!frame.com;
    if (frame.balance && frame.balance.point) {
      const [x, , z] = frame.balance.point;
      this.balancePoint.position.set(x, 0.004, z);
      this.balancePoint.visible = true;
    } else {
      this.balancePoint.visible = false;
    }
    const poly = frame.support_polygon || [];
    if (poly.length >= 2) {
      const points = poly.map((p) => new THREE.Vector3(p[0], 0, p[2]));
      this.polygonLine.geometry.dispose();
      this.polygonLine.geometry = new THREE.BufferGeometry().setFromPoints(points);
      // a fan from the first vertex (the polygon is convex, counter-clockwise)
      const fill = [];
      for (let i = 1; i + 1 < points.length; ++i) {
        for (const p of [points[0], points[i], points[i + 1]]) fill.push(p.x, 0, p.z);
      }
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(fill, 3));
      this.polygonFill.geometry.dispose();
      this.polygonFill.geometry = g;
      this.polygonLine.visible = this.polygonFill.visible = true;
    } else {
      this.polygonLine.visible = this.polygonFill.visible = false;
    }
  }
}
