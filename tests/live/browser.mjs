// SPDX-License-Identifier: MIT
// droplab live in a real browser (Debian's Chromium, headless, driven by
// puppeteer-core), at a projector's 1280x800: the projected (presenter's)
// page and a viewer's page fit on one screen with 20 px text, the token is
// nowhere on either, the presenter can change the run (slider, pause,
// step, reset) and a viewer cannot, screenshots show the droplet and the
// wave where the streamed state puts them, the QR code drawn is the
// viewers' URL's; the exported lesson plays offline with pause, step,
// speed and reset.
//   node browser.mjs DROPLAB OUTDIR LESSON.html
import puppeteer from 'puppeteer-core';
import { PNG } from 'pngjs';
import { copyFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { check, finish, startServer, getState, waitFor, sleep, launchChromium, rgb, near,
  DROP, checkSide } from './common.mjs';
import { layout, checkLayout, tokenNowhere, terminalQr, checkQrPixels } from './layout.mjs';

const [droplab, outdir, lesson] = process.argv.slice(2);
const VIEW = { width: 1280, height: 800, deviceScaleFactor: 1 };
// a shaker's finished session log at gamma/gamma_F = 1.030 (the file is the contract)
const session = join(outdir, 'session.csv');
writeFileSync(session, '# droplab shaker session log\n' +
  't_s,state,gamma_over_gammaF,level_fullscale,target_fullscale,frequency_hz,event\n' +
  '0.000000,running,1.03,0.3,0.3,80,""\n');
// on a loopback address that is not 127.0.0.1: the server treats it as a
// room's network (the viewers' URL gets its QR code) and stays on this machine
const srv = await startServer(droplab, ['--listen', '127.0.0.2', '--scene', 'paper', '--x0', '0.25',
  '--speed', 'real', '--duration', '120', '--quiet', '--follow', session]);
const { browser, close } = await launchChromium(puppeteer);
try {
  const page = await browser.newPage();
  await page.setViewport(VIEW);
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
  await waitFor('stats with d(t)', () => page.evaluate(() => window.droplab.statsDrawn && window.droplab.statsDrawn.dt.length > 5), 15000);

  // the projected page: the presenter's, token gone from the address bar
  check('the presenter\'s page is the presenter\'s', await page.evaluate(() => window.droplab.presenter));
  tokenNowhere(check, 'presenter', await page.evaluate(() => [location.href, document.documentElement.outerHTML,
    document.body.innerText, JSON.stringify(window.droplab)]).then((a) => a.concat([page.url()])), srv.token);
  checkLayout(check, 'projected page', await layout(page), { controls: true, qr: true });

  // the viewers' URL and its QR code: the server's, drawn as the terminal's
  const cfg = await page.evaluate(() => window.droplab.config);
  check('the page shows the viewers\' URL', await page.$eval('#viewer-url', (e) => e.textContent).then((t) => t.includes(srv.viewer)),
    srv.viewer);
  const term = terminalQr(srv.out);
  check('the page\'s QR code is the one printed for the viewers\' URL', term && JSON.stringify(term) === JSON.stringify(cfg.viewer.qr),
    `${term && term.length} and ${cfg.viewer.qr.length} modules a side`);
  const qrBad = checkQrPixels(PNG.sync.read(await (await page.$('#qr svg')).screenshot()), cfg.viewer.qr);
  check('the QR code drawn has its modules where the server put them', qrBad.length === 0, qrBad.slice(0, 3).join('; '));

  // d(t) in the CLI's units: the lag axis ends at 30 samples at 30 Hz = 1 s = 40 T_F
  const dr = await page.evaluate(() => {
    const s = window.droplab.statsDrawn, c = window.droplab.config;
    return { range: document.getElementById('dt').dataset.range.split(',').map(Number),
      pts: window.droplabViews.diffusionPoints(s, c), raw: s.dt, T: c.T_F_s, lam: c.lambda_mm };
  });
  const lastLag = dr.raw[dr.raw.length - 1][0];
  check('d(t): the lag axis in T_F', Math.abs(dr.range[1] - lastLag / dr.T) < 1e-9 && Math.abs(dr.range[1] - 40) < 1e-6,
    `axis to ${dr.range[1]}, last lag ${lastLag} s`);
  const dmax = Math.max(...dr.raw.map((p) => p[1])) * dr.T / (dr.lam * dr.lam);
  check('d(t): values in lambda_F^2/T_F', dr.range[3] >= dmax && dr.range[3] < 1.2 * dmax + 1e-12,
    `axis to ${dr.range[3]}, largest d ${dmax} (${(dmax * dr.lam * dr.lam / dr.T).toFixed(2)} mm^2/s)`);

  // the finished session log: said, its gamma kept (not followed down)
  const driven = await waitFor('the shaker\'s gamma', () => page.evaluate(() =>
    !document.getElementById('driven').hidden && document.getElementById('driven').textContent), 5000);
  check('the page says the shaker drives it', driven === 'driven by shaker: \u03b3/\u03b3F = 1.030', driven);
  const ended = await page.$eval('#notice', (e) => e.textContent);
  check('the page says the shaker\'s log ended', /log ended/.test(ended), ended);

  // the slider: dragged to about 1.02 (range 0..2 from the registry)
  const before = (await getState(srv.base)).frame.gamma;
  const box = await (await page.$('#gamma-range')).boundingBox();
  const range = await page.$eval('#gamma-range', (e) => [Number(e.min), Number(e.max)]);
  check('the slider range is the registry\'s', range[0] === 0 && range[1] === 2, range.join('..'));
  const at = (g) => box.x + 8 + (box.width - 16) * (g - range[0]) / (range[1] - range[0]);
  await page.mouse.move(at(before), box.y + box.height / 2);
  await page.mouse.down();
  for (let k = 1; k <= 5; k++) await page.mouse.move(at(before + (1.02 - before) * k / 5), box.y + box.height / 2);
  await page.mouse.up();
  const want = Number(await page.$eval('#gamma-range', (e) => e.value));
  check('the slider moved', Math.abs(want - before) > 1e-3 && Math.abs(want - 1.02) < 0.01, `slider ${want}, from ${before}`);
  const got = await waitFor('the server\'s gamma', async () => {
    const g = (await getState(srv.base)).frame.gamma;
    return Math.abs(g - want) < 1e-9 ? g : null;
  }, 5000).catch(() => (null));
  check('the server\'s gamma follows the slider', got !== null, `server ${got}, slider ${want}, before ${before}`);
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
  const plot = (await page.$eval('#side', (c) => c.dataset.plot)).split(',').map(Number);
  const png = PNG.sync.read(await (await page.$('#side')).screenshot());
  const bad = checkSide(png, server, cfg, plot);
  check('side view: droplet and wave where the streamed state says', bad.length === 0, bad.slice(0, 4).join('; '));
  check('side view check refuses a wrong state', checkSide(png, server, cfg, plot, 40).length > 0);
  // top view: the droplet at its angle on the channel's centreline
  const top = PNG.sync.read(await (await page.$('#top')).screenshot());
  // (the ring centred in the canvas below a 24 px line for its label, 9 px from the edge)
  const [cx, cy] = [top.width / 2, 12 + top.height / 2];
  const s = (Math.min(top.width, top.height - 24) / 2 - 9) / (cfg.channel_r_mm + cfg.channel_w_mm / 2);
  const R = cfg.channel_r_mm * s, tx = cx + R * Math.cos(server.angle), ty = cy - R * Math.sin(server.angle);
  check('top view: droplet at its angle', near(rgb(top, tx, ty), DROP, 12), `(${tx.toFixed(1)}, ${ty.toFixed(1)}) ${rgb(top, tx, ty)}`);
  check('top view check refuses the opposite angle', !near(rgb(top, 2 * cx - tx, 2 * cy - ty), DROP, 12));

  // step: one frame of the speed in force (real time: 40 T_F a second at
  // 80 Hz, 30 frames a second), still paused
  await page.click('#step');
  const stepped = await waitFor('a stepped frame', async () => {
    const f = (await getState(srv.base)).frame;
    return f.T !== server.T ? f : null;
  }, 5000);
  check('step: one frame further, still paused', Math.abs(stepped.T - server.T - server.rate / 30) < 1e-6 &&
    server.rate === 40 && stepped.paused === 1,
    `T ${server.T} -> ${stepped.T}, paused ${stepped.paused}`);

  // reset: back to the start's settings from changed ones
  await page.evaluate(() => window.droplab.send({ speed: 'slow100', scene: 'converged' }));
  await waitFor('the changes', async () => (await getState(srv.base)).frame.scene === 'converged', 5000);
  await page.click('#reset');
  const reset = await waitFor('the reset', async () => {
    const f = (await getState(srv.base)).frame;
    return f.scene === 'paper' ? f : null;
  }, 5000);
  check('reset: the start\'s scene, gamma and speed, running', reset.gamma === 1.047 && reset.speed === 'real' &&
    reset.paused === 0, `${reset.scene}, gamma ${reset.gamma}, ${reset.speed}, paused ${reset.paused}`);
  const nReset = await waitFor('statistics of the new run', () => page.evaluate(() =>
    window.droplab.stats && window.droplab.stats.n < 30 && window.droplab.stats.n + 1), 5000).catch(() => 0);
  check('reset: the statistics start again', nReset > 0, `n ${nReset - 1}`);

  // a reload keeps the presenter's control (this tab), and still no token shown
  await page.reload({ waitUntil: 'load' });
  await waitFor('frames after the reload', () => page.evaluate(() => window.droplab.frames >= 3));
  check('after a reload the presenter still controls', await page.evaluate(() => window.droplab.presenter &&
    !document.getElementById('controls').hidden));
  tokenNowhere(check, 'reloaded presenter', await page.evaluate(() => [location.href,
    document.documentElement.outerHTML, document.body.innerText]), srv.token);

  // a viewer: the viewers' URL, on the same screen size
  const viewer = await browser.newPage();
  await viewer.setViewport(VIEW);
  await viewer.goto(srv.viewer, { waitUntil: 'load' });
  await waitFor('viewer frames', () => viewer.evaluate(() => window.droplab.frames >= 3 && window.droplab.statsDrawn));
  check('a viewer has no controls', await viewer.evaluate(() => !window.droplab.presenter &&
    document.getElementById('controls').hidden));
  tokenNowhere(check, 'viewer', await viewer.evaluate(() => [location.href, document.documentElement.outerHTML,
    document.body.innerText, JSON.stringify(window.droplab), JSON.stringify(sessionStorage),
    JSON.stringify(localStorage), document.cookie]), srv.token);
  checkLayout(check, 'viewer\'s page', await layout(viewer), { controls: false, qr: true });
  const g0 = (await getState(srv.base)).frame.gamma;
  const codes = await viewer.evaluate(() => Promise.all([{}, { 'X-Droplab-Token': '0'.repeat(32) }].map((h) =>
    fetch('/api/control', { method: 'POST', body: 'gamma=1.01',
      headers: { 'Content-Type': 'application/x-www-form-urlencoded', ...h } }).then((x) => x.status))));
  check('a viewer\'s change, without or with a wrong token, is refused', codes.every((c) => c === 403), codes.join(', '));
  check('and the run is unchanged', (await getState(srv.base)).frame.gamma === g0);
  // a token of an earlier server in the tab: refused at the first change, the page a viewer's
  await viewer.evaluate(() => sessionStorage.setItem('droplab-token ' + location.host, '0'.repeat(32)));
  await viewer.reload({ waitUntil: 'load' });
  await waitFor('frames after the reload', () => viewer.evaluate(() => window.droplab.frames >= 3));
  const stale0 = await viewer.evaluate(() => window.droplab.presenter);
  await viewer.click('#pause');
  const stale = await waitFor('the refusal', () => viewer.evaluate(() => !window.droplab.presenter &&
    document.getElementById('controls').hidden && document.getElementById('notice').textContent), 5000).catch(() => '');
  check('a stale token: refused, said, the page a viewer\'s', stale0 && /not the presenter/.test(stale) &&
    (await getState(srv.base)).frame.paused === 0, stale);
  await viewer.close();

  if (process.env.DROPLAB_SCREENSHOT_OUT) {
    // the README's picture: the erratic regime at real time for a while, so
    // that the histogram and d(t) have filled in, then slow motion
    await page.evaluate(() => window.droplab.send({ gamma: '1.047' }));
    await sleep(40000);
    await page.evaluate(() => window.droplab.send({ speed: 'slow10' }));
  }
  await sleep(800);
  const shot = join(outdir, 'live.png');
  await page.screenshot({ path: shot });
  if (process.env.DROPLAB_SCREENSHOT_OUT) copyFileSync(shot, process.env.DROPLAB_SCREENSHOT_OUT);
  check('no script errors on the page', errors.length === 0, errors.join('; '));
  await page.close();

  // the exported lesson, offline: every request but the file itself is refused
  const off = await browser.newPage();
  await off.setViewport(VIEW);
  await off.setRequestInterception(true);
  const requested = [];
  off.on('request', (q) => {
    if (q.url().startsWith('file:') || q.url().startsWith('data:')) q.continue(); else { requested.push(q.url()); q.abort(); }
  });
  const offErrors = [];
  off.on('pageerror', (e) => offErrors.push(String(e)));
  await off.goto(pathToFileURL(lesson).href, { waitUntil: 'load' });
  const i1 = await waitFor('recorded frames', () => off.evaluate(() => window.droplab.frames >= 5 && window.droplab.frameIndex), 5000);
  await sleep(700);
  const i2 = await off.evaluate(() => window.droplab.frameIndex);
  check('the lesson plays offline', i2 > i1 && (await off.evaluate(() => window.droplab.offline)), `frame ${i1} -> ${i2} in 0.7 s`);
  checkLayout(check, 'lesson', await layout(off), { controls: true, qr: false });
  // pause holds the frame; step moves one on
  await off.click('#pause');
  const p1 = await off.evaluate(() => window.droplab.frameIndex);
  await sleep(600);
  const p2 = await off.evaluate(() => window.droplab.frameIndex);
  check('the lesson pauses', p1 === p2 && (await off.$eval('#pause', (e) => e.textContent)) === 'run', `frame ${p1} -> ${p2}`);
  await off.click('#step');
  const p3 = await off.evaluate(() => window.droplab.frameIndex);
  check('the lesson steps one frame', p3 === p2 + 1, `frame ${p2} -> ${p3}`);
  await off.keyboard.press('ArrowRight'); // the step button still focused: the page's key all the same
  const p4 = await off.evaluate(() => window.droplab.frameIndex);
  await off.keyboard.press('ArrowLeft'); // no key of the page's: nothing
  check('the right arrow steps too', p4 === p3 + 1 && (await off.evaluate(() => window.droplab.frameIndex)) === p4,
    `frame ${p3} -> ${p4}`);
  // the lesson's drawing is checked like the live one, on the frame it holds
  await sleep(200);
  const frameOff = await off.evaluate(() => window.droplab.drawn);
  const cfgOff = await off.evaluate(() => window.droplab.config);
  const plotOff = (await off.$eval('#side', (c) => c.dataset.plot)).split(',').map(Number);
  const pngOff = PNG.sync.read(await (await off.$('#side')).screenshot());
  const badOff = checkSide(pngOff, frameOff, cfgOff, plotOff);
  check('lesson side view: droplet and wave where the recording says', frameOff.seq === p4 + 1 && badOff.length === 0,
    badOff.slice(0, 4).join('; '));
  // speed: real time plays 10 times the model time of slow10 (it was recorded at slow10)
  // (measured between two of the player's ticks: its clock against the
  // wall clock it read at each)
  const rateAt = async (speed) => {
    await off.select('#speed', speed);
    await off.click('#pause'); // run
    await sleep(100);
    const a = await off.evaluate(() => [window.droplab.player.clock, window.droplab.player.wall]);
    await sleep(800);
    const b = await off.evaluate(() => [window.droplab.player.clock, window.droplab.player.wall,
      window.droplab.frameIndex, window.droplab.player.find(window.droplab.player.clock)]);
    await off.click('#pause'); // pause
    return [(b[0] - a[0]) / ((b[1] - a[1]) / 1000), b[2] === b[3]];
  };
  await off.click('#reset');
  await off.click('#pause');
  const [slow, shownSlow] = await rateAt('slow10'), [fast, shownFast] = await rateAt('real');
  // the player's clock runs at the speed's rate of the wall clock (1e-6:
  // rounding; a tick later than 0.25 s would lose time and fail this)
  check('the lesson\'s speed control works', Math.abs(slow / 0.1 - 1) < 1e-6 && Math.abs(fast - 1) < 1e-6 &&
    shownSlow && shownFast, `slow x10 plays ${slow.toFixed(4)} s of the model a second, real time ${fast.toFixed(4)}`);
  await off.click('#reset');
  await sleep(100);
  const r0 = await off.evaluate(() => [window.droplab.frameIndex, window.droplab.player.playing, window.droplab.player.choice]);
  // (within a second of wall clock of its first frame: 30 frames of slow10)
  check('the lesson resets to its start, playing in slow motion', r0[0] < 30 && r0[1] && r0[2] === 'slow10', r0.join(', '));
  check('the lesson asks the network for nothing', requested.length === 0, requested.join(' '));
  check('no script errors in the lesson', offErrors.length === 0, offErrors.join('; '));
  await off.screenshot({ path: join(outdir, 'lesson.png') });
} finally {
  await close();
  srv.proc.kill('SIGTERM');
}
finish();
