//! Errors. Every input problem names where it is (file, row, column; or the JSON path in a
//! description or database file; or the landmark, muscle or frame) and what was expected.

use std::fmt;

/// A problem at a place in an input text file. Rows and columns are 1-based, as a spreadsheet
/// shows them; `None` when the problem is not tied to one row or column.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file's name as the user gave it.
    pub file: String,
    /// 1-based line number in the file.
    pub row: Option<usize>,
    /// 1-based column (field) number on that line.
    pub column: Option<usize>,
    /// What is wrong and what was expected, in plain words.
    pub message: String,
}

impl InputError {
    /// An error tied to a file only.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        InputError { file: file.to_string(), row: None, column: None, message: message.into() }
    }
    /// An error at a row of a file.
    pub fn row(file: &str, row: usize, message: impl Into<String>) -> Self {
        InputError { file: file.to_string(), row: Some(row), column: None, message: message.into() }
    }
    /// An error at a cell (row, column) of a file.
    pub fn cell(file: &str, row: usize, column: usize, message: impl Into<String>) -> Self {
        InputError { file: file.to_string(), row: Some(row), column: Some(column), message: message.into() }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(r) = self.row {
            write!(f, ", row {r}")?;
        }
        if let Some(c) = self.column {
            write!(f, ", column {c}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

/// Any failure of the library.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// A malformed or inconsistent input file (export, description).
    #[error("{0}")]
    Input(#[from] InputError),
    /// A bad field in a model database file: `path` is the JSON path (for example
    /// `muscles[3].path[1].segment`), empty when the problem is the file's (malformed JSON).
    #[error("model database {file}: {}{message}", if path.is_empty() { String::new() } else { format!("{path}: ") })]
    Database {
        /// The database file's name.
        file: String,
        /// JSON path of the first bad field; empty for the whole file.
        path: String,
        /// What was found and what was expected.
        message: String,
    },
    /// The inputs are readable but cannot be used for what was asked: a landmark a segment's
    /// axes need is missing and has no fallback, tracking markers lie on one line, plates'
    /// samples disagree, a squat analysis is asked of a walk. The message names the landmark,
    /// segment, plate, muscle, trial or frame, and what would do.
    #[error("{0}")]
    Data(String),
    /// A setting, or a study's or a what-if's choice, is outside what it accepts or asks for
    /// what the database or the data cannot give (`settings.pcsa_scaling = body_mass` with a
    /// database that has no body mass). The message names the setting and what it accepts.
    #[error("{0}")]
    Setting(String),
    /// The caller stopped the run or study (the page's Cancel, a progress callback returning
    /// `false`); the message says how far it got.
    #[error("{0}")]
    Cancelled(String),
    /// A file the command names could not be read (the operating system's reason in the
    /// message); input files the description lists are [`Error::Input`].
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file as given.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// A plot or figure cannot be drawn from what it was given (no such curve, mismatched
    /// runs, a drawing backend failure); the message names the plot.
    #[error("{0}")]
    Plot(String),
    /// A command's option or argument is outside what it accepts (`--threads 0`); the message
    /// names the option and the allowed values.
    #[error("{0}")]
    Usage(String),
    /// A failure inside KneeLoad itself (a caught panic): a bug to report, not a problem with
    /// the input.
    #[error("{0}")]
    Internal(String),
    /// A command's `--out` cannot receive its results (a file where a folder is needed, results
    /// already there without `--force`, another command's or a user's files) or could not be
    /// written; see [`crate::output`].
    #[error("--out {path}: {message}")]
    Output {
        /// `--out` as given.
        path: String,
        /// What is wrong and what to do, or the file that could not be written and why.
        message: String,
    },
}

/// Library result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A JSON file that does not fit its schema: where, and what was expected.
pub(crate) struct JsonProblem {
    /// JSON path of the first bad field (`muscles[3].pcsa_cm2`); `None` at the top level or
    /// when the JSON itself is malformed before any field.
    pub path: Option<String>,
    /// What is wrong, in plain words ([`plain_words`]), without the position.
    pub message: String,
    /// For malformed JSON, the advice that follows the position (`is it cut short?`).
    pub advice: Option<String>,
    /// 1-based line and column, when known.
    pub position: Option<(usize, usize)>,
}

impl JsonProblem {
    /// The message with the position in it (for errors that have no row and column of their
    /// own): `the file ends before the JSON is complete (line 3, column 1): is it cut short?`.
    pub fn message_with_position(&self) -> String {
        let at = self.position.map(|(l, c)| format!(" (line {l}, column {c})")).unwrap_or_default();
        match &self.advice {
            Some(a) => format!("{}{at}: {a}", self.message),
            None => format!("{}{at}", self.message),
        }
    }

    /// The problem as an input file's error: `file`, the line and column as row and column, the
    /// JSON path before the message.
    pub fn into_input_error(self, file: &str) -> InputError {
        let words = match &self.advice {
            Some(a) => format!("{}: {a}", self.message),
            None => self.message.clone(),
        };
        InputError {
            file: file.to_string(),
            row: self.position.map(|(l, _)| l),
            column: self.position.map(|(_, c)| c),
            message: match self.path {
                Some(path) => format!("{path}: {words}"),
                None => words,
            },
        }
    }
}

/// Parse `text` as `T`, reporting the first bad field by its JSON path and what is wrong in
/// plain words ([`plain_words`]). A leading UTF-8 BOM (Windows editors write one) is skipped,
/// as the data readers skip it.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> std::result::Result<T, JsonProblem> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let problem = |path: &str, inner: serde_json::Error| {
        if text.trim().is_empty() {
            return JsonProblem {
                path: None,
                message: "the file is empty (expected a JSON object, { ... })".into(),
                advice: None,
                position: None,
            };
        }
        let msg = inner.to_string();
        // serde_json appends " at line L column C"; the position is reported separately.
        let msg = match msg.rfind(" at line ") {
            Some(i) if inner.line() > 0 => &msg[..i],
            _ => msg.as_str(),
        };
        let (mut message, mut advice, field) = plain_words(inner.classify(), msg);
        // serde_json reports a valid value of the wrong kind where a name (an enum's variant) is
        // expected as "expected value", as if the JSON were malformed: say what it is instead.
        if inner.classify() == serde_json::error::Category::Syntax
            && msg == "expected value"
            && let Some(found) = value_kind_at(text, inner.line(), inner.column())
        {
            message = format!("expected a name in double quotes, found {found}");
            advice = None;
        }
        JsonProblem {
            path: json_path(path, field.as_deref()),
            message,
            advice,
            position: (inner.line() > 0).then(|| (inner.line(), inner.column().max(1))),
        }
    };
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        problem(&path, e.into_inner())
    })?;
    // Nothing but white space may follow the JSON.
    de.end().map_err(|e| problem("", e))?;
    Ok(value)
}

