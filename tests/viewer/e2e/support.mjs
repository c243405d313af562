// What the viewer's browser tests share: a real session (dmu-blackboard, one dmu-agent per
// agent of the scenario, dmu-viewer) on a DDS domain of its own, Debian's chromium driven by
// playwright-core, dmu-ctl for what the blackboard itself says, and PNG decoding.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';

const env = (name) => {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set: run these tests through ctest (label viewer)`);
  return v;
};

export const exe = {
  blackboard: env('DMU_BLACKBOARD_EXE'),
  agent: env('DMU_AGENT_EXE'),
  viewer: env('DMU_VIEWER_EXE'),
  ctl: env('DMU_CTL_EXE'),
};
export const scenarios = env('DMU_SCENARIOS_DIR');
const require = createRequire(path.join(env('DMU_NODE_MODULES'), 'noop.js'));
export const { chromium } = require('playwright-core');
export const { PNG } = require('pngjs');

export const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const CHROMIUM_ARGS = [
  '--no-sandbox',                // CI runs as root
  '--disable-dev-shm-usage',     // /dev/shm may be small
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',  // software WebGL: no GPU here
  // Without a GPU, compositing the page in SwiftShader costs 30-40 ms a frame whatever is drawn.
  '--disable-gpu-compositing',
  // No network but localhost: without these, chromium keeps trying Google's hosts.
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--no-first-run', '--disable-quic',
];

export async function launchBrowser() {
  if (!fs.existsSync(CHROMIUM))
    throw new Error(`no browser at ${CHROMIUM}: install Debian's chromium (deploy/setup.sh does)`);
  return chromium.launch({ executablePath: CHROMIUM, args: CHROMIUM_ARGS, headless: true });
}

// A DDS domain no other test of this host holds: the C++ tests' lock files
// (tests/support/process.hpp), taken the same way (a file with our pid, linked into place).
function leaseDomain(name) {
  const domains = [];
  for (let d = 20; d < 80; ++d) domains.push(d);
  for (let d = 215; d <= 232; ++d) domains.push(d);
  let h = 0;
  for (const c of name) h = (h * 31 + c.charCodeAt(0)) >>> 0;
  for (let k = 0; k < domains.length; ++k) {
    const d = domains[(h + k) % domains.length];
    const lock = `/tmp/dmu-test-domain-${d}.lock`;
    for (let attempt = 0; attempt < 2; ++attempt) {
      const mine = `${lock}.${process.pid}`;
      fs.writeFileSync(mine, String(process.pid));
      let taken = false;
      try { fs.linkSync(mine, lock); taken = true; } catch { /* held */ }
      fs.rmSync(mine, { force: true });
      if (taken) return { domain: d, release: () => fs.rmSync(lock, { force: true }) };
      const owner = Number(fs.readFileSync(lock, { encoding: 'utf8', flag: 'r' }) || 0);
      let alive = owner > 0;
      if (alive) { try { process.kill(owner, 0); } catch (e) { alive = e.code !== 'ESRCH'; } }
      if (alive) break;
      fs.rmSync(lock, { force: true });  // stale: its test died
    }
  }
  throw new Error('no free DDS domain for the test');
}

function waitForLine(child, pattern, what, timeoutMs = 20000) {
  return new Promise((resolve, reject) => {
    let seen = '';
    const timer = setTimeout(() => reject(new Error(`${what}: no line matching ${pattern} in ` +
                                                     `${timeoutMs} ms; output: ${seen}`)), timeoutMs);
    child.stdout.on('data', (chunk) => {
      seen += chunk;
      const m = seen.match(pattern);
      if (m) { clearTimeout(timer); resolve(m); }
    });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`${what} exited (${code}): ${seen}`)); });
  });
}

