// @ts-check
// The page's analyses panel (appended to app.js by build-page.js): the study's analyses of the
// last run (Table 3.2, repetitions.csv, Fig. 3.1-3.3, the sEMG agreement and Fig. 3.5; for a
// walk, the gait analyses: events, cycles, the gait table and the cycle figures), the
// surgical what-if, and the model choices of the next run (a database file, the optimisation
// criterion, the muscle strength set, the patellar mechanism, the knee's kinematics) with the model's knee moment-arm
// curves (`kneeload curves`: a neutral subject's until a run, then the run's child's). A thin
// UI: the worker computes everything (wasm `analyses`, `whatif_choices`, `run_whatif`, on its
// last run; `curves`), the page's own wasm instance draws the figures; the CSVs are the CLI's
// very texts.
"use strict";
(() => {
  const K = window.KneeLoadPanels;
  const { el, request, showError, download } = K;
  // An element of index.html by id. `any`: its kind (input, select, table, ...) is fixed by
  // index.html, which the type check does not read.
  /** @type {(id: string) => any} */
  const $ = (id) => document.getElementById(id);
  // Plain labels (www/panels/common.js, loaded after this file: looked up when used).
  const L = {
    quantity: (name, u) => window.KneeLoadLabels.quantity(name, u),
    peak: (key) => window.KneeLoadLabels.peak(key),
  };
  // Readable names of the optimisation criteria (the library's snake-case names are the values).
  const COST_LABELS = {
    sum_forces: "sum of forces, Σ F",
    squared_forces: "sum of squared forces, Σ F²",
    sum_stresses: "sum of stresses, Σ F/A",
    squared_stresses: "sum of squared stresses, Σ (F/A)² (the study's)",
    cubed_stresses: "sum of cubed stresses, Σ (F/A)³",
  };

  // The Model panel's selects: element id, and the setting it overrides once changed here
  // (untouched, the description's setting or the library's default stands).
  const MODEL_SELECTS = [
    ["cost-function", "cost_function"],
    ["muscle-strength", "muscle_strength"],
    ["patella", "patella"],
    ["patellar-force-ratio", "patellar_force_ratio"],
    ["knee", "knee"],
  ];

  const st = {
    database: null, // {text, name, info} of a loaded database file, null: the built-in one
    touched: new Set(), // the settings of MODEL_SELECTS changed here
    analyses: null,
    figures: null, // wasm AnalysisFigures or, for a walk, GaitFigures
    whatif: null,
    choices: null,
    seq: 0,
    curvesSeq: 0,
    curvesRun: null, // the run whose child the curves show; null: the neutral subject
    curvesUrl: null, // the CSV link's Blob URL
  };

  // The page's own wasm instance (app.js starts it once it has the wasm bytes).
  async function mainReady() {
    while (!K.mainReady()) await new Promise((r) => setTimeout(r, 20));
    await K.mainReady();
  }

  // ---------- model: database and criterion ----------

  function dbLabel(info) {
    return info.name + " " + info.version + " (" + info.muscles_per_leg + " muscles per leg)";
  }

  // A control of the folded model settings, opened so that a message placed next to it is seen.
  function modelControl(id) {
    $("model-details").open = true;
    return $(id);
  }

  async function loadDatabase(file) {
    K.clearMessages();
    const text = await file.text();
    await mainReady();
    let info;
    try {
      info = wasm_bindgen.inspect_database(text, file.name);
    } catch (e) {
      showError(e, "The database file " + file.name + " cannot be used; the database in use is unchanged", modelControl("db-file"));
      return;
    }
    st.database = { text, name: file.name, info };
    fillStrengthSets(info);
    $("database").textContent = dbLabel(info);
    $("db-status").textContent = "In use from the next run: " + file.name + ".";
    $("db-builtin").disabled = false;
    modelChanged();
    databaseChanged();
  }

  async function useBuiltin() {
    await mainReady();
    st.database = null;
    const info = wasm_bindgen.database_info();
    fillStrengthSets(info);
    $("database").textContent = dbLabel(info);
    $("db-status").textContent = "In use from the next run: the built-in database.";
    $("db-builtin").disabled = true;
    modelChanged();
    databaseChanged();
  }

  // The settings in force, in one line of the folded panel's summary.
  function modelChanged() {
    const db = $("database").textContent;
    const cost = $("cost-function").selectedOptions[0];
    const strength = $("muscle-strength").selectedOptions[0];
    const known = db && db !== "loading…";
    const parts = [
      "database: " + (known ? db : "") +
        (st.database ? (known ? ", " : "") + "from " + st.database.name : known ? ", built in" : "built in"),
    ];
    if (cost) parts.push("criterion: " + cost.textContent);
    if (strength) parts.push("muscle strength: " + strength.textContent);
    const tendon = $("patella").value === "tendon";
    parts.push("patella: " + $("patella").value + (tendon ? " (ligament ratio " + $("patellar-force-ratio").value + ")" : ""));
    parts.push("knee: " + $("knee").value);
    // The ratio is the ligament's: it means nothing with the cylinder.
    $("patellar-force-ratio").disabled = !tendon;
    $("model-in-force").textContent = "In force: " + parts.join("; ") + ".";
  }

  async function fillCostFunctions() {
    await mainReady();
    const sel = $("cost-function");
    const list = wasm_bindgen.cost_functions();
    sel.replaceChildren(
      ...list.map((c) => el("option", { value: c.name, textContent: (COST_LABELS[c.name] || c.name) + (c.default ? " (default)" : "") }))
    );
    const d = list.find((c) => c.default);
    if (d) sel.value = d.name;
    modelChanged();
  }

  // The strength sets of the database in use. A chosen set the new database lacks is not
  // silently replaced: the selector says so and the next run names the sets it has.
  function fillStrengthSets(info) {
    const sel = $("muscle-strength");
    const chosen = st.touched.has("muscle_strength") ? sel.value : null;
    const sets = info.strength_sets || [];
    sel.replaceChildren(
      ...sets.map((s) => el("option", { value: s.name, title: s.description, textContent: s.name + (s.default ? " (default)" : "") }))
    );
    const keep = chosen && sets.some((s) => s.name === chosen);
    const d = sets.find((s) => s.default);
    if (keep) sel.value = chosen;
    else if (d) sel.value = d.name;
    $("strength-status").textContent =
      chosen && !keep
        ? "This database has no strength set \u201c" + chosen + "\u201d; the description's settings.muscle_strength applies " +
          "unless you choose one of its sets."
        : "The description's settings.muscle_strength unless changed here.";
    if (chosen && !keep) st.touched.delete("muscle_strength");
    modelChanged();
  }

  async function fillBuiltinStrengthSets() {
    await mainReady();
    fillStrengthSets(wasm_bindgen.database_info());
  }

  // ---------- model: the knee moment-arm curves ----------

  // The curves of the last run's child (`run`: its inputs), or of a neutral subject (the
  // database in use scaled onto its own landmarks) before any run: the figure, a caption
  // naming the subject and the mechanisms, and the CSV (the CLI's knee_moment_arms.csv) as a
  // Blob link, which works offline from file://.
  async function showCurves(run) {
    const seq = ++st.curvesSeq;
    st.curvesRun = run;
    await mainReady(); // the worker exists once the page's own instance is starting
    const options = {};
    if (!run) runOptions(options);
    const payload = run
      ? { description: run.description.text, name: run.description.name, files: run.files, options: run.options }
      : { description: null, name: "", files: null, options };
    const caption = $("curves-caption");
    let c;
    try {
      c = (await request(KNEELOAD_COMMANDS.curves, payload)).curves;
    } catch (e) {
      if (seq !== st.curvesSeq || (e && e.kind === "cancelled")) return;
      caption.textContent =
        "The knee moment-arm curves could not be computed: " + (e && (e.detail || e.message) ? e.detail || e.message : e);
      document.querySelector('figure[data-plot="knee-curves"]').classList.add("hidden");
      $("curves-csv").classList.add("hidden");
      return;
    }
    if (seq !== st.curvesSeq) return; // newer curves came
    const sides = [...new Set(c.curves.map((k) => k.side))];
    const drawn = sides.includes("right") ? "right" : sides[0];
    const mechanisms = [...new Set(c.curves.map((k) => k.mechanism))];
    const subject = run
      ? "the last run's child (the static trial of " + run.description.name + "), " + drawn + " leg" +
        (sides.length > 1 ? " (both legs in the CSV)" : "")
      : "a neutral subject: the database in use scaled onto its own landmarks, right leg";
    const named = mechanisms.map((m) =>
      (m === "cylinder" ? "the cylinder (grey, dashed)" : m === "tendon" ? "the patellar tendon (black; panel (a) in colour)" : m)
    );
    caption.textContent = "Of " + subject + ". Mechanisms: " + named.join(" and ") + ".";
    draw("knee-curves", () => wasm_bindgen.knee_curves_svg(c.curves, K.plotWidth(), 900));
    if (st.curvesUrl) URL.revokeObjectURL(st.curvesUrl);
    st.curvesUrl = URL.createObjectURL(new Blob([c.csv], { type: "text/csv" }));
    const link = $("curves-csv");
    link.href = st.curvesUrl;
    link.classList.remove("hidden");
  }

  // A database change shows its neutral curves until the next run.
  function databaseChanged() {
    if (!st.curvesRun) showCurves(null);
  }

  function runOptions(o) {
    if (st.database) {
      o.database = st.database.text;
      o.database_name = st.database.name;
    }
    // Untouched, the description's setting (or the library's default) stands.
    for (const [id, key] of MODEL_SELECTS) if (st.touched.has(key) && $(id).value) o[key] = $(id).value;
  }

  // ---------- figures ----------

  function showFigure(which, svg) {
    const fig = document.querySelector('figure[data-plot="' + which + '"]');
    fig.classList.remove("hidden");
    K.showSvg(fig, svg, "kneeload-" + which);
  }

  function draw(which, make) {
    const fig = document.querySelector('figure[data-plot="' + which + '"]');
    try {
      showFigure(which, make());
    } catch (e) {
      fig.classList.remove("hidden");
      showError(e, "Drawing " + fig.querySelector("figcaption").textContent, fig);
    }
  }

  // Text records (header first) as a table, in plain words: `columns` lists, per shown column,
  // its heading and how its cell is made from the record (an index: the library's string as it
  // is; a function: a label). The CSV exports keep the library's names.
  function fillTable(table, records, columns) {
    const rows = records.slice(1);
    table.tHead.replaceChildren(el("tr", {}, ...columns.map(([h]) => el("th", { scope: "col" }, h))));
    table.tBodies[0].replaceChildren(
      ...rows.map((r) => el("tr", {}, ...columns.map(([, c]) => el("td", {}, typeof c === "function" ? c(r) : r[c]))))
    );
    table.classList.remove("hidden");
  }

  // For the session panel: the same tables.
  K.fillTable = fillTable;
  // The gait table: Table 3.2's columns with cycles for repetitions and no left-right t-test.
  K.gaitTableColumns = () => TABLE_COLUMNS.slice(0, 7).concat([["cycles", 8]]);

  // Table 3.2's columns: quantity, unit, side, mean_peak, sd_peak, cv_peak_pct, min_sd, max_sd,
  // n, limbs_t, limbs_df, limbs_p (the unit goes into the quantity's label).
  const TABLE_COLUMNS = [
    ["quantity", (r) => L.quantity(r[0], r[1])],
    ["side", 2],
    ["mean peak", 3],
    ["SD of the peak", 4],
    ["CV of the peak (%)", 5],
    ["smallest SD over the cycle", 6],
    ["largest SD over the cycle", 7],
    ["repetitions", 8],
    ["t, left vs right (paired t)", 9],
    ["degrees of freedom", 10],
    ["p, left vs right (paired t)", 11],
  ];
  // emg_agreement.csv: side, muscle, channel, repetition, r, see_pct, p, note.
  const EMG_COLUMNS = [
    ["side", 0],
    ["muscle", 1],
    ["sEMG channel", 2],
    ["repetition", 3],
    ["R", 4],
    ["%SEE", 5],
    ["p of R", 6],
    ["note", 7],
  ];
  // The what-if's peaks: side, outcome, baseline, whatif, change.
  const WHATIF_COLUMNS = [
    ["side", 0],
    ["peak", (r) => L.peak(r[1])],
    ["baseline", 2],
    ["what-if", 3],
    ["change (what-if − baseline)", 4],
  ];

  // ---------- analyses ----------

  async function showAnalyses(seq) {
    const m = await request(KNEELOAD_COMMANDS.analyses);
    if (seq !== st.seq) return; // a newer run came
    const a = m.analyses;
    st.analyses = a;
    await mainReady();
    if (st.figures) st.figures.free();
    st.figures = null;
    $("analyses").classList.remove("hidden");
    if (a.task === "gait") return showGait(a);
    $("gait-results").classList.add("hidden");
    st.figures = new wasm_bindgen.AnalysisFigures(a.figures);
    $("an-results").classList.remove("hidden");
    $("an-reps").textContent = a.repetitions + " repetitions found (" + a.complete + " complete, used for the curves and Table 3.2).";
    fillTable($("table-3-2"), a.table, TABLE_COLUMNS);
    $("export-table-3-2").disabled = false;
    $("export-repetitions").disabled = false;
    $("emg-results").classList.toggle("hidden", !a.emg);
    if (a.emg) fillTable($("emg-table"), a.emg.records, EMG_COLUMNS);
    const w = K.plotWidth();
    const f = st.figures;
    draw("fig-3-1", () => f.mean_sd_svg(1, w, 640));
    draw("fig-3-2", () => f.mean_sd_svg(2, w, 640));
    if (f.has_loops()) draw("fig-3-3", () => f.jcf_angle_svg(w, 1000));
    else document.querySelector('figure[data-plot="fig-3-3"]').classList.add("hidden");
    if (f.emg_channels() > 0) draw("fig-3-5", () => f.emg_svg(w, f.emg_height()));
    else document.querySelector('figure[data-plot="fig-3-5"]').classList.add("hidden");
  }

  // gait_cycles.csv: trial, side, start, end, foot off, duration, stance %, complete, the knee's first
  // and second stance peak and where, note.
  const CYCLE_COLUMNS = [
    ["trial", 0],
    ["side", 1],
    ["foot strike (frame)", 2],
    ["next strike (frame)", 3],
    ["foot off (frame)", 4],
    ["duration (s)", 5],
    ["stance (% of the cycle)", 6],
    ["used", (r) => (r[7] === "true" ? "yes" : "no")],
    ["knee 1st stance peak (×BW)", 8],
    ["at (% of the cycle)", 9],
    ["knee 2nd stance peak (×BW)", 10],
    ["at (% of the cycle)", 11],
    ["note", 12],
  ];

  // A walk's analyses: the gait cycles instead of the squat's repetitions.
  function showGait(a) {
    $("an-results").classList.add("hidden");
    $("emg-results").classList.add("hidden");
    $("gait-results").classList.remove("hidden");
    $("gait-lines").replaceChildren(...a.lines.map((l) => el("li", { textContent: l })));
    fillTable($("gait-table"), a.table, K.gaitTableColumns());
    fillTable($("gait-cycles"), a.cycles, CYCLE_COLUMNS);
    st.figures = new wasm_bindgen.GaitFigures(a.figures);
    const w = K.plotWidth();
    const f = st.figures;
    draw("gait-1", () => f.mean_sd_svg(1, w, 640));
    draw("gait-2", () => f.mean_sd_svg(2, w, 640));
    draw("gait-3", () => f.mean_sd_svg(3, w, 360));
  }

  // ---------- what-if ----------

  async function loadChoices(seq) {
    const m = await request(KNEELOAD_COMMANDS.whatifChoices);
    if (seq !== st.seq) return;
    const c = m.choices;
    st.choices = c;
    const keep = $("wi-procedure").value;
    $("wi-procedure").replaceChildren(...c.procedures.map((p) => el("option", { value: p.name, textContent: p.name })));
    if (c.procedures.some((p) => p.name === keep)) $("wi-procedure").value = keep;
    procedureChanged();
    const keepT = $("wi-target").value;
    const groups = [
      ["shared distal attachment sites", c.targets.filter((t) => t.kind === "site")],
      ["muscles (distal attachment)", c.targets.filter((t) => t.kind === "muscle")],
    ];
    $("wi-target").replaceChildren(
      ...groups.map(([label, ts]) =>
        el(
          "optgroup",
          { label },
          ...ts.map((t) =>
            el("option", {
              value: t.name,
              textContent: t.name + " (" + t.segment + (t.kind === "site" ? ": " + t.muscles.join(", ") : "") + ")",
            })
          )
        )
      ),
    );
    if (c.targets.some((t) => t.name === keepT)) $("wi-target").value = keepT;
  }

  function procedureChanged() {
    const p = st.choices && st.choices.procedures.find((x) => x.name === $("wi-procedure").value);
    $("wi-procedure-description").textContent = p ? p.description : "";
  }

  function modeChanged() {
    const custom = $("wi-mode-custom").checked;
    $("wi-procedure-box").classList.toggle("hidden", custom);
    $("wi-custom-box").classList.toggle("hidden", !custom);
  }

  function mm(id) {
    const v = $(id).value.trim();
    return v === "" ? 0 : Number(v);
  }

  function choice() {
    if ($("wi-mode-procedure").checked) return { kind: "procedure", name: $("wi-procedure").value, side: $("wi-side").value };
    const sides = ["left", "right"].filter((s) => $("wi-" + s).checked);
    return { kind: "move", target: $("wi-target").value, sides, displacement_mm: [mm("wi-anterior"), mm("wi-proximal"), mm("wi-medial")] };
  }

  async function runWhatif() {
    K.clearMessages();
    if ($("wi-run").disabled) return; // one at a time (Enter in a field while one runs)
    const c = choice();
    // A refused or failed what-if says so; the comparison shown, if any, is the previous one.
    const refuse = (detail, at) => {
      whatifFailed();
      showError({ detail }, "What-if not run", at);
    };
    if (c.kind === "move") {
      if (!c.sides.length) return refuse("choose at least one leg (left, right or both) to move the attachment on", $("wi-left"));
      const bad = ["wi-anterior", "wi-proximal", "wi-medial"].find((id) => !Number.isFinite(mm(id)));
      if (bad) return refuse("the " + $(bad).labels[0].textContent + " displacement must be a number", $(bad));
    }
    $("wi-run").disabled = true;
    $("wi-status").textContent = "Running the baseline and the what-if…";
    try {
      const m = await request(KNEELOAD_COMMANDS.whatif, { choice: c });
      const r = m.whatif;
      st.whatif = r;
      const what = whatifName(r);
      $("wi-results").classList.remove("hidden");
      $("wi-shown").textContent = "What-if: " + what + ", compared with the baseline.";
      fillTable($("whatif-peaks"), r.peaks, WHATIF_COLUMNS);
      await mainReady();
      draw("whatif", () => wasm_bindgen.whatif_svg(r.baseline, r.modified, r.sides, K.plotWidth(), 900));
      $("wi-save-db").disabled = false;
      $("wi-export").disabled = false;
      $("wi-status").textContent = "Done: " + what + ".";
    } catch (e) {
      whatifFailed();
      showError(e, "What-if failed", $("wi-run"));
    } finally {
      $("wi-run").disabled = false;
    }
  }

  function whatifName(r) {
    return JSON.parse(r.whatif).name + " (" + r.sides.join(" and ") + (r.sides.length > 1 ? " legs" : " leg") + ")";
  }

  function whatifFailed() {
    $("wi-status").textContent = st.whatif
      ? "The what-if failed; the comparison shown below is still the previous one: " + whatifName(st.whatif) + "."
      : "The what-if failed; no comparison to show.";
  }

  // ---------- wiring ----------

  function onResults(result, run) {
    const seq = ++st.seq;
    // What the run used, shown by the selector (the description may have set it).
    try {
      const params = JSON.parse(result.summary).model.parameters;
      for (const [id, key] of MODEL_SELECTS) if (params[key] && !st.touched.has(key)) $(id).value = params[key];
    } catch (e) {
      /* the summary is the library's; nothing to do */
    }
    modelChanged();
    st.whatif = null;
    $("wi-save-db").disabled = true;
    $("wi-export").disabled = true;
    $("wi-results").classList.add("hidden");
    $("whatif-peaks").classList.add("hidden");
    document.querySelector('figure[data-plot="whatif"]').classList.add("hidden");
    $("wi-status").textContent = "";
    // The analyses fail alone: the section shows the message under its heading, the what-if
    // stays usable.
    showAnalyses(seq).catch((e) => {
      if (e && e.kind === "cancelled") return;
      $("analyses").classList.remove("hidden");
      $("an-results").classList.add("hidden");
      $("emg-results").classList.add("hidden");
      $("gait-results").classList.add("hidden");
      showError(e, "The analyses of this run", $("analyses-h"));
    });
    loadChoices(seq).catch((e) => {
      if (!e || e.kind !== "cancelled") showError(e, "The what-if choices", $("wi-run"));
    });
    if (run) showCurves(run);
  }

  function wire() {
    $("db-file").addEventListener("change", (e) => {
      const input = /** @type {HTMLInputElement} */ (e.target);
      if (input.files.length) loadDatabase(input.files[0]);
      input.value = "";
    });
    $("db-builtin").addEventListener("click", useBuiltin);
    for (const [id, key] of MODEL_SELECTS) {
      $(id).addEventListener("change", () => {
        st.touched.add(key);
        modelChanged();
        // The knee's kinematics change the moment arms the curves show.
        if (key === "knee") databaseChanged();
      });
    }
    $("export-table-3-2").addEventListener("click", () => st.analyses && download("table_3_2.csv", st.analyses.table_csv, "text/csv"));
    $("export-repetitions").addEventListener("click", () => st.analyses && download("repetitions.csv", st.analyses.curves_csv, "text/csv"));
    const gaitExport = (id, name, key) =>
      $(id).addEventListener("click", () => st.analyses && st.analyses.task === "gait" && download(name, st.analyses[key], "text/csv"));
    gaitExport("export-gait-table", "gait_table.csv", "table_csv");
    gaitExport("export-gait-curves", "gait_curves.csv", "curves_csv");
    gaitExport("export-gait-cycles", "gait_cycles.csv", "cycles_csv");
    gaitExport("export-gait-events", "gait_events.csv", "events_csv");
    gaitExport("export-gait-muscles", "gait_muscles.csv", "muscles_csv");
    $("export-emg").addEventListener(
      "click",
      () => st.analyses && st.analyses.emg && download("emg_agreement.csv", st.analyses.emg.csv, "text/csv")
    );
    $("wi-mode-procedure").addEventListener("change", modeChanged);
    $("wi-mode-custom").addEventListener("change", modeChanged);
    $("wi-procedure").addEventListener("change", procedureChanged);
    $("wi-run").addEventListener("click", runWhatif);
    // Enter in a displacement field runs the what-if, as a form's submit would.
    for (const id of ["wi-anterior", "wi-proximal", "wi-medial"]) {
      $(id).addEventListener("keydown", (ev) => {
        if (ev.key === "Enter" && !ev.isComposing) {
          ev.preventDefault();
          runWhatif();
        }
      });
    }
    $("wi-save-db").addEventListener(
      "click",
      () => st.whatif && download("whatif_database.json", st.whatif.database_json, "application/json")
    );
    $("wi-export").addEventListener("click", () => st.whatif && download("whatif_comparison.csv", st.whatif.comparison_csv, "text/csv"));
    showCurves(null);
    fillCostFunctions().catch((e) => showError(e, "The optimisation criteria", modelControl("cost-function")));
    fillBuiltinStrengthSets().catch((e) => showError(e, "The muscle strength sets", modelControl("muscle-strength")));
    // The header's database name is app.js's: the summary line follows it.
    new MutationObserver(modelChanged).observe($("database"), { childList: true, characterData: true, subtree: true });
    // A failed or cleared run hides the results: the analyses of the run before go with them.
    new MutationObserver(() => {
      if ($("results").classList.contains("hidden")) $("analyses").classList.add("hidden");
    }).observe($("results"), { attributes: true, attributeFilter: ["class"] });
  }

  wire();
  K.register({ runOptions, onResults });
})();
