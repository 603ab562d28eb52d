// The checks every rollgen page must pass in a real browser.
"use strict";
const assert = require("assert");
const { open, nonBackground, samePixels } = require("./lib");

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
  seen.scenes = await checkScenes(page, file);
  assert.deepStrictEqual(o.errors, [], `${file}: console errors`);
  return { o, seen };
}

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
async function checkScenes(page, file) {
  const ids = await page.$$eval(".rollgen-scene", (d) => d.map((x) => x.dataset.scene));
  for (const id of ids) {
    const sel = `.rollgen-scene[data-scene="${id}"]`;
    await page.waitForSelector(`${sel}[data-drawn="1"]`, { timeout: 30000 });
    const canvas = await page.$(`${sel} canvas`);
    assert.ok(canvas, `${file}: scene ${id} has no canvas`);
    await canvas.scrollIntoViewIfNeeded();
    const api = (f, ...a) => page.evaluate(([id, f, a]) => { const s = window.rollgenScenes[id]; return s[f](...a); }, [id, f, a]);
    await api("pause");
    const frames = await page.evaluate((id) => window.rollgenScenes[id].frames, id);
    const shot = async (t) => { await api("setTime", t); await page.waitForTimeout(150); return canvas.screenshot(); };
    const a = await shot(0);
    assert.ok(nonBackground(a) > 500, `${file}: scene ${id} drew ${nonBackground(a)} non-background pixels`);
    if (frames > 1) {
      const end = await page.evaluate((id) => { const t = window.ROLLGEN_SCENES[id].t; return t[t.length - 1]; }, id);
      const b = await shot(end);
      assert.ok(!samePixels(a, b), `${file}: scene ${id} looks the same at t = 0 and t = ${end}`);
      const play = await page.$(`${sel} button.rs-play`);
      await play.click();
      assert.strictEqual(await api("playing"), true, `${file}: scene ${id}: play did not start it`);
      await play.click();
      assert.strictEqual(await api("playing"), false, `${file}: scene ${id}: pause did not stop it`);
    }
  }
  return ids.length;
}

module.exports = { checkPage };
