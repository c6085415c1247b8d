// KneeLoad's Web Worker: runs the model (the wasm library) off the page's main thread.
// This file is appended to wasm-bindgen's `--target no-modules` glue, which defines the global
// `wasm_bindgen` (initSync and the exports). The page posts the wasm bytes once ("init"), then
// commands; every reply carries the command's id. Plots are never drawn here: plotters measures
// text through `document`, which a worker lacks.
"use strict";

let ready = false;
let panicMessage = null;

// Called by the library's panic hook before the module aborts.
self.kneeloadPanic = (message) => {
  panicMessage = message;
};

function reply(id, ok, payload, transfer) {
  self.postMessage(Object.assign({ id, ok }, payload), transfer || []);
}

function errorOf(e) {
  if (panicMessage) {
    return { message: panicMessage, kind: "panic" };
  }
  if (e && typeof e === "object" && "message" in e && "kind" in e) {
    return e; // a library error object {message, detail, kind, file, row, column, path}
  }
  return { message: String(e && e.message ? e.message : e), kind: e instanceof WebAssembly.RuntimeError ? "panic" : "internal" };
}

function seriesTransfer(series) {
  const t = [series.time_s.buffer, series.forces_n.buffer, series.input_outliers.buffer];
  for (const k of ["jcf", "knee_flexion_deg", "patellofemoral_bw", "status"]) {
    t.push(series[k][0].buffer, series[k][1].buffer);
  }
  return t;
}

self.onmessage = (ev) => {
  const m = ev.data;
  const w = wasm_bindgen; // declared by the glue (a top-level `let`, not a property of self)
  try {
    if (m.cmd === "init") {
      w.initSync({ module: m.wasm });
      ready = true;
      reply(m.id, true, { version: w.version() });
      return;
    }
    if (!ready) throw new Error("the worker has no model loaded");
    switch (m.cmd) {
      case "demo": {
        const t0 = performance.now();
        const files = w.demo_files(Boolean(m.platesToo));
        reply(m.id, true, { files, ms: performance.now() - t0 });
        break;
      }
      case "inspect":
        reply(m.id, true, { info: m.bytes ? w.inspect_file_bytes(m.name, m.bytes) : w.inspect_file(m.name, m.text) });
        break;
      // What the files show (lab axes, landmark preset, task), for the page's form before a run.
      case "detect":
        reply(m.id, true, { detected: w.detect(m.description, m.name, m.files) });
        break;
      // The Model panel's knee moment-arm curves: a neutral subject (description null) or a trial.
      case "curves":
        reply(m.id, true, { curves: w.curves(m.description, m.name || "", m.files, m.options) });
        break;
      case "run": {
        const result = w.run(m.description, m.name, m.files, m.options, (done, total) => {
          self.postMessage({ id: m.id, progress: true, done, total });
          return true;
        });
        reply(m.id, true, { result }, seriesTransfer(result.series));
        break;
      }
      case "exports":
        reply(m.id, true, { frames_csv: w.frames_csv(), muscles_csv: w.muscles_csv() });
        break;
      // The analyses panel (www/panels/analyses.js), on the last run's session.
      case "analyses":
        reply(m.id, true, { analyses: w.analyses() });
        break;
      case "whatif-choices":
        reply(m.id, true, { choices: w.whatif_choices() });
        break;
      case "whatif":
        reply(m.id, true, { whatif: w.run_whatif(m.choice) });
        break;
      case "bench": {
        const ms = w.bench_pipeline(m.description, m.name, m.files, m.repeats);
        reply(m.id, true, { ms: Array.from(ms) });
        break;
      }
      // The sensitivity studies (www/panels/sensitivity.js). GRF on this worker's last run; the
      // attachment-site study on a pool of workers, each prepared once.
      case "grf":
        reply(m.id, true, { grf: w.grf_sensitivity(m.fraction) });
        break;
      case "mas-prepare":
        reply(m.id, true, { plan: w.mas_prepare(m.description, m.name, m.files, m.options, m.trials, m.deltaMm) });
        break;
      case "mas-run": {
        const outcomes = w.mas_run_tasks(Uint32Array.from(m.indices), (done, total) => {
          self.postMessage({ id: m.id, progress: true, done, total });
        });
        reply(m.id, true, { outcomes });
        break;
      }
      case "mas-baseline":
        reply(m.id, true, { baseline: w.mas_baseline_outcomes() });
        break;
      case "mas-summary":
        reply(m.id, true, { summary: w.mas_summarise(m.outcomes, m.baseline) });
        break;
      // Sessions (www/panels/session.js): the trials, one trial's report (on a pool worker),
      // the summary over every trial's report or error.
      case "session-trials":
        reply(m.id, true, { trials: w.session_trials(m.description, m.name, m.files) });
        break;
      case "session-trial":
        reply(m.id, true, { report: w.session_trial(m.trial, m.description, m.label, m.files, m.options) });
        break;
      case "session-summary":
        reply(m.id, true, { summary: w.session_summary(m.entries) });
        break;
      case "panic-test":
        // For the tests: a real panic inside the library.
        w.panic_for_test();
        break;
      default:
        throw new Error("unknown command " + m.cmd);
    }
  } catch (e) {
    reply(m.id, false, { error: errorOf(e), dead: Boolean(panicMessage) || e instanceof WebAssembly.RuntimeError });
  }
};
