// The top-down replay: path, dock, each run's control-point trail and its
// tractor and trailer (bodies, wheels, hitch) at the replay time, on a
// canvas in world coordinates (x east, y north, metres). Drag pans, the
// wheel zooms, a double click fits everything again.

import { rowAt } from './data.js';

const HALF_PI = Math.PI / 2;
// The scale bar and its labels take about the bottom 37 CSS pixels of the
// canvas; fit() keeps this band free of the world, so that the bar never
// covers what it measures (a dock under the label reads as its background).
const SCALE_BAR_BAND = 44;

function unit(angle) {
  return [Math.cos(angle), Math.sin(angle)];
}

// A rectangle along a body axis: `back` behind and `front` ahead of origin,
// `half` to each side. The outlines are those of vehicle_outline() in
// src/io/figures.cpp, so the replay and the static figures agree (the replay
// only adds a cab band and the axle line).
function box(ox, oy, heading, back, front, half) {
  const [ux, uy] = unit(heading);
  const [nx, ny] = [-uy, ux];
  const bx = ox - back * ux;
  const by = oy - back * uy;
  const fx = ox + front * ux;
  const fy = oy + front * uy;
  return [
    [bx + half * nx, by + half * ny],
    [fx + half * nx, fy + half * ny],
    [fx - half * nx, fy - half * ny],
    [bx - half * nx, by - half * ny],
  ];
}

/** Poses of a run's vehicle points at row k (kinematic_model.hpp's definitions). */
export function vehiclePoints(run, k) {
  const g = run.vehicle;
  const th1 = run.heading[k];
  const th2 = th1 - run.articulation[k];
  const [u1x, u1y] = unit(th1);
  const [u2x, u2y] = unit(th2);
  const rear = [run.x[k], run.y[k]];
  const front = [rear[0] + g.tractor_wheelbase * u1x, rear[1] + g.tractor_wheelbase * u1y];
  // hitch_offset > 0: the hitch is behind the rear axle.
  const hitch = [rear[0] - g.hitch_offset * u1x, rear[1] - g.hitch_offset * u1y];
  const axle = [hitch[0] - g.trailer_wheelbase * u2x, hitch[1] - g.trailer_wheelbase * u2y];
  return { th1, th2, rear, front, hitch, axle, steer: run.steer[k], control: [run.controlX[k], run.controlY[k]] };
}

/** The dock behind a path ending in reverse, or a line across a forward end. */
export function goalPolygon(run) {
  const last = run.path[run.path.length - 1];
  const n = last.x.length - 1;
  const end = [last.x[n], last.y[n]];
  const [ux, uy] = unit(last.endHeading);
  const [nx, ny] = [-uy, ux];
  const half = run.drawing.width / 2 + 0.6;
  let a;
  let b;
  if (last.direction === 'backward') {
    const back = run.vehicle.control_point + run.drawing.trailer_rear;
    const rear = [end[0] - back * ux, end[1] - back * uy];
    a = [rear[0] - 0.2 * ux, rear[1] - 0.2 * uy];
    b = [rear[0] - 1.4 * ux, rear[1] - 1.4 * uy];
  } else {
    a = [end[0] + 0.15 * ux, end[1] + 0.15 * uy];
    b = [end[0] - 0.15 * ux, end[1] - 0.15 * uy];
  }
  return {
    dock: last.direction === 'backward',
    points: [
      [a[0] + half * nx, a[1] + half * ny],
      [b[0] + half * nx, b[1] + half * ny],
      [b[0] - half * nx, b[1] - half * ny],
      [a[0] - half * nx, a[1] - half * ny],
    ],
  };
}

