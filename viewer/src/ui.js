// The page's controls: title and legend, layer switches, the timeline (play, pause, speed,
// scrub) and the small plot of the estimates against time, its cursor in step with the replay.
import { HEALTH, HEALTH_COLOURS } from './data.js';

const CSS = `
html,body{margin:0;height:100%;overflow:hidden;font:13px/1.35 system-ui,-apple-system,"Segoe UI",sans-serif;color:#1d2430;background:#f4f5f7}
canvas{display:block}
.panel{position:absolute;background:rgba(255,255,255,.92);border:1px solid #d0d4da;border-radius:6px;padding:8px 10px;box-shadow:0 1px 3px rgba(0,0,0,.08)}
#info{left:10px;top:10px;max-width:400px}
#info h1{font-size:14px;margin:0 0 4px}
#info .sub{color:#5a6472;font-size:12px}
.chip{display:inline-block;width:10px;height:10px;border-radius:50%;margin:0 4px 0 8px;vertical-align:-1px}
.sw{display:inline-block;width:18px;height:8px;margin:0 4px 0 0;vertical-align:0}
#layers{right:10px;top:10px}
#layers label{display:block;white-space:nowrap}
#timeline{left:10px;right:10px;bottom:10px;display:flex;gap:10px;align-items:center}
#timeline input[type=range]{flex:1}
#timeline button{min-width:64px}
#clock{font-variant-numeric:tabular-nums;min-width:150px;text-align:right}
#plot{right:10px;bottom:58px;padding:4px}
#health div{white-space:nowrap}
`;

