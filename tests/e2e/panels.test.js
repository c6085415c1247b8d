// @ts-check
// The panels as a clinician meets them (issue 10), end to end in headless Chromium through
// file:// (`bash build.sh page` first; no CLI output needed):
// - a message sits right after the control that caused it and takes the focus (the GRF study on
//   a trial without plates, a what-if with no leg, a malformed database file), in plain words;
// - the tables name their quantities in words with units (no raw key such as knee_dp_bw or
//   limbs_p), a failed what-if says so and the comparison still shown is called the previous one,
//   the MAS Cancel message says what is shown;
// - the expert settings are folded, closed, after the results;
// - printed: none of the panels' UI text; a result section prints only when its "Include in the
//   printed report" box is checked;
// - Enter in a what-if displacement field runs the what-if.
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const shared = require("./browser.js");
const { PAGE, launch } = shared;

let browser;
let requests = [];

test.before(async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  browser = await launch();
  browser.context.on("request", (r) => requests.push(r.url()));
});

test.after(async () => {
  if (browser) await browser.close();
});

async function openWithDemo(button) {
  const { page, errors } = await shared.openPage(browser);
  await page.click(button || "#demo");
  await page.waitForSelector('#analyses:not(.hidden) figure[data-plot="fig-3-1"] svg', { timeout: 120000 });
  await page.waitForSelector("#sensitivity:not(.hidden)");
  await page.waitForFunction(() => document.querySelectorAll("#wi-procedure option").length > 0);
  return { page, errors };
}

// The message box placed for the control `at`: the element right after the control's block
// (as app.js's messageAnchor finds it), whether it has the focus, and its text.
function messageAfter(page, at) {
  return page.evaluate((sel) => {
    const c = document.querySelector(sel);
    const block = c.closest("tr, p, fieldset, .toolbar, .grid, figure, details, table") || c;
    const next = block.nextElementSibling;
    const isMessage = !!next && (next.classList.contains("error") || next.classList.contains("info"));
    const r = next ? next.getBoundingClientRect() : null;
    return {
      isMessage,
      focused: isMessage && document.activeElement === next,
      inView: !!r && r.top >= 0 && r.bottom <= window.innerHeight,
      text: next ? next.textContent : "",
      kind: next ? next.className : "",
    };
  }, at);
}

// Text as a reader sees it: of visible elements only.
const visibleText = (page, sel) =>
  page.evaluate((s) => [...document.querySelectorAll(s)].filter((e) => e.offsetParent !== null).map((e) => e.innerText).join("\n"), sel);

const RAW_KEY = /_bw\b|_p\b|_pct\b|_sd\b|\bknee_jcf|\bxBW\b/;

