// Browser test of animation.html: loads each report directory's page from file:// in headless Chromium (playwright-core, the system's /usr/bin/chromium) and checks the page against the run's own CSVs.
//
// Usage: node check-viewer.mjs [--screenshot OUT.png] REPORT_DIR [REPORT_DIR ...]
//
// Per page: smaller than 5 MB; no console error and no uncaught exception; the 3-D canvas is
// not blank (pixel variance); at several embedded frame times `window.ffsmViewer.eePosition()` and
// `basePosition()` equal the run's samples (end_effector.csv, trajectory.csv) to 1e-6 m, and
// half-way between two frames the linear interpolation of the two samples (the eePosition()
// checks are skipped for a directory without end_effector.csv, an `ffsm simulate` page); the slider, the
// play button and a click on a panel move the time and change the picture. `--screenshot`
// saves the 3-D view and panels of the first page. Exit code 0 when every check passes.

import { chromium } from 'playwright-core';
import { existsSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { join, relative, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const TOL = 1e-6; // m
const MIN_VARIANCE = 50; // grey levels², a blank (uniform) canvas has 0
const MAX_BYTES = 5e6; // the bound for the paper case's page

const args = process.argv.slice(2);
let screenshot = null;
const dirs = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--screenshot') screenshot = args[++i];
  else dirs.push(args[i]);
}
if (dirs.length === 0) {
  console.error('usage: node check-viewer.mjs [--screenshot OUT.png] REPORT_DIR [REPORT_DIR ...]');
  process.exit(2);
}

/** Rows of a CSV of numbers, keyed by the header's column names. */
function readCsv(path) {
  const lines = readFileSync(path, 'utf8').split('\n').filter((l) => l.trim() !== '');
  const header = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(',').map(Number));
  const col = (name) => {
    const i = header.indexOf(name);
    if (i < 0) throw new Error(`${path}: no column ${name}`);
    return i;
  };
  return { rows, col };
}

/** The row of `csv` at time t (|t_row - t| < 1e-9 s), by bisection on the first column. */
function rowAt(csv, t) {
  let lo = 0;
  let hi = csv.rows.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (csv.rows[mid][0] <= t) lo = mid; else hi = mid;
  }
  for (const k of [lo, hi]) if (Math.abs(csv.rows[k][0] - t) < 1e-9) return csv.rows[k];
  throw new Error(`no CSV row at t = ${t}`);
}

let failures = 0;
function check(ok, what) {
  if (ok) {
    console.log(`  ok   ${what}`);
  } else {
    failures++;
    console.log(`  FAIL ${what}`);
  }
}

function maxDiff(a, b) {
  return Math.max(...a.map((x, i) => Math.abs(x - b[i])));
}

// playwright-core starts Chromium with a fresh temporary --user-data-dir of its own.
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  chromiumSandbox: false,
  args: [
    '--headless',
    '--no-sandbox',
    '--disable-gpu',
    '--use-angle=swiftshader',
    '--enable-unsafe-swiftshader',
    '--disable-quic',
    '--no-first-run',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
  ],
});

