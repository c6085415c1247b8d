//! OpenSim / Motion Analysis TRC marker files, tab separated.
//!
//! ```text
//! PathFileType  4  (X/Y/Z)  walk1.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 60.00     60.00       151        41          mm     60.00         1                   151
//! Frame#    Time        R.ASIS                 L.ASIS ...
//!                       X1     Y1     Z1       X2     Y2     Z2 ...
//! (an optional blank line)
//! 1         0.000000    617.2  1055.3 170.8    639.6  1044.3 -88.9 ...
//! ```
//!
//! Each marker is one 3-component [`Signal`] (components as labelled in row 5, `X1` `Y1` `Z1`
//! ...). A missing marker is a run of empty cells (or `NaN`): a gap. Coordinates are kept in
//! the file's `Units` (`mm`, `cm` or `m`), reported in [`SignalFile::length_unit`].

use super::text::{self, Sep, TableSpec};
use super::{FileFormat, Signal, SignalFile, WriteOptions};
use crate::error::InputError;
use std::collections::BTreeMap;

/// Number of header rows before the (optional blank line and the) data.
const HEADER_ROWS: usize = 5;

/// The header fields of rows 2-3 in the order OpenSim writes them.
const STANDARD_FIELDS: [&str; 8] =
    ["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"];

/// Length units a TRC file may state.
const UNITS: [&str; 3] = ["mm", "cm", "m"];

/// Header key holding the version from row 1 (`4`).
pub const KEY_PATH_FILE_TYPE: &str = "PathFileType";
/// Header key holding the file name written in row 1 (4th field), when there is one.
pub const KEY_FILE_NAME: &str = "FileName";

/// Parse a TRC file. `file` names the file in messages.
///
/// The result has `rate_hz` = `DataRate` (Hz), `length_unit` = `Units` (lower case: `mm`, `cm`
/// or `m`; others are an error), `time` = the `Time` column (s), `items` = the `Frame#` column,
/// and `header` = every field of rows 2-3 as written plus [`KEY_PATH_FILE_TYPE`] and
/// [`KEY_FILE_NAME`] from row 1. `NumMarkers` and `NumFrames`, when present, must match the
/// marker names and the data rows. Times must strictly increase.
pub fn parse(text: &str, file: &str) -> Result<SignalFile, InputError> {
    const EXPECTED: &str =
        "a TRC file: PathFileType, the header names and values, Frame# Time and the marker names, the X Y Z labels, then one row per frame";
    text::not_empty(text, file, EXPECTED)?;
    let mut lines = text::lines(text);
    let rows = text::header_rows(&mut lines, HEADER_ROWS, file, EXPECTED)?;
    let mut header = path_file_type(&rows, text, file)?;
    let HeaderFields { rate_hz: rate, unit, num_frames, num_markers } = header_fields(&rows, file, &mut header)?;
    let mut signals = marker_names(&rows, file, num_markers)?;
    component_labels(&rows, file, &mut signals)?;
    let markers = signals.len();
    let width = 2 + 3 * markers;
    let layout = format!("Frame#, Time and 3 coordinates for each of the {markers} markers");
    let spec = TableSpec {
        file,
        width,
        sep: Sep::Tab,
        required: &[(0, "the frame number (Frame#)"), (1, "the time in s (Time)")],
        layout: &layout,
        header_end: HEADER_ROWS,
        decimals_of: None,
        rows_hint: lines.rows_hint(width),
    };
    let mut table = text::read_table(lines, &spec)?;
    if let Some((col, n)) = num_frames.filter(|&(_, n)| n != table.rows) {
        return Err(InputError::cell(
            file,
            3,
            col,
            format!("NumFrames is {n} but the file has {}; expected them to agree", table.rows_text()),
        ));
    }
    text::check_increasing(file, &table.columns[1], table.first_line, 2)?;
    table.move_into(&mut signals);
    Ok(SignalFile {
        file: file.to_string(),
        format: FileFormat::Trc,
        frames: table.rows,
        rate_hz: Some(rate),
        time: Some(std::mem::take(&mut table.columns[1])),
        items: Some(std::mem::take(&mut table.columns[0])),
        length_unit: Some(unit.to_string()),
        first_data_line: table.first_line,
        signals,
        header,
        events: Vec::new(),
    })
}

/// The cell at row `r`, column `j` (0-based) of the header rows, or "" past a row's end.
fn cell<'a>(rows: &[Vec<&'a str>], r: usize, j: usize) -> &'a str {
    rows[r].get(j).copied().unwrap_or("")
}

