// The master agent window: session, agents, deltas and events. Everything it changes goes out
// as a control through `send(command, fields)`, which returns the control's id or null.

const MAX_EVENTS = 200;
const DEG = 180 / Math.PI;

const $ = (sel) => document.querySelector(sel);

function text(el, value) {
  const s = String(value);
  if (el.textContent !== s) el.textContent = s;   // skips the layout work when nothing changed
}

function fmtSize(v) {
  return typeof v === 'number' && Number.isFinite(v) ? v.toPrecision(3) : '–';
}

function fmtInput(v, digits) {
  return String(Number(v.toFixed(digits)));
}

function str(v, fallback = '–') {
  return v === undefined || v === null || v === '' ? fallback : String(v);
}

export class Panel {
  constructor(send) {
    this.send = send;
    this.rows = new Map();
    this.held = new Map();        // rate control id → the agent row that waits for its answer
    this.answerTimer = 0;

    this.el = {
      connection: $('#connection'), scenario: $('#scenario'), mode: $('#mode'), phase: $('#phase'),
      tick: $('#tick'), result: $('#result'), answer: $('#answer'), agents: $('#agents tbody'),
      events: $('#events'), deltaPos: $('#delta-pos'), deltaOr: $('#delta-or'),
    };

    for (const cmd of ['start', 'stop', 'reset'])
      $(`#${cmd}`).addEventListener('click', () => this.control(cmd));
    $('#apply-deltas').addEventListener('click', () => this.applyDeltas());
    for (const input of [this.el.deltaPos, this.el.deltaOr]) {
      input.addEventListener('input', () => { input.dataset.dirty = '1'; });
      input.addEventListener('keydown', (e) => { if (e.key === 'Enter') this.applyDeltas(); });
    }
  }

  control(command, fields = {}, row = null) {
    const id = this.send(command, fields);
    if (id === null) {
      this.showAnswer({ ok: false, text: `not connected: ${command} not sent` });
      return null;
    }
    if (row) this.held.set(id, row);
    return id;
  }

  setConnected(on) {
    text(this.el.connection, on ? 'connected' : 'disconnected');
    this.el.connection.className = on ? 'connected' : 'disconnected';
    document.body.classList.toggle('offline', !on);
    if (!on) this.held.clear();   // answers to a closed socket never come
  }

  setScene(scene) {
    text(this.el.scenario, str(scene.scenario));
    text(this.el.mode, str(scene.mode, ''));
    this.setDeltas(scene.delta_pos, scene.delta_or);
    if (scene.session_id !== this.sessionId) {
      this.sessionId = scene.session_id;
      this.el.agents.replaceChildren();
      this.rows.clear();
    }
    // Until the first status: the agents the scenario declares, their liveness unknown.
    if (!this.haveStatus)
      for (const a of Array.isArray(scene.agents) ? scene.agents : []) this.updateAgent(a, false);
  }

  setStatus(st) {
    this.haveStatus = true;
    text(this.el.phase, str(st.phase).replaceAll('_', ' '));
    this.el.phase.dataset.phase = str(st.phase, '');
    this.setTick(st.tick);
    text(this.el.result, str(st.result, ''));
    this.setDeltas(st.delta_pos, st.delta_or);
    const agents = Array.isArray(st.agents) ? st.agents : [];
    const order = [];
    for (const a of agents) {
      const row = this.updateAgent(a, true);
      if (row && !order.includes(row)) order.push(row);
    }
    for (const [id, row] of this.rows) {
      if (order.includes(row)) continue;
      row.tr.remove();
      row.msgTr.remove();
      this.rows.delete(id);
    }
    this.arrange(order);
  }

  // The server's order, touching the DOM only when it changed.
  arrange(order) {
    const want = order.flatMap((r) => [r.tr, r.msgTr]);
    const have = this.el.agents.children;
    if (want.length === have.length && want.every((tr, i) => have[i] === tr)) return;
    this.el.agents.append(...want);
  }

  setState(st) {
    this.setTick(st.tick);
    this.setDeltas(st.delta_pos, st.delta_or);
  }

  setTick(tick) {
    if (Number.isFinite(tick)) text(this.el.tick, tick);
  }

  // Not while the user is typing a value of their own.
  setDeltas(pos, or) {
    const p = this.el.deltaPos, o = this.el.deltaOr;
    const put = (input, v) => {
      if (document.activeElement === input || input.dataset.dirty) return;
      if (input.value !== v) input.value = v;   // an unchanged write still costs a repaint
    };
    if (Number.isFinite(pos)) put(p, fmtInput(pos, 6));
    if (Number.isFinite(or)) put(o, fmtInput(or * DEG, 3));
  }

  applyDeltas() {
    const pos = Number(this.el.deltaPos.value);
    const orDeg = Number(this.el.deltaOr.value);
    if (!(pos > 0) || !(orDeg > 0) || this.el.deltaPos.value === '' || this.el.deltaOr.value === '') {
      this.showAnswer({ ok: false, text: 'Δpos and Δor must be positive numbers' });
      return;
    }
    delete this.el.deltaPos.dataset.dirty;
    delete this.el.deltaOr.dataset.dirty;
    this.control('deltas', { delta_pos: pos, delta_or: orDeg / DEG });
  }

