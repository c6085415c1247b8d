// @ts-check
// The page as a clinician meets it (issue 10): real trials without a description, messages next
// to what caused them, the keyboard, plain words, the printed report, an accessibility scan.
// dist/kneeload.html through file:// in headless Chromium; `bash build.sh test` builds dist/ and
// the CLI first. Tests on OpenSim's subject01 read ../shared/data/subject01-walk and skip
// without it; the rest use the demo child's files (fixtures/demo-child) under other names.
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const os = require("os");
const path = require("path");
const { execFileSync } = require("child_process");
const shared = require("./browser.js");
const { ROOT, PAGE, launch } = shared;

const DEMO = path.join(ROOT, "fixtures", "demo-child");
const S01 = path.join(ROOT, "..", "shared", "data", "subject01-walk");
const S01_FILES = ["subject01_static.trc", "subject01_walk1.trc", "subject01_walk1_grf.mot"];
const CLI_BIN = path.join(process.env.CARGO_TARGET_DIR || path.join(ROOT, "target"), "release", "kneeload");
const OUT = path.join(ROOT, "out", "e2e");

let browser;
test.before(async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  fs.mkdirSync(OUT, { recursive: true });
  browser = await launch();
});
test.after(async () => {
  if (browser) await browser.close();
});

async function openPage(viewport) {
  const r = await shared.openPage(browser);
  // Names remembered by an earlier test would change what the form guesses.
  await r.page.evaluate(() => localStorage.clear());
  if (viewport) await r.page.setViewportSize(viewport);
  return r;
}

const messages = (page) => page.evaluate(() => [...document.querySelectorAll("div.error, div.info")].map((e) => e.textContent).join("\n"));

// The demo child's files under other names and no description: the page shows its form.
async function dropDemoWithoutDescription(page) {
  const files = { "standing.txt": "static.txt", "squat-markers.txt": "motion.txt", "joint-kinetics.txt": "kinetics.txt" };
  await page.setInputFiles(
    "#file-input",
    Object.entries(files).map(([name, demo]) => ({ name, mimeType: "text/plain", buffer: fs.readFileSync(path.join(DEMO, demo)) }))
  );
  await page.waitForSelector("#form:not(.hidden)");
  await page.fill("#f-mass", "35");
  await page.fill("#f-age", "9");
  // Visual3D exports state no length unit.
  for (const id of ["#f-static-unit", "#f-motion-unit"]) await page.selectOption(id, "m");
}

async function dropSubject01(page) {
  await page.setInputFiles(
    "#file-input",
    S01_FILES.map((n) => ({ name: n, mimeType: "text/plain", buffer: fs.readFileSync(path.join(S01, n)) }))
  );
  await page.waitForSelector("#form:not(.hidden)");
  // The library's detection answers after the files are read.
  await page.waitForFunction(() => /up/.test(document.getElementById("f-axes-detected").textContent), null, { timeout: 30000 });
}

const results = (page, timeout) =>
  page.waitForSelector('#results:not(.hidden) figure[data-plot="knee"] svg', { timeout: timeout || 120000 });

// The message box that follows `selector`'s block, and whether it has the focus.
async function messageAfter(page, selector) {
  return page.evaluate((sel) => {
    const c = document.querySelector(sel);
    const box = [...document.querySelectorAll("div.error.message-at, div.info.message-at, tr.message-at div.error")].find((b) => {
      const prev = (b.closest("tr.message-at") || b).previousElementSibling;
      return prev && (prev === c || prev.contains(c));
    });
    return box ? { text: box.textContent, focused: document.activeElement === box } : null;
  }, selector);
}