/// Row 1, `PathFileType 4 (X/Y/Z) <file name>`: the header keys it gives.
fn path_file_type(rows: &[Vec<&str>], text: &str, file: &str) -> Result<BTreeMap<String, String>, InputError> {
    if cell(rows, 0, 0) != "PathFileType" {
        return Err(InputError::cell(
            file,
            1,
            1,
            format!(
                "found {} where \"PathFileType\" was expected (a TRC file starts with PathFileType, 4, (X/Y/Z) and the file name){}",
                text::quote(cell(rows, 0, 0)),
                text::looks_like(text, FileFormat::Trc)
            ),
        ));
    }
    if cell(rows, 0, 1) != "4" {
        return Err(InputError::cell(
            file,
            1,
            2,
            format!(
                "PathFileType {} is not supported (expected 4, the TRC layout OpenSim and Motion Analysis write)",
                text::quote(cell(rows, 0, 1))
            ),
        ));
    }
    let mut header = BTreeMap::new();
    header.insert(KEY_PATH_FILE_TYPE.to_string(), "4".to_string());
    if !cell(rows, 0, 3).is_empty() {
        header.insert(KEY_FILE_NAME.to_string(), cell(rows, 0, 3).to_string());
    }
    Ok(header)
}

/// The header fields of rows 2-3 that the reader uses.
struct HeaderFields {
    /// DataRate, Hz.
    rate_hz: f64,
    /// Units, as the file spells the unit (one of [`UNITS`], any case).
    unit: &'static str,
    /// NumFrames and NumMarkers with their column (1-based), when given.
    num_frames: Option<(usize, usize)>,
    num_markers: Option<(usize, usize)>,
}

/// Rows 2-3: header names and their values, each name once with a value (into `header`);
/// DataRate and Units required, NumFrames and NumMarkers whole numbers when given.
fn header_fields(rows: &[Vec<&str>], file: &str, header: &mut BTreeMap<String, String>) -> Result<HeaderFields, InputError> {
    let (names, values) = (&rows[1], &rows[2]);
    if let Some(j) = values.len().checked_sub(1).filter(|&j| j >= names.len()) {
        return Err(InputError::cell(
            file,
            3,
            j + 1,
            format!(
                "value {} has no header name above it in row 2 (expected a name such as DataRate, NumFrames or Units)",
                text::quote(values[j])
            ),
        ));
    }
    let mut column_of: BTreeMap<&str, usize> = BTreeMap::new();
    for (j, &name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(InputError::cell(
                file,
                2,
                j + 1,
                "empty header name (expected names such as DataRate, NumFrames or Units, side by side)",
            ));
        }
        if let Some(first) = column_of.insert(name, j) {
            return Err(InputError::cell(
                file,
                2,
                j + 1,
                format!("header name {} appears twice, in columns {} and {} (expected each once)", text::quote(name), first + 1, j + 1),
            ));
        }
        let value = values.get(j).copied().unwrap_or("");
        if value.is_empty() {
            return Err(InputError::cell(
                file,
                3,
                j + 1,
                format!("no value for {name} (expected a value below each header name of row 2)"),
            ));
        }
        header.insert(name.to_string(), value.to_string());
    }
    let field = |name: &str| column_of.get(name).map(|&j| (j + 1, values[j]));
    let required = |name: &str, what: &str| {
        field(name).ok_or_else(|| {
            InputError::row(file, 2, format!("no {name} header (expected {what}; the header names are {})", STANDARD_FIELDS.join(", ")))
        })
    };
    let (rate_col, rate_text) = required("DataRate", "the marker sampling rate in Hz")?;
    let rate = rate_text.parse::<f64>().ok().filter(|r| r.is_finite() && *r > 0.0).ok_or_else(|| {
        InputError::cell(
            file,
            3,
            rate_col,
            format!("DataRate {} is not a positive number (expected the sampling rate in Hz)", text::quote(rate_text)),
        )
    })?;
    let (unit_col, unit_text) = required("Units", "the length unit: mm, cm or m")?;
    let unit = UNITS.iter().find(|u| u.eq_ignore_ascii_case(unit_text)).ok_or_else(|| {
        InputError::cell(file, 3, unit_col, format!("unknown length unit {} (expected mm, cm or m)", text::quote(unit_text)))
    })?;
    let count = |name: &str, what: &str| -> Result<Option<(usize, usize)>, InputError> {
        field(name)
            .map(|(col, t)| {
                t.parse::<usize>().map(|n| (col, n)).map_err(|_| {
                    InputError::cell(file, 3, col, format!("{name} {} is not a whole number (expected {what})", text::quote(t)))
                })
            })
            .transpose()
    };
    let num_frames = count("NumFrames", "the number of frames")?;
    let num_markers = count("NumMarkers", "the number of markers")?;
    Ok(HeaderFields { rate_hz: rate, unit, num_frames, num_markers })
}

