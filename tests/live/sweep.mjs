// SPDX-License-Identifier: MIT
// The class sweep of droplab live with 30 simulated phones: each (its own
// loopback address, as phones have their own) asks /api/sweep/task for a
// gamma, runs the converged model there itself (the WebAssembly build, as
// a phone's page does: tests/web's droplab.js) and posts its D; the
// results are the phones' values.  Bad input from a phone (junk D, a gamma
// outside the registry's range or off the grid, other fields, an oversized
// body, a flood) is refused with its reason; the presenter's run goes on
// unaffected.  Usage: node sweep.mjs DROPLAB WEBDIR
import { request } from 'node:http';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { check, finish, startServer, getState, sleep } from './common.mjs';

const [droplab, webdir] = process.argv.slice(2);
const require = createRequire(import.meta.url);
const DroplabWeb = require(`${webdir}/droplab.js`);
const factory = require(`${webdir}/droplab-model.js`);
const { Model } = await DroplabWeb.load(readFileSync(`${webdir}/droplab-model.wasm`), factory);

// One HTTP request from a given loopback address: {status, body}.
function http(port, from, method, path, body) {
  return new Promise((resolve, reject) => {
    const q = request({ host: '127.0.0.1', port, path, method, localAddress: from,
      headers: body != null ? { 'Content-Type': 'application/x-www-form-urlencoded', 'Content-Length': Buffer.byteLength(body) } : {} },
    (r) => { let d = ''; r.on('data', (c) => { d += c; }); r.on('end', () => resolve({ status: r.statusCode, body: d })); });
    q.on('error', reject);
    if (body != null) q.write(body);
    q.end();
  });
}

const srv = await startServer(droplab, ['--speed', 'slow10']);
try {
  const port = srv.port;
  const before = await getState(srv.base);
  // 30 phones, each its own address and its own model run
  const phones = Array.from({ length: 30 }, (_, k) => `127.0.0.${10 + k}`);
  const posted = [];
  for (const from of phones) {
    const t = JSON.parse((await http(port, from, 'GET', '/api/sweep/task')).body);
    const m = new Model();
    m.set('bath', 'gamma_ratio', t.gamma);
    m.start('converged', 0);
    const r = m.ensemble('diffusion', t.starts, t.T_max);
    m.dispose();
    const res = await http(port, from, 'POST', '/api/sweep', `gamma=${t.gamma}&D=${r.D}`);
    posted.push({ gamma: t.gamma, D: r.D, status: res.status });
  }
  check('30 phones posted their D', posted.every((p) => p.status === 202), posted.filter((p) => p.status !== 202).map((p) => p.status).join(' '));
  check('each phone got its own gamma (the fewest results first)', new Set(posted.map((p) => p.gamma)).size === 30);
  let sw = JSON.parse((await http(port, '127.0.0.1', 'GET', '/api/sweep')).body);
  check('the sweep holds the 30 results', sw.accepted === 30 && sw.points.length === 30, `accepted ${sw.accepted}, ${sw.points.length} points`);
  const same = posted.every((p) => sw.points.some((q) => Math.abs(q[0] - p.gamma) < 1e-12 && Math.abs(q[1] - p.D) <= 1e-9 * p.D && q[2] === 1));
  check('the results are the phones\' values', same);
  // the 30 gammas handed out first are 1.000 ... 1.029: at the threshold
  // there is no wave to push the droplet (D = 0), above it D grows
  const mean = (a) => a.reduce((s, q) => s + q[1], 0) / a.length;
  const lo = sw.points.filter((q) => q[0] <= 1.0005), hi = sw.points.filter((q) => q[0] >= 1.02);
  check('D rises with the forcing (the physics, from the phones)', lo.length === 1 && hi.length >= 5 && mean(hi) > mean(lo),
    `D ${mean(lo)} at 1.000, ${mean(hi).toFixed(4)} over 1.020 ... 1.029`);

  // bad input from a phone: refused with the reason, nothing recorded
  const g = sw.grid[5];
  const bad = [
    ['junk D', `gamma=${g}&D=abc`, 400, /D: 'abc' is not a number/],
    ['D nan', `gamma=${g}&D=nan`, 400, /D:/],
    ['D inf', `gamma=${g}&D=inf`, 400, /not a finite number/],
    ['negative D', `gamma=${g}&D=-0.5`, 400, /out of range/],
    ['huge D', `gamma=${g}&D=1e9`, 400, /out of range: allowed 0 to 5/],
    ['gamma outside the registry', 'gamma=2.5&D=0.05', 400, /out of range: allowed 0 to 2/],
    ['gamma off the grid', 'gamma=1.0305&D=0.05', 400, /not one of the sweep's values/],
    ['another field', `gamma=${g}&D=0.05&x=1`, 400, /exactly gamma=G&D=V/],
    ['fields swapped', `D=0.05&gamma=${g}`, 400, /expected gamma=/],
    ['empty body', '', 400, /gamma=G&D=V/],
    ['oversized body', `gamma=${g}&D=0.05` + '0'.repeat(200), 413, /at most 128 bytes/],
  ];
  for (const [what, body, status, re] of bad) {
    const r = await http(port, '127.0.0.200', 'POST', '/api/sweep', body);
    check(`refused: ${what}`, r.status === status && re.test(r.body), `${r.status} ${r.body.slice(0, 100)}`);
  }
  // a flood from one phone: one result a second
  const flood = [];
  for (let i = 0; i < 10; i++) flood.push((await http(port, '127.0.0.201', 'POST', '/api/sweep', `gamma=${g}&D=0.05`)).status);
  check('a flood from one phone is rate-limited', flood[0] === 202 && flood.slice(1).every((s) => s === 429), flood.join(' '));
  // a gamma full of results is closed
  const g2 = sw.grid[sw.grid.length - 1];
  const fill = [];
  for (let i = 0; i < 18; i++) fill.push((await http(port, `127.0.1.${i + 1}`, 'POST', '/api/sweep', `gamma=${g2}&D=0.07`)).status);
  check('at most 16 results a gamma', fill.filter((s) => s === 202).length === 16 - (sw.points.find((q) => q[0] === g2) || [0, 0, 0])[2] &&
    fill.slice(-2).every((s) => s === 400), fill.join(' '));
  sw = JSON.parse((await http(port, '127.0.0.1', 'GET', '/api/sweep')).body);
  check('refusals are counted, not recorded', sw.refused >= bad.length - 1 && sw.limited >= 9, `refused ${sw.refused}, limited ${sw.limited}`);
  await sleep(300);
  const after = await getState(srv.base);
  check('the presenter\'s run is unaffected', after.frame.gamma === before.frame.gamma && after.server.frames > before.server.frames &&
    after.frame.scene === before.frame.scene, `gamma ${after.frame.gamma}, frames ${before.server.frames} -> ${after.server.frames}`);
  const page = await http(port, '127.0.0.1', 'GET', '/');
  check('the page is still served', page.status === 200);
} finally {
  srv.proc.kill('SIGTERM');
}
finish();
