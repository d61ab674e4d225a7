// The view data inlined by `itasc view` (apps/itasc/view.cpp): decoding and look-ups. No three.js
// here: node --test runs this module as it is (test/data.test.mjs).
//
// The data is JSON: {format, scene, frames, channels: {name: {type: 'f64'|'f32', width, columns,
// data: base64 of little-endian values, frame after frame}}}. An empty field of the logs is NaN.

export const FORMAT = 'itasc-view-data 1';

// Feature health, in the states of the loop-failure issue (code = index).
export const HEALTH = ['ok', 'degraded', 'dropped', 're-acquiring', 'held'];
export const HEALTH_COLOURS = ['#2ca02c', '#ff9f1c', '#d62728', '#17becf', '#9467bd'];

function bytesFromBase64(b64) {
  const s = atob(b64);
  const u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) u[i] = s.charCodeAt(i);
  return u;
}

/** Decodes one channel: a typed array of frames * width values. Throws on a size mismatch. */
export function decodeChannel(name, ch, frames) {
  const bytes = bytesFromBase64(ch.data);
  const size = ch.type === 'f64' ? 8 : ch.type === 'f32' ? 4 : 0;
  if (!size) throw new Error(`channel ${name}: unknown type '${ch.type}'`);
  if (bytes.length !== frames * ch.width * size)
    throw new Error(`channel ${name}: ${bytes.length} bytes, expected ${frames} frames x ${ch.width} x ${size}`);
  if (ch.columns && ch.columns.length !== ch.width)
    throw new Error(`channel ${name}: ${ch.columns.length} column names for width ${ch.width}`);
  const values = ch.type === 'f64' ? new Float64Array(bytes.buffer) : new Float32Array(bytes.buffer);
  return { width: ch.width, columns: ch.columns || [], values };
}

/** The whole data set: {scene, frames, times, ch: {name: {width, columns, values}}, at(name, i)}. */
export function decodeViewData(json) {
  const d = typeof json === 'string' ? JSON.parse(json) : json;
  if (d.format !== FORMAT) throw new Error(`view data: format '${d.format}', expected '${FORMAT}'`);
  const frames = d.frames;
  if (!(Number.isInteger(frames) && frames > 0)) throw new Error(`view data: ${frames} frames`);
  const ch = {};
  for (const [name, c] of Object.entries(d.channels)) ch[name] = decodeChannel(name, c, frames);
  if (!ch.t || !ch.q) throw new Error('view data: no t or q channel');
  const times = ch.t.values;
  for (let i = 1; i < frames; ++i)
    if (!(times[i] > times[i - 1])) throw new Error(`view data: times not increasing at frame ${i}`);
  return {
    scene: d.scene,
    frames,
    times,
    ch,
    healthSource: d.health_source || 'derived',
    has: (name) => name in ch,
    /** Values of channel `name` at frame i (a view, no copy), or null if absent. */
    at(name, i) {
      const c = ch[name];
      return c ? c.values.subarray(i * c.width, (i + 1) * c.width) : null;
    },
    /** Column `col` of channel `name` over all frames (a copy). */
    column(name, col) {
      const c = ch[name];
      const k = c.columns.indexOf(col);
      if (k < 0) return null;
      const out = new Float64Array(frames);
      for (let i = 0; i < frames; ++i) out[i] = c.values[i * c.width + k];
      return out;
    },
  };
}

/** Index of the last frame at or before t (0 before the first). */
export function frameAt(times, t) {
  let lo = 0, hi = times.length - 1;
  if (!(t >= times[0])) return 0;
  if (t >= times[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  return lo;
}

/** The largest number of frames in any second [k, k + 1) of simulated time. */
export function maxFramesPerSecond(times) {
  const counts = new Map();
  for (const t of times) {
    const k = Math.floor(t + 1e-9);
    counts.set(k, (counts.get(k) || 0) + 1);
  }
  return Math.max(...counts.values());
}

/** A 6 x 6 symmetric matrix (row-major array of 36) from its 21 upper-triangle entries. */
export function symmetric6(upper) {
  const m = new Float64Array(36);
  let k = 0;
  for (let a = 0; a < 6; ++a)
    for (let b = a; b < 6; ++b) { m[a * 6 + b] = upper[k]; m[b * 6 + a] = upper[k]; ++k; }
  return m;
}

/** a^T S b for 6-vectors and a row-major 6 x 6 S. */
export function quad6(S, a, b = a) {
  let s = 0;
  for (let i = 0; i < 6; ++i) for (let j = 0; j < 6; ++j) s += a[i] * S[i * 6 + j] * b[j];
  return s;
}

/** The 2-sigma ellipse of a 2 x 2 covariance [[a, b], [b, c]]: semi-axes and the first axis' angle. */
export function ellipse2(a, b, c, k = 2) {
  const tr = a + c, det = a * c - b * b;
  const disc = Math.sqrt(Math.max(0, tr * tr / 4 - det));
  const l1 = Math.max(0, tr / 2 + disc), l2 = Math.max(0, tr / 2 - disc);
  const angle = 0.5 * Math.atan2(2 * b, a - c);
  return { r1: k * Math.sqrt(l1), r2: k * Math.sqrt(l2), angle };
}
