// @ts-check
// The session panel: many trials of one subject dropped at once (the CLI's `kneeload batch`).
// The trials are those of a dropped kneeload-session.json, or those the library finds among the
// dropped files for the trial the form (or the description file) describes: every file of the
// motion's format but the static, each with its own plates / kinetics / EMG file (wasm
// `session_trials`, input::session::from_files). "Run every trial" runs them on a pool of
// workers of the panel's own (one per core, at most 8, each a trial at a time,
// `session_trial`); a trial that fails is listed with its message and the others go on; Cancel
// stops the pool. At the end one worker sums up every trial's report (`session_summary`): the
// CLI's session_summary.csv (but for the run times) and, for walks, the pooled gait analysis
// (mean ± SD over cycles and trials), drawn here on the main thread.
"use strict";
(() => {
  const P = window.KneeLoadPanels;
  // An element of index.html by id. `any`: its kind (input, select, table, ...) is fixed by
  // index.html, which the type check does not read.
  /** @type {(id: string) => any} */
  const $ = (id) => document.getElementById(id);
  const el = P.el;

  const state = {
    trials: null, // [{name, label, description}] found for the files loaded
    found: null, // what the trials were found from: {text, name}
    pool: null,
    busy: false,
    summary: null, // {records, csv, gait}
    seq: 0,
    // The pool's size (tests may set another).
    poolSize: null,
  };

  const poolSize = (n) => P.WorkerPool.size(state.poolSize, n);

  // The session file among the loaded files, if any ({text, name}).
  function sessionFile() {
    for (const [name, f] of P.state.files) if (/\.json$/i.test(name) && f.text && P.isSessionText(f.text)) return { text: f.text, name };
    return null;
  }

  // The dropped data files with their formats, for the library's session finder.
  function givenFiles() {
    const out = [];
    for (const [name, f] of P.state.files) if (f.info && f.info.format) out.push({ name, format: f.info.format });
    return out;
  }

  // Find the session's trials for the files now loaded; the panel shows when there are two or
  // more (or a session file, or a message why its trials cannot be found).
  async function findTrials() {
    const seq = ++state.seq;
    const session = sessionFile();
    let from = session;
    if (!from) {
      try {
        from = P.currentRun().description;
      } catch (e) {
        from = null; // the form is not filled in yet
      }
    }
    if (!from) return show(null, null);
    const files = givenFiles();
    // Without a session file, a session needs two motion files or more: files of the motion's
    // format other than the static (the library then sets apart the companions, such as a
    // Visual3D kinetics file beside its motion file).
    if (!session) {
      let d = null;
      try {
        d = JSON.parse(from.text);
      } catch (e) {
        /* the run reports a broken description */
      }
      const motion = d && d.motion && files.find((f) => f.name === P.baseName(d.motion.file));
      const staticFile = d && d.static ? P.baseName(d.static.file) : null;
      const candidates = motion ? files.filter((f) => f.format === motion.format && f.name !== staticFile).length : 0;
      if (candidates < 2) return show(null, null);
    }
    try {
      const m = await P.request(KNEELOAD_COMMANDS.sessionTrials, { description: from.text, name: from.name, files });
      if (seq !== state.seq) return;
      show(m.trials.length >= 2 || session ? m.trials : null, null, from);
    } catch (e) {
      if (seq !== state.seq) return;
      show(null, e, from);
    }
  }

  function show(trials, error, from) {
    state.trials = trials;
    state.found = from || null;
    const visible = Boolean(trials) || Boolean(error);
    $("session").classList.toggle("hidden", !visible && !state.summary);
    P.updateNav();
    $("session-run").disabled = !trials || state.busy;
    if (error) {
      $("session-found").textContent = "These files look like a session of several trials, but its trials cannot be listed:";
      $("session-list").replaceChildren();
      P.showError(error, "The session", $("session-found"));
      return;
    }
    if (!trials) {
      $("session-found").textContent = "";
      $("session-list").replaceChildren();
      return;
    }
    const source = sessionFile()
      ? "the session file " + from.name
      : "the files loaded, each trial described as " + (P.state.descName ? P.state.descName : "the form") + " describes its motion file";
    $("session-found").textContent = trials.length + " trials, from " + source + ":";
    $("session-list").replaceChildren(
      ...trials.map((t) => {
        let d = {};
        try {
          d = JSON.parse(t.description);
        } catch (e) {
          /* the run reports it */
        }
        const files = ["motion", "force_plates", "kinetics", "emg"]
          .filter((k) => d[k] && d[k].file)
          .map((k) => k.replace("_", " ") + ": " + d[k].file);
        return el("li", { "data-trial": t.name }, el("strong", {}, t.name), " (" + files.join(", ") + ")");
      }),
    );
    $("session-run").textContent = "Run every trial (" + trials.length + ")";
  }

  function setBusy(busy) {
    state.busy = busy;
    $("session-run").disabled = busy || !state.trials;
    $("session-cancel").classList.toggle("hidden", !busy);
    $("session-progress-panel").classList.toggle("hidden", !busy);
  }

  function progress(done, total, text) {
    $("session-progress").max = total;
    $("session-progress").value = done;
    $("session-progress-text").textContent = done + " / " + total + " trials" + (text ? ": " + text : "");
  }

  function mark(name, text, failed) {
    const li = [...$("session-list").children].find((/** @type {HTMLElement} */ x) => x.dataset.trial === name);
    if (!li) return;
    let out = li.querySelector(".outcome");
    if (!out) li.append((out = el("span", { class: "outcome" })));
    out.textContent = " — " + text;
    li.classList.toggle("failed", Boolean(failed));
  }

  // Runs every trial; resolves to {ms, workers, trials, failed} (null when cancelled or when the
  // session could not start: the message is shown in the page).
  async function runSession() {
    if (state.busy) return null;
    await findTrials();
    const trials = state.trials;
    if (!trials) return null;
    P.clearMessages();
    const t0 = performance.now();
    const n = poolSize(trials.length);
    const pool = new P.WorkerPool("the session");
    state.pool = pool;
    setBusy(true);
    progress(0, trials.length, "starting " + n + " workers…");
    const options = P.currentRun().options;
    const entries = new Array(trials.length);
    let next = 0;
    let done = 0;
    let failed = 0;
    try {
      const wasm = P.wasmBytes();
      const start = async (w) => (await pool.call(w, KNEELOAD_COMMANDS.init, { wasm }), w);
      const workers = await Promise.all(Array.from({ length: n }, () => start(pool.add())));
      const feed = async (w) => {
        while (next < trials.length) {
          const i = next++;
          const t = trials[i];
          try {
            const m = await pool.call(w, KNEELOAD_COMMANDS.sessionTrial, {
              trial: t.name,
              description: t.description,
              label: t.label,
              files: P.filesFor(t.description),
              options,
            });
            entries[i] = { name: t.name, report: m.report };
            const cycles = (side) => m.report.gait.gait.cycles.filter((c) => c.complete && c.side === side).length;
            mark(
              t.name,
              m.report.task + ", " + m.report.frames + " frames" +
                (m.report.gait ? ", complete gait cycles: " + cycles("left") + " left, " + cycles("right") + " right" : "")
            );
          } catch (e) {
            if (pool.stopped) throw pool.stopped;
            entries[i] = { name: t.name, error: e && e.message ? e.message : String(e) };
            failed++;
            mark(t.name, "failed: " + entries[i].error, true);
            // A worker that panicked is replaced; the session goes on.
            if (w.dead) w = await start(pool.replace(w));
          }
          done++;
          progress(done, trials.length, t.name + (entries[i].error ? " failed" : " done"));
        }
      };
      await Promise.all(workers.map(feed));
      const m = await pool.call(workers.find((w) => !w.dead) || (await start(pool.add())), KNEELOAD_COMMANDS.sessionSummary, { entries });
      const ms = performance.now() - t0;
      pool.terminate({ kind: "cancelled", message: "the session is over" });
      state.summary = m.summary;
      await P.mainReady();
      showSummary(m.summary);
      if (failed)
        P.showError(
          {
            kind: "input",
            message: failed + " of " + trials.length + " trials failed (listed above, with why); the summary is over the others.",
          },
          "The session",
          $("session-results")
        );
      return { ms, workers: n, trials: trials.length, failed };
    } catch (e) {
      pool.terminate(e);
      P.showError(e, e && e.kind === "cancelled" ? null : "The session", $("session-run"));
      return null;
    } finally {
      if (state.pool === pool) state.pool = null;
      setBusy(false);
    }
  }

  function cancelSession() {
    if (!state.pool) return;
    const message = state.summary
      ? "Session cancelled. The summary shown below is the previous session's; you can run it again."
      : "Session cancelled: no summary. You can run it again.";
    state.pool.terminate({ kind: "cancelled", message });
  }

  // The summary's columns shown (every column is in the CSV): by the library's header names.
  const SHOWN = [
    ["trial", "trial"],
    ["status", "status"],
    ["task", "task"],
    ["frames", "frames"],
    ["exact", "solved exactly"],
    ["reserve", "reserve moments"],
    ["unsolved", "unsolved"],
    ["left_knee_total_bw", "left knee total peak (×BW)"],
    ["right_knee_total_bw", "right knee total peak (×BW)"],
    ["left_gait_cycles", "left cycles"],
    ["right_gait_cycles", "right cycles"],
    ["left_stance_pct", "left stance (%)"],
    ["right_stance_pct", "right stance (%)"],
    ["left_knee_first_stance_peak_bw", "left knee 1st stance peak (×BW)"],
    ["left_knee_second_stance_peak_bw", "left knee 2nd stance peak (×BW)"],
    ["right_knee_first_stance_peak_bw", "right knee 1st stance peak (×BW)"],
    ["right_knee_second_stance_peak_bw", "right knee 2nd stance peak (×BW)"],
    ["error", "error"],
  ];

  function showSummary(s) {
    $("session").classList.remove("hidden");
    $("session-results").classList.remove("hidden");
    const header = s.records[0];
    const columns = SHOWN.map(([key, label]) => [label, header.indexOf(key)]).filter(([, i]) => i >= 0);
    P.fillTable($("session-table"), s.records, columns);
    for (const r of $("session-table").tBodies[0].rows)
      if (["mean", "sd", "total"].includes(r.cells[0].textContent)) r.classList.add("stat");
    const g = s.gait;
    $("session-gait").classList.toggle("hidden", !g);
    for (const id of ["export-session-gait-table", "export-session-gait-curves", "export-session-gait-cycles"])
      $(id).classList.toggle("hidden", !g);
    if (!g) return;
    $("session-gait-lines").replaceChildren(...g.lines.map((l) => el("li", { textContent: l })));
    P.fillTable($("session-gait-table"), g.table, P.gaitTableColumns());
    const f = new wasm_bindgen.GaitFigures(g.figures);
    const w = P.plotWidth();
    for (const [k, h] of [[1, 640], [2, 640]]) {
      const fig = document.querySelector('figure[data-plot="session-gait-' + k + '"]');
      try {
        P.showSvg(fig, f.mean_sd_svg(k, w, h), "kneeload-session-gait-" + k);
      } catch (e) {
        P.showError(e, "Drawing " + fig.querySelector("figcaption").textContent, fig);
      }
    }
    f.free();
  }

  $("session-run").addEventListener("click", () => runSession());
  $("session-cancel").addEventListener("click", cancelSession);
  $("export-session-summary").addEventListener(
    "click",
    () => state.summary && P.download("session_summary.csv", state.summary.csv, "text/csv")
  );
  $("export-session-gait-table").addEventListener(
    "click",
    () => state.summary && state.summary.gait && P.download("session_gait_table.csv", state.summary.gait.table_csv, "text/csv")
  );
  $("export-session-gait-curves").addEventListener(
    "click",
    () => state.summary && state.summary.gait && P.download("session_gait_curves.csv", state.summary.gait.curves_csv, "text/csv")
  );
  $("export-session-gait-cycles").addEventListener(
    "click",
    () => state.summary && state.summary.gait && P.download("session_gait_cycles.csv", state.summary.gait.cycles_csv, "text/csv")
  );

  P.register({ onFiles: () => findTrials() });
  // For the tests and the bench.
  window.kneeloadSession = { state, runSession, findTrials, cancelSession };
})();
