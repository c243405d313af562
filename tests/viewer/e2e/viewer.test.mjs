// The viewer's page in Debian's chromium (headless, software WebGL) against real processes:
// dmu-blackboard (held for a start, realtime), its agents, dmu-viewer. What the page shows is
// checked in its pixels; what it changes is checked on the blackboard (dmu-ctl, results).
import { test, before, after, afterEach } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { launchBrowser, startSession, agentTable, trajectory, events, PNG, scenarios } from './support.mjs';

// Realtime at 20 ticks a second: slow enough for a browser to act between ticks on a loaded
// CI machine, and the trap scenario still ends in seconds.
const realtime = (period = 0.05) => ['--mode', 'realtime', '--tick-period', String(period)];
const REALTIME = realtime();
const SCREENSHOTS = process.env.DMU_SCREENSHOT_DIR;  // set: the docs' screenshots go there

let browser;
// Each test's pages are closed after it: a page left open keeps drawing in software WebGL at
// its full frame rate and takes the CPU from the tests after it (the last test's screenshots
// took longer than its ticks with four such pages behind it).
const openPages = [];
before(async () => { browser = await launchBrowser(); });
afterEach(async () => { for (const page of openPages.splice(0)) await page.close(); });
after(async () => { await browser?.close(); });

async function openPage(session) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  openPages.push(page);
  const problems = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  await page.goto(session.url);
  await page.waitForFunction(() => window.dmuViewer?.connected && window.dmuViewer.meshesLoaded &&
                                   window.dmuViewer.frames > 5, null, { timeout: 30000 });
  // Every agent joined, the session held for its start: controls apply at once.
  await page.waitForFunction(() => window.dmuViewer.status?.phase === 'waiting_for_start', null,
                             { timeout: 30000 });
  page.problems = problems;
  return page;
}

const viewer = (page, expr) => page.evaluate(expr);
const waitFor = (page, fn, arg, timeout = 20000) => page.waitForFunction(fn, arg, { timeout });

// Waits for the answer to the next control the page sends, after `act`.
async function answered(page, act) {
  const before = await viewer(page, () => window.dmuViewer.controlsSent);
  await act();
  // Controls are numbered from 1 as they are sent: the next one's answer has a larger id.
  await waitFor(page, (n) => window.dmuViewer.lastAnswer?.id > n, before);
  const answer = await viewer(page, () => window.dmuViewer.lastAnswer);
  assert.equal(answer.ok, true, `the blackboard refused: ${JSON.stringify(answer)}`);
  return answer;
}

function pixels(png) {
  return { at: (x, y) => { const i = (png.width * Math.round(y) + Math.round(x)) << 2;
                           return [png.data[i], png.data[i + 1], png.data[i + 2]]; } };
}

test('the page loads and draws the scene, then the manikin finds its posture', async () => {
  const session = await startSession('viewer-draws', { blackboardArgs: REALTIME });
  try {
    const page = await openPage(session);
    const scene = await viewer(page, () => window.dmuViewer.scene);
    assert.equal(scene.scenario, 'trap-visibility');
    const shot = PNG.sync.read(await page.screenshot());
    const px = pixels(shot);
    const clear = await viewer(page, () => window.dmuViewer.clearColor);
    const background = [1, 3, 5].map((i) => parseInt(clear.slice(i, i + 2), 16));
    const isBackground = (c) => c.every((v, i) => Math.abs(v - background[i]) <= 3);
    // Where a floor panel and the side wall are, mesh pixels; the canvas is not empty.
    for (const point of [[-0.875, 0.5, 0.0], [1.175, 0.5, 0.0], [-1.8, 0.5, 1.0]]) {
      const p = await page.evaluate((q) => window.dmuViewer.project(q), point);
      const c = px.at(p.x, p.y);
      assert.ok(!isBackground(c), `no mesh drawn at ${point} (${p.x}, ${p.y}): ${c}`);
    }
    const canvas = await page.$eval('#view canvas', (c) => { const r = c.getBoundingClientRect();
                                                            return { x: r.x, y: r.y, w: r.width, h: r.height }; });
    let drawn = 0, all = 0;
    for (let y = canvas.y + 2; y < canvas.y + canvas.h - 2; y += 7)
      for (let x = canvas.x + 2; x < canvas.x + canvas.w - 2; x += 7, ++all) drawn += !isBackground(px.at(x, y));
    assert.ok(drawn > 0.2 * all, `only ${drawn} of ${all} sampled pixels show the scene`);
    if (SCREENSHOTS) fs.writeFileSync(path.join(SCREENSHOTS, 'viewer-trap-start.png'), PNG.sync.write(shot));

    // Posed from the state (the manikin's bodies away from the origin), the visibility
    // agent's cone from the eye to the element under the floor.
    const held = await viewer(page, () => window.dmuViewer.state);
    assert.equal(held.tick, 0);
    const manikin = scene.bodies.findIndex((b) => b.actor === 'manikin');
    assert.ok(manikin >= 0);
    assert.ok(Math.hypot(held.poses[manikin][12] + 1.2, held.poses[manikin][13] + 0.9) < 0.5,
              `the manikin is not at its start: ${held.poses[manikin]}`);
    assert.equal(held.cones.length, 1);
    assert.ok(held.cones[0].radius >= 0.02 && held.cones[0].apex[2] > 1.0, JSON.stringify(held.cones));
    await answered(page, () => page.click('#start'));
    await waitFor(page, () => window.dmuViewer.state?.tick > 20);
    if (SCREENSHOTS) fs.writeFileSync(path.join(SCREENSHOTS, 'viewer-trap-running.png'), await page.screenshot());
    // The view goes on drawing: more frames come (waited for, not counted over a fixed second
    // that a loaded machine may fill with fewer than five software-rendered frames).
    const frames = await viewer(page, () => window.dmuViewer.frames);
    await waitFor(page, (n) => window.dmuViewer.frames > n + 5, frames)
      .catch(() => assert.fail('the view stopped drawing'));
    const code = await session.blackboardExit;  // the session runs to its verdict
    assert.equal(code, 0, 'the trap scenario should succeed');
    await waitFor(page, () => window.dmuViewer.state?.running === false ||
                              document.querySelector('#connection')?.textContent === 'disconnected');
    if (SCREENSHOTS) fs.writeFileSync(path.join(SCREENSHOTS, 'viewer-trap-end.png'), await page.screenshot());
    assert.deepEqual(page.problems, []);
  } finally {
    await session.stop();
  }
});