try {
  for (const [n, dir] of dirs.entries()) {
    const page_ = join(resolve(dir), 'animation.html');
    const bytes = statSync(page_).size;
    console.log(`${relative(process.cwd(), page_)} (${(bytes / 1e6).toFixed(2)} MB)`);
    check(bytes < MAX_BYTES, `page size ${bytes} bytes < ${MAX_BYTES}`);
    // An `ffsm simulate --animation` page comes with trajectory.csv only.
    const ee = existsSync(join(dir, 'end_effector.csv')) ? readCsv(join(dir, 'end_effector.csv')) : null;
    const traj = readCsv(join(dir, 'trajectory.csv'));
    const eeCols = ee ? ['ee_px', 'ee_py', 'ee_pz'].map(ee.col) : [];
    const baseCols = ['px', 'py', 'pz'].map(traj.col);

    const context = await browser.newContext({ viewport: { width: 1280, height: 720 } });
    const page = await context.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(pathToFileURL(page_).href);
    const info = await page.evaluate(async () => {
      const v = await window.ffsmViewer.ready;
      return { duration: v.duration, frames: v.frames, t0: v.frameTime(0) };
    });
    check(info.frames > 1 && info.duration > 0, `hook ready: ${info.frames} frames over ${info.duration} s`);

    // The canvas is drawn: its pixels vary.
    const variance = await page.evaluate(() => {
      const c = document.getElementById('scene');
      const o = document.createElement('canvas');
      o.width = c.width;
      o.height = c.height;
      const g = o.getContext('2d');
      g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, o.width, o.height).data;
      let s = 0;
      let s2 = 0;
      const n = d.length / 4;
      for (let i = 0; i < d.length; i += 4) {
        const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
        s += y;
        s2 += y * y;
      }
      return s2 / n - (s / n) ** 2;
    });
    check(variance > MIN_VARIANCE, `canvas not blank: pixel variance ${variance.toFixed(1)} > ${MIN_VARIANCE}`);

    // At frame times: the run's own samples.
    const F = info.frames;
    const picks = [...new Set([0, 1, Math.floor(F / 3), Math.floor(F / 2), Math.floor((2 * F) / 3), F - 2, F - 1])];
    let worstEe = 0;
    let worstBase = 0;
    for (const i of picks) {
      const got = await page.evaluate((i) => {
        const v = window.ffsmViewer;
        const t = v.frameTime(i);
        v.setTime(t);
        return { t, ee: v.eePosition(), base: v.basePosition() };
      }, i);
      if (ee) worstEe = Math.max(worstEe, maxDiff(got.ee, eeCols.map((c) => rowAt(ee, got.t)[c])));
      worstBase = Math.max(worstBase, maxDiff(got.base, baseCols.map((c) => rowAt(traj, got.t)[c])));
    }
    if (ee) {
      check(worstEe <= TOL, `eePosition() at ${picks.length} frame times vs end_effector.csv: max |Δ| ${worstEe.toExponential(2)} m <= ${TOL}`);
    } else {
      console.log('  skip eePosition() checks: no end_effector.csv (an ffsm simulate page)');
    }
    check(worstBase <= TOL, `basePosition() at ${picks.length} frame times vs trajectory.csv: max |Δ| ${worstBase.toExponential(2)} m <= ${TOL}`);

    // Half-way between two frames: the linear interpolation of the two samples.
    let worstMid = 0;
    for (const i of ee ? [0, Math.floor(F / 2), F - 2] : []) {
      const got = await page.evaluate((i) => {
        const v = window.ffsmViewer;
        const a = v.frameTime(i);
        const b = v.frameTime(i + 1);
        v.setTime((a + b) / 2);
        return { a, b, ee: v.eePosition() };
      }, i);
      const ra = rowAt(ee, got.a);
      const rb = rowAt(ee, got.b);
      worstMid = Math.max(worstMid, maxDiff(got.ee, eeCols.map((c) => (ra[c] + rb[c]) / 2)));
    }
    if (ee) check(worstMid <= TOL, `eePosition() half-way between frames = the samples' mean: max |Δ| ${worstMid.toExponential(2)} m`);

    // The slider, play and a panel click change the time and the picture.
    const view = page.locator('#scene');
    await page.evaluate(() => window.ffsmViewer.setTime(window.ffsmViewer.frameTime(0)));
    const shotStart = await view.screenshot();
    const slider = page.locator('#slider');
    const box = await slider.boundingBox();
    await slider.click({ position: { x: box.width * 0.7, y: box.height / 2 } });
    const afterSlider = await page.evaluate(() => window.ffsmViewer.time());
    const shotSlider = await view.screenshot();
    check(afterSlider > info.t0 + 0.5 * info.duration, `slider click at 70 % moves the time to ${afterSlider.toFixed(3)} s`);
    check(!shotSlider.equals(shotStart), 'slider changes the picture');

    await page.evaluate(() => window.ffsmViewer.setTime(window.ffsmViewer.frameTime(0)));
    await page.locator('#play').click();
    await page.waitForFunction(
      (t) => window.ffsmViewer.time() > t,
      info.t0 + 0.05 * info.duration,
      { timeout: 20000 },
    );
    await page.locator('#play').click();
    const afterPlay = await page.evaluate(() => ({ t: window.ffsmViewer.time(), playing: window.ffsmViewer.playing() }));
    const shotPlay = await view.screenshot();
    check(afterPlay.t > info.t0 && !afterPlay.playing, `play then pause: time ${afterPlay.t.toFixed(3)} s, stopped`);
    check(!shotPlay.equals(shotStart), 'play changes the picture');

    const panel = page.locator('.panel').first();
    const pb = await panel.boundingBox();
    await panel.click({ position: { x: pb.width * 0.35, y: pb.height / 2 } });
    const afterPanel = await page.evaluate(() => window.ffsmViewer.time());
    check(Math.abs(afterPanel - afterPlay.t) > 1e-9, `a click on a panel moves the time to ${afterPanel.toFixed(3)} s`);

    if (n === 0 && screenshot) {
      await page.evaluate(() => {
        const v = window.ffsmViewer;
        v.setTime(v.frameTime(0) + 0.45 * v.duration);
      });
      await page.mouse.move(0, 0);
      writeFileSync(screenshot, await page.screenshot());
      console.log(`  saved ${screenshot}`);
    }
    check(errors.length === 0, `no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
    await context.close();
  }
} finally {
  await browser.close();
}
if (failures > 0) {
  console.log(`${failures} check(s) failed`);
  process.exit(1);
}
console.log('all browser checks passed');
