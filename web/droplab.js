// SPDX-License-Identifier: MIT
// droplab's model in WebAssembly: a thin JavaScript face on web/dl_web.h.
// No physics here: every number comes from the C library compiled to
// droplab-model.wasm.  Works in a page (after droplab-model.js, which
// defines droplabModel) and in node (require).
//
//   const m = await DroplabWeb.load(wasmBytes);   // an ArrayBuffer or Uint8Array
//   m.set('bath', 'gamma_ratio', '1.03');          // throws with the registry's reason
//   m.start('converged', 0.25);
//   m.advance(0.5); m.frame(); m.stats();
//   m.ensemble('diffusion', 30, 80)                // {sd, D, dT, hist, ...}
//
// The wasm bytes are always passed in (wasmBinary): emscripten 3.1.6's own
// fetch of a local .wasm fails under node 20, and an offline lesson carries
// them inline.
'use strict';
(function (root) {
  function wrap(mod) {
    const c = (name, ret, args) => mod.cwrap('dl_web_' + name, ret, args);
    const api = {
      nu: c('new', 'number', []),
      free: c('free', null, ['number']),
      error: c('error', 'string', ['number']),
      fields: c('fields', 'string', ['number']),
      set: c('set', 'number', ['number', 'string', 'string', 'string']),
      get: c('get', 'number', ['number', 'string', 'string']),
      start: c('start', 'number', ['number', 'string', 'number']),
      setGamma: c('set_gamma', 'number', ['number', 'string']),
      next: c('next', 'number', ['number']),
      event: c('event', 'number', ['number', 'number']),
      advance: c('advance', 'number', ['number', 'number']),
      frame: c('frame', 'string', ['number']),
      stats: c('stats', 'string', ['number']),
      config: c('config', 'string', ['number']),
      ensemble: c('ensemble', 'number', ['number', 'string', 'number', 'number']),
    };
    class Model {
      constructor() {
        this.h = api.nu();
        if (!this.h) throw new Error('droplab: out of memory');
      }
      check(rc) {
        if (rc < 0) throw new Error(api.error(this.h));
        return rc;
      }
      dispose() { if (this.h) api.free(this.h); this.h = 0; }
      fields() { return JSON.parse(api.fields(this.h)).fields; }
      set(section, key, value) { this.check(api.set(this.h, section, key, String(value))); }
      get(section, key) { return api.get(this.h, section, key); }
      start(mode, x0) { this.check(api.start(this.h, mode, Number(x0))); }
      setGamma(value) { this.check(api.setGamma(this.h, String(value))); }
      // the next event: {kind, T, x, vx, vy, t_flight}
      next() {
        const kind = this.check(api.next(this.h));
        const e = (i) => api.event(this.h, i);
        return { kind, T: e(0), x: e(1), vx: e(2), vy: e(3), t_flight: e(4) };
      }
      advance(dT) { return this.check(api.advance(this.h, Number(dT))); }
      frame() { return JSON.parse(api.frame(this.h)); }
      stats() { return JSON.parse(api.stats(this.h)); }
      config() { return JSON.parse(api.config(this.h)); }
      ensemble(rule, starts, T_max) {
        const p = api.ensemble(this.h, rule, starts | 0, Number(T_max));
        if (!p) throw new Error(api.error(this.h));
        return JSON.parse(mod.UTF8ToString(p));
      }
    }
    return { Model, module: mod };
  }
  // bytes: an ArrayBuffer or a typed array holding droplab-model.wasm.
  function load(bytes, factory) {
    const f = factory || root.droplabModel || (typeof require === 'function' && require('./droplab-model.js'));
    if (!f) return Promise.reject(new Error('droplab: droplab-model.js is not loaded'));
    const wasmBinary = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
    return f({ wasmBinary }).then(wrap);
  }
  // An offline copy carries the wasm as base64 text.
  function fromBase64(text) {
    const bin = atob(text.replace(/\s+/g, ''));
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  const DroplabWeb = { load, fromBase64 };
  if (typeof module === 'object' && module.exports) module.exports = DroplabWeb;
  else root.DroplabWeb = DroplabWeb;
})(typeof self !== 'undefined' ? self : this);
