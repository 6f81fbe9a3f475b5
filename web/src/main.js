// hitchpilot report: the page's entry point. Builds the layout, the replay
// and the plots from the embedded runs, and runs the clock that moves them.
// Everything happens offline: the data and this code are inside the file.

import 'uplot/dist/uPlot.min.css';
import './report.css';
import { loadReport, rowAt } from './data.js';
import { Replay, vehiclePoints } from './replay.js';
import { buildCharts, setChartTime, resizeCharts, setRunVisible, MODE_FILL } from './plots.js';
import { formatNumber, formatTime } from './format.js';

const SPEEDS = [0.25, 0.5, 1, 2, 5, 10, 20, 50];
// The default speed lets a whole replay take about this long.
const TARGET_REPLAY_S = 40;
const DEG_PER_RAD = 180 / Math.PI;
const CM_PER_M = 100;

function h(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

function resultText(s) {
  if (s.jackknifed) return 'jackknife';
  if (s.reached_end) return 'reached the end';
  return s.end_reason ? `stopped: ${s.end_reason}` : 'did not reach the end';
}

function summaryTable(runs) {
  const head = h(
    'thead',
    {},
    h(
      'tr',
      {},
      h('th', { rowspan: '2', text: 'run' }),
      h('th', { rowspan: '2', text: 'result' }),
      h('th', { rowspan: '2', text: 'sim time [s]' }),
      h('th', { rowspan: '2', text: 'corrections' }),
      h('th', { colspan: '4', text: 'lateral error [cm]' }),
      h('th', { colspan: '4', text: 'heading error [deg]' }),
    ),
    h('tr', {}, ...['rms', 'max', 'final', 'last 20 s', 'rms', 'max', 'final', 'last 20 s'].map((t) => h('th', { text: t }))),
  );
  const body = h('tbody');
  for (const run of runs) {
    const s = run.summary;
    const cell = (field, value, scale) =>
      h('td', { 'data-field': field, 'data-value': String(value), title: `${value} (summary.json)`, text: formatNumber(value * scale) });
    body.append(
      h(
        'tr',
        { 'data-run': String(run.index) },
        h('td', {}, h('span', { class: 'hp-swatch', style: `background:${run.colour}` }), run.label),
        h('td', { class: s.jackknifed ? 'hp-bad' : s.reached_end ? 'hp-good' : 'hp-warn', text: resultText(s) }),
        h('td', { 'data-field': 'sim_time', text: formatTime(s.sim_time) }),
        h('td', { 'data-field': 'corrections', text: String(s.corrections) }),
        cell('lateral_error.rms', s.lateral_error.rms, CM_PER_M),
        cell('lateral_error.max_abs', s.lateral_error.max_abs, CM_PER_M),
        cell('lateral_error.final', s.lateral_error.final, CM_PER_M),
        cell('lateral_error.steady_state', s.lateral_error.steady_state, CM_PER_M),
        cell('heading_error.rms', s.heading_error.rms, DEG_PER_RAD),
        cell('heading_error.max_abs', s.heading_error.max_abs, DEG_PER_RAD),
        cell('heading_error.final', s.heading_error.final, DEG_PER_RAD),
        cell('heading_error.steady_state', s.heading_error.steady_state, DEG_PER_RAD),
      ),
    );
  }
  return h('table', { class: 'hp-table hp-summary' }, head, body);
}

const READOUT = [
  ['mode', null],
  ['lateral error [cm]', (r, k) => r.lateral[k] * CM_PER_M],
  ['heading error [deg]', (r, k) => r.headingError[k] * DEG_PER_RAD],
  ['articulation [deg]', (r, k) => r.articulation[k] * DEG_PER_RAD],
  ['target [deg]', (r, k) => r.articulationTarget[k] * DEG_PER_RAD],
  ['steer [deg]', (r, k) => r.steer[k] * DEG_PER_RAD],
  ['speed [m/s]', (r, k) => r.speed[k]],
];

function modeAt(run, k) {
  for (let i = run.modes.length - 1; i >= 0; i--) if (run.modes[i].start <= k) return run.modes[i].mode;
  return '';
}

function main() {
  const app = document.getElementById('hp-app');
  let report;
  try {
    report = loadReport(document);
  } catch (e) {
    app.textContent = `This report cannot be shown: ${e.message}`;
    throw e;
  }
  const runs = report.runs;
  const tStart = Math.min(...runs.map((r) => r.t[0]));
  const tEnd = Math.max(...runs.map((r) => r.tEnd));
  document.title = `${report.title} - hitchpilot report`;

  // --- layout
  const legend = h('div', { class: 'hp-legend' });
  const header = h(
    'header',
    { class: 'hp-header' },
    h('h1', { text: report.title }),
    h('p', {
      class: 'hp-sub',
      text: `${runs.length} run${runs.length === 1 ? '' : 's'} · ${[...new Set(runs.map((r) => r.summary.scenario))].join(', ')} · ${formatTime(tEnd - tStart)} s simulated`,
    }),
    legend,
  );
  const canvas = h('canvas', { class: 'hp-canvas', 'aria-label': 'top-down replay' });
  const canvasWrap = h('div', { class: 'hp-canvas-wrap' }, canvas);
  const playButton = h('button', { class: 'hp-play', type: 'button', id: 'hp-play', text: 'Play' });
  const speedSelect = h('select', { id: 'hp-speed', 'aria-label': 'replay speed' });
  const defaultSpeed = SPEEDS.find((s) => s >= (tEnd - tStart) / TARGET_REPLAY_S) || SPEEDS[SPEEDS.length - 1];
  for (const s of SPEEDS) {
    const o = h('option', { value: String(s), text: `${s}×` });
    if (s === defaultSpeed) o.selected = true;
    speedSelect.append(o);
  }
  const slider = h('input', {
    id: 'hp-slider',
    type: 'range',
    min: String(tStart),
    max: String(tEnd),
    step: 'any',
    value: String(tStart),
    'aria-label': 'replay time',
  });
  const clock = h('span', { class: 'hp-clock', id: 'hp-clock' });
  const followBox = h('input', { type: 'checkbox', id: 'hp-follow' });
  const controls = h(
    'div',
    { class: 'hp-controls' },
    playButton,
    h('label', {}, 'speed ', speedSelect),
    slider,
    clock,
    h('label', { title: 'keep the vehicle centred, zoomed in' }, followBox, ' follow'),
  );

  // One column per run, one row per quantity: fits beside the plots for
  // several runs.
  const readoutBody = h('tbody');
  const readout = h(
    'table',
    { class: 'hp-table hp-readout' },
    h(
      'thead',
      {},
      h(
        'tr',
        {},
        h('th', { text: 'at replay time' }),
        ...runs.map((run) => h('th', { 'data-run': String(run.index) }, h('span', { class: 'hp-swatch', style: `background:${run.colour}` }), run.label)),
      ),
    ),
    readoutBody,
  );
  const readoutCells = runs.map(() => []);
  for (const [name] of READOUT) {
    const row = h('tr', {}, h('th', { text: name }));
    runs.forEach((run, i) => {
      const cell = h('td');
      readoutCells[i].push(cell);
      row.append(cell);
    });
    readoutBody.append(row);
  }

  const modeKey = h(
    'div',
    { class: 'hp-mode-key' },
    'shaded: ',
    ...Object.entries(MODE_FILL).map(([mode, fill]) => h('span', { class: 'hp-mode' }, h('span', { class: 'hp-mode-box', style: `background:${fill}` }), mode)),
    h('span', { class: 'hp-hint', text: runs.length > 1 ? ' (modes of the first shown run)' : '' }),
    h('span', { class: 'hp-hint', text: ' · red dotted: limits · click a plot to jump, drag to zoom, double-click to reset' }),
  );
  const chartsBox = h('div', { class: 'hp-charts' });
  const left = h(
    'section',
    { class: 'hp-left' },
    canvasWrap,
    controls,
    h('p', { class: 'hp-hint', text: 'Drag to pan, wheel to zoom, double-click to fit; follow keeps the vehicle in view. Keys: space play/pause, ← → 1 s (shift: 10 s).' }),
    readout,
  );
  const right = h('section', { class: 'hp-right' }, modeKey, chartsBox);
  const summary = h('section', { class: 'hp-summary-box' }, h('h2', { text: 'Summary (summary.json)' }), summaryTable(runs));
  const footer = h('footer', {
    class: 'hp-footer',
    text: `${report.generator} · units: m, s, deg (plots), cm for the lateral error · the vehicle outline has the scenario's wheelbases and hitch; widths and overhangs are illustrative`,
  });
  app.append(header, h('main', { class: 'hp-body' }, left, right), summary, footer);

  // --- state
  let time = tStart;
  let playing = false;
  let speed = defaultSpeed;
  let lastFrame = null;
  let framesDrawn = 0;
  const replay = new Replay(canvas, runs);
  replay.onFollowChange = (on) => {
    followBox.checked = on;
  };
  followBox.addEventListener('change', () => replay.setFollow(followBox.checked));
  const shadeRun = () => runs.find((r) => r.visible) || null;
  const charts = buildCharts(chartsBox, runs, { shadeRun, onSeek: (t) => seek(t) });

  for (const run of runs) {
    const chip = h(
      'button',
      { class: 'hp-chip', type: 'button', title: `${run.dir}: click to hide or show` },
      h('span', { class: 'hp-swatch', style: `background:${run.colour}` }),
      `${run.label} `,
      h('span', { class: 'hp-chip-result', text: resultText(run.summary) }),
    );
    chip.addEventListener('click', () => {
      run.visible = !run.visible;
      chip.classList.toggle('hp-off', !run.visible);
      setRunVisible(charts, runs, run.index, run.visible);
      for (const c of charts) c.uplot.redraw(false);
      render();
    });
    legend.append(chip);
  }

  function render() {
    replay.draw(time);
    setChartTime(charts, time);
    slider.value = String(time);
    clock.textContent = `t = ${formatTime(time)} / ${formatTime(tEnd)} s`;
    runs.forEach((run, i) => {
      const k = rowAt(run.t, time);
      READOUT.forEach(([, get], c) => {
        readoutCells[i][c].textContent = get ? formatNumber(get(run, k)) : modeAt(run, k);
      });
    });
    document.body.dataset.time = String(time);
    framesDrawn++;
  }

  function seek(t) {
    time = Math.min(tEnd, Math.max(tStart, Number(t)));
    render();
  }

  function frame(ts) {
    if (!playing) return;
    if (lastFrame !== null) time = Math.min(tEnd, time + ((ts - lastFrame) / 1000) * speed);
    lastFrame = ts;
    render();
    if (time >= tEnd) pause();
    else requestAnimationFrame(frame);
  }

  function play() {
    if (playing) return;
    if (time >= tEnd) time = tStart;
    playing = true;
    lastFrame = null;
    playButton.textContent = 'Pause';
    playButton.classList.add('hp-playing');
    requestAnimationFrame(frame);
  }

  function pause() {
    playing = false;
    playButton.textContent = time >= tEnd ? 'Replay' : 'Play';
    playButton.classList.remove('hp-playing');
  }

  playButton.addEventListener('click', () => (playing ? pause() : play()));
  speedSelect.addEventListener('change', () => {
    speed = Number(speedSelect.value);
  });
  slider.addEventListener('input', () => seek(slider.value));
  document.addEventListener('keydown', (e) => {
    if (e.target === speedSelect || e.target === slider || e.target === followBox) return;
    const step = e.shiftKey ? 10 : 1;
    if (e.key === ' ') {
      e.preventDefault();
      if (playing) pause();
      else play();
    } else if (e.key === 'ArrowRight') seek(time + step);
    else if (e.key === 'ArrowLeft') seek(time - step);
    else if (e.key === 'Home') seek(tStart);
    else if (e.key === 'End') seek(tEnd);
  });

  function layout() {
    const w = canvasWrap.clientWidth;
    const hCanvas = Math.round(Math.min(Math.max(w * 0.7, 260), Math.max(300, window.innerHeight * 0.6)));
    replay.resize(w, hCanvas);
    const chartWidth = Math.max(260, chartsBox.clientWidth);
    // Five charts fill a screen's height beside the replay when there is room.
    const chartHeight = Math.round(Math.min(230, Math.max(140, (window.innerHeight - 150) / charts.length - 8)));
    resizeCharts(charts, chartWidth, chartHeight);
    render();
  }
  let layoutPending = false;
  new ResizeObserver(() => {
    if (layoutPending) return;
    layoutPending = true;
    requestAnimationFrame(() => {
      layoutPending = false;
      layout();
    });
  }).observe(document.body);
  layout();

  // For the browser test and for scripting the page (e.g. a screenshot at a
  // chosen time); not needed to view it.
  window.hitchpilotReport = {
    runs: runs.map((r) => ({
      label: r.label,
      rows: r.rows,
      tEnd: r.tEnd,
      finalLateralError_m: r.lateral[r.rows - 1],
      finalHeadingError_rad: r.headingError[r.rows - 1],
    })),
    charts: charts.map((c) => ({
      id: c.id,
      points: c.uplot.data[0].length,
      series: c.uplot.data.slice(1).map((s) => ({ defined: s.filter((v) => v !== null && v !== undefined).length, last: s[s.length - 1] })),
    })),
    get time() {
      return time;
    },
    get playing() {
      return playing;
    },
    get framesDrawn() {
      return framesDrawn;
    },
    tStart,
    tEnd,
    play,
    pause,
    seek,
    setSpeed(s) {
      speed = Number(s);
      speedSelect.value = String(s);
    },
    vehicleScreenPosition(runIndex) {
      const run = runs[runIndex];
      const p = vehiclePoints(run, rowAt(run.t, time));
      const [x, y] = replay.toScreen(p.rear[0], p.rear[1]);
      return { x, y };
    },
    // Where the replay's fixed parts are on the canvas, in CSS pixels.
    replayLayout() {
      const screen = (pts) => pts.map(([x, y]) => replay.toScreen(x, y));
      return {
        width: replay.cssWidth,
        height: replay.cssHeight,
        scaleBar: replay.scaleBarBox,
        goals: replay.paths.map((p) => ({ dock: p.goal.dock, points: screen(p.goal.points) })),
        paths: replay.paths.map((p) => screen(p.segments.flatMap((s) => Array.from(s.x, (x, i) => [x, s.y[i]])))),
      };
    },
  };
  document.body.dataset.ready = 'true';
}

main();
