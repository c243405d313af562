// What the agents draw over the bodies: intersection lines, vision cones, waypoints. Each kind
// is a pool of objects reused from state to state, since states come up to 60 times a second.
import * as THREE from 'three';

const ON_TOP = 10;   // render after the bodies, with depth test off, so they show through walls

// LineSegments over one growable buffer; drawRange hides the unused tail.
export class SegmentPool {
  constructor(parent, color) {
    this.parent = parent;
    this.material = new THREE.LineBasicMaterial({ color, depthTest: false, depthWrite: false,
                                                  transparent: true });
    this.capacity = 0;
    this.object = null;
    this.grow(256);
  }

  grow(segments) {
    const old = this.object;
    this.capacity = segments;
    const g = new THREE.BufferGeometry();
    this.positions = new Float32Array(segments * 6);
    const attr = new THREE.BufferAttribute(this.positions, 3);
    attr.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('position', attr);
    g.setDrawRange(0, 0);
    this.object = new THREE.LineSegments(g, this.material);
    this.object.renderOrder = ON_TOP;
    this.object.frustumCulled = false;   // the bounding sphere would go stale every state
    if (old) {
      this.parent.remove(old);
      old.geometry.dispose();
    }
    this.parent.add(this.object);
  }

  // lists: arrays of flat [ax ay az bx by bz ...]
  set(lists) {
    let floats = 0;
    for (const l of lists) floats += l.length - (l.length % 6);
    if (floats / 6 > this.capacity) {
      let c = this.capacity;
      while (c < floats / 6) c *= 2;
      this.grow(c);
    }
    let n = 0;
    for (const l of lists) {
      const usable = l.length - (l.length % 6);
      for (let i = 0; i < usable; i++) {
        const v = Number(l[i]);
        this.positions[n++] = Number.isFinite(v) ? v : 0;
      }
    }
    const attr = this.object.geometry.getAttribute('position');
    attr.clearUpdateRanges();
    attr.addUpdateRange(0, n);
    attr.needsUpdate = true;
    this.object.geometry.setDrawRange(0, n / 3);
  }
}

// [x, y, z] from untrusted JSON, or null.
export function vec3(a) {
  if (!Array.isArray(a) || a.length < 3) return null;
  for (let i = 0; i < 3; i++) if (typeof a[i] !== 'number' || !Number.isFinite(a[i])) return null;
  return new THREE.Vector3(a[0], a[1], a[2]);
}

function circle(segments = 48) {
  const pts = [];
  for (let i = 0; i < segments; i++) {
    const a = (i / segments) * Math.PI * 2;
    pts.push(Math.cos(a), Math.sin(a), 0);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
  return g;
}

// Grows on demand and hides the surplus: the count of cones or waypoints can change per state.
class Pool {
  constructor(parent, make) {
    this.parent = parent;
    this.make = make;
    this.items = [];
  }
  take(n) {
    while (this.items.length < n) {
      const o = this.make();
      this.parent.add(o.root);
      this.items.push(o);
    }
    for (let i = 0; i < this.items.length; i++) this.items[i].root.visible = i < n;
    return this.items;
  }
}

const Y = new THREE.Vector3(0, 1, 0);

export class ConePool {
  constructor(parent) {
    // Apex at the origin, base disc of radius 1 at y = 1: scaled per cone to (ε_c, length, ε_c).
    this.geometry = new THREE.ConeGeometry(1, 1, 32, 1, true).rotateX(Math.PI).translate(0, 0.5, 0);
    this.material = new THREE.MeshBasicMaterial({ color: 0xffd84a, transparent: true, opacity: 0.18,
                                                  side: THREE.DoubleSide, depthWrite: false });
    this.rimGeometry = circle().rotateX(Math.PI / 2).translate(0, 1, 0);
    this.rimMaterial = new THREE.LineBasicMaterial({ color: 0xffd84a, transparent: true, opacity: 0.9,
                                                     depthTest: false });
    this.pool = new Pool(parent, () => {
      const root = new THREE.Group();
      root.matrixAutoUpdate = false;
      const cone = new THREE.Mesh(this.geometry, this.material);
      cone.renderOrder = ON_TOP - 1;
      const rim = new THREE.LineLoop(this.rimGeometry, this.rimMaterial);
      rim.renderOrder = ON_TOP;
      root.add(cone, rim);
      return { root };
    });
    this.q = new THREE.Quaternion();
    this.s = new THREE.Vector3();
  }

  set(cones) {
    const valid = [];
    for (const c of cones) {
      const apex = vec3(c?.apex), target = vec3(c?.target), r = Number(c?.radius);
      if (!apex || !target || !(r >= 0)) continue;
      const dir = target.clone().sub(apex);
      const len = dir.length();
      if (len < 1e-9) continue;
      valid.push({ apex, dir: dir.divideScalar(len), len, r });
    }
    const items = this.pool.take(valid.length);
    valid.forEach((c, i) => {
      this.q.setFromUnitVectors(Y, c.dir);
      this.s.set(Math.max(c.r, 1e-4), c.len, Math.max(c.r, 1e-4));
      items[i].root.matrix.compose(c.apex, this.q, this.s);
      items[i].root.matrixWorldNeedsUpdate = true;
    });
  }
}

export class WaypointPool {
  constructor(parent, markerRadius) {
    this.sphere = new THREE.SphereGeometry(1, 16, 12);
    this.ring = circle();
    this.armed = new THREE.MeshBasicMaterial({ color: 0x38d9ff, depthTest: false, transparent: true });
    this.idle = new THREE.MeshBasicMaterial({ color: 0x8f96a3, depthTest: false, transparent: true });
    this.ringArmed = new THREE.LineBasicMaterial({ color: 0x38d9ff, depthTest: false, transparent: true });
    this.ringIdle = new THREE.LineBasicMaterial({ color: 0x8f96a3, depthTest: false, transparent: true });
    this.markerRadius = markerRadius;
    // Each actor's targets joined in their order: the way a guide's plan (or an operator's
    // targets) leads.
    this.path = new SegmentPool(parent, 0x38d9ff);
    this.pool = new Pool(parent, () => {
      const root = new THREE.Group();
      const dot = new THREE.Mesh(this.sphere, this.armed);
      const ring = new THREE.LineLoop(this.ring, this.ringArmed);
      dot.renderOrder = ring.renderOrder = ON_TOP;
      root.add(dot, ring);
      return { root, dot, ring };
    });
  }

  set(waypoints) {
    const valid = [];
    const last = new Map();  // actor -> its previous target's position
    const segments = [];
    for (const w of waypoints) {
      const p = vec3(w?.position);
      if (!p) continue;
      valid.push({ p, tol: Number(w.tolerance), armed: w.armed !== false });
      const actor = String(w?.actor ?? '');
      const before = last.get(actor);
      if (before) segments.push(before.x, before.y, before.z, p.x, p.y, p.z);
      last.set(actor, p);
    }
    this.path.set([segments]);
    const items = this.pool.take(valid.length);
    valid.forEach((w, i) => {
      const it = items[i];
      it.root.position.copy(w.p);
      it.dot.scale.setScalar(this.markerRadius);
      it.dot.material = w.armed ? this.armed : this.idle;
      it.ring.material = w.armed ? this.ringArmed : this.ringIdle;
      // The tolerance as a ring on the horizontal plane: waypoints are mostly reached in x, y.
      const tol = w.tol > 0 ? w.tol : this.markerRadius * 2.5;
      it.ring.scale.setScalar(tol);
    });
  }
}
