// SPDX-License-Identifier: MIT
// The WebAssembly build of the model under node's own test runner (run by
// tests/test_web.sh from the repository root, BUILD and DROPLAB set):
//  - the conformance vectors (tests/model-vectors.txt) to 1e-6, as
//    tests/test_conformance.c checks them natively;
//  - the converged model's velocity sd and D inside native droplab's
//    bootstrap intervals over the same starts;
//  - the registry's ranges refused as natively;
//  - bit identity with native (web/dl_web.c built natively: native-probe),
//    reported, with the libm functions that differ and by how many ulps.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';

const BUILD = process.env.BUILD || 'build';
const DROPLAB = process.env.DROPLAB || `${BUILD}/droplab`;
const PROBE = `${BUILD}/web-build/native-probe`;
const require = createRequire(import.meta.url);
const DroplabWeb = require(`${process.cwd()}/${BUILD}/web/droplab.js`);
const factory = require(`${process.cwd()}/${BUILD}/web/droplab-model.js`);
const { Model, module: wasmModule } = await DroplabWeb.load(readFileSync(`${BUILD}/web/droplab-model.wasm`), factory);

// ---- conformance ---------------------------------------------------------------
const TOL = 1e-6; // the spec's requirement (the file prints 10 decimals: its rounding is 5e-11)
const CUT_T = 3.0; // the runs were cut near T = 3 (tests/test_conformance.c explains the count)

function readBlocks() {
  const blocks = [];
  for (const line of readFileSync('tests/model-vectors.txt', 'utf8').split('\n')) {
    const h = /^# x0=(\S+) gamma\/gammaF=(\S+) impacts=(\d+)/.exec(line);
    if (h) { blocks.push({ x0: +h[1], gamma: +h[2], headerN: +h[3], rows: [] }); continue; }
    if (line.startsWith('#') || !blocks.length || !line.trim()) continue;
    const r = line.trim().split(/\s+/).map(Number);
    if (r.length === 4) blocks[blocks.length - 1].rows.push(r);
  }
  return blocks;
}

// The number of values off by more than TOL, and the impacts launched before CUT_T.
function checkBlock(b) {
  const m = new Model();
  m.set('bath', 'gamma_ratio', b.gamma);
  m.start('paper', b.x0);
  let i = 0, bad = 0, counted = 0, launched = 0;
  for (;;) {
    const ev = m.next();
    if (ev.kind === 2) { launched = ev.T; continue; } // a shadowing snap is no row
    if (launched >= CUT_T && i >= b.rows.length) break;
    if (launched < CUT_T) counted++;
    if (i < b.rows.length) {
      const got = [ev.T, ev.x, ev.vx, ev.vy];
      for (let c = 0; c < 4; c++) if (Math.abs(got[c] - b.rows[i][c]) > TOL) bad++;
      i++;
    }
    launched = ev.T;
  }
  m.dispose();
  return { bad, counted };
}

test('paper mode reproduces the conformance vectors to 1e-6', () => {
  const blocks = readBlocks();
  assert.equal(blocks.length, 5);
  assert.equal(blocks.reduce((n, b) => n + b.rows.length, 0), 37);
  for (const b of blocks) {
    const r = checkBlock(b);
    assert.equal(r.bad, 0, `x0 = ${b.x0}, gamma = ${b.gamma}: ${r.bad} values off`);
    assert.equal(r.counted, b.headerN, `x0 = ${b.x0}: impacts before T = 3`);
  }
});

test('the conformance check fails on a row moved by 2e-6', () => {
  const b = readBlocks()[2];
  b.rows[6][1] += 2 * TOL;
  assert.equal(checkBlock(b).bad, 1);
  b.rows[6][1] -= 1.5 * TOL; // 0.5e-6 off: inside
  assert.equal(checkBlock(b).bad, 0);
});

