// @ts-check
// The page end to end (node's test runner; `bash build.sh test` builds dist/ and the CLI's
// out/e2e/cli/ first): dist/kneeload.html opened through file:// in headless Chromium, the demo
// child loaded and run, the shown peaks against the CLI's summary.json, the exported frames.csv
// against the CLI's byte for byte, no network request, a malformed file's message, and a panic
// in the worker reported with the page still usable. Screenshots go to out/e2e/ (not committed).
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const path = require("path");
const shared = require("./browser.js");
const { ROOT, PAGE, launch } = shared;

const CLI = path.join(ROOT, "out", "e2e", "cli");
const OUT = path.join(ROOT, "out", "e2e");
const DEMO = path.join(ROOT, "fixtures", "demo-child");

let browser;
let requests = [];

test.before(async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  assert.ok(
    fs.existsSync(path.join(CLI, "summary.json")),
    "the CLI's results are missing: kneeload run fixtures/demo-child --out out/e2e/cli"
  );
  fs.mkdirSync(OUT, { recursive: true });
  browser = await launch();
  // Every request the page makes, whatever its scheme, is recorded; http(s), ws(s) and the like
  // would be network connections.
  browser.context.on("request", (r) => requests.push(r.url()));
});

test.after(async () => {
  if (browser) await browser.close();
});

const openPage = () => shared.openPage(browser);

const networkRequests = () => shared.networkRequests(requests);

// Every message the page shows (next to its control or in the message area), as text.
const messages = (page) => page.evaluate(() => [...document.querySelectorAll("div.error, div.info")].map((e) => e.textContent).join("\n"));

test("the demo child: shown peaks and exported frames.csv equal the CLI's", async () => {
  requests = [];
  const { page, errors } = await openPage();
  const header = await page.textContent("header");
  assert.match(header, /KneeLoad version \d+\.\d+\.\d+/);
  assert.match(header, /Model database: gait2392/);
  await page.click("#demo");
  await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
  await page.waitForSelector('figure[data-plot="muscles"] svg', { timeout: 30000 });

  const cli = JSON.parse(fs.readFileSync(path.join(CLI, "summary.json"), "utf8"));
  for (const side of ["left", "right"]) {
    for (const [key, decimals] of [
      ["knee_total_bw", 3],
      ["knee_dp_bw", 3],
      ["knee_ap_bw", 3],
      ["knee_ml_bw", 3],
      ["patellofemoral_bw", 3],
    ]) {
      const cell = page.locator("#peak-" + side + "-" + key);
      const want = cli.peaks[side][key];
      assert.equal(await cell.textContent(), want.toFixed(decimals), side + " " + key + " as shown");
      const value = Number(await cell.getAttribute("data-value"));
      assert.ok(Math.abs(value - want) <= 1e-12 * Math.max(1, Math.abs(want)), side + " " + key + ": page " + value + " vs CLI " + want);
    }
  }
  assert.equal(await page.textContent("#counts tbody tr:first-child td:nth-child(4)"), String(cli.solved_exact));
  // Every status has its row, unsolved last (the worst); the peaks from frames with muscles at
  // capacity are listed as the CLI's summary lists them (none for the demo at default strength).
  assert.equal(await page.textContent("#counts tbody tr:nth-child(5) th"), "unsolved (no optimum, no forces)");
  assert.equal(await page.textContent("#counts tbody tr:nth-child(5) td:nth-child(4)"), String(cli.unsolved));
  const atCapacity = [...cli.peaks.left.at_capacity, ...cli.peaks.right.at_capacity].map((p) => p.note);
  assert.deepEqual(await page.locator("#at-capacity li").allTextContents(), atCapacity);

  // Exports: frames.csv byte for byte, muscles.csv too.
  await page.waitForFunction(() => !(/** @type {HTMLButtonElement} */ (document.getElementById("export-frames")).disabled));
  for (const [button, file] of [["#export-frames", "frames.csv"], ["#export-muscles", "muscles.csv"]]) {
    const [download] = await Promise.all([page.waitForEvent("download"), page.click(button)]);
    assert.equal(download.suggestedFilename(), file);
    const saved = path.join(OUT, "page-" + file);
    await download.saveAs(saved);
    const got = fs.readFileSync(saved);
    const want = fs.readFileSync(path.join(CLI, file));
    assert.ok(got.equals(want), file + " exported by the page differs from the CLI's (" + got.length + " vs " + want.length + " bytes)");
  }
  // A plot as SVG and as PNG.
  const [svg] = await Promise.all([page.waitForEvent("download"), page.click('figure[data-plot="knee"] .plot-tools button:nth-child(1)')]);
  const svgText = fs.readFileSync(await svg.path(), "utf8");
  assert.match(svgText, /^<svg/);
  assert.match(svgText, /time \(s\)/);
  const [png] = await Promise.all([page.waitForEvent("download"), page.click('figure[data-plot="knee"] .plot-tools button:nth-child(2)')]);
  const pngBytes = fs.readFileSync(await png.path());
  assert.equal(pngBytes.subarray(1, 4).toString(), "PNG");

  await page.screenshot({ path: path.join(OUT, "demo-child.png"), fullPage: true });
  await page.emulateMedia({ media: "print" });
  await page.screenshot({ path: path.join(OUT, "demo-child-print.png"), fullPage: true });
  await page.pdf({ path: path.join(OUT, "demo-child-report.pdf"), format: "A4" }).catch(() => {});
  assert.deepEqual(networkRequests(), [], "the page made network requests");
  assert.deepEqual(errors, [], "errors in the page");
  await page.close();
});