function niceStep(raw) {
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function hexToRgba(hex, alpha) {
  const v = parseInt(hex.slice(1), 16);
  return `rgba(${(v >> 16) & 255},${(v >> 8) & 255},${v & 255},${alpha})`;
}

export class Replay {
  constructor(canvas, runs) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.runs = runs;
    this.time = 0;
    this.cssWidth = 300;
    this.cssHeight = 200;
    this.view = { x: 0, y: 0, scale: 1 };
    this.userMoved = false;
    // Following keeps the first shown vehicle centred, zoomed in on it.
    this.follow = false;
    this.onFollowChange = () => {};
    this.bounds = this.worldBounds();
    // Distinct paths only: peers on one scenario share theirs.
    const seen = new Set();
    this.paths = [];
    for (const run of runs) {
      const key = run.path.map((s) => `${s.x.join(',')};${s.y.join(',')}`).join('|');
      if (seen.has(key)) continue;
      seen.add(key);
      this.paths.push({ segments: run.path, goal: goalPolygon(run) });
    }
    this.attachPointer();
  }

  worldBounds() {
    let minX = Infinity;
    let minY = Infinity;
    let maxX = -Infinity;
    let maxY = -Infinity;
    const add = (x, y) => {
      if (!Number.isFinite(x) || !Number.isFinite(y)) return;
      minX = Math.min(minX, x);
      maxX = Math.max(maxX, x);
      minY = Math.min(minY, y);
      maxY = Math.max(maxY, y);
    };
    let reach = 0;
    for (const run of this.runs) {
      for (const seg of run.path) for (let i = 0; i < seg.x.length; i++) add(seg.x[i], seg.y[i]);
      // The dock lies beyond the path's end, behind the trailer's rear.
      for (const [x, y] of goalPolygon(run).points) add(x, y);
      for (let i = 0; i < run.rows; i++) {
        add(run.x[i], run.y[i]);
        add(run.controlX[i], run.controlY[i]);
      }
      // The whole vehicle must stay in view around the points above.
      const d = run.drawing;
      reach = Math.max(reach, run.vehicle.tractor_wheelbase + d.tractor_front, d.trailer_rear + 2, d.width);
    }
    if (!Number.isFinite(minX)) return { minX: -10, minY: -10, maxX: 10, maxY: 10 };
    return { minX: minX - reach, minY: minY - reach, maxX: maxX + reach, maxY: maxY + reach };
  }

  resize(cssWidth, cssHeight) {
    const dpr = window.devicePixelRatio || 1;
    this.cssWidth = Math.max(50, cssWidth);
    this.cssHeight = Math.max(50, cssHeight);
    this.canvas.width = Math.round(this.cssWidth * dpr);
    this.canvas.height = Math.round(this.cssHeight * dpr);
    this.canvas.style.width = `${this.cssWidth}px`;
    this.canvas.style.height = `${this.cssHeight}px`;
    if (!this.userMoved && !this.follow) this.fit();
    this.draw(this.time);
  }

  setFollow(on) {
    this.follow = on;
    if (on) {
      const run = this.runs.find((r) => r.visible) || this.runs[0];
      const d = run.drawing;
      const length = d.tractor_front + run.vehicle.tractor_wheelbase + d.tractor_rear + run.vehicle.trailer_wheelbase + d.trailer_rear;
      this.view.scale = Math.min(this.cssWidth, this.cssHeight) / (1.6 * length);
    } else {
      this.fit();
    }
    this.draw(this.time);
  }

  fit() {
    const b = this.bounds;
    const height = Math.max(1, this.cssHeight - SCALE_BAR_BAND);
    const scale = Math.min(this.cssWidth / (b.maxX - b.minX), height / (b.maxY - b.minY));
    // Centred in the canvas above the band, not in the whole canvas.
    this.view = { x: (b.minX + b.maxX) / 2, y: (b.minY + b.maxY) / 2 - SCALE_BAR_BAND / 2 / scale, scale };
    this.userMoved = false;
  }

  /** CSS pixel position of a world point. */
  toScreen(x, y) {
    const v = this.view;
    return [this.cssWidth / 2 + (x - v.x) * v.scale, this.cssHeight / 2 - (y - v.y) * v.scale];
  }

  toWorld(px, py) {
    const v = this.view;
    return [v.x + (px - this.cssWidth / 2) / v.scale, v.y - (py - this.cssHeight / 2) / v.scale];
  }

  attachPointer() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, view: { ...this.view } };
      c.setPointerCapture(e.pointerId);
    });
    c.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const s = drag.view.scale;
      this.view = { x: drag.view.x - (e.clientX - drag.x) / s, y: drag.view.y + (e.clientY - drag.y) / s, scale: s };
      this.userMoved = true;
      if (this.follow) {
        // A drag means the user wants to look elsewhere.
        this.follow = false;
        this.onFollowChange(false);
      }
      this.draw(this.time);
    });
    const end = () => {
      drag = null;
    };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener(
      'wheel',
      (e) => {
        e.preventDefault();
        const rect = c.getBoundingClientRect();
        const px = e.clientX - rect.left;
        const py = e.clientY - rect.top;
        const [wx, wy] = this.toWorld(px, py);
        const factor = Math.exp(-e.deltaY * 0.0015);
        const scale = Math.min(2000, Math.max(0.05, this.view.scale * factor));
        // Keep the point under the pointer where it is.
        this.view = {
          scale,
          x: wx - (px - this.cssWidth / 2) / scale,
          y: wy + (py - this.cssHeight / 2) / scale,
        };
        this.userMoved = true;
        this.draw(this.time);
      },
      { passive: false },
    );
    c.addEventListener('dblclick', () => {
      if (this.follow) {
        this.follow = false;
        this.onFollowChange(false);
      }
      this.fit();
      this.draw(this.time);
    });
  }

  draw(time) {
    this.time = time;
    if (this.follow) {
      const run = this.runs.find((r) => r.visible);
      if (run) {
        const p = vehiclePoints(run, rowAt(run.t, time));
        if (Number.isFinite(p.hitch[0]) && Number.isFinite(p.hitch[1])) {
          this.view.x = p.hitch[0];
          this.view.y = p.hitch[1];
        }
      }
    }
    const ctx = this.ctx;
    const dpr = this.canvas.width / this.cssWidth;
    const v = this.view;
    const s = v.scale;
    const px = 1 / s; // one CSS pixel in metres
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#fbfbfa';
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    // World coordinates from here on: y up.
    ctx.setTransform(dpr * s, 0, 0, -dpr * s, dpr * (this.cssWidth / 2 - v.x * s), dpr * (this.cssHeight / 2 + v.y * s));
    ctx.lineJoin = 'round';
    ctx.lineCap = 'round';

    const [x0, y1] = this.toWorld(0, 0);
    const [x1, y0] = this.toWorld(this.cssWidth, this.cssHeight);
    const step = niceStep(70 / s);
    ctx.strokeStyle = '#e7e7e4';
    ctx.lineWidth = px;
    ctx.beginPath();
    for (let gx = Math.ceil(x0 / step) * step; gx <= x1; gx += step) {
      ctx.moveTo(gx, y0);
      ctx.lineTo(gx, y1);
    }
    for (let gy = Math.ceil(y0 / step) * step; gy <= y1; gy += step) {
      ctx.moveTo(x0, gy);
      ctx.lineTo(x1, gy);
    }
    ctx.stroke();

    for (const p of this.paths) this.drawPath(p, px);
    for (const run of this.runs) if (run.visible) this.drawTrail(run, rowAt(run.t, time), px);
    for (const run of this.runs) if (run.visible) this.drawVehicle(run, rowAt(run.t, time), px);

    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    this.drawScaleBar(step);
  }

  drawPath(p, px) {
    const ctx = this.ctx;
    const goal = p.goal;
    ctx.beginPath();
    goal.points.forEach(([x, y], i) => (i === 0 ? ctx.moveTo(x, y) : ctx.lineTo(x, y)));
    ctx.closePath();
    ctx.fillStyle = goal.dock ? '#8d8d8d' : '#c9c9c9';
    ctx.fill();
    for (const seg of p.segments) {
      ctx.beginPath();
      for (let i = 0; i < seg.x.length; i++) (i === 0 ? ctx.moveTo : ctx.lineTo).call(ctx, seg.x[i], seg.y[i]);
      ctx.strokeStyle = 'rgba(60,60,60,0.16)';
      ctx.lineWidth = 7 * px;
      ctx.setLineDash([]);
      ctx.stroke();
      ctx.strokeStyle = '#3c3c3c';
      ctx.lineWidth = 1.3 * px;
      // Dashed where driven backward, as in the figures of `plot`.
      ctx.setLineDash(seg.direction === 'backward' ? [6 * px, 4 * px] : []);
      ctx.stroke();
      ctx.setLineDash([]);
      // A chevron at mid-segment shows the direction of travel.
      const m = Math.floor(seg.x.length / 2);
      if (m + 1 < seg.x.length) {
        const a = Math.atan2(seg.y[m + 1] - seg.y[m], seg.x[m + 1] - seg.x[m]);
        const size = 9 * px;
        ctx.beginPath();
        ctx.moveTo(seg.x[m] - size * Math.cos(a - 0.5), seg.y[m] - size * Math.sin(a - 0.5));
        ctx.lineTo(seg.x[m], seg.y[m]);
        ctx.lineTo(seg.x[m] - size * Math.cos(a + 0.5), seg.y[m] - size * Math.sin(a + 0.5));
        ctx.lineWidth = 2 * px;
        ctx.stroke();
      }
    }
  }

  drawTrail(run, k, px) {
    const ctx = this.ctx;
    ctx.beginPath();
    let pen = false;
    for (let i = 0; i <= k; i++) {
      const x = run.controlX[i];
      const y = run.controlY[i];
      if (!Number.isFinite(x) || !Number.isFinite(y)) {
        pen = false;
        continue;
      }
      if (pen) ctx.lineTo(x, y);
      else ctx.moveTo(x, y);
      pen = true;
    }
    ctx.strokeStyle = run.colour;
    ctx.lineWidth = 2 * px;
    ctx.stroke();
  }

  drawVehicle(run, k, px) {
    const ctx = this.ctx;
    const p = vehiclePoints(run, k);
    if (![p.rear[0], p.rear[1], p.th1, p.th2].every(Number.isFinite)) return;
    const d = run.drawing;
    const g = run.vehicle;
    const half = d.width / 2;
    const poly = (pts, fill, stroke, width) => {
      ctx.beginPath();
      pts.forEach(([x, y], i) => (i === 0 ? ctx.moveTo(x, y) : ctx.lineTo(x, y)));
      ctx.closePath();
      if (fill) {
        ctx.fillStyle = fill;
        ctx.fill();
      }
      if (stroke) {
        ctx.strokeStyle = stroke;
        ctx.lineWidth = width * px;
        ctx.stroke();
      }
    };
    const track = half - d.wheel_width / 2;
    const r = d.wheel_diameter / 2;
    const w = d.wheel_width / 2;
    const wheel = (centre, heading, side, steer = 0) => {
      const [nx, ny] = unit(heading + HALF_PI);
      poly(box(centre[0] + side * track * nx, centre[1] + side * track * ny, heading + steer, r, r, w), '#262626');
    };

    // Trailer first: a semi-trailer's box lies over the tractor's rear.
    for (const side of [-1, 1]) wheel(p.axle, p.th2, side);
    const trailerFront = [p.axle[0] + d.trailer_front * Math.cos(p.th2), p.axle[1] + d.trailer_front * Math.sin(p.th2)];
    if (d.trailer_front < g.trailer_wheelbase) {
      ctx.beginPath();
      ctx.moveTo(trailerFront[0], trailerFront[1]);
      ctx.lineTo(p.hitch[0], p.hitch[1]);
      ctx.strokeStyle = '#404040';
      ctx.lineWidth = Math.max(2 * px, 0.12);
      ctx.stroke();
    }
    poly(box(p.axle[0], p.axle[1], p.th2, d.trailer_rear, d.trailer_front, half), hexToRgba(run.colour, 0.2), run.colour, 1.5);
    // Axle line across the trailer.
    ctx.beginPath();
    const [n2x, n2y] = unit(p.th2 + HALF_PI);
    ctx.moveTo(p.axle[0] - track * n2x, p.axle[1] - track * n2y);
    ctx.lineTo(p.axle[0] + track * n2x, p.axle[1] + track * n2y);
    ctx.strokeStyle = hexToRgba(run.colour, 0.6);
    ctx.lineWidth = px;
    ctx.stroke();

    for (const side of [-1, 1]) {
      wheel(p.rear, p.th1, side);
      wheel(p.front, p.th1, side, p.steer);
    }
    poly(
      box(p.rear[0], p.rear[1], p.th1, d.tractor_rear, g.tractor_wheelbase + d.tractor_front, half),
      hexToRgba(run.colour, 0.35),
      run.colour,
      1.5,
    );
    // The cab: a darker band at the front of the tractor.
    poly(
      box(p.front[0], p.front[1], p.th1, 0.35 * g.tractor_wheelbase, d.tractor_front * 0.9, half * 0.85),
      hexToRgba(run.colour, 0.45),
    );

    // Hitch on top of everything it joins.
    ctx.beginPath();
    ctx.arc(p.hitch[0], p.hitch[1], Math.max(4 * px, 0.12), 0, 2 * Math.PI);
    ctx.fillStyle = '#ffffff';
    ctx.fill();
    ctx.strokeStyle = '#202020';
    ctx.lineWidth = 1.5 * px;
    ctx.stroke();

    // Control point: a ring with a cross, in the run's colour.
    const [cx, cy] = p.control;
    if (Number.isFinite(cx) && Number.isFinite(cy)) {
      const rr = 6 * px;
      ctx.beginPath();
      ctx.arc(cx, cy, rr, 0, 2 * Math.PI);
      ctx.fillStyle = '#ffffff';
      ctx.fill();
      ctx.strokeStyle = run.colour;
      ctx.lineWidth = 2.5 * px;
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(cx - rr, cy);
      ctx.lineTo(cx + rr, cy);
      ctx.moveTo(cx, cy - rr);
      ctx.lineTo(cx, cy + rr);
      ctx.lineWidth = 1.5 * px;
      ctx.stroke();
    }
  }

  drawScaleBar(step) {
    const ctx = this.ctx;
    const len = step * this.view.scale;
    const x = 14;
    const y = this.cssHeight - 16;
    ctx.strokeStyle = '#333';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, y - 5);
    ctx.lineTo(x, y);
    ctx.lineTo(x + len, y);
    ctx.lineTo(x + len, y - 5);
    ctx.stroke();
    ctx.fillStyle = '#333';
    ctx.font = '12px system-ui, sans-serif';
    ctx.textBaseline = 'bottom';
    const label = `${step} m`;
    const axes = 'x east, y north';
    ctx.fillText(label, x + len + 6, y + 4);
    ctx.fillText(axes, x, y - 8);
    // Kept for the browser test, which checks that no world object lies under the bar.
    this.scaleBarBox = {
      left: x - 1,
      top: y - 8 - ctx.measureText(axes).actualBoundingBoxAscent,
      right: Math.max(x + len + 6 + ctx.measureText(label).width, x + ctx.measureText(axes).width),
      bottom: y + 4,
    };
  }
}
