// @ts-check
// The sensitivity panel end to end (`bash build.sh test` builds dist/ and runs the CLI's
// `sensitivity mas fixtures/demo-child --out out/e2e/cli-mas` and `sensitivity grf
// fixtures/demo-child/kneeload-plates.json --out out/e2e/cli-grf` first): dist/kneeload.html through
// file:// in headless Chromium, the demo child loaded and run, the attachment-site study run on
// the page's pool of workers (progress to the total, the exported mas_sensitivity.csv byte for
// byte the CLI's, the pool's workers gone afterwards), Cancel and a panic in a pool worker
// leaving the page usable, the GRF study on the force-plate demo against the CLI's
// grf_sensitivity.csv; no network request.
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const path = require("path");
const shared = require("./browser.js");
const { ROOT, PAGE, launch } = shared;

const CLI_MAS = path.join(ROOT, "out", "e2e", "cli-mas", "mas_sensitivity.csv");
const CLI_GRF = path.join(ROOT, "out", "e2e", "cli-grf", "grf_sensitivity.csv");
const OUT = path.join(ROOT, "out", "e2e");

let browser;
let requests = [];

test.before(async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  assert.ok(fs.existsSync(CLI_MAS), "the CLI's MAS study is missing: kneeload sensitivity mas fixtures/demo-child --out out/e2e/cli-mas");
  fs.mkdirSync(OUT, { recursive: true });
  browser = await launch();
  browser.context.on("request", (r) => requests.push(r.url()));
});

test.after(async () => {
  if (browser) await browser.close();
});

const networkRequests = () => shared.networkRequests(requests);

async function openWithDemo(button) {
  const { page, errors } = await shared.openPage(browser);
  await page.click(button || "#demo");
  await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 120000 });
  await page.waitForSelector("#sensitivity:not(.hidden)");
  return { page, errors };
}

test("the attachment-site study on the pool: progress to the total, the CLI's CSV byte for byte, the workers gone", async () => {
  requests = [];
  const { page, errors } = await openWithDemo();
  assert.equal(page.workers().length, 1, "the page's own worker only");
  const seen = [];
  await page.exposeFunction("klProgressSeen", (done, total) => seen.push([done, total]));
  await page.evaluate(() => {
    const p = /** @type {HTMLProgressElement} */ (document.getElementById("mas-progress"));
    new MutationObserver(() => window.klProgressSeen(p.value, p.max)).observe(p, { attributes: true });
  });
  await page.click("#mas-run");
  // The pool is at work: more workers than the page's own.
  await page.waitForFunction(() => window.KneeLoadSensitivity.state.progress.done > 0, null, { timeout: 60000 });
  assert.ok(page.workers().length > 1, "the study runs on a pool of workers");
  await page.waitForSelector("#mas-results:not(.hidden)", { timeout: 180000 });
  const progress = await page.evaluate(() => window.KneeLoadSensitivity.state.progress);
  assert.deepEqual(progress, { done: 420, total: 420 });
  assert.ok(seen.some(([d, t]) => d === 420 && t === 420), "the progress bar reached 420 / 420");
  assert.ok(seen.some(([d, t]) => d > 0 && d < t), "the progress bar moved through the study");
  // The pool is terminated after the study.
  await page.waitForFunction(() => window.KneeLoadSensitivity.state.pool === null);
  for (let i = 0; i < 50 && page.workers().length > 1; i++) await page.waitForTimeout(100);
  assert.equal(page.workers().length, 1, "the pool's workers are terminated");

  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#mas-export")]);
  assert.equal(download.suggestedFilename(), "mas_sensitivity.csv");
  const saved = path.join(OUT, "page-mas_sensitivity.csv");
  await download.saveAs(saved);
  const got = fs.readFileSync(saved);
  const want = fs.readFileSync(CLI_MAS);
  assert.ok(
    got.equals(want),
    "mas_sensitivity.csv exported by the page differs from the CLI's (" + got.length + " vs " + want.length + " bytes)"
  );

  // Fig. 4.1-4.4, the table with the significant rows highlighted.
  assert.equal(await page.locator("#mas-figures svg").count(), 4);
  assert.match(await page.textContent("#mas-figures"), /left leg/);
  const rows = await page.locator("#mas-table-rows tbody tr").count();
  assert.equal(rows, 2 * 7 * 6 * 4, "the knee contact force rows by default");
  const significant = want
    .toString()
    .split("\n")
    .slice(1)
    .map((l) => l.split(",").pop())
    .filter((p) => p !== "" && p !== undefined && Number(p) < 0.05).length;
  await page.selectOption("#mas-filter", "significant");
  assert.equal(await page.locator("#mas-table-rows tbody tr.significant").count(), significant);
  const [svg] = await Promise.all([
    page.waitForEvent("download"),
    page.click('figure[data-plot="mas_knee_jcf_dp"] .plot-tools button:nth-child(1)'),
  ]);
  assert.equal(svg.suggestedFilename(), "mas_knee_jcf_dp.svg");
  assert.match(fs.readFileSync(await svg.path(), "utf8"), /^<svg/);
  const [png] = await Promise.all([
    page.waitForEvent("download"),
    page.click('figure[data-plot="mas_knee_jcf_total"] .plot-tools button:nth-child(2)'),
  ]);
  assert.equal(fs.readFileSync(await png.path()).subarray(1, 4).toString(), "PNG");
  await page.screenshot({ path: path.join(OUT, "sensitivity-mas.png"), fullPage: true });
  assert.deepEqual(networkRequests(), [], "the page made network requests");
  assert.deepEqual(errors, [], "errors in the page");
  await page.close();
});

