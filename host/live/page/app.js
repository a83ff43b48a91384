// SPDX-License-Identifier: MIT
// droplab live: draws what the server streams (no physics here: the wave
// profile, the droplet, the bath level and the statistics all come from the
// C model on the host).  Offline copies (droplab live --export) carry a
// recording in <script id="recording"> and play it with the same views.
//
// The views (window.droplabViews) are functions of a canvas and plain
// objects (a frame, the statistics, the configuration, as the server's
// JSON has them): any other source of the same objects can feed them.
'use strict';
(function () {
  const COLORS = { wave: '#9ecae1', waveLine: '#08519c', drop: '#d62728', bath: '#888888',
    axis: '#111111', grid: '#e6e6e6', series: '#1f77b4', fit: '#d62728' };
  const FONT = '20px system-ui, sans-serif', SMALL = '14px system-ui, sans-serif';
  const $ = (id) => document.getElementById(id);

  // ---- drawing helpers ----------------------------------------------------
  // A canvas sized to its box (CSS pixels; the backing store at the
  // device's pixel ratio); returns its context drawing in CSS pixels.
  function fit(c) {
    const dpr = window.devicePixelRatio || 1;
    const W = Math.max(1, c.clientWidth), H = Math.max(1, c.clientHeight);
    if (c.width !== Math.round(W * dpr) || c.height !== Math.round(H * dpr)) {
      c.width = Math.round(W * dpr);
      c.height = Math.round(H * dpr);
    }
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return { ctx, W, H };
  }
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
    return String(Math.round(v * 1000) / 1000).replace('-', '\u2212');
  }
  // Text with one-letter subscripts written _X (T_F, lambda_F), centred on x.
  function label(ctx, text, x, y) {
    const parts = text.split(/(_\w)/).filter((p) => p);
    const sub = (p) => p[0] === '_' && p.length === 2;
    const width = (p) => { ctx.font = sub(p) ? SMALL : FONT; return ctx.measureText(sub(p) ? p[1] : p).width; };
    let px = x - parts.reduce((a, p) => a + width(p), 0) / 2;
    ctx.textAlign = 'left';
    for (const p of parts) {
      const w = width(p);
      ctx.fillText(sub(p) ? p[1] : p, px, sub(p) ? y + 5 : y);
      px += w;
    }
    ctx.font = FONT;
  }
  // A plot frame: axes with ticks and labels; returns the data -> pixel maps.
  function axes(c, g, xlo, xhi, ylo, yhi, xlabel, ylabel) {
    const { ctx, W, H } = g, l = 86, r = 14, t = 8, b = 52;
    const w = Math.max(10, W - l - r), h = Math.max(10, H - t - b);
    c.dataset.plot = [l, t, w, h].join(',');
    c.dataset.range = [xlo, xhi, ylo, yhi].join(',');
    const X = (x) => l + (x - xlo) / (xhi - xlo) * w;
    const Y = (y) => t + h - (y - ylo) / (yhi - ylo) * h;
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, W, H);
    ctx.font = FONT;
    ctx.lineWidth = 1;
    ctx.strokeStyle = COLORS.grid;
    ctx.fillStyle = COLORS.axis;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const v of niceTicks(xlo, xhi, Math.max(2, Math.floor(w / 90)))) {
      const px = Math.round(X(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(px, t); ctx.lineTo(px, t + h); ctx.stroke();
      ctx.fillText(fmt(v), px, t + h + 3);
    }
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const v of niceTicks(ylo, yhi, Math.max(2, Math.floor(h / 50)))) {
      const py = Math.round(Y(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(l, py); ctx.lineTo(l + w, py); ctx.stroke();
      ctx.fillText(fmt(v), l - 4, py);
    }
    ctx.strokeStyle = COLORS.axis;
    ctx.strokeRect(l + 0.5, t + 0.5, w, h);
    ctx.textBaseline = 'alphabetic';
    label(ctx, xlabel, l + w / 2, H - 6);
    ctx.save();
    ctx.translate(16, t + h / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textBaseline = 'middle';
    label(ctx, ylabel, 0, 0);
    ctx.restore();
    return { X, Y, l, t, w, h };
  }
  function clip(ctx, m) {
    ctx.save();
    ctx.beginPath();
    ctx.rect(m.l + 1, m.t + 1, m.w - 1, m.h - 1);
    ctx.clip();
  }
  function line(ctx, m, pts, color) {
    ctx.beginPath();
    pts.forEach((p, i) => (i ? ctx.lineTo(m.X(p[0]), m.Y(p[1])) : ctx.moveTo(m.X(p[0]), m.Y(p[1]))));
    ctx.strokeStyle = color;
    ctx.lineWidth = 2.5;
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

  // ---- the views: a canvas and plain objects ---------------------------------
  // The side view: the wave Psi(x, t) around the droplet, the bath level,
  // the droplet to scale.  Returns the vertical exaggeration.
  function side(c, f, cfg) {
    const g = fit(c), ctx = g.ctx;
    const n = f.psi.length, span = (n - 1) * f.wdx;
    const lam = cfg.lambda_mm, Ymm = cfg.Y_mm;
    const m = axes(c, g, f.wx0 * lam, (f.wx0 + span) * lam, f.ylo * Ymm, f.yhi * Ymm,
      'x (mm) along the channel', 'height (mm)');
    const X = (x) => m.X(x * lam), Y = (y) => m.Y(y * Ymm);
    clip(ctx, m);
    ctx.strokeStyle = COLORS.bath;
    ctx.setLineDash([6, 4]);
    ctx.beginPath(); ctx.moveTo(m.l, Y(f.bath)); ctx.lineTo(m.l + m.w, Y(f.bath)); ctx.stroke();
    ctx.setLineDash([]);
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
    return (m.h / ((f.yhi - f.ylo) * Ymm)) / (m.w / (span * lam));
  }

  // The top view: the annular channel, the droplet at its angle.
  function top(c, f, cfg) {
    const g = fit(c), ctx = g.ctx, W = g.W, H = g.H;
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, W, H);
    const R = cfg.channel_r_mm, hw = cfg.channel_w_mm / 2;
    // the ring below a line for its label
    const scale = (Math.min(W, H - 24) / 2 - 9) / (R + hw), cx = W / 2, cy = 12 + H / 2;
    if (!(scale > 0) || hw >= R) return; // a box too small to draw in (not laid out yet)
    c.dataset.ring = [cx, cy, scale].join(',');
    ctx.beginPath();
    ctx.arc(cx, cy, (R + hw) * scale, 0, 2 * Math.PI);
    ctx.arc(cx, cy, (R - hw) * scale, 0, 2 * Math.PI, true);
    ctx.fillStyle = COLORS.wave;
    ctx.fill('evenodd');
    ctx.strokeStyle = COLORS.axis;
    ctx.stroke();
    const a = f.angle;
    ctx.beginPath();
    ctx.arc(cx + R * scale * Math.cos(a), cy - R * scale * Math.sin(a), 7, 0, 2 * Math.PI);
    ctx.fillStyle = COLORS.drop;
    ctx.fill();
    ctx.fillStyle = COLORS.axis;
    ctx.font = FONT;
    ctx.textAlign = 'center';
    ctx.textBaseline = 'middle';
    ctx.fillText((a * 180 / Math.PI).toFixed(1) + '\u00b0', cx, cy);
    ctx.textAlign = 'left';
    ctx.textBaseline = 'top';
    ctx.fillText('top view', 0, 0);
  }

  function xt(c, s) {
    const g = fit(c), ctx = g.ctx;
    const pts = s.xt.length ? s.xt : [[0, 0]];
    const [t0, t1] = range(pts.map((p) => p[0]), 0);
    const [x0, x1] = range(pts.map((p) => p[1]), 0.05);
    const m = axes(c, g, t0, t1, x0, x1, 't (s)', 'x (mm)');
    clip(ctx, m); line(ctx, m, pts, COLORS.series); ctx.restore();
  }

  // The velocity histogram as a density, with the normal of the samples'
  // mean and spread.
  function hist(c, s) {
    const g = fit(c), ctx = g.ctx;
    const nb = s.hist.counts.length, w = (s.hist.hi - s.hist.lo) / nb;
    const total = s.hist.counts.reduce((a, b) => a + b, 0);
    const dens = s.hist.counts.map((k) => (total ? k / (total * w) : 0));
    const pdf = (v) => Math.exp(-0.5 * Math.pow((v - s.mean) / s.sd, 2)) / (s.sd * Math.sqrt(2 * Math.PI));
    const peak = Math.max(1e-3, ...dens, s.sd > 0 ? pdf(s.mean) : 0);
    const m = axes(c, g, s.hist.lo, s.hist.hi, 0, peak * 1.1, 'v (cm/s)', 'density (s/cm)');
    clip(ctx, m);
    ctx.fillStyle = COLORS.wave;
    dens.forEach((d, i) => {
      const a = m.X(s.hist.lo + i * w), b = m.X(s.hist.lo + (i + 1) * w);
      ctx.fillRect(a, m.Y(d), Math.max(1, b - a - 1), m.Y(0) - m.Y(d));
    });
    if (s.sd > 0) {
      const pts = [];
      for (let i = 0; i <= 120; i++) { const v = s.hist.lo + i * (s.hist.hi - s.hist.lo) / 120; pts.push([v, pdf(v)]); }
      line(ctx, m, pts, COLORS.fit);
    }
    ctx.restore();
  }

  // d(t) in the units `droplab diffusion` prints: lambda_F^2/T_F against the
  // lag in T_F (the stream has mm^2/s against s; a change of units only).
  function diffusionPoints(s, cfg) {
    const k = cfg.T_F_s / (cfg.lambda_mm * cfg.lambda_mm);
    return s.dt.map((p) => [p[0] / cfg.T_F_s, p[1] * k]);
  }
  function diffusion(c, s, cfg) {
    const g = fit(c), ctx = g.ctx;
    const pts = s.dt.length ? diffusionPoints(s, cfg) : [[0, 0]];
    const [a0, a1] = range(pts.map((p) => p[0]), 0);
    const [d0, d1] = range(pts.map((p) => p[1]).concat([0]), 0.05);
    const m = axes(c, g, a0, a1, d0, d1, 'lag (T_F)', 'd (\u03bb_F\u00b2/T_F)');
    clip(ctx, m); line(ctx, m, pts, COLORS.series); ctx.restore();
  }

  // The class sweep: D(gamma) as the phones post it (dots, with the
  // standard error where a gamma has several), beside the converged curve
  // (a line: this device's own runs of the model, run_here.js).
  function sweep(c, sw, curve) {
    const g = fit(c), ctx = g.ctx;
    const pts = sw.points.map((p) => [p[0], p[1], p[3]]);
    const xs = sw.grid.length ? sw.grid : [1, 1.05];
    const ys = pts.map((p) => p[1] + (p[2] || 0)).concat(curve.map((p) => p[1]), [0]);
    const top = Math.max(1e-3, ...ys) * 1.1; // from a little below 0: a D of 0 (at threshold) shows
    const m = axes(c, g, Math.min(...xs) - 0.002, Math.max(...xs) + 0.002, -0.05 * top, top,
      'γ/γ_F', 'D (λ_F²/T_F)');
    clip(ctx, m);
    if (curve.length > 1) line(ctx, m, curve, COLORS.series);
    ctx.fillStyle = COLORS.fit;
    ctx.strokeStyle = COLORS.fit;
    for (const p of pts) {
      if (p[2] > 0) { ctx.beginPath(); ctx.moveTo(m.X(p[0]), m.Y(p[1] - p[2])); ctx.lineTo(m.X(p[0]), m.Y(p[1] + p[2])); ctx.stroke(); }
      ctx.beginPath(); ctx.arc(m.X(p[0]), m.Y(p[1]), 4, 0, 2 * Math.PI); ctx.fill();
    }
    ctx.restore();
    return m;
  }

  // The viewers' URL as a QR code: rows of '0'/'1' (the server's
  // libqrencode) drawn as SVG with the 4-module quiet zone scanners want.
  function qr(el, rows) {
    const n = rows.length, q = 4, size = n + 2 * q;
    let d = '';
    rows.forEach((r, y) => {
      for (let x = 0; x < n; x++) if (r[x] === '1') d += 'M' + (x + q) + ' ' + (y + q) + 'h1v1h-1z';
    });
    el.innerHTML = '<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 ' + size + ' ' + size +
      '" shape-rendering="crispEdges" preserveAspectRatio="xMidYMid meet" role="img" aria-label="QR code of the viewers\u2019 address">' +
      '<rect width="' + size + '" height="' + size + '" fill="#fff"/><path fill="#000" d="' + d + '"/></svg>';
  }

  const views = { side, top, xt, hist, diffusion, diffusionPoints, sweep, qr, fit };
  window.droplabViews = views;

  // ---- the page around the views ----------------------------------------------
  const SPEED_LABEL = { real: 'real time', slow10: 'slow \u00d710', slow100: 'slow \u00d7100', strobe: 'strobe' };
  // What the scene names mean, in a sentence each (docs/live.md, docs/model.md).
  const SCENE_NOTE = {
    paper: 'the published model as its code runs it, in fixed time steps dt',
    converged: 'the same physics with exact contact times (dt \u2192 0)',
    moving: 'paper mode, but the droplet slides on while riding the wave',
    classic: 'paper mode with the textbook bounce off a moving surface',
    drag: 'paper mode with air drag in flight (3 % of the speed a period)',
  };
  const state = { config: null, frame: null, stats: null, frames: 0, missed: 0, offline: false,
    presenter: false };
  window.droplab = state; // for the tests and the curious: what was drawn last

  let pending = false, resized = false;
  function schedule() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      const cfg = state.config;
      if (state.frame && cfg) {
        state.drawn = state.frame;
        const ex = side($('side'), state.frame, cfg);
        top($('top'), state.frame, cfg);
        $('side-caption').textContent = 'side view: the surface \u03a8(x, t) and the droplet, bath level dashed; ' +
          'heights \u00d7' + ex.toFixed(1) + '; t = ' + state.frame.t_s.toFixed(2) + ' s';
        showFrameText(state.frame);
      }
      // the plots of the statistics only when they changed (or the size did)
      if (state.stats && cfg && (state.stats !== state.statsDrawn || resized)) {
        const s = state.stats;
        xt($('xt'), s);
        hist($('hist'), s);
        if (state.sweep && state.sweep.points.length) { // the class sweep takes the d(t) panel
          sweep($('dt'), state.sweep, state.sweepCurve || []);
          state.sweepDrawn = state.sweep;
        } else diffusion($('dt'), s, cfg);
        $('hist-caption').textContent = 'velocity histogram, normal fit: n = ' + s.n +
          (s.sd == null ? '' : ', mean ' + fmt(Math.round(s.mean * 100) / 100) + ', sd ' + s.sd.toFixed(2) + ' cm/s');
        $('dt-caption').textContent = state.sweep && state.sweep.points.length
          ? 'class sweep: D(\u03b3) from ' + state.sweep.accepted + ' phones (dots), the converged model here (line)'
          : 'd(t) = \u03c3\u00b2(t)/(2t) of this run, ' + s.windows + ' windows';
        state.statsDrawn = s;
      }
      resized = false;
    });
  }
  window.addEventListener('resize', () => { resized = true; schedule(); });

  // A followed hold log's measured band, short (the full sentence is the
  // element's title): the model's sd and D over it, or "NOT held".
  function bandText(b) {
    if (!b) return '';
    if (!b.ready) return ' (measuring the band\u2026)';
    if (b.gamma_lo == null) return ', NOT held, nothing measured';
    if (b.sd_min_cm_s == null) return (b.held ? ', measured ' : ', NOT held: open-loop ') +
      b.gamma_lo.toFixed(4) + '\u2013' + b.gamma_hi.toFixed(4);
    const r = (x) => x.toPrecision(3);
    return (b.held ? ', measured ' : ', NOT held: open-loop ') + b.gamma_lo.toFixed(4) + '\u2013' +
      b.gamma_hi.toFixed(4) + ': model sd ' + r(b.sd_min_cm_s) + '\u2013' + r(b.sd_max_cm_s) +
      ' cm/s, D ' + r(b.D_min_lambda2_TF) + '\u2013' + r(b.D_max_lambda2_TF) + ' \u03bb\u00b2/T' +
      (b.computing ? ' (updating)' : '');
  }

  function showFrameText(f) {
    const paused = state.offline && !state.here ? !player.playing : !!f.paused;
    const speed = state.offline && !state.here ? player.speed : f.speed;
    $('driven').hidden = f.driven == null;
    if (f.driven != null) $('driven').textContent = 'driven by shaker: \u03b3/\u03b3F = ' + f.driven.toFixed(3) + bandText(f.band);
    $('driven').title = state.stats && state.stats.band_text ? state.stats.band_text : '';
    if (!state.offline && !state.localNotice) notice(f.notice || '');
    const gv = $('gamma-value');
    if (document.activeElement !== gv && document.activeElement !== $('gamma-range')) {
      gv.value = f.gamma.toFixed(3);
      $('gamma-range').value = f.gamma;
    }
    $('pause').textContent = paused ? 'run' : 'pause';
    if (document.activeElement !== $('speed')) $('speed').value = speed;
    if (document.activeElement !== $('scene')) $('scene').value = f.scene;
    $('status').textContent = (state.here ? 'here: ' : state.offline ? 'recorded: ' : 'live: ') + f.scene + ', \u03b3/\u03b3F = ' +
      f.gamma.toFixed(3) + ', f = ' + f.f_hz + ' Hz, ' + (SPEED_LABEL[speed] || speed) + (paused ? ' (paused)' : '');
    const note = SCENE_NOTE[f.scene];
    $('scene-note').textContent = f.scene + ': ' + (note || f.scene);
    subText($('numerics'), f.numerics || '');
  }
  // Text with T_F written as T with a subscript F (no markup from the server).
  function subText(el, text) {
    if (el.dataset.text === text) return;
    el.dataset.text = text;
    el.textContent = '';
    for (const p of text.split(/(_\w)/)) {
      if (p.length === 2 && p[0] === '_') {
        const s = document.createElement('sub');
        s.textContent = p[1];
        el.appendChild(s);
      } else if (p) el.appendChild(document.createTextNode(p));
    }
  }
  function showJoin(cfg) {
    const v = cfg.viewer;
    $('qr').hidden = state.offline || !(v && v.qr && v.qr.length);
    if (state.here) {
      $('viewer-url').textContent = 'the model runs in this browser (WebAssembly), not on the teacher\u2019s laptop';
    } else if (state.offline) {
      $('viewer-url').textContent = 'a recorded lesson (droplab live --export): plays offline';
    } else if (!v) {
      $('viewer-url').textContent = '';
    } else if (v.local) {
      $('viewer-url').textContent = 'this machine only: ' + v.url + ' (--listen 0.0.0.0 for phones)';
    } else {
      $('viewer-url').textContent = 'phones: ' + v.url;
      qr($('qr'), v.qr);
    }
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
      o.value = s.name; o.textContent = s.name; o.title = s.label;
      sel.appendChild(o);
    }
    $('speed').querySelector('option[value=strobe]').title = 'what a strobe at f/2 \u2212 ' + cfg.strobe_hz + ' Hz shows';
    showJoin(cfg);
    schedule();
  }
  function onFrame(f) {
    state.frame = f;
    state.frames++;
    state.missed += f.missed || 0;
    schedule();
  }
  function onStats(s) { state.stats = s; schedule(); }

  // ---- the presenter's token -------------------------------------------------------
  // It arrives in the URL's fragment (#token=..., never sent to a server),
  // is kept for this tab only (sessionStorage: a reload keeps control) and
  // is cleared from the address bar at once: the projected page never shows
  // it, in the address bar or anywhere in the page.
  let token = '';
  const KEY = 'droplab-token ' + location.host;
  try {
    const m = /[#&]token=([0-9a-f]{32})/.exec(location.hash);
    if (m) {
      sessionStorage.setItem(KEY, m[1]);
      history.replaceState(null, '', location.pathname + location.search);
    }
    token = sessionStorage.getItem(KEY) || '';
  } catch (e) {
    const m = /[#&]token=([0-9a-f]{32})/.exec(location.hash);
    if (m) { token = m[1]; history.replaceState(null, '', location.pathname + location.search); }
  }

  function send(fields) {
    if (state.here) { state.here.control(fields); return Promise.resolve(null); }
    if (state.offline) { player.control(fields); return Promise.resolve(null); }
    if (!token) return Promise.resolve(null);
    const body = new URLSearchParams(fields).toString();
    return fetch('/api/control', { method: 'POST', body,
      headers: { 'Content-Type': 'application/x-www-form-urlencoded', 'X-Droplab-Token': token } })
      .then((r) => r.json().then((j) => {
        if (r.status === 403) {
          // a token of an earlier run of the server: this page is a viewer now
          token = '';
          try { sessionStorage.removeItem(KEY); } catch (e) { /* none kept */ }
          setRole();
          say('not the presenter: open the presenter\u2019s URL droplab live printed');
        } else if (!r.ok) say(j.error);
        return j;
      }))
      .catch((e) => say(String(e)));
  }
  state.send = send;
  // The notice line, in the page's notation (the server's messages are the
  // terminal's, in ASCII); the whole text in its tooltip if it is cut.
  function notice(text) {
    const t = text.replace(/gamma\/gamma_F/g, '\u03b3/\u03b3F');
    const el = $('notice');
    if (el.textContent !== t) { el.textContent = t; el.title = t; }
  }
  function say(msg) {
    state.localNotice = true;
    notice(msg);
    clearTimeout(say.t);
    say.t = setTimeout(() => { state.localNotice = false; }, 8000);
  }

  function setRole() {
    state.presenter = !!token && !state.offline;
    const controls = state.presenter || state.offline || !!state.here;
    $('controls').hidden = !controls;
    $('role').textContent = state.here ? 'running here, on this device' : state.offline ? 'recorded lesson' :
      state.presenter ? 'presenter' : 'viewing the teacher\u2019s run';
    // phones run their own; a lesson offers it when it carries the model (run_here.js shows it)
    $('here').hidden = !!state.here || state.presenter || state.offline;
    if (state.here) { // this device's own model: every control is its own
      for (const id of ['gamma-range', 'gamma-value', 'restart', 'x0', 'random', 'scene']) {
        $(id).disabled = false;
        $(id).title = '';
      }
      return;
    }
    // a recording cannot change its run: only pause, step, reset and speed play it
    for (const id of ['gamma-range', 'gamma-value', 'restart', 'x0', 'random', 'scene']) {
      $(id).disabled = state.offline;
      if (state.offline) $(id).title = 'a recorded run: fixed';
    }
  }
  function wireControls() {
    $('gamma-range').addEventListener('input', (e) => { $('gamma-value').value = Number(e.target.value).toFixed(3); });
    $('gamma-range').addEventListener('change', (e) => send({ gamma: e.target.value }));
    $('gamma-value').addEventListener('change', (e) => send({ gamma: e.target.value }));
    $('restart').addEventListener('click', () => send({ restart: $('x0').value }));
    $('random').addEventListener('click', () => send({ restart: 'random' }));
    $('pause').addEventListener('click', () => {
      const paused = state.offline && !state.here ? !player.playing : state.frame && state.frame.paused;
      send({ pause: paused ? '0' : '1' });
    });
    $('step').addEventListener('click', () => send({ step: '1' }));
    $('reset').addEventListener('click', () => send({ reset: '1' }));
    $('speed').addEventListener('change', (e) => send({ speed: e.target.value }));
    $('scene').addEventListener('change', (e) => send({ scene: e.target.value }));
    // keys for the presenter at the laptop: space pauses, the right arrow
    // steps, r resets (not while typing in a field; space on a focused
    // button is that button's own)
    document.addEventListener('keydown', (e) => {
      const t = e.target.closest ? e.target : document.body;
      if ($('controls').hidden || e.ctrlKey || e.altKey || e.metaKey || t.closest('input, select, textarea') ||
          (e.key === ' ' && t.closest('button'))) return;
      const id = { ' ': 'pause', ArrowRight: 'step', r: 'reset' }[e.key];
      if (id && !$(id).disabled) { e.preventDefault(); $(id).click(); }
    });
  }

  // ---- the recording's player (an exported lesson) -------------------------------
  // A clock in seconds of the model runs at the speed chosen; the frame
  // shown is the last recorded at or before it.  The lesson was recorded in
  // slow motion first, then at real time (docs/live.md): where it was
  // recorded faster than the speed chosen, it plays at its recorded speed
  // (slower would only hold each frame).
  const player = {
    rec: null, clock: 0, i: 0, playing: true, choice: 'slow10', timer: 0, wall: 0,
    rate(speed) { // seconds of the model a second
      const c = state.config;
      return { real: 1, slow10: 0.1, slow100: 0.01, strobe: c.strobe_hz * c.T_F_s }[speed];
    },
    get speed() {
      if (!this.rec) return this.choice;
      const here = this.rec.frames[this.i].speed;
      return this.rate(this.choice) >= this.rate(here) * (1 - 1e-9) ? this.choice : here;
    },
    find(t) {
      const f = this.rec.frames;
      let lo = 0, hi = f.length - 1;
      while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (f[mid].t_s <= t) lo = mid; else hi = mid - 1; }
      return lo;
    },
    start(rec) {
      this.rec = rec;
      this.choice = rec.frames[0].speed;
      this.clock = rec.frames[0].t_s;
      this.show(0);
      this.wall = performance.now();
      this.timer = setTimeout(() => this.tick(), 1000 / rec.fps);
    },
    show(i) {
      const st = this.rec.stats;
      this.i = i;
      // the last statistics recorded at or before frame i
      let lo = 0, hi = st.length - 1;
      while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (st[mid].frame <= i) lo = mid; else hi = mid - 1; }
      if (st.length && st[lo].stats !== state.stats) onStats(st[lo].stats);
      state.frameIndex = i;
      const held = this.speed !== this.choice;
      notice(held ? 'recorded at ' + SPEED_LABEL[this.speed] + ' from t = ' +
        this.rec.frames[i].t_s.toFixed(1) + ' s: played at that speed' : '');
      onFrame(this.rec.frames[i]);
    },
    tick() {
      clearTimeout(this.timer);
      // the clock follows the wall clock (a late timer shows a later frame)
      const now = performance.now(), dt = Math.min(0.25, (now - this.wall) / 1000);
      this.wall = now;
      if (this.playing) {
        const f = this.rec.frames;
        this.clock += this.rate(this.speed) * dt;
        if (this.clock > f[f.length - 1].t_s) { // it plays in a loop, from its start
          this.clock = f[0].t_s;
          this.choice = f[0].speed;
        }
        const i = this.find(this.clock);
        if (i !== this.i) this.show(i);
      }
      this.timer = setTimeout(() => this.tick(), 1000 / this.rec.fps);
    },
    control(fields) {
      const f = this.rec.frames;
      if (fields.reset) {
        this.clock = f[0].t_s;
        this.choice = f[0].speed;
        this.playing = true;
        this.show(0);
      }
      if (fields.pause) this.playing = fields.pause === '0';
      if (fields.step) {
        this.playing = false;
        const i = (this.i + 1) % f.length;
        this.clock = f[i].t_s;
        this.show(i);
      }
      if (fields.speed && this.rate(fields.speed)) this.choice = fields.speed;
      if (state.frame) showFrameText(state.frame);
    },
  };
  state.player = player;

  // ---- run here: this device's own model (run_here.js, WebAssembly) --------------
  let es = null;
  state.feed = { onConfig, onFrame, onStats, setRole, say,
    stopOthers() { clearTimeout(player.timer); player.playing = false; if (es) es.close(); } };
  function loadScript(src) {
    return new Promise((ok, fail) => {
      const el = document.createElement('script');
      el.src = src;
      el.onload = ok;
      el.onerror = () => fail(new Error(src + ' did not load'));
      document.body.appendChild(el);
    });
  }
  $('here').addEventListener('click', () => {
    const go = () => window.droplabHere.start();
    (window.droplabHere ? go() : loadScript('droplab-model.js').then(() => loadScript('droplab.js'))
      .then(() => loadScript('run_here.js')).then(go))
      .catch((e) => say('run here: ' + e.message + ' (this droplab was built without make web)'));
  });

  // ---- live or recorded -------------------------------------------------------
  const rec = document.getElementById('recording');
  wireControls();
  if (rec) {
    state.offline = true;
    const r = JSON.parse(rec.textContent);
    setRole();
    player.rec = r;
    onConfig(r.config);
    player.start(r);
  } else if (document.querySelector('meta[name="droplab-here"]')) {
    setRole(); // a static copy (make web): run_here.js starts the model
  } else {
    setRole();
    // the presenter follows the class sweep (run_here.js polls it and runs
    // the converged curve on this device); phones join it from "run here"
    if (state.presenter) loadScript('droplab-model.js').then(() => loadScript('droplab.js'))
      .then(() => loadScript('run_here.js')).catch(() => { /* built without make web: no sweep */ });
    es = new EventSource('/stream');
    es.addEventListener('config', (e) => onConfig(JSON.parse(e.data)));
    es.addEventListener('frame', (e) => onFrame(JSON.parse(e.data)));
    es.addEventListener('stats', (e) => onStats(JSON.parse(e.data)));
    es.onerror = () => { $('status').textContent = 'connection lost: retrying\u2026'; };
  }
})();