/// Row 4: Frame#, Time, then a marker name every 3 columns, each once: one signal per marker
/// (its components still to be read), checked against NumMarkers when given.
fn marker_names(rows: &[Vec<&str>], file: &str, num_markers: Option<(usize, usize)>) -> Result<Vec<Signal>, InputError> {
    if cell(rows, 3, 0) != "Frame#" {
        return Err(InputError::cell(
            file,
            4,
            1,
            format!(
                "found {} where \"Frame#\" was expected (row 4 of a TRC file names the columns: Frame#, Time, then the markers)",
                text::quote(cell(rows, 3, 0))
            ),
        ));
    }
    if !cell(rows, 3, 1).eq_ignore_ascii_case("Time") {
        return Err(InputError::cell(
            file,
            4,
            2,
            format!(
                "found {} where \"Time\" was expected (row 4 of a TRC file names the columns: Frame#, Time, then the markers)",
                text::quote(cell(rows, 3, 1))
            ),
        ));
    }
    let marker_row = &rows[3];
    let markers = marker_row.len().saturating_sub(2).div_ceil(3);
    if markers == 0 {
        return Err(InputError::row(
            file,
            4,
            "no marker names after Frame# and Time (expected a marker name every 3 columns from column 3)",
        ));
    }
    let mut marker_column: BTreeMap<&str, usize> = BTreeMap::new();
    let mut signals = Vec::with_capacity(markers);
    for k in 0..markers {
        let j = 2 + 3 * k;
        for off in 1..3 {
            if !cell(rows, 3, j + off).is_empty() {
                return Err(InputError::cell(
                    file,
                    4,
                    j + off + 1,
                    format!(
                        "marker name {} is not in a marker's first column (expected a name \
                         every 3 columns: 3, 6, 9, ..., with 2 empty cells after each)",
                        text::quote(cell(rows, 3, j + off))
                    ),
                ));
            }
        }
        let name = cell(rows, 3, j);
        if name.is_empty() {
            return Err(InputError::cell(
                file,
                4,
                j + 1,
                format!("empty marker name (expected a name every 3 columns: 3, 6, 9, ...; row 4 names {markers} markers)"),
            ));
        }
        if let Some(first) = marker_column.insert(name, j) {
            return Err(InputError::cell(
                file,
                4,
                j + 1,
                format!(
                    "marker {} appears twice, in columns {} and {} (expected marker names to be unique)",
                    text::quote(name),
                    first + 1,
                    j + 1
                ),
            ));
        }
        signals.push(Signal {
            name: name.to_string(),
            kind: None,
            folder: None,
            source: None,
            components: Vec::with_capacity(3),
            columns: vec![j + 1, j + 2, j + 3],
            data: Vec::new(),
        });
    }
    if let Some((col, n)) = num_markers.filter(|&(_, n)| n != markers) {
        return Err(InputError::cell(
            file,
            3,
            col,
            format!("NumMarkers is {n} but row 4 names {markers} markers (expected them to agree)"),
        ));
    }
    Ok(signals)
}

/// Row 5: empty below Frame# and Time, then each marker's three component labels (into
/// `signals`).
fn component_labels(rows: &[Vec<&str>], file: &str, signals: &mut [Signal]) -> Result<(), InputError> {
    let markers = signals.len();
    let width = 2 + 3 * markers;
    for j in 0..2 {
        if !cell(rows, 4, j).is_empty() {
            return Err(InputError::cell(
                file,
                5,
                j + 1,
                format!(
                    "found {} where an empty cell was expected (row 5 of a TRC file holds the \
                     X Y Z labels under the marker names, and nothing under Frame# and Time)",
                    text::quote(cell(rows, 4, j))
                ),
            ));
        }
    }
    if let Some(j) = rows[4].len().checked_sub(1).filter(|&j| j >= width) {
        return Err(InputError::cell(
            file,
            5,
            j + 1,
            format!("label {} has no marker above it (row 4 names {markers} markers, up to column {width})", text::quote(cell(rows, 4, j))),
        ));
    }
    for (k, s) in signals.iter_mut().enumerate() {
        for axis in 0..3 {
            let j = 2 + 3 * k + axis;
            let label = cell(rows, 4, j);
            if label.is_empty() {
                return Err(InputError::cell(
                    file,
                    5,
                    j + 1,
                    format!(
                        "empty component label under marker {} (expected X{n}, Y{n}, Z{n} or similar labels)",
                        text::quote(&s.name),
                        n = k + 1
                    ),
                ));
            }
            s.components.push(label.to_string());
        }
    }
    Ok(())
}

/// Write a TRC file that [`parse`] reads back to the same markers, with full precision (see
/// [`write_with`]).
pub fn write(file: &SignalFile) -> Result<String, InputError> {
    write_with(file, &WriteOptions::default())
}

