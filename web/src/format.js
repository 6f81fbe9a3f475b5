// Number formatting shared by the tables, readouts and chart cursors: three
// significant digits, which shows a sub-millimetre final error and a half-metre
// peak alike, and no locale (a report must read the same everywhere).

export function formatNumber(v) {
  if (v === null || v === undefined || !Number.isFinite(v)) return '-';
  const a = Math.abs(v);
  if (a === 0) return '0';
  if (a >= 1000) return v.toFixed(0);
  if (a >= 100) return v.toFixed(1);
  if (a < 0.001) return v.toExponential(1);
  return v.toPrecision(3);
}

export function formatTime(t) {
  return Number.isFinite(t) ? t.toFixed(2) : '-';
}
