// Browser check of the 3-D scenes (plain node + playwright-core, headless Chromium with
// SwiftShader WebGL). Writes pages with the rollgen binary, opens them from file:// and
// asserts: no console error or page error, no request outside the folder, the canvas drew
// pixels other than its background, two times differ after setTime, and the play button
// toggles playing().
//
//   NODE_PATH=/tmp/npmw/node_modules node tests/browser/scene.test.js
//
// Environment: ROLLGEN (the binary; default $CARGO_TARGET_DIR/release/rollgen, else
// target/release/rollgen), CHROMIUM (default /usr/bin/chromium), SCENE_SHOTS (a folder to
// keep the screenshots in; default a temporary one).
'use strict';

const assert = require('assert');
const fs = require('fs');
const os = require('os');
const path = require('path');
const { execFileSync } = require('child_process');
const { chromium } = require('playwright-core');

const ROOT = path.resolve(__dirname, '..', '..');
const BIN = process.env.ROLLGEN ||
  path.join(process.env.CARGO_TARGET_DIR || path.join(ROOT, 'target'), 'release', 'rollgen');
const OUT = fs.mkdtempSync(path.join(os.tmpdir(), 'rollgen-scene-'));
const SHOTS = process.env.SCENE_SHOTS || path.join(OUT, 'shots');
fs.mkdirSync(SHOTS, { recursive: true });
const BACKGROUND = [0xf3, 0xf5, 0xf7];

// The pages: a spec at its operating point, and scenarios' runs (level ground, an incline).
const PAGES = [
  { name: 'bicycle_view', args: ['view', 'model-specs/bicycle_whipple.toml'] },
  // The Gyrover on its 20° incline, upright at its operating point (β = 90°).
  { name: 'gyrover_incline_view', args: ['view', 'model-specs/gyrover_system2.toml'] },
  { name: 'bicycle_5ms_run', args: ['view', '--scenario', 'model-specs/scenarios/bicycle_5ms.toml'], run: true },
  { name: 'incline_run', args: ['view', '--scenario', 'model-specs/scenarios/incline_state_feedback.toml'], run: true },
];

function build(p) {
  const dir = path.join(OUT, p.name);
  execFileSync(BIN, p.args.concat(['--out', dir]), { cwd: ROOT, stdio: ['ignore', 'ignore', 'inherit'] });
  return path.join(dir, 'index.html');
}

// Pixels of a PNG screenshot that differ from the background, and from another screenshot,
// counted by decoding the PNGs in the page (no image library needed in node).
async function countPixels(page, pngA, pngB) {
  return page.evaluate(async ([a, b, bg]) => {
    async function pixels(b64) {
      const img = new Image();
      img.src = 'data:image/png;base64,' + b64;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(img, 0, 0);
      return ctx.getImageData(0, 0, c.width, c.height).data;
    }
    const pa = await pixels(a);
    const pb = b ? await pixels(b) : null;
    let notBackground = 0, differ = 0;
    for (let i = 0; i < pa.length; i += 4) {
      const d = Math.abs(pa[i] - bg[0]) + Math.abs(pa[i + 1] - bg[1]) + Math.abs(pa[i + 2] - bg[2]);
      if (d > 30) notBackground++;
      if (pb && Math.abs(pa[i] - pb[i]) + Math.abs(pa[i + 1] - pb[i + 1]) + Math.abs(pa[i + 2] - pb[i + 2]) > 30) differ++;
    }
    return { total: pa.length / 4, notBackground, differ };
  }, [pngA.toString('base64'), pngB ? pngB.toString('base64') : null, BACKGROUND]);
}

