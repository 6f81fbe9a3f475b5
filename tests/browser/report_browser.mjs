// Browser test of `hitchpilot report`: runs a scenario with --report, opens
// the file in headless Chromium (Debian's, driven by playwright-core), plays
// the replay and checks that it moves, that the plots hold the run's data
// (as many points as trace.csv has rows, the last error equal to
// summary.json's final error), that the fitted view at the end holds the
// dock and the path clear of the scale bar, and that the page asks nothing
// of the network.
// Saves a screenshot (the artefact, and the README picture through
// scripts/make_figures.sh).
//
//   node tests/browser/report_browser.mjs --cli build/hitchpilot
//        [--scenario scenarios/docking.json] [--screenshot build/artifacts/report.png]
//        [--at SECONDS]   time shown in the screenshot (default: 55% of the run)
//
// Exit status 0 only when every check passed. Without Chromium it fails:
// a browser test that cannot run must not pass.

import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const sourceDir = path.resolve(here, '../..');

function option(name, fallback) {
  const at = process.argv.indexOf(`--${name}`);
  return at >= 0 && at + 1 < process.argv.length ? process.argv[at + 1] : fallback;
}

const cli = option('cli', path.join(sourceDir, 'build/hitchpilot'));
const scenario = option('scenario', path.join(sourceDir, 'scenarios/docking.json'));
const screenshot = option('screenshot', path.join(sourceDir, 'build/artifacts/report.png'));
const shownAt = option('at', null);
const chromiumPath = process.env.HITCHPILOT_CHROMIUM || '/usr/bin/chromium';

let passed = 0;
let failed = 0;
function check(ok, what, detail = '') {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? `: ${detail}` : ''}`);
}
function finish() {
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed === 0 && passed > 0 ? 0 : 1);
}

if (!fs.existsSync(chromiumPath)) {
  check(false, 'Chromium is installed', `${chromiumPath} not found; install Debian's chromium (scripts/setup-deps.sh)`);
  finish();
}
// playwright-core is a dev dependency of the front end, installed in web/.
const requireFromWeb = createRequire(path.join(sourceDir, 'web/package.json'));
const { chromium } = requireFromWeb('playwright-core');