  makeRow(id) {
    const tr = document.createElement('tr');
    tr.dataset.agent = id;
    const cell = (cls) => {
      const td = document.createElement('td');
      td.className = cls;
      tr.append(td);
      return td;
    };
    const row = { id, tr, paused: false };
    row.idCell = cell('id');
    text(row.idCell, id);
    row.kind = cell('kind');
    row.actor = cell('actor');
    row.host = cell('host');
    const rateTd = cell('rate-cell');
    row.rate = document.createElement('input');
    Object.assign(row.rate, { type: 'number', min: '1', step: '1', className: 'rate' });
    row.rate.setAttribute('aria-label', `rate of ${id}`);
    rateTd.append(row.rate);
    const pauseTd = cell('pause-cell');
    row.pause = document.createElement('button');
    row.pause.type = 'button';
    row.pause.className = 'pause';
    pauseTd.append(row.pause);
    row.size = cell('size');
    row.contributions = cell('contributions');
    row.alive = cell('alive');
    // The message gets a line of its own under the row: the panel has no width left for it.
    row.msgTr = document.createElement('tr');
    row.msgTr.className = 'agent-message';
    row.msgTr.dataset.for = id;
    row.msgTr.hidden = true;
    row.message = document.createElement('td');
    row.message.className = 'message';
    row.message.colSpan = tr.cells.length;
    row.msgTr.append(row.message);

    row.pause.addEventListener('click', () => this.control(row.paused ? 'work' : 'pause', { agent: id }));
    const commit = () => {
      const v = Number(row.rate.value);
      if (row.rate.value === '' || !Number.isFinite(v) || v < 1) {
        row.rate.classList.add('invalid');
        return;
      }
      row.rate.classList.remove('invalid');
      // Enter then blur would send the same value twice.
      if (v === row.committed) return;
      row.committed = v;
      delete row.rate.dataset.dirty;
      row.holdUntil = performance.now() + 2000;
      this.control('rate', { agent: id, rate: v }, row);
    };
    row.rate.addEventListener('input', () => { row.rate.dataset.dirty = '1'; });
    row.rate.addEventListener('change', commit);
    row.rate.addEventListener('keydown', (e) => { if (e.key === 'Enter') commit(); });
    row.rate.addEventListener('blur', () => { delete row.rate.dataset.dirty; });
    this.setPaused(row, false);
    return row;
  }

  setPaused(row, paused) {
    row.paused = paused;
    text(row.pause, paused ? 'Work' : 'Pause');
    row.pause.title = paused ? 'let the agent work again' : 'pause the agent';
    row.tr.classList.toggle('paused', paused);
  }

  updateAgent(a, fromStatus) {
    if (!a || typeof a.id !== 'string' || a.id === '') return null;
    let row = this.rows.get(a.id);
    if (!row) {
      row = this.makeRow(a.id);
      this.rows.set(a.id, row);
      this.el.agents.append(row.tr, row.msgTr);
    }
    text(row.kind, str(a.kind));
    text(row.actor, str(a.actor));
    text(row.host, str(a.host));
    if (typeof a.paused === 'boolean') this.setPaused(row, a.paused);
    const rateFree = document.activeElement !== row.rate && !row.rate.dataset.dirty &&
                     !(row.holdUntil > performance.now());
    if (Number.isFinite(a.rate) && rateFree) {
      const v = String(a.rate);
      if (row.rate.value !== v) row.rate.value = v;
      row.committed = a.rate;
    }
    if (fromStatus) {
      text(row.size, fmtSize(a.last_size));
      text(row.contributions, Number.isFinite(a.contributions) ? a.contributions : '–');
      const alive = a.alive !== false;
      text(row.alive, alive ? 'yes' : 'no');
      row.tr.classList.toggle('lost', !alive);
      const late = Number.isFinite(a.late) && a.late > 0 ? `late ${a.late}` : '';
      const msg = [str(a.message, ''), late].filter(Boolean).join(' · ');
      text(row.message, msg);
      row.message.title = msg;
      row.msgTr.hidden = msg === '';
      row.msgTr.classList.toggle('lost', !alive);
      row.idCell.title = Number.isFinite(a.last_tick) ? `last tick ${a.last_tick}` : '';
    } else {
      text(row.size, '–');
      text(row.contributions, '–');
      text(row.alive, '–');
    }
    return row;
  }

  addEvent(ev) {
    const li = document.createElement('li');
    const kind = str(ev.kind, 'event');
    li.dataset.kind = kind;
    const part = (cls, v) => {
      const s = document.createElement('span');
      s.className = cls;
      s.textContent = v;
      li.append(s);
    };
    part('kind', kind);
    part('tick', Number.isFinite(ev.tick) ? `#${ev.tick}` : '');
    part('agent', str(ev.agent, ''));
    part('text', str(ev.text, ''));
    const list = this.el.events;
    list.prepend(li);
    while (list.children.length > MAX_EVENTS) list.lastElementChild.remove();
  }

  clearEvents() {
    this.el.events.replaceChildren();
  }

  // Also called for the page's own refusals (not connected, bad input): those carry no id.
  showAnswer(ans) {
    const ok = ans.ok === true;
    const el = this.el.answer;
    el.textContent = `${ok ? 'ok' : 'refused'}${ans.text ? `: ${ans.text}` : ''}`;
    el.className = `show ${ok ? 'ok' : 'refused'}`;
    clearTimeout(this.answerTimer);
    this.answerTimer = setTimeout(() => { el.className = ok ? 'ok' : 'refused'; }, ok ? 2500 : 6000);
    const row = this.held.get(ans.id);
    if (row) {
      this.held.delete(ans.id);
      row.holdUntil = 0;
      if (!ok) row.committed = undefined;   // the next status shows the server's rate again
    }
  }
}
