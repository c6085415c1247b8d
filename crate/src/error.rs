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
    /// `muscles[3].path[1].segment`).
    #[error("model database {file}: {path}: {message}")]
    Database {
        /// The database file's name.
        file: String,
        /// JSON path of the first bad field.
        path: String,
        /// What was found and what was expected.
        message: String,
    },
    /// The inputs are readable but the model cannot be built from them (for example a landmark
    /// needed for a segment frame is missing and has no fallback). The message names the
    /// landmark, segment, muscle or frame.
    #[error("{0}")]
    Model(String),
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
    /// JSON path of the first bad field (`muscles[3].pcsa_cm2`); `None` at the top level.
    pub path: Option<String>,
    /// serde's message without its trailing position.
    pub message: String,
    /// 1-based line and column, when known.
    pub position: Option<(usize, usize)>,
}

impl JsonProblem {
    /// The problem as an input file's error: `file`, the line and column as row and column, the
    /// JSON path before the message.
    pub fn into_input_error(self, file: &str) -> InputError {
        InputError {
            file: file.to_string(),
            row: self.position.map(|(l, _)| l),
            column: self.position.map(|(_, c)| c),
            message: match self.path {
                Some(path) => format!("{path}: {}", self.message),
                None => self.message,
            },
        }
    }
}

/// Parse `text` as `T`, reporting the first bad field by its JSON path.
/// A leading UTF-8 BOM (Windows editors write one) is skipped, as the data readers skip it.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> std::result::Result<T, JsonProblem> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.to_string();
        // serde_json appends " at line L column C"; the position is reported separately.
        let message = match msg.rfind(" at line ") {
            Some(i) => msg[..i].to_string(),
            None => msg,
        };
        JsonProblem {
            path: (!(path.is_empty() || path == ".")).then_some(path),
            message,
            position: (inner.line() > 0).then(|| (inner.line(), inner.column())),
        }
    })
}
