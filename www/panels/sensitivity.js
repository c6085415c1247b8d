// @ts-check
// The sensitivity panel (method.md §11; the CLI's `kneeload sensitivity grf|mas`), shown after a
// run:
// - Ground reactions ±5 %: the page's worker reruns the last run's force-plate trial with each
//   GRF component scaled (wasm `grf_sensitivity`); the change in peak (Table 3.4) and in the mean
//   profile (Table 3.5); grf_sensitivity.csv as the CLI writes it.
// - Attachment sites ±1 cm: the 420 simulations on a pool of workers of its own (started from
//   KneeLoadPanels.workerUrl() with the page's wasm bytes, the page worker's protocol): every
//   pool worker prepares the trial once ("mas-prepare"), the plan's task indices are dealt in
//   chunks to whichever worker is free ("mas-run"), the first worker also gives the baseline and,
//   with every outcome in plan order, the summary ("mas-summary": the CLI's
//   mas_sensitivity.csv, byte for byte). The pool is terminated after the study, on an error and
//   on Cancel. Fig. 4.1-4.4 are drawn here, on the main thread (wasm `mas_bars_svg`).
"use strict";
(() => {
  const P = window.KneeLoadPanels;
  // An element of index.html by id. `any`: its kind (input, select, table, ...) is fixed by
  // index.html, which the type check does not read.
  /** @type {(id: string) => any} */
  const $ = (id) => document.getElementById(id);
  const el = P.el;
  const L = () => window.KneeLoadLabels; // www/panels/common.js
  const COMPONENTS = ["knee_jcf_dp", "knee_jcf_ap", "knee_jcf_ml", "knee_jcf_total"];
  const FIGURES = {
    knee_jcf_dp: "Fig. 4.1: peak knee contact force, DP (compression)",
    knee_jcf_ap: "Fig. 4.2: peak knee contact force, AP",
    knee_jcf_ml: "Fig. 4.3: peak knee contact force, ML",
    knee_jcf_total: "Fig. 4.4: peak knee contact force magnitude",
  };

  const state = {
    run: null, // the last run's inputs {description: {text, name}, files, options}
    pool: null,
    masBusy: false,
    grfBusy: false,
    mas: null, // {records, csv, rows}
    grf: null,
    progress: { done: 0, total: 0 },
    // The pool's size (P.WorkerPool.size: one worker per core, at most 8); the tests may set
    // another.
    poolSize: null,
  };

  function poolSize() {
    return P.WorkerPool.size(state.poolSize);
  }

  // ---------- the attachment-site study ----------

  function setMasBusy(busy) {
    state.masBusy = busy;
    $("mas-progress-panel").classList.toggle("hidden", !busy);
    $("mas-run").disabled = busy;
    if (busy) {
      $("mas-progress").value = 0;
      $("mas-progress").max = 1;
      $("mas-progress-text").textContent = "starting " + poolSize() + " workers…";
    }
  }

  function showProgress(done, total) {
    state.progress = { done, total };
    $("mas-progress").max = total;
    $("mas-progress").value = done;
    $("mas-progress-text").textContent = done + " / " + total + " simulations";
  }

  // Runs the study; resolves to its timings {ms, prepare_ms, workers, tasks} (null when
  // cancelled or failed: the error is shown in the page).
  async function runMas(opts) {
    opts = opts || {};
    if (state.masBusy || !state.run) return null;
    P.clearMessages();
    const run = state.run;
    const t0 = performance.now();
    const pool = new P.WorkerPool("the attachment-site study");
    state.pool = pool;
    setMasBusy(true);
    // The previous study's results stay shown until this one is done (Cancel says so).
    try {
      const wasm = P.wasmBytes();
      const n = poolSize();
      const workers = [];
      for (let k = 0; k < n; k++) workers.push(pool.add());
      await Promise.all(workers.map((w) => pool.call(w, KNEELOAD_COMMANDS.init, { wasm })));
      if (opts.panicTest) await pool.call(workers[workers.length - 1], KNEELOAD_COMMANDS.panicTest);
      $("mas-progress-text").textContent = "preparing the trial in " + n + " workers…";
      const prep = {
        description: run.description.text,
        name: run.description.name,
        files: run.files,
        options: run.options,
        trials: opts.trials,
        deltaMm: opts.deltaMm,
      };
      const plans = await Promise.all(workers.map((w) => pool.call(w, KNEELOAD_COMMANDS.masPrepare, prep)));
      const tPrepared = performance.now();
      const total = plans[0].plan.tasks;
      const outcomes = new Array(total);
      // Chunks small enough to balance the workers, large enough to keep messages few.
      const chunk = Math.max(1, Math.min(12, Math.ceil(total / (n * 8))));
      let next = 0;
      let finished = 0;
      const partial = new Array(n).fill(0);
      const report = () => showProgress(finished + partial.reduce((a, b) => a + b, 0), total);
      report();
      const feed = async (k) => {
        while (next < total) {
          const indices = [];
          for (let i = next; i < Math.min(total, next + chunk); i++) indices.push(i);
          next += indices.length;
          const m = await pool.call(workers[k], KNEELOAD_COMMANDS.masRun, { indices }, (done) => {
            partial[k] = done;
            report();
          });
          m.outcomes.forEach((o, j) => (outcomes[indices[j]] = o));
          partial[k] = 0;
          finished += indices.length;
          report();
        }
      };
      // The first worker gives the baseline (10 simulations) before its share of the plan.
      let baseline = null;
      await Promise.all(
        workers.map((w, k) =>
          (k === 0 ? pool.call(w, KNEELOAD_COMMANDS.masBaseline).then((m) => ((baseline = m.baseline), feed(0))) : feed(k))
        )
      );
      const m = await pool.call(workers[0], KNEELOAD_COMMANDS.masSummary, { outcomes, baseline });
      const ms = performance.now() - t0;
      pool.terminate({ kind: "cancelled", message: "the study is over" });
      state.mas = m.summary;
      await P.mainReady();
      showMas(m.summary);
      return { ms, prepare_ms: tPrepared - t0, workers: n, tasks: total, chunk };
    } catch (e) {
      pool.terminate(e);
      if (e && e.kind === "cancelled") P.showError(e, null, $("mas-run"));
      else P.showError(e, "The attachment-site study" + (state.mas ? " (the results shown are the previous study's)" : ""), $("mas-run"));
      return null;
    } finally {
      if (state.pool === pool) state.pool = null;
      setMasBusy(false);
    }
  }

  function cancelMas() {
    if (!state.pool) return;
    // What the message says is what the page shows: the previous study's results, or none.
    const shown = state.mas && !$("mas-results").classList.contains("hidden");
    const message = shown
      ? "Attachment-site study cancelled. The results shown below are those of the previous study; you can start the study again."
      : "Attachment-site study cancelled: it has no results to show. The run's results are unchanged; you can start the study again.";
    state.pool.terminate({ kind: "cancelled", message });
  }

  const isSignificant = (row) => Number.isFinite(row.p) && row.p < 0.05;

  function showMas(summary) {
    $("mas-results").classList.remove("hidden");
    const box = $("mas-figures");
    box.replaceChildren();
    const w = P.plotWidth();
    for (const c of COMPONENTS) {
      let svg;
      try {
        svg = wasm_bindgen.mas_bars_svg(summary.rows, c + " peak", w, 760);
      } catch (e) {
        P.showError(e, "Drawing " + FIGURES[c], box);
        continue;
      }
      const fig = el("figure", { class: "plot", "data-plot": "mas_" + c }, el("figcaption", {}, FIGURES[c]), el("div", { class: "svg" }));
      box.append(fig);
      P.showSvg(fig, svg, "mas_" + c);
    }
    renderMasTable();
    const sig = summary.rows.filter(isSignificant).length;
    $("mas-note").textContent =
      summary.rows.length + " deviation × outcome rows; " + sig + " with p < 0.05 (Kruskal–Wallis against the baseline), highlighted.";
  }

  function renderMasTable() {
    const s = state.mas;
    if (!s) return;
    const filter = $("mas-filter").value;
    const keep = (row) => {
      if (filter === "significant") return isSignificant(row);
      if (filter === "jcf") return row.outcome.startsWith("knee_jcf_");
      if (filter === "force") return row.outcome.endsWith(" peak force");
      if (filter === "arm") return row.outcome.endsWith(" knee moment arm");
      return true;
    };
    const body = el("tbody");
    s.rows.forEach((row, i) => {
      if (!keep(row)) return;
      const r = s.records[i + 1]; // the CLI's strings: deviation, side, outcome, unit, baseline, deviated, change, change_sd, change_pct, p
      const tr = el(
        "tr",
        isSignificant(row) ? { class: "significant" } : {},
        el("td", {}, r[0]),
        el("td", {}, r[1]),
        el("td", {}, L().outcome(r[2], r[3])),
        el("td", {}, r[6] + (r[6] ? " ± " + r[7] : "")),
        el("td", {}, r[8]),
        el("td", {}, r[9])
      );
      body.append(tr);
    });
    const head = el(
      "thead",
      {},
      el(
        "tr",
        {},
        ...["attachment moved", "side", "outcome", "change, mean ± SD", "change (%)", "p (Kruskal–Wallis)"].map((h) =>
          el("th", { scope: "col" }, h)
        )
      )
    );
    // The caption names the rows shown (the filter does not print).
    const rows = $("mas-filter").selectedOptions[0].textContent;
    const table = el(
      "table",
      { id: "mas-table-rows" },
      el("caption", {}, "Attachment-site sensitivity (Tables 4.1-4.3): change from the baseline over the repetitions; rows: " + rows),
      head,
      body
    );
    $("mas-table").replaceChildren(table);
  }

  // ---------- ground reactions ----------

  async function runGrf() {
    if (state.grfBusy || !state.run) return null;
    P.clearMessages();
    state.grfBusy = true;
    $("grf-run").disabled = true;
    $("grf-status").textContent = "rerunning the trial with each ground-reaction component ±5 %…";
    const t0 = performance.now();
    try {
      const m = await P.request(KNEELOAD_COMMANDS.grf, { fraction: 0.05 });
      state.grf = m.grf;
      showGrf(m.grf);
      return { ms: performance.now() - t0 };
    } catch (e) {
      P.showError(e, "The ground-reaction sensitivity was not run", $("grf-run"));
      return null;
    } finally {
      state.grfBusy = false;
      $("grf-run").disabled = false;
      $("grf-status").textContent = "";
    }
  }

  function showGrf(g) {
    const rows = g.records.slice(1);
    const peak = rows.filter((r) => r[2].endsWith(" peak"));
    const profile = rows.filter((r) => r[2].endsWith(" mean profile"));
    const table = (caption, cols, list, id) =>
      el(
        "table",
        { id },
        el("caption", {}, caption),
        el("thead", {}, el("tr", {}, ...cols.map(([h]) => el("th", { scope: "col" }, h)))),
        el(
          "tbody",
          {},
          ...list.map((r) =>
            el(
              "tr",
              r[9] !== "" && Number(r[9]) < 0.05 ? { class: "significant" } : {},
              ...cols.map(([, k]) => el("td", {}, typeof k === "function" ? k(r) : r[k]))
            )
          )
        ),
      );
    // The CSV's columns: deviation, side, outcome, unit, baseline, deviated, change, change_sd,
    // change_pct, p; the tables' caption gives the unit, the component its sign convention.
    const component = (r) => L().quantity(r[2].replace(/ (peak|mean profile)$/, ""));
    $("grf-tables").replaceChildren(
      table(
        "Table 3.4: change in the peak knee contact force (×BW; paired t test over the repetitions)",
        [
          ["ground reaction changed", 0],
          ["side", 1],
          ["knee contact force", component],
          ["baseline peak", 4],
          ["changed peak", 5],
          ["change", 6],
          ["SD of the change", 7],
          ["change (%)", 8],
          ["p (paired t)", 9],
        ],
        peak,
        "grf-peaks",
      ),
      table(
        "Table 3.5: change in the mean profile (×BW; mean absolute difference over the cycle, % of the baseline peak)",
        [
          ["ground reaction changed", 0],
          ["side", 1],
          ["knee contact force", component],
          ["baseline peak", 4],
          ["mean absolute change", 6],
          ["change (%)", 8],
        ],
        profile,
        "grf-profiles",
      ),
    );
    $("grf-results").classList.remove("hidden");
  }

  // ---------- wiring ----------

  P.register({
    onResults(result, run) {
      state.run = run;
      state.mas = null;
      state.grf = null;
      $("mas-results").classList.add("hidden");
      $("grf-results").classList.add("hidden");
      $("sensitivity").classList.remove("hidden");
    },
  });

  $("mas-run").addEventListener("click", () => runMas());
  $("mas-cancel").addEventListener("click", cancelMas);
  $("grf-run").addEventListener("click", () => runGrf());
  $("mas-filter").addEventListener("change", renderMasTable);
  $("mas-export").addEventListener("click", () => state.mas && P.download("mas_sensitivity.csv", state.mas.csv, "text/csv"));
  $("grf-export").addEventListener("click", () => state.grf && P.download("grf_sensitivity.csv", state.grf.csv, "text/csv"));

  // For the tests and the bench.
  window.KneeLoadSensitivity = { runMas, cancelMas, runGrf, state };
})();