// ---- the registry -------------------------------------------------------------------
test('parameters go through the registry and its ranges', () => {
  const m = new Model();
  const g = m.fields().find((f) => f.section === 'bath' && f.key === 'gamma_ratio');
  assert.deepEqual([g.min, g.max], [0, 2]);
  assert.throws(() => m.set('bath', 'gamma_ratio', '2.5'), /out of range: allowed 0 to 2/);
  assert.throws(() => m.set('bath', 'gamma_ratio', 'junk'), /gamma_ratio/);
  assert.throws(() => m.set('bath', 'no_such_key', '1'), /no_such_key/);
  assert.throws(() => m.start('fast', 0.1), /allowed paper, converged/);
  assert.throws(() => m.ensemble('diffusion', 1, 80), /starts/);
  m.set('bath', 'gamma_ratio', '1.03');
  assert.equal(m.get('bath', 'gamma_ratio'), 1.03);
  m.dispose();
});

// ---- the converged statistics against native's bootstrap ----------------------------
// 40 starts of 80 T_F at the converged scene's tolerance (1e-12): native's
// 95 % interval over the same starts; the
// wasm value must lie inside it (exactly native's value when the bits agree,
// a draw of the same chaotic statistic when libm moves a trajectory).
const STARTS = 40, T_MAX = 80;
function nativeJson(cmd) {
  return JSON.parse(execFileSync(DROPLAB, [cmd, '--starts', String(STARTS), '--T-max', String(T_MAX),
    '--solver', 'certified', '--tol', '1e-12', '--json', '--threads', '1'], { encoding: 'utf8' }));
}
const report = {};

test('the converged histogram: sd and D inside native droplab\'s bootstrap intervals', () => {
  const m = new Model();
  m.start('converged', 0);
  const h = m.ensemble('histogram', STARTS, T_MAX);
  const d = m.ensemble('diffusion', STARTS, T_MAX);
  m.dispose();
  const nh = nativeJson('histogram'), nd = nativeJson('diffusion');
  report.sd = { wasm: h.sd, native: nh.velocity_std_cm_s, lo: nh.velocity_std_lo_cm_s, hi: nh.velocity_std_hi_cm_s };
  report.D = { wasm: d.D, native: nd.D_lambda2_per_TF, lo: nd.D_lo_lambda2_per_TF, hi: nd.D_hi_lambda2_per_TF };
  assert.equal(h.numerics, 'converged model (dt -> 0)');
  // one sample per 1/30 s: the same count (how many are exact zeros, dropped, is the run's)
  assert.equal(h.n + h.zeros, nh.velocity_samples + nh.velocity_zeros_dropped, 'velocity samples');
  assert.ok(h.sd >= nh.velocity_std_lo_cm_s && h.sd <= nh.velocity_std_hi_cm_s, JSON.stringify(report.sd));
  assert.ok(d.D >= nd.D_lo_lambda2_per_TF && d.D <= nd.D_hi_lambda2_per_TF, JSON.stringify(report.D));
  // the check can fail: a spread 20 % wider is outside the interval
  assert.ok(!(1.2 * h.sd <= nh.velocity_std_hi_cm_s));
  // the histogram and d(T) are there and consistent
  assert.equal(h.hist.counts.length, 60);
  assert.equal(d.dT.length, 80);
  assert.ok(h.hist.counts.reduce((a, b) => a + b, 0) <= h.n);
});

// ---- bit identity with native -----------------------------------------------------------
const hex = (v) => { const b = new DataView(new ArrayBuffer(8)); b.setFloat64(0, v); return b.getBigUint64(0).toString(16).padStart(16, '0'); };
const ulps = (a, b) => { const x = BigInt('0x' + a), y = BigInt('0x' + b); return Number(x > y ? x - y : y - x); };

