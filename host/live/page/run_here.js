// SPDX-License-Identifier: MIT
// droplab live, "run here": this device runs its own model (the C library
// compiled to WebAssembly: droplab-model.wasm, through droplab.js) and
// feeds the same views the presenter's stream feeds (app.js).  No physics
// here: frames and statistics come from the model (dl_web_frame,
// dl_web_stats); this file only keeps the clock of the page and passes the
// controls on.  Loaded after app.js: by the "run here" button on the live
// page (phones); inline in an exported lesson (which carries the wasm as
// base64 in <script id="wasm">: its "run here" button switches from the
// recording to the model); by the static page of make web (at once).
'use strict';
(function () {
  const st = window.droplab, feed = st && st.feed;
  if (!feed || st.here) return;
  const STATS_EVERY_MS = 500;
  const MAX_DT = 200; // T_F per tick at most: a tab left in the background does not stall the page

  async function wasmBytes() {
    const el = document.getElementById('wasm');
    if (el) return window.DroplabWeb.fromBase64(el.textContent);
    const r = await fetch('droplab-model.wasm'); // relative: the live server's root or a static host's folder
    if (!r.ok) throw new Error('this droplab has no WebAssembly model (make web builds it)');
    return new Uint8Array(await r.arrayBuffer());
  }

  const here = {
    m: null, cfg: null, mode: 'converged', x0: 0.25, start0: null, playing: true, speed: 'slow10',
    last: 0, lastStats: 0, timer: 0,
    rate(speed) { // T_F per second of wall clock, as droplab live's clock
      const T = this.cfg.T_F_s;
      return { real: 1 / T, slow10: 0.1 / T, slow100: 0.01 / T, strobe: this.cfg.strobe_hz }[speed] || 0.1 / T;
    },
    frame() {
      const f = this.m.frame();
      f.speed = this.speed;
      f.paused = !this.playing;
      f.rate = this.rate(this.speed);
      return f;
    },
    show(stats) {
      feed.onFrame(this.frame());
      if (stats) feed.onStats(this.m.stats());
    },
    tick() {
      const now = performance.now();
      if (this.playing) {
        const dT = Math.min(MAX_DT, (now - this.last) / 1000 * this.rate(this.speed));
        try { this.m.advance(dT); } catch (e) { feed.say(e.message); }
      }
      this.last = now;
      const stats = now - this.lastStats >= STATS_EVERY_MS;
      if (stats) this.lastStats = now;
      this.show(stats);
      this.timer = requestAnimationFrame(() => this.tick());
    },
    restart(x0) {
      this.x0 = x0;
      this.m.start(this.mode, x0);
      this.show(true);
    },
    control(fields) {
      try {
        if (fields.reset) {
          const s = this.start0;
          this.mode = s.mode;
          this.m.set('bath', 'gamma_ratio', s.gamma);
          this.speed = s.speed;
          this.playing = true;
          this.restart(s.x0);
        }
        if (fields.scene) { this.mode = fields.scene; this.restart(this.x0); }
        if (fields.gamma != null) this.m.setGamma(fields.gamma);
        if (fields.restart != null) {
          const x = fields.restart === 'random' ? Math.random() : Number(fields.restart);
          if (!Number.isFinite(x)) throw new Error('x0: not a number');
          this.restart(x);
        }
        if (fields.pause) this.playing = fields.pause === '0';
        if (fields.step) { this.playing = false; this.m.advance(this.rate(this.speed) / 30); }
        if (fields.speed) this.speed = fields.speed;
      } catch (e) {
        feed.say(e.message);
      }
      this.show(true);
    },
    // gamma as the page asks; returns this device's D over an ensemble
    // (the class sweep): the converged model, `starts` starts of T_max
    sweepD(gamma, starts, T_max) {
      const m = new this.lib.Model();
      try {
        m.set('bath', 'gamma_ratio', gamma);
        m.start('converged', 0);
        return m.ensemble('diffusion', starts, T_max);
      } finally { m.dispose(); }
    },
  };

  async function start(opts) {
    const o = opts || {};
    const lib = await window.DroplabWeb.load(await wasmBytes());
    here.lib = lib;
    here.m = new lib.Model();
    const f = st.frame;
    const gamma = o.gamma != null ? o.gamma : f ? f.gamma : 1.047;
    here.mode = o.mode || (f && (f.scene === 'paper' || f.scene === 'converged') ? f.scene : 'converged');
    here.x0 = o.x0 != null ? o.x0 : 0.25;
    here.speed = o.speed || (f && f.speed) || 'slow10';
    here.m.set('bath', 'gamma_ratio', gamma);
    here.start0 = { mode: here.mode, gamma, x0: here.x0, speed: here.speed };
    here.cfg = here.m.config();
    here.cfg.strobe_hz = st.config && st.config.strobe_hz || 1;
    here.cfg.viewer = null;
    st.here = here;
    feed.stopOthers();
    here.m.start(here.mode, here.x0);
    feed.onConfig(here.cfg);
    feed.setRole();
    sweepButton();
    here.last = performance.now();
    here.tick();
    return here;
  }
  // ---- the class sweep --------------------------------------------------------
  // A phone (running here, on the live page): its gamma from the server, D
  // from its own converged model, posted back.
  async function joinSweep() {
    const t = await (await fetch('api/sweep/task')).json();
    feed.say('class sweep: running \u03b3/\u03b3F = ' + t.gamma.toFixed(3) + ' here\u2026');
    await new Promise((r) => setTimeout(r, 50)); // let the notice show before the run
    const res = here.sweepD(t.gamma, t.starts, t.T_max);
    const body = new URLSearchParams({ gamma: String(t.gamma), D: String(res.D) }).toString();
    const r = await fetch('api/sweep', { method: 'POST', body,
      headers: { 'Content-Type': 'application/x-www-form-urlencoded' } });
    const j = await r.json();
    feed.say(r.ok ? 'class sweep: D = ' + res.D.toFixed(4) + ' \u03bbF\u00b2/TF at \u03b3/\u03b3F = ' +
      t.gamma.toFixed(3) + ' sent to the teacher' : 'class sweep: ' + j.error);
    return { gamma: t.gamma, D: res.D, status: r.status };
  }
  function sweepButton() {
    if (st.offline || document.querySelector('meta[name="droplab-here"]') || document.getElementById('sweep-join')) return;
    const b = document.createElement('button');
    b.id = 'sweep-join';
    b.type = 'button';
    b.textContent = 'join the class sweep';
    b.title = 'the teacher hands this phone a \u03b3; its D goes to the projected page';
    b.style.font = 'inherit';
    b.addEventListener('click', () => joinSweep().catch((e) => feed.say('class sweep: ' + e.message)));
    document.getElementById('here').after(b);
  }
  // The presenter: the phones' results as they arrive, and the converged
  // curve over the same grid run here, one gamma at a time.
  function followSweep() {
    let lib = null, busy = false;
    const curve = [];
    const poll = async () => {
      try {
        st.sweep = await (await fetch('api/sweep')).json();
        if (st.sweep.points.length && !lib && !busy) {
          busy = true;
          lib = await window.DroplabWeb.load(await wasmBytes());
          const grid = st.sweep.grid;
          const step = (i) => {
            if (i >= grid.length) return;
            const m = new lib.Model();
            try {
              m.set('bath', 'gamma_ratio', grid[i]);
              m.start('converged', 0);
              curve.push([grid[i], m.ensemble('diffusion', st.sweep.starts, st.sweep.T_max).D]);
              st.sweepCurve = curve.slice();
            } finally { m.dispose(); }
            setTimeout(() => step(i + 1), 0);
          };
          step(0);
        }
      } catch (e) { /* the next poll tries again */ }
      setTimeout(poll, 2000);
    };
    poll();
  }

  window.droplabHere = { start, here, joinSweep };
  if (st.presenter && !st.here) followSweep();
  // the static page runs here at once; an exported lesson (the wasm inline)
  // plays its recording and offers "run here"
  if (document.querySelector('meta[name="droplab-here"]')) {
    start().catch((e) => feed.say('the model did not load: ' + e.message));
  } else if (document.getElementById('wasm') && !st.here) {
    document.getElementById('here').hidden = false;
  }
})();
