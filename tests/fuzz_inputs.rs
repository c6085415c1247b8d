#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! A mutation test of every reader and JSON input (stable Rust, no cargo-fuzz): seeded mutations
//! of good files, each read as the CLI reads it, asserting that nothing panics, that every call
//! ends within a wall-time cap, and that every refusal locates its cause ([`located`]). A
//! fraction of the mutations that still read run the whole pipeline on the short demo.
//!
//! A fixed seed and a fixed number of mutations per target keep it deterministic and within CI
//! time; `KNEELOAD_FUZZ_CASES=N` runs N per target instead (and `KNEELOAD_FUZZ_SEED` another
//! seed). The counts by outcome are printed (`cargo test --test fuzz_inputs -- --nocapture`).

mod catalogue;
mod common;

use kneeload::Error;
use kneeload::analysis::whatif::WhatIf;
use kneeload::input::{MemorySource, load_trial};
use kneeload::model::database::{DEFAULT_DATABASE_JSON, Database};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Duration;

/// Mutations per target unless `KNEELOAD_FUZZ_CASES` says otherwise.
const DEFAULT_CASES: usize = 200;
/// The default seed.
const DEFAULT_SEED: u64 = 9;
/// The cap on one call (a hang, not a speed check).
const CALL_LIMIT: Duration = Duration::from_secs(60);
/// The pipeline runs on every this-many-th mutation, when it reads.
const PIPELINE_EVERY: usize = 4;

/// Cells that break readers: huge, tiny, not numbers, empty, very long.
const HOSTILE: [&str; 16] = [
    "1e308",
    "-1e308",
    "-1e100",
    "1e-320",
    "123456789012345678901234567890",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "",
    " ",
    "0x1F",
    "1,5",
    "--1",
    "\u{0}",
    "9e999",
];

/// Whether an error locates its cause. The predicate:
/// - a file's error (`Error::Input`) names one of the files given (`names`), and has a row, or
///   names a field path (its message starts with `key: `, `key.` or `key[` and has a `: `), or
///   is about the whole file (empty, no data rows, ends inside the header, no `endheader`), or
///   names one of the files in its message; or it is a file the description names and the
///   source lacks (`file not provided`, named by the description's own text);
/// - a database's error (`Error::Database`) names the file given and a JSON path;
/// - a data or setting error (`Error::Data`, `Error::Setting`) names one of the files or a
///   `settings.` path.
fn located(e: &Error, names: &[&str]) -> bool {
    const WHOLE_FILE: [&str; 5] =
        ["the file is empty", "inside the header", "the file has no data rows", "no \"endheader\" line", "nothing after \"endheader\""];
    match e {
        Error::Input(i) => {
            let head = i.message.split(": ").next().unwrap_or("");
            let key_len = head.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(head.len());
            let path = key_len > 0 && i.message.contains(": ") && (key_len == head.len() || head[key_len..].starts_with(['.', '[']));
            // A file the description names but the source lacks is located by that name.
            let missing = i.message.starts_with("file not provided (the description names it");
            (names.contains(&i.file.as_str()) || missing)
                && (i.row.is_some()
                    || path
                    || missing
                    || WHOLE_FILE.iter().any(|m| i.message.contains(m))
                    || names.iter().any(|n| i.message.contains(n)))
        }
        Error::Database { file, path, .. } => names.contains(&file.as_str()) && !path.is_empty(),
        Error::Data(m) | Error::Setting(m) => names.iter().any(|n| m.contains(n)) || m.contains("settings."),
        // Nothing here writes results, cancels, draws, reads a file by name or takes options:
        // any of these would be a fault, and an internal error is a bug.
        Error::Output { .. } | Error::Cancelled(_) | Error::Io { .. } | Error::Plot(_) | Error::Usage(_) | Error::Internal(_) => false,
    }
}

/// How a mutation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Outcome {
    Read,
    RefusedLocated,
    PipelineRan,
    PipelineRefusedLocated,
}