/// Write a TRC file (PathFileType 4, tab separated, a blank line after the header as OpenSim
/// writes it, lines ending in `\n`).
///
/// `DataRate` is `rate_hz`, `NumFrames` is `frames`, `NumMarkers` the number of signals, `Units`
/// is `length_unit`; `CameraRate`, `OrigDataRate`, `OrigDataStartFrame` and `OrigNumFrames` come
/// from `header` when there, else the rate, 1 and `frames`; other header fields follow them.
/// Row 1 names `file.file`. Frame numbers are `items` (1, 2, 3 ... when `None`), times are
/// `time` (`i / rate_hz` when `None`). Gaps and non-finite values are written as empty cells;
/// a component shorter than `frames` is padded with gaps; an empty component label is written
/// as `X1`, `Y1` ... as OpenSim numbers them.
///
/// Errors (the file cannot hold what is missing): no `rate_hz` or a rate that is not positive,
/// no `length_unit` or one other than mm, cm, m, no signals, a signal without exactly 3
/// components.
pub fn write_with(file: &SignalFile, options: &WriteOptions) -> Result<String, InputError> {
    let name = &file.file;
    let rate = file.rate_hz.filter(|r| r.is_finite() && *r > 0.0).ok_or_else(|| {
        InputError::file(name, "cannot write a TRC file without a positive sampling rate (rate_hz, written as DataRate, is missing)")
    })?;
    let unit = file.length_unit.as_deref().filter(|u| UNITS.contains(u)).ok_or_else(|| {
        InputError::file(
            name,
            format!(
                "cannot write a TRC file with length unit {:?} (expected Some(\"mm\"), Some(\"cm\") or Some(\"m\"), written as Units)",
                file.length_unit
            ),
        )
    })?;
    if file.signals.is_empty() {
        return Err(InputError::file(name, "cannot write a TRC file without markers (the file has no signals)"));
    }
    if let Some(s) = file.signals.iter().find(|s| s.components.len() != 3) {
        return Err(InputError::file(
            name,
            format!(
                "cannot write signal {} as a TRC marker: it has {} components (expected 3: X, Y, Z)",
                text::quote(&s.name),
                s.components.len()
            ),
        ));
    }

    let fmt = |v: f64| {
        let mut s = String::new();
        text::push_number(&mut s, v, None, "");
        s
    };
    let from_header = |key: &str, default: String| file.header.get(key).map_or(default, |v| text::clean(v).into_owned());
    let standard = [
        fmt(rate),
        from_header("CameraRate", fmt(rate)),
        file.frames.to_string(),
        file.signals.len().to_string(),
        unit.to_string(),
        from_header("OrigDataRate", fmt(rate)),
        from_header("OrigDataStartFrame", "1".to_string()),
        from_header("OrigNumFrames", file.frames.to_string()),
    ];
    let extra: Vec<(&String, &String)> = file
        .header
        .iter()
        .filter(|(k, _)| !STANDARD_FIELDS.contains(&k.as_str()) && *k != KEY_PATH_FILE_TYPE && *k != KEY_FILE_NAME)
        .collect();

    let columns = text::component_columns(&file.signals);
    let mut out = String::with_capacity((file.frames + 6) * (columns.len() + 2) * 12);
    out.push_str("PathFileType\t4\t(X/Y/Z)\t");
    out.push_str(&text::clean(name));
    out.push('\n');
    out.push_str(&STANDARD_FIELDS.join("\t"));
    for (k, _) in &extra {
        out.push('\t');
        out.push_str(&text::clean(k));
    }
    out.push('\n');
    out.push_str(&standard.join("\t"));
    for (_, v) in &extra {
        out.push('\t');
        out.push_str(&text::clean(v));
    }
    out.push_str("\nFrame#\tTime");
    for s in &file.signals {
        out.push('\t');
        out.push_str(&text::clean(&s.name));
        out.push_str("\t\t");
    }
    out.push_str("\n\t");
    for (k, s) in file.signals.iter().enumerate() {
        for (c, axis) in ["X", "Y", "Z"].iter().enumerate() {
            out.push('\t');
            match s.components[c].as_str() {
                "" => out.push_str(&format!("{axis}{}", k + 1)),
                label => out.push_str(&text::clean(label)),
            }
        }
    }
    out.push_str("\n\n");
    for i in 0..file.frames {
        let item = file.items.as_ref().map_or((i + 1) as f64, |it| text::sample(it, i));
        text::push_number(&mut out, item, None, "");
        out.push('\t');
        let t = file.time.as_ref().map_or(i as f64 / rate, |t| text::sample(t, i));
        text::push_number(&mut out, t, options.decimals, "");
        text::push_samples(&mut out, &columns, i, options.decimals, "");
        out.push('\n');
    }
    Ok(out)
}
