//! A session: one subject's trials sharing the static trial, the subject, the lab, the landmark
//! names, the tracking markers and the settings, listed in one `kneeload-session.json`:
//!
//! ```json
//! {
//!   "kneeload_session": 1,
//!   "shared": { "kneeload": 1, "subject": { "mass_kg": 31.2 }, "static": { "file": "static.trc" } },
//!   "trials": [
//!     { "name": "walk01", "motion": { "file": "walk01.trc" }, "force_plates": { "file": "walk01_grf.mot" } },
//!     { "name": "walk02", "motion": { "file": "walk02.trc" }, "force_plates": { "file": "walk02_grf.mot" } }
//!   ]
//! }
//! ```
//!
//! Each trial's description is `shared` with the trial's keys laid over it (objects merged key
//! by key, so a trial's `"settings": {"cost_function": "sum_forces"}` changes that setting alone;
//! anything else replaced), then read as any description is ([`super::load_trial`]), its
//! messages naming the session file and the trial. A trial without `name` is named after its
//! motion file.

use crate::error::{Error, InputError, Result};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The session format version this build reads.
pub const SESSION_VERSION: u64 = 1;

/// The file name a session folder holds.
pub const SESSION_FILE: &str = "kneeload-session.json";

/// One trial of a session, as a description of its own.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionTrial {
    /// The trial's name (unique in the session; letters, digits, `-`, `_` and `.` only, as it
    /// names the trial's output files).
    pub name: String,
    /// The trial's whole description (JSON text).
    pub description: String,
    /// How messages name it: `kneeload-session.json, trial walk01`.
    pub label: String,
}

/// `over` laid over `base`: objects merged key by key, anything else replaced.
fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// The motion file's stem (`walk01` of `data/walk01.trc`), for a trial without a name.
fn motion_stem(trial: &Map<String, Value>) -> Option<String> {
    Some(stem(trial.get("motion")?.get("file")?.as_str()?).to_string())
}

/// Read a session file's text (`file` names it in messages) into its trials' descriptions.
pub fn parse(text: &str, file: &str) -> Result<Vec<SessionTrial>> {
    let err = |m: String| Error::Input(InputError::file(file, m));
    let v: Value = serde_json::from_str(text)
        .map_err(|e| Error::Input(InputError::cell(file, e.line(), e.column(), format!("not valid JSON: {e}"))))?;
    let Value::Object(top) = v else {
        return Err(err("a session is a JSON object with \"kneeload_session\", \"shared\" and \"trials\"".into()));
    };
    for k in top.keys() {
        if !["kneeload_session", "shared", "trials"].contains(&k.as_str()) {
            return Err(err(format!("unknown key \"{k}\" (a session has \"kneeload_session\", \"shared\" and \"trials\")")));
        }
    }
    match top.get("kneeload_session").and_then(Value::as_u64) {
        Some(SESSION_VERSION) => {}
        Some(n) => return Err(err(format!("\"kneeload_session\": {n} is not a version this build reads ({SESSION_VERSION})"))),
        None => return Err(err(format!("\"kneeload_session\" is missing or not a number; write \"kneeload_session\": {SESSION_VERSION}"))),
    }
    let shared = match top.get("shared") {
        Some(Value::Object(m)) => Value::Object(m.clone()),
        Some(_) => return Err(err(
            "\"shared\" must be an object: the description keys every trial shares (subject, lab, static, landmarks, tracking, settings)"
                .into(),
        )),
        None => Value::Object(Map::new()),
    };
    let Some(Value::Array(trials)) = top.get("trials") else {
        return Err(err("\"trials\" must be a list of the trials (each at least its \"motion\")".into()));
    };
    if trials.is_empty() {
        return Err(err("\"trials\" is empty: list at least one trial".into()));
    }
    let mut out: Vec<SessionTrial> = Vec::with_capacity(trials.len());
    for (i, t) in trials.iter().enumerate() {
        let Value::Object(t) = t else { return Err(err(format!("trials[{i}] must be an object (its \"name\", \"motion\" and kinetics)"))) };
        let name = match t.get("name") {
            Some(Value::String(s)) => s.clone(),
            Some(_) => return Err(err(format!("trials[{i}].name must be text"))),
            None => {
                motion_stem(t).ok_or_else(|| err(format!("trials[{i}] has neither a \"name\" nor a \"motion\" file to be named after")))?
            }
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) || name.starts_with('.') {
            return Err(err(format!(
                "trials[{i}].name \"{name}\" names the trial's output files: use letters, digits, '-', '_' and '.' (not first)"
            )));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(err(format!("trials[{i}]: the name \"{name}\" is used twice; each trial needs its own")));
        }
        let mut over = t.clone();
        over.remove("name");
        let mut d = shared.clone();
        merge(&mut d, &Value::Object(over));
        out.push(SessionTrial {
            label: format!("{file}, trial {name}"),
            name,
            description: serde_json::to_string_pretty(&d).expect("a JSON value"),
        });
    }
    Ok(out)
}

