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
    let file = trial.get("motion")?.get("file")?.as_str()?;
    let base = file.rsplit(['/', '\\']).next()?;
    Some(base.rsplit_once('.').map_or(base, |(stem, _)| stem).to_string())
}

/// Read a session file's text (`file` names it in messages) into its trials' descriptions.
pub fn parse(text: &str, file: &str) -> Result<Vec<SessionTrial>> {
    let err = |m: String| Error::Input(InputError::file(file, m));
    let v: Value = serde_json::from_str(text).map_err(|e| Error::Input(InputError::cell(file, e.line(), e.column(), format!("not valid JSON: {e}"))))?;
    let Value::Object(top) = v else { return Err(err("a session is a JSON object with \"kneeload_session\", \"shared\" and \"trials\"".into())) };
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
        Some(_) => return Err(err("\"shared\" must be an object: the description keys every trial shares (subject, lab, static, landmarks, tracking, settings)".into())),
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
            None => motion_stem(t).ok_or_else(|| err(format!("trials[{i}] has neither a \"name\" nor a \"motion\" file to be named after")))?,
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) || name.starts_with('.') {
            return Err(err(format!("trials[{i}].name \"{name}\" names the trial's output files: use letters, digits, '-', '_' and '.' (not first)")));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(err(format!("trials[{i}]: the name \"{name}\" is used twice; each trial needs its own")));
        }
        let mut over = t.clone();
        over.remove("name");
        let mut d = shared.clone();
        merge(&mut d, &Value::Object(over));
        out.push(SessionTrial { label: format!("{file}, trial {name}"), name, description: serde_json::to_string_pretty(&d).expect("a JSON value") });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trials_lay_their_keys_over_the_shared_ones() {
        let text = r#"{"kneeload_session": 1,
            "shared": {"kneeload": 1, "subject": {"mass_kg": 30}, "settings": {"gravity": 9.81, "cost_function": "squared_stresses"}},
            "trials": [{"motion": {"file": "data/walk01.trc"}, "settings": {"cost_function": "sum_forces"}}, {"name": "w2", "motion": {"file": "b.trc"}}]}"#;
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
}
