// The checks every rollgen page must pass in a real browser.
"use strict";
const assert = require("assert");
const { open } = require("./lib");

// Load `file` and check: no console errors, nothing fetched but files, every formula typeset
// (none failed, as many as the page says it has), every figure loaded, the tables sort, and
// every 3-D scene drew and moves. Returns the opened page (for screenshots) and what was seen.
async function checkPage(browser, file) {
  const o = await open(browser, file);
  const { page } = o;
  const seen = { file };
  const foreign = o.requests.filter((u) => !u.startsWith("file://") && !u.startsWith("data:"));
  assert.deepStrictEqual(foreign, [], `${file}: requests outside the file system`);
  const f = await page.evaluate(() => ({
    formulas: +document.body.dataset.formulas,
    typeset: +document.body.dataset.typeset,
    errors: document.body.dataset.formulaErrors,
    katexErrors: document.querySelectorAll(".katex-error, .math-error").length,
    katexNodes: document.querySelectorAll(".math > .katex").length,
  }));
  assert.strictEqual(f.errors, "0", `${file}: KaTeX failed on ${f.errors} formulas`);
  assert.strictEqual(f.katexErrors, 0, `${file}: KaTeX error nodes`);
  assert.strictEqual(f.typeset, f.formulas, `${file}: typeset ${f.typeset} of ${f.formulas} formulas`);
  assert.strictEqual(f.katexNodes, f.formulas, `${file}: ${f.katexNodes} rendered formula nodes for ${f.formulas} formulas`);
  seen.formulas = f.formulas;
  seen.figures = await checkFigures(page, file);
  seen.sorted = await checkSort(page, file);
  const ids = await page.$$eval(".rollgen-scene", (d) => d.map((x) => x.dataset.scene));
  assert.deepStrictEqual(o.errors, [], `${file}: console errors`);
  if (ids.length <= SCENES_PER_LOAD) {
    seen.scenes = await checkScenes(page, file, ids);
  } else {
    // Headless Chromium's software WebGL (SwiftShader) crashed the page after about a dozen
    // scene starts in one page's life (2 runs in 6): a report's scenes are checked in
    // batches, each on a fresh load of the page.
    seen.scenes = 0;
    for (let k = 0; k < ids.length; k += SCENES_PER_LOAD) {
      const b = await open(browser, file);
      seen.scenes += await checkScenes(b.page, file, ids.slice(k, k + SCENES_PER_LOAD));
      assert.deepStrictEqual(b.errors, [], `${file}: console errors`);
      await b.context.close();
    }
  }
  assert.deepStrictEqual(o.errors, [], `${file}: console errors`);
  return { o, seen };
}

const SCENES_PER_LOAD = 5;

async function checkFigures(page, file) {
  await page.evaluate(async () => {
    for (const img of document.images) { img.loading = "eager"; }
    await Promise.all([...document.images].map((img) => img.decode().catch(() => {})));
  });
  const bad = await page.evaluate(() => [...document.images].filter((i) => !(i.complete && i.naturalWidth > 0)).map((i) => i.src));
  assert.deepStrictEqual(bad, [], `${file}: figures that did not load`);
  const uncaptioned = await page.evaluate(() => [...document.querySelectorAll("figure")].filter((f) => !(f.querySelector("figcaption") && f.querySelector("figcaption").textContent.trim())).length);
  assert.strictEqual(uncaptioned, 0, `${file}: figures without a caption`);
  return page.evaluate(() => document.images.length);
}

// Click the first sortable column twice: ascending then descending, rows reordered.
async function checkSort(page, file) {
  const tables = await page.$$("table.sortable");
  if (tables.length === 0) return 0;
  const th = await tables[0].$("th");
  const col = async () => tables[0].$$eval("tbody tr", (rows) => rows.map((r) => r.cells[0].textContent));
  const before = await col();
  await th.click();
  assert.strictEqual(await th.getAttribute("aria-sort"), "ascending", `${file}: the table did not sort`);
  const asc = await col();
  await th.click();
  const desc = await col();
  assert.deepStrictEqual([...asc].sort((a, b) => a.localeCompare(b)), [...before].sort((a, b) => a.localeCompare(b)), `${file}: sorting lost rows`);
  assert.deepStrictEqual([...asc].reverse(), desc, `${file}: descending is not ascending reversed`);
  return tables.length;
}

