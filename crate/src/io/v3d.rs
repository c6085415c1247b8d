//! Visual3D ASCII export ("Export Data to ASCII File"), tab separated.
//!
//! ```text
//! (empty)  C:\data\squat01.c3d  C:\data\squat01.c3d  C:\data\squat01.c3d  C:\data\squat01.c3d
//! (empty)  RKNEE_MOMENT         RKNEE_MOMENT         RKNEE_MOMENT         FP1
//! (empty)  LINK_MODEL_BASED     LINK_MODEL_BASED     LINK_MODEL_BASED     FORCE
//! (empty)  PROCESSED            PROCESSED            PROCESSED            ORIGINAL
//! ITEM     X                    Y                    Z                    Z
//! 1        0.12                 -3.4                 1.7e-2               651.2
//! ```
//!
//! Row 1 holds each column's source file (it may be empty), row 2 the signal name, row 3 the
//! signal type, row 4 the folder, row 5 `ITEM` and the component labels; then one row per
//! frame: the frame number, then the values. Consecutive columns sharing source file, name,
//! type and folder form one [`Signal`]. An empty cell or `NaN` is a gap. Tolerated: CRLF line
//! ends, a UTF-8 BOM, trailing tabs, blank lines at the end, an empty row 1. Values are kept in
//! the units the export used (the description states them).

use super::text::{self, Sep, TableSpec};
use super::{FileFormat, Signal, SignalFile, WriteOptions};
use crate::error::InputError;
use std::collections::{BTreeMap, HashMap};

/// Number of header rows of a Visual3D export.
const HEADER_ROWS: usize = 5;

/// What the header rows hold, for messages.
const LAYOUT: &str = "5 header rows: source files, signal names, signal types, folders, then ITEM and the component labels";

/// Parse a Visual3D ASCII export. `file` names the file in messages.
///
/// The result has `rate_hz: None` (the export does not state it; the description gives it),
/// `items` = the ITEM column, `time: None`, and `first_data_line` = 6 (the first row after the
/// header; later when blank lines follow the header). A type or folder cell left empty gives
/// `kind` / `folder` `None`; an empty source cell gives `source: None`.
pub fn parse(text: &str, file: &str) -> Result<SignalFile, InputError> {
    text::not_empty(text, file, &format!("a Visual3D ASCII export: {LAYOUT}, then one row per frame"))?;
    let mut lines = text::lines(text);
    let rows = text::header_rows(&mut lines, HEADER_ROWS, file, &format!("{LAYOUT}, then one row per frame"))?;

    let item_error = |hint: String| {
        let item = rows[4].first().copied().unwrap_or("");
        let found = if item.is_empty() { "an empty cell".to_string() } else { text::quote(item) };
        InputError::cell(file, 5, 1, format!("found {found} where \"ITEM\" was expected (a Visual3D export has {LAYOUT}){hint}"))
    };
    let item_row = rows.iter().position(|r| r.first().is_some_and(|c| c.eq_ignore_ascii_case("ITEM")));
    if let Some(r) = item_row.filter(|&r| r < 4) {
        return Err(item_error(format!(
            "; row {} starts with ITEM, so this file has {} header rows where Visual3D \
             writes 5 (the 1st, with the source files, may be empty but must be there)",
            r + 1,
            r + 1
        )));
    }
    // The first cell of rows 1-4 sits above ITEM and is empty in every Visual3D export: text
    // there means another layout (a TRC file, a CSV with a header line...).
    for (r, row) in rows.iter().enumerate().take(4) {
        if let Some(&cell) = row.first().filter(|c| !c.is_empty()) {
            return Err(InputError::cell(
                file,
                r + 1,
                1,
                format!(
                    "found {} where an empty cell was expected (the first 4 header \
                     rows of a Visual3D export start with an empty cell, above ITEM){}",
                    text::quote(cell),
                    text::looks_like(text, FileFormat::V3d)
                ),
            ));
        }
    }
    if item_row != Some(4) {
        return Err(item_error(text::looks_like(text, FileFormat::V3d)));
    }
    let width = rows[4].len();
    if width < 2 {
        return Err(InputError::row(file, 5, "no component labels after ITEM (expected one label, such as X, Y, Z or 0, per data column)"));
    }
    for (r, row) in rows.iter().enumerate().take(4) {
        if let Some((j, cell)) = row.iter().enumerate().skip(width).find(|(_, c)| !c.is_empty()) {
            return Err(InputError::cell(
                file,
                r + 1,
                j + 1,
                format!(
                    "{} lies beyond the last component label (row 5 has ITEM and {} labels, \
                     up to column {width}); the header rows must have the same width",
                    text::quote(cell),
                    width - 1
                ),
            ));
        }
    }
    let cell = |r: usize, j: usize| rows[r].get(j).copied().unwrap_or("");
    let optional = |r: usize, j: usize| Some(cell(r, j)).filter(|c| !c.is_empty());

    // Group the columns into signals.
    type Key<'a> = (Option<&'a str>, &'a str, Option<&'a str>, Option<&'a str>);
    let mut signals: Vec<Signal> = Vec::new();
    let mut last_key: Option<Key> = None;
    let mut first_column: HashMap<Key, usize> = HashMap::new();
    let mut component_column: HashMap<(usize, &str), usize> = HashMap::new();
    for j in 1..width {
        let name = cell(1, j);
        let component = cell(4, j);
        if name.is_empty() {
            return Err(InputError::cell(
                file,
                2,
                j + 1,
                format!(
                    "empty signal name (expected the name of the signal whose component \
                     {} is in column {}; the header rows must have the same width)",
                    text::quote(component),
                    j + 1
                ),
            ));
        }
        if component.is_empty() {
            return Err(InputError::cell(
                file,
                5,
                j + 1,
                format!("empty component label below signal {} (expected a label such as X, Y, Z or 0)", text::quote(name)),
            ));
        }
        let key: Key = (optional(0, j), name, optional(2, j), optional(3, j));
        if last_key != Some(key) {
            if let Some(&first) = first_column.get(&key) {
                return Err(InputError::cell(
                    file,
                    2,
                    j + 1,
                    format!(
                        "signal {} repeats the signal that starts in column {} (expected each signal once, its columns side by side)",
                        describe(&key),
                        first + 1
                    ),
                ));
            }
            first_column.insert(key, j);
            last_key = Some(key);
            signals.push(Signal {
                name: name.to_string(),
                kind: key.2.map(str::to_string),
                folder: key.3.map(str::to_string),
                source: key.0.map(str::to_string),
                components: Vec::new(),
                columns: Vec::new(),
                data: Vec::new(),
            });
        }
        let s = signals.len() - 1;
        if let Some(&other) = component_column.get(&(s, component)) {
            return Err(InputError::cell(
                file,
                5,
                j + 1,
                format!(
                    "component {} of signal {} appears twice, in columns {} and {} (expected each component once per signal)",
                    text::quote(component),
                    describe(&key),
                    other + 1,
                    j + 1
                ),
            ));
        }
        component_column.insert((s, component), j);
        signals[s].components.push(component.to_string());
        signals[s].columns.push(j + 1);
    }

    let layout = format!("ITEM and {} data columns, as in the header", width - 1);
    let spec = TableSpec {
        file,
        width,
        sep: Sep::Tab,
        required: &[(0, "the frame number (ITEM)")],
        layout: &layout,
        header_end: HEADER_ROWS,
        decimals_of: None,
        rows_hint: lines.rows_hint(width),
    };
    let mut table = text::read_table(lines, &spec)?;
    table.move_into(&mut signals);
    Ok(SignalFile {
        file: file.to_string(),
        format: FileFormat::V3d,
        frames: table.rows,
        rate_hz: None,
        time: None,
        items: Some(std::mem::take(&mut table.columns[0])),
        length_unit: None,
        first_data_line: table.first_line,
        signals,
        header: BTreeMap::new(),
        events: Vec::new(),
    })
}

