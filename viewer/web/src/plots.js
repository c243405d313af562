// Live plots of the states' metrics against the tick. Data are kept in plain arrays and handed
// to uPlot at most every FLUSH_MS: redrawing four charts per state would cost more than the 3D.
import uPlot from 'uplot';

const KEEP = 3000;
const SLACK = 300;          // trim in chunks, not one splice per state
const FLUSH_MS = 100;
const DEG = 180 / Math.PI;
const HEAD_COLORS = ['#5ec8ff', '#c58bff', '#7ee08a', '#ffb35c', '#ff7eb6'];

const AXIS = {
  stroke: '#9aa1ac',
  grid: { stroke: '#30343b', width: 1 },
  ticks: { stroke: '#3a3f47', width: 1, size: 4 },
  font: '10px system-ui, sans-serif',
};

const finite = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);

function fmt(v, digits = 3) {
  return v === null || v === undefined ? '–' : Number(v).toPrecision(digits);
}

class Chart {
  constructor(parent, title, seriesOpts, { bands = [], yMin0 = false } = {}) {
    this.box = document.createElement('div');
    this.box.className = 'plot';
    this.head = document.createElement('div');
    this.head.className = 'plot-head';
    this.titleEl = document.createElement('span');
    this.titleEl.className = 'plot-title';
    this.titleEl.textContent = title;
    this.valueEl = document.createElement('span');
    this.valueEl.className = 'plot-value';
    this.head.append(this.titleEl, this.valueEl);
    this.area = document.createElement('div');
    this.area.className = 'plot-area';
    this.box.append(this.head, this.area);
    parent.append(this.box);
    this.make(seriesOpts, bands, yMin0);
    new ResizeObserver(() => this.fit()).observe(this.area);
  }

  make(seriesOpts, bands, yMin0) {
    this.u?.destroy();
    const opts = {
      width: Math.max(50, this.area.clientWidth),
      height: Math.max(50, this.area.clientHeight),
      legend: { show: false },
      cursor: { drag: { x: false, y: false }, points: { size: 5 } },
      scales: { x: { time: false }, y: yMin0 ? { range: (u, min, max) => [0, max > 0 ? max * 1.1 : 1] } : {} },
      axes: [{ ...AXIS, size: 22 }, { ...AXIS, size: 40 }],
      series: [{ label: 'tick' }, ...seriesOpts.map((s) => ({ points: { show: false }, spanGaps: false, ...s }))],
      bands,
    };
    const empty = [[], ...seriesOpts.map(() => [])];
    this.u = new uPlot(opts, empty, this.area);
  }

  fit() {
    const w = this.area.clientWidth, h = this.area.clientHeight;
    if (w > 0 && h > 0 && (w !== this.u.width || h !== this.u.height)) this.u.setSize({ width: w, height: h });
  }
}

export class Plots {
  constructor(parent) {
    this.parent = parent;
    this.collision = new Chart(parent, 'collision length (m)', [{ label: 'collision', stroke: '#ff4d4d', width: 1.5, fill: 'rgba(255,77,77,0.12)' }], { yMin0: true });
    this.distance = new Chart(parent, 'distance to target (m)', [{ label: 'distance', stroke: '#4ea1ff', width: 1.5 }], { yMin0: true });
    this.cone = new Chart(parent, 'ε_c cone radius (m)', [{ label: 'ε_c', stroke: '#ffd84a', width: 1.5 }], { yMin0: true });
    this.head = new Chart(parent, 'head angles (°)', []);
    this.headDofs = [];
    this.comfort = new Map();
    this.clear();
    this.dirty = false;
    setInterval(() => this.flush(), FLUSH_MS);
  }

  clear() {
    this.ticks = [];
    this.cols = { collision: [], distance: [], cone: [] };
    this.headCols = this.headDofs.map(() => ({ value: [], lower: [], upper: [] }));
    this.lastTick = null;
    this.dirty = true;
  }

  setScene(scene) {
    this.comfort = new Map();
    for (const c of Array.isArray(scene.comfort) ? scene.comfort : []) {
      if (typeof c?.dof !== 'string') continue;
      if (scene.main_actor && c.actor && c.actor !== scene.main_actor && this.comfort.has(c.dof)) continue;
      this.comfort.set(c.dof, { lower: finite(c.lower), upper: finite(c.upper) });
    }
    if (scene.session_id !== this.sessionId) {
      this.sessionId = scene.session_id;
      this.headDofs = [];
      this.clear();
      this.setHeadDofs([...this.comfort.keys()]);
    }
  }

