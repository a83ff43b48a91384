// SPDX-License-Identifier: MIT
// droplab live in a real browser (Debian's Chromium, headless, driven by
// puppeteer-core): the page loads, frames arrive, moving the gamma slider
// changes the server's gamma, and screenshots show the droplet and the wave
// where the streamed state puts them; the exported lesson plays offline.
//   node browser.mjs DROPLAB OUTDIR LESSON.html
import puppeteer from 'puppeteer-core';
import { PNG } from 'pngjs';
import { copyFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { check, finish, startServer, getState, waitFor, sleep, launchChromium, rgb, near,
  DROP, checkSide } from './common.mjs';

const [droplab, outdir, lesson] = process.argv.slice(2);
// a shaker's session log at gamma/gamma_F = 1.030 (the file is the contract)
const session = join(outdir, 'session.csv');
writeFileSync(session, '# droplab shaker session log\n' +
  't_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event\n' +
  '0.000000,running,1.03,0.3,0.3,80,""\n');
const srv = await startServer(droplab, ['--scene', 'paper', '--x0', '0.25', '--speed', 'slow10',
  '--duration', '120', '--quiet', '--follow', session]);
const { browser, close } = await launchChromium(puppeteer);
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 1150, deviceScaleFactor: 1 });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`${srv.base}/#token=${srv.token}`, { waitUntil: 'load' });

  // frames arrive, and keep arriving
  const n1 = await waitFor('10 frames', () => page.evaluate(() => window.droplab.frames >= 10 && window.droplab.frames));
  await sleep(1000);
  const n2 = await page.evaluate(() => window.droplab.frames);
  check('frames arrive over the stream', n2 - n1 >= 10, `${n2 - n1} frames in 1 s`);
  const t1 = await page.evaluate(() => window.droplab.frame.T);
  await sleep(500);
  const t2 = await page.evaluate(() => window.droplab.frame.T);
  check('the model runs (frame time advances)', t2 > t1, `T ${t1} -> ${t2}`);
  check('the stats arrive (x(t) grows)', await page.evaluate(() => window.droplab.stats && window.droplab.stats.xt.length > 2));

  const driven = await waitFor('the shaker\'s gamma', () => page.evaluate(() =>
    !document.getElementById('driven').hidden && document.getElementById('driven').textContent), 5000);
  check('the page says the shaker drives it', driven === 'driven by shaker: \u03b3/\u03b3F = 1.030', driven);

  // the slider: dragged to about 1.02 (range 0..2 from the registry)
  const before = (await getState(srv.base)).frame.gamma;
  const box = await (await page.$('#gamma-range')).boundingBox();
  const range = await page.$eval('#gamma-range', (e) => [Number(e.min), Number(e.max)]);
  check('the slider range is the registry\'s', range[0] === 0 && range[1] === 2, range.join('..'));
  // drag the thumb from where it is to about 1.03, as a hand would
  const at = (g) => box.x + 8 + (box.width - 16) * (g - range[0]) / (range[1] - range[0]);
  await page.mouse.move(at(before), box.y + box.height / 2);
  await page.mouse.down();
  for (let k = 1; k <= 5; k++) await page.mouse.move(at(before + (1.02 - before) * k / 5), box.y + box.height / 2);
  await page.mouse.up();
  const want = Number(await page.$eval('#gamma-range', (e) => e.value));
  check('the slider moved', Math.abs(want - before) > 1e-3 && Math.abs(want - 1.02) < 0.008, `slider ${want}, from ${before}`);
  const got = await waitFor('the server\'s gamma', async () => {
    const g = (await getState(srv.base)).frame.gamma;
    return Math.abs(g - want) < 1e-9 ? g : null;
  }, 5000).catch(() => (null));
  check('the server\'s gamma follows the slider', got !== null, `server ${got}, slider ${want}, before ${before}`);
  await waitFor('the page to show it', () => page.evaluate((w) => Math.abs(window.droplab.frame.gamma - w) < 1e-9, want));
  // the text follows at the page's next drawing (requestAnimationFrame)
  const tookOver = await waitFor('the shaker\'s line to go', () => page.evaluate(() =>
    document.getElementById('driven').hidden), 3000).catch(() => false);
  check('the presenter took over from the shaker', tookOver);

  // pause, so that the screenshot and the server's state are the same instant
  await page.click('#pause');
  await waitFor('a paused frame', () => page.evaluate(() => window.droplab.frame.paused === 1), 5000);
  await sleep(300);
  const server = (await getState(srv.base)).frame;
  const drawn = await page.evaluate(() => window.droplab.drawn);
  check('the page drew the server\'s paused state', server.paused === 1 && drawn.T === server.T &&
    drawn.x === server.x && drawn.y === server.y, `page T ${drawn.T}, server T ${server.T}`);
  const cfg = await page.evaluate(() => window.droplab.config);
  const side = await page.$('#side');
  const plot = (await page.$eval('#side', (c) => c.dataset.plot)).split(',').map(Number);
  const png = PNG.sync.read(await side.screenshot());
  const bad = checkSide(png, server, cfg, plot);
  check('side view: droplet and wave where the streamed state says', bad.length === 0, bad.slice(0, 4).join('; '));
  // the check itself can fail: the same picture against a state 40 px off
  check('side view check refuses a wrong state', checkSide(png, server, cfg, plot, 40).length > 0);
  // top view: the droplet at its angle on the channel's centreline
  const top = PNG.sync.read(await (await page.$('#top')).screenshot());
  const R = cfg.channel_r_mm, s = (top.width / 2 - 24) / (R + cfg.channel_w_mm / 2);
  const tx = top.width / 2 + R * s * Math.cos(server.angle), ty = top.height / 2 - R * s * Math.sin(server.angle);
  check('top view: droplet at its angle', near(rgb(top, tx, ty), DROP, 12), `(${tx.toFixed(1)}, ${ty.toFixed(1)}) ${rgb(top, tx, ty)}`);
  check('top view check refuses the opposite angle', !near(rgb(top, top.width - tx, top.height - ty), DROP, 12));
  // a viewer without the token cannot change the run
  const viewer = await browser.newPage();
  await viewer.goto(`${srv.base}/`, { waitUntil: 'load' });
  await waitFor('viewer frames', () => viewer.evaluate(() => window.droplab.frames >= 3));
  check('a viewer\'s controls are disabled', await viewer.$eval('#gamma-range', (e) => e.disabled));
  const r = await viewer.evaluate(() => fetch('/api/control', { method: 'POST', body: 'gamma=1.01',
    headers: { 'Content-Type': 'application/x-www-form-urlencoded' } }).then((x) => x.status));
  check('a viewer\'s change without the token is refused', r === 403, `status ${r}`);
  await viewer.close();
  // resume and let the statistics grow a little for the README's picture
  await page.click('#pause');
  if (process.env.DROPLAB_SCREENSHOT_OUT) {
    // the README's picture: the erratic regime at real time for a while, so
    // that the histogram and d(t) have filled in, then slow motion
    await page.evaluate(() => window.droplab.send({ gamma: '1.047', speed: 'real' }));
    await sleep(40000);
    await page.evaluate(() => window.droplab.send({ speed: 'slow10' }));
  }
  await sleep(1500);
  const shot = join(outdir, 'live.png');
  await page.screenshot({ path: shot });
  if (process.env.DROPLAB_SCREENSHOT_OUT) copyFileSync(shot, process.env.DROPLAB_SCREENSHOT_OUT);
  check('no script errors on the page', errors.length === 0, errors.join('; '));

  // the exported lesson, offline: every request but the file itself is refused
  const off = await browser.newPage();
  await off.setViewport({ width: 1280, height: 1150, deviceScaleFactor: 1 });
  await off.setRequestInterception(true);
  const requested = [];
  off.on('request', (q) => {
    if (q.url().startsWith('file:')) q.continue(); else { requested.push(q.url()); q.abort(); }
  });
  const offErrors = [];
  off.on('pageerror', (e) => offErrors.push(String(e)));
  await off.goto(pathToFileURL(lesson).href, { waitUntil: 'load' });
  const f1 = await waitFor('recorded frames', () => off.evaluate(() => window.droplab.frames >= 5 && window.droplab.frames), 5000);
  await sleep(700);
  const f2 = await off.evaluate(() => window.droplab.frames);
  check('the lesson plays offline', f2 > f1 && (await off.evaluate(() => window.droplab.offline)), `${f2 - f1} frames in 0.7 s`);
  check('the lesson asks the network for nothing', requested.length === 0, requested.join(' '));
  check('no script errors in the lesson', offErrors.length === 0, offErrors.join('; '));
  // the lesson's drawing is checked like the live one, on a frame it drew
  const shotOff = await off.evaluate(async () => {
    await new Promise((res) => requestAnimationFrame(res));
    return window.droplab.drawn;
  });
  // the recording keeps playing: freeze it on the frame drawn by stopping timers
  await off.evaluate(() => { const id = setTimeout(() => {}, 0); for (let i = 0; i <= id; i++) clearTimeout(i); });
  // a lesson that runs the model here (WebAssembly) keeps drawing: pause it
  await off.evaluate(() => window.droplab.here && window.droplab.send({ pause: '1' }));
  await sleep(100);
  const frameOff = await off.evaluate(() => window.droplab.drawn);
  const cfgOff = await off.evaluate(() => window.droplab.config);
  const plotOff = (await off.$eval('#side', (c) => c.dataset.plot)).split(',').map(Number);
  const pngOff = PNG.sync.read(await (await off.$('#side')).screenshot());
  const badOff = checkSide(pngOff, frameOff, cfgOff, plotOff);
  check('lesson side view: droplet and wave where the recording says', shotOff && badOff.length === 0, badOff.slice(0, 4).join('; '));
  writeFileSync(join(outdir, 'lesson.png'), PNG.sync.write(pngOff));
} finally {
  await close();
  srv.proc.kill('SIGTERM');
}
finish();
