// node --test: the view data's decoding and decimation (src/data.js). With ITASC_VIEW_DIR set
// (CTest: a fig3 run with its view.html), also the data of a real view.html against its log.csv.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { decodeViewData, decodeChannel, frameAt, maxFramesPerSecond, symmetric6, quad6, ellipse2, FORMAT } from '../src/data.js';

const b64 = (typed) => Buffer.from(typed.buffer, typed.byteOffset, typed.byteLength).toString('base64');

test('decodes f64 and f32 channels frame by frame, NaN kept', () => {
  const t = new Float64Array([0, 0.017, 0.034]);
  const q = new Float64Array([0.1, 0.2, 0.30000000000000004, 0.4, 1 / 3, -2e-300]);
  const s = new Float32Array([1.5, NaN, 2.5]);
  const d = decodeViewData({ format: FORMAT, frames: 3, scene: {}, channels: {
    t: { type: 'f64', width: 1, columns: ['t'], data: b64(t) },
    q: { type: 'f64', width: 2, columns: ['q_a', 'q_b'], data: b64(q) },
    s: { type: 'f32', width: 1, columns: ['s'], data: b64(s) } } });
  assert.equal(d.frames, 3);
  assert.deepEqual(Array.from(d.at('q', 1)), [0.30000000000000004, 0.4]);
  assert.equal(d.at('q', 2)[1], -2e-300);
  assert.ok(Number.isNaN(d.at('s', 1)[0]));
  assert.deepEqual(Array.from(d.column('q', 'q_b')), [0.2, 0.4, -2e-300]);
  assert.equal(d.at('absent', 0), null);
});

test('refuses a channel of the wrong size, an unknown type, a wrong format, times not increasing', () => {
  const one = new Float64Array([1, 2]);
  assert.throws(() => decodeChannel('q', { type: 'f64', width: 3, data: b64(one) }, 1), /16 bytes, expected 1 frames x 3 x 8/);
  assert.throws(() => decodeChannel('q', { type: 'i8', width: 1, data: '' }, 1), /unknown type/);
  assert.throws(() => decodeViewData({ format: 'x', frames: 1, channels: {} }), /format 'x'/);
  const t = new Float64Array([0, 0]);
  assert.throws(() => decodeViewData({ format: FORMAT, frames: 2, channels: {
    t: { type: 'f64', width: 1, data: b64(t) }, q: { type: 'f64', width: 1, data: b64(t) } } }), /not increasing at frame 1/);
});

test('frameAt: the last frame at or before t, clamped', () => {
  const times = [0, 0.5, 1, 1.5];
  assert.equal(frameAt(times, -1), 0);
  assert.equal(frameAt(times, 0), 0);
  assert.equal(frameAt(times, 0.49), 0);
  assert.equal(frameAt(times, 0.5), 1);
  assert.equal(frameAt(times, 1.2), 2);
  assert.equal(frameAt(times, 99), 3);
});

test('maxFramesPerSecond counts per second [k, k + 1)', () => {
  assert.equal(maxFramesPerSecond([0, 0.5, 0.99, 1.0, 1.5]), 3);
});

test('covariance helpers: symmetric 6 x 6, quadratic form, 2-sigma ellipse', () => {
  const up = [];
  for (let a = 0; a < 6; ++a) for (let b = a; b < 6; ++b) up.push(a === b ? a + 1 : 0.1);
  const S = symmetric6(up);
  assert.equal(S[1 * 6 + 4], 0.1);
  assert.equal(S[4 * 6 + 1], 0.1);
  assert.equal(quad6(S, [0, 0, 1, 0, 0, 0]), 3);
  const e = ellipse2(4, 0, 1);
  assert.ok(Math.abs(e.r1 - 4) < 1e-12 && Math.abs(e.r2 - 2) < 1e-12 && Math.abs(e.angle) < 1e-12);
  const r = ellipse2(1, 0, 4);
  assert.ok(Math.abs(r.r1 - 4) < 1e-12 && Math.abs(Math.abs(r.angle) - Math.PI / 2) < 1e-12);
});

// --- a real view.html -------------------------------------------------------------------------
const dir = process.env.ITASC_VIEW_DIR;
export function viewDataOf(html) {
  const m = html.match(/<script type="application\/json" id="itasc-data">([\s\S]*?)<\/script>/);
  assert.ok(m, 'view.html has the data element');
  return decodeViewData(m[1]);
}
function csv(file) {
  const lines = fs.readFileSync(file, 'utf8').trimEnd().split('\n');
  const header = lines[0].split(',');
  return { header, rows: lines.slice(1).map((l) => l.split(',')) };
}

test('a real view.html: its data equals log.csv at the kept rows, decimated by the rule', { skip: !dir && 'ITASC_VIEW_DIR not set' }, () => {
  const d = viewDataOf(fs.readFileSync(path.join(dir, 'view.html'), 'utf8'));
  const log = csv(path.join(dir, 'log.csv'));
  const rate = d.scene.frame_rate_hz;
  assert.equal(rate, 60);
  // The rule (io/row_decimator.hpp), written again: the first row of every period 1/rate.
  const expected = [];
  let last = -Infinity;
  for (const r of log.rows) {
    const bin = Math.floor(Number(r[0]) * rate + 1e-9);
    if (bin > last) { expected.push(Number(r[0])); last = bin; }
  }
  assert.deepEqual(Array.from(d.times), expected);
  assert.ok(maxFramesPerSecond(d.times) <= 60, `at most 60 frames per simulated second, got ${maxFramesPerSecond(d.times)}`);
  assert.equal(d.times[0], 0);
  assert.ok(d.times[d.frames - 1] >= Number(log.rows[log.rows.length - 1][0]) - 1 / rate);
  // Values: q exactly (f64), estimates to float precision (f32).
  const byT = new Map(log.rows.map((r) => [Number(r[0]), r]));
  const qcols = d.ch.q.columns.map((c) => log.header.indexOf(c));
  const ecols = d.ch.est.columns.map((c) => log.header.indexOf(c));
  for (let i = 0; i < d.frames; ++i) {
    const row = byT.get(d.times[i]);
    assert.ok(row, `frame ${i}: t = ${d.times[i]} is a row of log.csv`);
    qcols.forEach((k, j) => assert.equal(d.at('q', i)[j], Number(row[k])));
    ecols.forEach((k, j) => assert.equal(d.at('est', i)[j], Math.fround(Number(row[k]))));
  }
});
