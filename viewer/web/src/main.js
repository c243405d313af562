// The dmu-viewer page: wires the socket to the 3D view, the master agent window and the plots,
// and exposes window.dmuViewer for the tests and the console (see viewer/PROTOCOL.md).
import 'uplot/dist/uPlot.min.css';
import './viewer.css';
import { Connection } from './connection.js';
import { Scene3D } from './scene3d.js';
import { Panel } from './panel.js';
import { Plots } from './plots.js';

const CLICK_SLOP_PX = 5;

// Without WebGL the master agent window still works; the view says why it is empty.
function makeView(container) {
  try {
    return new Scene3D(container);
  } catch (e) {
    console.error('dmu-viewer: no 3D view', e);
    const note = document.createElement('p');
    note.className = 'no-webgl';
    note.textContent = `No 3D view: WebGL is not available (${e.message}).`;
    container.append(note);
    const none = () => null;
    return { frames: 0, fps: 0, meshesLoaded: false, antialias: false, canvas: container,
             project: none, pick: none, setScene: none, setState: none, setSeeThrough: none,
             showClick: none };
  }
}
const view = makeView(document.getElementById('view'));
const plots = new Plots(document.getElementById('plots'));
const hooks = {
  connected: false, scene: null, state: null, status: null, lastAnswer: null,
  get frames() { return view.frames; },
  get fps() { return view.fps; },
  get meshesLoaded() { return view.meshesLoaded; },
  get controlsSent() { return conn.controlsSent; },
  get antialias() { return view.antialias; },
  // The canvas's background as #rrggbb: what a screenshot shows where nothing is drawn.
  get clearColor() { return view.clearColor ?? null; },
  project: (p) => view.project(p),
  send: (obj) => conn.send(obj),
  control: (command, fields) => conn.control(command, fields),
};
window.dmuViewer = hooks;

const panel = new Panel((command, fields) => conn.control(command, fields));

function isObj(v) {
  return v !== null && typeof v === 'object' && !Array.isArray(v);
}

function onScene(msg) {
  if (!Array.isArray(msg.bodies)) {
    console.warn('dmu-viewer: scene without bodies ignored');
    return;
  }
  hooks.scene = msg;
  view.setScene(msg);
  panel.setScene(msg);
  plots.setScene(msg);
}

const handlers = {
  hello: () => {
    // The server resends its recent events on every connect: start the list afresh.
    panel.clearEvents();
  },
  scene: onScene,
  state: (msg) => {
    // A state of another session than the scene shown would pose the wrong bodies.
    if (hooks.scene && msg.session_id !== undefined && msg.session_id !== hooks.scene.session_id) return;
    hooks.state = msg;
    view.setState(msg);
    if (isObj(msg.metrics)) plots.push(msg.tick, msg.metrics);
  },
  status: (msg) => {
    hooks.status = msg;
    panel.setStatus(msg);
  },
  event: (msg) => panel.addEvent(msg),
  answer: (msg) => {
    hooks.lastAnswer = msg;
    panel.showAnswer(msg);
  },
};

const conn = new Connection({
  onMessage: (msg) => {
    // Own keys only: a "type" of "constructor" or "__proto__" must not reach Object's methods.
    if (typeof msg.type === 'string' && Object.hasOwn(handlers, msg.type)) handlers[msg.type](msg);
  },
  onOpen: () => { hooks.connected = true; panel.setConnected(true); },
  onClose: () => { hooks.connected = false; panel.setConnected(false); },
});
panel.setConnected(false);

// The panel follows the states at 10 Hz: every DOM change is a repaint, which on software
// compositing costs about as much as a 3D frame, and nobody reads a tick counter at 60 Hz.
let shownState = null;
setInterval(() => {
  if (hooks.state === shownState) return;
  shownState = hooks.state;
  try {
    panel.setState(shownState);
  } catch (e) {
    console.error('dmu-viewer: panel update failed', e);
  }
}, 100);

// The socket sends the scene on connect; this only helps when the socket is slow to open.
fetch('/api/scene').then((r) => (r.ok ? r.json() : null)).then((s) => {
  if (s && isObj(s) && !hooks.scene) onScene(s);
}).catch(() => {});

// --- placing an intermediate target --------------------------------------------------------

const placeButton = document.getElementById('place-target');
let placing = false;
function setPlacing(on) {
  placing = on;
  placeButton.setAttribute('aria-pressed', String(on));
  placeButton.classList.toggle('active', on);
  document.getElementById('view').classList.toggle('placing', on);
}
placeButton.addEventListener('click', () => setPlacing(!placing));
document.addEventListener('keydown', (e) => { if (e.key === 'Escape') setPlacing(false); });

let down = null;
view.canvas.addEventListener('pointerdown', (e) => {
  down = e.button === 0 ? { x: e.clientX, y: e.clientY, id: e.pointerId } : null;
});
view.canvas.addEventListener('pointerup', (e) => {
  const d = down;
  down = null;
  if (!d || d.id !== e.pointerId) return;
  if (Math.hypot(e.clientX - d.x, e.clientY - d.y) >= CLICK_SLOP_PX) return;   // an orbit drag
  if (!placing && !e.shiftKey) return;
  placeAt(e.clientX, e.clientY, e.shiftKey);
});

function placeAt(clientX, clientY, keepPlacing) {
  const actor = hooks.scene?.main_actor;
  if (typeof actor !== 'string' || actor === '') {
    panel.showAnswer({ ok: false, text: 'no main actor to place a target for' });
    return;
  }
  const p = view.pick(clientX, clientY);
  if (!p) {
    panel.showAnswer({ ok: false, text: 'nothing under the pointer' });
    return;
  }
  view.showClick(p);
  panel.control('add_waypoint', { actor, position: [p.x, p.y] });
  if (!keepPlacing) setPlacing(false);
}

document.getElementById('see-through').addEventListener('change', (e) => view.setSeeThrough(e.target.checked));
