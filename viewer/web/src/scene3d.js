// The virtual site: the session's bodies posed from each state, with the agents' overlays.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { fetchMesh } from './meshes.js';
import { BodyBatch } from './bodies.js';
import { SegmentPool, ConePool, WaypointPool, vec3 } from './overlays.js';

const BACKGROUND = 0x202328;
const STATIC_COLOR = new THREE.Color(0xd6cfbf);
const SKIN_COLOR = 0xe2b08e;
const ACTOR_COLOR = 0xff8a1f;
const COLLIDING = 0xd01010;
// The lines of an agent whose kind names no colour (scene.agents[].display.lines).
const DEFAULT_LINE_COLOR = 0xff3030;
const SEE_THROUGH_OPACITY = 0.3;
const PARALLEL_FETCHES = 6;

// A manikin is recognisable by its actor's name only; the protocol has no "kind" of actor.
const HUMAN = /manikin|mannequin|human|person/i;

function validMatrix(p) {
  if (!Array.isArray(p) || p.length !== 16) return false;
  for (let i = 0; i < 16; i++) if (typeof p[i] !== 'number' || !Number.isFinite(p[i])) return false;
  return true;
}

// Multisampling on software WebGL (SwiftShader: headless tests, machines without a GPU) shades
// every sample and halves the frame rate; there the view goes without. ?antialias=1 or 0 forces.
function wantAntialias() {
  const forced = new URLSearchParams(location.search).get('antialias');
  if (forced === '0' || forced === '1') return forced === '1';
  try {
    const gl = document.createElement('canvas').getContext('webgl2');
    if (!gl) return true;
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return !/swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return true;
  }
}

export class Scene3D {
  constructor(container) {
    this.container = container;
    this.antialias = wantAntialias();
    this.renderer = new THREE.WebGLRenderer({ antialias: this.antialias, powerPreference: 'high-performance' });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(BACKGROUND);
    this.clearColor = `#${BACKGROUND.toString(16).padStart(6, '0')}`;
    this.canvas = this.renderer.domElement;
    container.prepend(this.canvas);

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 200);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(3, -4, 3);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.15;

