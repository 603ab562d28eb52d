// rollgen's HTML pages in headless Chromium. Usage:
//   node report.test.js OUT [PAGE.html ...]
// OUT is a `rollgen reproduce` folder: its index.html is checked (tests in pages.js) and
// screenshotted (the first screen, the bicycle's equations, a Bode plot, compared with the
// reviewed snapshots in snapshots/); every further PAGE is checked the same way, and the
// first page with a 3-D scene of the bicycle gives its snapshot. Exits 0 when all pass,
// 1 on a failure, 77 when there is no Chromium (the caller says "skipped").
"use strict";
const path = require("path");
const fs = require("fs");
const { launch, open, compareSnapshot } = require("./lib");
const { checkPage } = require("./pages");

async function reportSnapshots(page) {
  const out = [];
  // The derivation times in the models table change from run to run: masked.
  await page.evaluate(() => {
    for (const td of document.querySelectorAll("td")) if (/^[0-9.]+ ms$/.test(td.textContent.trim())) td.textContent = "— ms";
  });
  await page.evaluate(() => window.scrollTo(0, 0));
  out.push(compareSnapshot("report-first-screen", await page.screenshot()));
  const eq = await page.$("#eq-bicycle-whipple");
  if (!eq) throw new Error("index.html has no equations of bicycle_whipple (#eq-bicycle-whipple)");
  await eq.evaluate((d) => { d.open = true; d.scrollIntoView(); });
  await page.waitForTimeout(200);
  const box = await eq.boundingBox();
  out.push(compareSnapshot("bicycle-equations", await page.screenshot({ clip: { x: Math.round(box.x), y: Math.round(box.y), width: 1100, height: 800 } })));
  const bode = await page.$("figure img[src*='_bode_']");
  if (!bode) throw new Error("index.html shows no Bode plot (an image whose name has _bode_)");
  await bode.scrollIntoViewIfNeeded();
  out.push(compareSnapshot("bode-plot", await (await bode.$("xpath=ancestor::figure")).screenshot()));
  return out;
}

async function sceneSnapshot(page) {
  const scene = await page.$(".rollgen-scene[data-scene*='bicycle']");
  if (!scene) return null;
  const id = await scene.evaluate((d) => d.dataset.scene);
  await page.evaluate((id) => { const s = window.rollgenScenes[id]; s.pause(); s.setTime(0); }, id);
  await page.waitForTimeout(200);
  return compareSnapshot("bicycle-3d", await (await scene.$("canvas")).screenshot(), 0.02);
}

async function main() {
  const [out, ...pages] = process.argv.slice(2);
  if (!out) throw new Error("usage: node report.test.js OUT [PAGE.html ...]");
  const browser = await launch();
  if (!browser) { console.log("SKIPPED: no Chromium at /usr/bin/chromium (set CHROMIUM)"); process.exit(77); }
  let failed = 0;
  const run = async (what, f) => {
    try { const r = await f(); console.log(`ok   ${what}${r ? ": " + JSON.stringify(r) : ""}`); }
    catch (e) { failed++; console.log(`FAIL ${what}: ${e.message}`); }
  };
  let bicycle3d = false;
  await run("index.html", async () => {
    const index = path.join(out, "index.html");
    const { o, seen } = await checkPage(browser, index);
    await o.context.close();
    // Screenshots of a fresh load (the checks clicked the tables).
    const fresh = await open(browser, index);
    seen.snapshots = await reportSnapshots(fresh.page);
    await fresh.context.close();
    return seen;
  });
  for (const p of pages) {
    await run(p, async () => {
      const { o, seen } = await checkPage(browser, p);
      if (!bicycle3d) { const s = await sceneSnapshot(o.page); if (s) { seen.snapshot = s; bicycle3d = true; } }
      await o.context.close();
      return seen;
    });
  }
  if (pages.length && !bicycle3d) { failed++; console.log("FAIL no page had a 3-D scene of the bicycle for its snapshot"); }
  await browser.close();
  console.log(failed ? `${failed} failed` : "all passed");
  process.exit(failed ? 1 : 0);
}

main().catch((e) => { console.error(e); process.exit(1); });
