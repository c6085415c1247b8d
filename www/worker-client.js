// @ts-check
// The one client of the page worker's protocol (www/protocol.js), used by the page's own worker
// (app.js) and by the panels' pools (WorkerPool in panels/common.js).
// A call fails alone: its promise rejects with the worker's error object
// ({message, kind, detail?, file?, row?, column?, path?}). A worker that stops — a panic the
// library reported (`dead` in the reply) or the worker's own error event — is gone: its pending
// calls and every later call fail with that error, and `onCrash` tells the owner, who may start
// another. `terminate(reason)` stops the worker and fails its pending calls with `reason`.
"use strict";

class KneeLoadWorkerClient {
  /**
   * @param {string} url the worker's script (worker.js or a Blob URL of it)
   * @param {{what: string, crashNote?: string, onCrash?: (client: KneeLoadWorkerClient, error: object) => void}} options
   *   `what` names the worker in the crash message ("A worker of the session"), `crashNote`
   *   follows it (what the owner does about it).
   */
  constructor(url, options) {
    this.what = options.what;
    this.crashNote = options.crashNote || "";
    this.onCrash = options.onCrash || null;
    /** @type {Map<number, {resolve: (m: any) => void, reject: (e: any) => void, onProgress?: (done: number, total: number) => void}>} */
    this.pending = new Map();
    this.seq = 0;
    /** Why the worker is gone (an error object), or null while it runs. */
    this.dead = null;
    this.worker = new Worker(url);
    this.worker.onmessage = (ev) => this.receive(ev.data);
    this.worker.onerror = (ev) => {
      ev.preventDefault();
      this.crash({
        kind: "panic",
        message: [this.what + " stopped unexpectedly (" + (ev.message || "worker error") + ").", this.crashNote].filter(Boolean).join(" "),
      });
    };
  }

  /**
   * Posts `cmd` with `payload` at once (the worker handles its messages in order, so a Cancel
   * right after a call always finds it pending).
   * @param {KneeLoadCommand} cmd
   * @param {object} [payload]
   * @param {(done: number, total: number) => void} [onProgress]
   * @returns {Promise<any>} the reply, {id, ok: true, ...result}
   */
  call(cmd, payload, onProgress) {
    if (!(/** @type {string[]} */ (Object.values(KNEELOAD_COMMANDS)).includes(cmd)))
      return Promise.reject({ kind: "internal", message: "the worker has no command " + JSON.stringify(cmd) });
    if (this.dead) return Promise.reject(this.dead);
    const id = ++this.seq;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onProgress });
      this.worker.postMessage(Object.assign({ id, cmd }, payload || {}));
    });
  }

  /** @param {any} m a reply or a progress message */
  receive(m) {
    const p = this.pending.get(m.id);
    if (!p) return;
    if (m.progress) {
      if (p.onProgress) p.onProgress(m.done, m.total);
      return;
    }
    this.pending.delete(m.id);
    if (m.ok) {
      p.resolve(m);
    } else {
      p.reject(m.error);
      // A panicked wasm instance is not reused.
      if (m.dead) this.crash(m.error);
    }
  }

  /** @param {object} error why the worker is gone */
  crash(error) {
    if (this.dead) return;
    this.terminate(error);
    if (this.onCrash) this.onCrash(this, error);
  }

  /** Stops the worker; its pending calls, and later ones, fail with `reason`. @param {object} reason */
  terminate(reason) {
    this.worker.terminate();
    if (!this.dead) this.dead = reason;
    for (const p of this.pending.values()) p.reject(reason);
    this.pending.clear();
  }
}