/// One text mutation.
fn mutate_text(text: &str, rng: &mut ChaCha8Rng) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let line_at = |rng: &mut ChaCha8Rng| rng.random_range(0..lines.len().max(1));
    match rng.random_range(0..9) {
        0 => {
            // Flip one byte to another ASCII byte (the text stays UTF-8 where it was ASCII).
            let mut b = text.as_bytes().to_vec();
            if !b.is_empty() {
                let i = rng.random_range(0..b.len());
                b[i] = rng.random_range(0x09..0x7f);
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        1 => {
            let mut cut = rng.random_range(0..=text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        2 => {
            let i = line_at(rng);
            lines.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| *l).collect()
        }
        3 => {
            let i = line_at(rng);
            lines.iter().enumerate().flat_map(|(j, l)| if j == i { vec![*l, *l] } else { vec![*l] }).collect()
        }
        4..=6 => {
            // A hostile cell (or a very long one) in a random field of a random line.
            let i = line_at(rng);
            let cell = if rng.random_range(0..8) == 0 {
                "7".repeat(rng.random_range(100..5000))
            } else {
                HOSTILE[rng.random_range(0..HOSTILE.len())].to_string()
            };
            lines
                .iter()
                .enumerate()
                .map(|(j, l)| {
                    if j != i {
                        return l.to_string();
                    }
                    let end = if l.ends_with('\n') { "\n" } else { "" };
                    let body = l.trim_end_matches('\n');
                    let sep = if body.contains('\t') {
                        "\t"
                    } else if body.contains(',') {
                        ","
                    } else {
                        " "
                    };
                    let mut cells: Vec<String> = body.split(sep).map(String::from).collect();
                    let k = rng.random_range(0..cells.len());
                    cells[k] = cell.clone();
                    cells.join(sep) + end
                })
                .collect()
        }
        7 => format!("\u{feff}{text}"),
        _ => text.replace('\n', "\r\n"),
    }
}

/// Every JSON path of a value (`a.b[2]`), with the value there.
fn paths(v: &Value, at: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if at.is_empty() { k.clone() } else { format!("{at}.{k}") };
                out.push(p.clone());
                paths(x, &p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}[{i}]");
                out.push(p.clone());
                paths(x, &p, out);
            }
        }
        _ => {}
    }
}

fn at_path<'a>(v: &'a mut Value, path: &str) -> Option<&'a mut Value> {
    let mut cur = v;
    for part in path.split('.') {
        let (key, idx) = part.split_once('[').map_or((part, None), |(k, r)| (k, Some(r)));
        if !key.is_empty() {
            cur = cur.get_mut(key)?;
        }
        if let Some(idx) = idx {
            for i in idx.split('[') {
                cur = cur.get_mut(i.trim_end_matches(']').parse::<usize>().ok()?)?;
            }
        }
    }
    Some(cur)
}

/// One JSON mutation: a key removed, a type changed, a hostile number or string; or, one time
/// in four, a text mutation.
fn mutate_json(text: &str, rng: &mut ChaCha8Rng) -> String {
    if rng.random_range(0..4) == 0 {
        return mutate_text(text, rng);
    }
    let mut v: Value = serde_json::from_str(text).expect("the seed is JSON");
    let mut all = Vec::new();
    paths(&v, "", &mut all);
    let path = &all[rng.random_range(0..all.len())];
    let hostile = [
        serde_json::json!(1e308),
        serde_json::json!(-1e100),
        serde_json::json!(-1),
        serde_json::json!(0),
        serde_json::json!(""),
        serde_json::json!("x".repeat(10_000)),
        serde_json::json!(null),
        serde_json::json!([]),
        serde_json::json!({}),
        serde_json::json!(true),
        serde_json::json!(123456789012345678u64),
    ];
    let choice = rng.random_range(0..hostile.len() + 2);
    if choice == hostile.len() {
        // Remove the key (or array element).
        let (parent, last) = match path.rfind(['.', '[']) {
            Some(i) => (&path[..i], &path[i..]),
            None => ("", path.as_str()),
        };
        let p = if parent.is_empty() { Some(&mut v) } else { at_path(&mut v, parent) };
        if let Some(p) = p {
            let last = last.trim_start_matches('.');
            match (p, last.strip_prefix('[')) {
                (Value::Array(a), Some(i)) => {
                    if let Ok(i) = i.trim_end_matches(']').parse::<usize>()
                        && i < a.len()
                    {
                        a.remove(i);
                    }
                }
                (Value::Object(m), None) => {
                    m.remove(last);
                }
                _ => {}
            }
        }
    } else if let Some(x) = at_path(&mut v, path) {
        *x = if choice == hostile.len() + 1 {
            // Change the type: numbers to strings, anything else to a number.
            match x {
                Value::Number(n) => Value::String(n.to_string()),
                _ => serde_json::json!(42),
            }
        } else {
            hostile[choice].clone()
        };
    }
    serde_json::to_string_pretty(&v).unwrap()
}

