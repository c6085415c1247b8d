//! The catalogue of bad inputs (`tests/bad_inputs/*.json`, documented in
//! `tests/bad_inputs/README.md`): each case starts from a good trial (a base), applies small
//! declarative edits in memory, runs it as the CLI would and checks the outcome. Shared by the
//! native runner (`tests/bad_inputs.rs`) and the wasm one (`tests/web_bad_inputs.rs`), which
//! differ only in where the demo files come from and in the wall-time guard.
#![allow(dead_code)] // each runner uses its own part

use kneeload::analysis::whatif::{self, WhatIf};
use kneeload::input::{MemorySource, load_trial};
use kneeload::io::{FileFormat, SignalFile, WriteOptions};
use kneeload::model::database::Database;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;

/// The catalogue files, compiled in (so that the wasm runner has them too).
pub const CATALOGUE: [(&str, &str); 5] = [
    ("readers.json", include_str!("../bad_inputs/readers.json")),
    ("description.json", include_str!("../bad_inputs/description.json")),
    ("mapping.json", include_str!("../bad_inputs/mapping.json")),
    ("whatif.json", include_str!("../bad_inputs/whatif.json")),
    ("checks.json", include_str!("../bad_inputs/checks.json")),
];

/// Motion frames the `-short` bases keep (1.5 s of the demo; the plates and the sEMG keep the
/// same time span at their 1000 Hz).
pub const SHORT_FRAMES: usize = 150;

/// The name a case's what-if file has in messages.
pub const WHATIF_FILE: &str = "whatif.json";

/// One case of the catalogue.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    pub base: String,
    #[serde(default)]
    pub edits: Vec<Edit>,
    /// A what-if (the JSON of a what-if file): the case runs the what-if path.
    #[serde(default)]
    pub whatif: Option<Value>,
    /// `pipeline` (default: `load_trial`, then `pipeline::run`) or `analyse` (then also
    /// `analysis::study`, which filters the sEMG).
    #[serde(default)]
    pub run: Option<String>,
    pub expect: Expect,
    /// Fragments the error or the flag's message must contain.
    #[serde(default)]
    pub message: Fragments,
    /// For `flag`: the flag's kind, snake_case.
    #[serde(default)]
    pub kind: Option<String>,
    /// For `ok`: frames.csv must be byte for byte the base's.
    #[serde(default)]
    pub same_as_base: bool,
    /// Free text: why the case exists.
    #[serde(default)]
    pub note: Option<String>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    Refuse,
    Flag,
    Ok,
}

/// One fragment or several.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(untagged)]
pub enum Fragments {
    #[default]
    None,
    One(String),
    Many(Vec<String>),
}

