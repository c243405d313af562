// bench/run's viewer part: how fast the page draws the trap scenario while it runs, what the
// viewer process costs, and what a watching viewer costs a lockstep check. Writes a Markdown
// section (the report's) to the file given as the first argument.
//
// Environment: as the viewer's e2e tests (DMU_*_EXE, DMU_SCENARIOS_DIR, DMU_NODE_MODULES,
// CHROMIUM), plus VIEWER_REPS (default 5) lockstep runs with and without a viewer, and
// VIEWER_WATCH (default 12) seconds of a realtime session watched.
import fs from 'node:fs';
import os from 'node:os';
import { spawnSync } from 'node:child_process';
import { launchBrowser, startSession, sleep } from '../../tests/viewer/e2e/support.mjs';

const out = process.argv[2];
if (!out) throw new Error('usage: node bench/viewer/viewer.mjs OUT.md');
const REPS = Number(process.env.VIEWER_REPS ?? 5);
const WATCH = Number(process.env.VIEWER_WATCH ?? 12);
const log = (m) => process.stderr.write(`bench/viewer: ${m}\n`);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); const n = s.length;
                         return n ? (n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2) : NaN; };
const fmt = (x, d = 1) => (Number.isFinite(x) ? x.toFixed(d) : '-');

// CPU seconds a process has used (utime + stime, /proc/PID/stat).
function cpuSeconds(pid) {
  try {
    const f = fs.readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' ');
    return (Number(f[11]) + Number(f[12])) / 100;
  } catch { return NaN; }
}

// 1. A realtime trap session at 20 ticks a second (as deploy/run-demo.sh --viewer runs it, ~8 s
// to its verdict), watched by one page for WATCH s.
async function watched() {
  const browser = await launchBrowser();
  const session = await startSession('bench-viewer-watch', {
    blackboardArgs: ['--mode', 'realtime', '--tick-period', '0.05'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
    const t0 = Date.now();
    await page.goto(session.url);
    await page.waitForFunction(() => window.dmuViewer?.meshesLoaded && window.dmuViewer.status?.phase === 'waiting_for_start',
                               null, { timeout: 30000 });
    const loaded = (Date.now() - t0) / 1000;
    const viewerPid = session.viewerPid;
    const cpu0 = cpuSeconds(viewerPid);
    await page.click('#start');
    const fps = [];
    const started = Date.now();
    let ticks0 = null, ticks1 = null;
    // The trap run ends after ~8 s; then the view keeps drawing the final scene.
    for (let s = 0; s < WATCH; ++s) {
      await sleep(1000);
      const v = await page.evaluate(() => ({ fps: window.dmuViewer.fps, tick: window.dmuViewer.state?.tick ?? 0,
                                             running: window.dmuViewer.state?.running }));
      fps.push({ fps: v.fps, running: v.running });
      if (ticks0 === null) ticks0 = v.tick;
      ticks1 = v.tick;
    }
    const elapsed = (Date.now() - started) / 1000;
    const cpu = (cpuSeconds(viewerPid) - cpu0) / elapsed;
    const running = fps.filter((f) => f.running !== false).map((f) => f.fps);
    const after = fps.filter((f) => f.running === false).map((f) => f.fps);
    return { loaded, fpsRunning: median(running), fpsRunningMin: Math.min(...running), samplesRunning: running.length,
             fpsAfter: median(after), viewerCpu: cpu, ticksSeen: ticks1 - ticks0 };
  } finally {
    await session.stop();
    await browser.close();
  }
}

// 2. The trap check in lockstep, start to verdict, with and without a viewer watching
// (interleaved): what the agents' displays cost when someone looks.
async function lockstep() {
  const times = { without: [], with: [] };
  for (let r = 0; r < REPS; ++r)
    for (const withViewer of [false, true]) {
      const t0 = process.hrtime.bigint();
      const session = await startSession(`bench-viewer-ls-${withViewer}`, { hold: false, viewer: withViewer });
      const code = await session.blackboardExit;
      const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
      await session.stop();
      if (code !== 0) throw new Error(`lockstep trap check exited ${code}`);
      times[withViewer ? 'with' : 'without'].push(seconds);
      log(`lockstep ${withViewer ? 'with' : 'without'} a viewer: ${seconds.toFixed(2)} s`);
    }
  return times;
}

const w = await watched();
log(`watched: ${JSON.stringify(w)}`);
const ls = await lockstep();
const cpuModel = (fs.readFileSync('/proc/cpuinfo', 'utf8').match(/model name\s*:\s*(.*)/) ?? [])[1] ?? 'unknown';
const chromium = spawnSync(process.env.CHROMIUM ?? '/usr/bin/chromium', ['--version'], { encoding: 'utf8' }).stdout.trim();
const lines = [
  '## Viewer',
  '',
  '### Machine and software',
  '',
  `- ${new Date().toISOString().slice(0, 16).replace('T', ' ')} UTC, ${os.hostname()}: ${os.cpus().length} × ${cpuModel}, ${(os.totalmem() / 2 ** 30).toFixed(0)} GiB`,
  `- ${chromium}, headless, WebGL in software (SwiftShader, \`--disable-gpu-compositing\`: no GPU). Node ${process.version}.`,
  '',
  '### What is measured',
  '',
  '- **Watching**: the built-in trap scenario in realtime at 20 ticks a second (as `deploy/run-demo.sh --viewer` runs it), every agent its own process, `dmu-viewer`, and one page',
  '  (1400 × 860) in chromium, all on this machine. The page\'s frames per second (requestAnimationFrame, counted by the page over each second),',
  '  sampled once a second while the session runs and after it has ended; the viewer process\'s CPU (utime + stime over the watch); the time from',
  '  opening the page to every mesh in the scene.',
  `- **Lockstep with a viewer**: the trap check in lockstep, from the first process launched to the blackboard's verdict, ${REPS} times each`,
  '  with and without a `dmu-viewer` watching (interleaved): with one, every agent also makes a display (decision 25) at most every 30 ms.',
  '',
  '### Results',
  '',
  '| measure | value | target |',
  '|---|---|---|',
  `| page frames per second while the session runs (median of ${w.samplesRunning} one-second samples; lowest) | ${fmt(w.fpsRunning)} (${fmt(w.fpsRunningMin)}) | ≥ 30 |`,
  `| page frames per second after the session ended (median) | ${fmt(w.fpsAfter)} | |`,
  `| page open to every mesh drawn | ${fmt(w.loaded, 2)} s | |`,
  `| dmu-viewer CPU while watched | ${fmt(100 * w.viewerCpu, 0)} % of one core | |`,
  `| trap check in lockstep without a viewer (median of ${REPS}) | ${fmt(median(ls.without), 2)} s | |`,
  `| trap check in lockstep with a viewer (median of ${REPS}) | ${fmt(median(ls.with), 2)} s | |`,
  `| ratio with / without | ${fmt(median(ls.with) / median(ls.without), 2)} | |`,
  '',
  `Every lockstep run (s): without ${ls.without.map((x) => x.toFixed(2)).join(', ')}; with ${ls.with.map((x) => x.toFixed(2)).join(', ')}.`,
];
fs.writeFileSync(out, lines.join('\n') + '\n');
log(`wrote ${out}`);
