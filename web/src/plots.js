// The time plots beside the replay, drawn by uPlot: lateral error, heading
// error, articulation against its target, steering and speed, with the
// driving modes shaded and a line at the replay time. The charts share one
// cursor and one time axis: zooming one (drag across it) zooms all.

import uPlot from 'uplot';
import { formatNumber } from './format.js';

const DEG_PER_RAD = 180 / Math.PI;
const CM_PER_M = 100;

// Shading of the driving modes; stopped rows (cusps, the end) stay clear.
export const MODE_FILL = {
  forward: 'rgba(0,158,115,0.11)',
  backward: 'rgba(0,114,178,0.09)',
  correction: 'rgba(230,159,0,0.30)',
};

export const CHARTS = [
  {
    id: 'lateral',
    title: 'Lateral error of the control point',
    unit: 'cm',
    series: (r) => [{ label: r.label, values: r.lateral, scale: CM_PER_M }],
  },
  {
    id: 'heading',
    title: 'Heading error',
    unit: 'deg',
    series: (r) => [{ label: r.label, values: r.headingError, scale: DEG_PER_RAD }],
  },
  {
    id: 'articulation',
    title: 'Articulation (solid) and its target (dashed)',
    unit: 'deg',
    series: (r) => [
      { label: r.label, values: r.articulation, scale: DEG_PER_RAD },
      { label: `${r.label} target`, values: r.articulationTarget, scale: DEG_PER_RAD, dash: [6, 4] },
    ],
    // The safe range: beyond it a run counts as a jackknife.
    limit: (r) => r.vehicle.max_articulation * DEG_PER_RAD,
  },
  {
    id: 'steer',
    title: 'Steering angle (solid) and command (dashed)',
    unit: 'deg',
    series: (r) => [
      { label: r.label, values: r.steer, scale: DEG_PER_RAD },
      { label: `${r.label} command`, values: r.steerCommand, scale: DEG_PER_RAD, dash: [6, 4] },
    ],
    limit: (r) => r.vehicle.max_steer * DEG_PER_RAD,
  },
  {
    id: 'speed',
    title: 'Speed (solid) and command (dashed), < 0 reversing',
    unit: 'm/s',
    series: (r) => [
      { label: r.label, values: r.speed, scale: 1 },
      { label: `${r.label} command`, values: r.speedCommand, scale: 1, dash: [6, 4] },
    ],
  },
];

// uPlot marks gaps with null; NaN would poison its ranges.
function scaled(values, scale) {
  const out = new Array(values.length);
  for (let i = 0; i < values.length; i++) {
    const v = values[i];
    out[i] = Number.isFinite(v) ? v * scale : null;
  }
  return out;
}

function shade(u, run) {
  if (!run) return;
  const ctx = u.ctx;
  const { left, top, width, height } = u.bbox;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  for (const m of run.modes) {
    const fill = MODE_FILL[m.mode];
    if (!fill || !(m.t1 > m.t0)) continue;
    const x0 = u.valToPos(m.t0, 'x', true);
    const x1 = u.valToPos(m.t1, 'x', true);
    ctx.fillStyle = fill;
    ctx.fillRect(x0, top, x1 - x0, height);
  }
  ctx.restore();
}

function horizontal(u, value, style, dash) {
  const y = u.valToPos(value, 'y', true);
  const { left, top, width, height } = u.bbox;
  if (!(y >= top && y <= top + height)) return;
  const ctx = u.ctx;
  ctx.save();
  ctx.strokeStyle = style;
  ctx.lineWidth = uPlot.pxRatio;
  ctx.setLineDash(dash.map((d) => d * uPlot.pxRatio));
  ctx.beginPath();
  ctx.moveTo(left, y);
  ctx.lineTo(left + width, y);
  ctx.stroke();
  ctx.restore();
}

/**
 * Builds one chart per CHARTS entry into `container`.
 * options.shadeRun(): the run whose modes are shaded; options.onSeek(t):
 * a click (not a drag) on a plot at time t.
 */
