// Shared helpers of rollgen's browser tests: launch Debian's Chromium headless, load a page
// from the file system, record console errors and every request, compare screenshots with
// reviewed snapshots within a pixel tolerance.
"use strict";
const fs = require("fs");
const path = require("path");
const { chromium } = require("playwright-core");
const { PNG } = require("pngjs");
const pixelmatch = require("pixelmatch");

const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
const ARGS = [
  "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
  "--disable-sync", "--no-first-run", "--font-render-hinting=none",
];

async function launch() {
  if (!fs.existsSync(CHROMIUM)) return null;
  return chromium.launch({ executablePath: CHROMIUM, args: ARGS });
}

// Open `file` in a fresh page; returns { page, errors, requests }.
async function open(browser, file, viewport = { width: 1280, height: 800 }) {
  const context = await browser.newContext({ viewport, deviceScaleFactor: 1 });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => errors.push(`page error: ${e.message}`));
  page.on("request", (r) => requests.push(r.url()));
  page.on("requestfailed", (r) => errors.push(`request failed: ${r.url()} ${r.failure() && r.failure().errorText}`));
  await page.goto("file://" + path.resolve(file), { waitUntil: "load" });
  await page.waitForSelector("body[data-ready='1']", { timeout: 60000 });
  return { page, context, errors, requests };
}

// Compare a PNG buffer with tests/browser/snapshots/NAME.png. A missing or differing snapshot
// writes NAME.new.png beside it for review and fails; UPDATE_SNAPSHOTS=1 accepts.
function compareSnapshot(name, png, tolerance = 0.01) {
  const dir = path.join(__dirname, "snapshots");
  fs.mkdirSync(dir, { recursive: true });
  const file = path.join(dir, name + ".png");
  const fresh = path.join(dir, name + ".new.png");
  if (process.env.UPDATE_SNAPSHOTS === "1") {
    fs.writeFileSync(file, png);
    return `${name}: snapshot written`;
  }
  if (!fs.existsSync(file)) {
    fs.writeFileSync(fresh, png);
    throw new Error(`${name}: no reviewed snapshot; wrote ${fresh} for review`);
  }
  const a = PNG.sync.read(fs.readFileSync(file));
  const b = PNG.sync.read(png);
  if (a.width !== b.width || a.height !== b.height) {
    fs.writeFileSync(fresh, png);
    throw new Error(`${name}: ${b.width}x${b.height}, the snapshot is ${a.width}x${a.height}; wrote ${fresh}`);
  }
  const diff = pixelmatch(a.data, b.data, null, a.width, a.height, { threshold: 0.1 });
  const frac = diff / (a.width * a.height);
  if (frac > tolerance) {
    fs.writeFileSync(fresh, png);
    throw new Error(`${name}: ${(100 * frac).toFixed(2)} % of pixels differ (tolerance ${100 * tolerance} %); wrote ${fresh}`);
  }
  if (fs.existsSync(fresh)) fs.unlinkSync(fresh);
  return `${name}: ${(100 * frac).toFixed(3)} % of pixels differ (tolerance ${100 * tolerance} %)`;
}

// How many pixels of a PNG differ from the colour of its corner.
function nonBackground(png) {
  const p = PNG.sync.read(png);
  const bg = [p.data[0], p.data[1], p.data[2]];
  let n = 0;
  for (let i = 0; i < p.data.length; i += 4) {
    if (Math.abs(p.data[i] - bg[0]) + Math.abs(p.data[i + 1] - bg[1]) + Math.abs(p.data[i + 2] - bg[2]) > 24) n++;
  }
  return n;
}

function samePixels(a, b) {
  const x = PNG.sync.read(a), y = PNG.sync.read(b);
  return x.width === y.width && x.height === y.height &&
    pixelmatch(x.data, y.data, null, x.width, x.height, { threshold: 0.05 }) === 0;
}

module.exports = { launch, open, compareSnapshot, nonBackground, samePixels };
