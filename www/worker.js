// @ts-check
// KneeLoad's Web Worker: runs the model (the wasm library) off the page's main thread.
// This file follows wasm-bindgen's `--target no-modules` glue, which defines the global
// `wasm_bindgen` (initSync and the exports), and www/protocol.js (the commands). The page posts the wasm bytes once ("init"), then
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

const C = KNEELOAD_COMMANDS;
// One handler per command of www/protocol.js: each answers its message (`reply`), or throws.
/** @type {Record<string, (m: any, w: typeof wasm_bindgen) => void>} */
const handlers = {
  [C.demo]: (m, w) => {
    const t0 = performance.now();
    const files = w.demo_files(Boolean(m.platesToo));
    reply(m.id, true, { files, ms: performance.now() - t0 });
  },
  [C.inspect]: (m, w) => reply(m.id, true, { info: m.bytes ? w.inspect_file_bytes(m.name, m.bytes) : w.inspect_file(m.name, m.text) }),
  // What the files show (lab axes, landmark preset, task), for the page's form before a run.
  [C.detect]: (m, w) => reply(m.id, true, { detected: w.detect(m.description, m.name, m.files) }),
  // The Model panel's knee moment-arm curves: a neutral subject (description null) or a trial.
  [C.curves]: (m, w) => reply(m.id, true, { curves: w.curves(m.description, m.name || "", m.files, m.options) }),
  [C.run]: (m, w) => {
    const result = w.run(m.description, m.name, m.files, m.options, (done, total) => {
      self.postMessage({ id: m.id, progress: true, done, total });
      return true;
    });
    reply(m.id, true, { result }, seriesTransfer(result.series));
  },
  [C.exports]: (m, w) => reply(m.id, true, { frames_csv: w.frames_csv(), muscles_csv: w.muscles_csv() }),
  // The analyses panel (www/panels/analyses.js), on the last run's session.
  [C.analyses]: (m, w) => reply(m.id, true, { analyses: w.analyses() }),
  [C.whatifChoices]: (m, w) => reply(m.id, true, { choices: w.whatif_choices() }),
  [C.whatif]: (m, w) => reply(m.id, true, { whatif: w.run_whatif(m.choice) }),
  [C.bench]: (m, w) => reply(m.id, true, { ms: Array.from(w.bench_pipeline(m.description, m.name, m.files, m.repeats)) }),
  // The sensitivity studies (www/panels/sensitivity.js). GRF on this worker's last run; the
  // attachment-site study on a pool of workers, each prepared once.
  [C.grf]: (m, w) => reply(m.id, true, { grf: w.grf_sensitivity(m.fraction) }),
  [C.masPrepare]: (m, w) => reply(m.id, true, { plan: w.mas_prepare(m.description, m.name, m.files, m.options, m.trials, m.deltaMm) }),
  [C.masRun]: (m, w) => {
    const outcomes = w.mas_run_tasks(Uint32Array.from(m.indices), (done, total) => {
      self.postMessage({ id: m.id, progress: true, done, total });
    });
    reply(m.id, true, { outcomes });
  },
  [C.masBaseline]: (m, w) => reply(m.id, true, { baseline: w.mas_baseline_outcomes() }),
  [C.masSummary]: (m, w) => reply(m.id, true, { summary: w.mas_summarise(m.outcomes, m.baseline) }),
  // Sessions (www/panels/session.js): the trials, one trial's report (on a pool worker), the
  // summary over every trial's report or error.
  [C.sessionTrials]: (m, w) => reply(m.id, true, { trials: w.session_trials(m.description, m.name, m.files) }),
  [C.sessionTrial]: (m, w) => reply(m.id, true, { report: w.session_trial(m.trial, m.description, m.label, m.files, m.options) }),
  [C.sessionSummary]: (m, w) => reply(m.id, true, { summary: w.session_summary(m.entries) }),
  // For the tests: a real panic inside the library.
  [C.panicTest]: (m, w) => w.panic_for_test(),
};
// Every command has its handler (init is handled before the others).
for (const name of Object.values(C)) {
  if (name !== C.init && !handlers[name]) throw new Error("worker.js has no handler for the command " + name);
}

self.onmessage = (ev) => {
  const m = ev.data;
  const w = wasm_bindgen; // declared by the glue (a top-level `let`, not a property of self)
  try {
    if (m.cmd === C.init) {
      w.initSync({ module: m.wasm });
      ready = true;
      reply(m.id, true, { version: w.version() });
      return;
    }
    if (!ready) throw new Error("the worker has no model loaded");
    const handle = handlers[m.cmd];
    if (!handle) throw new Error("unknown command " + m.cmd);
    handle(m, w);
  } catch (e) {
    reply(m.id, false, { error: errorOf(e), dead: Boolean(panicMessage) || e instanceof WebAssembly.RuntimeError });
  }
};