impl Fragments {
    pub fn list(&self) -> Vec<&str> {
        match self {
            Fragments::None => Vec::new(),
            Fragments::One(s) => vec![s.as_str()],
            Fragments::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

/// An edit. `file` omitted means the description. Rows and columns are 1-based, as messages
/// give them; a row's fields are split at tabs (at commas on a line without tabs).
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum Edit {
    /// Set a field of a JSON file by a path like `force_plates.plates[0].cop` (created if absent).
    SetJson {
        #[serde(default)]
        file: Option<String>,
        path: String,
        value: Value,
    },
    /// Remove a field of a JSON file.
    RemoveJson {
        #[serde(default)]
        file: Option<String>,
        path: String,
    },
    /// Set one cell.
    SetCell { file: String, row: usize, column: usize, value: String },
    /// Replace text (every occurrence, or the first `count`).
    Replace {
        #[serde(default)]
        file: Option<String>,
        from: String,
        to: String,
        #[serde(default)]
        count: Option<usize>,
    },
    /// Keep the first `fields` fields of a row (a short row, a row cut mid-way).
    CutRow { file: String, row: usize, fields: usize },
    /// Insert a line (`text`, without its line end) before `row`.
    InsertRow { file: String, row: usize, text: String },
    /// Delete `count` (default 1) rows from `row`.
    DeleteRows {
        file: String,
        row: usize,
        #[serde(default)]
        count: Option<usize>,
    },
    /// Insert a copy of `row` after it.
    DuplicateRow { file: String, row: usize },
    /// Keep the first `rows` lines (each with its line end), or the first `bytes` bytes (cut
    /// back to a character boundary).
    Truncate {
        #[serde(default)]
        file: Option<String>,
        #[serde(default)]
        rows: Option<usize>,
        #[serde(default)]
        bytes: Option<usize>,
    },
    /// Prepend a UTF-8 BOM.
    Bom {
        #[serde(default)]
        file: Option<String>,
    },
    /// Convert line ends to CRLF.
    Crlf {
        #[serde(default)]
        file: Option<String>,
    },
    /// Remove a file from the source.
    RemoveFile { file: String },
    /// Set a file's whole text.
    SetFile { file: String, text: String },
}

/// A base: the description's name and every file by name (the description among them).
#[derive(Clone, Debug)]
pub struct Base {
    pub description: String,
    pub files: BTreeMap<String, String>,
}

/// The bases a case may name.
pub const BASES: [&str; 5] = ["demo", "demo-plates", "demo-short", "demo-plates-short", "demo-trc"];

/// Every case of the catalogue, in file order, with its catalogue file's name.
pub fn cases() -> Vec<(String, Case)> {
    let mut out = Vec::new();
    for (file, text) in CATALOGUE {
        let list: Vec<Case> = serde_json::from_str(text).unwrap_or_else(|e| panic!("tests/bad_inputs/{file}: {e}"));
        out.extend(list.into_iter().map(|c| (file.to_string(), c)));
    }
    out
}

/// The first `n` data rows of a Visual3D export (5 header rows).
fn cut_v3d(text: &str, n: usize) -> String {
    text.split_inclusive('\n').take(5 + n).collect()
}

/// Build a base from the demo files (`demo(name)` gives one's text).
pub fn base(name: &str, demo: &dyn Fn(&str) -> String) -> Base {
    let names = ["static.txt", "motion.txt", "kinetics.txt", "forceplates.txt", "emg.txt"];
    let mut files: BTreeMap<String, String> = names.iter().map(|n| (n.to_string(), demo(n))).collect();
    let plates = name.starts_with("demo-plates");
    let description = if plates { "kneeload-plates.json" } else { "kneeload.json" };
    files.insert(description.to_string(), demo(description));
    if name.ends_with("-short") || name == "demo-trc" {
        for (n, rows) in [
            ("motion.txt", SHORT_FRAMES),
            ("kinetics.txt", SHORT_FRAMES),
            ("forceplates.txt", SHORT_FRAMES * 10),
            ("emg.txt", SHORT_FRAMES * 10),
        ] {
            let cut = cut_v3d(&files[n], rows);
            files.insert(n.to_string(), cut);
        }
    }
    if name == "demo-trc" {
        to_opensim(&mut files);
    }
    assert!(BASES.contains(&name), "unknown base \"{name}\" (expected one of {BASES:?})");
    Base { description: description.to_string(), files }
}

/// The short demo as OpenSim and a CSV would hold it: static.trc and motion.trc (mm, 100 Hz),
/// kinetics.mot (the v3d signals as `NAME_X` ... columns with a time column), emg.csv (a time
/// column and the channels); the description names them.
fn to_opensim(files: &mut BTreeMap<String, String>) {
    let parse = |files: &BTreeMap<String, String>, n: &str| kneeload::io::v3d::parse(&files[n], n).unwrap();
    let trc = |sf: SignalFile, name: &str| {
        let mut sf = sf;
        for s in &mut sf.signals {
            for c in &mut s.data {
                c.iter_mut().for_each(|v| *v *= 1000.0);
            }
            s.components = vec![String::new(); 3];
        }
        let sf = SignalFile {
            file: name.to_string(),
            format: FileFormat::Trc,
            rate_hz: Some(100.0),
            length_unit: Some("mm".into()),
            items: None,
            time: None,
            ..sf
        };
        kneeload::io::trc::write_with(&sf, &WriteOptions { decimals: Some(4) }).unwrap()
    };
    let st = parse(files, "static.txt");
    let mo = parse(files, "motion.txt");
    files.insert("static.trc".into(), trc(st, "static.trc"));
    files.insert("motion.trc".into(), trc(mo, "motion.trc"));
    let k = parse(files, "kinetics.txt");
    let k = SignalFile { file: "kinetics.mot".into(), format: FileFormat::Mot, rate_hz: Some(100.0), items: None, ..k };
    files.insert("kinetics.mot".into(), kneeload::io::mot::write_with(&k, &WriteOptions { decimals: Some(6) }));
    let e = parse(files, "emg.txt");
    let mut csv = String::from("time");
    for s in &e.signals {
        csv.push(',');
        csv.push_str(&s.name);
    }
    csv.push('\n');
    for i in 0..e.frames {
        csv.push_str(&format!("{:.3}", i as f64 / 1000.0));
        for s in &e.signals {
            csv.push_str(&format!(",{}", s.data[0][i]));
        }
        csv.push('\n');
    }
    files.insert("emg.csv".into(), csv);
    for n in ["static.txt", "motion.txt", "kinetics.txt", "emg.txt", "forceplates.txt"] {
        files.remove(n);
    }
    let mut d: Value = serde_json::from_str(&files["kneeload.json"]).unwrap();
    d["static"] = serde_json::json!({ "file": "static.trc", "format": "trc" });
    d["motion"] = serde_json::json!({ "file": "motion.trc", "format": "trc" });
    d["kinetics"] = serde_json::json!({ "file": "kinetics.mot", "format": "mot", "signals": "v3d" });
    d["emg"]["file"] = "emg.csv".into();
    d["emg"]["format"] = "csv".into();
    d["emg"].as_object_mut().unwrap().remove("rate_hz");
    files.insert("kneeload.json".into(), serde_json::to_string_pretty(&d).unwrap() + "\n");
}

/// `a.b[2].c` as keys and indices.
fn json_path(path: &str) -> Vec<Result<String, usize>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            out.push(Ok(key.to_string()));
        }
        for idx in rest.split('[') {
            let idx = idx.trim_end_matches(']');
            if !idx.is_empty() {
                out.push(Err(idx.parse().unwrap_or_else(|_| panic!("bad index in JSON path {path}"))));
            }
        }
    }
    out
}

