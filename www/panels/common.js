// @ts-check
// Shared by the panels (appended after analyses.js, before sensitivity.js, by build-page.js):
// - plain labels with units for the library's column names and outcome keys (the tables show
//   these; the CSV exports keep the library's names, byte for byte the CLI's);
// - the optional sections of the printed report: each result section (.report-section) has a
//   checkbox "Include in the printed report", unchecked by default; unchecked, the section
//   carries `no-print`;
// - WorkerPool: workers of a panel's own (the attachment-site study, a session's trials), each
//   a WorkerClient of the page worker's protocol (www/protocol.js).
"use strict";
(() => {
  const UNITS = { xBW: "×BW", "xBW-mm": "×BW·mm", deg: "deg", N: "N", mm: "mm" };
  const unit = (u) => UNITS[u] || u;
  // Table 3.2's quantities (analysis::Quantity::name), the knee contact force components of the
  // GRF and MAS studies, with their sign conventions (tibia frame).
  const QUANTITIES = {
    knee_flexion_moment: "external knee flexion moment",
    knee_adduction_moment: "external knee adduction moment",
    knee_rotation_moment: "external knee internal-rotation moment",
    knee_jcf_dp: "knee DP, compression −",
    knee_jcf_ap: "knee AP, anterior +",
    knee_jcf_ml: "knee ML, medial +",
    knee_jcf_total: "knee contact force, total",
    knee_flexion: "knee flexion",
    hip_jcf_total: "hip contact force, total",
    ankle_jcf_total: "ankle contact force, total",
  };
  // The summary's peak fields (analysis::peaks::SidePeaks), as the results' peaks table names them.
  const PEAKS = {
    knee_dp_bw: "knee DP, compression − (×BW)",
    knee_ap_bw: "knee AP, anterior + (×BW)",
    knee_ml_bw: "knee ML, medial + (×BW)",
    knee_total_bw: "knee contact force, total (×BW)",
    knee_flexion_moment_bw_mm: "external knee flexion moment (×BW·mm)",
    patellofemoral_bw: "patellofemoral contact force, total (×BW)",
    hip_total_bw: "hip contact force, total (×BW)",
    ankle_total_bw: "ankle contact force, total (×BW)",
    knee_flexion_max_deg: "peak knee flexion (deg)",
  };
  // A key not listed here still reads as words.
  const words = (key) => key.replace(/_/g, " ");

  const quantity = (name, u) => (QUANTITIES[name] || words(name)) + (u ? " (" + unit(u) + ")" : "");
  const peak = (key) => PEAKS[key] || words(key);

  // A GRF or MAS outcome: `knee_jcf_dp peak`, `knee_jcf_dp mean profile`, `<muscle> peak force`,
  // `<muscle> knee moment arm`; with its unit.
  function outcome(text, u) {
    const m = /^(knee_jcf_\w+) (peak|mean profile)$/.exec(text);
    if (m) return (m[2] === "peak" ? "peak " : "mean profile, ") + quantity(m[1], u);
    return text + (u ? " (" + unit(u) + ")" : "");
  }

  window.KneeLoadLabels = { unit, quantity, peak, outcome };

  // ---------- the optional report sections ----------

  function wireReportSections() {
    for (const section of document.querySelectorAll(".report-section")) {
      const box = /** @type {HTMLInputElement | null} */ (section.querySelector(".report-include input[type=checkbox]"));
      if (!box) continue;
      const sync = () => section.classList.toggle("no-print", !box.checked);
      box.checked = false;
      sync();
      box.addEventListener("change", sync);
    }
  }
  wireReportSections();

  // ---------- a pool of workers ----------

  // Workers of a panel's own, each a WorkerClient (www/worker-client.js): a call fails alone, a
  // worker that stops (a panic) fails the calls it had and its `dead` says why; `terminate`
  // stops every worker and fails every pending call with its reason. What one failure means for
  // the rest is the caller's choice: the MAS study stops, a session goes on with the next trial.
  class WorkerPool {
    // How many workers a pool starts for `tasks` tasks: one per core
    // (navigator.hardwareConcurrency, at least 1, at most 8), or `override` (the tests' choice),
    // and never more than the tasks.
    static size(override, tasks) {
      const cores = override || Math.max(1, Math.min(8, navigator.hardwareConcurrency || 1));
      return Math.max(1, Math.min(cores, tasks === undefined ? cores : tasks));
    }

    /** @param {string} what the pool's work, for messages ("the attachment-site study") */
    constructor(what) {
      this.what = what;
      /** @type {KneeLoadWorkerClient[]} */
      this.workers = [];
      /** Why the pool was stopped (an error object), or null. */
      this.stopped = null;
    }

    /** A new worker in the pool (the caller initialises it). */
    add() {
      const w = new KneeLoadWorkerClient(window.KneeLoadPanels.workerUrl(), { what: "A worker of " + this.what });
      this.workers.push(w);
      return w;
    }

    /**
     * @param {KneeLoadWorkerClient} w one of the pool's workers
     * @param {KneeLoadCommand} cmd
     * @param {object} [payload]
     * @param {(done: number, total: number) => void} [onProgress]
     */
    call(w, cmd, payload, onProgress) {
      if (this.stopped) return Promise.reject(this.stopped);
      return w.call(cmd, payload, onProgress);
    }

    /** A worker in place of a crashed one (the caller re-initialises it). @param {KneeLoadWorkerClient} w */
    replace(w) {
      const k = this.workers.indexOf(w);
      if (k >= 0) this.workers.splice(k, 1);
      return this.add();
    }

    /** @param {object} [reason] */
    terminate(reason) {
      if (!this.stopped) this.stopped = reason || { kind: "cancelled", message: "stopped" };
      for (const w of this.workers) w.terminate(this.stopped);
      this.workers = [];
    }
  }
  window.KneeLoadPanels.WorkerPool = WorkerPool;
})();