  // A new set of head DOFs rebuilds the chart: uPlot's series are fixed at creation.
  setHeadDofs(dofs) {
    const old = new Map(this.headDofs.map((d, i) => [d, this.headCols[i]]));
    const n = this.ticks.length;
    this.headDofs = dofs;
    this.headCols = dofs.map((d) => old.get(d) || { value: new Array(n).fill(null), lower: new Array(n).fill(null), upper: new Array(n).fill(null) });
    const series = [], bands = [];
    dofs.forEach((d, i) => {
      const color = HEAD_COLORS[i % HEAD_COLORS.length];
      const base = 1 + 3 * i;
      series.push({ label: d, stroke: color, width: 1.5 },
                  { label: `${d} lower`, stroke: color + '66', width: 1, dash: [4, 4] },
                  { label: `${d} upper`, stroke: color + '66', width: 1, dash: [4, 4] });
      bands.push({ series: [base + 2, base + 1], fill: color + '22' });
    });
    this.head.make(series, bands, false);
    this.dirty = true;
  }

  push(tick, metrics) {
    if (!Number.isFinite(tick) || !metrics || typeof metrics !== 'object') return;
    if (this.lastTick !== null && tick < this.lastTick) this.clear();   // a reset
    const head = Array.isArray(metrics.head) ? metrics.head.filter((h) => typeof h?.dof === 'string') : [];
    const newDofs = head.map((h) => h.dof).filter((d) => !this.headDofs.includes(d));
    if (newDofs.length) this.setHeadDofs([...this.headDofs, ...newDofs]);

    // The same tick again (a state repeated while stopped): overwrite rather than append.
    const same = tick === this.lastTick;
    const put = (arr, v) => { if (same) arr[arr.length - 1] = v; else arr.push(v); };
    if (!same) this.ticks.push(tick);
    put(this.cols.collision, finite(metrics.collision_length));
    put(this.cols.distance, finite(metrics.distance));
    put(this.cols.cone, finite(metrics.cone_radius));
    const byDof = new Map(head.map((h) => [h.dof, h]));
    this.headDofs.forEach((d, i) => {
      const h = byDof.get(d), c = this.comfort.get(d), cols = this.headCols[i];
      const deg = (v) => (v === null ? null : v * DEG);
      put(cols.value, deg(finite(h?.value)));
      put(cols.lower, deg(finite(h?.lower) ?? c?.lower ?? null));
      put(cols.upper, deg(finite(h?.upper) ?? c?.upper ?? null));
    });
    this.lastTick = tick;
    if (this.ticks.length > KEEP + SLACK) this.trim(this.ticks.length - KEEP);
    this.dirty = true;
  }

  trim(k) {
    this.ticks.splice(0, k);
    for (const a of Object.values(this.cols)) a.splice(0, k);
    for (const c of this.headCols) for (const a of Object.values(c)) a.splice(0, k);
  }

  flush() {
    if (!this.dirty || document.hidden) return;
    this.dirty = false;
    try {
      const last = (a) => (a.length ? a[a.length - 1] : null);
      this.collision.u.setData([this.ticks, this.cols.collision]);
      this.collision.valueEl.textContent = fmt(last(this.cols.collision));
      this.distance.u.setData([this.ticks, this.cols.distance]);
      this.distance.valueEl.textContent = fmt(last(this.cols.distance));
      this.cone.u.setData([this.ticks, this.cols.cone]);
      this.cone.valueEl.textContent = fmt(last(this.cols.cone));
      const hd = [this.ticks];
      for (const c of this.headCols) hd.push(c.value, c.lower, c.upper);
      this.head.u.setData(hd);
      this.head.valueEl.textContent = this.headDofs
        .map((d, i) => `${d.replace(/^head_/, '')} ${fmt(last(this.headCols[i].value), 3)}`).join('  ');
    } catch (e) {
      console.error('dmu-viewer: plot update failed', e);
    }
  }
}
