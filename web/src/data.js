// Reads the runs that `hitchpilot report` embedded in the page (the
// <script type="application/json" id="hp-data"> element) and turns their
// compact columns back into numbers. The format is written by
// src/io/report_html.cpp (encode_column); both sides must agree.

export const DATA_FORMAT = 'hitchpilot-report/1';

// Colour-blind-safe palette (Okabe and Ito), the same order as `plot`'s.
export const RUN_COLOURS = ['#0072B2', '#D55E00', '#009E73', '#CC79A7', '#E69F00', '#56B4E9', '#000000', '#F0E442'];

const ALPHABET = 'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_';
const DIGIT = new Int8Array(128).fill(-1);
for (let i = 0; i < ALPHABET.length; i++) DIGIT[ALPHABET.charCodeAt(i)] = i;

/**
 * Decodes one column: zig-zag coded differences of integers, in 5-bit groups
 * (least significant first), one base64url character per group, + 32 while
 * more groups follow. Arithmetic stays in doubles, exact below 2^53, because
 * 32-bit bit operations would wrap for large coordinates. `count`, when
 * given, is the number of values the text must hold.
 */
export function decodeColumn(text, scale, count) {
  const out = [];
  let value = 0;
  let z = 0;
  let weight = 1;
  for (let k = 0; k < text.length; k++) {
    const code = text.charCodeAt(k);
    const digit = code < 128 ? DIGIT[code] : -1;
    if (digit < 0) throw new Error(`unexpected character ${JSON.stringify(text[k])} at ${k}`);
    z += (digit & 31) * weight;
    if (digit >= 32) {
      weight *= 32;
      continue;
    }
    value += z % 2 === 0 ? z / 2 : -(z + 1) / 2;
    out.push(value / scale);
    z = 0;
    weight = 1;
  }
  if (count !== undefined && out.length !== count) throw new Error(`${out.length} values where ${count} were expected`);
  return Float64Array.from(out);
}

function column(run, name) {
  const c = run.columns[name];
  if (!c) throw new Error(`run "${run.label}": column ${name} missing`);
  const values = decodeColumn(c.data, c.scale, run.rows);
  for (const i of c.non_finite || []) values[i] = NaN;
  return values;
}

/** Index of the last row at or before t (0 before the first). */
export function rowAt(times, t) {
  let lo = 0;
  let hi = times.length - 1;
  if (!(t > times[0])) return 0;
  if (t >= times[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

/** Parses and decodes the embedded data; throws with a readable message. */
export function loadReport(doc) {
  const element = doc.getElementById('hp-data');
  if (!element) throw new Error('this page has no embedded run data (#hp-data)');
  const data = JSON.parse(element.textContent);
  if (data.format !== DATA_FORMAT) throw new Error(`data format "${data.format}", this viewer reads "${DATA_FORMAT}"`);
  const runs = data.runs.map((raw, index) => {
    const t = column(raw, 't');
    const run = {
      index,
      label: raw.label,
      dir: raw.dir,
      colour: RUN_COLOURS[index % RUN_COLOURS.length],
      summary: raw.summary,
      vehicle: raw.vehicle,
      drawing: raw.drawing,
      rows: raw.rows,
      t,
      x: column(raw, 'x'),
      y: column(raw, 'y'),
      heading: column(raw, 'heading'),
      articulation: column(raw, 'articulation'),
      steer: column(raw, 'steer'),
      speed: column(raw, 'speed'),
      lateral: column(raw, 'lateral_error'),
      headingError: column(raw, 'heading_error'),
      steerCommand: column(raw, 'steer_command'),
      speedCommand: column(raw, 'speed_command'),
      articulationTarget: column(raw, 'articulation_target'),
      controlX: column(raw, 'control_x'),
      controlY: column(raw, 'control_y'),
      path: raw.path.map((seg) => ({
        direction: seg.direction,
        startHeading: seg.start_heading,
        endHeading: seg.end_heading,
        x: decodeColumn(seg.x, seg.scale),
        y: decodeColumn(seg.y, seg.scale),
      })),
      visible: true,
    };
    // Runs of one mode as time intervals; each lasts until the next begins.
    run.modes = raw.modes.map(([start, mode], k) => {
      const next = k + 1 < raw.modes.length ? raw.modes[k + 1][0] : raw.rows - 1;
      return { start, end: next, mode, t0: t[start], t1: t[next] };
    });
    run.tEnd = t[t.length - 1];
    return run;
  });
  return { title: data.title, generator: data.generator, runs };
}