fn json_edit(text: &str, path: &str, value: Option<&Value>) -> Result<String, String> {
    let mut root: Value =
        serde_json::from_str(text.trim_start_matches('\u{feff}')).map_err(|e| format!("set_json on a file that is not JSON: {e}"))?;
    let parts = json_path(path);
    let (last, head) = parts.split_last().ok_or("empty JSON path")?;
    let mut v = &mut root;
    for p in head {
        v = match p {
            Ok(k) => &mut v[k.as_str()],
            Err(i) => v.get_mut(*i).ok_or_else(|| format!("JSON path {path}: no index {i}"))?,
        };
    }
    match (last, value) {
        (Ok(k), Some(x)) => v[k.as_str()] = x.clone(),
        (Err(i), Some(x)) => *v.get_mut(*i).ok_or_else(|| format!("JSON path {path}: no index {i}"))? = x.clone(),
        (Ok(k), None) => {
            v.as_object_mut().and_then(|o| o.remove(k)).ok_or_else(|| format!("JSON path {path}: nothing to remove"))?;
        }
        (Err(i), None) => {
            let a = v.as_array_mut().ok_or_else(|| format!("JSON path {path}: not an array"))?;
            if *i >= a.len() {
                return Err(format!("JSON path {path}: no index {i}"));
            }
            a.remove(*i);
        }
    }
    Ok(serde_json::to_string_pretty(&root).unwrap())
}

/// A file's lines with their line ends.
fn lines(text: &str) -> Vec<String> {
    text.split_inclusive('\n').map(String::from).collect()
}

fn row_of(ls: &[String], row: usize, file: &str) -> Result<usize, String> {
    if row == 0 || row > ls.len() {
        return Err(format!("{file} has no row {row} (it has {})", ls.len()));
    }
    Ok(row - 1)
}

