// What the page's scripts share through `window` (each set by one file, read by the others and
// by the tests), for the type check (www/tsconfig.json). The library's exports (`wasm_bindgen`)
// are declared by wasm-bindgen itself, in pkg/kneeload.d.ts.
interface Window {
  /** app.js: what a panel may use (request, el, showError, workerUrl, state, ...). */
  KneeLoadPanels: any;
  /** panels/common.js: plain labels with units for the library's names. */
  KneeLoadLabels: {
    unit(u: string): string;
    quantity(name: string, u?: string): string;
    peak(key: string): string;
    outcome(text: string, u?: string): string;
  };
  /** panels/sensitivity.js: the studies, for the tests and the bench. */
  KneeLoadSensitivity: any;
  /** panels/session.js: the session panel, for the tests. */
  kneeloadSession: any;
  /** app.js: the page's state and entry points, for the tests and the bench. */
  kneeload: any;
  /** Called by the library's panic hook (a plot that panics on the main thread). */
  kneeloadPanic: (message: string) => void;
}

interface WorkerGlobalScope {
  /** worker.js: called by the library's panic hook before the module aborts. */
  kneeloadPanic: (message: string) => void;
}
