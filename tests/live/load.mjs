// SPDX-License-Identifier: MIT
// droplab live under a class: 60 viewers for 30 s on this 2-core machine.
// The simulation keeps its clock and its frame rate (a slow viewer misses
// frames, the model never waits), memory stays flat, and a viewer that
// stops reading is dropped by the server.
//   node load.mjs DROPLAB [VIEWERS] [SECONDS]
import http from 'node:http';
import { readFileSync } from 'node:fs';
import { check, finish, startServer, getState, sleep } from './common.mjs';

const [droplab, nv = '60', secs = '30'] = process.argv.slice(2);
const VIEWERS = Number(nv), SECONDS = Number(secs), FPS = 30, TIMEOUT = 3;
const srv = await startServer(droplab, ['--speed', 'real', '--fps', String(FPS), '--max-per-ip',
  String(VIEWERS + 10), '--timeout', String(TIMEOUT), '--duration', String(SECONDS + 30), '--quiet']);
const rss = () => Number(/VmRSS:\s+(\d+)/.exec(readFileSync(`/proc/${srv.proc.pid}/status`, 'utf8'))[1]);

// A viewer: counts the frames it receives and the ones the server says it missed.
function viewer(stall) {
  const v = { frames: 0, missed: 0, closed: false, bytes: 0, lastSeq: 0 };
  const req = http.get(srv.base + '/stream', (res) => {
    let buf = '';
    res.setEncoding('utf8');
    res.on('data', (d) => {
      v.bytes += d.length;
      buf += d;
      let k;
      while ((k = buf.indexOf('\n\n')) >= 0) {
        const ev = buf.slice(0, k);
        buf = buf.slice(k + 2);
        if (ev.startsWith('event: frame\n')) {
          const f = JSON.parse(ev.slice(ev.indexOf('data: ') + 6));
          v.frames++;
          v.missed += f.missed;
          v.lastSeq = f.seq;
        }
      }
      // the stalled viewer reads a little, then never again
      if (stall && v.frames >= 20 && !v.pausedAt) { res.pause(); v.pausedAt = Date.now(); }
    });
    res.on('close', () => { v.closed = true; v.closedAt = Date.now(); });
  });
  req.on('error', () => { v.closed = true; v.closedAt = v.closedAt || Date.now(); });
  v.req = req;
  req.on('response', (res) => { v.res = res; });
  return v;
}

const viewers = [];
for (let i = 0; i < VIEWERS - 1; i++) viewers.push(viewer(false));
const stalled = viewer(true);
await sleep(5000);
const s0 = (await getState(srv.base)).server, rss0 = rss();
const seq0 = viewers.map((v) => v.frames);
await sleep((SECONDS - 5) * 1000);
const s1 = (await getState(srv.base)).server, rss1 = rss();
const wall = s1.wall_s - s0.wall_s, sim = s1.sim_s - s0.sim_s, produced = s1.frames - s0.frames;
const got = viewers.map((v, i) => v.frames - seq0[i]);
const minGot = Math.min(...got), open = viewers.filter((v) => !v.closed).length;

check(`${VIEWERS} viewers connected`, s0.viewers_peak >= VIEWERS, `peak ${s0.viewers_peak}`);
check('every reading viewer stays connected', open === VIEWERS - 1, `${open} open`);
// the model's clock is the wall clock at real speed: it advances by the wall
// time of each tick (capped at 0.25 s only after a stall of the process),
// so over 25 s it may lag by at most the ticks that overran by > 0.25 s
check('the simulation keeps real time', Math.abs(sim - wall) <= 0.01 * wall, `model ${sim.toFixed(2)} s in ${wall.toFixed(2)} s`);
// the stream's rate: frames published against ticks due; a tick that
// overruns a period is skipped and counted (late ticks): under 10 % here
check('the stream keeps its rate', produced >= 0.9 * wall * FPS, `${produced} frames in ${wall.toFixed(1)} s, ${s1.late_ticks} late ticks in all`);
// each viewer gets the newest frame when its socket takes it: frames are
// dropped per viewer, never queued; half the rate at least on this machine
check('each viewer receives the stream', minGot >= 0.5 * wall * FPS, `fewest ${minGot} of ${produced}`);
const totalMissed = viewers.reduce((a, v) => a + v.missed, 0);
console.log(`info: frames missed by viewers in all: ${totalMissed}; bytes per viewer ~${Math.round(viewers[0].bytes / 1024)} KiB`);
// memory: every buffer is allocated when a viewer connects; 25 s of
// streaming to 60 of them must not grow the resident set by more than
// 4 MiB (allocator slack; a per-frame leak of 100 bytes would be 9 MiB)
check('memory stays flat', rss1 - rss0 <= 4096, `RSS ${rss0} KiB -> ${rss1} KiB`);
// a paused socket sees no end until it reads again: it reads on now, and
// must come to the end of what the server had sent (the connection closed)
stalled.res.resume();
for (let k = 0; k < 50 && !stalled.closed; k++) await sleep(100);
check('a viewer that stops reading is dropped', stalled.closed && s1.dropped_slow >= 1,
  `server dropped ${s1.dropped_slow}; the stalled viewer's stream ended: ${stalled.closed}`);
for (const v of viewers) v.req.destroy();
stalled.req.destroy();
await sleep(500);
const s2 = (await getState(srv.base)).server;
check('the server goes on after the class leaves', s2.frames > s1.frames, `viewers now ${s2.viewers}`);
srv.proc.kill('SIGTERM');
finish();