/// Apply one edit to the files (`desc` names the description).
pub fn apply(edit: &Edit, files: &mut BTreeMap<String, String>, desc: &str) -> Result<(), String> {
    let target = |f: &Option<String>| f.clone().unwrap_or_else(|| desc.to_string());
    let get = |files: &mut BTreeMap<String, String>, f: &str| files.get(f).cloned().ok_or_else(|| format!("the base has no file {f}"));
    match edit {
        Edit::SetJson { file, path, value } => {
            let f = target(file);
            let t = json_edit(&get(files, &f)?, path, Some(value))?;
            files.insert(f, t);
        }
        Edit::RemoveJson { file, path } => {
            let f = target(file);
            let t = json_edit(&get(files, &f)?, path, None)?;
            files.insert(f, t);
        }
        Edit::SetCell { file, row, column, value } => {
            let mut ls = lines(&get(files, file)?);
            let r = row_of(&ls, *row, file)?;
            let line = &ls[r];
            let (body, end) =
                line.strip_suffix("\r\n").map(|b| (b, "\r\n")).or_else(|| line.strip_suffix('\n').map(|b| (b, "\n"))).unwrap_or((line, ""));
            let sep = if body.contains('\t') { '\t' } else { ',' };
            let mut cells: Vec<String> = body.split(sep).map(String::from).collect();
            if *column == cells.len() + 1 {
                cells.push(String::new());
            }
            if *column == 0 || *column > cells.len() {
                return Err(format!("{file} row {row} has no column {column} (it has {})", cells.len()));
            }
            cells[column - 1] = value.clone();
            ls[r] = cells.join(&sep.to_string()) + end;
            files.insert(file.clone(), ls.concat());
        }
        Edit::Replace { file, from, to, count } => {
            let f = target(file);
            let t = get(files, &f)?;
            if !t.contains(from.as_str()) {
                return Err(format!("replace: {f} does not contain {from:?}"));
            }
            let t = match count {
                Some(n) => t.replacen(from.as_str(), to, *n),
                None => t.replace(from.as_str(), to),
            };
            files.insert(f, t);
        }
        Edit::CutRow { file, row, fields } => {
            let mut ls = lines(&get(files, file)?);
            let r = row_of(&ls, *row, file)?;
            let end = if ls[r].ends_with("\r\n") {
                "\r\n"
            } else if ls[r].ends_with('\n') {
                "\n"
            } else {
                ""
            };
            let body = ls[r].trim_end_matches(['\r', '\n']).to_string();
            let sep = if body.contains('\t') { '\t' } else { ',' };
            ls[r] = body.split(sep).take(*fields).collect::<Vec<_>>().join(&sep.to_string()) + end;
            files.insert(file.clone(), ls.concat());
        }
        Edit::InsertRow { file, row, text } => {
            let mut ls = lines(&get(files, file)?);
            let r = if *row == ls.len() + 1 { ls.len() } else { row_of(&ls, *row, file)? };
            let end = if ls.first().is_some_and(|l| l.ends_with("\r\n")) { "\r\n" } else { "\n" };
            ls.insert(r, format!("{text}{end}"));
            files.insert(file.clone(), ls.concat());
        }
        Edit::DeleteRows { file, row, count } => {
            let mut ls = lines(&get(files, file)?);
            let r = row_of(&ls, *row, file)?;
            let n = count.unwrap_or(1);
            if r + n > ls.len() {
                return Err(format!("{file} has no rows {row} to {}", row + n - 1));
            }
            ls.drain(r..r + n);
            files.insert(file.clone(), ls.concat());
        }
        Edit::DuplicateRow { file, row } => {
            let mut ls = lines(&get(files, file)?);
            let r = row_of(&ls, *row, file)?;
            let copy = ls[r].clone();
            ls.insert(r + 1, copy);
            files.insert(file.clone(), ls.concat());
        }
        Edit::Truncate { file, rows, bytes } => {
            let f = target(file);
            let t = get(files, &f)?;
            let t = match (rows, bytes) {
                (Some(n), None) => t.split_inclusive('\n').take(*n).collect(),
                (None, Some(b)) => {
                    let mut b = (*b).min(t.len());
                    while !t.is_char_boundary(b) {
                        b -= 1;
                    }
                    t[..b].to_string()
                }
                _ => return Err("truncate: give rows or bytes".into()),
            };
            files.insert(f, t);
        }
        Edit::Bom { file } => {
            let f = target(file);
            let t = get(files, &f)?;
            files.insert(f, format!("\u{feff}{t}"));
        }
        Edit::Crlf { file } => {
            let f = target(file);
            let t = get(files, &f)?;
            files.insert(f, t.replace("\r\n", "\n").replace('\n', "\r\n"));
        }
        Edit::RemoveFile { file } => {
            files.remove(file).ok_or_else(|| format!("remove_file: the base has no file {file}"))?;
        }
        Edit::SetFile { file, text } => {
            files.insert(file.clone(), text.clone());
        }
    }
    Ok(())
}

/// What a run gave.
#[derive(Clone, Debug)]
pub enum Got {
    /// An error, as the CLI would print it.
    Refused(String),
    /// A run: its input flags (kind, signal, message), warnings and frames.csv.
    Ran { flags: Vec<(String, String, String)>, warnings: Vec<String>, frames_csv: String },
}

impl Got {
    pub fn describe(&self) -> String {
        match self {
            Got::Refused(e) => format!("refused: {e}"),
            Got::Ran { flags, .. } if flags.is_empty() => "ran with no input flags".into(),
            Got::Ran { flags, .. } => format!("ran with input flags {flags:?}"),
        }
    }
}

