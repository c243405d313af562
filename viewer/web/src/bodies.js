// Many bodies drawn as one mesh: one draw call per batch however many bodies, per-body colour in
// a vertex colour attribute, moving bodies transformed on the CPU (a few thousand vertices).
// Software WebGL (SwiftShader: the tests, machines without a GPU) is what this is tuned for:
// there every draw call and every shaded pixel shows in the frame rate.
import * as THREE from 'three';

export class BodyBatch {
  // shade: optional (normal: Vector3, out: Color) => out, the scene's lighting for a face; given,
  // the batch bakes it into flat per-face colours for an unlit material (static bodies only).
  constructor(parent, { dynamic, material, highlight, edgeColor = null, shade = null }) {
    this.parent = parent;
    this.dynamic = dynamic;
    this.material = material;
    this.highlight = new THREE.Color(highlight);
    this.edgeColor = edgeColor;
    this.shade = dynamic ? null : shade;
    this.mesh = null;
    this.edges = null;
    this.light = null;         // baked: the per-vertex light factor (r g b)
    this.ranges = new Map();   // body index → { v0, vn, base: Color, lit: bool }
  }

  // items: [{ index, positions: Float32Array, indices: Uint32Array, color: Color, pose }]
  build(items) {
    this.dispose();
    const baked = this.shade !== null;
    let nv = 0, ni = 0;
    for (const it of items) {
      nv += baked ? it.indices.length : it.positions.length / 3;
      ni += baked ? 0 : it.indices.length;
    }
    const positions = new Float32Array(nv * 3);
    const colors = new Float32Array(nv * 3);
    const indices = baked ? null : new Uint32Array(ni);
    this.local = this.dynamic ? new Float32Array(nv * 3) : null;
    this.light = baked ? new Float32Array(nv * 3) : null;
    this.ranges.clear();
    let v = 0, k = 0;
    const edgeParts = [];
    const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
    const lit = new THREE.Color();
    for (const it of items) {
      let vn;
      if (baked) {
        const world = it.positions.slice();
        if (it.pose) transform(it.pose, world, 0, world, 0, world.length / 3);
        vn = it.indices.length;
        for (let t = 0; t < vn; t += 3) {
          a.fromArray(world, it.indices[t] * 3);
          b.fromArray(world, it.indices[t + 1] * 3);
          c.fromArray(world, it.indices[t + 2] * 3);
          a.toArray(positions, (v + t) * 3);
          b.toArray(positions, (v + t + 1) * 3);
          c.toArray(positions, (v + t + 2) * 3);
          // The winding's normal: the material culls back faces, so a face that shows is one
          // whose counter-clockwise side faces the camera (the core's meshes are outward).
          const n = b.sub(a).cross(c.sub(a));
          if (n.lengthSq() < 1e-30) n.set(0, 0, 1); else n.normalize();
          this.shade(n, lit);
          for (let j = 0; j < 3; j++) {
            lit.toArray(this.light, (v + t + j) * 3);
            lit.clone().multiply(it.color).toArray(colors, (v + t + j) * 3);
          }
        }
      } else {
        vn = it.positions.length / 3;
        positions.set(it.positions, v * 3);
        this.local?.set(it.positions, v * 3);
        for (let i = 0; i < it.indices.length; i++) indices[k + i] = it.indices[i] + v;
        for (let i = 0; i < vn; i++) it.color.toArray(colors, (v + i) * 3);
        if (it.pose) transform(it.pose, positions, v, positions, v, vn);
        k += it.indices.length;
      }
      this.ranges.set(it.index, { v0: v, vn, base: it.color.clone(), lit: false });
      if (!this.dynamic && this.edgeColor !== null) edgeParts.push(edgesOf(it, it.pose));
      v += vn;
    }

    const g = new THREE.BufferGeometry();
    const pos = new THREE.BufferAttribute(positions, 3);
    const col = new THREE.BufferAttribute(colors, 3);
    if (this.dynamic) pos.setUsage(THREE.DynamicDrawUsage);
    col.setUsage(THREE.DynamicDrawUsage);
    g.setAttribute('position', pos);
    g.setAttribute('color', col);
    if (indices) g.setIndex(new THREE.BufferAttribute(indices, 1));
    g.computeBoundingBox();
    g.computeBoundingSphere();
    this.mesh = new THREE.Mesh(g, this.material);
    // The bounds of moving bodies go stale with every state; culling them would be wrong.
    this.mesh.frustumCulled = !this.dynamic;
    this.parent.add(this.mesh);

    if (edgeParts.length) {
      const total = edgeParts.reduce((n, p) => n + p.length, 0);
      const all = new Float32Array(total);
      let o = 0;
      for (const p of edgeParts) { all.set(p, o); o += p.length; }
      const eg = new THREE.BufferGeometry();
      eg.setAttribute('position', new THREE.BufferAttribute(all, 3));
      this.edges = new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color: this.edgeColor }));
      this.parent.add(this.edges);
    }
  }

  get vertexCount() {
    return this.mesh ? this.mesh.geometry.getAttribute('position').count : 0;
  }

  // poses: per body index, 16 numbers column-major; invalid or missing ones keep the last.
  setPoses(poses, valid) {
    if (!this.dynamic || !this.mesh) return;
    const attr = this.mesh.geometry.getAttribute('position');
    let changed = false;
    for (const [index, r] of this.ranges) {
      const p = poses[index];
      if (!valid(p)) continue;
      transform(p, this.local, r.v0, attr.array, r.v0, r.vn);
      changed = true;
    }
    if (changed) attr.needsUpdate = true;
  }

  setHighlighted(set) {
    if (!this.mesh) return;
    const attr = this.mesh.geometry.getAttribute('color');
    let changed = false;
    for (const [index, r] of this.ranges) {
      const lit = set.has(index);
      if (lit === r.lit) continue;
      r.lit = lit;
      const c = lit ? r.base.clone().lerp(this.highlight, 0.75) : r.base;
      const out = attr.array, L = this.light;
      for (let i = (r.v0) * 3, end = (r.v0 + r.vn) * 3; i < end; i += 3) {
        out[i] = c.r * (L ? L[i] : 1);
        out[i + 1] = c.g * (L ? L[i + 1] : 1);
        out[i + 2] = c.b * (L ? L[i + 2] : 1);
      }
      changed = true;
    }
    if (changed) attr.needsUpdate = true;
  }

  expandBox(box) {
    if (!this.mesh) return;
    const a = this.mesh.geometry.getAttribute('position').array;
    const v = new THREE.Vector3();
    for (let i = 0; i < a.length; i += 3) box.expandByPoint(v.set(a[i], a[i + 1], a[i + 2]));
  }

  dispose() {
    for (const o of [this.mesh, this.edges]) {
      if (!o) continue;
      this.parent.remove(o);
      o.geometry.dispose();
      if (o === this.edges) o.material.dispose();
    }
    this.mesh = this.edges = null;
    this.ranges.clear();
  }
}

// dst[d0..d0+n) = pose · src[s0..s0+n), in vertices; pose column-major like Matrix4.fromArray
function transform(m, src, s0, dst, d0, n) {
  for (let i = 0; i < n; i++) {
    const si = (s0 + i) * 3, di = (d0 + i) * 3;
    const x = src[si], y = src[si + 1], z = src[si + 2];
    dst[di] = m[0] * x + m[4] * y + m[8] * z + m[12];
    dst[di + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
    dst[di + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
  }
}

function edgesOf(it, pose) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(it.positions, 3));
  g.setIndex(new THREE.BufferAttribute(it.indices, 1));
  const e = new THREE.EdgesGeometry(g, 25);
  const a = e.getAttribute('position').array.slice();
  e.dispose();
  g.dispose();
  if (pose) transform(pose, a, 0, a, 0, a.length / 3);
  return a;
}