export function buildCharts(container, runs, options) {
  const charts = [];
  let syncingScale = false;
  for (const spec of CHARTS) {
    const last = spec === CHARTS[CHARTS.length - 1];
    const el = document.createElement('div');
    el.className = 'hp-chart';
    el.dataset.chart = spec.id;
    container.appendChild(el);

    const tables = [];
    const series = [{ label: 'time [s]' }];
    for (const run of runs) {
      const parts = spec.series(run);
      tables.push([Array.from(run.t), ...parts.map((p) => scaled(p.values, p.scale))]);
      for (const p of parts)
        series.push({
          label: p.label,
          stroke: run.colour,
          width: p.dash ? 1.2 : 1.6,
          dash: p.dash,
          points: { show: false },
          value: (u, v) => (v == null ? '-' : formatNumber(v)),
        });
    }
    // Runs of different lengths or periods share one time axis; the joined
    // rows a run lacks are undefined, which uPlot draws across.
    const data = tables.length === 1 ? tables[0] : uPlot.join(tables);

    const opts = {
      title: `${spec.title} [${spec.unit}]`,
      width: 400,
      height: 160,
      scales: { x: { time: false } },
      series,
      // The unit is in the title; only the bottom plot names the time axis.
      axes: [
        last
          ? { label: 'time [s]', labelSize: 18, size: 34, grid: { stroke: '#ececec' }, ticks: { stroke: '#cfcfcf' } }
          : { size: 28, grid: { stroke: '#ececec' }, ticks: { stroke: '#cfcfcf' } },
        { size: 52, grid: { stroke: '#ececec' }, ticks: { stroke: '#cfcfcf' } },
      ],
      legend: { show: false },
      cursor: { sync: { key: 'hp-time' }, drag: { x: true, y: false }, points: { size: 6 } },
      hooks: {
        drawAxes: [
          (u) => {
            shade(u, options.shadeRun());
            horizontal(u, 0, '#9a9a9a', []);
            if (spec.limit) {
              const first = options.shadeRun() || runs[0];
              const lim = spec.limit(first);
              horizontal(u, lim, '#c0392b', [3, 3]);
              horizontal(u, -lim, '#c0392b', [3, 3]);
            }
          },
        ],
        setScale: [
          (u, key) => {
            if (key !== 'x' || syncingScale) return;
            syncingScale = true;
            for (const other of charts)
              if (other.uplot !== u) other.uplot.setScale('x', { min: u.scales.x.min, max: u.scales.x.max });
            syncingScale = false;
          },
        ],
      },
    };
    const u = new uPlot(opts, data, el);

    // The replay time, as a line over the plot area.
    const now = document.createElement('div');
    now.className = 'hp-now';
    u.over.appendChild(now);

    let down = null;
    u.over.addEventListener('mousedown', (e) => {
      down = e.clientX;
    });
    u.over.addEventListener('mouseup', (e) => {
      if (down !== null && Math.abs(e.clientX - down) < 4) {
        const rect = u.over.getBoundingClientRect();
        options.onSeek(u.posToVal(e.clientX - rect.left, 'x'));
      }
      down = null;
    });
    charts.push({ id: spec.id, uplot: u, element: el, now, spec });
  }
  return charts;
}

export function setChartTime(charts, t) {
  for (const c of charts) {
    const x = c.uplot.valToPos(t, 'x');
    const inside = x >= 0 && x <= c.uplot.over.clientWidth;
    c.now.style.display = inside ? 'block' : 'none';
    if (inside) c.now.style.transform = `translateX(${x}px)`;
  }
}

export function resizeCharts(charts, width, height) {
  for (const c of charts) c.uplot.setSize({ width, height });
}

/** Shows or hides one run's series in every chart (runs in order). */
export function setRunVisible(charts, runs, runIndex, visible) {
  for (const c of charts) {
    let seriesIndex = 1;
    for (const run of runs) {
      const count = c.spec.series(run).length;
      if (run.index === runIndex)
        for (let k = 0; k < count; k++) c.uplot.setSeries(seriesIndex + k, { show: visible });
      seriesIndex += count;
    }
  }
}