test("subject01 without a description: the files, units, preset, axes and clusters are detected; Enter runs; " +
  "the CLI's peaks and gait analyses", async (t) => {
  if (!fs.existsSync(S01)) return t.skip("../shared/data/subject01-walk is absent");
  const { page, errors } = await openPage({ width: 1366, height: 768 });
  await dropSubject01(page);
  assert.equal(await page.inputValue("#f-static"), "subject01_static.trc");
  assert.equal(await page.inputValue("#f-motion"), "subject01_walk1.trc");
  assert.equal(await page.inputValue("#f-source"), "plates");
  assert.equal(await page.inputValue("#f-plates"), "subject01_walk1_grf.mot");
  // Length units as the files state them (the TRCs say mm).
  assert.equal(await page.inputValue("#f-static-unit"), "");
  assert.match(await page.textContent("#f-static-unit option:first-child"), /as the file states \(mm\)/);
  // The axes from the data: the plates push up along +Y, the walk goes along +X.
  const axes = await page.textContent("#f-axes-detected");
  assert.match(axes, /\+Y up/);
  assert.match(axes, /\+X forward/);
  assert.equal(await page.inputValue("#f-up"), "auto");
  // The naming preset detected from the labels, the mapping folded as complete.
  assert.match(await page.textContent("#mapping summary"), /opensim-gait2392/);
  assert.equal(await page.inputValue("#preset"), "auto");
  assert.equal(await page.inputValue("#tr-left_thigh"), "L.Thigh.Upper, L.Thigh.Front, L.Thigh.Rear");
  await page.fill("#f-mass", "72.6");
  await page.fill("#f-height", "1.803");
  await page.press("#f-height", "Enter");
  await results(page);
  // Not a child's squat: no study column, and no squat analyses of a walk but its gait cycles.
  assert.equal(await page.locator("#peaks thead th").count(), 3);
  await page.waitForSelector('#gait-results:not(.hidden) figure[data-plot="gait-2"] svg', { timeout: 30000 });
  assert.ok(await page.isHidden("#an-results"), "no Table 3.2 of a walk");
  assert.match(await page.textContent("#gait-lines"), /left: 1 gait cycles \(1 complete\), stance 65\.3 % of the cycle/);
  assert.equal(await page.locator("#gait-cycles tbody tr").count(), 2);
  assert.doesNotMatch(await page.textContent("#summary"), /study/i);
  const pageCsv = {};
  for (const [id, name] of [
    ["export-gait-table", "gait_table.csv"],
    ["export-gait-cycles", "gait_cycles.csv"],
    ["export-gait-curves", "gait_curves.csv"],
  ]) {
    const [d] = await Promise.all([page.waitForEvent("download"), page.click("#" + id)]);
    assert.equal(d.suggestedFilename(), name);
    pageCsv[name] = fs.readFileSync(await d.path(), "utf8");
  }
  // The form's description run by the CLI gives the page's peaks.
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-desc")]);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-s01-"));
  fs.copyFileSync(await download.path(), path.join(dir, "kneeload.json"));
  for (const n of S01_FILES) fs.copyFileSync(path.join(S01, n), path.join(dir, n));
  execFileSync(CLI_BIN, ["run", path.join(dir, "kneeload.json"), "--out", path.join(dir, "out")], { stdio: "pipe" });
  const cli = JSON.parse(fs.readFileSync(path.join(dir, "out", "summary.json"), "utf8"));
  // And its gait analyses are the page's, byte for byte.
  execFileSync(CLI_BIN, ["analyse", path.join(dir, "kneeload.json"), "--out", path.join(dir, "gait")], { stdio: "pipe" });
  for (const [name, text] of Object.entries(pageCsv)) assert.equal(text, fs.readFileSync(path.join(dir, "gait", name), "utf8"), name);
  for (const side of ["left", "right"]) {
    for (const key of ["knee_total_bw", "knee_dp_bw", "knee_ap_bw", "knee_ml_bw", "hip_total_bw", "ankle_total_bw"]) {
      const value = Number(await page.getAttribute("#peak-" + side + "-" + key, "data-value"));
      const want = cli.peaks[side][key];
      assert.ok(Math.abs(value - want) <= 1e-12 * Math.max(1, Math.abs(want)), side + " " + key + ": page " + value + " vs CLI " + want);
    }
  }
  assert.equal(cli.lab.up, "+Y");
  assert.equal(cli.lab.forward, "+X");
  assert.equal(cli.landmark_preset.name, "opensim-gait2392");
  fs.rmSync(dir, { recursive: true, force: true });
  assert.deepEqual(errors, []);
  await page.close();
});

// A Visual3D marker export (the demo's) as Qualisys Track Manager writes its 3D TSV: mm, a marker
// not seen as 0 0 0.
function v3dToQtm(text, rate) {
  const rows = text.split(/\r?\n/);
  const names = rows[1].split("\t").slice(1).filter((_, j) => j % 3 === 0);
  const data = rows.slice(5).filter((r) => r.trim() !== "");
  const out = [
    "NO_OF_FRAMES\t" + data.length,
    "NO_OF_CAMERAS\t10",
    "NO_OF_MARKERS\t" + names.length,
    "FREQUENCY\t" + rate,
    "DATA_INCLUDED\t3D",
    "MARKER_NAMES\t" + names.join("\t"),
  ];
  out.push(["Frame", "Time", ...names.flatMap((n) => [n + " X", n + " Y", n + " Z"])].join("\t"));
  data.forEach((r, i) => {
    const v = r.split("\t").slice(1);
    const xyz = names.flatMap((_, k) => {
      const m = v.slice(3 * k, 3 * k + 3);
      return m.some((c) => c.trim() === "") ? ["0.000", "0.000", "0.000"] : m.map((c) => String(Number(c) * 1000));
    });
    out.push([i + 1, i / rate, ...xyz].join("\t"));
  });
  return out.join("\n") + "\n";
}

test("Qualisys TSV exports are read as such (mm as they state it) and give the Visual3D files' loads", async () => {
  const peaks = async (page) => {
    const out = {};
    for (const side of ["left", "right"])
      for (const key of ["knee_total_bw", "hip_total_bw", "ankle_total_bw"])
        out[side + " " + key] = Number(await page.getAttribute("#peak-" + side + "-" + key, "data-value"));
    return out;
  };
  const { page, errors } = await openPage();
  await dropDemoWithoutDescription(page);
  await page.click("#run");
  await results(page);
  const v3d = await peaks(page);
  assert.ok(Object.values(v3d).every((v) => v > 0.5), JSON.stringify(v3d));
  await page.close();

  const qtm = await openPage();
  const file = (name, text) => ({ name, mimeType: "text/plain", buffer: Buffer.from(text) });
  const rate = JSON.parse(fs.readFileSync(path.join(DEMO, "kneeload.json"), "utf8")).motion.rate_hz;
  await qtm.page.setInputFiles("#file-input", [
    file("standing.tsv", v3dToQtm(fs.readFileSync(path.join(DEMO, "static.txt"), "utf8"), rate)),
    file("squat-markers.tsv", v3dToQtm(fs.readFileSync(path.join(DEMO, "motion.txt"), "utf8"), rate)),
    file("joint-kinetics.txt", fs.readFileSync(path.join(DEMO, "kinetics.txt"), "utf8")),
  ]);
  await qtm.page.waitForSelector("#form:not(.hidden)");
  assert.equal(await qtm.page.inputValue("#f-static"), "standing.tsv");
  assert.equal(await qtm.page.inputValue("#f-motion"), "squat-markers.tsv");
  for (const id of ["#f-static-unit", "#f-motion-unit"]) {
    assert.equal(await qtm.page.inputValue(id), "");
    assert.match(await qtm.page.textContent(id + " option:first-child"), /as the file states \(mm\)/);
  }
  await qtm.page.fill("#f-mass", "35");
  await qtm.page.fill("#f-age", "9");
  await qtm.page.click("#run");
  await results(qtm.page);
  const got = await peaks(qtm.page);
  for (const [k, want] of Object.entries(v3d))
    assert.ok(Math.abs(got[k] - want) <= 1e-9 * Math.max(1, Math.abs(want)), k + ": Qualisys " + got[k] + " vs Visual3D " + want);
  assert.deepEqual(errors, []);
  assert.deepEqual(qtm.errors, []);
  await qtm.page.close();
});