async function check(browser, p) {
  const file = build(p);
  const page = await browser.newPage({ viewport: { width: 1000, height: 800 } });
  const errors = [];
  const outside = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => { if (!r.url().startsWith('file://') && !r.url().startsWith('data:')) outside.push(r.url()); });
  await page.goto('file://' + file);
  await page.waitForSelector('div.rollgen-scene[data-drawn]', { timeout: 30000 });
  const div = page.locator('div.rollgen-scene');
  assert.strictEqual(await div.getAttribute('data-drawn'), '1', `${p.name}: the scene was not drawn: ${await div.innerText()}`);
  const id = await div.getAttribute('data-scene');
  const canvas = page.locator('div.rollgen-scene canvas');
  const api = (expr) => page.evaluate(([id, expr]) => {
    const s = window.rollgenScenes[id];
    return Function('s', 'return ' + expr)(s);
  }, [id, expr]);
  const frames = await api('s.frames');
  const times = await page.evaluate((id) => window.ROLLGEN_SCENES[id].t, id);
  await api(`s.setTime(${times[0]})`);
  const first = await canvas.screenshot();
  fs.writeFileSync(path.join(SHOTS, `${p.name}_start.png`), first);
  const drawn = await countPixels(page, first, null);
  assert.ok(drawn.notBackground > 0.02 * drawn.total,
    `${p.name}: only ${drawn.notBackground} of ${drawn.total} pixels differ from the background`);
  const result = { page: p.name, frames, pixels: drawn.total, drawn: drawn.notBackground };
  // The frames' axes are drawn: hiding them changes the picture.
  const axes = page.locator('div.rollgen-scene label.rs-axes input');
  await axes.click();
  await page.waitForTimeout(100);
  const toggled = await countPixels(page, first, await canvas.screenshot());
  assert.ok(toggled.differ > 50, `${p.name}: the axes checkbox changed ${toggled.differ} pixels`);
  await axes.click();
  result.axes = toggled.differ;
  if (p.run) {
    assert.ok(frames > 1, `${p.name}: a run has ${frames} frames`);
    const mid = times[Math.floor(times.length / 2)];
    await api(`s.setTime(${mid})`);
    assert.ok(Math.abs((await api('s.time()')) - mid) < 1e-9, `${p.name}: setTime did not set the time`);
    const later = await canvas.screenshot();
    fs.writeFileSync(path.join(SHOTS, `${p.name}_mid.png`), later);
    const d = await countPixels(page, first, later);
    assert.ok(d.differ > 0.002 * d.total, `${p.name}: t = ${times[0]} and t = ${mid} differ in ${d.differ} pixels only`);
    result.differ = d.differ;
    const button = page.locator('div.rollgen-scene button.rs-play');
    assert.strictEqual(await api('s.playing()'), false);
    await button.click();
    assert.strictEqual(await api('s.playing()'), true, `${p.name}: play did not start`);
    await page.waitForTimeout(300);
    assert.ok((await api('s.time()')) > mid, `${p.name}: the time did not advance while playing`);
    await button.click();
    assert.strictEqual(await api('s.playing()'), false, `${p.name}: pause did not stop`);
    const end = times[times.length - 1];
    await api(`s.setTime(${end})`);
    fs.writeFileSync(path.join(SHOTS, `${p.name}_end.png`), await canvas.screenshot());
  }
  assert.deepStrictEqual(errors, [], `${p.name}: console errors`);
  assert.deepStrictEqual(outside, [], `${p.name}: requests outside the folder`);
  await page.close();
  return result;
}

// Without WebGL the div says so, and nothing throws.
async function checkNoWebgl(p) {
  const file = path.join(OUT, p.name, 'index.html');
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-webgl', '--disable-3d-apis', '--no-first-run'],
  });
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto('file://' + file);
  await page.waitForSelector('div.rollgen-scene[data-drawn]', { timeout: 30000 });
  const text = await page.locator('div.rollgen-scene').innerText();
  assert.match(text, /WebGL/, `without WebGL the scene says: ${text}`);
  assert.deepStrictEqual(errors, []);
  await browser.close();
}

(async () => {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  try {
    for (const p of PAGES) console.log(JSON.stringify(await check(browser, p)));
  } finally {
    await browser.close();
  }
  await checkNoWebgl(PAGES[0]);
  console.log(`scene.test.js: ${PAGES.length} pages and the no-WebGL message passed; screenshots in ${SHOTS}`);
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