const work = fs.mkdtempSync(path.join(os.tmpdir(), 'hitchpilot-browser-'));
const runDir = path.join(work, 'run');
const reportFile = path.join(work, 'report.html');
let context;
try {
  execFileSync(cli, ['run', scenario, '--out', runDir, '--report', reportFile, '--quiet'], { stdio: 'inherit' });
  const summary = JSON.parse(fs.readFileSync(path.join(runDir, 'summary.json'), 'utf8'));
  const traceRows = fs.readFileSync(path.join(runDir, 'trace.csv'), 'utf8').trim().split('\n').length - 1;

  context = await chromium.launchPersistentContext(path.join(work, 'profile'), {
    executablePath: chromiumPath,
    headless: true,
    // The machine's network is closed: without these Chromium keeps trying
    // to reach Google's services at start.
    args: [
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
    viewport: { width: 1600, height: 1000 },
    deviceScaleFactor: 1,
  });
  const page = context.pages()[0] || (await context.newPage());
  const problems = [];
  const outside = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
  });
  await context.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith('file:') || url.startsWith('data:') || url.startsWith('blob:')) return route.continue();
    outside.push(url);
    return route.abort();
  });

  await page.goto(pathToFileURL(reportFile).href);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 15000 });
  const api = () => page.evaluate(() => window.hitchpilotReport);

  // --- the plots hold the run's data
  const info = await page.evaluate(() => ({ runs: window.hitchpilotReport.runs, charts: window.hitchpilotReport.charts }));
  check(info.runs.length === 1 && info.runs[0].rows === traceRows, 'the report holds every trace row', `${info.runs[0]?.rows} vs ${traceRows} in trace.csv`);
  check(info.charts.length === 5, 'five time plots', info.charts.map((c) => c.id).join(', '));
  for (const c of info.charts)
    check(
      c.points === traceRows && c.series.every((s) => s.defined === traceRows),
      `plot ${c.id} has one point per trace row`,
      `${c.points} x values, ${c.series.map((s) => s.defined).join('/')} defined`,
    );
  const lateral = info.charts.find((c) => c.id === 'lateral');
  const lastLateral_m = Math.abs(lateral.series[0].last) / 100;
  check(
    Math.abs(lastLateral_m - summary.lateral_error.final) <= 2e-6,
    "the lateral error plot ends at summary.json's final error",
    `${lastLateral_m} m vs ${summary.lateral_error.final} m`,
  );
  const heading = info.charts.find((c) => c.id === 'heading');
  const lastHeading_rad = (Math.abs(heading.series[0].last) * Math.PI) / 180;
  check(
    Math.abs(lastHeading_rad - summary.heading_error.final) <= 2e-6,
    "the heading error plot ends at summary.json's final error",
    `${lastHeading_rad} rad vs ${summary.heading_error.final} rad`,
  );
  const shownFinal = await page.textContent('td[data-field="lateral_error.final"]');
  const expected_cm = summary.lateral_error.final * 100;
  check(
    Math.abs(Number(shownFinal) - expected_cm) <= Math.max(1e-9, 0.006 * Math.abs(expected_cm)),
    'the summary table shows the final lateral error of summary.json',
    `"${shownFinal}" cm vs ${expected_cm} cm`,
  );
  const shownCorrections = await page.textContent('td[data-field="corrections"]');
  check(Number(shownCorrections) === summary.corrections, 'the summary table shows the corrections', shownCorrections);

  // --- the replay moves when played
  const canvas = page.locator('canvas.hp-canvas');
  const before = await canvas.screenshot();
  const start = await api();
  const poseBefore = await page.evaluate(() => window.hitchpilotReport.vehicleScreenPosition(0));
  await page.evaluate(() => window.hitchpilotReport.setSpeed(10));
  await page.click('#hp-play');
  await page.waitForTimeout(1500);
  const during = await page.evaluate(() => ({
    time: window.hitchpilotReport.time,
    playing: window.hitchpilotReport.playing,
    frames: window.hitchpilotReport.framesDrawn,
    button: document.getElementById('hp-play').textContent,
  }));
  const poseAfter = await page.evaluate(() => window.hitchpilotReport.vehicleScreenPosition(0));
  check(during.playing && during.button === 'Pause', 'Play starts the replay', `button "${during.button}"`);
  check(during.time > start.time + 5, 'replay time advances', `${start.time} s -> ${during.time} s at 10x in 1.5 s`);
  check(during.frames > start.framesDrawn + 10, 'frames are drawn while playing', `${during.frames - start.framesDrawn} frames`);
  const moved = Math.hypot(poseAfter.x - poseBefore.x, poseAfter.y - poseBefore.y);
  check(moved > 5, 'the vehicle moves on screen', `${moved.toFixed(1)} px`);
  const after = await canvas.screenshot();
  check(!before.equals(after), 'the replay canvas changes');
  const cursor = await page.evaluate(() => {
    const lines = [...document.querySelectorAll('.hp-now')];
    return lines.map((l) => l.style.display !== 'none' && l.style.transform.startsWith('translateX')).every(Boolean) && lines.length === 5;
  });
  check(cursor, 'each plot shows the replay time cursor');

  await page.click('#hp-play');
  const paused = await page.evaluate(() => window.hitchpilotReport.time);
  await page.waitForTimeout(300);
  check((await page.evaluate(() => window.hitchpilotReport.time)) === paused, 'Pause stops the clock');

  // The slider and the keyboard seek.
  const target = start.tEnd * 0.25;
  await page.evaluate((t) => {
    const s = document.getElementById('hp-slider');
    s.value = String(t);
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, target);
  const seeked = await page.evaluate(() => window.hitchpilotReport.time);
  check(Math.abs(seeked - target) < 1e-6, 'the time slider seeks', `${seeked} s`);
  await page.locator('body').press('End');
  const atEnd = await page.evaluate(() => window.hitchpilotReport.time);
  check(Math.abs(atEnd - start.tEnd) < 1e-9, 'End jumps to the end', `${atEnd} s`);

  // --- the fitted view at the end: the dock and the path on the canvas, none
  // of them under the scale bar (where the dock once read as the label's
  // background). Other window sizes change the canvas's shape, and so the fit.
  const viewport = page.viewportSize();
  for (const size of [viewport, { width: 1500, height: 1000 }, { width: 900, height: 700 }]) {
    await page.setViewportSize(size);
    // The resize reaches the replay through a ResizeObserver and one animation frame.
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const view = await page.evaluate(() => window.hitchpilotReport.replayLayout());
    const bar = view.scaleBar;
    const onCanvas = ([x, y]) => x >= 0 && x <= view.width && y >= 0 && y <= view.height;
    // Above the bar's rows across the whole width, not only outside its box:
    // the bar's length follows the zoom's round step (5 m at one size, 10 m at
    // another), and a view that misses it only by that chance is not fitted.
    const aboveBar = ([, y]) => y < bar.top;
    const at = `${size.width}x${size.height} window, ${view.width}x${view.height} canvas`;
    const dock = view.goals.find((g) => g.dock);
    const xs = dock ? dock.points.map((p) => p[0]) : [];
    const ys = dock ? dock.points.map((p) => p[1]) : [];
    const dockBox = `dock x ${Math.min(...xs).toFixed(1)}..${Math.max(...xs).toFixed(1)}, y ${Math.min(...ys).toFixed(1)}..${Math.max(...ys).toFixed(1)} px`;
    const barBox = `bar x ${bar.left.toFixed(1)}..${bar.right.toFixed(1)}, y ${bar.top.toFixed(1)}..${bar.bottom.toFixed(1)} px`;
    check(dock && dock.points.every(onCanvas), 'at the end the fitted view holds the dock', `${at}: ${dockBox}`);
    check(dock && dock.points.every(aboveBar), 'the dock is clear of the scale bar', `${at}: ${dockBox}; ${barBox}`);
    const path = view.paths.flat();
    check(path.every(onCanvas) && path.every(aboveBar), 'the path is on the canvas and clear of the scale bar', at);
  }
  await page.setViewportSize(viewport);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

  check(outside.length === 0, 'no request leaves the file', outside.join(' '));
  check(problems.length === 0, 'no script errors', problems.join('; '));

  // --- the picture: a fixed moment, so regenerated figures change only when the report does
  const shown = shownAt !== null ? Number(shownAt) : start.tEnd * 0.55;
  await page.evaluate((t) => window.hitchpilotReport.seek(t), shown);
  // No hover cursor and no focus ring from the clicks above in the picture.
  await page.mouse.move(0, 0);
  await page.evaluate(() => document.activeElement && document.activeElement.blur());
  fs.mkdirSync(path.dirname(screenshot), { recursive: true });
  await page.screenshot({ path: screenshot, fullPage: true });
  check(fs.statSync(screenshot).size > 10000, 'screenshot saved', screenshot);
} catch (e) {
  check(false, 'the browser test ran to its end', e.stack || String(e));
} finally {
  if (context) await context.close();
  fs.rmSync(work, { recursive: true, force: true });
}
finish();
