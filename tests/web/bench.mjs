// SPDX-License-Identifier: MIT
// make bench: the WebAssembly model against native on the velocity
// histogram, same machine, same C (web/dl_web.c: dl_web_ensemble; native:
// build/web/native-probe), one thread each: the fastest of REPS runs, wall
// and CPU seconds.  Usage: node tests/web/bench.mjs [BUILD] (from the
// repository root).
import { readFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import { cpus } from 'node:os';

const BUILD = process.argv[2] || 'build';
const require = createRequire(import.meta.url);
const DroplabWeb = require(`${process.cwd()}/${BUILD}/web/droplab.js`);
const factory = require(`${process.cwd()}/${BUILD}/web/droplab-model.js`);
const { Model } = await DroplabWeb.load(readFileSync(`${BUILD}/web/droplab-model.wasm`), factory);
const REPS = 5;
const cases = [['paper', 'histogram', 299, 80], ['converged', 'histogram', 299, 80]];
console.log(`wasm against native, ${cpus()[0].model}, node ${process.version}, fastest of ${REPS}`);
for (const [mode, rule, starts, T] of cases) {
  const m = new Model();
  m.start(mode, 0);
  m.ensemble(rule, 20, 10); // compile and warm up
  let wall = Infinity, cpu = Infinity;
  for (let r = 0; r < REPS; r++) {
    const w0 = performance.now(), c0 = process.cpuUsage();
    m.ensemble(rule, starts, T);
    const c = process.cpuUsage(c0);
    cpu = Math.min(cpu, (c.user + c.system) / 1e6);
    wall = Math.min(wall, (performance.now() - w0) / 1e3);
  }
  m.dispose();
  const nat = JSON.parse(execFileSync(`${BUILD}/web-build/native-probe`,
    ['bench', mode, rule, String(starts), String(T), String(REPS)], { encoding: 'utf8' }));
  console.log(`${mode} ${rule} ${starts} starts x ${T} T_F: native ${nat.wall_s.toFixed(3)} s ` +
    `(cpu ${nat.cpu_s.toFixed(3)}), wasm ${wall.toFixed(3)} s (cpu ${cpu.toFixed(3)}): ` +
    `wasm at ${(nat.wall_s / wall).toFixed(2)}x native speed (cpu ${(nat.cpu_s / cpu).toFixed(2)}x)`);
}