test('bit identity with native: reported, with the libm functions that differ', () => {
  const lines = [];
  const N = 1500;
  for (const mode of ['paper', 'converged']) {
    for (const b of readBlocks()) {
      const nat = execFileSync(PROBE, ['events', mode, String(b.x0), String(b.gamma), String(N)],
        { encoding: 'utf8' }).trim().split('\n');
      const m = new Model();
      m.set('bath', 'gamma_ratio', b.gamma);
      m.start(mode, b.x0);
      let first = -1, where = '';
      for (let i = 0; i < nat.length && first < 0; i++) {
        const e = m.next();
        const w = [String(e.kind), hex(e.T), hex(e.x), hex(e.vx), hex(e.vy)];
        const n = nat[i].split(' ');
        const k = w.findIndex((v, j) => v !== n[j]);
        if (k >= 0) { first = i; where = ['kind', 'T', 'x', 'vx', 'vy'][k] + (k ? ` (${ulps(w[k], n[k])} ulp)` : ''); }
      }
      m.dispose();
      lines.push(`${mode} x0=${b.x0} gamma=${b.gamma}: ` +
        (first < 0 ? `${nat.length} events bit-identical` : `first difference at event ${first + 1}: ${where}`));
    }
  }
  // libm on arguments of the model's ranges (phases in turns times 2 pi,
  // exponents of drag and flight, powers of the Weber fits)
  const fns = ['sin', 'cos', 'tan', 'atan', 'atan2', 'exp', 'expm1', 'pow', 'sqrt', 'hypot', 'log', 'fmod'];
  let seed = 12345;
  const rnd = () => (seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648;
  const args = [];
  for (let fn = 0; fn < fns.length; fn++) {
    for (let i = 0; i < 2000; i++) {
      const u = rnd(), v = rnd();
      const x = fn <= 1 || fn === 2 ? (u - 0.5) * 4 * Math.PI : fn === 5 || fn === 6 ? (u - 0.5) * 20
        : fn === 7 ? u * 10 : fn === 10 ? u * 100 : (u - 0.5) * 100;
      const y = fn === 7 ? (v - 0.5) * 4 : (v - 0.5) * 100 + 1e-3;
      args.push([fn, x, y]);
    }
  }
  const natOut = execFileSync(PROBE, ['libm'], { input: args.map((a) => `${a[0]} ${hex(a[1])} ${hex(a[2])}`).join('\n') + '\n',
    encoding: 'utf8' }).trim().split('\n');
  const libm = wasmModule.cwrap('dl_web_libm', 'number', ['number', 'number', 'number']);
  const diff = fns.map(() => ({ n: 0, max: 0 }));
  args.forEach((a, i) => {
    const w = hex(libm(a[0], a[1], a[2]));
    if (w !== natOut[i]) { diff[a[0]].n++; diff[a[0]].max = Math.max(diff[a[0]].max, ulps(w, natOut[i])); }
  });
  lines.push('libm (2000 arguments each): ' + fns.map((f, i) => diff[i].n ? `${f} ${diff[i].n} differ (max ${diff[i].max} ulp)` : `${f} identical`).join(', '));
  // the ensembles through the same C (dl_web_ensemble) on both sides
  const nat = JSON.parse(execFileSync(PROBE, ['ensemble', 'converged', '1.047', 'histogram', String(STARTS), String(T_MAX)], { encoding: 'utf8' }));
  const w = new Model();
  w.start('converged', 0);
  const wh = w.ensemble('histogram', STARTS, T_MAX);
  w.dispose();
  lines.push(`converged histogram, ${STARTS} starts x ${T_MAX} T_F: sd wasm ${wh.sd} native ${nat.sd}` +
    (wh.sd === nat.sd && wh.impacts === nat.impacts ? ' (identical)' : ` (impacts ${wh.impacts} against ${nat.impacts})`));
  if (report.sd) lines.push(`native bootstrap 95 %: sd ${report.sd.lo} .. ${report.sd.hi}, D ${report.D.lo} .. ${report.D.hi}; wasm D ${report.D.wasm}`);
  const text = lines.join('\n') + '\n';
  writeFileSync(`${BUILD}/web-build/bit-identity.txt`, text);
  console.log(text);
  assert.equal(lines.length, 10 + 2 + (report.sd ? 1 : 0));
});