// A session of `scenario` (a file, or the built-in default when empty), held for a start
// unless `hold` is false, with every agent as its own process and, unless `viewer` is false, a
// viewer. stop() ends it all.
export async function startSession(name, { scenario = '', blackboardArgs = [], hold = true, viewer: withViewer = true } = {}) {
  const lease = leaseDomain(name);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), `dmu-viewer-e2e-${name}-`));
  const results = path.join(dir, 'results');
  const childEnv = { ...process.env, DMU_DOMAIN: String(lease.domain) };
  const scen = scenario ? [scenario] : [];
  const children = [];
  const log = (file) => fs.openSync(path.join(dir, file), 'w');
  const listed = spawnSync(exe.blackboard, [...scen, '--print-agents'], { env: childEnv, encoding: 'utf8' });
  if (listed.status !== 0) throw new Error(`dmu-blackboard --print-agents: ${listed.stderr}`);
  const agents = listed.stdout.trim().split('\n').map((l) => l.trim().split(/\s+/));
  // The viewer first: it watches the session from its first tick.
  let url, viewerPid;
  if (withViewer) {
    const viewer = spawn(exe.viewer, ['--port', '0', '--quiet'],
                         { env: childEnv, stdio: ['ignore', 'pipe', log('viewer.err')] });
    children.push(viewer);
    viewerPid = viewer.pid;
    [, url] = await waitForLine(viewer, /open (http:\/\/\S+)/, 'dmu-viewer');
  }
  const blackboard = spawn(exe.blackboard, [...scen, ...(hold ? ['--hold'] : []), '--quiet',
                                            '--results', results, ...blackboardArgs],
                           { env: childEnv, stdio: ['ignore', log('blackboard.out'), log('blackboard.err')] });
  children.push(blackboard);
  const exited = new Promise((resolve) => blackboard.on('exit', (code) => resolve(code)));
  for (const [kind, id] of agents)
    children.push(spawn(exe.agent, [kind, '--id', id, '--quiet'],
                        { env: childEnv, stdio: ['ignore', 'ignore', log(`${id}.err`)] }));
  const ctl = (...args) => {
    const r = spawnSync(exe.ctl, ['--timeout', '10', ...args], { env: childEnv, encoding: 'utf8' });
    if (r.status !== 0) throw new Error(`dmu-ctl ${args.join(' ')}: exit ${r.status}: ${r.stdout}${r.stderr}`);
    return r.stdout;
  };
  // Ends the session with dmu-ctl stop, unless it has ended by itself: a session that reached
  // its verdict while a loaded machine ran the test's previous steps is no failure. Resolves
  // with the blackboard's exit code.
  const end = async () => {
    const r = spawnSync(exe.ctl, ['--timeout', '10', 'stop'], { env: childEnv, encoding: 'utf8' });
    if (r.status !== 0) {
      // Its exit may still be on the way (spawnSync held the event loop): waited for, bounded.
      const code = await Promise.race([exited, new Promise((done) => setTimeout(() => done('running'), 10000))]);
      if (code === 'running') throw new Error(`dmu-ctl stop: exit ${r.status}: ${r.stdout}${r.stderr}`);
    }
    return exited;
  };
  return {
    domain: lease.domain, dir, results, url, viewerPid, agents, ctl, end, blackboardExit: exited,
    async stop() {
      for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGTERM');
      await Promise.race([
        Promise.all(children.map((c) => (c.exitCode !== null || c.signalCode !== null)
          ? null : new Promise((r) => c.on('exit', r)))),
        new Promise((r) => setTimeout(r, 5000)),
      ]);
      for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill('SIGKILL');
      lease.release();
      // The processes' logs stay with DMU_KEEP_TEST_DIRS set (to look into a failure).
      if (!process.env.DMU_KEEP_TEST_DIRS) fs.rmSync(dir, { recursive: true, force: true });
    },
  };
}

// The blackboard's agent table (dmu-ctl list): id -> {rate, state, alive, contributions}.
export function agentTable(text) {
  const rows = {};
  const lines = text.split('\n');
  const header = lines.findIndex((l) => /^ID\s+KIND\s+ACTOR\s+HOST\s+RATE\s+STATE\s+ALIVE\s+CONTRIB/.test(l));
  if (header < 0) throw new Error(`not an agent table:\n${text}`);
  for (const line of lines.slice(header + 1)) {
    if (line.startsWith('Δpos')) break;
    const f = line.trim().split(/\s+/);
    if (f.length < 8) continue;
    rows[f[0]] = { rate: Number(f[4]), state: f[5], alive: f[6], contributions: Number(f[7]), line };
  }
  return rows;
}

// trajectory.csv: rows of {tick, contributors:Set}.
export function trajectory(results) {
  const lines = fs.readFileSync(path.join(results, 'trajectory.csv'), 'utf8').trim().split('\n');
  const head = lines[0].split(',');
  const c = head.indexOf('contributors');
  return lines.slice(1).map((l) => {
    const f = l.split(',');
    return { tick: Number(f[0]), contributors: new Set((f[c] ?? '').split(';').filter(Boolean)), fields: f, head };
  });
}

export function events(results) {
  return fs.readFileSync(path.join(results, 'events.log'), 'utf8').trim().split('\n')
    .map((l) => { const [tick, kind, agent, text] = l.split('\t'); return { tick: Number(tick), kind, agent, text }; });
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