test("the mapping is what runs: a corrected cluster runs, and survives later form changes", async () => {
  const { page, errors } = await openPage();
  await dropDemoWithoutDescription(page);
  await page.selectOption("#f-up", "+Z");
  await page.selectOption("#f-forward", "+Y");
  await page.click("#mapping summary");
  await page.fill("#tr-left_thigh", "LTH1, LTH2, NOPE3");
  await page.click("#run");
  // The message sits under the left thigh's row of the mapping, focused.
  await page.waitForSelector("div.error", { timeout: 60000 });
  const m = await messageAfter(page, "#tr-left_thigh");
  assert.ok(m, "a message next to the left thigh's tracking markers: " + (await messages(page)));
  assert.match(m.text, /NOPE3/);
  assert.equal(m.focused, true);
  // Typed into a form field, then a click on a mapping field: the click lands, the text stays.
  await page.fill("#f-height", "1.32");
  await page.click("#tr-left_thigh");
  assert.equal(await page.evaluate(() => document.activeElement.id), "tr-left_thigh");
  await page.fill("#tr-left_thigh", "LTH1, LTH2, LTH3, LTH4");
  await page.fill("#f-age", "9.0");
  await page.selectOption("#f-moments", "internal");
  assert.equal(await page.inputValue("#tr-left_thigh"), "LTH1, LTH2, LTH3, LTH4");
  await page.click("#run");
  await results(page);
  const desc = await page.evaluate(() => JSON.parse(window.kneeload.state.lastRun.description.text));
  assert.deepEqual(desc.tracking.left_thigh, ["LTH1", "LTH2", "LTH3", "LTH4"]);
  assert.deepEqual(errors, []);
  await page.close();
});

test("wrong lab axes stop the run next to the axes, with the fix one click away", async () => {
  const { page, errors } = await openPage();
  await dropDemoWithoutDescription(page);
  // The demo child's lab is +Z up, +Y forward.
  await page.selectOption("#f-up", "+Y");
  await page.selectOption("#f-forward", "+X");
  await page.click("#run");
  await page.waitForSelector("div.error", { timeout: 60000 });
  const m = await messageAfter(page, "#f-up");
  assert.ok(m, "a message after the lab axes: " + (await messages(page)));
  assert.match(m.text, /lab\.up/);
  assert.match(m.text, /\+Z/);
  assert.equal(m.focused, true);
  assert.equal(await page.isHidden("#results"), true, "no result from wrong axes");
  await page.click("text=Take the axes from the data and run again");
  await results(page);
  const desc = await page.evaluate(() => JSON.parse(window.kneeload.state.lastRun.description.text));
  assert.deepEqual(desc.lab, { up: "auto", forward: "auto" });
  const summary = await page.evaluate(() => window.kneeload.state.summary.lab);
  assert.equal(summary.up, "+Z");
  assert.equal(summary.forward, "+Y");
  assert.deepEqual(errors, []);
  await page.close();
});

