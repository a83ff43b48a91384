// SPDX-License-Identifier: MIT
// droplab live: draws what the server streams (no physics here: the wave
// profile, the droplet, the bath level and the statistics all come from the
// C model on the host).  Offline copies (droplab live --export) carry a
// recording in <script id="recording"> and play it the same way.
'use strict';
(function () {
  const COLORS = { wave: '#9ecae1', waveLine: '#08519c', drop: '#d62728', bath: '#888888',
    axis: '#222222', grid: '#e6e6e6', series: '#1f77b4', fit: '#d62728' };
  const $ = (id) => document.getElementById(id);
  const state = { config: null, frame: null, stats: null, missed: 0, frames: 0, token: '' };
  window.droplab = state; // for the tests and the curious: what was drawn last

  // ---- drawing helpers ----------------------------------------------------
  function niceTicks(lo, hi, n) {
    const span = hi - lo;
    if (!(span > 0)) return [lo];
    const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => span / s <= n) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(v);
    return out;
  }
  function fmt(v) {
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(1);
    return String(Math.round(v * 1000) / 1000);
  }
  // A plot frame: axes with ticks and labels; returns the data -> pixel maps.
  function axes(ctx, c, xlo, xhi, ylo, yhi, xlabel, ylabel) {
    const W = c.width, H = c.height, l = 62, r = 10, t = 10, b = 42;
    const w = W - l - r, h = H - t - b;
    c.dataset.plot = [l, t, w, h].join(',');
    const X = (x) => l + (x - xlo) / (xhi - xlo) * w;
    const Y = (y) => t + h - (y - ylo) / (yhi - ylo) * h;
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, W, H);
    ctx.font = '12px sans-serif';
    ctx.lineWidth = 1;
    ctx.strokeStyle = COLORS.grid;
    ctx.fillStyle = COLORS.axis;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const v of niceTicks(xlo, xhi, 6)) {
      const px = Math.round(X(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(px, t); ctx.lineTo(px, t + h); ctx.stroke();
      ctx.fillText(fmt(v), px, t + h + 4);
    }
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const v of niceTicks(ylo, yhi, 5)) {
      const py = Math.round(Y(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(l, py); ctx.lineTo(l + w, py); ctx.stroke();
      ctx.fillText(fmt(v), l - 4, py);
    }
    ctx.strokeStyle = COLORS.axis;
    ctx.strokeRect(l + 0.5, t + 0.5, w, h);
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.fillText(xlabel, l + w / 2, H - 2);
    ctx.save();
    ctx.translate(12, t + h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    ctx.fillText(ylabel, 0, 0);
    ctx.restore();
    return { X, Y, l, t, w, h };
  }
  function clip(ctx, m) {
    ctx.save();
    ctx.beginPath();
    ctx.rect(m.l + 1, m.t + 1, m.w - 1, m.h - 1);
    ctx.clip();
  }

  // ---- the side view: wave, bath level, droplet ---------------------------
  function drawSide(f, cfg) {
    const c = $('side'), ctx = c.getContext('2d');
    const n = f.psi.length, span = (n - 1) * f.wdx;
    const lam = cfg.lambda_mm, Ymm = cfg.Y_mm;
    // axes in mm: x along the channel, heights above the bath's rest level
    const m = axes(ctx, c, f.wx0 * lam, (f.wx0 + span) * lam, f.ylo * Ymm, f.yhi * Ymm,
      'x (mm) along the channel', 'height (mm)');
    const X = (x) => m.X(x * lam), Y = (y) => m.Y(y * Ymm);
    clip(ctx, m);
    // the bath's own motion: its level, dashed
    ctx.strokeStyle = COLORS.bath;
    ctx.setLineDash([6, 4]);
    ctx.beginPath(); ctx.moveTo(m.l, Y(f.bath)); ctx.lineTo(m.l + m.w, Y(f.bath)); ctx.stroke();
    ctx.setLineDash([]);
    // the surface Psi(x, t): filled below, its line on top
    ctx.beginPath();
    ctx.moveTo(X(f.wx0), m.t + m.h);
    for (let i = 0; i < n; i++) ctx.lineTo(X(f.wx0 + i * f.wdx), Y(f.psi[i]));
    ctx.lineTo(X(f.wx0 + span), m.t + m.h);
    ctx.closePath();
    ctx.fillStyle = COLORS.wave;
    ctx.fill();
    ctx.beginPath();
    for (let i = 0; i < n; i++) ctx.lineTo(X(f.wx0 + i * f.wdx), Y(f.psi[i]));
    ctx.strokeStyle = COLORS.waveLine;
    ctx.lineWidth = 2;
    ctx.stroke();
    ctx.lineWidth = 1;
    // the droplet, to scale on both axes (an ellipse when heights are exaggerated)
    const rx = Math.max(2, m.w * (cfg.R_mm / lam) / span);
    const ry = Math.max(2, m.h * cfg.R_star / (f.yhi - f.ylo));
    ctx.beginPath();
    ctx.ellipse(X(f.x), Y(f.y), rx, ry, 0, 0, 2 * Math.PI);
    ctx.fillStyle = COLORS.drop;
    ctx.fill();
    ctx.restore();
    const pxPerMmX = m.w / (span * lam), pxPerMmY = m.h / ((f.yhi - f.ylo) * Ymm);
    $('side-caption').textContent = 'side view: the surface \u03a8(x, t) around the droplet, ' +
      'the bath\u2019s own level dashed; heights exaggerated \u00d7' +
      (pxPerMmY / pxPerMmX).toFixed(1) + ' against x; t = ' + f.t_s.toFixed(3) + ' s';
    return { X, Y, rx, ry };
  }

  function drawTop(f, cfg) {
    const c = $('top'), ctx = c.getContext('2d'), W = c.width, H = c.height;
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, W, H);
    const R = cfg.channel_r_mm, hw = cfg.channel_w_mm / 2, scale = (W / 2 - 24) / (R + hw);
    const cx = W / 2, cy = H / 2;
    ctx.beginPath();
    ctx.arc(cx, cy, (R + hw) * scale, 0, 2 * Math.PI);
    ctx.arc(cx, cy, (R - hw) * scale, 0, 2 * Math.PI, true);
    ctx.fillStyle = COLORS.wave;
    ctx.fill('evenodd');
    ctx.strokeStyle = COLORS.axis;
    ctx.stroke();
    const a = f.angle;
    ctx.beginPath();
    ctx.arc(cx + R * scale * Math.cos(a), cy - R * scale * Math.sin(a), 5, 0, 2 * Math.PI);
    ctx.fillStyle = COLORS.drop;
    ctx.fill();
    ctx.fillStyle = COLORS.axis;
    ctx.font = '12px sans-serif';
    ctx.textAlign = 'center';
    ctx.fillText('channel radius ' + R + ' mm, width ' + cfg.channel_w_mm + ' mm', cx, H - 8);
    ctx.fillText('angle ' + (a * 180 / Math.PI).toFixed(1) + '\u00b0', cx, cy);
  }

  function line(ctx, m, pts, color) {
    ctx.beginPath();
    pts.forEach((p, i) => (i ? ctx.lineTo(m.X(p[0]), m.Y(p[1])) : ctx.moveTo(m.X(p[0]), m.Y(p[1]))));
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.5;
    ctx.stroke();
    ctx.lineWidth = 1;
  }
  function range(vals, pad) {
    let lo = Math.min(...vals), hi = Math.max(...vals);
    if (!isFinite(lo) || !isFinite(hi)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12) { lo -= 1; hi += 1; }
    const p = (hi - lo) * pad;
    return [lo - p, hi + p];
  }

  function drawStats(s) {
    // x(t)
    let c = $('xt'), ctx = c.getContext('2d');
    const xt = s.xt.length ? s.xt : [[0, 0]];
    const [t0, t1] = range(xt.map((p) => p[0]), 0);
    const [x0, x1] = range(xt.map((p) => p[1]), 0.05);
    let m = axes(ctx, c, t0, t1, x0, x1, 't (s)', 'x (mm)');
    clip(ctx, m); line(ctx, m, xt, COLORS.series); ctx.restore();
    // the velocity histogram as a density, with the fitted normal
    c = $('hist'); ctx = c.getContext('2d');
    const nb = s.hist.counts.length, w = (s.hist.hi - s.hist.lo) / nb;
    const total = s.hist.counts.reduce((a, b) => a + b, 0);
    const dens = s.hist.counts.map((k) => (total ? k / (total * w) : 0));
    const pdf = (v) => Math.exp(-0.5 * Math.pow((v - s.mean) / s.sd, 2)) / (s.sd * Math.sqrt(2 * Math.PI));
    const peak = Math.max(1e-3, ...dens, s.sd > 0 ? pdf(s.mean) : 0);
    m = axes(ctx, c, s.hist.lo, s.hist.hi, 0, peak * 1.1, 'v (cm/s)', 'probability density (s/cm)');
    clip(ctx, m);
    ctx.fillStyle = COLORS.wave;
    dens.forEach((d, i) => {
      const a = m.X(s.hist.lo + i * w), b = m.X(s.hist.lo + (i + 1) * w);
      ctx.fillRect(a, m.Y(d), b - a - 1, m.Y(0) - m.Y(d));
    });
    if (s.sd > 0) {
      const pts = [];
      for (let i = 0; i <= 120; i++) { const v = s.hist.lo + i * (s.hist.hi - s.hist.lo) / 120; pts.push([v, pdf(v)]); }
      line(ctx, m, pts, COLORS.fit);
    }
    ctx.restore();
    $('hist-caption').textContent = 'velocity histogram (' + s.n + ' samples at 30 Hz), normal fit: mean ' +
      (s.mean == null ? '-' : s.mean.toFixed(2)) + ' cm/s, sd ' + (s.sd == null ? '-' : s.sd.toFixed(2)) + ' cm/s' +
      (state.frame && state.frame.numerics ? ' (' + state.frame.numerics + ')' : '');
    // d(t)
    c = $('dt'); ctx = c.getContext('2d');
    const dt = s.dt.length ? s.dt : [[0, 0]];
    const [a0, a1] = range(dt.map((p) => p[0]), 0);
    const [d0, d1] = range(dt.map((p) => p[1]).concat([0]), 0.05);
    m = axes(ctx, c, a0, a1, d0, d1, 't (s)', 'd (mm\u00b2/s)');
    clip(ctx, m); line(ctx, m, dt, COLORS.series); ctx.restore();
    $('dt-caption').textContent = 'd(t) = \u03c3\u00b2(t)/(2t) over ' + s.windows + ' windows of this run';
  }

  // ---- what arrives ---------------------------------------------------------
  let pending = false;
  function schedule() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      if (state.frame && state.config) {
        state.drawn = state.frame;
        state.sideMap = drawSide(state.frame, state.config);
        drawTop(state.frame, state.config);
        showFrameText(state.frame);
      }
      if (state.stats) { drawStats(state.stats); state.statsDrawn = state.stats; }
    });
  }
  function showFrameText(f) {
    $('driven').hidden = f.driven == null;
    if (f.driven != null) $('driven').textContent = 'driven by shaker: \u03b3/\u03b3F = ' + f.driven.toFixed(3);
    $('notice').textContent = f.notice || '';
    const g = $('gamma-value');
    if (document.activeElement !== g && document.activeElement !== $('gamma-range')) {
      g.value = f.gamma.toFixed(3);
      $('gamma-range').value = f.gamma;
    }
    $('pause').textContent = f.paused ? 'run' : 'pause';
    if (document.activeElement !== $('speed')) $('speed').value = f.speed;
    if (document.activeElement !== $('scene')) $('scene').value = f.scene;
    $('status').textContent = (state.offline ? 'recorded run' : 'live') + ': ' + f.scene + ', \u03b3/\u03b3F = ' +
      f.gamma.toFixed(3) + ', f = ' + f.f_hz + ' Hz, ' + f.speed + (f.paused ? ' (paused)' : '') +
      ', frames ' + state.frames + (state.missed ? ', missed ' + state.missed : '');
  }
  function onConfig(cfg) {
    state.config = cfg;
    for (const id of ['gamma-range', 'gamma-value']) {
      $(id).min = cfg.gamma_min;
      $(id).max = cfg.gamma_max;
    }
    const sel = $('scene');
    sel.textContent = '';
    for (const s of cfg.scenes) {
      const o = document.createElement('option');
      o.value = s.name; o.textContent = s.label;
      sel.appendChild(o);
    }
    $('speed').querySelector('option[value=strobe]').textContent =
      'strobe-matched (strobe at f/2 \u2212 ' + cfg.strobe_hz + ' Hz)';
    schedule();
  }
  function onFrame(f) {
    state.frame = f;
    state.frames++;
    state.missed += f.missed || 0;
    schedule();
  }
  function onStats(s) { state.stats = s; schedule(); }

  // ---- controls (the presenter's token in the URL's #token=...) -------------
  function send(fields) {
    if (!state.token || state.offline) return Promise.resolve(null);
    const body = new URLSearchParams(fields).toString();
    return fetch('/api/control', { method: 'POST', body,
      headers: { 'Content-Type': 'application/x-www-form-urlencoded', 'X-Droplab-Token': state.token } })
      .then((r) => r.json().then((j) => { if (!r.ok) $('notice').textContent = j.error; return j; }))
      .catch((e) => { $('notice').textContent = String(e); });
  }
  function wireControls() {
    const canControl = !!state.token && !state.offline;
    $('controls').classList.toggle('disabled', !canControl);
    $('viewer-note').hidden = canControl;
    if (state.offline) $('viewer-note').textContent = 'a recorded run (droplab live --export)';
    for (const el of $('controls').querySelectorAll('input, select, button')) el.disabled = !canControl && el.id !== 'x0';
    $('gamma-range').addEventListener('input', (e) => { $('gamma-value').value = Number(e.target.value).toFixed(3); });
    $('gamma-range').addEventListener('change', (e) => send({ gamma: e.target.value }));
    $('gamma-value').addEventListener('change', (e) => send({ gamma: e.target.value }));
    $('restart').addEventListener('click', () => send({ restart: $('x0').value }));
    $('random').addEventListener('click', () => send({ restart: 'random' }));
    $('pause').addEventListener('click', () => send({ pause: state.frame && state.frame.paused ? '0' : '1' }));
    $('speed').addEventListener('change', (e) => send({ speed: e.target.value }));
    $('scene').addEventListener('change', (e) => send({ scene: e.target.value }));
  }
  state.send = send;

  // ---- live or recorded -------------------------------------------------------
  const rec = document.getElementById('recording');
  const m = /[#&]token=([0-9a-f]{32})/.exec(location.hash);
  if (m) state.token = m[1];
  if (rec) {
    state.offline = true;
    const r = JSON.parse(rec.textContent);
    wireControls();
    onConfig(r.config);
    let i = 0, si = 0;
    const start = performance.now();
    const period = 1000 / r.fps;
    const tick = () => {
      // the recorded frames at their own rate, looping
      const k = Math.floor((performance.now() - start) / period) % r.frames.length;
      if (k !== i || !state.frame) {
        i = k;
        while (si + 1 < r.stats.length && r.stats[si + 1].frame <= i) si++;
        if (r.stats[si] && r.stats[si].frame > i) si = 0;
        if (r.stats.length) onStats(r.stats[si].stats);
        onFrame(r.frames[i]);
      }
      setTimeout(tick, period / 2);
    };
    tick();
  } else {
    wireControls();
    const es = new EventSource('/stream');
    es.addEventListener('config', (e) => onConfig(JSON.parse(e.data)));
    es.addEventListener('frame', (e) => onFrame(JSON.parse(e.data)));
    es.addEventListener('stats', (e) => onStats(JSON.parse(e.data)));
    es.onerror = () => { $('status').textContent = 'connection lost: retrying\u2026'; };
  }
})();
