// @ts-check
// KneeLoad's page: a thin UI over the wasm library. The model runs in a Web Worker (worker.js);
// plots are drawn here, on the main thread, by the same wasm module (plotters measures text
// through `document`). Nothing leaves the browser: the page's Content-Security-Policy forbids
// network connections, and only the landmark/signal name mapping is kept (localStorage).
"use strict";
(() => {
  // An element of index.html by id. `any`: its kind (input, select, table, ...) is fixed by
  // index.html, which the type check does not read.
  /** @type {(id: string) => any} */
  const $ = (id) => document.getElementById(id);
  const MAPPING_KEY = "kneeload.mapping.v1";
  const AXES = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];
  const UNITS = ["m", "cm", "mm"];
  // The hip centres are computed (method.md §5) unless the lab labels its own: never missing.
  const optionalRole = (role) => /HJC$/.test(role);
  const SEGMENTS = ["pelvis", "left_thigh", "left_shank", "left_foot", "right_thigh", "right_shank", "right_foot"];
  // A first guess at technical clusters (CAST) from common marker names; the user checks it.
  const CLUSTER_NAMES = {
    pelvis: /^(SAC|PEL|PV)/i,
    thigh: /^(TH|THI|THIGH|FEM)[_.\s-]?\d*$/i,
    shank: /^(SH|SK|SHK|SHANK|TIB)[_.\s-]?\d*$/i,
    foot: /^(FT|FOOT|FO|FM|FF)[_.\s-]?\d*$/i,
  };

  const state = {
    files: new Map(), // name -> {text, size, info}, or {bytes, size, info} for a binary file (C3D)
    descName: null, // chosen description file, or null for the form
    desc: null, // parsed description object (file or form)
    descEdited: false,
    mapping: null, // {preset, names: {role: label}, tracking: {segment: [markers]}, kinetics: {role: signal} | null}
    lastRun: null, // {description: {text, name}, files: [names], date}
    formSourceChosen: false, // the user picked the form's "Joint loads from" (else it is guessed)
    roles: null,
    worker: null,
    workerReady: null,
    wasmBytes: null,
    result: null,
    summary: null,
    plots: null,
    exports: null,
    svgs: {},
    muscles: null,
    running: false,
    mainReady: null,
  };
  // Timings for the bench (ms): page ready, first plot (since navigation start), the last run as
  // the page saw it, the demo generation and the run inside the worker, drawing the first plot.
  const perf = { bootMs: null, firstPlotMs: null, lastRunMs: null, demoMs: null, workerRunMs: null, firstPlotDrawMs: null };

  // ---------- wasm and worker ----------

  async function wasmBytes() {
    const el = $("kl-wasm");
    if (!el) {
      const r = await fetch("kneeload_bg.wasm"); // dist/web: the page's own file
      return new Uint8Array(await r.arrayBuffer());
    }
    const bin = atob(el.textContent.trim());
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    if (el.dataset.encoding !== "gzip") return bytes;
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }

  function workerUrl() {
    const el = $("kl-worker");
    if (!el) return "worker.js";
    return URL.createObjectURL(new Blob([el.textContent], { type: "text/javascript" }));
  }

  // The page's worker (one run at a time): a crash fails what it had pending and starts another.
  function startWorker() {
    state.worker = new KneeLoadWorkerClient(workerUrl(), {
      what: "The computation",
      crashNote: "The page has restarted it; you can run again.",
      onCrash: (client, error) => {
        if (state.worker === client) startWorker();
      },
    });
    state.workerReady = state.worker.call(KNEELOAD_COMMANDS.init, { wasm: state.wasmBytes });
    // boot and the commands after init see a failed init; this promise's own rejection is theirs.
    state.workerReady.catch(() => {});
    return state.workerReady;
  }

  /**
   * A command to the page's worker (KNEELOAD_COMMANDS), posted at once.
   * @param {KneeLoadCommand} cmd
   * @param {object} [payload]
   * @param {(done: number, total: number) => void} [onProgress]
   */
  function request(cmd, payload, onProgress) {
    return state.worker.call(cmd, payload, onProgress);
  }

  // ---------- messages ----------

  // Messages go next to what caused them (a control, a file's row, a panel's button) when the
  // caller names it, else to the page's message area; either way they are scrolled to and
  // focused, so a keyboard or screen-reader user lands on them. clearMessages removes both kinds.
  function clearMessages() {
    $("messages").replaceChildren();
    for (const m of document.querySelectorAll(".message-at")) m.remove();
  }

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v;
      else if (k.startsWith("data-") || k.startsWith("aria-") || k === "role") e.setAttribute(k, v);
      else e[k] = v;
    }
    for (const c of children) if (c !== null && c !== undefined) e.append(c);
    return e;
  }

  // Where a message about `at` goes: after the smallest block holding it.
  function messageAnchor(at) {
    return at.closest("tr, p, fieldset, .toolbar, .grid, figure, details, table") || at;
  }

  function place(box, at) {
    if (!at) {
      $("messages").append(box);
    } else {
      box.classList.add("message-at");
      const anchor = messageAnchor(at);
      if (anchor.tagName === "TR") {
        const cells = anchor.cells.length || 1;
        const tr = el("tr", { class: "message-at" }, el("td", { colSpan: cells }, box));
        box.classList.remove("message-at");
        anchor.after(tr);
      } else {
        anchor.after(box);
      }
    }
    box.tabIndex = -1;
    box.scrollIntoView({ block: "nearest" });
    box.focus({ preventScroll: true });
    return box;
  }

  // An error from the library names its place (file, row, column, field): the place first, then
  // what is wrong, in its words, once. `at`: the control or row the message belongs next to.
  function showError(err, context, at) {
    const e = err || {};
    const box = el("div", { class: "error", role: "alert" });
    if (e.kind === "cancelled") {
      box.className = "info";
      box.setAttribute("role", "status");
      box.append(el("p", {}, e.message));
    } else if (e.kind === "panic" || e.kind === "internal") {
      box.append(el("p", {}, el("strong", {}, "The model stopped with an internal error.")));
      box.append(el("p", { class: "detail" }, e.message || String(e)));
      box.append(el("p", {}, "The page has restarted its worker: you can run again or load other files."));
    } else {
      const where = [];
      if (e.file) where.push("file " + e.file);
      if (e.row) where.push("row " + e.row);
      if (e.column) where.push("column " + e.column);
      if (e.path && e.path !== "?" && e.path !== ".") where.push("field " + e.path);
      const head = where.length ? (context ? context + ": " : "") + "problem in " + where.join(", ") : context || "Problem";
      box.append(el("p", {}, el("strong", { class: "where" }, head)));
      box.append(el("p", { class: "detail" }, e.detail || e.message || String(e)));
    }
    return place(box, at);
  }

  function showInfo(text, at) {
    return place(el("div", { class: "info", role: "status" }, el("p", {}, text)), at);
  }

  // ---------- files ----------

  function isJsonName(name) {
    return /\.json$/i.test(name);
  }

  // A C3D file, by its header: block 2 holds the parameters (first byte 2) and the second
  // byte is the C3D key 0x50. Text exports never start that way.
  function isC3d(bytes) {
    return bytes.length >= 512 && bytes[1] === 0x50 && bytes[0] >= 2 && bytes[0] < 20;
  }

  // A file's content as the library takes it: text, or bytes for C3D.
  function content(f) {
    return f.bytes || f.text;
  }

  async function addFiles(fileList) {
    clearMessages();
    const list = Array.from(fileList);
    const read = await Promise.all(
      list.map(async (f) => {
        const bytes = new Uint8Array(await f.arrayBuffer());
        if (!isJsonName(f.name) && isC3d(bytes)) return { name: f.name, bytes, size: f.size };
        return { name: f.name, text: new TextDecoder().decode(bytes), size: f.size };
      })
    );
    for (const f of read)
      state.files.set(f.name, f.bytes ? { bytes: f.bytes, size: f.size, info: null } : { text: f.text, size: f.size, info: null });
    await inspectAll(read.map((f) => f.name));
    filesChanged();
  }

  async function inspectAll(names) {
    for (const name of names) {
      const f = state.files.get(name);
      if (!f || isJsonName(name)) continue;
      try {
        const m = await request(KNEELOAD_COMMANDS.inspect, f.bytes ? { name, bytes: f.bytes } : { name, text: f.text });
        f.info = m.info;
      } catch (e) {
        // A cancelled run takes the queued inspections with it: they are asked again.
        if (e && e.kind !== "cancelled") f.info = { format: null, error: e };
      }
    }
  }

  function fileRows() {
    const body = $("files").tBodies[0];
    body.replaceChildren();
    for (const [name, f] of state.files) {
      const info = f.info;
      let format = isJsonName(name) ? "description (JSON)" : info ? info.format || "not recognised" : "…";
      if (info && info.error) format += " (cannot be read)";
      const sig =
        info && info.signals
          ? info.signals.length + " (" + info.signals.slice(0, 6).join(", ") + (info.signals.length > 6 ? ", …" : "") + ")"
          : "";
      const tr = el(
        "tr",
        { "data-file": name },
        el("td", {}, name),
        el("td", {}, (f.size / 1024).toFixed(0) + " KB"),
        el("td", {}, format),
        el("td", {}, info && info.frames ? String(info.frames) : ""),
        el("td", {}, sig)
      );
      body.append(tr);
    }
    $("files").classList.toggle("hidden", state.files.size === 0);
    $("clear").classList.toggle("hidden", state.files.size === 0);
  }

  function fileRow(name) {
    return [...$("files").tBodies[0].rows].find((r) => r.dataset.file === name) || null;
  }

  function filesChanged() {
    fileRows();
    // A file that cannot be read: its message under its own row, the first one focused.
    const problems = [];
    for (const [name, f] of state.files) {
      if (f.info && f.info.error) problems.push([f.info.error, name]);
      else if (f.info && !f.info.format && !isJsonName(name))
        problems.push([
          {
            file: name,
            detail:
              "this is not a C3D file, a Visual3D ASCII export, a TRC file, a MOT/STO table, a Vicon Nexus CSV or " +
              "a Qualisys TSV export (its header matches none of them)",
          },
          name,
        ]);
    }
    for (const [e, name] of problems.reverse()) showError(e, "Reading " + name, fileRow(name));
    // A session file lists trials (the session panel's); it is not one trial's description.
    const descs = [...state.files.keys()].filter((n) => isJsonName(n) && !isSessionText(state.files.get(n).text));
    $("describe").classList.toggle("hidden", state.files.size === 0);
    const sel = $("desc-select");
    sel.replaceChildren(...descs.map((d) => el("option", { value: d, textContent: d })));
    $("desc-choice").classList.toggle("hidden", descs.length < 2);
    if (descs.length) {
      const keep = descs.includes(state.descName) ? state.descName : descs.includes("kneeload.json") ? "kneeload.json" : descs[0];
      sel.value = keep;
      chooseDescription(keep);
    } else {
      chooseDescription(null);
    }
    updateNav();
    filesNotice();
  }

  // A file name without its folder (a browser's files have none).
  function baseName(p) {
    return String(p || "").split(/[\\/]/).pop();
  }

  // A kneeload-session.json's text (it has "kneeload_session").
  function isSessionText(text) {
    try {
      const v = JSON.parse(text);
      return Boolean(v) && typeof v === "object" && "kneeload_session" in v;
    } catch (e) {
      return false;
    }
  }

  // The panels that care (the session's) hear that the files or the form changed.
  function filesNotice() {
    for (const p of panels) if (p.onFiles) p.onFiles();
  }

  // The mapping (landmark preset and names, tracking markers, kinetics signals) is kept in
  // state.mapping, apart from the form: the description sent to a run is always the form's (or
  // the file's) with the mapping applied, so what the user typed there is what runs.
  function chooseDescription(name) {
    state.descName = name;
    state.descEdited = false;
    $("form").classList.toggle("hidden", name !== null);
    if (name === null) {
      fillForm();
      state.mapping = initialMapping();
      state.desc = descriptionFromForm();
      detectFromData();
    } else {
      try {
        state.desc = JSON.parse(state.files.get(name).text);
      } catch (e) {
        state.desc = null; // the library reports the problem with its line and column on Run
      }
      state.mapping = mappingOf(state.desc);
    }
    // A description file states the names already: the mapping is there to check or change them.
    fillMapping();
    $("mapping").open = name === null && !mappingComplete();
  }

  // ---------- the form (no description file) ----------

  function dataFiles() {
    return [...state.files.keys()].filter((n) => !isJsonName(n));
  }

  function guessFile(patterns, fallbackIndex) {
    const names = dataFiles();
    for (const p of patterns) {
      const hit = names.find((n) => p.test(n));
      if (hit) return hit;
    }
    return names[Math.min(fallbackIndex, names.length - 1)] || "";
  }

  function options(select, values, labels) {
    select.replaceChildren(...values.map((v, i) => el("option", { value: v, textContent: labels ? labels[i] : v })));
  }

  let formFilled = false;
  function fillForm() {
    const names = dataFiles();
    for (const id of ["f-static", "f-motion", "f-kinetics", "f-plates"]) {
      const s = $(id);
      const old = s.value;
      options(s, names);
      if (names.includes(old)) s.value = old;
    }
    if (!formFilled) {
      // Axes and units: taken from the data unless the user says otherwise.
      options($("f-up"), ["auto", ...AXES], ["detect from the data", ...AXES]);
      options($("f-forward"), ["auto", ...AXES], ["detect from the data", ...AXES]);
      for (const s of document.querySelectorAll("select.unit")) options(s, ["", ...UNITS], ["as the file states", ...UNITS]);
      formFilled = true;
    }
    $("f-static").value = guessFile([/static|stand|cal/i], 0);
    $("f-motion").value = guessFile([/motion|walk|squat|trial|dyn/i, /\.trc$/i], 1);
    // Force plates: the motion file's when it holds them (a C3D), else the first file that names
    // any (the library reads the signal names).
    const motion = $("f-motion").value;
    const platesFile =
      (plateEntries(motion).length && motion) ||
      names.find((n) => n !== $("f-static").value && plateEntries(n).length) ||
      names.find((n) => plateEntries(n).length) ||
      "";
    if (platesFile) $("f-plates").value = platesFile;
    const kineticsNamed = names.some((n) => /kinetic|moment|joint|inverse|_id\b/i.test(n));
    if (!state.formSourceChosen) $("f-source").value = platesFile && !kineticsNamed ? "plates" : "kinetics";
    $("f-kinetics").value = guessFile([/kinetic|moment|joint|inverse/i], 2);
    const rate = (n) => (state.files.get(n) && state.files.get(n).info && state.files.get(n).info.rate_hz) || "";
    if (!$("f-motion-rate").value) $("f-motion-rate").value = rate($("f-motion").value) || 100;
    if (!$("f-kinetics-rate").value) $("f-kinetics-rate").value = rate($("f-kinetics").value) || 100;
    if (!$("f-plates-rate").value) $("f-plates-rate").value = rate($("f-plates").value) || 1000;
    showSource();
    showUnits();
  }

  // "as the file states": say what the file states, or that it states nothing.
  function showUnits() {
    for (const [sel, file] of [["f-static-unit", "f-static"], ["f-motion-unit", "f-motion"], ["f-plates-unit", "f-plates"]]) {
      const info = infoOf($(file).value);
      const stated = info && info.length_unit;
      // OpenSim's MOT/STO are in metres by definition (the library's rule).
      const text = stated
        ? "as the file states (" + stated + ")"
        : info && info.format === "mot"
          ? "as the file states (OpenSim's MOT/STO: m)"
          : "as the file states (it states none: choose one)";
      $(sel).options[0].textContent = text;
    }
  }

  // The plates a file names ({force, cop, free_moment, foot}), as the library found them.
  function plateEntries(name) {
    const f = name && state.files.get(name);
    return (f && f.info && f.info.plates) || [];
  }

  // The form's kinetics rows or its force-plate rows, as "Joint loads from" says.
  function showSource() {
    const plates = $("f-source").value === "plates";
    $("f-kinetics-group").classList.toggle("hidden", plates);
    $("f-plates-group").classList.toggle("hidden", !plates);
    const found = plateEntries($("f-plates").value);
    $("f-plates-found").textContent = found.length
      ? found.map((p, i) => "plate " + (i + 1) + ": " + [p.force, p.cop, p.free_moment].filter(Boolean).join(", ")).join("; ") +
        " (each assigned to the foot on it)"
      : "none: the file has no force and centre-of-pressure signals of one plate (a C3D's FORCE_PLATFORM, Visual3D FORCE + COFP, " +
        "or OpenSim ground_force_v + ground_force_p)";
  }

  function num(id) {
    const v = $(id).value;
    return v === "" ? undefined : Number(v);
  }

  // The form's description, with the mapping applied.
  function descriptionFromForm() {
    const d = {
      kneeload: 1,
      subject: { mass_kg: num("f-mass") },
      lab: { up: $("f-up").value, forward: $("f-forward").value },
      static: { file: $("f-static").value, format: formatOf($("f-static").value) },
      motion: { file: $("f-motion").value, format: formatOf($("f-motion").value), rate_hz: num("f-motion-rate") },
    };
    if ($("f-source").value === "plates") {
      const file = $("f-plates").value;
      if (/^c3d/.test(formatOf(file))) {
        // A C3D's plates come with their calibration: on the subject, SI units, every plate.
        d.force_plates = { file, format: "c3d-analog" };
        if ($("f-plates-baseline").value !== "auto") d.force_plates.baseline = $("f-plates-baseline").value;
      } else {
        d.force_plates = {
          file,
          format: formatOf(file),
          rate_hz: num("f-plates-rate"),
          moment_unit: $("f-plates-moment-unit").value,
          force_on: $("f-force-on").value,
          plates: plateEntries(file),
        };
        if ($("f-plates-unit").value) d.force_plates.length_unit = $("f-plates-unit").value;
      }
    } else {
      d.kinetics = {
        file: $("f-kinetics").value,
        format: formatOf($("f-kinetics").value),
        rate_hz: num("f-kinetics-rate"),
        moments: $("f-moments").value,
        moment_unit: $("f-moment-unit").value,
        signals: "v3d",
      };
    }
    if (num("f-height") !== undefined) d.subject.height_m = num("f-height");
    if (num("f-age") !== undefined) d.subject.age_years = num("f-age");
    if ($("f-static-unit").value) d.static.length_unit = $("f-static-unit").value;
    if ($("f-motion-unit").value) d.motion.length_unit = $("f-motion-unit").value;
    return applyMapping(d);
  }

  // A first guess at each segment's technical cluster: markers both trials have, named after the
  // side and the segment (CAST clusters "LTH1", OpenSim's "L.Thigh.Upper", "R.Heel" ...).
  const SEGMENT_WORDS = {
    pelvis: /sacr|asis|psis|pelv|^v\.?sac/i,
    thigh: /thigh|femur|^\W?(th|thi|fem)\W?\d*$/i,
    shank: /shank|tibia|shin|^\W?(sh|sk|shk|tib)\W?\d*$/i,
    foot: /foot|heel|toe|calc|^\W?(ft|fo|fm|ff)\W?\d*$/i,
  };
  function guessTracking(motionMarkers, staticMarkers) {
    const out = {};
    const both = motionMarkers.filter((m) => staticMarkers.includes(m));
    // The marker's name without its side: "LTH1" -> "TH1", "L.Thigh.Upper" -> "Thigh.Upper".
    const unsided = (m, side) => {
      let rest = null;
      if (m.toLowerCase().startsWith(side)) rest = m.slice(side.length);
      else if (m[0].toUpperCase() === side[0].toUpperCase()) rest = m.slice(1);
      return rest === null ? null : rest.replace(/^[_.\s-]/, "");
    };
    for (const seg of SEGMENTS) {
      const [side, kind] = seg.includes("_") ? seg.split("_") : [null, seg];
      // Cluster names first (a CAST cluster), else any marker named after the segment.
      for (const names of [CLUSTER_NAMES, SEGMENT_WORDS]) {
        const hits = both.filter((m) => {
          if (!side) return names.pelvis.test(m);
          const rest = unsided(m, side);
          return rest !== null && rest !== "" && names[kind].test(rest);
        });
        if (hits.length >= 3) {
          out[seg] = hits;
          break;
        }
      }
    }
    return out;
  }

  function formatOf(name) {
    const f = state.files.get(name);
    return (f && f.info && f.info.format) || "v3d";
  }

  // ---------- mapping step ----------

  function loadMapping() {
    try {
      return JSON.parse(localStorage.getItem(MAPPING_KEY) || "null");
    } catch (e) {
      return null;
    }
  }

  // Only names are stored: the landmark preset, role -> label overrides, kinetics role -> signal,
  // segment -> tracking markers.
  function saveMapping() {
    const m = state.mapping;
    if (!m) return;
    try {
      localStorage.setItem(
        MAPPING_KEY,
        JSON.stringify({ preset: m.preset, names: m.names, kinetics: m.kinetics || {}, tracking: m.tracking })
      );
    } catch (e) {
      /* storage may be disabled on locked-down PCs: the mapping is then not remembered */
    }
  }

  // The form's mapping: the remembered names (those the files have), else the preset detected
  // from the static trial and clusters guessed from the marker names.
  function initialMapping() {
    const saved = loadMapping() || {};
    const st = infoOf($("f-static").value);
    const mo = infoOf($("f-motion").value);
    const labels = st ? st.vectors : [];
    const names = {};
    for (const [role, label] of Object.entries(saved.names || {})) if (labels.includes(label)) names[role] = label;
    const tracking = {};
    const known =
      saved.tracking && Object.keys(saved.tracking).length ? saved.tracking : mo && st ? guessTracking(mo.vectors, st.vectors) : {};
    for (const [seg, list] of Object.entries(known)) {
      // Only markers both trials have can be registered (CAST).
      const ok = mo ? list.filter((m) => mo.vectors.includes(m) && labels.includes(m)) : list;
      if (ok.length >= 3) tracking[seg] = ok;
    }
    const kin = infoOf($("f-kinetics").value);
    const kinetics =
      saved.kinetics && Object.keys(saved.kinetics).length && kin && Object.values(saved.kinetics).every((v) => kin.vectors.includes(v))
        ? saved.kinetics
        : null;
    const score = presetScore(saved.preset, st);
    const savedPresetFits = saved.preset && saved.preset !== "auto" && score && score.matched > 0.8 * score.of;
    return { preset: savedPresetFits ? saved.preset : "auto", names, tracking, kinetics };
  }

  function mappingOf(d) {
    const lm = (d && d.landmarks) || {};
    const sig = d && d.kinetics && typeof d.kinetics.signals === "object" ? d.kinetics.signals : null;
    return {
      preset: lm.preset || "study",
      names: Object.assign({}, lm.names || {}),
      tracking: Object.assign({}, (d && d.tracking) || {}),
      kinetics: sig,
    };
  }

  // A description with the mapping's preset, names, tracking and kinetics signals.
  function applyMapping(d) {
    const m = state.mapping;
    if (!m || !d) return d;
    d.landmarks = { preset: m.preset };
    if (Object.keys(m.names).length) d.landmarks.names = Object.assign({}, m.names);
    if (Object.keys(m.tracking).length) d.tracking = Object.assign({}, m.tracking);
    else delete d.tracking;
    if (d.kinetics) d.kinetics.signals = m.kinetics || "v3d";
    return d;
  }

  // How a preset matches the static trial's labels, as the library found it when it read the
  // file (inspect_file's landmark_presets: {preset, matched, of, missing: [role]}), or null.
  // `st`: the static trial's file info (default: the description's static trial).
  function presetScore(preset, st) {
    st = st || (state.desc && state.desc.static && infoOf(state.desc.static.file));
    return (st && (st.landmark_presets || []).find((x) => x.preset === preset)) || null;
  }

  // The preset in force: the chosen one, or for "auto" the one the library found best.
  function effectivePreset() {
    const m = state.mapping;
    if (!m || m.preset !== "auto") return m ? m.preset : "study";
    const st = state.desc && state.desc.static && infoOf(state.desc.static.file);
    return (st && st.landmark_preset && st.landmark_preset.preset) || "study";
  }

  // The roles the preset in force names whose label the static trial lacks (and no override).
  function missingRoles() {
    const score = presetScore(effectivePreset());
    if (!score || !state.roles) return null;
    return state.roles.landmarks.filter((r) => score.missing.includes(r.role) && !optionalRole(r.role) && !state.mapping.names[r.role]);
  }

  function mappingComplete() {
    const missing = missingRoles();
    return missing !== null && missing.length === 0;
  }

  function infoOf(name) {
    const f = name && state.files.get(name);
    return f && f.info && f.info.vectors ? f.info : null;
  }

  // The mapping tables, drawn from state.mapping; redrawn only when the files change (never
  // under the user's mouse while they type).
  function fillMapping() {
    const roles = state.roles;
    const d = state.desc;
    const m = state.mapping;
    const lmBody = $("landmark-map").tBodies[0];
    const kBody = $("kinetics-map").tBodies[0];
    lmBody.replaceChildren();
    kBody.replaceChildren();
    if (!roles || !d || !d.static || !m) return;
    const presetNames = Object.keys(roles.presets);
    const st = infoOf(d.static.file);
    const labels = st ? st.vectors : [];
    const used = effectivePreset();
    const share = (p) => {
      const x = presetScore(p);
      return x ? x.matched + " of " + x.of + " labels found" : "labels not read";
    };
    options(
      $("preset"),
      ["auto", ...presetNames],
      ["detect from the static trial (" + used + ", " + share(used) + ")", ...presetNames.map((p) => p + " (" + share(p) + ")")]
    );
    $("preset").value = m.preset;
    const p = roles.presets[used] || {};
    const usedScore = presetScore(used);
    const absent = new Set(usedScore ? usedScore.missing : []);
    const missing = missingRoles() || [];
    $("preset-status").textContent = !st
      ? ""
      : missing.length
        ? "Preset " + used + ": " + missing.length + " of its labels are not in " + d.static.file +
          " (" + missing.map((r) => p[r.role]).join(", ") + "); the model uses the documented fallbacks where it can, " +
          "or choose the labels below."
        : "Preset " + used + ": every label it names is in " + d.static.file + ".";
    $("mapping-summary-state").textContent = st
      ? (missing.length ? " (" + missing.length + " labels to check)" : " (preset " + used + ", complete)")
      : "";
    for (const r of roles.landmarks) {
      const pl = p[r.role];
      const s = el("select", { id: "lm-" + r.role });
      const presetText = pl ? "preset: " + pl + (absent.has(r.role) ? " (not in the file)" : "") : "preset: none (fallback used)";
      s.append(el("option", { value: "", textContent: presetText }));
      for (const l of labels) s.append(el("option", { value: l, textContent: l }));
      s.value = m.names[r.role] && labels.includes(m.names[r.role]) ? m.names[r.role] : "";
      s.addEventListener("change", () => {
        if (s.value) m.names[r.role] = s.value;
        else delete m.names[r.role];
        mappingEdited();
      });
      lmBody.append(
        el(
          "tr",
          {},
          el("th", { scope: "row" }, el("label", { htmlFor: "lm-" + r.role, textContent: r.role + " (" + r.description + ")" })),
          el("td", {}, s)
        )
      );
    }
    const trBody = $("tracking-map").tBodies[0];
    trBody.replaceChildren();
    for (const seg of SEGMENTS) {
      const input = el("input", { type: "text", id: "tr-" + seg, size: 36, value: (m.tracking[seg] || []).join(", ") });
      input.setAttribute("list", "motion-markers");
      // On every keystroke: the value is in the mapping even if the next thing is a Run.
      input.addEventListener("input", () => {
        const list = input.value.split(/[,\s]+/).filter(Boolean);
        if (list.length) m.tracking[seg] = list;
        else delete m.tracking[seg];
        mappingEdited();
      });
      trBody.append(
        el(
          "tr",
          {},
          el("th", { scope: "row" }, el("label", { htmlFor: "tr-" + seg, textContent: seg.replace("_", " ") })),
          el("td", {}, input)
        )
      );
    }
    const mo = d.motion && infoOf(d.motion.file);
    const dl = document.getElementById("motion-markers") || document.body.appendChild(el("datalist", { id: "motion-markers" }));
    dl.replaceChildren(...(mo ? mo.vectors : []).map((v) => el("option", { value: v })));
    const kin = d.kinetics && infoOf(d.kinetics.file);
    $("kinetics-map").classList.toggle("hidden", !kin);
    if (kin) {
      for (const [role, v3dName] of roles.kinetics) {
        const current = m.kinetics ? m.kinetics[role] : v3dName;
        const s = el("select", { id: "ks-" + role });
        if (!kin.vectors.includes(current))
          s.append(el("option", { value: current || "", textContent: (current || "(none)") + " (not in the file)" }));
        for (const l of kin.vectors) s.append(el("option", { value: l, textContent: l }));
        s.value = current || "";
        s.addEventListener("change", () => {
          const map = {};
          for (const [r2, v] of roles.kinetics) map[r2] = $("ks-" + r2).value || v;
          // The v3d preset when every name is the preset's.
          m.kinetics = roles.kinetics.every(([r2, v]) => map[r2] === v) ? null : map;
          mappingEdited();
        });
        kBody.append(
          el(
            "tr",
            {},
            el("th", { scope: "row" }, el("label", { htmlFor: "ks-" + role, textContent: role.replace(/_/g, " ") })),
            el("td", {}, s)
          )
        );
      }
    }
  }

  function mappingEdited() {
    state.descEdited = true;
    if (state.descName === null) state.desc = descriptionFromForm();
    saveMapping();
  }

  // What the data show (lab axes, landmark preset, task), asked of the library after the files
  // change: shown beside the form's "detect from the data" choices.
  async function detectFromData() {
    const line = $("f-axes-detected");
    line.textContent = "";
    if (state.descName !== null || !state.desc) return;
    const d = descriptionFromForm();
    // Detection reads no body mass: before the user has entered one, any mass the description
    // reader accepts (5-250 kg) lets the form's description parse. No result is made from it.
    if (!(d.subject.mass_kg >= 5 && d.subject.mass_kg <= 250)) d.subject.mass_kg = 50;
    const text = JSON.stringify(d);
    try {
      const m = await request(KNEELOAD_COMMANDS.detect, { description: text, name: "the form", files: filesObject(text) });
      const x = m.detected || {};
      const lab = x.lab || {};
      const parts = [];
      if (lab.up) parts.push(lab.up + " up (" + (lab.up_evidence || "from the data") + ")");
      if (lab.forward) parts.push(lab.forward + " forward (" + (lab.forward_evidence || "from the data") + ")");
      line.textContent = parts.length
        ? "The data show " + parts.join("; ") + "."
        : "The axes could not be told from these files: choose them.";
    } catch (e) {
      // Detection is advice: a file the library cannot read is reported on Run, in its place.
      if (e && e.kind !== "cancelled") line.textContent = "";
    }
  }

  // ---------- running ----------

  function descriptionToRun() {
    if (state.descName === null) {
      state.desc = descriptionFromForm();
      return { text: JSON.stringify(state.desc, null, 2) + "\n", name: "kneeload.json (from the form)" };
    }
    const original = state.files.get(state.descName).text;
    if (!state.descEdited || !state.desc) return { text: original, name: state.descName };
    const d = applyMapping(JSON.parse(JSON.stringify(state.desc)));
    return { text: JSON.stringify(d, null, 2) + "\n", name: state.descName + " (with the names chosen on the page)" };
  }

  // The loaded files by name; a description naming a file with a folder
  // ("../data/walk1.trc") finds the dropped file of that base name (a browser sees no folders).
  // With `onlyNamed`, only the files the description names (a session's trial on a worker).
  function filesObject(descText, onlyNamed) {
    const o = {};
    if (!onlyNamed) for (const [name, f] of state.files) o[name] = content(f);
    let d = null;
    try {
      d = JSON.parse(descText || "null");
    } catch (e) {
      /* the library reports a broken description */
    }
    for (const key of ["static", "motion", "kinetics", "force_plates", "emg"]) {
      const file = d && d[key] && d[key].file;
      if (file && !(file in o) && state.files.has(baseName(file))) o[file] = content(state.files.get(baseName(file)));
    }
    return o;
  }

  // The control a library error is about: a form field named by the JSON path its message
  // starts with, a segment's tracking markers, the landmark mapping, or a data file's row.
  /** @type {[RegExp, string][]} */
  const FIELD_CONTROLS = [
    [/^subject\.mass_kg/, "f-mass"],
    [/^subject\.height_m/, "f-height"],
    [/^subject\.age_years/, "f-age"],
    [/^lab\.up/, "f-up"],
    [/^lab\.forward/, "f-forward"],
    [/^static\.length_unit/, "f-static-unit"],
    [/^static\./, "f-static"],
    [/^motion\.length_unit/, "f-motion-unit"],
    [/^motion\.rate_hz/, "f-motion-rate"],
    [/^motion\./, "f-motion"],
    [/^kinetics\.signals/, "kinetics-map"],
    [/^kinetics\.rate_hz/, "f-kinetics-rate"],
    [/^kinetics\.moment_unit/, "f-moment-unit"],
    [/^kinetics\.moments/, "f-moments"],
    [/^kinetics\./, "f-kinetics"],
    [/^force_plates\.length_unit/, "f-plates-unit"],
    [/^force_plates\.rate_hz/, "f-plates-rate"],
    [/^force_plates\.force_on/, "f-force-on"],
    [/^force_plates\.baseline/, "f-plates-baseline"],
    [/^force_plates\./, "f-plates"],
    [/^landmarks/, "preset"],
  ];
  function controlFor(e) {
    const text = String((e && (e.detail || e.message)) || "");
    const seg =
      /^tracking\.(\w+)/.exec(text) ||
      /^(pelvis|left thigh|left shank|left foot|right thigh|right shank|right foot)\b.*tracking/i.exec(text);
    if (seg && $("tr-" + seg[1].replace(" ", "_").toLowerCase())) {
      $("mapping").open = true;
      return $("tr-" + seg[1].replace(" ", "_").toLowerCase());
    }
    if (/^landmarks|landmark/i.test(text) && !/^lab\./.test(text)) {
      $("mapping").open = true;
      return $("preset");
    }
    if (state.descName === null) {
      for (const [re, id] of FIELD_CONTROLS) {
        if (re.test(text)) {
          if (id === "kinetics-map" || id === "preset") $("mapping").open = true;
          return $(id);
        }
      }
    }
    if (e && e.file && state.files.has(e.file)) return fileRow(e.file);
    return $("run");
  }

  // A run stopped by the lab axes: offer the fix (the axes the data show) as one button.
  function offerAxesFix(box) {
    const button = el("button", { type: "button", textContent: "Take the axes from the data and run again" });
    button.addEventListener("click", () => {
      if (state.descName === null) {
        $("f-up").value = "auto";
        $("f-forward").value = "auto";
      } else if (state.desc) {
        state.desc.lab = { up: "auto", forward: "auto" };
        state.descEdited = true;
      }
      runModel();
    });
    box.append(el("p", {}, button));
  }

  async function runModel() {
    if (state.running) return;
    clearMessages();
    if (state.descName === null && !(num("f-mass") > 0)) {
      showError({ detail: "enter the subject's body mass (kg): the model needs it for body weight" }, null, $("f-mass"));
      return;
    }
    const desc = descriptionToRun();
    state.running = true;
    setBusy(true);
    state.exports = null;
    setExportsEnabled(false);
    const t0 = performance.now();
    try {
      const files = filesObject(desc.text);
      const options = runOptions();
      const m = await request(KNEELOAD_COMMANDS.run, { description: desc.text, name: desc.name, files, options }, (done, total) => {
        $("progress").max = total;
        $("progress").value = done;
        $("progress-text").textContent = done + " / " + total + " frames";
      });
      perf.lastRunMs = performance.now() - t0;
      await state.mainReady; // the plots are drawn by the page's own instance
      state.lastRun = { description: desc, files: Object.keys(files), date: new Date() };
      showResults(m.result);
      for (const p of panels) if (p.onResults) p.onResults(m.result, { description: desc, files, options });
      updateNav();
      $("results-h").focus({ preventScroll: true });
      $("results").scrollIntoView({ block: "start" });
      request(KNEELOAD_COMMANDS.exports).then((x) => {
        state.exports = x;
        setExportsEnabled(true);
      }, (e) => {
        if (!e || e.kind !== "cancelled") showError(e, "Preparing the exports", $("export-frames"));
      });
    } catch (e) {
      $("results").classList.add("hidden");
      updateNav();
      const box = showError(e, null, e && e.kind === "cancelled" ? $("run") : controlFor(e));
      if (/^lab\.(up|forward)/.test(String((e && (e.detail || e.message)) || ""))) offerAxesFix(box);
    } finally {
      state.running = false;
      setBusy(false);
    }
  }

  function setBusy(busy) {
    $("progress-panel").classList.toggle("hidden", !busy);
    $("run").disabled = busy;
    $("demo").disabled = busy;
    $("demo-plates").disabled = busy;
    if (busy) {
      $("progress").value = 0;
      $("progress-text").textContent = "reading the files…";
      $("cancel").focus();
    }
  }

  function cancelRun() {
    if (!state.running) return;
    // A run is one call into the library: stopping the worker is the only way to stop it at once.
    const old = state.worker;
    startWorker();
    old.terminate({ kind: "cancelled", message: "Run cancelled. The files are still loaded; you can run again." });
    inspectAll(dataFiles().filter((n) => !state.files.get(n).info)).then(() => {
      fileRows();
      fillMapping();
    });
  }

  // The demo child is generated in the worker (deterministic: the very files of
  // fixtures/demo-child), then run at once. `platesToo`: also its force plates, and run the
  // force-plate description (inverse dynamics in the page).
  async function loadDemo(platesToo) {
    platesToo = platesToo === true;
    clearMessages();
    $("demo").disabled = true;
    $("demo-plates").disabled = true;
    try {
      const m = await request(KNEELOAD_COMMANDS.demo, { platesToo });
      perf.demoMs = m.ms;
      state.files.clear();
      for (const [name, text] of Object.entries(m.files)) {
        if (name === "README.md") continue;
        state.files.set(name, { text, size: text.length, info: null });
      }
      fileRows();
      state.descName = platesToo ? "kneeload-plates.json" : "kneeload.json";
      filesChanged();
      const run = runModel();
      // Inspect the files for the table and the mapping step after the run (the worker works in order).
      inspectAll(dataFiles()).then(() => {
        fileRows();
        fillMapping();
      });
      await run;
    } catch (e) {
      showError(e, "Making the demo child", $("demo"));
    } finally {
      $("demo").disabled = state.running;
      $("demo-plates").disabled = state.running;
    }
  }

  // The section navigation lists the sections there are.
  function updateNav() {
    for (const a of /** @type {NodeListOf<HTMLElement>} */ (document.querySelectorAll("#section-nav a[data-needs]"))) {
      const s = $(a.dataset.needs);
      a.classList.toggle("hidden", !s || s.classList.contains("hidden"));
    }
  }

  // ---------- results ----------

  function fmt(v, d) {
    return v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(d);
  }

  function showResults(result) {
    state.result = result;
    state.summary = JSON.parse(result.summary);
    if (state.plots) state.plots.free();
    state.plots = new wasm_bindgen.Plots(result.series);
    state.muscles = result.series.muscles;
    $("results").classList.remove("hidden");
    state.svgs = {};
    for (const f of document.querySelectorAll("#plots .svg")) f.replaceChildren();
    // The knee first (the first plot a user waits for), the rest after the browser has painted.
    const t0 = performance.now();
    drawPlot("knee");
    perf.workerRunMs = result.runtime_s * 1000;
    perf.workerTimings = result.timings_ms;
    if (perf.firstPlotMs === null) {
      perf.firstPlotMs = performance.now();
      perf.firstPlotDrawMs = perf.firstPlotMs - t0;
    }
    renderSummary(state.summary);
    buildMuscleChooser();
    const rest = ["hip", "patellofemoral", "knee_flexion", "ankle", "status", "muscles", "print-knee", "print-hip"];
    const next = () => {
      if (!rest.length) return;
      drawPlot(rest.shift());
      setTimeout(next, 0);
    };
    setTimeout(next, 0);
  }

  function plotWidth() {
    // The width of one plot's figure (two columns of plots on a wide screen).
    const fig = document.querySelector("#plots figure");
    return Math.max(600, Math.min(1000, Math.floor((fig && fig.clientWidth) || $("plots").clientWidth || 900)));
  }

  function drawPlot(which) {
    const w = plotWidth();
    let svg;
    try {
      switch (which) {
        case "knee":
        case "hip":
        case "ankle":
          svg = state.plots.jcf_svg(which, w, 720, 1);
          break;
        // The printed report's: 2 × 2 panels at A4 text width, so that 12 px text prints at ~9 pt.
        case "print-knee":
        case "print-hip":
          svg = state.plots.jcf_svg(which.slice(6), 760, 470, 2);
          break;
        case "knee_flexion":
          svg = state.plots.knee_flexion_svg(w, 260);
          break;
        case "patellofemoral":
          svg = state.plots.patellofemoral_svg(state.summary.model.patella.mechanism, w, 300);
          break;
        case "status":
          svg = state.plots.status_svg(w, 230);
          break;
        case "muscles":
          svg = state.plots.muscles_svg(Uint32Array.from(selectedMuscles()), w, 340);
          break;
      }
    } catch (e) {
      showError(e, "Drawing the " + which + " plot");
      return;
    }
    state.svgs[which] = svg;
    showSvg(document.querySelector('figure[data-plot="' + which + '"]'), svg, "kneeload-" + which);
  }

  // An SVG plot shown in its <figure class="plot"> (a <figcaption>, a <div class="svg">): scaled
  // to the page's width, labelled for screen readers by the caption, with SVG and PNG downloads
  // named `name` of whatever the figure shows at the time. Every plot of the page and its
  // panels goes through here.
  const figureSvgs = new WeakMap();
  function showSvg(fig, svg, name) {
    figureSvgs.set(fig, svg);
    const box = fig.querySelector(".svg");
    box.innerHTML = svg;
    const s = box.querySelector("svg");
    if (s) {
      const w = s.getAttribute("width");
      const h = s.getAttribute("height") || svgHeight(svg);
      s.setAttribute("role", "img");
      s.setAttribute("aria-label", fig.querySelector("figcaption").textContent);
      s.removeAttribute("width");
      s.removeAttribute("height");
      if (w && h) s.setAttribute("viewBox", "0 0 " + w + " " + h);
    }
    if (!fig.querySelector(".plot-tools")) {
      fig.append(
        el(
          "div",
          { class: "plot-tools no-print" },
          el("button", {
            type: "button",
            textContent: "SVG",
            title: "Download this plot as SVG",
            onclick: () => download(name + ".svg", figureSvgs.get(fig), "image/svg+xml"),
          }),
          el("button", {
            type: "button",
            textContent: "PNG",
            title: "Download this plot as PNG",
            onclick: () => downloadPng(name + ".png", figureSvgs.get(fig)),
          }),
        ),
      );
    }
  }

  function svgHeight(svg) {
    const m = /height="(\d+)"/.exec(svg);
    return m ? m[1] : 400;
  }

  function selectedMuscles() {
    const boxes = /** @type {NodeListOf<HTMLInputElement>} */ (document.querySelectorAll("#muscle-groups input[data-muscle]:checked"));
    const sides = { left: $("ms-left") ? $("ms-left").checked : true, right: $("ms-right") ? $("ms-right").checked : true };
    const names = new Set([...boxes].map((b) => b.dataset.muscle));
    const out = [];
    state.muscles.forEach((m, i) => {
      if (names.has(m.name) && sides[m.side]) out.push(i);
    });
    return out;
  }

  let chooserFor = null;
  function buildMuscleChooser() {
    const key = state.muscles.map((m) => m.name).join("|");
    if (chooserFor === key) return;
    chooserFor = key;
    const groups = new Map();
    for (const m of state.muscles) {
      if (m.side !== "left") continue;
      if (!groups.has(m.group)) groups.set(m.group, []);
      groups.get(m.group).push(m);
    }
    const defaults = new Set(["rectus femoris", "vastus lateralis", "gastrocnemius medialis", "gastrocnemius medial"]);
    const root = $("muscle-groups");
    root.replaceChildren();
    const sides = el("fieldset", {}, el("legend", {}, "Sides"));
    for (const s of ["left", "right"]) {
      const id = "ms-" + s;
      sides.append(
        el("input", { type: "checkbox", id, checked: true, onchange: () => drawPlot("muscles") }),
        el("label", { htmlFor: id, textContent: s + (s === "left" ? " (solid)" : " (dashed)") })
      );
    }
    root.append(sides);
    let anyDefault = false;
    let k = 0;
    for (const [group, ms] of groups) {
      const fs = el("fieldset", {}, el("legend", {}, group));
      for (const m of ms) {
        const id = "mu-" + k++;
        const on = defaults.has(m.name);
        anyDefault = anyDefault || on;
        fs.append(
          el(
            "span",
            { class: "choice" },
            el("input", { type: "checkbox", id, checked: on, "data-muscle": m.name, onchange: () => drawPlot("muscles") }),
            el("label", { htmlFor: id, textContent: m.name + " (" + m.short + ")" })
          )
        );
      }
      root.append(fs);
    }
    if (!anyDefault) {
      const first = root.querySelector("input[data-muscle]");
      if (first) first.checked = true;
    }
  }

  // A table row: header cells (scope col) when `header`, else a row header then data cells.
  function row(cells, header) {
    return el(
      "tr",
      {},
      ...cells.map((c, i) =>
        (header || i === 0 ? el("th", { scope: header ? "col" : "row" }, c) : el("td", {}, c instanceof Node ? c : String(c)))
      )
    );
  }

  function valueCell(v, d, id) {
    const span = el("span", { textContent: fmt(v, d) });
    if (id) span.id = id;
    if (v !== null && v !== undefined) span.setAttribute("data-value", String(v));
    return span;
  }

  // Parameter names as a reader says them: "inverse_dynamics.plates.filter.cutoff_hz" ->
  // "inverse dynamics › plates › filter › cutoff (Hz)". The raw names stay in summary.json.
  const UNIT_SUFFIXES = [
    ["_bw_mm", "×BW·mm"],
    ["_bw_m", "×BW·m"],
    ["_bw", "×BW"],
    ["_hz", "Hz"],
    ["_mm", "mm"],
    ["_cm2", "cm²"],
    ["_cm", "cm"],
    ["_m", "m"],
    ["_kg", "kg"],
    ["_deg", "deg"],
    ["_nm", "N·m"],
    ["_n", "N"],
    ["_s", "s"],
    ["_pct", "%"],
    ["_at_100_hz", "at 100 Hz"],
  ];
  function humanKey(key) {
    return key
      .split(".")
      .map((part) => {
        let unit = "";
        for (const [suffix, u] of UNIT_SUFFIXES) {
          if (part.endsWith(suffix) && part.length > suffix.length) {
            part = part.slice(0, -suffix.length);
            unit = " (" + u + ")";
            break;
          }
        }
        return part.replace(/_/g, " ") + unit;
      })
      .join(" › ");
  }

  const COST_NAMES = {
    sum_forces: "sum of muscle forces",
    squared_forces: "sum of squared muscle forces",
    sum_stresses: "sum of muscle stresses",
    squared_stresses: "sum of squared muscle stresses",
    cubed_stresses: "sum of cubed muscle stresses",
  };

  // What was run, on what and when: the report's head (on screen, the line under "Results").
  function renderFacts(s) {
    const subject = state.desc && state.desc.subject ? state.desc.subject : {};
    const who = [
      subject.id,
      subject.mass_kg && subject.mass_kg + " kg",
      subject.height_m && subject.height_m + " m",
      subject.age_years !== undefined && subject.age_years + " years",
      subject.sex,
    ]
      .filter(Boolean)
      .join(", ");
    const run = state.lastRun || {};
    const d = (() => {
      try {
        return JSON.parse((run.description && run.description.text) || "null") || {};
      } catch (e) {
        return {};
      }
    })();
    const files = ["static", "motion", "kinetics", "force_plates", "emg"]
      .filter((k) => d[k] && d[k].file)
      .map((k) => k.replace("_", " ") + ": " + baseName(d[k].file));
    const p = s.model.parameters || {};
    const method = [
      s.model.name + " " + s.model.version,
      "criterion: " + (COST_NAMES[p.cost_function] || String(p.cost_function).replace(/_/g, " ")),
      "strength set: " + p.muscle_strength,
      "solver: " + s.solver,
    ]
      .filter(Boolean)
      .join("; ");
    const lab = s.lab
      ? s.lab.up + " up" + (s.lab.up_detected ? " (detected)" : "") + ", " +
        s.lab.forward + " forward" + (s.lab.forward_detected ? " (detected)" : "")
      : null;
    const date = run.date || new Date();
    const facts = [
      ["Subject", who || "not given"],
      [
        "Trial",
        (s.task ? s.task + (s.task_detected ? " (detected)" : "") + "; " : "") + s.frames + " frames, " +
          fmt(s.frames > 1 && state.result ? state.result.series.time_s[s.frames - 1] - state.result.series.time_s[0] : 0, 2) +
          " s; joint loads from " + s.kinetics_source,
      ],
      ["Files", [run.description && run.description.name, ...files].filter(Boolean).join("; ")],
      ["Model and method", method],
      // The mechanism in force: its patellofemoral force is not the same quantity as the other's.
      ["Patella", s.model.patella ? s.model.patella.label : null],
      ["Knee", s.model.knee ? s.model.knee.label : null],
      ["Lab axes", lab],
      [
        "Run",
        date.toISOString().slice(0, 16).replace("T", " ") + " UTC (" + date.toLocaleString() + "), KneeLoad " +
          ($("version").textContent.replace("version ", "") || ""),
      ],
    ].filter((f) => f[1]);
    $("report-facts").replaceChildren(...facts.flatMap(([k, v]) => [el("dt", {}, k), el("dd", { "data-fact": k.toLowerCase() }, v)]));
  }

  function renderSummary(s) {
    renderFacts(s);
    const box = $("summary");
    box.replaceChildren();
    // The study's values only for what the study measured (a child's squat), labelled as its.
    const ref = s.study_reference || null;
    const refRow = {};
    if (ref) for (const r of ref.rows || []) refRow[r.key] = r;
    const peaks = el(
      "table",
      { id: "peaks" },
      el(
        "caption",
        {},
        "Peaks per side, over the frames the muscles balanced alone" + (s.input_outlier_frames ? " (input outliers left out)" : "")
      )
    );
    peaks.append(el("thead", {}, row(["", "left", "right", ...(ref ? ["the study's squat (children)"] : [])], true)));
    const tb = el("tbody");
    /** @type {[string, string, number][]} the peak's key, its label, its decimals */
    const P = [
      ["knee_total_bw", "knee contact force, total (×BW)", 3],
      ["knee_dp_bw", "knee DP, compression − (×BW)", 3],
      ["knee_ap_bw", "knee AP, anterior + (×BW)", 3],
      ["knee_ml_bw", "knee ML, medial + (×BW)", 3],
      ["knee_flexion_moment_bw_mm", "external knee flexion moment (×BW·mm)", 1],
      ["patellofemoral_bw", "patellofemoral contact force, total (×BW)", 3],
      ["hip_total_bw", "hip contact force, total (×BW)", 3],
      ["ankle_total_bw", "ankle contact force, total (×BW)", 3],
      ["knee_flexion_max_deg", "peak knee flexion (deg)", 1],
      ["knee_total_time_s", "time of the peak knee force (s)", 2],
    ];
    for (const [k, label, d] of P) {
      const cells = [label, valueCell(s.peaks.left[k], d, "peak-left-" + k), valueCell(s.peaks.right[k], d, "peak-right-" + k)];
      if (ref) {
        const r = refRow[k];
        cells.push(
          !r
            ? ""
            : r.low !== undefined
              ? fmt(r.low, 1) + "–" + fmt(r.high, 1)
              : fmt(r.left, Math.min(d, 2)) + " / " + fmt(r.right, Math.min(d, 2))
        );
      }
      tb.append(row(cells));
    }
    peaks.append(tb);
    const counts = el("table", { id: "counts" }, el("caption", {}, "Frames, by how they were solved"));
    counts.append(el("thead", {}, row(["", "left", "right", "both legs"], true)));
    const cb = el("tbody");
    // In severity order, as the status plot's legend; "unsolved": no solver reached an optimum.
    const COUNTS = [
      ["solved_exact", "solved exactly"],
      ["relaxed_bounds", "activation bounds dropped"],
      ["reserve_used", "reserve moments needed"],
      ["skipped", "skipped"],
      ["unsolved", "unsolved (no optimum, no forces)"],
    ];
    for (const [k, label] of COUNTS) {
      cb.append(row([label, s.per_side.left[k], s.per_side.right[k], s[k]]));
    }
    counts.append(cb);
    box.append(el("div", { class: "tables" }, peaks, counts));
    if (ref) box.append(el("p", { id: "study-note", class: "muted" }, "The study's column: " + ref.source));
    // Peaks taken from a frame where muscles were at capacity: the sentences the CLI prints.
    const capacity = [...s.peaks.left.at_capacity, ...s.peaks.right.at_capacity];
    if (capacity.length) {
      box.append(
        el(
          "div",
          { id: "at-capacity" },
          el("h3", {}, "Peaks from frames with muscles at capacity (force = f_max)"),
          el("ul", {}, ...capacity.map((p) => el("li", {}, p.note)))
        )
      );
    }

    // The run in detail, folded: solver, residual, the parameters in force with readable names.
    const run = el("table", { id: "run-info" }, el("caption", {}, "Run"));
    const rb = el("tbody");
    rb.append(row(["frames", s.frames]));
    rb.append(row(["largest moment residual (N·m)", Number(s.max_moment_residual_nm).toExponential(2)]));
    rb.append(row(["solver", s.solver + (s.clarabel_fallbacks ? " (" + s.clarabel_fallbacks + " leg-frames handed to Clarabel)" : "")]));
    rb.append(row(["joint loads from", s.kinetics_source]));
    rb.append(row(["body weight (N)", fmt(s.body_weight_n, 1)]));
    rb.append(row(["model", s.model.name + " " + s.model.version]));
    rb.append(row(["run time in this browser (s)", fmt(s.runtime_s, 2)]));
    run.append(rb);
    const params = el("table", { id: "parameters" }, el("caption", {}, "Model parameters in force"));
    const pb = el("tbody");
    for (const [k, v] of flatten(s.model.parameters, "")) {
      const tr = row([humanKey(k), v]);
      tr.title = k; // the name in summary.json and kneeload.json
      pb.append(tr);
    }
    ["left", "right"].forEach((side, i) => {
      const sc = s.model.scale[i];
      pb.append(row([side + " scaling fallbacks", sc.fallbacks && sc.fallbacks.length ? sc.fallbacks.join("; ") : "none"]));
      pb.append(row([side + " patellar cylinder radius (mm)", fmt(s.model.wrap_radius_m[i] * 1000, 1)]));
      const lig = s.model.patella.ligament_length_m;
      if (lig) pb.append(row([side + " patellar ligament length (mm)", fmt(lig[i] * 1000, 1)]));
    });
    pb.append(row(["patellar mechanism", s.model.patella.description]));
    pb.append(row(["knee kinematics", s.model.knee.description]));
    pb.append(
      row([
        "pelvis map: hip-centre correction (mm, left / right)",
        s.model.pelvis.hip_centre_correction_mm.map((v) => fmt(v, 1)).join(" / "),
      ])
    );
    pb.append(
      row([
        "landmarks scaled with the database's marker set",
        s.model.landmarks_like_for_like.length ? s.model.landmarks_like_for_like.join(", ") : "none (bony landmarks)",
      ])
    );
    params.append(pb);
    $("run-detail-tables").replaceChildren(run, params);

    const fl = $("flagged");
    fl.replaceChildren();
    const flaggedLegFrames = s.frames * 2 - s.per_side.left.solved_exact - s.per_side.right.solved_exact;
    if (s.flagged.length) {
      const shown = s.flagged.length;
      const head =
        flaggedLegFrames + " of " + s.frames * 2 + " leg-frames flagged (" + s.frames + " frames × 2 legs)" +
        (shown < flaggedLegFrames ? "; the list shows " + shown + (shown >= 200 ? ", every unsolved one among them" : "") : "");
      const t = el("table", { id: "flagged-list" }, el("caption", {}, "Flagged frames: " + head));
      t.append(el("thead", {}, row(["frame (first = 1)", "time (s)", "side", "status", "why"], true)));
      const b = el("tbody");
      for (const f of s.flagged) b.append(row([String(f.frame + 1), fmt(f.time_s, 3), f.side, f.status, f.note]));
      t.append(b);
      fl.append(t);
      fl.append(
        el(
          "p",
          { class: "print-only", id: "flagged-print-note" },
          "The printed list shows the first 5 of " + flaggedLegFrames + " flagged leg-frames; frames.csv has every frame's status and note."
        )
      );
    } else {
      fl.append(el("p", { id: "no-flagged" }, "No flagged frames: all " + s.frames + " frames of both legs were solved exactly."));
    }
    // Input flags first and in the open: the numbers below depend on inputs that look wrong.
    const inf = $("input-flags");
    inf.replaceChildren();
    if (s.input_flags.length) {
      const head = s.input_outlier_frames
        ? `Input flags: ${s.input_outlier_frames} of ${s.frames} frames are input outliers, left out of the peaks`
        : "Input flags";
      inf.append(
        el("h3", {}, head),
        el("ul", { id: "input-flag-list" }, ...s.input_flags.map((f) => el("li", { "data-kind": f.kind }, f.message)))
      );
    }
    const wn = $("warnings");
    wn.replaceChildren();
    if (s.warnings.length)
      wn.append(el("h3", {}, "Warnings (" + s.warnings.length + ")"), el("ul", {}, ...s.warnings.map((w) => el("li", {}, w))));
    $("report-foot").textContent =
      "KneeLoad computes muscle and joint contact forces from a musculoskeletal model and static optimisation; " +
      "the numbers are model estimates, to be read with the frame status and the warnings above. " +
      "The method and its sources: the README of KneeLoad " +
      ($("version").textContent.replace("version ", "") || "") +
      ".";
  }

  function flatten(o, prefix) {
    const out = [];
    for (const [k, v] of Object.entries(o)) {
      const key = prefix ? prefix + "." + k : k;
      if (v && typeof v === "object" && !Array.isArray(v)) out.push(...flatten(v, key));
      else out.push([key, Array.isArray(v) ? v.join(", ") : String(v)]);
    }
    return out;
  }

  // ---------- exports ----------

  function setExportsEnabled(on) {
    $("export-frames").disabled = !on;
    $("export-muscles").disabled = !on;
  }

  function download(name, text, type) {
    const url = URL.createObjectURL(new Blob([text], { type }));
    const a = el("a", { href: url, download: name });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  }

  async function downloadPng(name, svg) {
    const img = new Image();
    const url = URL.createObjectURL(new Blob([svg], { type: "image/svg+xml" }));
    try {
      img.src = url;
      await img.decode();
      const scale = 2;
      const c = el("canvas", { width: img.naturalWidth * scale, height: img.naturalHeight * scale });
      const g = c.getContext("2d");
      g.fillStyle = "#fff";
      g.fillRect(0, 0, c.width, c.height);
      g.scale(scale, scale);
      g.drawImage(img, 0, 0);
      const blob = await new Promise((res) => c.toBlob(res, "image/png"));
      const purl = URL.createObjectURL(blob);
      const a = el("a", { href: purl, download: name });
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(purl), 10000);
    } catch (e) {
      showError({ detail: "the PNG could not be made in this browser (" + e + "); the SVG export works everywhere" });
    } finally {
      URL.revokeObjectURL(url);
    }
  }

  // ---------- wiring ----------

  function wire() {
    const drop = $("drop");
    drop.addEventListener("dragover", (e) => {
      e.preventDefault();
      drop.classList.add("over");
    });
    drop.addEventListener("dragleave", () => drop.classList.remove("over"));
    drop.addEventListener("drop", (e) => {
      e.preventDefault();
      drop.classList.remove("over");
      if (e.dataTransfer && e.dataTransfer.files.length) addFiles(e.dataTransfer.files);
    });
    $("file-input").addEventListener("change", (e) => {
      const input = /** @type {HTMLInputElement} */ (e.target);
      if (input.files.length) addFiles(input.files);
      input.value = "";
    });
    $("demo").addEventListener("click", () => loadDemo(false));
    $("demo-plates").addEventListener("click", () => loadDemo(true));
    $("clear").addEventListener("click", () => {
      state.files.clear();
      state.formSourceChosen = false;
      clearMessages();
      filesChanged();
      $("results").classList.add("hidden");
    });
    // Another description describes other trials: the session panel finds them again.
    $("desc-select").addEventListener("change", (e) => {
      chooseDescription(/** @type {HTMLSelectElement} */ (e.target).value);
      filesNotice();
    });
    // A form change rebuilds the description; the mapping tables are redrawn only when the chosen
    // files change (a redraw under the mouse would eat the click that caused the change).
    const FILE_FIELDS = ["f-static", "f-motion", "f-kinetics", "f-plates", "f-source"];
    $("form").addEventListener("change", (ev) => {
      const e = { target: /** @type {HTMLElement} */ (ev.target) };
      if (e.target.id === "f-source") state.formSourceChosen = true;
      if (e.target.id === "f-source" || e.target.id === "f-plates") showSource();
      showUnits();
      if (FILE_FIELDS.includes(e.target.id)) {
        const m = state.mapping;
        const fresh = initialMapping();
        if (m && !Object.keys(m.tracking).length) m.tracking = fresh.tracking;
        state.mapping = m || fresh;
        state.desc = descriptionFromForm();
        fillMapping();
      } else {
        state.desc = descriptionFromForm();
      }
      if (FILE_FIELDS.includes(e.target.id) || e.target.id === "f-force-on") detectFromData();
      if (FILE_FIELDS.includes(e.target.id)) filesNotice();
    });
    // Enter in a field of the form or the mapping runs the model (selects keep Enter for themselves).
    $("describe").addEventListener("keydown", (e) => {
      if (e.key === "Enter" && /** @type {HTMLElement} */ (e.target).tagName === "INPUT" && !e.isComposing) {
        e.preventDefault();
        runModel();
      }
    });
    // The mapping's own inputs are not part of the form: their changes stay as edited.
    $("preset").addEventListener("change", (e) => {
      if (!state.mapping) return;
      state.mapping.preset = /** @type {HTMLSelectElement} */ (e.target).value;
      mappingEdited();
      fillMapping();
    });
    $("forget-mapping").addEventListener("click", () => {
      try {
        localStorage.removeItem(MAPPING_KEY);
      } catch (e) {
        /* nothing stored */
      }
      showInfo("The remembered names are forgotten.", $("forget-mapping"));
    });
    $("run").addEventListener("click", runModel);
    $("cancel").addEventListener("click", cancelRun);
    $("download-desc").addEventListener("click", () => {
      const d = descriptionToRun();
      download("kneeload.json", d.text, "application/json");
    });
    $("export-frames").addEventListener("click", () => state.exports && download("frames.csv", state.exports.frames_csv, "text/csv"));
    $("export-muscles").addEventListener("click", () => state.exports && download("muscles.csv", state.exports.muscles_csv, "text/csv"));
    $("export-summary").addEventListener("click", () => state.result && download("summary.json", state.result.summary, "application/json"));
    $("print").addEventListener("click", () => window.print());
    setExportsEnabled(false);
  }

  // Draw the plots once on a tiny made-up series, off screen, while the worker is busy: the
  // first real plot then runs compiled code (wasm is compiled lazily, function by function) and
  // finds the text measurement warm.
  function warmUpPlots() {
    const n = 3;
    const z = () => new Float64Array(12 * n);
    const series = {
      time_s: Float64Array.of(0, 0.01, 0.02),
      jcf: [z(), z()],
      knee_flexion_deg: [new Float64Array(n), new Float64Array(n)],
      patellofemoral_bw: [new Float64Array(n), new Float64Array(n)],
      status: [new Uint8Array(n), Uint8Array.of(0, 2, 0)],
      muscles: [{ side: "left", name: "warm-up", short: "W", group: "warm-up" }],
      forces_n: new Float64Array(n),
      input_outliers: new Uint8Array(n),
    };
    const p = new wasm_bindgen.Plots(series);
    const box = el("div", { class: "warm-up" });
    box.setAttribute("aria-hidden", "true");
    box.innerHTML =
      p.jcf_svg("knee", 1000, 720, 1) +
      p.knee_flexion_svg(1000, 260) +
      p.patellofemoral_svg("cylinder", 1000, 300) +
      p.status_svg(1000, 230) +
      p.muscles_svg(Uint32Array.of(0), 1000, 340);
    document.body.append(box);
    box.getBoundingClientRect();
    box.remove();
    p.free();
  }

  async function boot() {
    wire();
    try {
      state.wasmBytes = await wasmBytes();
      startWorker();
      // The main thread's own instance draws the plots.
      state.mainReady = (async () => {
        const module = await WebAssembly.compile(state.wasmBytes);
        await wasm_bindgen({ module_or_path: module });
        const db = wasm_bindgen.database_info();
        $("version").textContent = "version " + wasm_bindgen.version();
        $("database").textContent = db.name + " " + db.version + " (" + db.muscles_per_leg + " muscles per leg)";
        $("credits").textContent = db.credits.join(" ");
        state.roles = wasm_bindgen.mapping_roles();
        warmUpPlots();
      })();
      // #demo: the worker starts making the demo child at once.
      if (location.hash === "#demo") loadDemo(false);
      await state.mainReady;
      await state.workerReady;
      perf.bootMs = performance.now();
      document.body.dataset.ready = "true";
    } catch (e) {
      showError({ kind: "internal", message: "The page could not start its model: " + (e && e.message ? e.message : e) });
    }
  }

  // ---------- panels ----------
  // The analyses' panels (www/panels/*.js, appended to this script by build-page.js) register
  // here. A panel is {runOptions(options), onResults(result, run)}, both optional:
  // `runOptions` adds its choices to the run's options (see the wasm `run`: database,
  // database_name, cost_function); `onResults` is called after every successful run with the
  // worker's result and the run's inputs {description: {text, name}, files, options}.
  const panels = [];

  function runOptions() {
    const o = {};
    for (const p of panels) if (p.runOptions) p.runOptions(o);
    return o;
  }

  // What a panel may use. The worker is the page's (one run at a time); `workerUrl` and
  // `wasmBytes` let a panel start workers of its own (the MAS pool).
  window.KneeLoadPanels = {
    register(panel) {
      panels.push(panel);
    },
    request,
    el,
    showError,
    showInfo,
    clearMessages,
    download,
    downloadPng,
    showSvg,
    workerUrl,
    wasmBytes: () => state.wasmBytes,
    mainReady: () => state.mainReady,
    plotWidth,
    filesFor: (descText) => filesObject(descText, true),
    baseName,
    isSessionText,
    updateNav,
    currentRun: () => {
      const d = descriptionToRun();
      return { description: d, files: filesObject(d.text), options: runOptions() };
    },
    state,
  };

  // The page calls kneeloadPanic only if a plot panics on the main thread.
  window.kneeloadPanic = (message) => showError({ kind: "panic", message });
  // For the tests and the bench (no patient data is exposed beyond what the page shows).
  window.kneeload = {
    perf,
    state,
    loadDemo,
    runModel,
    bench: async (repeats) => {
      const d = descriptionToRun();
      const m = await request(KNEELOAD_COMMANDS.bench, { description: d.text, name: d.name, files: filesObject(d.text), repeats });
      return { ms: m.ms, frames: state.summary ? state.summary.frames : null };
    },
    panicTest: () => request(KNEELOAD_COMMANDS.panicTest).catch((e) => {
      showError(e);
      return e;
    }),
  };
  boot();
})();