export function buildUi({ data, meta, layers, hasTruth, times, frames, onSeek }) {
  const style = document.createElement('style');
  style.textContent = CSS;
  document.head.appendChild(style);
  const el = (tag, attrs = {}, html = '') => {
    const e = document.createElement(tag);
    Object.assign(e, attrs);
    if (html) e.innerHTML = html;
    return e;
  };
  const esc = (s) => String(s).replace(/[&<>]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;' }[c]));

  // --- info and legend ---
  const info = el('div', { id: 'info', className: 'panel' });
  const T = times[frames - 1];
  info.innerHTML = `<h1>${esc(meta.task)}</h1>
    <div class="sub">${esc(meta.robot.name)} · ${frames} frames over ${T.toFixed(2)} s (of ${data.scene.dt_s * 1000} ms cycles)</div>
    <div class="sub">${hasTruth ? '<span class="sw" style="background:#6a8f6a"></span>true surfaces ' : 'no truth in this log: estimates only '}
    <span class="sw" style="background:#e08a1e;opacity:.6"></span>estimated, ±2σ</div>
    <div class="sub">${data.has('dspot') ? '<span class="sw" style="border-top:2px dashed #303030;height:0"></span>desired spot path ' : ''}
    <span class="sw" style="border-top:2px solid #1f5fbf;height:0"></span>${data.has('spot') ? 'actual (the true spot)' : 'spot of the model (no truth)'}
    <span class="sw" style="border-top:3px solid #ff2020;height:0"></span>beam</div>
    <div id="health"></div>
    <div class="sub">feature health: ${HEALTH.map((h, k) => `<span class="chip" style="background:${HEALTH_COLOURS[k]}"></span>${h}`).join('')}
    ${data.healthSource === 'derived' ? '<br>(derived from the readings and the cycle health: this log has no per-feature health)' : ''}</div>`;
  document.body.appendChild(info);
  const healthBox = info.querySelector('#health');

  // --- layers ---
  const lay = el('div', { id: 'layers', className: 'panel' });
  const boxes = {};
  for (const [name, g] of Object.entries(layers)) {
    if (name === 'true surfaces' && !hasTruth) continue;
    const lab = el('label');
    const cb = el('input', { type: 'checkbox', checked: g.visible });
    cb.addEventListener('change', () => { g.visible = cb.checked; onSeek(current); });
    lab.append(cb, ' ' + name);
    lay.appendChild(lab);
    boxes[name] = cb;
  }
  document.body.appendChild(lay);

  // --- timeline ---
  const tl = el('div', { id: 'timeline', className: 'panel' });
  const play = el('button', { textContent: 'play' });
  const speed = el('select');
  for (const s of [0.1, 0.25, 0.5, 1, 2, 4]) speed.appendChild(el('option', { value: s, textContent: `${s}x`, selected: s === 1 }));
  const scrub = el('input', { type: 'range', min: 0, max: frames - 1, step: 1, value: 0 });
  const clock = el('span', { id: 'clock' });
  tl.append(play, speed, scrub, clock);
  document.body.appendChild(tl);
  let playing = false, current = 0;
  const setPlaying = (p) => { playing = p; play.textContent = p ? 'pause' : 'play'; };
  play.addEventListener('click', () => {
    if (!playing && current >= frames - 1) onSeek(0);
    setPlaying(!playing);
  });
  scrub.addEventListener('input', () => { setPlaying(false); onSeek(Number(scrub.value)); });
  window.addEventListener('keydown', (e) => { if (e.code === 'Space') { e.preventDefault(); play.click(); } });

  // --- the estimates' plot: one row per estimated coordinate ---
  const est = meta.uncertainty.filter((u) => u.estimated && data.has('est'));
  const rowH = 46, W = 344, H = Math.max(1, est.length) * rowH + 14;
  const plotBox = el('div', { id: 'plot', className: 'panel' });
  const cv = el('canvas', { width: W * 2, height: H * 2 });
  cv.style.width = `${W}px`;
  cv.style.height = `${H}px`;
  plotBox.appendChild(cv);
  if (est.length) document.body.appendChild(plotBox);
  const ctx = cv.getContext('2d', { willReadFrequently: true });  // a CPU canvas: no GPU raster of its paths (slow in SwiftShader)
  const series = est.map((u) => {
    const k = (u.unit === 'rad') ? 180 / Math.PI : 1;
    const e = data.column('est', `est_${u.name}`), s = data.column('sigma', `sigma_${u.name}`);
    const t = data.has('true') ? data.column('true', `true_${u.name}`) : null;
    let lo = Infinity, hi = -Infinity;
    for (let i = 0; i < frames; ++i) {
      for (const v of [e[i] - 2 * s[i], e[i] + 2 * s[i], t ? t[i] : NaN])
        if (Number.isFinite(v)) { lo = Math.min(lo, v * k); hi = Math.max(hi, v * k); }
    }
    // The band can start wide: clip the scale to the estimate's and truth's range plus a margin.
    let elo = Infinity, ehi = -Infinity;
    for (let i = 0; i < frames; ++i) for (const v of [e[i], t ? t[i] : NaN])
      if (Number.isFinite(v)) { elo = Math.min(elo, v * k); ehi = Math.max(ehi, v * k); }
    const m = Math.max(0.25 * (ehi - elo), 1e-6);
    return { u, k, e, s, t, lo: Math.max(lo, elo - m), hi: Math.min(hi, ehi + m), unit: u.unit === 'rad' ? '°' : 'm' };
  });
  const t0 = times[0], t1 = times[frames - 1];
  const X = (t) => 84 + ((t - t0) / Math.max(t1 - t0, 1e-9)) * (W - 92);
  function drawPlot(i) {
    if (!est.length) return;
    ctx.setTransform(2, 0, 0, 2, 0, 0);
    ctx.clearRect(0, 0, W, H);
    ctx.font = '11px system-ui,sans-serif';
    series.forEach((sr, r) => {
      const y0 = r * rowH + 4, h = rowH - 8;
      const Y = (v) => y0 + h - ((v * sr.k - sr.lo) / Math.max(sr.hi - sr.lo, 1e-12)) * h;
      ctx.save();
      ctx.beginPath();
      ctx.rect(84, y0, W - 92, h);
      ctx.clip();
      ctx.fillStyle = 'rgba(224,138,30,0.22)';
      ctx.beginPath();
      for (let j = 0; j < frames; ++j) ctx.lineTo(X(times[j]), Y(sr.e[j] + 2 * sr.s[j]));
      for (let j = frames - 1; j >= 0; --j) ctx.lineTo(X(times[j]), Y(sr.e[j] - 2 * sr.s[j]));
      ctx.fill();
      if (sr.t) {
        ctx.strokeStyle = '#3d6b3d';
        ctx.setLineDash([4, 3]);
        ctx.beginPath();
        for (let j = 0; j < frames; ++j) ctx.lineTo(X(times[j]), Y(sr.t[j]));
        ctx.stroke();
        ctx.setLineDash([]);
      }
      ctx.strokeStyle = '#c06a00';
      ctx.lineWidth = 1.4;
      ctx.beginPath();
      for (let j = 0; j < frames; ++j) ctx.lineTo(X(times[j]), Y(sr.e[j]));
      ctx.stroke();
      ctx.restore();
      ctx.strokeStyle = '#c8ccd2';
      ctx.strokeRect(84, y0, W - 92, h);
      ctx.fillStyle = '#1d2430';
      ctx.fillText(sr.u.name, 2, y0 + 12);
      ctx.fillStyle = '#5a6472';
      const f = (v) => (Math.abs(v) >= 100 ? v.toFixed(0) : v.toFixed(3));
      ctx.fillText(`${f(sr.e[i] * sr.k)} ${sr.unit}`, 2, y0 + 25);
      const s2 = 2 * sr.s[i] * sr.k;
      ctx.fillText(`±${Math.abs(s2) >= 0.01 ? f(s2) : s2.toPrecision(2)} (2σ)`, 2, y0 + 37);
    });
    ctx.fillStyle = '#5a6472';
    ctx.fillText(`${t0.toFixed(0)} s`, 84, H - 2);
    ctx.fillText(`${t1.toFixed(0)} s`, W - 30, H - 2);
    ctx.fillText(`estimate, ±2σ${hasTruth ? ', true (dashed)' : ''}`, 120, H - 2);
    const x = X(times[i]);
    ctx.strokeStyle = '#d62728';
    ctx.beginPath();
    ctx.moveTo(x, 2);
    ctx.lineTo(x, H - 12);
    ctx.stroke();
  }

  function setClock(t) { clock.textContent = `t = ${t.toFixed(3)} s / ${T.toFixed(3)} s`; }
  return {
    playing: () => playing,
    pause: () => setPlaying(false),
    speed: () => Number(speed.value),
    setClock,
    syncLayers() { for (const [n, cb] of Object.entries(boxes)) cb.checked = layers[n].visible; },
    update(i) {
      current = i;
      scrub.value = i;
      setClock(times[i]);
      const h = data.at('health', i);
      healthBox.innerHTML = meta.features.map((f, k) => {
        const c = h ? h[k] : 0;
        return `<div><span class="chip" style="background:${HEALTH_COLOURS[c]}"></span>${esc(f.name)} (${esc(f.type)}): ${HEALTH[c]}</div>`;
      }).join('');
      drawPlot(i);
    },
  };
}
