// The replay in a real browser: Debian's chromium, headless, with SwiftShader (no GPU), driven
// by puppeteer-core. Usage:
//   node test/browser.mjs RUN_DIR OUT_DIR [--no-truth]
// RUN_DIR holds view.html and view_frames.csv. Checks: the first frame within 10 s of the
// navigation's start, the median of 5 loads (--no-truth: one load) reported against the 2 s
// target (a figure, not a pass/fail test: the machine may be shared);
// screenshots at t = 0 and t = 8 s into OUT_DIR (not blank: grey-level variance above a
// threshold; the robot's pixels differ between them); the canvas drawn again after a lost and
// restored WebGL context, and no other context lost; no console errors; no request but
// file:, data:, blob:; the link poses of the page (urdf-loader) at 5 logged times equal those
// of itasc (view_frames.csv, link_*) to 1e-9. Exit 0 pass, 1 fail, 77 skipped (no chromium).
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import puppeteer from 'puppeteer-core';

const [runDir, outDir, flag] = process.argv.slice(2);
const noTruth = flag === '--no-truth';
const SKIP = 77;
function chromium() {
  if (process.env.CHROME_PATH) return process.env.CHROME_PATH;
  for (const c of ['chromium', 'chromium-browser', 'google-chrome'])
    try { return execFileSync('sh', ['-c', `command -v ${c}`]).toString().trim(); } catch { /* next */ }
  return null;
}
const exe = chromium();
if (!exe) { console.log('SKIPPED: no chromium (scripts/install-deps.sh installs it)'); process.exit(SKIP); }

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); };
fs.mkdirSync(outDir, { recursive: true });
const html = path.resolve(runDir, 'view.html');
const t0 = Date.now();
const browser = await puppeteer.launch({
  executablePath: exe,
  headless: true,
  // WebGL on SwiftShader through ANGLE; the compositor in software. (The older `--use-gl=swiftshader`
  // makes chromium 156's GPU process exit at start and restart under the page, which loses the
  // page's WebGL context about one load in ten: blank screenshots.)
  args: ['--use-gl=angle', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-compositing', '--no-sandbox',
         '--disable-dev-shm-usage', '--no-first-run', '--no-default-browser-check', '--disable-background-networking',
         '--disable-component-update', '--disable-sync'],
  defaultViewport: { width: 1280, height: 800 },
});
try {
  const page = await browser.newPage();
  const consoleErrors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.setRequestInterception(true);
  page.on('request', (r) => {
    const u = r.url();
    if (!/^(file|data|blob):/.test(u)) { requests.push(u); r.abort(); } else r.continue();
  });
  await page.goto('file://' + html, { waitUntil: 'load' });
  await page.waitForFunction('window.itascView !== undefined && (!window.itascView.ready || window.itascView.firstFrameMs !== null)',
                             { timeout: 20000 });
  const v = await page.evaluate(() => ({ ready: window.itascView.ready, error: window.itascView.error,
    first: window.itascView.firstFrameMs, frames: window.itascView.frames, hasTruth: window.itascView.hasTruth,
    surfaces: window.itascView.surfaces, health: window.itascView.healthSource }));
  check(v.ready, `the page starts (${v.error || `${v.frames} frames, health ${v.health}`})`);
  if (!v.ready) throw new Error(v.error);
  // The first frame: median of five loads (the machine may be shared), from the navigation's start.
  const firsts = [v.first];
  for (let k = 0; k < (noTruth ? 0 : 4); ++k) {  // five loads (the run without truth: one)
    await page.reload({ waitUntil: 'load' });
    await page.waitForFunction('window.itascView !== undefined && (!window.itascView.ready || window.itascView.firstFrameMs !== null)',
                               { timeout: 20000 });
    firsts.push(await page.evaluate(() => window.itascView.firstFrameMs));
  }
  firsts.sort((x, y) => x - y);
  const marks = await page.evaluate(() => JSON.stringify(window.itascView.timings));
  const median = firsts[(firsts.length - 1) >> 1];
  // Speed is a measured figure, not a pass/fail test (the machine may be shared and slowed by
  // others): the median against the 2 s target is reported; the test fails only beyond 10 s, a
  // page that hangs or an order-of-magnitude regression.
  const target = median <= 2000 ? 'within' : 'NOT within';
  console.log(`info first frame painted ${median.toFixed(0)} ms after the navigation started, ${target} the 2 s target (median of ${firsts.map((x) => x.toFixed(0)).join(', ')} ms; last load's marks ${marks})`);
  check(median <= 10000, `first frame painted within 10 s of the navigation's start (median ${median.toFixed(0)} ms)`);
  check(v.hasTruth === !noTruth, `truth ${v.hasTruth ? 'drawn' : 'absent'} (surfaces: ${JSON.stringify(v.surfaces)})`);

  const shot = async (t, name) => {
    // A context lost under the page (the browser restores it, the page redraws): wait for it.
    await page.waitForFunction('!window.itascView.contextLost()', { timeout: 10000 });
    const at = await page.evaluate((t) => window.itascView.setTime(t), t);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
    const file = path.join(outDir, name);
    await page.screenshot({ path: file });
    const variance = await page.evaluate(() => window.itascView.pixelVariance());
    const mask = await page.evaluate(() => window.itascView.robotMask());
    return { at, file, variance, mask };
  };
  const a = await shot(0, 'view_t0.png');
  const b = await shot(8, 'view_t8.png');
  const b2 = await shot(8, 'view_t8_again.png');
  for (const s of [a, b]) check(s.variance > 100, `${path.basename(s.file)}: grey-level variance ${s.variance.toFixed(0)} (> 100: not blank)`);
  for (const s of [a, b]) check(s.mask.count > 200, `${path.basename(s.file)}: the robot covers ${s.mask.count} blocks of 4 x 4 pixels`);
  const differ = (x, y) => { let n = 0; for (let k = 0; k < x.bits.length; ++k) n += x.bits[k] !== y.bits[k]; return n; };
  // fig3's references have periods 8, 4, 8/3 and 8 s: at t = 8 s they are back where they were at
  // t = 0, and the robot moves by the estimates' corrections only (a few degrees per joint): its
  // pixels differ at the silhouette. The control: two renders at the same time differ nowhere.
  const diff = differ(a.mask, b.mask), same = differ(b.mask, b2.mask);
  check(diff >= 20 && same === 0,
        `the robot's pixels differ between t = 0 and t = 8 s: ${diff} blocks of 4 x 4 (at least 20), ${same} between two renders at t = 8 s (0)`);

  // Pose check: urdf-loader's link poses against itasc's at 5 logged times.
  const lines = fs.readFileSync(path.join(runDir, 'view_frames.csv'), 'utf8').trimEnd().split('\n');
  const header = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  const links = [...new Set(header.filter((h) => h.startsWith('link_')).map((h) => h.slice(5, h.lastIndexOf('_'))))];
  let worst = 0, compared = 0;
  for (const k of [0, 1, 2, 3, 4].map((j) => Math.round((j * (rows.length - 1)) / 4))) {
    const t = Number(rows[k][0]);
    const got = await page.evaluate((t) => { const at = window.itascView.setTime(t); return { at: window.itascView.times[at], poses: window.itascView.linkPoses() }; }, t);
    if (got.at !== t) { check(false, `setTime(${t}) landed on ${got.at}`); continue; }
    for (const l of links) {
      const m = got.poses[l];
      if (!m) { check(false, `the page has no link ${l}`); continue; }
      const col = (s) => header.indexOf(`link_${l}_${s}`);
      const R = ['r00', 'r01', 'r02', 'r10', 'r11', 'r12', 'r20', 'r21', 'r22'].map((s) => Number(rows[k][col(s)]));
      const p = ['px', 'py', 'pz'].map((s) => Number(rows[k][col(s)]));
      // three.js: column-major elements.
      for (let r = 0; r < 3; ++r) {
        for (let c = 0; c < 3; ++c) worst = Math.max(worst, Math.abs(m[c * 4 + r] - R[r * 3 + c]));
        worst = Math.max(worst, Math.abs(m[12 + r] - p[r]));
      }
      ++compared;
    }
  }
  check(compared === 5 * links.length && worst <= 1e-9,
        `link poses of the page = itasc's at 5 times, ${compared} poses of ${links.length} links: max |difference| ${worst.toExponential(2)} (at most 1e-9)`);
  // The page survives a lost WebGL context: the browser restores it and the scene is drawn again.
  const restored = await page.evaluate(() => window.itascView.loseAndRestoreContext());
  check(restored > 100, `after a lost and restored WebGL context the canvas is drawn again: grey-level variance ${restored.toFixed(0)} (> 100)`);
  const losses = await page.evaluate(() => window.itascView.contextLosses);
  check(losses === 1, `WebGL contexts lost: ${losses} (1: the forced one)`);
  check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? ': ' + consoleErrors.join(' | ') : ''}`);
  check(requests.length === 0, `no request but file:, data:, blob:${requests.length ? ': ' + requests.join(' ') : ''}`);
} catch (e) {
  check(false, `the test ran to its end (${e && e.message})`);
} finally {
  await browser.close();
}
console.log(`browser test: ${failures.length ? 'FAILED' : 'passed'} in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
process.exit(failures.length ? 1 : 0);