    const hemi = new THREE.HemisphereLight(0xffffff, 0x50525a, 1.6);
    hemi.position.set(0, 0, 1);
    const sun = new THREE.DirectionalLight(0xffffff, 1.9);
    sun.position.set(3, -2, 6);
    const fill = new THREE.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-4, 5, 2);
    this.scene.add(hemi, sun, fill);

    this.bodyGroup = new THREE.Group();
    this.markGroup = new THREE.Group();
    this.overlayGroup = new THREE.Group();
    this.scene.add(this.bodyGroup, this.markGroup, this.overlayGroup);
    this.lines = new Map();        // colour -> SegmentPool, one per colour the agents draw in
    this.linePool(DEFAULT_LINE_COLOR);
    this.lineColors = new Map();   // agent id -> the colour its kind draws its lines in
    this.cones = new ConePool(this.overlayGroup);
    this.markerRadius = 0.02;
    this.waypoints = new WaypointPool(this.overlayGroup, this.markerRadius);

    // Static bodies get their lighting baked into vertex colours (an unlit material is the
    // cheapest per pixel, and they cover most of the view); moving ones are lit by the GPU,
    // Lambert rather than PBR: cheaper, and an engineering view gains nothing from highlights.
    this.staticMaterial = new THREE.MeshBasicMaterial({ vertexColors: true });
    this.actorMaterial = new THREE.MeshLambertMaterial({ vertexColors: true, flatShading: true });
    this.lights = { hemi, suns: [sun, fill] };
    this.statics = new BodyBatch(this.bodyGroup, { dynamic: false, material: this.staticMaterial,
                                                   highlight: COLLIDING, edgeColor: 0x5a554b,
                                                   shade: (n, out) => this.shade(n, out) });
    this.actors = new BodyBatch(this.bodyGroup, { dynamic: true, material: this.actorMaterial,
                                                  highlight: COLLIDING });
    this.colliding = new Set();
    this.seeThrough = false;
    this.meshesLoaded = false;
    this.generation = 0;
    this.abort = null;
    this.pendingState = null;
    this.lastState = null;
    this.grid = null;
    this.clickMarker = null;

    this.frames = 0;
    this.fps = 0;
    this.frameTimes = [];
    this.raycaster = new THREE.Raycaster();

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    this.renderer.setAnimationLoop(() => this.frame());
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // A new session: drop the old bodies and fetch the new meshes. Same session again (the
  // server resends the scene on every reconnect): keep what is there.
  setScene(scene) {
    this.setLineColors(scene);
    const key = JSON.stringify([scene.session_id, scene.bodies]);
    if (key === this.sceneKey) {
      this.setMarks(scene);
      return;
    }
    this.sceneKey = key;
    this.generation++;
    this.abort?.abort();
    this.abort = new AbortController();
    this.clearBodies();
    this.meshesLoaded = false;
    this.lastState = null;
    const bodies = Array.isArray(scene.bodies) ? scene.bodies : [];
    const human = new Set((Array.isArray(scene.actors) ? scene.actors : []).map((a) => a?.name)
      .filter((n) => HUMAN.test(String(n))));
    this.setMarks(scene);
    this.loadMeshes(bodies, human, this.generation, this.abort.signal);
  }

  clearBodies() {
    this.statics.dispose();
    this.actors.dispose();
    this.colliding.clear();
  }

  async loadMeshes(bodies, human, gen, signal) {
    const parsed = new Array(bodies.length).fill(null);
    let next = 0;
    const one = async () => {
      while (next < bodies.length) {
        const i = next++;
        const b = bodies[i] || {};
        for (let attempt = 0; ; attempt++) {
          try {
            if (typeof b.mesh !== 'string') throw new Error(`body ${i} has no mesh URL`);
            parsed[i] = await fetchMesh(b.mesh, b.vertex_count, b.triangle_count, signal);
            break;
          } catch (e) {
            if (gen !== this.generation || signal.aborted) return;
            if (attempt >= 2) {
              console.error(`dmu-viewer: mesh of body ${i} (${b.name}):`, e);
              break;
            }
            await new Promise((r) => setTimeout(r, 500 * (attempt + 1)));
          }
        }
      }
    };
    await Promise.all(Array.from({ length: PARALLEL_FETCHES }, one));
    if (gen !== this.generation) return;
    const poses = Array.isArray(this.lastState?.poses) ? this.lastState.poses : [];
    const statics = [], actors = [];
    parsed.forEach((m, i) => {
      if (!m) return;
      const b = bodies[i] || {};
      const pose = validMatrix(poses[i]) ? poses[i] : null;
      if (!b.actor) {
        // A slight shade per body, so that neighbouring boxes of the same grey stay apart.
        const color = STATIC_COLOR.clone().offsetHSL(0, 0, ((i * 37) % 11 - 5) * 0.012);
        statics.push({ index: i, ...m, color, pose });
      } else {
        actors.push({ index: i, ...m, color: new THREE.Color(human.has(b.actor) ? SKIN_COLOR : ACTOR_COLOR), pose });
      }
    });
    this.statics.build(statics);
    this.actors.build(actors);
    this.statics.setHighlighted(this.colliding);
    this.actors.setHighlighted(this.colliding);
    this.applySeeThrough();
    this.meshesLoaded = parsed.every((m) => m);
    this.frameAll();
  }

  // What MeshLambertMaterial computes for a face of normal n (three's Lambert: irradiance / π).
  shade(n, out) {
    const { hemi, suns } = this.lights;
    const w = 0.5 * n.dot(hemi.position.clone().normalize()) + 0.5;
    out.copy(hemi.groundColor).lerp(hemi.color, w).multiplyScalar(hemi.intensity);
    for (const s of suns) {
      const d = Math.max(0, n.dot(s.position.clone().sub(s.target.position).normalize()));
      out.r += s.color.r * s.intensity * d;
      out.g += s.color.g * s.intensity * d;
      out.b += s.color.b * s.intensity * d;
    }
    return out.multiplyScalar(1 / Math.PI);
  }

  setSeeThrough(on) {
    this.seeThrough = on;
    this.applySeeThrough();
  }

  applySeeThrough() {
    const mat = this.staticMaterial;
    mat.transparent = this.seeThrough;
    mat.opacity = this.seeThrough ? SEE_THROUGH_OPACITY : 1;
    mat.depthWrite = !this.seeThrough;
    mat.needsUpdate = true;
    if (this.statics.edges) this.statics.edges.visible = !this.seeThrough;
  }

  // Targets and the goal's tolerance: fixed for a scene.
  setMarks(scene) {
    for (const c of [...this.markGroup.children]) {
      this.markGroup.remove(c);
      if (c.geometry !== this.markDot) c.geometry?.dispose();
      if (c.material !== this.markRed) c.material?.dispose();
    }
    // Shared by every target mark, made once (a reconnect resends the scene).
    this.markDot ??= new THREE.SphereGeometry(1, 16, 12);
    this.markRed ??= new THREE.MeshBasicMaterial({ color: 0xff3b3b, depthTest: false, transparent: true });
    const dot = this.markDot;
    const red = this.markRed;
    this.targets = new Map();
    for (const t of Array.isArray(scene.targets) ? scene.targets : []) {
      const p = vec3(t?.position);
      if (!p) continue;
      const m = new THREE.Mesh(dot, red);
      m.position.copy(p);
      m.scale.setScalar(this.markerRadius);
      m.renderOrder = 10;
      m.name = `target:${t.name}`;
      this.markGroup.add(m);
      this.targets.set(String(t.name), p);
      if (Number(t.tolerance) > 0) this.markGroup.add(this.wireSphere(p, Number(t.tolerance), 0xff7a7a));
    }
    const goal = scene.goal;
    const gp = goal && this.targets.get(String(goal.target));
    if (gp && Number(goal.tolerance) > 0)
      this.markGroup.add(this.wireSphere(gp, Number(goal.tolerance), 0xff5050));
  }

  wireSphere(p, radius, color) {
    const s = new THREE.LineSegments(new THREE.WireframeGeometry(new THREE.SphereGeometry(radius, 16, 10)),
                                     new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.55,
                                                                   depthTest: false }));
    s.position.copy(p);
    s.renderOrder = 10;
    return s;
  }

  // What each agent's kind says its lines look like: "#rrggbb", or null for none.
  setLineColors(scene) {
    this.lineColors = new Map();
    for (const a of Array.isArray(scene.agents) ? scene.agents : []) {
      const c = a?.display?.lines;
      if (typeof a?.id !== 'string' || typeof c !== 'string' || !/^#[0-9a-f]{6}$/i.test(c)) continue;
      const color = parseInt(c.slice(1), 16);
      this.linePool(color);
      this.lineColors.set(a.id, color);
    }
  }

  // Made once per colour, in the order the colours first appear (the later drawn on top).
  linePool(color) {
    if (!this.lines.has(color)) this.lines.set(color, new SegmentPool(this.overlayGroup, color));
    return this.lines.get(color);
  }

  setState(state) {
    this.pendingState = state;   // applied once per frame: states may outrun the display
  }

  applyState(st) {
    this.lastState = st;
    if (Array.isArray(st.poses)) this.actors.setPoses(st.poses, validMatrix);
    const now = new Set(Array.isArray(st.colliding) ? st.colliding.filter(Number.isInteger) : []);
    this.statics.setHighlighted(now);
    this.actors.setHighlighted(now);
    this.colliding = now;

    const byColor = new Map();
    for (const l of Array.isArray(st.lines) ? st.lines : []) {
      if (!Array.isArray(l?.segments)) continue;
      const color = this.lineColors.get(l.agent) ?? DEFAULT_LINE_COLOR;
      if (!byColor.has(color)) byColor.set(color, []);
      byColor.get(color).push(l.segments);
    }
    for (const [color, pool] of this.lines) pool.set(byColor.get(color) || []);

    this.cones.set(Array.isArray(st.cones) ? st.cones : []);
    this.waypoints.set(Array.isArray(st.waypoints) ? st.waypoints : []);
  }

  // The camera looks at the whole scene once its meshes are in.
  frameAll() {
    const box = new THREE.Box3();
    if (this.statics.mesh) box.union(this.statics.mesh.geometry.boundingBox);
    this.actors.expandBox(box);
    for (const p of this.targets?.values() || []) box.expandByPoint(p);
    if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, 0), new THREE.Vector3(1, 1, 1));
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const radius = Math.max(sphere.radius, 0.1);
    this.markerRadius = THREE.MathUtils.clamp(radius * 0.012, 0.006, 0.05);
    this.waypoints.markerRadius = this.markerRadius;
    for (const c of this.markGroup.children)
      if (c.name.startsWith('target:')) c.scale.setScalar(this.markerRadius);

    const fov = THREE.MathUtils.degToRad(this.camera.fov);
    const dist = radius / Math.sin(Math.min(fov, fov * this.camera.aspect) / 2) * 1.05;
    const dir = new THREE.Vector3(0.9, -1.3, 0.8).normalize();
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).addScaledVector(dir, dist);
    this.camera.near = Math.max(dist / 500, 0.001);
    this.camera.far = dist * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.makeGrid(box);
  }

  makeGrid(box) {
    if (this.grid) {
      this.scene.remove(this.grid);
      this.grid.geometry.dispose();
      this.grid.material.dispose();
    }
    const extent = Math.max(box.max.x - box.min.x, box.max.y - box.min.y, 1);
    const step = 10 ** Math.floor(Math.log10(extent / 4)) || 0.1;
    const size = Math.ceil((extent * 2) / step) * step;
    const divisions = Math.round(size / step);
    const grid = new THREE.GridHelper(size, divisions, 0x6a707c, 0x3b4049);
    grid.rotateX(Math.PI / 2);
    const c = box.getCenter(new THREE.Vector3());
    // At the lowest point of the scene, just below it, so that it never fights a floor's top.
    grid.position.set(Math.round(c.x / step) * step, Math.round(c.y / step) * step,
                      Math.min(0, box.min.z) - 0.002);
    grid.material.transparent = true;
    grid.material.opacity = 0.6;
    this.grid = grid;
    this.scene.add(grid);
  }

  // The nearest hit on the static bodies or the plane z = 0, or null.
  pick(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1,
                                  -((clientY - rect.top) / rect.height) * 2 + 1);
    this.camera.updateMatrixWorld();
    this.raycaster.setFromCamera(ndc, this.camera);
    // Where one could stand: the nearest upward-facing surface (a floor, a table top), not a
    // wall the ray grazes first; or the plane z = 0, whichever is nearer.
    const hits = this.statics.mesh ? this.raycaster.intersectObject(this.statics.mesh, false) : [];
    const up = hits.find((h) => h.face && h.face.normal.z > 0.7);
    let best = up ? up.point.clone() : null;
    let bestDist = up ? up.distance : Infinity;
    const onPlane = this.raycaster.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 0, 1), 0),
                                                      new THREE.Vector3());
    if (onPlane) {
      const d = onPlane.distanceTo(this.raycaster.ray.origin);
      if (d < bestDist) { best = onPlane; bestDist = d; }
    }
    return best;
  }

  showClick(p) {
    if (!this.clickMarker) {
      const g = new THREE.Group();
      const mat = new THREE.MeshBasicMaterial({ color: 0x7dff9a, transparent: true, depthTest: false });
      const ring = new THREE.Mesh(new THREE.RingGeometry(0.8, 1, 40), mat);
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.3, 12, 8), mat);
      ring.renderOrder = dot.renderOrder = 11;
      g.add(ring, dot);
      g.userData.material = mat;
      this.clickMarker = g;
      this.scene.add(g);
    }
    this.clickMarker.position.copy(p);
    this.clickMarker.scale.setScalar(this.markerRadius * 2.5);
    this.clickMarker.visible = true;
    this.clickMarkerFrom = performance.now();
  }

  fadeClick(t) {
    const m = this.clickMarker;
    if (!m?.visible) return;
    const age = (t - this.clickMarkerFrom) / 1500;
    if (age >= 1) { m.visible = false; return; }
    m.userData.material.opacity = 1 - age;
    m.scale.setScalar(this.markerRadius * 2.5 * (1 + age));
  }

  // CSS pixels in the viewport, for the tests.
  project(p) {
    const v = vec3(p);
    if (!v) return null;
    this.camera.updateMatrixWorld();
    v.project(this.camera);
    const rect = this.canvas.getBoundingClientRect();
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  frame() {
    if (this.pendingState) {
      const st = this.pendingState;
      this.pendingState = null;
      try {
        this.applyState(st);
      } catch (e) {
        console.error('dmu-viewer: cannot show a state', e);
      }
    }
    this.fadeClick(performance.now());
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    this.frames++;
    const now = performance.now();
    this.frameTimes.push(now);
    while (this.frameTimes.length && this.frameTimes[0] < now - 1000) this.frameTimes.shift();
    this.fps = this.frameTimes.length;
  }
}