/// `"RKNEE_MOMENT" (LINK_MODEL_BASED, PROCESSED, from C:\data\squat01.c3d)`, for messages.
fn describe(key: &(Option<&str>, &str, Option<&str>, Option<&str>)) -> String {
    let mut parts: Vec<String> = [key.2, key.3].iter().flatten().map(|s| s.to_string()).collect();
    if let Some(src) = key.0 {
        parts.push(format!("from {src}"));
    }
    if parts.is_empty() { text::quote(key.1) } else { format!("{} ({})", text::quote(key.1), parts.join(", ")) }
}

/// Write a Visual3D ASCII export that [`parse`] reads back to the same signals, with full
/// precision (see [`write_with`]).
pub fn write(file: &SignalFile) -> String {
    write_with(file, &WriteOptions::default())
}

/// Write a Visual3D ASCII export: the 5 header rows from each signal's `source`, `name`, `kind`,
/// `folder` and `components` (`None` written as an empty cell; tabs and line breaks in names
/// become spaces), then `frames` rows of ITEM (`items`, or 1, 2, 3 ... when `None`) and values.
/// Gaps (and any non-finite value) are written as `NaN`; a component shorter than `frames` is
/// padded with gaps. `Signal::columns` is not used: columns follow the signal order. Lines end
/// in `\n`. Two adjacent signals with the same source, name, type and folder would read back
/// as one signal.
pub fn write_with(file: &SignalFile, options: &WriteOptions) -> String {
    let columns = text::component_columns(&file.signals);
    let mut out = String::with_capacity((file.frames + 5) * (columns.len() + 1) * 12);
    // One header row: `first`, then a signal's field once per component.
    let header_row = |out: &mut String, first: &str, field: &dyn Fn(&Signal, usize) -> Option<&str>| {
        out.push_str(first);
        for s in &file.signals {
            for c in 0..s.components.len() {
                out.push('\t');
                out.push_str(&text::clean(field(s, c).unwrap_or("")));
            }
        }
        out.push('\n');
    };
    header_row(&mut out, "", &|s, _| s.source.as_deref());
    header_row(&mut out, "", &|s, _| Some(&s.name));
    header_row(&mut out, "", &|s, _| s.kind.as_deref());
    header_row(&mut out, "", &|s, _| s.folder.as_deref());
    header_row(&mut out, "ITEM", &|s, c| Some(&s.components[c]));
    for i in 0..file.frames {
        let item = file.items.as_ref().map_or((i + 1) as f64, |it| text::sample(it, i));
        text::push_number(&mut out, item, None, "NaN");
        text::push_samples(&mut out, &columns, i, options.decimals, "NaN");
        out.push('\n');
    }
    out
}