test("plain words: a description's bad field names the field and says what was expected, once, next to its file", async () => {
  const { page } = await openPage();
  const d = JSON.parse(fs.readFileSync(path.join(DEMO, "kneeload.json"), "utf8"));
  d.subject.mass_kg = "seventy";
  const files = ["static.txt", "motion.txt", "kinetics.txt", "emg.txt"].map((n) => ({
    name: n,
    mimeType: "text/plain",
    buffer: fs.readFileSync(path.join(DEMO, n)),
  }));
  await page.setInputFiles("#file-input", [
    { name: "kneeload.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(d, null, 2)) },
    ...files,
  ]);
  await page.waitForFunction(() => document.querySelectorAll("#files tbody tr").length === 5);
  await page.click("#run");
  await page.waitForSelector("div.error", { timeout: 60000 });
  const m = await messageAfter(page, '#files tr[data-file="kneeload.json"]');
  assert.ok(m, "the message under the description's row: " + (await messages(page)));
  assert.match(m.text, /subject\.mass_kg/);
  assert.match(m.text, /a number/);
  assert.match(m.text, /seventy/);
  assert.doesNotMatch(m.text, /invalid type|f64/);
  assert.equal(m.text.split("seventy").length - 1, 1, "printed once: " + m.text);
  await page.close();
});

test("a missing landmark: every missing role in one message, with the label looked for and the nearest in the file", async () => {
  const { page } = await openPage();
  // Two of the study's landmarks renamed in the static trial.
  const st = fs.readFileSync(path.join(DEMO, "static.txt"), "utf8").replace(/\bLLE\b/g, "L_LE").replace(/\bRME\b/g, "RMEX");
  const files = [
    ["standing.txt", st],
    ["squat-markers.txt", fs.readFileSync(path.join(DEMO, "motion.txt"), "utf8")],
    ["joint-kinetics.txt", fs.readFileSync(path.join(DEMO, "kinetics.txt"), "utf8")],
  ];
  await page.setInputFiles("#file-input", files.map(([name, text]) => ({ name, mimeType: "text/plain", buffer: Buffer.from(text) })));
  await page.waitForSelector("#form:not(.hidden)");
  await page.fill("#f-mass", "35");
  for (const id of ["#f-static-unit", "#f-motion-unit"]) await page.selectOption(id, "m");
  await page.selectOption("#f-up", "+Z");
  await page.selectOption("#f-forward", "+Y");
  // The mapping says so before the run, and is open.
  assert.equal(await page.evaluate(() => /** @type {HTMLDetailsElement} */ (document.getElementById("mapping")).open), true);
  assert.match(await page.textContent("#preset-status"), /LLE/);
  assert.match(await page.textContent("#preset-status"), /RME/);
  await page.click("#run");
  await page.waitForSelector("div.error", { timeout: 60000 });
  const text = await messages(page);
  assert.match(text, /LLE/);
  assert.match(text, /RME/);
  assert.match(text, /L_LE/, "the nearest label in the file: " + text);
  assert.match(text, /RMEX/);
  await page.close();
});

test("keyboard: skip links, Enter runs, few Tabs to Run, a focus ring with contrast", async () => {
  const { page } = await openPage();
  // The first Tab on the page reaches the skip link to Run.
  await page.keyboard.press("Tab");
  assert.equal(await page.evaluate(() => document.activeElement.textContent), "Skip to Run the model");
  await dropDemoWithoutDescription(page);
  await page.selectOption("#f-up", "+Z");
  await page.selectOption("#f-forward", "+Y");
  await page.focus(".skip-link");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => location.hash === "#run");
  // Tabs from "Choose files…" to Run (the mapping folded: its names are complete).
  await page.focus("#file-input");
  let tabs = 0;
  while (tabs < 80 && (await page.evaluate(() => document.activeElement.id)) !== "run") {
    await page.keyboard.press("Tab");
    tabs++;
  }
  assert.ok(tabs <= 30, tabs + " Tabs from Choose files to Run");
  // The focus ring against white: WCAG 2.2 non-text contrast 3:1.
  const ring = await page.evaluate(() => getComputedStyle(document.activeElement).outlineColor);
  assert.ok(contrast(ring, "rgb(255, 255, 255)") >= 3, "focus ring " + ring);
  // Enter in a number field runs.
  await page.press("#f-mass", "Enter");
  await results(page);
  await page.close();
});