/// Run the case's files as the CLI would.
pub fn run(case: &Case, base: &Base) -> Result<Got, String> {
    let mut files = base.files.clone();
    if let Some(w) = &case.whatif {
        files.insert(WHATIF_FILE.to_string(), serde_json::to_string_pretty(w).unwrap());
    }
    for e in &case.edits {
        apply(e, &mut files, &base.description).map_err(|m| format!("edit {e:?}: {m}"))?;
    }
    let desc_text = files.remove(&base.description).ok_or("the edits removed the description")?;
    let whatif_text = files.remove(WHATIF_FILE);
    let source = MemorySource { files, ..Default::default() };
    let db = Database::default_database();
    let go = || -> kneeload::Result<Got> {
        let trial = load_trial(&desc_text, &base.description, &source)?;
        let settings = trial.description.settings.clone();
        let results = match &whatif_text {
            Some(t) => {
                let w = WhatIf::from_json_for(t, WHATIF_FILE, &db)?;
                whatif::compare(&trial.with_settings(settings.clone()), &db, &w)?.modified
            }
            None => kneeload::pipeline::run(&trial.with_settings(settings.clone()), &db, Default::default())?,
        };
        match case.run.as_deref() {
            None | Some("pipeline") => {}
            Some("analyse") => {
                kneeload::analysis::study(&results, &trial.with_settings(settings.clone()))?;
            }
            Some(other) => return Err(kneeload::Error::Usage(format!("catalogue: unknown run \"{other}\""))),
        }
        let flags = results
            .input_flags
            .iter()
            .map(|f| (serde_json::to_value(f.kind).unwrap().as_str().unwrap_or_default().to_string(), f.signal.clone(), f.message.clone()))
            .collect();
        Ok(Got::Ran { flags, warnings: results.warnings.clone(), frames_csv: kneeload::report::frames_csv(&results) })
    };
    Ok(go().unwrap_or_else(|e| Got::Refused(e.to_string())))
}

/// Whether an error text locates its cause: it names one of the case's files (the description,
/// a data file, the what-if file) or a setting's path (`settings.`).
pub fn locates(error: &str, files: &[&str]) -> bool {
    files.iter().any(|f| error.contains(f)) || error.contains("settings.")
}

/// Check a case's outcome; `base_csv` is the base's frames.csv (for `same_as_base`).
pub fn check(case: &Case, base: &Base, got: &Got, base_csv: Option<&str>) -> Result<(), String> {
    let frags = case.message.list();
    match (case.expect, got) {
        (Expect::Refuse, Got::Refused(e)) => {
            if frags.is_empty() {
                return Err("a refuse case must give the message fragments (location and reason)".into());
            }
            let mut names: Vec<&str> = base.files.keys().map(String::as_str).collect();
            names.push(WHATIF_FILE);
            if !locates(e, &names) {
                return Err(format!("the error names no file or setting: {e}"));
            }
            match frags.iter().find(|f| !e.contains(**f)) {
                Some(f) => Err(format!("the error lacks {f:?}: {e}")),
                None => Ok(()),
            }
        }
        (Expect::Flag, Got::Ran { flags, .. }) => {
            let kind = case.kind.as_deref().ok_or("a flag case must give its kind")?;
            let hit = flags.iter().any(|(k, s, m)| k == kind && frags.iter().all(|f| m.contains(f) || s.contains(f)));
            if hit { Ok(()) } else { Err(format!("expected a {kind} flag with {frags:?}, got {}", got.describe())) }
        }
        (Expect::Ok, Got::Ran { flags, warnings, frames_csv }) => {
            if !flags.is_empty() {
                return Err(format!("expected no input flags, got {flags:?}"));
            }
            if !frags.is_empty() && !warnings.iter().any(|w| frags.iter().all(|f| w.contains(f))) {
                return Err(format!("expected a warning with {frags:?}, got {warnings:?}"));
            }
            if case.same_as_base && Some(frames_csv.as_str()) != base_csv {
                return Err("frames.csv differs from the base's".into());
            }
            Ok(())
        }
        (want, got) => Err(format!("expected {want:?}, got {}", got.describe())),
    }
}

/// The base's own frames.csv (the unedited run).
pub fn base_csv(base: &Base) -> Result<String, String> {
    let case = Case {
        name: "base".into(),
        base: String::new(),
        edits: Vec::new(),
        whatif: None,
        run: None,
        expect: Expect::Ok,
        message: Fragments::None,
        kind: None,
        same_as_base: false,
        note: None,
    };
    match run(&case, base)? {
        Got::Ran { frames_csv, .. } => Ok(frames_csv),
        Got::Refused(e) => Err(format!("the base itself is refused: {e}")),
    }
}