test("a malformed export: the message names the file, row and column", async () => {
  requests = [];
  const { page } = await openPage();
  const read = (n) => fs.readFileSync(path.join(DEMO, n), "utf8");
  const motion = read("motion.txt").split("\n");
  const cells = motion[19].split("\t");
  cells[3] = "12,5"; // row 20, column 4: a decimal comma
  motion[19] = cells.join("\t");
  await page.setInputFiles("#file-input", [
    { name: "kneeload.json", mimeType: "application/json", buffer: Buffer.from(read("kneeload.json")) },
    { name: "static.txt", mimeType: "text/plain", buffer: Buffer.from(read("static.txt")) },
    { name: "motion.txt", mimeType: "text/plain", buffer: Buffer.from(motion.join("\n")) },
    { name: "kinetics.txt", mimeType: "text/plain", buffer: Buffer.from(read("kinetics.txt")) },
  ]);
  // The file table and the message from reading the file, under the file's own row, focused.
  await page.waitForSelector("#files tr.message-at div.error", { timeout: 30000 });
  const shown = await page.textContent("#files tr.message-at div.error");
  assert.match(shown, /file motion\.txt, row 20, column 4/);
  assert.match(shown, /"12,5" is not a number/);
  assert.match(shown, /decimal separator must be a point/);
  assert.equal(
    await page.evaluate(
      () => /** @type {HTMLElement} */ (document.querySelector("#files tr.message-at").previousElementSibling).dataset.file
    ),
    "motion.txt"
  );
  assert.equal(await page.evaluate(() => document.activeElement.classList.contains("error")), true);
  // Running says the same, once, in the same place.
  await page.click("#run");
  await page.waitForSelector("#files tr.message-at div.error .where", { timeout: 30000 });
  const again = await messages(page);
  assert.match(again, /motion\.txt, row 20, column 4/);
  assert.equal(again.split("decimal separator must be a point").length - 1, 1, "the message is printed once: " + again);
  await page.screenshot({ path: path.join(OUT, "malformed.png"), fullPage: true });
  assert.deepEqual(networkRequests(), []);
  await page.close();
});

test("a panic in the worker is reported and the page stays usable", async () => {
  const { page } = await openPage();
  await page.evaluate(() => window.kneeload.panicTest());
  await page.waitForSelector("#messages .error", { timeout: 30000 });
  const shown = await messages(page);
  assert.match(shown, /internal error/);
  assert.match(shown, /panic_for_test: a deliberate panic/);
  // The next run works on a fresh worker.
  await page.click("#demo");
  await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
  await page.close();
});

// Demo files given to the page under other names ({shown name: demo file}) and no description:
// the page then shows its form.
async function dropWithoutDescription(page, files) {
  const read = (n) => Buffer.from(fs.readFileSync(path.join(DEMO, n), "utf8"));
  await page.setInputFiles(
    "#file-input",
    Object.entries(files).map(([name, demo]) => ({ name, mimeType: "text/plain", buffer: read(demo) }))
  );
  await page.waitForSelector("#form:not(.hidden)");
}