// WCAG relative-luminance contrast of two CSS rgb() colours.
function contrast(a, b) {
  const lum = (c) => {
    const [r, g, bl] = c.match(/\d+(\.\d+)?/g).slice(0, 3).map((v) => {
      const x = Number(v) / 255;
      return x <= 0.03928 ? x / 12.92 : Math.pow((x + 0.055) / 1.055, 2.4);
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * bl;
  };
  const [l1, l2] = [lum(a), lum(b)].sort((x, y) => y - x);
  return (l1 + 0.05) / (l2 + 0.05);
}

test("the demo child (a 9-year-old's squat): the study's values beside the peaks, labelled as the study's", async () => {
  const { page } = await openPage();
  await page.click("#demo");
  await results(page);
  const head = await page.locator("#peaks thead th").allTextContents();
  assert.equal(head.length, 4);
  assert.match(head[3], /the study's squat \(children\)/);
  assert.match(await page.textContent("#study-note"), /study/);
  await page.close();
});

test("the table's peaks are marked on the plot, where they are", async () => {
  const { page } = await openPage();
  await page.click("#demo");
  await results(page);
  const svg = await page.innerHTML('figure[data-plot="knee"] .svg');
  for (const side of ["left", "right"]) {
    // The label carries the table's value as the table prints it.
    const shown = await page.textContent("#peak-" + side + "-knee_total_bw");
    assert.ok(
      new RegExp(">\\s*peak " + shown.replace(".", "\\.") + "\\s*<").test(svg),
      side + " peak " + shown + " marked on the knee plot"
    );
  }
  await page.close();
});

// The CLI's summary of the demo child run with `settings` merged into its description's settings.
function cliSummaryWith(settings) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-settings-"));
  try {
    for (const n of fs.readdirSync(DEMO)) fs.copyFileSync(path.join(DEMO, n), path.join(dir, n));
    const d = JSON.parse(fs.readFileSync(path.join(DEMO, "kneeload.json"), "utf8"));
    d.settings = Object.assign({}, d.settings, settings);
    fs.writeFileSync(path.join(dir, "kneeload.json"), JSON.stringify(d));
    execFileSync(CLI_BIN, ["run", path.join(dir, "kneeload.json"), "--out", path.join(dir, "out")], { stdio: "pipe" });
    return JSON.parse(fs.readFileSync(path.join(dir, "out", "summary.json"), "utf8"));
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

test("the patellofemoral force: its plot with the table's peaks, its row in the peaks table, the mechanism in the report's head; " +
  "tendon from the model settings", async () => {
  const { page, errors } = await openPage();
  await page.click("#demo");
  await results(page);
  const pf = 'figure[data-plot="patellofemoral"] .svg';
  // Shown, with the peaks it marks (the table's, as printed), for the mechanism in force.
  const check = async (mechanism, label, cli) => {
    await page.waitForFunction(
      (m) => document.querySelector('figure[data-plot="patellofemoral"] .svg').innerHTML.includes("patella: " + m),
      mechanism,
      { timeout: 60000 }
    );
    const svg = await page.innerHTML(pf);
    assert.ok(svg.includes("table peak, left") && svg.includes("table peak, right"), "the peak markers' legend");
    assert.match(await page.textContent("#peaks tbody"), /patellofemoral contact force, total \(×BW\)/);
    for (const side of ["left", "right"]) {
      const shown = await page.textContent("#peak-" + side + "-patellofemoral_bw");
      assert.equal(shown, cli.peaks[side].patellofemoral_bw.toFixed(3), side + " patellofemoral peak as the CLI's");
      assert.ok(
        new RegExp(">\\s*peak " + shown.replace(".", "\\.") + "\\s*<").test(svg),
        side + " peak " + shown + " marked on the patellofemoral plot"
      );
    }
    assert.equal(await page.textContent('#report-facts dd[data-fact="patella"]'), label);
    assert.equal(cli.model.patella.label, label);
  };
  await check("cylinder", "cylinder (the study's)", JSON.parse(fs.readFileSync(path.join(OUT, "cli", "summary.json"), "utf8")));
  const nav = await page.locator("#section-nav a:visible").allTextContents();
  assert.ok(nav.includes("Patellofemoral force"), nav.join(" | "));
  // The model settings' tendon, against the CLI on the same description with settings.patella "tendon".
  await page.click("#model-details summary");
  assert.ok(await page.isDisabled("#patellar-force-ratio"), "no ligament ratio with the cylinder");
  await page.selectOption("#patella", "tendon");
  assert.ok(await page.isEnabled("#patellar-force-ratio"));
  await page.click("#run");
  const cli = cliSummaryWith({ patella: "tendon" });
  await check("tendon", "tendon (patellar ligament, van Eijden 1985 angle; published force ratio)", cli);
  assert.deepEqual(errors, []);
  await page.close();
});

test("the knee kinematics: rolling from the model settings gives the CLI's rolling run, named in the report's head", async () => {
  const { page, errors } = await openPage();
  await page.click("#demo");
  await results(page);
  const hinge = JSON.parse(fs.readFileSync(path.join(OUT, "cli", "summary.json"), "utf8"));
  assert.equal(await page.textContent('#report-facts dd[data-fact="knee"]'), hinge.model.knee.label);
  await page.click("#model-details summary");
  await page.selectOption("#knee", "rolling");
  await page.click("#run");
  const cli = cliSummaryWith({ knee: "rolling" });
  assert.notEqual(cli.model.knee.label, hinge.model.knee.label);
  await page.waitForFunction((l) => document.querySelector('#report-facts dd[data-fact="knee"]').textContent === l, cli.model.knee.label, {
    timeout: 60000,
  });
  for (const side of ["left", "right"]) {
    const shown = await page.textContent("#peak-" + side + "-knee_total_bw");
    assert.equal(shown, cli.peaks[side].knee_total_bw.toFixed(3), side + " rolling knee peak as the CLI's");
    assert.notEqual(shown, hinge.peaks[side].knee_total_bw.toFixed(3), side + ": the rolling knee moves the peak");
  }
  assert.deepEqual(errors, []);
  await page.close();
});

test("results first: at 1366×768 the subject, the peaks and the knee plot come before anything else", async () => {
  const { page } = await openPage({ width: 1366, height: 768 });
  await page.click("#demo");
  await results(page);
  await page.waitForTimeout(300);
  const top = (sel) => page.evaluate((s) => document.querySelector(s).getBoundingClientRect().top + window.scrollY, sel);
  const start = await top("#results-h");
  assert.ok((await top("#report-facts")) - start < 120, "the subject right under the heading");
  assert.ok((await top("#peaks")) - start < 400, "the peaks within the first screen");
  assert.ok((await top('figure[data-plot="knee"]')) - start < 800, "the knee plot within about a screen");
  // The parameters are folded, with readable names.
  assert.equal(await page.evaluate(() => /** @type {HTMLDetailsElement} */ (document.getElementById("run-details")).open), false);
  const names = await page.locator("#parameters tbody th").allTextContents();
  assert.ok(names.some((n) => n === "inverse dynamics › plates › filter › band › low pass › cutoff (Hz)"), names.slice(0, 5).join(" | "));
  assert.ok(names.every((n) => !/_/.test(n) || /f_max/.test(n)), names.filter((n) => /_/.test(n)).join(" | "));
  // A section navigation.
  const nav = await page.locator("#section-nav a:visible").allTextContents();
  assert.ok(nav.includes("3. Results"));
  // At 1920 the page uses the width: two plots side by side.
  await page.setViewportSize({ width: 1920, height: 1080 });
  await page.waitForTimeout(300);
  const [k, h] = await page.evaluate(() =>
    ["knee", "hip"].map((p) => document.querySelector('figure[data-plot="' + p + '"]').getBoundingClientRect().top)
  );
  assert.ok(Math.abs(k - h) < 2, "knee and hip plots side by side at 1920");
  await page.close();
});

test("the printed report: at most two A4 pages with subject, files, date, model, peaks, counts and the knee and hip plots", async () => {
  const { page } = await openPage();
  await page.click("#demo");
  await results(page);
  await page.waitForSelector('figure[data-plot="print-hip"] svg', { state: "attached", timeout: 30000 });
  await page.emulateMedia({ media: "print" });
  const visible = (sel) => page.isVisible(sel);
  for (const sel of ["#report-facts", "#peaks", "#counts", 'figure[data-plot="print-knee"] svg', 'figure[data-plot="print-hip"] svg'])
    assert.ok(await visible(sel), sel + " prints");
  for (const sel of ["#load", "#describe", "#plots", "#run-details", "#section-nav", "#sensitivity .toolbar"])
    assert.equal(await visible(sel), false, sel + " does not print");
  const facts = await page.textContent("#report-facts");
  for (const f of [
    "Subject",
    "demo-child",
    "Files",
    "static.txt",
    "motion.txt",
    "Model and method",
    "gait2392",
    "Patella",
    "cylinder (the study's)",
    "Run",
    "UTC",
  ])
    assert.ok(facts.includes(f), f + " in the report's head");
  assert.ok(await visible('#peak-left-patellofemoral_bw'), "the patellofemoral peak prints");
  assert.match(facts, /\d{4}-\d{2}-\d{2} \d{2}:\d{2} UTC/);
  // The printed plots' text is readable: their SVG's 12 px labels at no less than 75 % scale.
  const scale = await page.evaluate(() => {
    const s = document.querySelector('figure[data-plot="print-knee"] svg');
    return s.getBoundingClientRect().width / Number(s.getAttribute("viewBox").split(" ")[2]);
  });
  assert.ok(scale >= 0.75, "print plot scale " + scale);
  const pdf = await page.pdf({ format: "A4", path: path.join(OUT, "report.pdf") });
  const pages = (pdf.toString("latin1").match(/\/Type\s*\/Page[^s]/g) || []).length;
  assert.ok(pages >= 1 && pages <= 2, pages + " pages");
  await page.close();
});

test("accessibility: axe-core finds no serious or critical violation (form, results)", async () => {
  const axe = fs.readFileSync(require.resolve("axe-core/axe.min.js"), "utf8");
  const { page } = await openPage();
  const scan = async (what) => {
    // Evaluated, not injected as a script tag: the page's Content-Security-Policy forbids that.
    await page.evaluate(axe);
    const r = await page.evaluate(async () => {
      const out = await window.axe.run(document, { resultTypes: ["violations"] });
      return out.violations
        .filter((v) => v.impact === "serious" || v.impact === "critical")
        .map((v) => v.id + ": " + v.help + " (" + v.nodes.map((n) => n.target.join(" ")).slice(0, 3).join("; ") + ")");
    });
    assert.deepEqual(r, [], what);
  };
  await dropDemoWithoutDescription(page);
  await scan("the form");
  await page.click("#demo");
  await results(page);
  await page.waitForSelector('figure[data-plot="muscles"] svg', { timeout: 30000 });
  await scan("the results");
  await page.close();
});

test("C3D files without a description: the motion's plates are found, the page runs them, and its numbers are the CLI's " +
  "on the same C3D", async (t) => {
  // The demo child with plates, written as C3D by the CLI (kneeload to-c3d).
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-c3d-"));
  execFileSync(CLI_BIN, ["to-c3d", path.join(DEMO, "kneeload-plates.json"), "--out", path.join(dir, "c3d")], { stdio: "pipe" });
  const { page, errors } = await openPage({ width: 1366, height: 768 });
  await page.setInputFiles(
    "#file-input",
    ["static.c3d", "motion.c3d"].map((n) => ({
      name: n,
      mimeType: "application/octet-stream",
      buffer: fs.readFileSync(path.join(dir, "c3d", n)),
    }))
  );
  await page.waitForSelector("#form:not(.hidden)");
  await page.waitForFunction(() => /up/.test(document.getElementById("f-axes-detected").textContent), null, { timeout: 30000 });
  // Both recognised as C3D, the plates from the motion file, the units from the files.
  assert.match(await page.textContent('#files tr[data-file="motion.c3d"]'), /c3d/);
  assert.equal(await page.inputValue("#f-static"), "static.c3d");
  assert.equal(await page.inputValue("#f-motion"), "motion.c3d");
  assert.equal(await page.inputValue("#f-source"), "plates");
  assert.equal(await page.inputValue("#f-plates"), "motion.c3d");
  assert.match(await page.textContent("#f-plates-found"), /plate 1: FORCE:FP1, COFP:FP1, FREEMOMENT:FP1; plate 2/);
  assert.match(await page.textContent("#f-static-unit option:first-child"), /as the file states \(mm\)/);
  await page.fill("#f-mass", "35");
  await page.fill("#f-age", "9");
  await page.press("#f-age", "Enter");
  await results(page);
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-desc")]);
  fs.copyFileSync(await download.path(), path.join(dir, "c3d", "form.json"));
  const form = JSON.parse(fs.readFileSync(path.join(dir, "c3d", "form.json"), "utf8"));
  assert.deepEqual(form.force_plates, { file: "motion.c3d", format: "c3d-analog" });
  execFileSync(CLI_BIN, ["run", path.join(dir, "c3d", "form.json"), "--out", path.join(dir, "out")], { stdio: "pipe" });
  const cli = JSON.parse(fs.readFileSync(path.join(dir, "out", "summary.json"), "utf8"));
  for (const side of ["left", "right"]) {
    for (const key of ["knee_total_bw", "knee_dp_bw", "knee_ap_bw", "hip_total_bw", "ankle_total_bw"]) {
      const value = Number(await page.getAttribute("#peak-" + side + "-" + key, "data-value"));
      const want = cli.peaks[side][key];
      assert.ok(Math.abs(value - want) <= 1e-12 * Math.max(1, Math.abs(want)), side + " " + key + ": page " + value + " vs CLI " + want);
    }
  }
  // And the demo's own peaks through its text exports (single precision in the C3D).
  execFileSync(CLI_BIN, ["run", path.join(DEMO, "kneeload-plates.json"), "--out", path.join(dir, "text")], { stdio: "pipe" });
  const text = JSON.parse(fs.readFileSync(path.join(dir, "text", "summary.json"), "utf8"));
  for (const side of ["left", "right"]) assert.ok(Math.abs(text.peaks[side].knee_total_bw - cli.peaks[side].knee_total_bw) < 1e-3, side);
  // A damaged C3D gets its message under its own row.
  const broken = fs.readFileSync(path.join(dir, "c3d", "motion.c3d")).subarray(0, 5000);
  await page.setInputFiles("#file-input", [{ name: "cut.c3d", mimeType: "application/octet-stream", buffer: broken }]);
  await page.waitForFunction(() => /truncated/.test(document.body.textContent), null, { timeout: 30000 });
  assert.match(await messages(page), /cut\.c3d[\s\S]*truncated: the header announces 2301 frames/);
  fs.rmSync(dir, { recursive: true, force: true });
  assert.deepEqual(errors, []);
  await page.close();
});

test("A session of C3D walks dropped at once: every trial on the worker pool, one that fails listed, " +
  "the across-trial mean ± SD the CLI's batch gives", { skip: !fs.existsSync(S01) && "no ../shared/data/subject01-walk" }, async (t) => {
  // OpenSim's subject01 as C3D (kneeload to-c3d), its walk three times under three names, and a
  // fourth walk cut short.
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-session-"));
  const c3d = path.join(dir, "c3d");
  execFileSync(CLI_BIN, ["to-c3d", path.join(ROOT, "fixtures", "subject01-walk"), "--out", c3d], { stdio: "pipe" });
  const walk = fs.readFileSync(path.join(c3d, "motion.c3d"));
  const files = [
    { name: "static.c3d", buffer: fs.readFileSync(path.join(c3d, "static.c3d")) },
    { name: "walk01.c3d", buffer: walk },
    { name: "walk02.c3d", buffer: walk },
    { name: "walk03.c3d", buffer: walk },
    { name: "walk04.c3d", buffer: walk.subarray(0, 6000) },
  ];
  const { page, errors } = await openPage({ width: 1366, height: 768 });
  await page.setInputFiles("#file-input", files.map((f) => ({ name: f.name, mimeType: "application/octet-stream", buffer: f.buffer })));
  await page.waitForSelector("#form:not(.hidden)");
  await page.waitForFunction(() => /up/.test(document.getElementById("f-axes-detected").textContent), null, { timeout: 30000 });
  assert.equal(await page.inputValue("#f-motion"), "walk01.c3d");
  await page.fill("#f-mass", "72.6");
  await page.fill("#f-height", "1.803");
  await page.dispatchEvent("#f-mass", "change");
  // The session panel lists the four walks, each with its own plates (its own C3D).
  await page.waitForSelector("#session:not(.hidden) #session-list li[data-trial=walk04]", { timeout: 30000 });
  assert.match(await page.textContent("#session-found"), /^4 trials, from the files loaded/);
  assert.match(await page.textContent("#session-list li[data-trial=walk02]"), /motion: walk02\.c3d, force plates: walk02\.c3d/);
  // Two workers, whatever this machine's cores.
  await page.evaluate(() => (window.kneeloadSession.state.poolSize = 2));
  const outcome = await page.evaluate(() => window.kneeloadSession.runSession());
  assert.equal(outcome.trials, 4);
  assert.equal(outcome.failed, 1);
  assert.match(await page.textContent("#session-list li[data-trial=walk04]"), /failed: .*walk04\.c3d.*truncated/);
  assert.match(await messages(page), /1 of 4 trials failed/);
  await page.waitForSelector('figure[data-plot="session-gait-2"] svg');
  // The page's summary against `kneeload batch` on the same files and the form's description.
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-desc")]);
  const form = JSON.parse(fs.readFileSync(await download.path(), "utf8"));
  const sess = path.join(dir, "session");
  fs.mkdirSync(sess);
  for (const f of files) fs.writeFileSync(path.join(sess, f.name), f.buffer);
  const shared = Object.assign({}, form);
  delete shared.motion;
  delete shared.force_plates;
  const trials = ["walk01", "walk02", "walk03", "walk04"].map((name) => ({
    name,
    motion: Object.assign({}, form.motion, { file: name + ".c3d" }),
    force_plates: { file: name + ".c3d", format: "c3d-analog" },
  }));
  fs.writeFileSync(path.join(sess, "kneeload-session.json"), JSON.stringify({ kneeload_session: 1, shared, trials }));
  try {
    execFileSync(CLI_BIN, ["batch", sess, "--out", path.join(dir, "out"), "--threads", "2"], { stdio: "pipe" });
    assert.fail("the batch has a trial that cannot be read: it exits non-zero");
  } catch (e) {
    assert.notEqual(e.status, 0, String(e.stderr));
  }
  const [pageCsv] = await Promise.all([page.waitForEvent("download"), page.click("#export-session-summary")]);
  const rows = (text) => text.trim().split("\n").map((r) => r.split(","));
  const ours = rows(fs.readFileSync(await pageCsv.path(), "utf8"));
  const cli = rows(fs.readFileSync(path.join(dir, "out", "session_summary.csv"), "utf8"));
  assert.deepEqual(ours[0], cli[0]);
  const seconds = cli[0].indexOf("seconds");
  const error = cli[0].indexOf("error");
  assert.equal(ours.length, cli.length);
  // Every column before the error (the last) but the run times, where each ran.
  const numbers = (row) => row.slice(0, error).filter((_, c) => c !== seconds);
  ours.forEach((r, i) => assert.deepEqual(numbers(r), numbers(cli[i]), "row " + r[0]));
  assert.equal(ours[4][1], "error");
  assert.match(ours[4].slice(error).join(","), /truncated/);
  assert.equal(ours[7][0], "total");
  assert.equal(ours[7][1], "3 of 4 ran");
  // The across-trial mean ± SD of the knee peak: three copies of one walk, so SD 0, and the
  // mean is that walk's peak (subject01's right knee, against OpenSim in tests/validation.rs).
  const col = cli[0].indexOf("right_knee_total_bw");
  assert.equal(ours[5][col], ours[1][col]);
  assert.equal(Number(ours[6][col]), 0);
  // The pooled gait table: 3 trials' cycles.
  const [gaitCsv] = await Promise.all([page.waitForEvent("download"), page.click("#export-session-gait-table")]);
  assert.equal(fs.readFileSync(await gaitCsv.path(), "utf8"), fs.readFileSync(path.join(dir, "out", "session_gait_table.csv"), "utf8"));
  const [cyclesCsv] = await Promise.all([page.waitForEvent("download"), page.click("#export-session-gait-cycles")]);
  assert.equal(fs.readFileSync(await cyclesCsv.path(), "utf8"), fs.readFileSync(path.join(dir, "out", "session_gait_cycles.csv"), "utf8"));
  fs.rmSync(dir, { recursive: true, force: true });
  assert.deepEqual(errors.filter((e) => !/walk04/.test(e)), []);
  await page.close();
});

test("choosing another description file lists that description's session",
  { skip: !fs.existsSync(S01) && "no ../shared/data/subject01-walk" }, async () => {
  // subject01's text exports described by a-text.json (one walk: no session), and the same walk
  // as three C3D trials described by b-walks.json (a session of three).
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-descs-"));
  execFileSync(CLI_BIN, ["to-c3d", path.join(ROOT, "fixtures", "subject01-walk"), "--out", dir], { stdio: "pipe" });
  const walk = fs.readFileSync(path.join(dir, "motion.c3d"));
  const walks = JSON.parse(fs.readFileSync(path.join(dir, "kneeload.json"), "utf8"));
  walks.motion.file = "walk01.c3d";
  walks.force_plates.file = "walk01.c3d";
  const text = JSON.parse(fs.readFileSync(path.join(ROOT, "fixtures", "subject01-walk", "kneeload.json"), "utf8"));
  for (const k of ["static", "motion", "force_plates"]) text[k].file = path.basename(text[k].file);
  const json = (name, v) => ({ name, mimeType: "application/json", buffer: Buffer.from(JSON.stringify(v)) });
  const files = [
    json("a-text.json", text),
    json("b-walks.json", walks),
    ...S01_FILES.map((n) => ({ name: n, mimeType: "text/plain", buffer: fs.readFileSync(path.join(S01, n)) })),
    { name: "static.c3d", mimeType: "application/octet-stream", buffer: fs.readFileSync(path.join(dir, "static.c3d")) },
    ...["walk01.c3d", "walk02.c3d", "walk03.c3d"].map((name) => ({ name, mimeType: "application/octet-stream", buffer: walk })),
  ];
  fs.rmSync(dir, { recursive: true, force: true });
  const { page, errors } = await openPage();
  await page.setInputFiles("#file-input", files);
  await page.waitForSelector("#desc-choice:not(.hidden)");
  assert.equal(await page.inputValue("#desc-select"), "a-text.json");
  const sessionShown = () => page.evaluate(() => !document.getElementById("session").classList.contains("hidden"));
  // Give the session finder time to answer for the first description: no session.
  await page.waitForTimeout(1500);
  assert.equal(await sessionShown(), false);
  await page.selectOption("#desc-select", "b-walks.json");
  await page.waitForSelector("#session:not(.hidden) #session-list li[data-trial=walk03]", { timeout: 30000 });
  assert.match(await page.textContent("#session-found"), /^3 trials, from the files loaded, each trial described as b-walks\.json/);
  await page.selectOption("#desc-select", "a-text.json");
  await page.waitForFunction(() => document.getElementById("session").classList.contains("hidden"), null, { timeout: 30000 });
  assert.deepEqual(errors, []);
  await page.close();
});
