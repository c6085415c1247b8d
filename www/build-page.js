// @ts-check
// Assembles the page from www/ and wasm-bindgen's `--target no-modules` output:
//   node www/build-page.js <pkg dir> <dist dir>
// - <dist>/kneeload.html: ONE self-contained file (works from file://): the wasm gzip-compressed
//   and base64-encoded in a non-executed <script> element, the worker's source (glue, protocol.js,
//   worker.js)
//   in another (the page starts it from a Blob URL), the glue, app.js and style.css inline. The
//   Content-Security-Policy allows exactly these inline scripts and style (by SHA-256), wasm
//   compilation and blob: workers, and forbids every network connection (connect-src 'none').
// - <dist>/web/: the same page as separate files for hosting on an intranet (connect-src 'self',
//   to fetch its own kneeload_bg.wasm).
"use strict";
const fs = require("fs");
const path = require("path");
const zlib = require("zlib");
const crypto = require("crypto");

const [pkg, dist] = process.argv.slice(2);
if (!pkg || !dist) {
  console.error("usage: node www/build-page.js <pkg dir> <dist dir>");
  process.exit(2);
}
const www = __dirname;
const read = (p) => fs.readFileSync(p, "utf8");
const glue = read(path.join(pkg, "kneeload.js"));
const wasm = fs.readFileSync(path.join(pkg, "kneeload_bg.wasm"));
// The worker's commands (protocol.js) go first in both the worker's and the page's script.
const protocolJs = read(path.join(www, "protocol.js"));
const workerJs = read(path.join(www, "worker.js"));
// The page's script: the protocol and its client (worker-client.js), app.js, then every panel of
// www/panels/ in name order (each a plain script that registers itself with app.js's
// `KneeLoadPanels`).
const panelDir = path.join(www, "panels");
const panels = fs.existsSync(panelDir) ? fs.readdirSync(panelDir).filter((f) => f.endsWith(".js")).sort() : [];
const appJs = [
  protocolJs,
  read(path.join(www, "worker-client.js")),
  read(path.join(www, "app.js")),
  ...panels.map((f) => read(path.join(panelDir, f))),
].join("\n");
const css = read(path.join(www, "style.css"));
const template = read(path.join(www, "index.html"));
const workerSrc = [glue, protocolJs, workerJs].join("\n");

const sha = (text) => "'sha256-" + crypto.createHash("sha256").update(text, "utf8").digest("base64") + "'";
// Text inside a <script> element must not close it.
const safe = (text, what) => {
  if (/<\/script/i.test(text) || /<!--/.test(text)) throw new Error(what + " contains </script or <!--; it cannot be inlined");
  return text;
};
const fill = (csp, style, scripts) => {
  for (const k of ["{{CSP}}", "{{STYLE}}", "{{SCRIPTS}}"]) if (!template.includes(k)) throw new Error("www/index.html lacks " + k);
  return template.replace("{{CSP}}", csp).replace("{{STYLE}}", style).replace("{{SCRIPTS}}", scripts);
};

// The single file.
const wasmB64 = zlib.gzipSync(wasm, { level: 9 }).toString("base64");
const cspSingle = [
  "default-src 'none'",
  `script-src ${sha(glue)} ${sha(appJs)} 'wasm-unsafe-eval'`,
  "worker-src blob:",
  // plotters (wasm) measures text with a styled <span>: style attributes are allowed, the one
  // <style> element is pinned by its hash (CSS cannot fetch anything: img-src and font-src).
  `style-src ${sha(css)}`,
  `style-src-elem ${sha(css)}`,
  "style-src-attr 'unsafe-inline'",
  "img-src blob: data:",
  "connect-src 'none'",
  "font-src 'none'",
  "object-src 'none'",
  "base-uri 'none'",
  "form-action 'none'",
].join("; ");
const single = fill(
  cspSingle,
  `<style>${css}</style>`,
  [
    `<script id="kl-wasm" type="application/octet-stream" data-encoding="gzip">${wasmB64}</script>`,
    `<script id="kl-worker" type="text/plain">${safe(workerSrc, "the worker source")}</script>`,
    `<script>${safe(glue, "the glue")}</script>`,
    `<script>${safe(appJs, "app.js")}</script>`,
  ].join("\n"),
);
fs.mkdirSync(dist, { recursive: true });
fs.writeFileSync(path.join(dist, "kneeload.html"), single);

// The intranet version.
const web = path.join(dist, "web");
fs.rmSync(web, { recursive: true, force: true });
fs.mkdirSync(web, { recursive: true });
const cspWeb = [
  "default-src 'none'",
  "script-src 'self' 'wasm-unsafe-eval'",
  "worker-src 'self'",
  "style-src 'self'",
  "style-src-elem 'self'",
  "style-src-attr 'unsafe-inline'",
  "img-src 'self' blob: data:",
  "connect-src 'self'",
  "font-src 'none'",
  "object-src 'none'",
  "base-uri 'none'",
  "form-action 'none'",
].join("; ");
fs.writeFileSync(
  path.join(web, "index.html"),
  fill(cspWeb, '<link rel="stylesheet" href="style.css">', '<script src="kneeload.js"></script>\n<script src="app.js"></script>')
);
fs.writeFileSync(path.join(web, "style.css"), css);
fs.writeFileSync(path.join(web, "kneeload.js"), glue);
fs.writeFileSync(path.join(web, "app.js"), appJs);
fs.writeFileSync(path.join(web, "worker.js"), workerSrc);
fs.writeFileSync(path.join(web, "kneeload_bg.wasm"), wasm);
const size = fs.statSync(path.join(dist, "kneeload.html")).size;
console.log(
  `wrote ${path.join(dist, "kneeload.html")} (${size} bytes; wasm ${wasm.length} bytes, ` +
    `${wasmB64.length} as gzip+base64) and ${web}/`,
);
