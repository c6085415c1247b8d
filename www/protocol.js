// @ts-check
// The page worker's protocol, named once: build-page.js puts this file before worker.js in the
// worker's source and before worker-client.js in the page's script, so the worker's handlers
// and every caller use these names (a misspelt command fails the type check, and a call of a
// name not listed fails at once in WorkerClient).
// A request is {id, cmd, ...payload}; the worker answers {id, ok: true, ...result} or
// {id, ok: false, error, dead}, and a long command may send {id, progress: true, done, total}
// before it answers.
"use strict";

/** The worker's commands (each handled in worker.js), by their names in the scripts. */
const KNEELOAD_COMMANDS = Object.freeze({
  /** Instantiate the wasm module: {wasm: bytes}. First, once. */
  init: "init",
  /** The demo child's files: {platesToo}. */
  demo: "demo",
  /** What one file holds: {name, text} or {name, bytes}. */
  inspect: "inspect",
  /** What the files show (lab axes, landmark preset, task): {description, name, files}. */
  detect: "detect",
  /** The knee moment-arm curves: {description | null, name, files, options}. */
  curves: "curves",
  /** A run: {description, name, files, options}, with progress. */
  run: "run",
  /** The last run's frames.csv and muscles.csv. */
  exports: "exports",
  /** The analyses of the last run. */
  analyses: "analyses",
  /** The surgical what-ifs the last run's model offers. */
  whatifChoices: "whatif-choices",
  /** One what-if on the last run: {choice}. */
  whatif: "whatif",
  /** The bench: {description, name, files, repeats}. */
  bench: "bench",
  /** The GRF sensitivity study on the last run: {fraction}. */
  grf: "grf",
  /** The attachment-site study's plan, prepared in this worker: {description, name, files, options, trials, deltaMm}. */
  masPrepare: "mas-prepare",
  /** Some of the plan's simulations: {indices}, with progress. */
  masRun: "mas-run",
  /** The attachment-site study's baseline outcomes. */
  masBaseline: "mas-baseline",
  /** The study's summary: {outcomes, baseline}. */
  masSummary: "mas-summary",
  /** A session's trials: {description, name, files}. */
  sessionTrials: "session-trials",
  /** One trial of a session: {trial, description, label, files, options}. */
  sessionTrial: "session-trial",
  /** The session's summary: {entries}. */
  sessionSummary: "session-summary",
  /** For the tests: a real panic inside the library. */
  panicTest: "panic-test",
});

/** A command's name, as posted: one of KNEELOAD_COMMANDS' values. */
/** @typedef {typeof KNEELOAD_COMMANDS[keyof typeof KNEELOAD_COMMANDS]} KneeLoadCommand */