test("Cancel and a panic in a pool worker leave the page usable", async () => {
  requests = [];
  const { page } = await openWithDemo();
  await page.click("#mas-run");
  await page.waitForFunction(() => window.KneeLoadSensitivity.state.progress.done > 0, null, { timeout: 60000 });
  await page.click("#mas-cancel");
  await page.waitForSelector("#sensitivity .info", { timeout: 10000 });
  assert.match(await page.textContent("#sensitivity .info"), /Attachment-site study cancelled/);
  assert.equal(await page.isDisabled("#mas-run"), false);
  assert.equal(await page.isHidden("#mas-progress-panel"), true);
  for (let i = 0; i < 50 && page.workers().length > 1; i++) await page.waitForTimeout(100);
  assert.equal(page.workers().length, 1, "the pool's workers are terminated on Cancel");

  // A panic inside one pool worker: reported, the pool gone, the page still runs.
  const r = await page.evaluate(() => window.KneeLoadSensitivity.runMas({ panicTest: true }));
  assert.equal(r, null);
  assert.match(await page.textContent("#sensitivity .error"), /internal error/);
  assert.match(await page.textContent("#sensitivity .error"), /panic_for_test: a deliberate panic/);
  for (let i = 0; i < 50 && page.workers().length > 1; i++) await page.waitForTimeout(100);
  assert.equal(page.workers().length, 1, "the pool's workers are terminated on an error");

  // A joint-kinetics trial has no ground reactions to scale: a clear message.
  await page.click("#grf-run");
  await page.waitForSelector("#sensitivity .error", { timeout: 30000 });
  assert.match(await page.textContent("#sensitivity .error"), /GRF sensitivity needs force plates/);

  // The page's worker and a new, shorter study still work.
  await page.click("#run");
  await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
  const t = await page.evaluate(() => window.KneeLoadSensitivity.runMas({ trials: 2 }));
  assert.equal(t.tasks, 168);
  assert.equal(await page.isVisible("#mas-results"), true);
  assert.deepEqual(networkRequests(), []);
  await page.close();
});

test("the GRF study on the force-plate demo: Tables 3.4 and 3.5, the CLI's CSV byte for byte", async () => {
  requests = [];
  const { page, errors } = await openWithDemo("#demo-plates");
  await page.click("#grf-run");
  await page.waitForSelector("#grf-results:not(.hidden)", { timeout: 180000 });
  assert.equal(await page.locator("#grf-peaks tbody tr").count(), 48);
  assert.equal(await page.locator("#grf-profiles tbody tr").count(), 48);
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#grf-export")]);
  assert.equal(download.suggestedFilename(), "grf_sensitivity.csv");
  const got = fs.readFileSync(await download.path());
  if (fs.existsSync(CLI_GRF)) {
    const want = fs.readFileSync(CLI_GRF);
    assert.ok(
      got.equals(want),
      "grf_sensitivity.csv exported by the page differs from the CLI's (" + got.length + " vs " + want.length + " bytes)"
    );
  } else {
    assert.fail("the CLI's GRF study is missing: kneeload sensitivity grf fixtures/demo-child/kneeload-plates.json --out out/e2e/cli-grf");
  }
  await page.screenshot({ path: path.join(OUT, "sensitivity-grf.png"), fullPage: true });
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});