test('Pause stops that agent\'s contributions on the blackboard, Work resumes them', async () => {
  const session = await startSession('viewer-pause', { blackboardArgs: realtime(0.1) });
  try {
    const page = await openPage(session);
    await waitFor(page, () => document.querySelector('tr[data-agent="cone"] .alive')?.textContent === 'yes');
    const pause = page.locator('tr[data-agent="cone"] button.pause');
    assert.equal(await pause.textContent(), 'Pause');
    const paused = await answered(page, () => pause.click());
    await waitFor(page, () => document.querySelector('tr[data-agent="cone"] button.pause')?.textContent === 'Work');
    assert.equal(agentTable(session.ctl('list')).cone.state, 'Pause');
    await answered(page, () => page.click('#start'));
    await waitFor(page, () => window.dmuViewer.state?.tick > 15);
    let table = agentTable(session.ctl('list'));
    assert.equal(table.cone.contributions, 0, table.cone.line);
    assert.ok(table.attraction.contributions > 5, table.attraction.line);
    const worked = await answered(page, () => pause.click());
    await waitFor(page, (t) => window.dmuViewer.state?.tick > t + 10, worked.tick);
    table = agentTable(session.ctl('list'));
    assert.ok(table.cone.contributions > 0, table.cone.line);
    await session.end();
    // The blackboard's record: no contribution of the paused agent between the two answers.
    for (const row of trajectory(session.results)) {
      const tick = row.tick - 1;  // row k holds the contributions of tick k - 1
      if (tick >= paused.tick && tick < worked.tick)
        assert.ok(!row.contributors.has('cone'), `cone contributed at tick ${tick} while paused`);
    }
    assert.ok(trajectory(session.results).some((r) => r.tick - 1 > worked.tick && r.contributors.has('cone')));
  } finally {
    await session.stop();
  }
});

test('editing a rate changes the schedule', async () => {
  const session = await startSession('viewer-rate', { blackboardArgs: REALTIME });
  try {
    const page = await openPage(session);
    const rate = page.locator('tr[data-agent="attraction"] input.rate');
    const answer = await answered(page, async () => { await rate.fill('3'); await rate.press('Enter'); });
    assert.equal(answer.ok, true);
    assert.equal(agentTable(session.ctl('list')).attraction.rate, 3);
    await answered(page, () => page.click('#start'));
    await waitFor(page, () => window.dmuViewer.state?.tick > 40);
    await session.end();
    const rows = trajectory(session.results).filter((r) => r.contributors.has('attraction'));
    assert.ok(rows.length >= 5, `attraction contributed at ${rows.length} ticks only`);
    for (const r of rows) assert.equal((r.tick - 1) % 3, 0, `attraction contributed at tick ${r.tick - 1}`);
    // The others keep their rate 1.
    assert.ok(trajectory(session.results).some((r) => (r.tick - 1) % 3 !== 0 && r.contributors.size > 0));
  } finally {
    await session.stop();
  }
});