fn cases() -> usize {
    std::env::var("KNEELOAD_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(DEFAULT_CASES)
}

fn seed() -> u64 {
    std::env::var("KNEELOAD_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(DEFAULT_SEED)
}

/// Mutate `file` of `base` `n` times, load each as the CLI does, and run the pipeline on every
/// [`PIPELINE_EVERY`]-th when it reads. Returns the failures and the counts.
fn fuzz_trial(
    target: &str,
    base: &catalogue::Base,
    file: &str,
    json: bool,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> (Vec<String>, BTreeMap<Outcome, usize>) {
    let mut failures = Vec::new();
    let mut counts = BTreeMap::new();
    let db = Arc::new(Database::default_database());
    for k in 0..n {
        let text = if json { mutate_json(&base.files[file], rng) } else { mutate_text(&base.files[file], rng) };
        let mut files = base.files.clone();
        files.insert(file.to_string(), text);
        let names: Vec<String> = files.keys().cloned().collect();
        let desc = files.remove(&base.description).unwrap();
        let (desc_name, db2) = (base.description.clone(), db.clone());
        let run_pipeline = k.is_multiple_of(PIPELINE_EVERY);
        // Err((in the pipeline, error)).
        let out = common::within(CALL_LIMIT, move || -> Result<Outcome, (bool, Error)> {
            let trial = load_trial(&desc, &desc_name, &MemorySource { files, ..Default::default() }).map_err(|e| (false, e))?;
            if !run_pipeline {
                return Ok(Outcome::Read);
            }
            kneeload::pipeline::run(&trial, &db2, Default::default()).map(|_| Outcome::PipelineRan).map_err(|e| (true, e))
        });
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let outcome = match out {
            common::Guarded::Done(Ok(o)) => o,
            common::Guarded::Done(Err((in_pipeline, e))) if located(&e, &names) => {
                if in_pipeline {
                    Outcome::PipelineRefusedLocated
                } else {
                    Outcome::RefusedLocated
                }
            }
            common::Guarded::Done(Err((_, e))) => {
                failures.push(format!("{target} #{k}: the error does not locate its cause: {e:?}"));
                continue;
            }
            common::Guarded::Panicked(p) => {
                failures.push(format!("{target} #{k}: panicked: {p}"));
                continue;
            }
            common::Guarded::TimedOut => {
                failures.push(format!("{target} #{k}: did not finish within {} s", CALL_LIMIT.as_secs()));
                continue;
            }
        };
        *counts.entry(outcome).or_default() += 1;
    }
    (failures, counts)
}

/// Mutate a JSON text `n` times and read it with `read` (a database or a what-if file).
fn fuzz_json(
    target: &str,
    seed_text: &str,
    name: &'static str,
    n: usize,
    rng: &mut ChaCha8Rng,
    read: fn(&str, &str) -> kneeload::Result<()>,
) -> (Vec<String>, BTreeMap<Outcome, usize>) {
    let mut failures = Vec::new();
    let mut counts = BTreeMap::new();
    for k in 0..n {
        let text = mutate_json(seed_text, rng);
        let out = common::within(CALL_LIMIT, move || read(&text, name));
        match out {
            common::Guarded::Done(Ok(())) => *counts.entry(Outcome::Read).or_default() += 1,
            common::Guarded::Done(Err(e)) if located(&e, &[name]) => *counts.entry(Outcome::RefusedLocated).or_default() += 1,
            common::Guarded::Done(Err(e)) => failures.push(format!("{target} #{k}: the error does not locate its cause: {e:?}")),
            common::Guarded::Panicked(p) => failures.push(format!("{target} #{k}: panicked: {p}")),
            common::Guarded::TimedOut => failures.push(format!("{target} #{k}: did not finish within {} s", CALL_LIMIT.as_secs())),
        }
    }
    (failures, counts)
}

#[test]
fn mutated_inputs_never_panic_hang_or_refuse_without_a_location() {
    let demo = |n: &str| std::fs::read_to_string(common::fixture("demo-child").join(n)).unwrap();
    let short = catalogue::base("demo-short", &demo);
    let opensim = catalogue::base("demo-trc", &demo);
    let n = cases();
    let mut rng = ChaCha8Rng::seed_from_u64(seed());
    let mut failures = Vec::new();
    let mut report = Vec::new();
    let targets: [(&str, &catalogue::Base, &str, bool); 7] = [
        ("v3d (motion.txt)", &short, "motion.txt", false),
        ("v3d (static.txt)", &short, "static.txt", false),
        ("trc (motion.trc)", &opensim, "motion.trc", false),
        ("trc (static.trc)", &opensim, "static.trc", false),
        ("mot (kinetics.mot)", &opensim, "kinetics.mot", false),
        ("csv sEMG (emg.csv)", &opensim, "emg.csv", false),
        ("description (kneeload.json)", &short, "kneeload.json", true),
    ];
    for (target, base, file, json) in targets {
        let (f, c) = fuzz_trial(target, base, file, json, n, &mut rng);
        failures.extend(f);
        report.push(format!("{target}: {c:?}"));
    }
    let (f, c) =
        fuzz_json("database", DEFAULT_DATABASE_JSON, "database.json", n / 2, &mut rng, |t, name| Database::from_json(t, name).map(|_| ()));
    failures.extend(f);
    report.push(format!("database: {c:?}"));
    let whatif = serde_json::to_string_pretty(&kneeload::analysis::whatif::procedures(kneeload::anatomy::Side::Right)[0]).unwrap();
    let (f, c) = fuzz_json("what-if", &whatif, "whatif.json", n, &mut rng, |t, name| {
        WhatIf::from_json_for(t, name, &Database::default_database()).map(|_| ())
    });
    failures.extend(f);
    report.push(format!("what-if: {c:?}"));
    println!("fuzz: {n} mutations per target, seed {}; outcomes:\n  {}", seed(), report.join("\n  "));
    assert!(failures.is_empty(), "{} mutation(s) failed:\n{}", failures.len(), failures.join("\n"));
}
