// @ts-check
// The attachment-site study's bench (`bash build.sh bench-mas`): the 420 simulations on the demo
// child,
// - natively: `kneeload sensitivity mas fixtures/demo-child` (release), its printed
//   `mas_seconds` (the study itself: plan, baseline, 420 simulations, summary; after the trial's
//   preparation), one warm-up run then the median of REPEATS runs;
// - in the page: headless Chromium through file://, the demo child loaded and run, then the
//   pooled study as the "Attachment sites" button runs it (pool of navigator.hardwareConcurrency
//   workers started, each preparing the trial, the plan dealt in chunks, the summary, until the
//   table is there), wall time; one warm-up study then the median of REPEATS.
// The last line is exactly `mas_native_seconds=<median> mas_page_seconds=<median>`.
//   node tests/e2e/bench-mas.js <path to the release kneeload binary>
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const { execFileSync } = require("child_process");
const { ROOT, PAGE_URL, launch } = require("./browser.js");

const REPEATS = Math.max(3, Number(process.env.REPEATS || 3));
const CLI = process.argv[2] || path.join(ROOT, "target", "release", "kneeload");

function median(v) {
  const s = [...v].sort((a, b) => a - b);
  const n = s.length;
  return n % 2 ? s[(n - 1) / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

function native() {
  const out = fs.mkdtempSync(path.join(os.tmpdir(), "kneeload-bench-mas-"));
  const secs = [];
  try {
    for (let i = 0; i <= REPEATS; i++) {
      const text = execFileSync(CLI, ["sensitivity", "mas", path.join(ROOT, "fixtures", "demo-child"), "--out", out, "--force"], {
        encoding: "utf8",
      });
      const m = /mas_simulations=(\d+) mas_seconds=([0-9.]+)/.exec(text);
      if (!m) throw new Error("the CLI printed no mas_seconds:\n" + text);
      if (Number(m[1]) !== 420) throw new Error("expected 420 simulations, the CLI ran " + m[1]);
      console.log(`native ${i === 0 ? "warm-up" : "run " + i}: ${m[1]} simulations in ${Number(m[2]).toFixed(3)} s`);
      if (i > 0) secs.push(Number(m[2]));
    }
  } finally {
    fs.rmSync(out, { recursive: true, force: true });
  }
  return secs;
}

async function page() {
  const browser = await launch();
  const secs = [];
  try {
    const p = await browser.context.newPage();
    await p.goto(PAGE_URL);
    await p.waitForSelector("body[data-ready=true]", { timeout: 30000 });
    await p.click("#demo");
    await p.waitForSelector('figure[data-plot="knee"] svg', { timeout: 60000 });
    await p.waitForSelector("#sensitivity:not(.hidden)");
    for (let i = 0; i <= REPEATS; i++) {
      const t = await p.evaluate(() => window.KneeLoadSensitivity.runMas());
      if (!t) throw new Error("the study failed in the page: " + (await p.textContent("#messages")));
      if (t.tasks !== 420) throw new Error("expected 420 simulations, the page ran " + t.tasks);
      console.log(
        `page ${i === 0 ? "warm-up" : "run " + i}: ${t.tasks} simulations on ${t.workers} workers (chunks of ${t.chunk}) ` +
          `in ${(t.ms / 1000).toFixed(3)} s ` +
          `(pool started and the trial prepared in ${(t.prepare_ms / 1000).toFixed(3)} s)`,
      );
      if (i > 0) secs.push(t.ms / 1000);
    }
    await p.close();
  } finally {
    await browser.close();
  }
  return secs;
}

(async () => {
  console.log(`${os.cpus().length} cores; ${REPEATS} timed runs after a warm-up`);
  const n = native();
  const w = await page();
  console.log(
    `native: median ${median(n).toFixed(3)} s (${n.map((v) => v.toFixed(3)).join(", ")}); ` +
      `page: median ${median(w).toFixed(3)} s (${w.map((v) => v.toFixed(3)).join(", ")})`,
  );
  console.log(`mas_native_seconds=${median(n).toFixed(3)} mas_page_seconds=${median(w).toFixed(3)}`);
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