/// A data file the user gave, for [`from_files`]: its name and its format as detected
/// ([`crate::io::FileFormat`]'s name: `trc`, `c3d`, `mot` ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GivenFile {
    /// File name (as the description names files).
    pub name: String,
    /// Its format.
    pub format: String,
}

/// A file name without its folder.
fn base(file: &str) -> &str {
    file.rsplit(['/', '\\']).next().unwrap_or(file)
}

/// A file name's stem: no folder, no extension.
fn stem(file: &str) -> &str {
    let base = base(file);
    base.rsplit_once('.').map_or(base, |(stem, _)| stem)
}

/// Whether stem `long` names a companion of stem `short`: `short`, then a separator (not a
/// letter or digit: `walk1_grf` extends `walk1`, `walk10` does not), then more.
fn extends(long: &str, short: &str) -> bool {
    long.strip_prefix(short).and_then(|rest| rest.chars().next()).is_some_and(|c| !c.is_alphanumeric())
}

/// A file name's extension with its dot (`.mot`), or nothing.
fn extension(file: &str) -> &str {
    let base = base(file);
    base.rfind('.').map_or("", |i| &base[i..])
}

/// The session in a set of files with one trial's description, as a user drops a session folder
/// on the page: every file of the description's motion format other than the static trial is a
/// motion trial (in name order), except a file that is another's companion (its stem extends
/// another motion file's stem after a separator, as `walk02_grf` does `walk02`; `walk10` is a
/// trial of its own). Each trial is the description
/// with its motion file, and each of its kinetics, force plate and EMG files:
/// - the motion file itself when the description reads them from its motion file (a C3D);
/// - else the file named as the description's is, relative to its motion file (the
///   description's `walk01.trc` and `walk01_grf.mot` make `walk02_grf.mot` walk02's): the
///   motion's stem, the same suffix and extension;
/// - else the one file of that extension whose stem is the motion's, or extends it.
///
/// A trial with no such file, or with two, is refused with a message naming both. Trials are
/// named after their motion files (other characters than letters, digits, `-`, `_` and `.`
/// become `_`); `label` names the description in messages. Files are matched by name without
/// folder (a page has no folders); the described trial keeps its description as it is.
pub fn from_files(description: &str, label: &str, files: &[GivenFile]) -> Result<Vec<SessionTrial>> {
    let err = |m: String| Error::Input(InputError::file(label, m));
    let d: Value = serde_json::from_str(description)
        .map_err(|e| Error::Input(InputError::cell(label, e.line(), e.column(), format!("not valid JSON: {e}"))))?;
    let file_of = |key: &str| d.get(key).and_then(|v| v.get("file")).and_then(Value::as_str).map(String::from);
    let Some(motion) = file_of("motion") else {
        return Err(err("a session needs the description's \"motion\" file: its format picks the trials".into()));
    };
    // A description may name a file with a folder; the files given (dropped on a page) have none.
    let same = |a: &str, b: &str| base(a) == base(b);
    let format_of = |name: &str| files.iter().find(|f| same(&f.name, name)).map(|f| f.format.as_str());
    let Some(format) = format_of(&motion) else { return Err(err(format!("the motion file \"{motion}\" is not among the files given"))) };
    let static_file = file_of("static");
    let companions: Vec<String> = ["kinetics", "force_plates", "emg"].iter().filter_map(|k| file_of(k)).filter(|f| *f != motion).collect();
    let mut motions: Vec<&str> = files
        .iter()
        .filter(|f| {
            f.format == format && !static_file.as_ref().is_some_and(|s| same(s, &f.name)) && !companions.iter().any(|c| same(c, &f.name))
        })
        .map(|f| f.name.as_str())
        .collect();
    motions.sort_unstable();
    motions.dedup();
    let all = motions.clone();
    motions.retain(|m| !all.iter().any(|o| extends(stem(m), stem(o))));
    let mut out: Vec<SessionTrial> = Vec::with_capacity(motions.len());
    for m in motions {
        let mut name: String = stem(m).chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect();
        if name.is_empty() || name.starts_with('.') {
            name.insert(0, '_');
        }
        while out.iter().any(|t| t.name == name) {
            name.push('_');
        }
        let mut t = d.clone();
        if same(m, &motion) {
            // The described trial itself, as described.
            out.push(SessionTrial {
                label: format!("{label}, trial {name}"),
                name,
                description: serde_json::to_string_pretty(&t).expect("a JSON value"),
            });
            continue;
        }
        t["motion"]["file"] = m.into();
        for key in ["kinetics", "force_plates", "emg"] {
            let Some(given) = file_of(key) else { continue };
            let file = if given == motion {
                m.to_string()
            } else {
                let ext = extension(&given);
                let named = stem(&given).strip_prefix(stem(&motion)).map(|suffix| format!("{}{suffix}{ext}", stem(m)));
                let dir = &m[..m.len() - base(m).len()];
                match named.map(|n| format!("{dir}{n}")).filter(|n| files.iter().any(|f| same(&f.name, n))) {
                    Some(n) => n,
                    None => {
                        let hits: Vec<&str> = files
                            .iter()
                            .map(|f| f.name.as_str())
                            .filter(|f| *f != m && extension(f) == ext && (stem(f) == stem(m) || extends(stem(f), stem(m))))
                            .collect();
                        match hits.as_slice() {
                            [one] => one.to_string(),
                            [] => {
                                return Err(err(format!(
                                    "trial {name} ({m}) has no {} file: expected a {ext} file named after it, as {given} is for {motion}",
                                    key.replace('_', " ")
                                )));
                            }
                            many => {
                                return Err(err(format!(
                                    "trial {name} ({m}) has {} {} files that could be its own \
                                     ({}): keep one, or list the trials in a {SESSION_FILE}",
                                    many.len(),
                                    key.replace('_', " "),
                                    many.join(", ")
                                )));
                            }
                        }
                    }
                }
            };
            t[key]["file"] = file.into();
        }
        out.push(SessionTrial {
            label: format!("{label}, trial {name}"),
            name,
            description: serde_json::to_string_pretty(&t).expect("a JSON value"),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_lay_their_keys_over_the_shared_ones() {
        let text = concat!(
            r#"{"kneeload_session": 1,
            "shared": {"kneeload": 1, "subject": {"mass_kg": 30}, "settings": {"gravity": 9.81, "cost_function": "squared_stresses"}},
            "trials": [{"motion": {"file": "data/walk01.trc"}, "settings": {"cost_function": "sum_forces"}}, "#,
            r#"{"name": "w2", "motion": {"file": "b.trc"}}]}"#
        );
        let t = parse(text, "s.json").unwrap();
        assert_eq!(t.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["walk01", "w2"]);
        let d: Value = serde_json::from_str(&t[0].description).unwrap();
        assert_eq!(d["settings"]["cost_function"], "sum_forces");
        assert_eq!(d["settings"]["gravity"], 9.81);
        assert_eq!(d["subject"]["mass_kg"], 30);
        assert!(d.get("name").is_none());
        assert_eq!(t[1].label, "s.json, trial w2");
    }

    #[test]
    fn a_broken_session_says_what_is_wrong() {
        let e = |text: &str| parse(text, "s.json").unwrap_err().to_string();
        assert!(e(r#"{"kneeload_session": 2, "trials": []}"#).contains("\"kneeload_session\": 2 is not a version this build reads (1)"));
        assert!(e(r#"{"kneeload_session": 1, "trials": []}"#).contains("\"trials\" is empty"));
        assert!(e(r#"{"kneeload_session": 1, "trial": []}"#).contains("unknown key \"trial\""));
        assert!(e(r#"{"kneeload_session": 1, "trials": [{"name": "a"}, {"name": "a"}]}"#).contains("the name \"a\" is used twice"));
        assert!(e(r#"{"kneeload_session": 1, "trials": [{"name": "../x"}]}"#).contains("names the trial's output files"));
        assert!(e(r#"{"kneeload_session": 1, "trials": [{}]}"#).contains("trials[0] has neither a \"name\" nor a \"motion\" file"));
        assert!(e("{").contains("not valid JSON"));
    }

    fn given(names: &[(&str, &str)]) -> Vec<GivenFile> {
        names.iter().map(|(n, f)| GivenFile { name: n.to_string(), format: f.to_string() }).collect()
    }

    #[test]
    fn a_dropped_folder_of_c3d_walks_is_a_trial_per_walk() {
        let d = concat!(
            r#"{"kneeload": 1, "static": {"file": "static.c3d"}, "motion": {"file": "walk01.c3d"}, "#,
            r#""force_plates": {"file": "walk01.c3d", "format": "c3d-analog"}}"#
        );
        let files = given(&[("static.c3d", "c3d"), ("walk02.c3d", "c3d"), ("walk01.c3d", "c3d"), ("notes.txt", "v3d")]);
        let t = from_files(d, "form", &files).unwrap();
        assert_eq!(t.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["walk01", "walk02"]);
        let v: Value = serde_json::from_str(&t[1].description).unwrap();
        assert_eq!(v["motion"]["file"], "walk02.c3d");
        assert_eq!(v["force_plates"]["file"], "walk02.c3d");
        assert_eq!(v["static"]["file"], "static.c3d");
        assert_eq!(t[1].label, "form, trial walk02");
    }

    #[test]
    fn text_trials_find_their_companions_by_name() {
        let d = concat!(
            r#"{"kneeload": 1, "static": {"file": "s/static.trc"}, "motion": {"file": "s/walk1.trc"}, "#,
            r#""force_plates": {"file": "s/walk1_grf.mot"}}"#
        );
        let files = given(&[
            ("s/static.trc", "trc"),
            ("s/walk1.trc", "trc"),
            ("s/walk1_grf.mot", "mot"),
            ("s/walk2.trc", "trc"),
            ("s/walk2_grf.mot", "mot"),
            ("s/walk3 b.trc", "trc"),
            ("s/walk3 b-plates.mot", "mot"),
            ("s/walk10.trc", "trc"),
            ("s/walk10_grf.mot", "mot"),
        ]);
        let t = from_files(d, "form", &files).unwrap();
        assert_eq!(t.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["walk1", "walk10", "walk2", "walk3_b"]);
        let plates = |i: usize| serde_json::from_str::<Value>(&t[i].description).unwrap()["force_plates"]["file"].clone();
        assert_eq!(plates(0), "s/walk1_grf.mot");
        assert_eq!(plates(1), "s/walk10_grf.mot");
        assert_eq!(plates(2), "s/walk2_grf.mot");
        // Not named as walk1's is, but the one .mot named after it.
        assert_eq!(plates(3), "s/walk3 b-plates.mot");
        // A trial without its plates file, or with two, says so.
        let e = from_files(
            d,
            "form",
            &given(&[("s/static.trc", "trc"), ("s/walk1.trc", "trc"), ("s/walk1_grf.mot", "mot"), ("s/walk2.trc", "trc")]),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains(
                "trial walk2 (s/walk2.trc) has no force plates file: expected a \
                 .mot file named after it, as s/walk1_grf.mot is for s/walk1.trc"
            ),
            "{e}"
        );
        let e = from_files(
            d,
            "form",
            &given(&[
                ("s/walk1.trc", "trc"),
                ("s/walk1_grf.mot", "mot"),
                ("s/walk2.trc", "trc"),
                ("s/walk2_a.mot", "mot"),
                ("s/walk2_b.mot", "mot"),
            ]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("has 2 force plates files that could be its own (s/walk2_a.mot, s/walk2_b.mot)"), "{e}");
    }

    #[test]
    fn companions_of_the_motion_format_are_not_trials() {
        // Visual3D exports: motion and kinetics in one format; walk02_kinetics is walk02's.
        let d = concat!(
            r#"{"kneeload": 1, "static": {"file": "static.txt"}, "motion": {"file": "walk01.txt"}, "#,
            r#""kinetics": {"file": "walk01_kinetics.txt"}}"#
        );
        let files = given(&[
            ("static.txt", "v3d"),
            ("walk01.txt", "v3d"),
            ("walk01_kinetics.txt", "v3d"),
            ("walk02.txt", "v3d"),
            ("walk02_kinetics.txt", "v3d"),
        ]);
        let t = from_files(d, "form", &files).unwrap();
        assert_eq!(t.iter().map(|t| t.name.as_str()).collect::<Vec<_>>(), ["walk01", "walk02"]);
        assert_eq!(serde_json::from_str::<Value>(&t[1].description).unwrap()["kinetics"]["file"], "walk02_kinetics.txt");
    }
}
