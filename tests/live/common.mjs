// SPDX-License-Identifier: MIT
// Shared by the browser and load tests of droplab live: starting the
// server, Chromium (Debian's, headless), and checking drawn pixels.
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

export function fail(msg) {
  console.log('FAIL: ' + msg);
  process.exitCode = 1;
}

let checks = 0, failures = 0;
const T0 = Date.now();
export function check(name, ok, detail = '') {
  checks++;
  if (process.env.TIMING === '1') name = `[${((Date.now() - T0) / 1000).toFixed(1)} s] ${name}`;
  if (!ok) { failures++; console.log('FAIL: ' + name + (detail ? ': ' + detail : '')); }
  else console.log('ok: ' + name + (detail ? ' (' + detail + ')' : ''));
}
export function finish() {
  console.log(`${checks - failures} passed, ${failures} failed`);
  process.exit(failures ? 1 : 0);
}

// Starts `droplab live` with args; resolves with its port, token, base URL
// (the presenter's, without its fragment), the viewers' URL and the process
// once it has printed them.
export function startServer(droplab, args) {
  return new Promise((resolve, reject) => {
    const p = spawn(droplab, ['live', '--port', '0', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    p.stderr.on('data', (d) => { if (process.env.VERBOSE === '1') process.stderr.write(d); });
    p.stdout.on('data', (d) => {
      out += d;
      const m = /port (\d+)\n[\s\S]*viewers [^\n]*: (http:\S+)[\s\S]*presenter [^\n]*: (http:\S+)\/#token=([0-9a-f]{32})\n/.exec(out);
      if (m) resolve({ proc: p, port: Number(m[1]), viewer: m[2], base: m[3], token: m[4], out });
    });
    p.on('exit', (code) => reject(new Error('droplab live exited with ' + code + ': ' + out)));
  });
}

export async function getState(base) {
  const r = await fetch(base + '/api/state');
  return r.json();
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export async function waitFor(what, fn, ms = 10000) {
  const t0 = Date.now();
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error('timed out waiting for ' + what);
    await sleep(100);
  }
}

// Debian's Chromium, headless, with the flags this sandbox-less, network-less
// machine needs, on a fresh profile.
export async function launchChromium(puppeteer) {
  const profile = mkdtempSync(join(tmpdir(), 'droplab-chromium-'));
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    userDataDir: profile,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--disable-dev-shm-usage'],
  });
  const close = async () => { await browser.close(); rmSync(profile, { recursive: true, force: true }); };
  return { browser, close };
}

// RGB at (x, y) of a decoded PNG (pngjs).
export function rgb(png, x, y) {
  x = Math.round(x); y = Math.round(y);
  const i = (png.width * y + x) << 2;
  return [png.data[i], png.data[i + 1], png.data[i + 2]];
}
export function near(c, ref, tol) {
  return Math.abs(c[0] - ref[0]) <= tol && Math.abs(c[1] - ref[1]) <= tol && Math.abs(c[2] - ref[2]) <= tol;
}
export const DROP = [0xd6, 0x27, 0x28], WAVE = [0x9e, 0xca, 0xe1];

// The side view's geometry, computed here from the streamed frame, the
// configuration and the plot rectangle (not from the page's own mapping):
// x in [wx0, wx0 + span] wavelengths across the plot, heights in Y from
// ylo to yhi up it.
export function sideGeometry(frame, cfg, plot) {
  const [l, t, w, h] = plot;
  const span = (frame.psi.length - 1) * frame.wdx;
  const X = (x) => l + (x - frame.wx0) / span * w;
  const Y = (y) => t + h - (y - frame.ylo) / (frame.yhi - frame.ylo) * h;
  const rx = Math.max(2, w * (cfg.R_mm / cfg.lambda_mm) / span);
  const ry = Math.max(2, h * cfg.R_star / (frame.yhi - frame.ylo));
  return { X, Y, rx, ry, l, t, w, h };
}

// Checks a screenshot of the side canvas against the frame: the droplet's
// centre is droplet-coloured, and at every wave sample away from the
// droplet the pixel 5 px below the surface is the wave's fill and 5 px above
// is not (the line is 2 px wide and its slope stays under 2 px/px on this
// view, so 5 px clears it and its anti-aliasing).  Returns the failures.
export function checkSide(png, frame, cfg, plot, shift = 0) {
  const g = sideGeometry(frame, cfg, plot);
  const bad = [];
  const dx = g.X(frame.x) + shift, dy = g.Y(frame.y);
  const c = rgb(png, dx, dy);
  if (!near(c, DROP, 12)) bad.push(`droplet centre (${dx.toFixed(1)}, ${dy.toFixed(1)}) is ${c}`);
  let checked = 0;
  frame.psi.forEach((psi, i) => {
    const x = frame.wx0 + i * frame.wdx, px = g.X(x) + shift, py = g.Y(psi);
    if (px < g.l + 3 || px > g.l + g.w - 3 || py < g.t + 8 || py > g.t + g.h - 8) return;
    if (Math.abs(px - dx) < g.rx + 8 && Math.abs(py - dy) < g.ry + 12) return;
    checked++;
    const below = rgb(png, px, py + 5), above = rgb(png, px, py - 5);
    if (!near(below, WAVE, 12)) bad.push(`x = ${x.toFixed(2)}: 5 px below the surface is ${below}`);
    if (near(above, WAVE, 12)) bad.push(`x = ${x.toFixed(2)}: 5 px above the surface is wave-coloured`);
  });
  if (checked < frame.psi.length / 2) bad.push(`only ${checked} wave samples in view`);
  return bad;
}