test("messages: next to the control that caused them, focused, in plain words", async () => {
  requests = [];
  const { page, errors } = await openWithDemo();

  // The GRF study on a joint-kinetics trial: refused, the message under its button, focused.
  await page.click("#grf-run");
  await page.waitForSelector("#sensitivity .error", { timeout: 30000 });
  let m = await messageAfter(page, "#grf-run");
  assert.ok(m.isMessage, "the GRF message follows the GRF button's toolbar");
  assert.ok(m.focused, "the GRF message has the focus");
  assert.ok(m.inView, "the GRF message is in view");
  assert.match(m.text, /needs force plates/);
  assert.equal(await page.locator("#messages > *").count(), 0, "nothing in the page's top message area");

  // A custom what-if with no leg: refused before running, the message after the custom box.
  await page.check("#wi-mode-custom");
  await page.uncheck("#wi-right");
  await page.click("#wi-run");
  m = await messageAfter(page, "#wi-left");
  assert.ok(m.isMessage && /error/.test(m.kind), "the no-leg message follows the leg checkboxes' fieldset");
  assert.ok(m.focused, "the no-leg message has the focus");
  assert.match(m.text, /choose at least one leg/);
  assert.doesNotMatch(await page.textContent("#wi-status"), /Done/);

  // A malformed database file: the folded settings open, the message under the file control.
  assert.equal(await page.evaluate(() => /** @type {HTMLDetailsElement} */ (document.getElementById("model-details")).open), false);
  await page.setInputFiles("#db-file", {
    name: "clinic-db.json",
    mimeType: "application/json",
    buffer: Buffer.from('{ "name": "clinic", "muscles": [ '),
  });
  await page.waitForSelector("#model-panel .error", { timeout: 30000 });
  m = await messageAfter(page, "#db-file");
  assert.ok(m.isMessage, "the database message follows the file control");
  assert.ok(m.focused, "the database message has the focus");
  assert.ok(m.inView, "the database message is in view");
  assert.equal(
    await page.evaluate(() => /** @type {HTMLDetailsElement} */ (document.getElementById("model-details")).open),
    true,
    "the settings opened to show it"
  );
  assert.match(m.text, /clinic-db\.json/, "names the file");
  assert.match(m.text, /cannot be used; the database in use is unchanged/);
  assert.match(m.text, /the file ends before the JSON is complete/, "says what is wrong in plain words");
  assert.doesNotMatch(m.text, /EOF|Error\(|serde|unwrap/);
  assert.match(await page.textContent("#database"), /^gait2392/, "the built-in database stays in use");
  assert.deepEqual(shared.networkRequests(requests), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("plain words: the tables' labels, a failed what-if, Enter runs the what-if, the MAS Cancel message", async () => {
  requests = [];
  const { page, errors } = await openWithDemo();
  // Table 3.2 and the sEMG table.
  assert.ok((await page.locator("#table-3-2 tbody tr").count()) > 0);
  const headers = await page.locator("#table-3-2 thead th").allTextContents();
  assert.ok(headers.includes("p, left vs right (paired t)"), "Table 3.2's p column in words: " + headers.join(" | "));
  assert.ok((await page.locator("#table-3-2 tbody td", { hasText: "knee DP, compression − (×BW)" }).count()) === 2);

  // A procedure what-if, then a custom one the library refuses (a zero move): no stale "Done".
  await page.selectOption("#wi-procedure", "anteromedial tibial tubercle transfer");
  await page.click("#wi-run");
  await page.waitForFunction(() => /^Done: /.test(document.getElementById("wi-status").textContent), null, { timeout: 90000 });
  assert.match(await page.textContent("#wi-shown"), /anteromedial tibial tubercle transfer \(right leg\)/);
  assert.ok((await page.locator("#whatif-peaks tbody td", { hasText: "hip contact force, total (×BW)" }).count()) === 2);
  await page.check("#wi-mode-custom");
  await page.selectOption("#wi-target", "quadriceps tendon");
  // Enter in a displacement field runs it (0, 0, 0: refused by the library).
  await page.focus("#wi-medial");
  await page.keyboard.press("Enter");
  await page.waitForSelector("#analyses .error", { timeout: 90000 });
  let m = await messageAfter(page, "#wi-run");
  assert.ok(m.isMessage && m.focused, "the refusal follows the Run button, focused");
  assert.match(m.text, /What-if failed/);
  const status = await page.textContent("#wi-status");
  assert.doesNotMatch(status, /Done/);
  assert.match(status, /failed; the comparison shown below is still the previous one: anteromedial tibial tubercle transfer/);
  assert.equal(await page.isVisible("#whatif-peaks"), true, "the previous comparison stays, called the previous one");
  // Enter with a real move: it runs and its comparison replaces the previous one.
  await page.fill("#wi-anterior", "12");
  await page.fill("#wi-medial", "10");
  await page.focus("#wi-anterior");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() => /^Done: quadriceps tendon moved/.test(document.getElementById("wi-status").textContent), null, {
    timeout: 90000,
  });
  assert.match(await page.textContent("#wi-shown"), /quadriceps tendon moved/);

  // The MAS study cancelled with no study shown: the message says there is nothing to show.
  await page.click("#mas-run");
  await page.waitForFunction(() => window.KneeLoadSensitivity.state.progress.done > 0, null, { timeout: 60000 });
  await page.click("#mas-cancel");
  await page.waitForSelector("#sensitivity .info", { timeout: 10000 });
  m = await messageAfter(page, "#mas-run");
  assert.ok(m.isMessage && m.focused, "the Cancel message follows the study's button, focused");
  assert.match(m.text, /cancelled: it has no results to show/);
  assert.equal(await page.isHidden("#mas-results"), true);
  // A short study, then a cancelled one: its results are still shown, and the message says so.
  const t = await page.evaluate(() => window.KneeLoadSensitivity.runMas({ trials: 2 }));
  assert.equal(t.tasks, 168);
  assert.equal(await page.isVisible("#mas-results"), true);
  await page.click("#mas-run");
  await page.waitForFunction(() => window.KneeLoadSensitivity.state.progress.done > 0, null, { timeout: 60000 });
  assert.equal(await page.isVisible("#mas-results"), true, "the previous study stays shown while the next one runs");
  await page.click("#mas-cancel");
  await page.waitForSelector("#sensitivity .info", { timeout: 10000 });
  assert.match(await page.textContent("#sensitivity .info"), /The results shown below are those of the previous study/);
  assert.equal(await page.isVisible("#mas-results"), true);
  await page.selectOption("#mas-filter", "all");

  // No raw key in any visible table of the panels (the CSV exports keep them).
  const text = await visibleText(page, "#analyses table, #sensitivity table");
  assert.ok(text.length > 1000, "the tables are shown");
  assert.doesNotMatch(text, RAW_KEY);
  assert.match(text, /peak knee DP, compression − \(×BW\)/);
  assert.match(text, /p \(Kruskal–Wallis\)/);
  assert.deepEqual(shared.networkRequests(requests), []);
  assert.deepEqual(errors, []);
  await page.close();
});

test("the GRF tables in words; printed, only the chosen result sections and none of the panels' UI", async () => {
  requests = [];
  const { page, errors } = await openWithDemo("#demo-plates");
  await page.click("#grf-run");
  await page.waitForSelector("#grf-results:not(.hidden)", { timeout: 180000 });
  const grf = await visibleText(page, "#grf-tables table");
  assert.doesNotMatch(grf, RAW_KEY);
  assert.match(grf, /p \(paired t\)/);
  assert.match(grf, /knee DP, compression −/);

  // The expert settings: folded, closed, after the results, the settings in force in the summary.
  const model = await page.evaluate(() => {
    const d = /** @type {HTMLDetailsElement} */ (document.getElementById("model-details"));
    const after = !!(
      document.getElementById("results").compareDocumentPosition(document.getElementById("model-panel")) & Node.DOCUMENT_POSITION_FOLLOWING
    );
    return {
      open: d.open,
      after,
      last: document.querySelector("main > section:last-of-type").id,
      summary: d.querySelector("summary").textContent,
    };
  });
  assert.equal(model.open, false);
  assert.ok(model.after, "the model panel follows the results");
  assert.equal(model.last, "model-panel");
  assert.match(
    model.summary,
    new RegExp(
      /^Model and method \(expert settings\) In force: database: gait2392 .*, built in; /.source +
        /criterion: sum of squared stresses.*; muscle strength: gait2392/.source
    )
  );

  // Every control of the panels has a name and is in the tab order.
  await page.click("#model-details > summary");
  const unnamed = await page.evaluate(() =>
    [...document.querySelectorAll("#model-panel, #analyses, #sensitivity")]
      .flatMap((s) => [.../** @type {NodeListOf<HTMLInputElement>} */ (s.querySelectorAll("input, select, button, summary"))])
      .filter((c) => {
        const name =
          (c.labels && [...c.labels].map((l) => l.textContent).join(" ").trim()) ||
          c.getAttribute("aria-label") ||
          (/^(BUTTON|SUMMARY)$/.test(c.tagName) && c.textContent.trim());
        return !name || c.tabIndex < 0;
      })
      .map((c) => c.id || c.outerHTML.slice(0, 80)),
  );
  assert.deepEqual(unnamed, [], "controls without a name or out of the tab order");
  await page.click("#model-details > summary");

  // Every optional section unchecked by default; choose Table 3.2 and the GRF study.
  const boxes = await page
    .locator(".report-include input[type=checkbox]")
    .evaluateAll((bs) => bs.map((b) => [b.id, b.checked, b.labels[0].textContent.trim()]));
  assert.deepEqual(boxes.map((b) => b[0]), ["print-repetitions", "print-gait", "print-emg", "print-whatif", "print-grf", "print-mas"]);
  for (const [id, checked, label] of boxes) {
    assert.equal(checked, false, id + " unchecked by default");
    assert.equal(label, "Include in the printed report");
  }
  await page.check("#print-repetitions");
  await page.check("#print-grf");
  await page.emulateMedia({ media: "print" });
  const ui = [
    "#analyses-h",
    "#sensitivity-h",
    "#wi-run",
    "#whatif-controls",
    "#grf-run",
    "#mas-run",
    "#grf-export",
    "#export-table-3-2",
    "#print-repetitions",
    "#print-grf",
    "#mas-filter",
    "#mas-progress-panel",
    "#model-panel",
  ];
  for (const sel of ui) assert.equal(await page.isVisible(sel), false, sel + " is not printed");
  assert.equal(await page.isVisible("#sensitivity > .no-print > p.muted"), false, "the Sensitivity panel's prose is not printed");
  assert.equal(await page.isVisible("#table-3-2"), true, "the chosen Table 3.2 prints");
  assert.equal(await page.isVisible('figure[data-plot="fig-3-2"]'), true, "with its figures");
  assert.equal(await page.isVisible("#grf-peaks"), true, "the chosen GRF study prints");
  assert.equal(await page.isVisible("#grf-h"), true, "with its heading");
  assert.equal(await page.isVisible("#emg-table"), false, "the sEMG table, not chosen, does not print");
  // Unchecked again: it does not print.
  await page.emulateMedia({ media: "screen" });
  await page.uncheck("#print-grf");
  await page.emulateMedia({ media: "print" });
  assert.equal(await page.isVisible("#grf-peaks"), false);
  assert.equal(await page.isVisible("#table-3-2"), true);
  await page.emulateMedia({ media: "screen" });
  assert.deepEqual(shared.networkRequests(requests), []);
  assert.deepEqual(errors, []);
  await page.close();
});

// The Model panel's knee moment-arm curves (issue 11; the CLI's `kneeload curves`): a neutral
// subject's until a run, then the run's child's; four panels; the CSV offered as a download.
test("the Model panel: the knee moment-arm curves figure and its CSV", async () => {
  requests = [];
  const { page, errors } = await shared.openPage(browser);
  await page.click("#model-details > summary");
  const fig = 'figure[data-plot="knee-curves"]';
  await page.waitForSelector(fig + ":not(.hidden) svg", { timeout: 60000 });
  const titles = [
    "(a) knee flexion moment arms",
    "(b) patellar tendon angle",
    "(c) patellar ligament force ratio r(θ)",
    "(d) effective quadriceps moment arm",
  ];
  const svgText = () => page.evaluate((sel) => document.querySelector(sel + " svg").textContent, fig);
  let text = await svgText();
  for (const t of titles) assert.ok(text.includes(t), "the figure has the panel " + t);
  assert.match(text, /right leg/);
  assert.match(
    await page.textContent("#curves-caption"),
    /neutral subject.*Mechanisms: the cylinder \(grey, dashed\) and the patellar tendon/
  );
  assert.equal(await page.getAttribute(fig + " svg", "role"), "img");

  const csv = async () => {
    assert.ok(await page.isVisible("#curves-csv"), "the CSV link is shown");
    assert.match(await page.getAttribute("#curves-csv", "href"), /^blob:/);
    const [d] = await Promise.all([page.waitForEvent("download"), page.click("#curves-csv")]);
    assert.equal(d.suggestedFilename(), "knee_moment_arms.csv");
    return fs.readFileSync(await d.path(), "utf8").trim().split("\n");
  };
  let lines = await csv();
  assert.match(
    lines[0],
    new RegExp(
      /^mechanism,knee,side,knee_flexion_deg,patellar_tendon_angle_deg,patellar_force_ratio,/.source +
        /effective_quadriceps_moment_arm_mm,BFLH_knee_flexion_moment_arm_mm,/.source
    )
  );
  assert.equal(lines.length, 1 + 2 * 121, "121 angles per mechanism, right leg");
  assert.deepEqual([...new Set(lines.slice(1).map((l) => l.split(",")[0]))], ["cylinder", "tendon"]);
  assert.deepEqual([...new Set(lines.slice(1).map((l) => l.split(",")[1]))], ["hinge"], "the default knee, the hinge");
  assert.deepEqual(lines.slice(1, 122).map((l) => Number(l.split(",")[3])), [...Array(121).keys()], "knee flexion 0 to 120 deg");

  // After a run: the run's child, both legs in the CSV, the right one drawn.
  await page.click("#demo");
  await page.waitForFunction(() => /last run's child/.test(document.getElementById("curves-caption").textContent), null, {
    timeout: 120000,
  });
  await page.waitForFunction((sel) => /left leg's are in the CSV/.test(document.querySelector(sel + " svg").textContent), fig, {
    timeout: 30000,
  });
  text = await svgText();
  for (const t of titles) assert.ok(text.includes(t), "after the run, the figure has the panel " + t);
  lines = await csv();
  assert.equal(lines.length, 1 + 4 * 121, "121 angles per mechanism and leg");
  assert.deepEqual(errors, []);
  assert.deepEqual(shared.networkRequests(requests), [], "no network connection");
  await page.close();
});
