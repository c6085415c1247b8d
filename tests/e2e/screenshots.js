// @ts-check
// The README's pictures: the demo child's results at 1366×768 and 1920×1080, as the page shows
// them after a run (dist/kneeload.html through file://). Not a test: `bash build.sh screenshots`
// writes docs/img/results-<width>x<height>.png, to be committed when the page's look changes.
"use strict";
const path = require("path");
const fs = require("fs");
const { ROOT, launch, openPage } = require("./browser.js");

(async () => {
  const browser = await launch();
  try {
    const dir = path.join(ROOT, "docs", "img");
    fs.mkdirSync(dir, { recursive: true });
    for (const [width, height] of [[1366, 768], [1920, 1080]]) {
      const { page } = await openPage(browser);
      await page.setViewportSize({ width, height });
      await page.click("#demo");
      await page.waitForSelector('figure[data-plot="muscles"] svg', { timeout: 120000 });
      await page.evaluate(() => document.getElementById("results-h").scrollIntoView({ block: "start" }));
      await page.waitForTimeout(300);
      const file = path.join(dir, `results-${width}x${height}.png`);
      await page.screenshot({ path: file });
      console.log("wrote " + path.relative(ROOT, file));
      await page.close();
    }
  } finally {
    await browser.close();
  }
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
