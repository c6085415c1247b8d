// @ts-check
// Shared by the end-to-end test and the page bench: Debian's Chromium driven by playwright-core
// (never `npx playwright install`: it downloads a browser), the page opened through file://.
"use strict";
const path = require("path");
const fs = require("fs");
const os = require("os");
const { chromium } = require("playwright-core");

const ROOT = path.resolve(__dirname, "..", "..");
const PAGE = path.join(ROOT, "dist", "kneeload.html");
const PAGE_URL = "file://" + PAGE;

// Flags for a closed network and root: no background traffic, no sandbox.
const ARGS = [
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--disable-dev-shm-usage",
];

async function launch() {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-chromium-"));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: ARGS,
    acceptDownloads: true,
    viewport: { width: 1200, height: 900 },
  });
  return {
    context,
    close: async () => {
      await context.close();
      fs.rmSync(userDataDir, { recursive: true, force: true });
    },
  };
}

// A new page of a launched browser on the single file, once the page says it is ready; `errors`
// collects the page's uncaught errors and console errors.
async function openPage(browser) {
  const page = await browser.context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(m.text());
  });
  await page.goto(PAGE_URL);
  await page.waitForSelector("body[data-ready=true]", { timeout: 30000 });
  return { page, errors };
}

// Of the recorded request URLs, those that were network connections: anything but the page
// itself and its blob: and data: URLs.
function networkRequests(requests) {
  return requests.filter((u) => !(u === PAGE_URL || u.startsWith("blob:") || u.startsWith("data:")));
}

module.exports = { ROOT, PAGE, PAGE_URL, launch, openPage, networkRequests };
