// The page's one WebSocket to dmu-viewer. It reconnects by itself (the server resends hello,
// scene, status and recent events on every connect, so nothing needs replaying from here).

const FIRST_RETRY_MS = 1000;
const MAX_RETRY_MS = 8000;

export class Connection {
  constructor({ onMessage, onOpen, onClose }) {
    this.onMessage = onMessage;
    this.onOpen = onOpen;
    this.onClose = onClose;
    this.ws = null;
    this.connected = false;
    this.retryMs = FIRST_RETRY_MS;
    this.nextId = 1;
    this.controlsSent = 0;
    this.connect();
  }

  url() {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    return `${scheme}//${location.host}/ws`;
  }

  connect() {
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (e) {
      console.error('dmu-viewer: cannot open the WebSocket', e);
      this.scheduleRetry();
      return;
    }
    this.ws = ws;
    ws.onopen = () => {
      this.connected = true;
      this.retryMs = FIRST_RETRY_MS;
      this.safe(() => this.onOpen?.());
    };
    ws.onmessage = (e) => {
      if (typeof e.data !== 'string') return;   // the protocol only has text frames
      let msg;
      try {
        msg = JSON.parse(e.data);
      } catch (err) {
        console.warn('dmu-viewer: ignored a frame that is not JSON', err);
        return;
      }
      if (msg === null || typeof msg !== 'object' || Array.isArray(msg)) return;
      this.safe(() => this.onMessage(msg));
    };
    // onerror is always followed by onclose, which is where the retry lives.
    ws.onerror = () => {};
    ws.onclose = () => {
      if (this.ws !== ws) return;
      const was = this.connected;
      this.connected = false;
      this.ws = null;
      if (was) this.safe(() => this.onClose?.());
      this.scheduleRetry();
    };
  }

  scheduleRetry() {
    const wait = this.retryMs;
    // Backs off while the server stays away, so a page left open does not hammer it.
    this.retryMs = Math.min(MAX_RETRY_MS, Math.round(this.retryMs * 1.5));
    setTimeout(() => this.connect(), wait);
  }

  safe(fn) {
    try {
      fn();
    } catch (e) {
      console.error('dmu-viewer: message handler failed', e);
    }
  }

  // Raw send, for the console and the tests; false when the socket is not open.
  send(obj) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(typeof obj === 'string' ? obj : JSON.stringify(obj));
    return true;
  }

  // A control command with the next id; returns the id, or null when not connected.
  control(command, fields = {}) {
    const id = this.nextId++;
    if (!this.send({ type: 'control', id, command, ...fields })) return null;
    this.controlsSent++;
    return id;
  }
}
