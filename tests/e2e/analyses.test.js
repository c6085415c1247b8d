// @ts-check
// The page's analyses panel end to end (`bash build.sh test` builds dist/ and the CLI's
// out/e2e/cli-analyse/ and out/e2e/cli-whatif/ first): dist/kneeload.html through file://, the
// demo child run, Table 3.2's CSV export against the CLI's table_3_2.csv byte for byte (and
// repetitions.csv, emg_agreement.csv), the figures shown, the tibial tubercle transfer what-if
// with its saved database against the CLI's whatif_database.json and loaded back and run, a bad
// database file's message (file and JSON path), a chosen cost function in the summary, and no
// network request.
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const path = require("path");
const shared = require("./browser.js");
const { ROOT, PAGE, launch } = shared;

const OUT = path.join(ROOT, "out", "e2e");
const CLI_ANALYSE = path.join(OUT, "cli-analyse");
const CLI_WHATIF = path.join(OUT, "cli-whatif");
const CLI_STUDY = path.join(OUT, "cli-study");
const TT = "anteromedial tibial tubercle transfer";

let browser;
let requests = [];

test.before(async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  assert.ok(
    fs.existsSync(path.join(CLI_ANALYSE, "table_3_2.csv")),
    "the CLI's analyses are missing: kneeload analyse fixtures/demo-child --out out/e2e/cli-analyse"
  );
  assert.ok(
    fs.existsSync(path.join(CLI_WHATIF, "whatif_database.json")),
    "the CLI's what-if is missing: kneeload whatif fixtures/demo-child --out out/e2e/cli-whatif --procedure '" + TT + "'"
  );
  browser = await launch();
  browser.context.on("request", (r) => requests.push(r.url()));
});

test.after(async () => {
  if (browser) await browser.close();
});

const networkRequests = () => shared.networkRequests(requests);

const openPage = () => shared.openPage(browser);

async function saveDownload(page, selector, name) {
  const [d] = await Promise.all([page.waitForEvent("download"), page.click(selector)]);
  assert.equal(d.suggestedFilename(), name);
  const saved = path.join(OUT, "page-" + name);
  await d.saveAs(saved);
  return saved;
}

function sameBytes(got, want, what) {
  const a = fs.readFileSync(got);
  const b = fs.readFileSync(want);
  assert.ok(a.equals(b), what + " exported by the page differs from the CLI's (" + a.length + " vs " + b.length + " bytes)");
}

test("analyses: Table 3.2, repetitions and sEMG exports equal the CLI's; the figures are shown", async () => {
  requests = [];
  const { page, errors } = await openPage();
  await page.click("#demo");
  await page.waitForSelector('#analyses:not(.hidden) figure[data-plot="fig-3-5"] svg', { timeout: 90000 });
  for (const f of ["fig-3-1", "fig-3-2", "fig-3-3", "fig-3-5"]) {
    assert.ok(await page.locator('figure[data-plot="' + f + '"] .svg svg').count(), f + " shown");
  }
  assert.match(await page.innerHTML('figure[data-plot="fig-3-1"] .svg'), /squat cycle/);
  assert.match(await page.innerHTML('figure[data-plot="fig-3-3"] .svg'), /knee flexion \(deg\)/);
  // The table shows the CLI's numbers, its quantities in words with their units.
  const cliTable = fs.readFileSync(path.join(CLI_ANALYSE, "table_3_2.csv"), "utf8").trim().split("\n");
  assert.equal(await page.locator("#table-3-2 tbody tr").count(), cliTable.length - 1);
  const first = await page.locator("#table-3-2 tbody tr:first-child td").allTextContents();
  const cliFirst = cliTable[1].split(",");
  assert.equal(cliFirst[0], "knee_flexion_moment");
  assert.equal(first[0], "external knee flexion moment (×BW·mm)");
  assert.deepEqual(first.slice(1), [cliFirst[2], ...cliFirst.slice(3)]);
  sameBytes(await saveDownload(page, "#export-table-3-2", "table_3_2.csv"), path.join(CLI_ANALYSE, "table_3_2.csv"), "table_3_2.csv");
  sameBytes(
    await saveDownload(page, "#export-repetitions", "repetitions.csv"),
    path.join(CLI_ANALYSE, "repetitions.csv"),
    "repetitions.csv"
  );
  sameBytes(await saveDownload(page, "#export-emg", "emg_agreement.csv"), path.join(CLI_ANALYSE, "emg_agreement.csv"), "emg_agreement.csv");
  assert.ok((await page.locator("#emg-table tbody tr").count()) > 0, "the sEMG table is shown");
  // A figure as SVG and PNG.
  const [svg] = await Promise.all([
    page.waitForEvent("download"),
    page.click('figure[data-plot="fig-3-2"] .plot-tools button:nth-child(1)'),
  ]);
  assert.match(fs.readFileSync(await svg.path(), "utf8"), /^<svg/);
  const [png] = await Promise.all([
    page.waitForEvent("download"),
    page.click('figure[data-plot="fig-3-2"] .plot-tools button:nth-child(2)'),
  ]);
  assert.equal(fs.readFileSync(await png.path()).subarray(1, 4).toString(), "PNG");
  await page.screenshot({ path: path.join(OUT, "analyses.png"), fullPage: true });
  assert.deepEqual(networkRequests(), [], "the page made network requests");
  assert.deepEqual(errors, [], "errors in the page");
  await page.close();
});

