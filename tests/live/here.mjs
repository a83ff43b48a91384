// SPDX-License-Identifier: MIT
// "Run here" in headless Chromium: the exported lesson, offline, switches
// from its recording to the WebAssembly model itself; gamma changed on the page reaches the model;
// the droplet and the wave drawn are where the model's frame puts them and
// the histogram drawn is the model's (checked in pixels, and the checks
// shown to fail on a wrong state); the static page of make web runs the
// same way from a folder; a phone on the live page runs its own gamma.
// Usage: node here.mjs LESSON.html WEBDIR DROPLAB
import puppeteer from 'puppeteer-core';
import { PNG } from 'pngjs';
import { pathToFileURL } from 'node:url';
import { createServer } from 'node:http';
import { readFileSync } from 'node:fs';
import { join, extname } from 'node:path';
import { check, finish, launchChromium, checkSide, rgb, near, sleep, waitFor, WAVE, startServer, getState } from './common.mjs';

const [lesson, webdir, droplab] = process.argv.slice(2);

// The histogram view's bars from the statistics (a density over the bins,
// y from 0 to 1.1 times the highest of the bars and the fitted normal's
// peak): for the tallest bar, a pixel 4 px inside its top is the bar's
// colour and one 6 px above it is not.  Returns the failures.
function checkHist(png, s, plot, shiftBins = 0) {
  const [l, t, w, h] = plot;
  const nb = s.hist.counts.length, bw = (s.hist.hi - s.hist.lo) / nb;
  const total = s.hist.counts.reduce((a, b) => a + b, 0);
  const dens = s.hist.counts.map((k) => (total ? k / (total * bw) : 0));
  const pdfPeak = s.sd > 0 ? 1 / (s.sd * Math.sqrt(2 * Math.PI)) : 0;
  const peak = Math.max(1e-3, ...dens, pdfPeak) * 1.1;
  const i = dens.indexOf(Math.max(...dens)) + shiftBins;
  const X = (v) => l + (v - s.hist.lo) / (s.hist.hi - s.hist.lo) * w;
  const Y = (d) => t + h - d / peak * h;
  const px = (X(s.hist.lo + i * bw) + X(s.hist.lo + (i + 1) * bw)) / 2 - 0.5;
  const top = Y(dens[dens.indexOf(Math.max(...dens))]);
  const bad = [];
  const inside = rgb(png, px, top + 4), above = rgb(png, px, top - 6);
  if (!near(inside, WAVE, 14)) bad.push(`bar ${i}: 4 px inside its top (${px.toFixed(1)}, ${(top + 4).toFixed(1)}) is ${inside}`);
  if (near(above, WAVE, 14)) bad.push(`bar ${i}: 6 px above its top is bar-coloured`);
  return bad;
}

async function frozen(page) {
  // the model paused on the page: the frame drawn is the model's frame now
  await page.evaluate(() => window.droplab.send({ pause: '1' }));
  await sleep(300);
  return page.evaluate(() => ({ frame: window.droplab.here.frame(), drawn: window.droplab.drawn,
    stats: window.droplab.statsDrawn, cfg: window.droplab.config }));
}