/// What kind of JSON value starts at 1-based `line` and `column` of `text` (a number, true or
/// false, null, a list, an object), or `None` when none does (truly malformed JSON).
fn value_kind_at(text: &str, line: usize, column: usize) -> Option<&'static str> {
    let row = text.lines().nth(line.checked_sub(1)?)?;
    // serde_json's column points at the offending character (1-based, in bytes).
    let rest = row.get(column.checked_sub(1)?..)?.trim_start();
    let kind = match rest.chars().next()? {
        '0'..='9' | '-' => "a number",
        '[' => "a list",
        '{' => "an object",
        't' if rest.starts_with("true") => "true",
        'f' if rest.starts_with("false") => "false",
        'n' if rest.starts_with("null") => "null",
        _ => return None,
    };
    Some(kind)
}

/// A JSON path as serde_path_to_error writes it, for a message: unknown trailing segments
/// (`?`) dropped, and `field` (an unknown field's own name, which the path ends with) too;
/// `None` when nothing is left (the top level: `.` or `?`).
fn json_path(path: &str, field: Option<&str>) -> Option<String> {
    let mut p = path;
    while let Some(rest) = p.strip_suffix(".?") {
        p = rest;
    }
    if let Some(f) = field {
        p = p.strip_suffix(&format!(".{f}")).unwrap_or(if p == f { "" } else { p });
    }
    (!(p.is_empty() || p == "." || p == "?")).then(|| p.to_string())
}

/// serde's and serde_json's message (without its position) in plain words: the message, the
/// advice that follows the position (malformed JSON only), and the unknown field's name (the
/// path ends with it). Data errors keep their sense in the file's words: types as "a number",
/// "a whole number", "true or false", "text", "an object", "a list"; names without backticks.
pub(crate) fn plain_words(category: serde_json::error::Category, msg: &str) -> (String, Option<String>, Option<String>) {
    use serde_json::error::Category;
    match category {
        Category::Eof => ("the file ends before the JSON is complete".into(), Some("is it cut short?".into()), None),
        Category::Syntax => ("the JSON is malformed here".into(), Some(syntax_advice(msg)), None),
        Category::Data | Category::Io => data_words(msg),
    }
}