test("no description: the form and the mapping step describe the trial, and the names are remembered", async () => {
  requests = [];
  const { page, errors } = await openPage();
  await dropWithoutDescription(page, {
    "standing.txt": "static.txt",
    "squat-markers.txt": "motion.txt",
    "joint-kinetics.txt": "kinetics.txt",
  });
  assert.equal(await page.inputValue("#f-static"), "standing.txt");
  assert.equal(await page.inputValue("#f-motion"), "squat-markers.txt");
  assert.equal(await page.inputValue("#f-kinetics"), "joint-kinetics.txt");
  // Without a body mass the page asks for it, next to the field.
  await page.click("#run");
  await page.waitForSelector("div.error.message-at");
  assert.match(await messages(page), /body mass/);
  assert.equal(
    await page.evaluate(() =>
      document.querySelector("div.error.message-at").previousElementSibling.contains(document.getElementById("f-mass"))
    ),
    true,
    "the message follows the body-mass field's block"
  );
  // Visual3D exports state no length unit: the form says so and asks for one.
  assert.match(await page.textContent("#f-static-unit option:first-child"), /states none/);
  for (const id of ["#f-static-unit", "#f-motion-unit"]) await page.selectOption(id, "m");
  // The demo child's description, given by hand; the clusters are guessed from their names.
  await page.fill("#f-mass", "35");
  await page.fill("#f-age", "9");
  await page.selectOption("#f-up", "+Z");
  await page.selectOption("#f-forward", "+Y");
  await page.fill("#f-motion-rate", "100");
  await page.fill("#f-kinetics-rate", "100");
  // The study's names are all there: the preset is detected and the mapping step stays folded.
  assert.equal(
    await page.evaluate(() => /** @type {HTMLDetailsElement} */ (document.getElementById("mapping")).open),
    false,
    "a complete mapping is folded"
  );
  assert.match(await page.textContent("#mapping summary"), /preset study, complete/);
  await page.click("#mapping summary");
  assert.equal(await page.inputValue("#tr-left_thigh"), "LTH1, LTH2, LTH3, LTH4");
  assert.equal(await page.inputValue("#tr-pelvis"), "SACR1, SACR2, SACR3");
  // A mapping change: the right lateral epicondyle named explicitly (the same label).
  await page.selectOption("#lm-RLE", "RLE");
  await page.click("#run");
  await page.waitForSelector("figure[data-plot=knee] svg", { timeout: 60000 });
  // The same trial as the demo's kneeload.json (whose extra subject fields, height and sex, the
  // model does not use): the CLI's peaks.
  const cli = JSON.parse(fs.readFileSync(path.join(CLI, "summary.json"), "utf8"));
  assert.equal(await page.textContent("#peak-left-knee_total_bw"), cli.peaks.left.knee_total_bw.toFixed(3));
  assert.equal(await page.textContent("#peak-right-knee_dp_bw"), cli.peaks.right.knee_dp_bw.toFixed(3));
  // The saved mapping holds names only.
  const saved = await page.evaluate(() => JSON.parse(localStorage.getItem("kneeload.mapping.v1")));
  assert.deepEqual(saved.names, { RLE: "RLE" });
  assert.equal(saved.preset, "auto");
  assert.deepEqual(Object.keys(saved).sort(), ["kinetics", "names", "preset", "tracking"]);
  assert.deepEqual(saved.tracking.right_foot, ["RFT1", "RFT2", "RFT3"]);
  for (const v of Object.values(saved.tracking).flat().concat(Object.values(saved.names))) assert.equal(typeof v, "string");
  // The form's description, saved as kneeload.json, is one the library reads.
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-desc")]);
  const desc = JSON.parse(fs.readFileSync(await download.path(), "utf8"));
  assert.equal(desc.subject.mass_kg, 35);
  assert.equal(desc.static.file, "standing.txt");
  assert.equal(desc.landmarks.names.RLE, "RLE");
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("no description, force plates: the form finds the plates and the page's inverse dynamics gives the CLI's peaks", async () => {
  requests = [];
  const { page, errors } = await openPage();
  await dropWithoutDescription(page, { "standing.txt": "static.txt", "squat-markers.txt": "motion.txt", "plates.txt": "forceplates.txt" });
  // No file looks like joint kinetics and one names plates: the form offers force plates.
  assert.equal(await page.inputValue("#f-source"), "plates");
  assert.equal(await page.inputValue("#f-plates"), "plates.txt");
  assert.ok(await page.isHidden("#f-kinetics-group"));
  assert.match(
    await page.textContent("#f-plates-found"),
    /plate 1: FORCE:FP1, COFP:FP1, FREEMOMENT:FP1; plate 2: FORCE:FP2, COFP:FP2, FREEMOMENT:FP2/
  );
  // The demo child's kneeload-plates.json, given by hand (age and height choose the segment
  // parameters).
  await page.fill("#f-mass", "35");
  await page.fill("#f-height", "1.32");
  await page.fill("#f-age", "9");
  await page.fill("#f-motion-rate", "100");
  await page.fill("#f-plates-rate", "1000");
  for (const id of ["#f-static-unit", "#f-motion-unit", "#f-plates-unit"]) await page.selectOption(id, "m");
  await page.click("#run");
  await page.waitForSelector("figure[data-plot=knee] svg", { timeout: 120000 });
  const cli = JSON.parse(fs.readFileSync(path.join(ROOT, "out", "e2e", "cli-plates", "summary.json"), "utf8"));
  for (const side of ["left", "right"]) {
    for (const key of ["knee_total_bw", "knee_dp_bw", "knee_ap_bw"]) {
      const value = Number(await page.getAttribute("#peak-" + side + "-" + key, "data-value"));
      const want = cli.peaks[side][key];
      assert.ok(Math.abs(value - want) <= 1e-12 * Math.max(1, Math.abs(want)), side + " " + key + ": page " + value + " vs CLI " + want);
    }
  }
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-desc")]);
  const desc = JSON.parse(fs.readFileSync(await download.path(), "utf8"));
  assert.equal(desc.kinetics, undefined);
  assert.equal(desc.force_plates.file, "plates.txt");
  assert.equal(desc.force_plates.plates.length, 2);
  assert.deepEqual(networkRequests(), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("dist/web/ served over http (the intranet layout) works and fetches only its own files", async () => {
  const http = require("http");
  const web = path.join(ROOT, "dist", "web");
  const types = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css", ".wasm": "application/wasm" };
  const server = http.createServer((req, res) => {
    const file = path.join(web, path.normalize(decodeURIComponent(req.url.split("?")[0])).replace(/^(\.\.[/\\])+/, ""));
    if (!file.startsWith(web) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
      res.writeHead(404).end();
      return;
    }
    res.writeHead(200, { "Content-Type": types[path.extname(file)] || "application/octet-stream" });
    fs.createReadStream(file).pipe(res);
  });
  await new Promise((r) => server.listen(0, "127.0.0.1", () => r(null)));
  const origin = "http://127.0.0.1:" + /** @type {import("net").AddressInfo} */ (server.address()).port;
  requests = [];
  const page = await browser.context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  try {
    await page.goto(origin + "/index.html");
    await page.waitForSelector("body[data-ready=true]", { timeout: 30000 });
    await page.click("#demo");
    await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
    const cli = JSON.parse(fs.readFileSync(path.join(CLI, "summary.json"), "utf8"));
    assert.equal(await page.textContent("#peak-left-knee_total_bw"), cli.peaks.left.knee_total_bw.toFixed(3));
    const foreign = requests.filter((u) => !u.startsWith(origin + "/") && !u.startsWith("blob:") && !u.startsWith("data:"));
    assert.deepEqual(foreign, []);
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
    server.close();
  }
});

test("cancel stops a run at once; the files stay loaded and the next run works", async () => {
  const { page } = await openPage();
  await page.click("#demo");
  await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
  // Start a run and cancel it before the worker can answer (deterministic: same task).
  await page.evaluate(() => {
    window.kneeload.runModel();
    document.getElementById("cancel").click();
  });
  await page.waitForSelector("div.info", { timeout: 30000 });
  assert.match(await messages(page), /Run cancelled/);
  assert.equal(await page.isHidden("#progress-panel"), true);
  // Keyboard: the Run button is reachable and runs again on the fresh worker.
  await page.focus("#run");
  await page.keyboard.press("Enter");
  await page.waitForSelector('#results:not(.hidden) figure[data-plot="knee"] svg', { timeout: 60000 });
  assert.equal(await page.textContent("#counts tbody tr:first-child td:nth-child(4)"), "2301");
  await page.close();
});

test("OpenSim's subject01 walk (from ../shared): flagged frames shaded, listed and counted", async (t) => {
  const dir = path.join(ROOT, "..", "shared", "data", "subject01-walk");
  if (!fs.existsSync(dir)) {
    t.skip("../shared/data/subject01-walk is absent");
    return;
  }
  const { page, errors } = await openPage();
  // With the defaults every frame of this trial balances by muscles alone; the study's own
  // strength choices leave a few frames that need reserve moments, which the page must show.
  const json = JSON.parse(fs.readFileSync(path.join(ROOT, "fixtures", "subject01-walk", "kneeload.json"), "utf8"));
  json.settings = { muscle_strength: "study", pcsa_scaling: "transverse" };
  const desc = Buffer.from(JSON.stringify(json));
  // The description names the files with folders; the page finds them by base name.
  const files = ["subject01_static.trc", "subject01_walk1.trc", "subject01_walk1_grf.mot"].map((n) => ({
    name: n,
    mimeType: "text/plain",
    buffer: fs.readFileSync(path.join(dir, n)),
  }));
  await page.setInputFiles("#file-input", [{ name: "kneeload.json", mimeType: "application/json", buffer: desc }, ...files]);
  await page.waitForFunction(() => document.querySelectorAll("#files tbody tr").length === 4);
  await page.click("#run");
  await page.waitForSelector('figure[data-plot="status"] svg', { timeout: 120000 });
  const flagged = await page.locator("#flagged-list tbody tr").count();
  assert.ok(flagged > 0, "subject01 has flagged frames (reserve moments)");
  const reserve = Number(await page.textContent("#counts tbody tr:nth-child(3) td:nth-child(4)"));
  assert.ok(reserve > 0);
  assert.match(await page.innerHTML('figure[data-plot="knee"] .svg'), /flagged frames/);
  // The status strip names every status; subject01's muscles reach capacity at some peaks.
  assert.match(await page.innerHTML('figure[data-plot="status"] .svg'), /unsolved/);
  const capacity = await page.locator("#at-capacity li").allTextContents();
  assert.ok(
    capacity.length > 0 && capacity.every((t) => /comes from a frame with \d+ muscles? at capacity \(force = f_max\)/.test(t)),
    capacity.join("\n")
  );
  await page.screenshot({ path: path.join(OUT, "subject01.png"), fullPage: true });
  assert.deepEqual(errors, []);
  await page.close();
});

test("a marker spike in the demo child: the input flag is shown above the results, with its frames counted", async () => {
  const { page, errors } = await openPage();
  // LTH1's X on line 1005 (frame 1000) moved by 0.3 m, as tests/input_checks.rs does.
  const lines = fs.readFileSync(path.join(DEMO, "motion.txt"), "utf8").split("\n");
  const cells = lines[1004].split("\t");
  cells[1] = String(Number(cells[1]) + 0.3);
  lines[1004] = cells.join("\t");
  const files = ["kneeload.json", "static.txt", "kinetics.txt", "emg.txt"].map((n) => ({
    name: n,
    mimeType: "text/plain",
    buffer: fs.readFileSync(path.join(DEMO, n)),
  }));
  files.push({ name: "motion.txt", mimeType: "text/plain", buffer: Buffer.from(lines.join("\n")) });
  await page.setInputFiles("#file-input", files);
  await page.waitForFunction(() => document.querySelectorAll("#files tbody tr").length === 5);
  await page.click("#run");
  await page.waitForSelector("#input-flag-list li", { timeout: 120000 });
  assert.equal(await page.textContent("#input-flags h3"), "Input flags: 21 of 2301 frames are input outliers, left out of the peaks");
  const items = await page.locator("#input-flag-list li").allTextContents();
  assert.equal(items.length, 1);
  assert.match(items[0], /^motion\.txt: marker LTH1 jumps 301 mm between frames 1000 and 1001 \(rows 1005 and 1006\)/);
  assert.equal(await page.getAttribute("#input-flag-list li", "data-kind"), "marker_jump");
  assert.deepEqual(errors, []);
  await page.close();
});
