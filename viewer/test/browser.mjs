// The replay page in headless Chromium: `node test/browser.mjs TALUS RUN_DIR [SCREENSHOT.png]`.
// Serves RUN_DIR's page with `TALUS view RUN_DIR --serve --port 0`, loads it and checks that it
// loads without console errors or network requests, draws the first frame (the screenshot is not
// blank), shows the run's brick count at the run's positions, and that the slider moves the
// bricks (positions and screenshot change). Prints `N passed, M failed`; exits 1 on a failure.
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';

const [talus, runDir, shot] = process.argv.slice(2);
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
let passed = 0;
let failed = 0;
function check(what, ok, detail = '') {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? `: ${detail}` : ''}`);
}

// The run as its files say: body ids of shapes.json, rows of the first and last frames.
const frames = join(runDir, 'frames');
const shapes = JSON.parse(readFileSync(join(frames, 'shapes.json'), 'utf8'));
const index = readFileSync(join(frames, 'index.csv'), 'utf8').trim().split('\n').slice(1).map((l) => l.split(','));
function frame(file) {
  const rows = new Map();
  for (const line of readFileSync(join(frames, file), 'utf8').trim().split('\n').slice(1)) {
    const f = line.split(',').map(Number);
    rows.set(f[0], [f[1], f[2], f[3]]);
  }
  return rows;
}
const first = frame(index[0][1]);
const last = frame(index[index.length - 1][1]);

// Mean and standard deviation of a PNG's luminance (0-255), and the fraction of pixels that
// differ (any channel by more than 8 levels) from another image of the same size.
function stats(buf) {
  const { data } = PNG.sync.read(buf);
  let s = 0, s2 = 0;
  const n = data.length / 4;
  for (let i = 0; i < data.length; i += 4) {
    const y = 0.299 * data[i] + 0.587 * data[i + 1] + 0.114 * data[i + 2];
    s += y;
    s2 += y * y;
  }
  return { std: Math.sqrt(Math.max(s2 / n - (s / n) ** 2, 0)), data };
}
function changed(a, b) {
  let k = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (Math.abs(a[i] - b[i]) > 8 || Math.abs(a[i + 1] - b[i + 1]) > 8 || Math.abs(a[i + 2] - b[i + 2]) > 8) k++;
  }
  return k / (a.length / 4);
}

// Page positions against a frame's rows: largest distance (m).
function worst(pagePos, ids, rows) {
  let w = 0;
  ids.forEach((id, b) => {
    const r = rows.get(id);
    if (!r) return;
    const d = Math.hypot(pagePos[3 * b] - r[0], pagePos[3 * b + 1] - r[1], pagePos[3 * b + 2] - r[2]);
    w = Math.max(w, d);
  });
  return w;
}

const out = mkdtempSync(join(tmpdir(), 'talus-view-'));
const server = spawn(talus, ['view', runDir, '--out', join(out, 'view.html'), '--serve', '--port', '0'], {
  stdio: ['ignore', 'pipe', 'inherit'],
});
let browser;
try {
  const url = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error(`no address from talus view: ${text}`)), 60000);
    server.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/serving on (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    server.on('exit', (code) => reject(new Error(`talus view exited with ${code}: ${text}`)));
  });
  const page_bytes = readFileSync(join(out, 'view.html')).length;
  console.log(`page ${url}: ${(page_bytes / 1e6).toFixed(2)} MB`);

  // Flags that keep Chromium from waiting on a network that may not be there; WebGL without a
  // GPU through SwiftShader.
  browser = await chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ], // playwright gives each launch a fresh profile folder of its own
    timeout: 60000,
  });
  const page = await browser.newPage({ viewport: { width: 1000, height: 700 } });
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => requests.push(r.url()));
  await page.goto(url, { waitUntil: 'load', timeout: 60000 });
  await page.waitForFunction(() => window.talusView && window.talusView.ready, null, { timeout: 60000 });
  await page.waitForTimeout(300);

  const ids = shapes.body_id;
  const view = await page.evaluate(() => ({
    bricks: window.talusView.bricks,
    drawn: window.talusView.drawn(),
    label: document.getElementById('count').textContent,
    webgl: !!document.querySelector('canvas').getContext('webgl2'),
    step: JSON.parse(document.getElementById('talus-run').textContent).position.step,
    positions: window.talusView.positions(),
  }));
  let summary = null;
  try { summary = JSON.parse(readFileSync(join(runDir, 'summary.json'), 'utf8')); } catch { /* optional */ }
  const runBricks = summary?.bricks ?? ids.length;
  check('brick count read from the page is the run\'s', view.bricks === runBricks && view.drawn === runBricks
    && view.label === `${runBricks} bricks` && ids.length === runBricks,
    `page ${view.bricks} (drawn ${view.drawn}, "${view.label}"), run ${runBricks}`);
  // Quantisation: half a step per axis, plus the file's 1 um printing.
  const tol = 0.5 * Math.hypot(...view.step) + 2e-6;
  const w0 = worst(view.positions, ids, first);
  check('first frame drawn at the run\'s positions', w0 <= tol, `worst ${w0.toExponential(2)} m, tolerance ${tol.toExponential(2)} m`);
  const shot0 = await page.screenshot();
  const s0 = stats(shot0);
  // A blank canvas is one colour (standard deviation 0); the bricks, boards and panel give tens.
  check('first frame is not blank', s0.std > 5, `luminance std ${s0.std.toFixed(1)}`);

  // The slider to its end: the bricks move to the last frame.
  await page.locator('#slider').fill('1000');
  await page.waitForTimeout(300);
  const moved = await page.evaluate(() => ({ t: window.talusView.time(), positions: window.talusView.positions() }));
  const wl = worst(moved.positions, ids, last);
  check('slider at its end shows the last frame', Math.abs(moved.t - Number(index[index.length - 1][0])) < 1e-9 && wl <= tol,
    `t = ${moved.t} s, worst ${wl.toExponential(2)} m`);
  let travel = 0;
  ids.forEach((_, b) => {
    travel = Math.max(travel, Math.hypot(...[0, 1, 2].map((k) => moved.positions[3 * b + k] - view.positions[3 * b + k])));
  });
  // Released from rest on a 45 deg slope, the bricks travel decimetres in the run.
  check('the slider moves the bricks', travel > 0.01, `largest travel ${travel.toFixed(3)} m`);
  const shot1 = await page.screenshot();
  const frac = changed(s0.data, stats(shot1).data);
  check('the screenshot changes with the slider', frac > 0.005, `${(100 * frac).toFixed(1)} % of pixels changed`);
  if (shot) {
    // The picture kept (docs/): at SHOT_AT s if given, else the last frame.
    if (process.env.SHOT_AT) await page.evaluate((t) => window.talusView.setTime(t), Number(process.env.SHOT_AT));
    await page.waitForTimeout(200);
    await page.screenshot({ path: shot });
  }

  // Play from the start: time advances by itself (waited for: on a loaded machine the first
  // animation frames of software WebGL can take seconds).
  await page.locator('#slider').fill('0');
  await page.locator('#play').click();
  const t0 = Number(index[0][0]);
  const advanced = await page.waitForFunction((t) => window.talusView.time() > t, t0, { timeout: 30000 })
    .then(() => true, () => false);
  const t = await page.evaluate(() => window.talusView.time());
  check('play advances time', advanced && t > t0, `t = ${t} s`);
  await page.locator('#play').click();

  // The other colour quantity, when the run has it.
  const diss = await page.evaluate(() => !document.querySelector('#colour option[value=dissipation]').disabled);
  if (diss) {
    await page.locator('#slider').fill('1000');
    await page.waitForTimeout(200);
    const a = stats(await page.screenshot()).data;
    await page.locator('#colour').selectOption('dissipation');
    await page.waitForTimeout(300);
    const f = changed(a, stats(await page.screenshot()).data);
    check('colour by dissipated energy recolours the bricks', f > 0.001, `${(100 * f).toFixed(2)} % of pixels changed`);
    // The observer gives each contact's dissipation to its bricks: over the bricks, at the end,
    // it is the ledger's total (summary.json), to the f32 rounding of the page (1e-7 each).
    const e = await page.evaluate((f) => window.talusView.dissipation(f), index.length - 1);
    const onPage = e.reduce((a, x) => a + x, 0);
    const ledger = (summary?.final_budget?.dissipation ?? []).reduce((a, d) => a + d.normal + d.friction, 0);
    check('dissipation on the page adds up to the run\'s ledger', ledger > 0 && Math.abs(onPage - ledger) <= 1e-5 * ledger,
      `${onPage.toPrecision(8)} J on the page, ${ledger.toPrecision(8)} J in summary.json`);
  }
  const foreign = requests.filter((r) => !r.startsWith(url));
  check('no request but the page itself', foreign.length === 0, foreign.join(' '));
  check('no console error', errors.length === 0, errors.join(' | '));
} catch (e) {
  check('the page test ran', false, String(e && e.stack ? e.stack : e));
} finally {
  if (browser) await browser.close();
  server.kill();
  rmSync(out, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
writeFileSync(1, '');
process.exit(failed === 0 ? 0 : 1);