/// What a serde_json syntax error means for someone editing the file.
fn syntax_advice(msg: &str) -> String {
    match msg {
        "expected value" => "a value was expected (a number, text in double quotes, true, false, null, an object { } or a list [ ])".into(),
        "expected `,` or `}`" => "a comma or the object's closing } was expected (is a comma missing between two fields?)".into(),
        "expected `,` or `]`" => "a comma or the list's closing ] was expected (is a comma missing between two values?)".into(),
        "expected `:`" => "a colon was expected after the field's name".into(),
        "expected ident" => "a word that is not true, false or null (text goes in double quotes)".into(),
        "key must be a string" => "a field's name in double quotes was expected (a stray comma, or a name without quotes?)".into(),
        "invalid escape" => "a backslash in text must start an escape such as \\\\ or \\n (write a Windows path with / or \\\\)".into(),
        "trailing characters" => "there is more after the end of the JSON (a second object, or a stray character?)".into(),
        "trailing comma" => "a comma before a closing } or ] (remove it)".into(),
        "invalid number" => "a malformed number".into(),
        "number out of range" => "a number too large to read".into(),
        m if m.starts_with("control character") => "a line break or tab inside text (write it as \\n or \\t)".into(),
        m => m.to_string(),
    }
}

/// A serde data error in plain words (see [`plain_words`]); a message that is none of serde's
/// (the library's own checks) is kept.
fn data_words(msg: &str) -> (String, Option<String>, Option<String>) {
    let plain = |m: String| (m, None, None);
    for kind in ["invalid type: ", "invalid value: "] {
        if let Some((found, expected)) = msg.strip_prefix(kind).and_then(|r| r.split_once(", expected ")) {
            return plain(format!("expected {}, found {}", expected_words(expected), found_words(found)));
        }
    }
    if let Some((n, expected)) = msg.strip_prefix("invalid length ").and_then(|r| r.split_once(", expected ")) {
        let n: usize = n.parse().unwrap_or(0);
        return plain(format!("expected {}, found a list of {n} value{}", expected_words(expected), if n == 1 { "" } else { "s" }));
    }
    if let Some((name, rest)) = msg.strip_prefix("unknown variant ").and_then(ticked) {
        return plain(match names(rest) {
            Some(list) => format!("\"{name}\" is not one of {}", list.replace(" or ", ", ")),
            None => format!("\"{name}\" is not allowed here"),
        });
    }
    if let Some((name, rest)) = msg.strip_prefix("unknown field ").and_then(ticked) {
        let words = match names(rest) {
            Some(list) if list.contains(", ") || list.contains(" or ") => {
                format!("\"{name}\" is not a field here; the fields are {}", list.replace(" or ", ", "))
            }
            Some(list) => format!("\"{name}\" is not a field here; the field is {list}"),
            None => format!("\"{name}\" is not a field here; there are none"),
        };
        return (words, None, Some(name.to_string()));
    }
    if let Some((name, _)) = msg.strip_prefix("missing field ").and_then(ticked) {
        return plain(format!("the field \"{name}\" is missing"));
    }
    if let Some((name, _)) = msg.strip_prefix("duplicate field ").and_then(ticked) {
        return plain(format!("the field \"{name}\" is given twice"));
    }
    plain(msg.to_string())
}

/// `` `name`rest `` -> (name, rest).
fn ticked(s: &str) -> Option<(&str, &str)> {
    let s = s.strip_prefix('`')?;
    let end = s.find('`')?;
    Some((&s[..end], &s[end + 1..]))
}

/// serde's list of allowed names after an unknown one (`, expected one of `a`, `b``,
/// `, expected `a` or `b``, `, expected `a``), without backticks (two names stay joined by
/// "or"); `None` for "there are none".
fn names(rest: &str) -> Option<String> {
    let list = rest.strip_prefix(", expected ")?;
    let list = list.strip_prefix("one of ").unwrap_or(list);
    Some(list.replace('`', ""))
}

/// What serde says was expected, in the file's words.
fn expected_words(e: &str) -> String {
    match e {
        "f32" | "f64" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "u128" | "usize" => "a whole number (0 or more)".into(),
        "i8" | "i16" | "i32" | "i64" | "i128" | "isize" => "a whole number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" | "string" | "a borrowed string" => "text".into(),
        "a character" | "char" => "a single character".into(),
        "a map" | "map" => "an object ({ ... })".into(),
        "a sequence" | "sequence" => "a list ([ ... ])".into(),
        "unit" => "null".into(),
        e if e.starts_with("struct ") => "an object ({ ... })".into(),
        e => {
            let count = e.strip_prefix("an array of length ").or_else(|| e.strip_prefix("a tuple of size "));
            match count {
                Some(n) => format!("a list of {n} values"),
                None => e.to_string(),
            }
        }
    }
}

