// SPDX-License-Identifier: MIT
// The projector checks of droplab live's page (tests/live/browser.mjs):
// what is on the screen and where, the text sizes, the token's absence,
// the QR code against the one printed in the terminal.
import { rgb } from './common.mjs';

const PANELS = ['header', '#p-side', '#p-info', '#p-xt', '#p-hist', '#p-dt'];
const PLOTS = { '#side': [600, 200], '#top': [120, 120], '#xt': [300, 150], '#hist': [300, 150], '#dt': [300, 150] };

// What the page shows, measured in the browser.
export function layout(page) {
  return page.evaluate((panels, plots) => {
    const box = (sel) => {
      const e = document.querySelector(sel);
      if (!e || e.closest('[hidden]') || e.getClientRects().length === 0) return null;
      const b = e.getBoundingClientRect();
      return { x: b.left, y: b.top, w: b.width, h: b.height };
    };
    const boxes = {};
    for (const s of panels.concat(Object.keys(plots), ['#controls', '#qr svg'])) boxes[s] = box(s);
    // every visible piece of text and every control: its font size
    // (subscripts are smaller by design: their base text is measured)
    const sizes = [];
    const walk = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
    for (let n = walk.nextNode(); n; n = walk.nextNode()) {
      const el = n.parentElement;
      if (!n.textContent.trim() || el.closest('sub, option, script, [hidden]') || el.getClientRects().length === 0) continue;
      sizes.push([el.tagName.toLowerCase() + (el.id ? '#' + el.id : ''), parseFloat(getComputedStyle(el).fontSize), n.textContent.trim().slice(0, 30)]);
    }
    for (const el of document.querySelectorAll('input, select, button')) {
      if (el.closest('[hidden]') || el.getClientRects().length === 0) continue;
      sizes.push([el.tagName.toLowerCase() + '#' + el.id, parseFloat(getComputedStyle(el).fontSize), el.value || el.textContent]);
    }
    return { vw: innerWidth, vh: innerHeight, scrollW: document.documentElement.scrollWidth,
      scrollH: document.documentElement.scrollHeight, boxes, sizes, text: document.body.innerText };
  }, PANELS, PLOTS);
}

const inside = (b, L) => b && b.x >= -0.5 && b.y >= -0.5 && b.x + b.w <= L.vw + 0.5 && b.y + b.h <= L.vh + 0.5;
const fmt = (b) => (b ? `${Math.round(b.x)},${Math.round(b.y)} ${Math.round(b.w)}x${Math.round(b.h)}` : 'not shown');

export function checkLayout(check, name, L, { controls, qr }) {
  check(`${name}: one screen, no scrolling`, L.scrollW <= L.vw && L.scrollH <= L.vh,
    `page ${L.scrollW}x${L.scrollH} on ${L.vw}x${L.vh}`);
  const panels = PANELS.concat(controls ? ['#controls'] : []);
  const out = panels.filter((p) => !inside(L.boxes[p], L));
  check(`${name}: every panel within the screen`, out.length === 0, out.map((p) => `${p} ${fmt(L.boxes[p])}`).join('; '));
  check(`${name}: controls ${controls ? 'shown' : 'absent'}`, !!L.boxes['#controls'] === controls);
  const small = Object.entries(PLOTS).filter(([p, [w, h]]) => !L.boxes[p] || L.boxes[p].w < w || L.boxes[p].h < h);
  check(`${name}: every plot large enough to read`, small.length === 0,
    small.map(([p]) => `${p} ${fmt(L.boxes[p])}`).join('; ') || Object.keys(PLOTS).map((p) => `${p} ${fmt(L.boxes[p])}`).join(', '));
  if (qr) {
    const q = L.boxes['#qr svg'];
    check(`${name}: the QR code shown, large enough to scan from a seat`, q && q.w >= 150 && q.h >= 150 && inside(q, L), fmt(q));
  } else {
    check(`${name}: no QR code`, !L.boxes['#qr svg']);
  }
  // the width used: each row of panels spans the screen (no empty third)
  const b = L.boxes;
  const span = (ps) => Math.max(...ps.map((p) => b[p].x + b[p].w)) - Math.min(...ps.map((p) => b[p].x));
  const rows = [['#p-side', '#p-info'], ['#p-xt', '#p-hist', '#p-dt']];
  const used = rows.map((r) => (r.every((p) => b[p]) ? span(r) / L.vw : 0));
  check(`${name}: the panels use the width`, used.every((u) => u >= 0.95), used.map((u) => (100 * u).toFixed(0) + ' %').join(', '));
  const tiny = L.sizes.filter((s) => !(s[1] >= 20));
  const least = Math.min(...L.sizes.map((s) => s[1]));
  check(`${name}: all text at 20 px or more`, tiny.length === 0 && L.sizes.length > 5,
    tiny.slice(0, 4).map((s) => `${s[0]} ${s[1]} px "${s[2]}"`).join('; ') || `${L.sizes.length} texts, smallest ${least} px`);
  check(`${name}: no frame counter`, !/\bframes?\b\s*\d|\bmissed\b/i.test(L.text));
}

// The token nowhere in the texts given (address, DOM, visible text, storage).
export function tokenNowhere(check, name, texts, token) {
  const where = texts.map((t, i) => (String(t).includes(token) ? i : -1)).filter((i) => i >= 0);
  check(`${name}: the token nowhere on the page (address, DOM, text${texts.length > 4 ? ', storage' : ''})`,
    where.length === 0 && token.length === 32, where.length ? `found in item ${where.join(', ')}` : `${texts.length} places`);
}

// The QR code droplab live printed in the terminal (half blocks, two module
// rows a line, 2 modules of quiet zone, light modules drawn) as rows of
// '0'/'1', '1' dark: what the page's configuration should carry.
export function terminalQr(out) {
  const lines = out.split('\n').filter((l) => /^ {2}[\u2588\u2580\u2584 ]+$/.test(l)).map((l) => [...l.slice(2)]);
  if (lines.length < 11) return null;
  const grid = [];
  for (const l of lines) {
    grid.push(l.map((c) => (c === '\u2584' || c === ' ' ? '1' : '0')));
    grid.push(l.map((c) => (c === '\u2580' || c === ' ' ? '1' : '0')));
  }
  const w = lines[0].length - 4;
  return grid.slice(2, 2 + w).map((r) => r.slice(2, 2 + w).join(''));
}

// The QR code's screenshot against its rows: each module's centre dark or
// light as the rows say (the SVG has a 4-module quiet zone, scaled to fit
// its box and centred).  Returns the modules that differ.
export function checkQrPixels(png, rows) {
  const n = rows.length, size = n + 8, scale = Math.min(png.width, png.height) / size;
  const ox = (png.width - scale * size) / 2, oy = (png.height - scale * size) / 2;
  const bad = [];
  if (scale < 3) bad.push(`modules of ${scale.toFixed(1)} px`);
  rows.forEach((r, y) => {
    for (let x = 0; x < n; x++) {
      const c = rgb(png, ox + (x + 4.5) * scale, oy + (y + 4.5) * scale);
      const dark = c[0] + c[1] + c[2] < 3 * 80, light = c[0] + c[1] + c[2] > 3 * 180;
      if (r[x] === '1' ? !dark : !light) bad.push(`module (${x}, ${y}) is ${c}`);
    }
  });
  return bad;
}