test("what-if: the tibial tubercle transfer's saved database is the CLI's, and it loads back and runs", async () => {
  requests = [];
  const { page, errors } = await openPage();
  await page.click("#demo");
  await page.waitForSelector('#analyses:not(.hidden) figure[data-plot="fig-3-1"] svg', { timeout: 90000 });
  await page.waitForFunction(
    (tt) =>
      [.../** @type {NodeListOf<HTMLOptionElement>} */ (document.querySelectorAll("#wi-procedure option"))].some((o) => o.value === tt),
    TT
  );
  // Keyboard: the procedure mode is the default; choose the procedure and the leg, run.
  await page.selectOption("#wi-procedure", TT);
  await page.selectOption("#wi-side", "right");
  await page.focus("#wi-run");
  await page.keyboard.press("Enter");
  await page.waitForSelector('figure[data-plot="whatif"]:not(.hidden) svg', { timeout: 90000 });
  // The peak changes: the CLI's baseline and what-if peaks.
  const rows = await page.locator("#whatif-peaks tbody tr").evaluateAll((trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
  // Two legs, seven peaks each (knee DP, AP, ML, total, patellofemoral, hip, ankle).
  assert.equal(rows.length, 14);
  // Byte for byte: a value rounding to zero prints without its round-off sign (io::fixed).
  sameBytes(
    await saveDownload(page, "#wi-export", "whatif_comparison.csv"),
    path.join(CLI_WHATIF, "whatif_comparison.csv"),
    "whatif_comparison.csv"
  );
  const savedDb = await saveDownload(page, "#wi-save-db", "whatif_database.json");
  const want = path.join(CLI_WHATIF, "whatif_database.json");
  sameBytes(savedDb, want, "whatif_database.json");
  const got = JSON.parse(fs.readFileSync(savedDb, "utf8"));
  assert.match(got.name, /\+ anteromedial tibial tubercle transfer$/);
  // The same change as a custom move, chosen with the keyboard: the same peaks.
  await page.focus("#wi-mode-custom");
  await page.keyboard.press("Space");
  await page.waitForSelector("#wi-custom-box:not(.hidden)");
  await page.selectOption("#wi-target", "quadriceps tendon");
  await page.fill("#wi-anterior", "12");
  await page.fill("#wi-proximal", "0");
  await page.fill("#wi-medial", "10");
  await page.focus("#wi-run");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => /^Done: quadriceps tendon moved/.test(document.getElementById("wi-status").textContent), null, {
    timeout: 90000,
  });
  const custom = await page
    .locator("#whatif-peaks tbody tr")
    .evaluateAll((trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
  assert.deepEqual(custom, rows);
  // Loaded back as the model database: the header names it, the next run uses it.
  await page.click("#model-details > summary"); // the expert settings are folded
  await page.setInputFiles("#db-file", savedDb);
  await page.waitForFunction(() => /tibial tubercle/.test(document.getElementById("database").textContent));
  await page.click("#run");
  await page.waitForFunction(() => /tibial tubercle/.test((document.getElementById("run-info") || {}).textContent || ""), null, {
    timeout: 90000,
  });
  // With the changes on both legs, the right knee's peaks are the what-if's.
  const rightTotal = rows.find((r) => r[0] === "right" && r[1] === "knee contact force, total (×BW)");
  assert.equal(await page.textContent("#peak-right-knee_total_bw"), rightTotal[3]);
  // Back to the built-in one.
  await page.click("#db-builtin");
  await page.waitForFunction(() => /^gait2392/.test(document.getElementById("database").textContent));
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("a bad database file: the message names the file and the JSON path; a chosen cost function is shown in the summary", async () => {
  requests = [];
  const { page, errors } = await openPage();
  const good = JSON.parse(fs.readFileSync(path.join(CLI_WHATIF, "whatif_database.json"), "utf8"));
  good.muscles[3].pcsa_cm2 = "large";
  const text = JSON.stringify(good, null, 2);
  await page.setInputFiles("#db-file", { name: "broken-db.json", mimeType: "application/json", buffer: Buffer.from(text) });
  await page.waitForSelector("#model-panel .error", { timeout: 30000 });
  const shown = await page.textContent("#model-panel .error");
  assert.match(shown, /broken-db\.json/);
  assert.match(shown, /muscles\[3\]/);
  assert.match(await page.textContent("#database"), /^gait2392/, "the built-in database stays in use");
  // The criterion: chosen before the run, stated in the summary's parameters.
  await page.waitForFunction(() => document.querySelectorAll("#cost-function option").length === 5);
  assert.equal(await page.inputValue("#cost-function"), "squared_stresses");
  await page.selectOption("#cost-function", "squared_forces");
  await page.click("#demo");
  await page.waitForSelector('#analyses:not(.hidden) figure[data-plot="fig-3-1"] svg', { timeout: 90000 });
  // Rows by their raw name (the row's tooltip; the row shows a readable one) and value.
  const params = await page
    .locator("#parameters tbody tr")
    .evaluateAll((trs) => trs.map((tr) => [tr.title, tr.cells[tr.cells.length - 1].textContent]));
  assert.deepEqual(params.find((r) => r[0] === "cost_function"), ["cost_function", "squared_forces"]);
  assert.equal(await page.inputValue("#cost-function"), "squared_forces");
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("the muscle strength set: the database's sets offered, the default marked, a chosen one run and stated, the CLI's peaks", async () => {
  requests = [];
  const { page, errors } = await openPage();
  await page.waitForFunction(() => document.querySelectorAll("#muscle-strength option").length === 3);
  await page.click("#model-details > summary"); // the expert settings are folded
  const options = await page.locator("#muscle-strength option").evaluateAll((os) => os.map((o) => o.textContent));
  assert.deepEqual(options, ["study", "gait2392 (default)", "rajagopal2016"]);
  assert.equal(await page.inputValue("#muscle-strength"), "gait2392");
  await page.selectOption("#muscle-strength", "study");
  await page.click("#demo");
  await page.waitForSelector('#results:not(.hidden) figure[data-plot="knee"] svg', { timeout: 90000 });
  // Rows by their raw name (the row's tooltip; the row shows a readable one) and value.
  const params = await page
    .locator("#parameters tbody tr")
    .evaluateAll((trs) => trs.map((tr) => [tr.title, tr.cells[tr.cells.length - 1].textContent]));
  assert.deepEqual(params.find((r) => r[0] === "muscle_strength"), ["muscle_strength", "study"]);
  // `kneeload run fixtures/demo-child --muscle-strength study` (build.sh test writes it).
  const cli = JSON.parse(fs.readFileSync(path.join(CLI_STUDY, "summary.json"), "utf8"));
  assert.equal(cli.model.parameters.muscle_strength, "study");
  assert.equal(await page.textContent("#peak-left-knee_total_bw"), cli.peaks.left.knee_total_bw.toFixed(3));
  assert.equal(await page.textContent("#peak-right-knee_dp_bw"), cli.peaks.right.knee_dp_bw.toFixed(3));
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});