/// What serde says was found (`serde::de::Unexpected`), in the file's words.
fn found_words(f: &str) -> String {
    let inner = |p: &str| f.strip_prefix(p).map(|r| r.trim_matches('`').to_string());
    if let Some(s) = f.strip_prefix("string ") {
        return format!("the text {s}");
    }
    if let Some(n) = inner("integer ").or_else(|| inner("floating point ")) {
        return format!("the number {n}");
    }
    if let Some(b) = inner("boolean ") {
        return b;
    }
    if let Some(c) = inner("character ") {
        return format!("the text \"{c}\"");
    }
    match f {
        "null" | "unit value" => "null".into(),
        "map" => "an object".into(),
        "sequence" => "a list".into(),
        f => f.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;
    use std::collections::BTreeMap;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Subject {
        mass_kg: f64,
        #[serde(default)]
        height_m: Option<f64>,
        #[serde(default)]
        frames: Vec<usize>,
        #[serde(default)]
        shown: Option<bool>,
        #[serde(default)]
        id: Option<String>,
        #[serde(default)]
        xyz: Option<[f64; 3]>,
        #[serde(default)]
        channels: Option<BTreeMap<String, u32>>,
    }

    #[derive(Debug, Deserialize)]
    #[serde(rename_all = "lowercase")]
    #[allow(dead_code)]
    enum Format {
        V3d,
        Trc,
        Mot,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Description {
        subject: Subject,
        #[serde(default)]
        motion: Option<Motion>,
    }

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Motion {
        format: Format,
    }

    /// The message a user sees for `text`: the path, the plain words and, for malformed JSON,
    /// the position and advice (a data error's position is the caller's to place).
    fn seen(text: &str) -> String {
        let p = parse_json::<Description>(text).expect_err(text);
        let m = if p.advice.is_some() { p.message_with_position() } else { p.message.clone() };
        match p.path {
            Some(path) => format!("{path}: {m}"),
            None => m,
        }
    }

    #[test]
    fn serde_messages_in_plain_words() {
        // (input, the plain message, serde's own words that must be gone)
        let cases: &[(&str, &str, &str)] = &[
            (r#"{"subject": {"mass_kg": "seventy"}}"#, r#"subject.mass_kg: expected a number, found the text "seventy""#, "f64"),
            (r#"{"subject": {"mass_kg": null}}"#, "subject.mass_kg: expected a number, found null", "unit"),
            (
                r#"{"subject": {"mass_kg": 35, "frames": [-1]}}"#,
                "subject.frames[0]: expected a whole number (0 or more), found the number -1",
                "usize",
            ),
            (
                r#"{"subject": {"mass_kg": 35, "frames": [1.5]}}"#,
                "subject.frames[0]: expected a whole number (0 or more), found the number 1.5",
                "floating point",
            ),
            (
                r#"{"subject": {"mass_kg": 35, "shown": "yes"}}"#,
                r#"subject.shown: expected true or false, found the text "yes""#,
                "boolean",
            ),
            (r#"{"subject": {"mass_kg": 35, "id": 5}}"#, "subject.id: expected text, found the number 5", "integer"),
            (r#"{"subject": {"mass_kg": 35, "id": true}}"#, "subject.id: expected text, found true", "boolean"),
            (
                r#"{"subject": {"mass_kg": 35, "xyz": [1, 2]}}"#,
                "subject.xyz: expected a list of 3 values, found a list of 2 values",
                "invalid length",
            ),
            (r#"{"subject": {"mass_kg": 35, "xyz": "12"}}"#, r#"subject.xyz: expected a list of 3 values, found the text "12""#, "array"),
            (
                r#"{"subject": {"mass_kg": 35, "channels": [1]}}"#,
                "subject.channels: expected an object ({ ... }), found a list",
                "sequence",
            ),
            (
                r#"{"subject": {"mass_kg": 35, "channels": {"a": "x"}}}"#,
                r#"subject.channels.a: expected a whole number (0 or more), found the text "x""#,
                "u32",
            ),
            (r#"{"subject": 5}"#, "subject: expected an object ({ ... }), found the number 5", "struct"),
            (r#"{"subject": {"height_m": 1.3}}"#, r#"subject: the field "mass_kg" is missing"#, "`"),
            (
                r#"{"subject": {"mas_kg": 35}}"#,
                r#"subject: "mas_kg" is not a field here; the fields are mass_kg, height_m, frames, shown, id, xyz, channels"#,
                "`",
            ),
            (r#"{"subject": {"mass_kg": 35}, "subjects": 1}"#, r#""subjects" is not a field here; the fields are subject, motion"#, "`"),
            (r#"{"subject": {"mass_kg": 35}, "motion": {"format": "c3d"}}"#, r#"motion.format: "c3d" is not one of v3d, trc, mot"#, "`"),
            (r#"{"subject": {"mass_kg": 35, "mass_kg": 36}}"#, r#"subject: the field "mass_kg" is given twice"#, "duplicate"),
            ("{\"subject\": {\"mass_kg\": 35}\n", "the file ends before the JSON is complete (line 2, column 1): is it cut short?", "EOF"),
            (
                "{\"subject\": {\"mass_kg\": 35,",
                "subject: the file ends before the JSON is complete (line 1, column 27): is it cut short?",
                "EOF",
            ),
            (
                "{\"subject\": {\"mass_kg\": 35}}\n}",
                "the JSON is malformed here (line 2, column 1): there is more after \
                 the end of the JSON (a second object, or a stray character?)",
                "trailing",
            ),
            (
                "{\"subject\": {\"mass_kg\": 35,}}",
                "subject: the JSON is malformed here (line 1, column 28): a comma before a closing } or ] (remove it)",
                "trailing",
            ),
            (
                "{\"subject\": {mass_kg: 35}}",
                "subject: the JSON is malformed here (line 1, column 14): a field's name \
                 in double quotes was expected (a stray comma, or a name without quotes?)",
                "key must",
            ),
            (
                "{\"subject\": {\"mass_kg\": 35 \"id\": \"a\"}}",
                "subject: the JSON is malformed here (line 1, column 28): a comma or the \
                 object's closing } was expected (is a comma missing between two fields?)",
                "`",
            ),
            (
                "{\"subject\": {\"mass_kg\": }}",
                "subject.mass_kg: the JSON is malformed here (line 1, column 25): a value was expected \
                 (a number, text in double quotes, true, false, null, an object { } or a list [ ])",
                "expected value",
            ),
            (
                "{\"subject\": {\"mass_kg\": 35, \"id\": \"C:\\data\"}}",
                "subject.id: the JSON is malformed here (line 1, column 39): a backslash in text \
                 must start an escape such as \\\\ or \\n (write a Windows path with / or \\\\)",
                "invalid escape",
            ),
            (
                "{\"subject\": {\"mass_kg\": 35, \"frames\": [1 2]}}",
                "subject.frames: the JSON is malformed here (line 1, column 42): a comma or \
                 the list's closing ] was expected (is a comma missing between two values?)",
                "`",
            ),
            (
                "{\"subject\": {\"mass_kg\": tru}}",
                "subject.mass_kg: the JSON is malformed here (line 1, column 28): a \
                 word that is not true, false or null (text goes in double quotes)",
                "ident",
            ),
            ("", "the file is empty (expected a JSON object, { ... })", "EOF"),
        ];
        let mut wrong = Vec::new();
        for (input, want, gone) in cases {
            let got = seen(input);
            // serde's own message for the case, so that the table is about real messages.
            let serde = serde_json::from_str::<Description>(input).unwrap_err().to_string();
            if got != *want || got.contains(gone) || got.contains("?:") || got.starts_with(". ") || got.starts_with("?") {
                wrong.push(format!("{input}\n  serde: {serde}\n  got:   {got}\n  want:  {want}"));
            }
        }
        assert!(wrong.is_empty(), "\n{}", wrong.join("\n"));
    }

    #[test]
    fn the_library_s_own_messages_are_kept() {
        let (m, advice, field) = data_words("expected a body mass in kg between 5 and 250, found 0.035");
        assert_eq!((m.as_str(), advice, field), ("expected a body mass in kg between 5 and 250, found 0.035", None, None));
    }

    #[test]
    fn paths_never_print_as_a_dot_or_a_question_mark() {
        assert_eq!(json_path(".", None), None);
        assert_eq!(json_path("?", None), None);
        assert_eq!(json_path("muscles[3].?", None), Some("muscles[3]".into()));
        assert_eq!(json_path("settings.sigma_max", Some("sigma_max")), Some("settings".into()));
        assert_eq!(json_path("subjects", Some("subjects")), None);
    }
}