test('a click places an intermediate target that the blackboard then uses', async () => {
  const session = await startSession('viewer-click', { blackboardArgs: REALTIME });
  try {
    const page = await openPage(session);
    // On the floor, 0.5 m ahead of the manikin's start (-1.2, -0.9): off its way to the trap.
    const spot = [-1.2, -0.4, 0.0];
    const p = await page.evaluate((q) => window.dmuViewer.project(q), spot);
    await page.click('#place-target');
    const answer = await answered(page, () => page.mouse.click(p.x, p.y));
    assert.equal(answer.ok, true);
    const listed = session.ctl('targets');
    const m = listed.match(/manikin\s+(-?[\d.]+)\s+(-?[\d.]+)/);
    assert.ok(m, `no intermediate target on the blackboard:\n${listed}`);
    assert.ok(Math.abs(Number(m[1]) - spot[0]) < 0.03 && Math.abs(Number(m[2]) - spot[1]) < 0.03,
              `placed at ${m[1]}, ${m[2]} instead of ${spot}`);
    await waitFor(page, () => window.dmuViewer.state?.waypoints?.length === 1);
    await answered(page, () => page.click('#start'));
    assert.equal(await session.blackboardExit, 0);
    const reached = events(session.results).filter((e) => e.kind === 'waypoint-reached');
    assert.equal(reached.length, 1, 'the manikin did not go to the intermediate target first');
    const rows = trajectory(session.results);
    const x = rows[0].head.indexOf('manikin.x'), y = rows[0].head.indexOf('manikin.y');
    const row = rows.find((r) => r.tick === reached[0].tick);
    assert.ok(Math.hypot(Number(row.fields[x]) - spot[0], Number(row.fields[y]) - spot[1]) < 0.06);
  } finally {
    await session.stop();
  }
});

test('the intersection lines the agents find are drawn and the colliding bodies named', async () => {
  // A box that starts inside an obstacle's corner: repulsion pushes it out.
  const session = await startSession('viewer-lines', {
    scenario: path.join(process.env.DMU_TEST_SCENARIOS, 'box-in-obstacle.yaml'),
    // Half a second a tick: the box is in the obstacle for 100 ticks, and a screenshot on a
    // loaded machine can take longer than a shorter tick.
    blackboardArgs: realtime(0.5),
  });
  try {
    const page = await openPage(session);
    await answered(page, () => page.click('#start'));
    const hasLine = () => (window.dmuViewer.state?.lines ?? []).some(
      (l) => l.kind === 'repulsion' && l.segments.length >= 6);
    await waitFor(page, hasLine);
    const scene = await viewer(page, () => window.dmuViewer.scene);
    const obstacle = scene.bodies.findIndex((b) => b.name === 'obstacle');
    const part = scene.bodies.findIndex((b) => b.actor === 'part');
    // The screenshot must show the state whose line is looked for: the state read after two
    // drawn frames, then the screenshot, then the same state still shown (a few tries when a
    // tick falls between them). The session ends by itself when the box is out.
    let shot = null;
    for (let attempt = 0; attempt < 40 && !shot; ++attempt) {
      const shown = await page.evaluate(() => new Promise((done) => requestAnimationFrame(() =>
        requestAnimationFrame(() => done(window.dmuViewer.state)))));
      const line = (shown?.lines ?? []).find((l) => l.kind === 'repulsion' && l.segments.length >= 6);
      if (!line) break;   // out of the obstacle already: fails below with what was seen
      const png = PNG.sync.read(await page.screenshot());
      const still = await viewer(page, () => window.dmuViewer.state);
      if (still?.tick !== shown.tick || still?.session_id !== shown.session_id) continue;
      const seg = line.segments;
      const mid = [0, 1, 2].map((k) => (seg[k] + seg[k + 3]) / 2);
      shot = { state: shown, png, p: await page.evaluate((q) => window.dmuViewer.project(q), mid) };
    }
    assert.ok(shot, 'no screenshot of a state with the repulsion line (the box left the obstacle first)');
    const { state, p } = shot;
    assert.ok(state.colliding.includes(obstacle) && state.colliding.includes(part),
              `colliding ${state.colliding}, expected ${obstacle} and ${part}`);
    assert.ok(state.metrics.collision_length > 0);
    // The line's own colour (0xff3030, drawn over the meshes) near its first segment's middle.
    const px = pixels(shot.png);
    let red = false;
    for (let dy = -3; dy <= 3 && !red; ++dy)
      for (let dx = -3; dx <= 3 && !red; ++dx) {
        const [r, g, b] = px.at(p.x + dx, p.y + dy);
        red = r > 200 && g < 90 && b < 90;
      }
    assert.ok(red, `no line drawn around (${p.x}, ${p.y})`);
    // No dmu-ctl stop: by now the session may have reached its verdict and ended (a loaded
    // machine takes tens of seconds over the tries above); stop() ends it either way.
  } finally {
    await session.stop();
  }
});