const { browser, close } = await launchChromium(puppeteer);
let server;
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 800, deviceScaleFactor: 1 });
  await page.setRequestInterception(true);
  const requested = [], errors = [];
  page.on('request', (q) => { if (q.url().startsWith('file:')) q.continue(); else { requested.push(q.url()); q.abort(); } });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(pathToFileURL(lesson).href, { waitUntil: 'load' });
  // the lesson plays its recording and offers to run the model here
  await waitFor('the recording playing', () => page.evaluate(() => window.droplab.frames > 3), 10000);
  check('the lesson offers "run here"', !(await page.$eval('#here', (e) => e.hidden)));
  await page.click('#here');
  await waitFor('the model running in the lesson', () => page.evaluate(() => !!(window.droplab.here && window.droplab.frames > 5)), 15000);
  check('the lesson runs the model here', (await page.$eval('#role', (e) => e.textContent)).includes('running here'));
  check('the lesson\'s controls are enabled', !(await page.$eval('#gamma-value', (e) => e.disabled)));

  // gamma typed on the page reaches the model
  await page.evaluate(() => window.droplab.send({ speed: 'real' }));
  await page.$eval('#gamma-value', (e) => { e.value = '1.030'; e.dispatchEvent(new Event('change')); });
  await sleep(200);
  const g1 = await page.evaluate(() => window.droplab.here.frame().gamma);
  check('gamma changed on the page is the model\'s', g1 === 1.03, `model gamma ${g1}`);
  const refused = await page.evaluate(() => { window.droplab.send({ gamma: '2.5' }); return document.getElementById('notice').textContent; });
  check('a gamma outside the registry\'s range is refused with its reason', /out of range: allowed 0 to 2/.test(refused), refused);

  // the erratic regime for a while: the droplet moves, the histogram spreads
  await page.$eval('#gamma-value', (e) => { e.value = '1.047'; e.dispatchEvent(new Event('change')); });
  await sleep(3000);
  let s = await frozen(page);
  const plot = (await page.$eval('#side', (c) => c.dataset.plot)).split(',').map(Number);
  const png = PNG.sync.read(await (await page.$('#side')).screenshot());
  const bad = checkSide(png, s.frame, s.cfg, plot);
  check('side view: droplet and wave where the model\'s frame puts them', bad.length === 0, bad.slice(0, 4).join('; '));
  check('side view check refuses a state 40 px off', checkSide(png, s.frame, s.cfg, plot, 40).length > 0);
  const hplot = (await page.$eval('#hist', (c) => c.dataset.plot)).split(',').map(Number);
  let hpng = PNG.sync.read(await (await page.$('#hist')).screenshot());
  const badH = checkHist(hpng, s.stats, hplot);
  check('histogram drawn is the model\'s (erratic, gamma 1.047)', badH.length === 0 && s.stats.n > 30, badH.join('; ') + ` n = ${s.stats.n}, sd ${s.stats.sd}`);
  const sdErratic = s.stats.sd, x1 = s.frame.x;
  // below the Faraday threshold there is no wave: the droplet bounces in place
  await page.$eval('#gamma-value', (e) => { e.value = '0.900'; e.dispatchEvent(new Event('change')); });
  await page.$eval('#x0', (e) => { e.value = '0.25'; });
  await page.click('#restart'); // from rest on a flat bath: no slope, no horizontal push
  await page.evaluate(() => window.droplab.send({ pause: '0' }));
  await sleep(2500);
  s = await frozen(page);
  hpng = PNG.sync.read(await (await page.$('#hist')).screenshot());
  const badH2 = checkHist(hpng, s.stats, hplot);
  check('histogram drawn is the model\'s (gamma 0.9)', badH2.length === 0 && s.stats.n > 30, badH2.join('; ') + ` n = ${s.stats.n}`);
  check('the histogram check refuses a bar 8 bins off', checkHist(hpng, s.stats, hplot, 8).length > 0);
  check('below threshold the velocities collapse to 0 (the model\'s, drawn)', s.stats.sd < 0.2 * sdErratic,
    `sd ${s.stats.sd} against ${sdErratic} cm/s`);
  const xa = await page.evaluate(() => window.droplab.here.frame().x);
  await page.evaluate(() => window.droplab.send({ pause: '0' }));
  await sleep(1000);
  const xb = await page.evaluate(() => window.droplab.here.frame().x);
  check('below threshold the droplet stays where it is', Math.abs(xb - xa) < 1e-9, `x ${xa} then ${xb} (erratic run ended at ${x1})`);
  check('the lesson asks the network for nothing', requested.length === 0, requested.join(' '));
  check('no script errors in the lesson', errors.length === 0, errors.join('; '));
  await page.close();

  // a phone on the live page: "run here" loads the model from droplab live
  const srv = await startServer(droplab, ['--speed', 'slow10']);
  try {
    const ph = await browser.newPage();
    const phErrors = [];
    ph.on('pageerror', (e) => phErrors.push(String(e)));
    ph.on('console', (m) => { if (m.type() === 'error') phErrors.push(m.text()); });
    await ph.goto(`${srv.base}/`, { waitUntil: 'load' });
    await waitFor('the presenter\'s frames', () => ph.evaluate(() => window.droplab.frames >= 3));
    check('a viewer is offered "run here"', !(await ph.$eval('#here', (e) => e.hidden)));
    await ph.click('#here');
    await waitFor('the phone\'s own model', () => ph.evaluate(() => !!(window.droplab.here && window.droplab.frames > 10)), 15000);
    await ph.$eval('#gamma-value', (e) => { e.value = '1.020'; e.dispatchEvent(new Event('change')); });
    await sleep(300);
    const mine = await ph.evaluate(() => window.droplab.here.frame().gamma);
    const server = (await getState(srv.base)).frame.gamma;
    check('the phone runs its own gamma, the presenter\'s run is untouched', mine === 1.02 && server === 1.047,
      `phone ${mine}, presenter ${server}`);
    // the phone joins the class sweep; the projected page draws its D
    await ph.click('#sweep-join');
    await waitFor('the phone\'s D sent', () => ph.$eval('#notice', (e) => /sent to the teacher/.test(e.textContent)), 20000);
    const sent = await ph.$eval('#notice', (e) => e.textContent);
    const pr = await browser.newPage();
    await pr.setViewport({ width: 1280, height: 800, deviceScaleFactor: 1 });
    const prErrors = [];
    pr.on('pageerror', (e) => prErrors.push(String(e)));
    await pr.goto(`${srv.base}/#token=${srv.token}`, { waitUntil: 'load' });
    await waitFor('the converged curve on the presenter\'s page', () => pr.evaluate(() =>
      !!(window.droplab.sweepCurve && window.droplab.sweep && window.droplab.sweepCurve.length === window.droplab.sweep.grid.length)), 60000);
    await sleep(1200); // the next statistics redraw the panel with the whole curve
    const sw = await pr.evaluate(() => ({ sw: window.droplab.sweepDrawn, curve: window.droplab.sweepCurve }));
    const dplot = (await pr.$eval('#dt', (c) => c.dataset.plot)).split(',').map(Number);
    const dpng = PNG.sync.read(await (await pr.$('#dt')).screenshot());
    const [l, t, w, h] = dplot, grid = sw.sw.grid, pt = sw.sw.points[0];
    const ymax = Math.max(1e-3, ...sw.sw.points.map((p) => p[1] + (p[3] || 0)), ...sw.curve.map((p) => p[1]), 0) * 1.1;
    const X = (x) => l + (x - (Math.min(...grid) - 0.002)) / (Math.max(...grid) - Math.min(...grid) + 0.004) * w;
    const Y = (y) => t + h - (y + 0.05 * ymax) / (1.05 * ymax) * h;
    check('the projected page draws the phone\'s D(gamma)', near(rgb(dpng, X(pt[0]), Y(pt[1])), [0xd6, 0x27, 0x28], 14) &&
      (await pr.$eval('#dt-caption', (e) => e.textContent)).includes('class sweep'),
      `${sent}; dot at (${X(pt[0]).toFixed(1)}, ${Y(pt[1]).toFixed(1)}) is ${rgb(dpng, X(pt[0]), Y(pt[1]))}`);
    check('the sweep dot check refuses a wrong D', !near(rgb(dpng, X(pt[0]), Y(pt[1] + 0.3 * ymax)), [0xd6, 0x27, 0x28], 14));
    check('the converged curve is the model\'s: 0 at threshold, rising', sw.curve[0][1] === 0 && sw.curve[sw.curve.length - 1][1] > 0.02,
      `D(1.000) = ${sw.curve[0][1]}, D(1.047) = ${sw.curve[sw.curve.length - 1][1]}`);
    check('no script errors on the presenter\'s page', prErrors.length === 0, prErrors.join('; '));
    await pr.close();
    check('no script errors on the phone (CSP allows the model)', phErrors.length === 0, phErrors.join('; '));
  } finally {
    srv.proc.kill('SIGTERM');
  }

  // the static page of make web, from a plain file server
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm' };
  server = createServer((req, res) => {
    const name = req.url === '/' ? 'index.html' : req.url.slice(1);
    if (!/^[\w.-]+$/.test(name)) { res.writeHead(404); res.end(); return; }
    try {
      const body = readFileSync(join(webdir, name));
      res.writeHead(200, { 'Content-Type': types[extname(name)] || 'application/octet-stream' });
      res.end(body);
    } catch (e) { res.writeHead(404); res.end(); }
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  const st = await browser.newPage();
  const stErrors = [];
  st.on('pageerror', (e) => stErrors.push(String(e)));
  await st.goto(`http://127.0.0.1:${server.address().port}/`, { waitUntil: 'load' });
  await waitFor('the static page running', () => st.evaluate(() => !!(window.droplab.here && window.droplab.frames > 5)), 15000);
  const f = await st.evaluate(() => window.droplab.here.frame());
  check('the static page runs the model', f.scene === 'converged' && f.t_s > 0, `scene ${f.scene}, t ${f.t_s} s`);
  check('no script errors on the static page', stErrors.length === 0, stErrors.join('; '));
} finally {
  if (server) server.close();
  await close();
}
finish();
