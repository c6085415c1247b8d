// The page's analyses panel (appended to app.js by build-page.js): the study's analyses of the
// last run (Table 3.2, repetitions.csv, Fig. 3.1-3.3, the sEMG agreement and Fig. 3.5), the
// surgical what-if, and the model choices of the next run (a database file, the optimisation
// criterion). A thin UI: the worker computes everything (wasm `analyses`, `whatif_choices`,
// `run_whatif`, on its last run), the page's own wasm instance draws the figures; the CSVs are
// the CLI's very texts.
"use strict";
(() => {
  const K = window.KneeLoadPanels;
  const { el, request, showError, download } = K;
  const $ = (id) => document.getElementById(id);
  // Readable names of the optimisation criteria (the library's snake-case names are the values).
  const COST_LABELS = {
    sum_forces: "sum of forces, Σ F",
    squared_forces: "sum of squared forces, Σ F²",
    sum_stresses: "sum of stresses, Σ F/A",
    squared_stresses: "sum of squared stresses, Σ (F/A)² (the study's)",
    cubed_stresses: "sum of cubed stresses, Σ (F/A)³",
  };

  const st = {
    database: null, // {text, name, info} of a loaded database file, null: the built-in one
    costTouched: false,
    strengthTouched: false,
    analyses: null,
    figures: null, // wasm AnalysisFigures
    whatif: null,
    choices: null,
    seq: 0,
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

  async function loadDatabase(file) {
    K.clearMessages();
    const text = await file.text();
    await mainReady();
    let info;
    try {
      info = wasm_bindgen.inspect_database(text, file.name);
    } catch (e) {
      showError(e, "Loading the database " + file.name);
      return;
    }
    st.database = { text, name: file.name, info };
    fillStrengthSets(info);
    $("database").textContent = dbLabel(info);
    $("db-status").textContent = "In use from the next run: " + file.name + ".";
    $("db-builtin").disabled = false;
  }

  async function useBuiltin() {
    await mainReady();
    st.database = null;
    const info = wasm_bindgen.database_info();
    fillStrengthSets(info);
    $("database").textContent = dbLabel(info);
    $("db-status").textContent = "In use from the next run: the built-in database.";
    $("db-builtin").disabled = true;
  }

  async function fillCostFunctions() {
    await mainReady();
    const sel = $("cost-function");
    const list = wasm_bindgen.cost_functions();
    sel.replaceChildren(...list.map((c) => el("option", { value: c.name, textContent: (COST_LABELS[c.name] || c.name) + (c.default ? " (default)" : "") })));
    const d = list.find((c) => c.default);
    if (d) sel.value = d.name;
  }

  // The strength sets of the database in use. A chosen set the new database lacks is not
  // silently replaced: the selector says so and the next run names the sets it has.
  function fillStrengthSets(info) {
    const sel = $("muscle-strength");
    const chosen = st.strengthTouched ? sel.value : null;
    const sets = info.strength_sets || [];
    sel.replaceChildren(...sets.map((s) => el("option", { value: s.name, title: s.description, textContent: s.name + (s.default ? " (default)" : "") })));
    const keep = chosen && sets.some((s) => s.name === chosen);
    const d = sets.find((s) => s.default);
    if (keep) sel.value = chosen;
    else if (d) sel.value = d.name;
    $("strength-status").textContent =
      chosen && !keep
        ? "This database has no strength set \u201c" + chosen + "\u201d; the description's settings.muscle_strength applies unless you choose one of its sets."
        : "The description's settings.muscle_strength unless changed here.";
    if (chosen && !keep) st.strengthTouched = false;
  }

  async function fillBuiltinStrengthSets() {
    await mainReady();
    fillStrengthSets(wasm_bindgen.database_info());
  }

  function runOptions(o) {
    if (st.database) {
      o.database = st.database.text;
      o.database_name = st.database.name;
    }
    // Untouched, the description's setting (or the library's default) stands.
    if (st.costTouched && $("cost-function").value) o.cost_function = $("cost-function").value;
    if (st.strengthTouched && $("muscle-strength").value) o.muscle_strength = $("muscle-strength").value;
  }

  // ---------- figures ----------

  function showFigure(which, svg) {
    const fig = document.querySelector('figure[data-plot="' + which + '"]');
    fig.classList.remove("hidden");
    K.showSvg(fig, svg, "kneeload-" + which);
  }

  function draw(which, make) {
    try {
      showFigure(which, make());
    } catch (e) {
      showError(e, "Drawing " + which);
    }
  }

  // Text records (header first) as a table: the library's strings as they are.
  function fillTable(table, records) {
    const [head, ...rows] = records;
    table.tHead.replaceChildren(el("tr", {}, ...head.map((h) => el("th", { scope: "col" }, h))));
    table.tBodies[0].replaceChildren(...rows.map((r) => el("tr", {}, ...r.map((c) => el("td", {}, c)))));
    table.classList.remove("hidden");
  }

  // ---------- analyses ----------

  async function showAnalyses(seq) {
    const m = await request("analyses");
    if (seq !== st.seq) return; // a newer run came
    const a = m.analyses;
    st.analyses = a;
    await mainReady();
    if (st.figures) st.figures.free();
    st.figures = new wasm_bindgen.AnalysisFigures(a.figures);
    $("analyses").classList.remove("hidden");
    $("an-reps").textContent = a.repetitions + " repetitions found (" + a.complete + " complete, used for the curves and Table 3.2).";
    fillTable($("table-3-2"), a.table);
    $("export-table-3-2").disabled = false;
    $("export-repetitions").disabled = false;
    $("export-emg").classList.toggle("hidden", !a.emg);
    if (a.emg) fillTable($("emg-table"), a.emg.records);
    else $("emg-table").classList.add("hidden");
    const w = K.plotWidth();
    const f = st.figures;
    draw("fig-3-1", () => f.mean_sd_svg(1, w, 640));
    draw("fig-3-2", () => f.mean_sd_svg(2, w, 640));
    if (f.has_loops()) draw("fig-3-3", () => f.jcf_angle_svg(w, 1000));
    else document.querySelector('figure[data-plot="fig-3-3"]').classList.add("hidden");
    if (f.emg_channels() > 0) draw("fig-3-5", () => f.emg_svg(w, f.emg_height()));
    else document.querySelector('figure[data-plot="fig-3-5"]').classList.add("hidden");
  }

  // ---------- what-if ----------

  async function loadChoices(seq) {
    const m = await request("whatif-choices");
    if (seq !== st.seq) return;
    const c = m.choices;
    st.choices = c;
    const keep = $("wi-preset").value;
    $("wi-preset").replaceChildren(...c.presets.map((p) => el("option", { value: p.name, textContent: p.name })));
    if (c.presets.some((p) => p.name === keep)) $("wi-preset").value = keep;
    presetChanged();
    const keepT = $("wi-target").value;
    const groups = [
      ["shared distal attachment sites", c.targets.filter((t) => t.kind === "site")],
      ["muscles (distal attachment)", c.targets.filter((t) => t.kind === "muscle")],
    ];
    $("wi-target").replaceChildren(
      ...groups.map(([label, ts]) => el("optgroup", { label }, ...ts.map((t) => el("option", { value: t.name, textContent: t.name + " (" + t.segment + (t.kind === "site" ? ": " + t.muscles.join(", ") : "") + ")" })))),
    );
    if (c.targets.some((t) => t.name === keepT)) $("wi-target").value = keepT;
  }

  function presetChanged() {
    const p = st.choices && st.choices.presets.find((x) => x.name === $("wi-preset").value);
    $("wi-preset-description").textContent = p ? p.description : "";
  }

  function modeChanged() {
    const custom = $("wi-mode-custom").checked;
    $("wi-preset-box").classList.toggle("hidden", custom);
    $("wi-custom-box").classList.toggle("hidden", !custom);
  }

  function mm(id) {
    const v = $(id).value.trim();
    return v === "" ? 0 : Number(v);
  }

  function choice() {
    if ($("wi-mode-preset").checked) return { kind: "preset", name: $("wi-preset").value, side: $("wi-side").value };
    const sides = ["left", "right"].filter((s) => $("wi-" + s).checked);
    return { kind: "move", target: $("wi-target").value, sides, displacement_mm: [mm("wi-anterior"), mm("wi-proximal"), mm("wi-medial")] };
  }

  async function runWhatif() {
    K.clearMessages();
    const c = choice();
    if (c.kind === "move") {
      if (!c.sides.length) {
        showError({ detail: "choose at least one leg for the what-if" }, "What-if");
        $("wi-left").focus();
        return;
      }
      const bad = ["wi-anterior", "wi-proximal", "wi-medial"].find((id) => !Number.isFinite(mm(id)));
      if (bad) {
        showError({ detail: "the displacement must be a number of mm" }, "What-if");
        $(bad).focus();
        return;
      }
    }
    $("wi-run").disabled = true;
    $("wi-status").textContent = "running the baseline and the what-if…";
    try {
      const m = await request("whatif", { choice: c });
      const r = m.whatif;
      st.whatif = r;
      fillTable($("whatif-peaks"), r.peaks);
      await mainReady();
      draw("whatif", () => wasm_bindgen.whatif_svg(r.baseline, r.modified, r.sides, K.plotWidth(), 900));
      $("wi-save-db").disabled = false;
      $("wi-export").disabled = false;
      $("wi-status").textContent = "Done: " + JSON.parse(r.whatif).name + " (" + r.sides.join(" and ") + ").";
    } catch (e) {
      $("wi-status").textContent = "";
      showError(e, "What-if");
    } finally {
      $("wi-run").disabled = false;
    }
  }

  // ---------- wiring ----------

  function onResults(result) {
    const seq = ++st.seq;
    // What the run used, shown by the selector (the description may have set it).
    try {
      const params = JSON.parse(result.summary).model.parameters;
      if (params.cost_function && !st.costTouched) $("cost-function").value = params.cost_function;
      if (params.muscle_strength && !st.strengthTouched) $("muscle-strength").value = params.muscle_strength;
    } catch (e) {
      /* the summary is the library's; nothing to do */
    }
    st.whatif = null;
    $("wi-save-db").disabled = true;
    $("wi-export").disabled = true;
    $("whatif-peaks").classList.add("hidden");
    document.querySelector('figure[data-plot="whatif"]').classList.add("hidden");
    $("wi-status").textContent = "";
    const fail = (what) => (e) => {
      if (!e || e.kind !== "cancelled") showError(e, what);
    };
    showAnalyses(seq).catch(fail("The analyses"));
    loadChoices(seq).catch(fail("The what-if choices"));
  }

  function wire() {
    $("db-file").addEventListener("change", (e) => {
      if (e.target.files.length) loadDatabase(e.target.files[0]);
      e.target.value = "";
    });
    $("db-builtin").addEventListener("click", useBuiltin);
    $("cost-function").addEventListener("change", () => {
      st.costTouched = true;
    });
    $("muscle-strength").addEventListener("change", () => {
      st.strengthTouched = true;
    });
    $("export-table-3-2").addEventListener("click", () => st.analyses && download("table_3_2.csv", st.analyses.table_csv, "text/csv"));
    $("export-repetitions").addEventListener("click", () => st.analyses && download("repetitions.csv", st.analyses.curves_csv, "text/csv"));
    $("export-emg").addEventListener("click", () => st.analyses && st.analyses.emg && download("emg_agreement.csv", st.analyses.emg.csv, "text/csv"));
    $("wi-mode-preset").addEventListener("change", modeChanged);
    $("wi-mode-custom").addEventListener("change", modeChanged);
    $("wi-preset").addEventListener("change", presetChanged);
    $("wi-run").addEventListener("click", runWhatif);
    $("wi-save-db").addEventListener("click", () => st.whatif && download("whatif_database.json", st.whatif.database_json, "application/json"));
    $("wi-export").addEventListener("click", () => st.whatif && download("whatif_comparison.csv", st.whatif.comparison_csv, "text/csv"));
    fillCostFunctions().catch((e) => showError(e, "The optimisation criteria"));
    fillBuiltinStrengthSets().catch((e) => showError(e, "The muscle strength sets"));
    // A failed or cleared run hides the results: the analyses of the run before go with them.
    new MutationObserver(() => {
      if ($("results").classList.contains("hidden")) $("analyses").classList.add("hidden");
    }).observe($("results"), { attributes: true, attributeFilter: ["class"] });
  }

  wire();
  K.register({ runOptions, onResults });
})();
