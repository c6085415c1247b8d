// @ts-check
// The single-file page in Firefox (Debian's firefox-esr, driven by puppeteer-core over WebDriver
// BiDi; playwright-core can drive only its own Firefox build, which would be a download): opened
// through file://, the demo child loaded and run, the shown peaks against the CLI's
// summary.json, no network request (as far as BiDi reports them: it does not report the file://
// navigation; page.test.js is the authoritative check) and no error in the page. A screenshot goes to out/e2e/.
"use strict";
const test = require("node:test");
const assert = require("node:assert/strict");
const fs = require("fs");
const path = require("path");
const puppeteer = require("puppeteer-core");
const { ROOT, PAGE, PAGE_URL } = require("./browser.js");

const FIREFOX = process.env.FIREFOX || "/usr/bin/firefox-esr";
const CLI = path.join(ROOT, "out", "e2e", "cli");
const OUT = path.join(ROOT, "out", "e2e");

test("Firefox: the demo child from file:// shows the CLI's peaks", async () => {
  assert.ok(fs.existsSync(PAGE), PAGE + " is missing: run bash build.sh page");
  assert.ok(fs.existsSync(FIREFOX), FIREFOX + " is missing: bash build.sh test installs firefox-esr");
  fs.mkdirSync(OUT, { recursive: true });
  const browser = await puppeteer.launch({ browser: "firefox", executablePath: FIREFOX, headless: true });
  try {
    const page = await browser.newPage();
    const errors = [];
    const requests = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    page.on("console", (m) => {
      if (m.type() === "error") errors.push(m.text());
    });
    page.on("request", (r) => requests.push(r.url()));
    await page.goto(PAGE_URL);
    await page.waitForSelector("body[data-ready=true]", { timeout: 60000 });
    await page.click("#demo");
    await page.waitForSelector('figure[data-plot="knee"] svg', { timeout: 120000 });
    await page.waitForSelector('figure[data-plot="muscles"] svg', { timeout: 60000 });
    const cli = JSON.parse(fs.readFileSync(path.join(CLI, "summary.json"), "utf8"));
    for (const side of ["left", "right"]) {
      for (const key of ["knee_total_bw", "knee_dp_bw", "knee_ap_bw", "knee_ml_bw"]) {
        const value = await page.$eval("#peak-" + side + "-" + key, (e) => Number(e.getAttribute("data-value")));
        const want = cli.peaks[side][key];
        assert.ok(
          Math.abs(value - want) <= 1e-12 * Math.max(1, Math.abs(want)),
          side + " " + key + ": Firefox " + value + " vs CLI " + want
        );
      }
    }
    await page.screenshot({ path: path.join(OUT, "demo-child-firefox.png") });
    const network = requests.filter((u) => !(u === PAGE_URL || u.startsWith("blob:") || u.startsWith("data:")));
    assert.deepEqual(network, [], "the page made network requests");
    assert.deepEqual(errors, [], "errors in the page");
  } finally {
    await browser.close();
  }
});