// Every scene: drew (non-background pixels), moves when time advances, and its controls work.
async function checkScenes(page, file, ids) {
  for (const id of ids) {
    const sel = `.rollgen-scene[data-scene="${id}"]`;
    // A page with many scenes starts each with the button in its place.
    await page.$eval(sel, (d) => d.scrollIntoView({ block: "center" }));
    const start = await page.$(`${sel} button.rs-start`);
    if (start) await start.click();
    await page.waitForSelector(`${sel}[data-drawn="1"]`, { timeout: 30000 });
    assert.ok(await page.$(`${sel} canvas`), `${file}: scene ${id} has no canvas`);
    const api = (f, ...a) => page.evaluate(([id, f, a]) => { const s = window.rollgenScenes[id]; return s[f](...a); }, [id, f, a]);
    await api("pause");
    const frames = await page.evaluate((id) => window.rollgenScenes[id].frames, id);
    // The canvas read back in the page (scaled to 200 px wide): faster than a screenshot.
    const pixels = (t) => page.evaluate(([sel, id, t]) => new Promise((done) => {
      window.rollgenScenes[id].setTime(t);
      requestAnimationFrame(() => requestAnimationFrame(() => {
        const c = document.querySelector(sel + " canvas");
        const w = 200, h = Math.max(1, Math.round(200 * c.height / c.width));
        const x = document.createElement("canvas"); x.width = w; x.height = h;
        const g = x.getContext("2d"); g.drawImage(c, 0, 0, w, h);
        const d = g.getImageData(0, 0, w, h).data;
        let n = 0; const sum = [];
        for (let i = 0; i < d.length; i += 4) {
          if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 24) n++;
          sum.push(d[i] + d[i + 1] + d[i + 2]);
        }
        done({ n, total: w * h, sum });
      }));
    }), [sel, id, t]);
    const a = await pixels(await page.evaluate((id) => window.ROLLGEN_SCENES[id].t[0], id));
    assert.ok(a.n > a.total / 100, `${file}: scene ${id} drew ${a.n} of ${a.total} pixels off the background`);
    if (frames > 1) {
      const end = await page.evaluate((id) => { const t = window.ROLLGEN_SCENES[id].t; return t[t.length - 1]; }, id);
      const b = await pixels(end);
      const changed = a.sum.filter((v, i) => Math.abs(v - b.sum[i]) > 24).length;
      assert.ok(changed > 0, `${file}: scene ${id} looks the same at its start and at t = ${end}`);
      // The controls: the time slider moves the scene, the speed select slows it, the
      // button plays and pauses.
      const t0 = await page.evaluate((id) => window.ROLLGEN_SCENES[id].t[0], id);
      await page.$eval(`${sel} input.rs-slider`, (e) => { e.value = "500"; e.dispatchEvent(new Event("input")); });
      const mid = await api("time");
      assert.ok(Math.abs(mid - (t0 + end) / 2) <= 1e-6 * Math.max(1, Math.abs(end)), `${file}: scene ${id}: the slider at half way set t = ${mid}`);
      await page.selectOption(`${sel} select.rs-speed`, "0.25");
      await api("setTime", t0);
      // Two clicks in one task (no animation frame between them): play, then pause.
      const [on, off] = await page.$eval(`${sel} button.rs-play`, (b, id) => {
        const s = window.rollgenScenes[id];
        b.click(); const a = s.playing(); b.click(); return [a, s.playing()];
      }, id);
      assert.deepStrictEqual([on, off], [true, false], `${file}: scene ${id}: the button did not play then pause`);
      // Playing advances the time; a paused scene keeps it.
      await page.$eval(`${sel} button.rs-play`, (b) => b.click());
      await page.waitForTimeout(300);
      const moved = await page.$eval(`${sel} button.rs-play`, (b, id) => {
        const s = window.rollgenScenes[id]; const t = s.time(); if (s.playing()) b.click(); return t;
      }, id);
      assert.ok(moved > t0, `${file}: scene ${id}: time did not advance while playing`);
      await page.waitForTimeout(200);
      assert.strictEqual(await api("time"), moved, `${file}: scene ${id}: time moved while paused`);
    }
  }
  return ids.length;
}

module.exports = { checkPage };
