// @ts-check
// The page's bench (`bash build.sh bench-web`): in headless Chromium, through file://,
// - first_plot_ms: from opening dist/kneeload.html#demo (the page loads the demo child at once,
//   as a click on "Load demo child" does: generated in the worker, run, plotted) to the knee
//   plot in the page, ms since navigation start (performance.now()); median of LOADS page loads;
// - browser_us_per_frame: the library's pipeline::run in the page's worker on the demo child
//   (after a warm-up run, no parsing), median of REPEATS runs, per frame;
// - html_bytes: the size of dist/kneeload.html.
// The last line is exactly `browser_us_per_frame=<median> first_plot_ms=<median> html_bytes=<n>`.
"use strict";
const fs = require("fs");
const { PAGE, PAGE_URL, launch } = require("./browser.js");

const LOADS = Number(process.env.LOADS || 5);
const REPEATS = Number(process.env.REPEATS || 9);

function median(v) {
  const s = [...v].sort((a, b) => a - b);
  const n = s.length;
  return n % 2 ? s[(n - 1) / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

(async () => {
  const browser = await launch();
  try {
    const firsts = [];
    let frames = null;
    let usPerFrame = null;
    let detail = null;
    for (let i = 0; i < LOADS; i++) {
      const page = await browser.context.newPage();
      await page.goto(PAGE_URL + "#demo");
      await page.waitForFunction(() => window.kneeload && window.kneeload.perf.firstPlotMs !== null, null, { timeout: 60000 });
      const perf = await page.evaluate(() => window.kneeload.perf);
      firsts.push(perf.firstPlotMs);
      console.log(
        `load ${i + 1}: page ready ${perf.bootMs.toFixed(0)} ms, first plot ${perf.firstPlotMs.toFixed(0)} ms ` +
          `(demo made in ${perf.demoMs.toFixed(0)} ms; run ${perf.lastRunMs.toFixed(0)} ms as the page saw it, ` +
          `${perf.workerRunMs.toFixed(0)} ms in the worker = read ${perf.workerTimings.load.toFixed(0)} ` +
          `+ model ${perf.workerTimings.pipeline.toFixed(0)} (+ summary ${perf.workerTimings.report.toFixed(0)}); ` +
          `knee plot drawn in ${perf.firstPlotDrawMs.toFixed(0)} ms)`,
      );
      if (i === LOADS - 1) {
        const b = await page.evaluate((n) => window.kneeload.bench(n), REPEATS);
        frames = b.frames;
        const ms = median(b.ms);
        usPerFrame = (ms * 1000) / frames;
        detail =
          `pipeline in the worker: median ${ms.toFixed(1)} ms over ${b.ms.length} runs ` +
          `(min ${Math.min(...b.ms).toFixed(1)} ms) for ${frames} frames`;
      }
      await page.close();
    }
    const bytes = fs.statSync(PAGE).size;
    console.log(detail);
    console.log(
      `first plot: median ${median(firsts).toFixed(0)} ms over ${firsts.length} loads ` +
        `(${firsts.map((v) => v.toFixed(0)).join(", ")})`,
    );
    console.log(`dist/kneeload.html: ${bytes} bytes`);
    console.log(`browser_us_per_frame=${usPerFrame.toFixed(2)} first_plot_ms=${median(firsts).toFixed(0)} html_bytes=${bytes}`);
  } finally {
    await browser.close();
  }
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
