//! Qualisys Track Manager (QTM) 3D TSV exports, tab separated.
//!
//! ```text
//! NO_OF_FRAMES      151
//! NO_OF_CAMERAS     8
//! NO_OF_MARKERS     41
//! FREQUENCY         100
//! NO_OF_ANALOG      0
//! ANALOG_FREQUENCY  0
//! DESCRIPTION       --
//! TIME_STAMP        2019-05-03, 10:26:20.123   12345.678
//! DATA_INCLUDED     3D
//! EVENT             RHS   12   0.110          (zero or more)
//! MARKER_NAMES      LASI  RASI  ...
//! TRAJECTORY_TYPES  Measured  Gap-filled ...  (QTM 2.13 and later)
//! Frame  Time  LASI X  LASI Y  LASI Z  RASI X ...   (QTM 2.13 and later; older exports have
//! 1      0.000 617.2   1055.3  170.8   639.6  ...    neither this row nor the two columns)
//! ```
//!
//! Each marker is one 3-component [`Signal`] (components `X`, `Y`, `Z`). QTM writes 3D data in
//! millimetres and states no unit, so [`SignalFile::length_unit`] is `mm`. QTM writes a marker it
//! did not see as `0.000 0.000 0.000`: a triple of exact zeros is read as a gap (`NaN`), as the
//! other readers' empty cells; a marker really at the lab origin to a thousandth of a millimetre
//! on all three axes does not occur in a gait lab. Events are kept in
//! [`SignalFile::header`] as `EVENT 1`, `EVENT 2` ... = `name<TAB>frame<TAB>time`.

use super::text::{self, Sep, TableSpec};
use super::{FileFormat, Signal, SignalFile};
use crate::error::InputError;
use std::collections::BTreeMap;

/// The first header key of every QTM TSV export (what [`FileFormat::detect`] looks for).
pub const FIRST_KEY: &str = "NO_OF_FRAMES";

/// The header keys that must be present.
const REQUIRED: [(&str, &str); 3] = [
    ("NO_OF_FRAMES", "the number of frames"),
    ("FREQUENCY", "the marker sampling rate in Hz"),
    ("MARKER_NAMES", "the marker names, one per field"),
];

/// Parse a QTM 3D TSV export. `file` names the file in messages.
///
/// The result has `rate_hz` = `FREQUENCY` (Hz), `length_unit` = `mm`, `time` = the `Time`
/// column (s; `frame / FREQUENCY` from 0 when the export has no such column), `items` = the
/// `Frame` column (1, 2, ... without it), and `header` = every header line's key and its
/// values (tab separated) as written. `NO_OF_FRAMES` and `NO_OF_MARKERS` must match the data
/// rows and `MARKER_NAMES`; `DATA_INCLUDED`, when present, must be `3D` (6DOF and skeleton
/// exports hold no marker coordinates); times must strictly increase.
pub fn parse(text: &str, file: &str) -> Result<SignalFile, InputError> {
    const EXPECTED: &str = "a Qualisys TSV export: header lines NO_OF_FRAMES, FREQUENCY, MARKER_NAMES \
                            ... (a key and its values), then one row of X Y Z per marker and frame";
    text::not_empty(text, file, EXPECTED)?;
    let mut lines = text::lines(text).peekable();
    let mut header: BTreeMap<String, String> = BTreeMap::new();
    let mut key_row: BTreeMap<String, usize> = BTreeMap::new();
    let mut names: Vec<(usize, String)> = Vec::new();
    let mut events = 0;
    let mut last_header = 0;
    // The header: `KEY<TAB>values` lines up to the column-name row (`Frame`) or the first row of
    // numbers.
    while let Some(&(no, line)) = lines.peek() {
        let fields = text::header_fields(line, Sep::Tab);
        let Some(&key) = fields.first() else {
            lines.next();
            continue;
        };
        // A number, or an empty first cell (a gap): the data begin.
        if key == "Frame" || text::value(key).is_some() {
            break;
        }
        lines.next();
        last_header = no;
        if no == 1 && key != FIRST_KEY {
            return Err(InputError::cell(
                file,
                1,
                1,
                format!(
                    "found {} where \"{FIRST_KEY}\" was expected (a Qualisys TSV \
                     export starts with NO_OF_FRAMES and the number of frames){}",
                    text::quote(key),
                    text::looks_like(text, FileFormat::Qtsv)
                ),
            ));
        }
        if !key.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_') {
            return Err(InputError::cell(
                file,
                no,
                1,
                format!(
                    "found {} in the header (expected a key such as FREQUENCY or \
                     MARKER_NAMES and its values, or the column names Frame, Time, ...)",
                    text::quote(key)
                ),
            ));
        }
        let values = &fields[1..];
        let key = if key == "EVENT" {
            events += 1;
            format!("EVENT {events}")
        } else {
            key.to_string()
        };
        if let Some(first) = key_row.insert(key.clone(), no) {
            return Err(InputError::row(
                file,
                no,
                format!("header key {} appears twice, in rows {first} and {no} (expected each once)", text::quote(&key)),
            ));
        }
        if key == "MARKER_NAMES" {
            names = values.iter().enumerate().map(|(j, n)| (j + 2, n.to_string())).collect();
        }
        header.insert(key, values.join("\t"));
    }
    for (key, what) in REQUIRED {
        if !header.contains_key(key) {
            return Err(InputError::file(file, format!("no {key} line in the header (rows 1-{last_header}; expected {what})")));
        }
    }
    let number = |key: &str, what: &str| -> Result<f64, InputError> {
        let t = header[key].split('\t').next().unwrap_or("");
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| InputError::cell(file, key_row[key], 2, format!("{key} {} is not a number (expected {what})", text::quote(t))))
    };
    let rate = number("FREQUENCY", "the marker sampling rate in Hz")?;
    if rate <= 0.0 {
        return Err(InputError::cell(file, key_row["FREQUENCY"], 2, "FREQUENCY is 0 (expected the marker sampling rate in Hz)"));
    }
    let frames = number("NO_OF_FRAMES", "the number of frames")?;
    if let Some(included) = header.get("DATA_INCLUDED")
        && included != "3D"
    {
        return Err(InputError::cell(
            file,
            key_row["DATA_INCLUDED"],
            2,
            format!(
                "DATA_INCLUDED is {} (expected 3D: export the 3D marker data \
                 from QTM; 6DOF and skeleton exports hold no marker coordinates)",
                text::quote(included)
            ),
        ));
    }
    let names_row = key_row["MARKER_NAMES"];
    if names.is_empty() {
        return Err(InputError::row(file, names_row, "MARKER_NAMES lists no markers (expected one name per field after the key)"));
    }
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    for (col, name) in &names {
        if name.is_empty() {
            return Err(InputError::cell(file, names_row, *col, "empty marker name (expected one name per field after MARKER_NAMES)"));
        }
        if let Some(first) = seen.insert(name, *col) {
            return Err(InputError::cell(
                file,
                names_row,
                *col,
                format!("marker {} appears twice, in columns {first} and {col} (expected marker names to be unique)", text::quote(name)),
            ));
        }
    }
    let markers = names.len();
    if header.contains_key("NO_OF_MARKERS") {
        let n = number("NO_OF_MARKERS", "the number of markers")?;
        if n != markers as f64 {
            return Err(InputError::cell(
                file,
                key_row["NO_OF_MARKERS"],
                2,
                format!("NO_OF_MARKERS is {n} but MARKER_NAMES (row {names_row}) names {markers} markers (expected them to agree)"),
            ));
        }
    }

    // The column-name row of QTM 2.13 and later: Frame, Time, then `NAME X`, `NAME Y`, `NAME Z`.
    let mut lead = 0;
    if let Some(&(no, line)) = lines.peek()
        && text::first_field(line) == "Frame"
    {
        lines.next();
        last_header = no;
        lead = 2;
        let fields = text::header_fields(line, Sep::Tab);
        let cell = |j: usize| fields.get(j).copied().unwrap_or("");
        if cell(1) != "Time" {
            return Err(InputError::cell(
                file,
                no,
                2,
                format!(
                    "found {} where \"Time\" was expected (the column names are Frame, Time, then X Y Z for each marker)",
                    text::quote(cell(1))
                ),
            ));
        }
        for (k, (_, name)) in names.iter().enumerate() {
            for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
                let j = 2 + 3 * k + a;
                if cell(j) != format!("{name} {axis}") {
                    return Err(InputError::cell(
                        file,
                        no,
                        j + 1,
                        format!(
                            "found {} where \"{name} {axis}\" was expected (MARKER_NAMES, row {names_row}, names marker {} {})",
                            text::quote(cell(j)),
                            k + 1,
                            text::quote(name)
                        ),
                    ));
                }
            }
        }
        if fields.len() > 2 + 3 * markers {
            return Err(InputError::cell(
                file,
                no,
                3 * markers + 3,
                format!(
                    "column {} has no marker (MARKER_NAMES names {markers} markers, up to column {})",
                    text::quote(cell(2 + 3 * markers)),
                    2 + 3 * markers
                ),
            ));
        }
    }

    let width = lead + 3 * markers;
    let layout = if lead == 2 {
        format!("Frame, Time and X Y Z for each of the {markers} markers")
    } else {
        format!("X Y Z for each of the {markers} markers")
    };
    let required: &[(usize, &str)] = if lead == 2 { &[(0, "the frame number (Frame)"), (1, "the time in s (Time)")] } else { &[] };
    let spec = TableSpec {
        file,
        width,
        sep: Sep::Tab,
        required,
        layout: &layout,
        header_end: last_header,
        decimals_of: None,
        rows_hint: text::rows_hint_in(text, width),
    };
    let mut table = text::read_table(lines, &spec)?;
    if frames != table.rows as f64 {
        return Err(InputError::cell(
            file,
            key_row["NO_OF_FRAMES"],
            2,
            format!("NO_OF_FRAMES is {frames} but the file has {}; expected them to agree", table.rows_text()),
        ));
    }
    let (items, time) = if lead == 2 {
        text::check_increasing(file, &table.columns[1], table.first_line, 2)?;
        (std::mem::take(&mut table.columns[0]), std::mem::take(&mut table.columns[1]))
    } else {
        ((1..=table.rows).map(|i| i as f64).collect(), (0..table.rows).map(|i| i as f64 / rate).collect())
    };
    let mut signals: Vec<Signal> = names
        .iter()
        .enumerate()
        .map(|(k, (_, name))| Signal {
            name: name.clone(),
            kind: None,
            folder: None,
            source: None,
            components: ["X", "Y", "Z"].map(String::from).to_vec(),
            columns: (0..3).map(|a| lead + 3 * k + a + 1).collect(),
            data: Vec::new(),
        })
        .collect();
    table.move_into(&mut signals);
    // QTM's "not seen": 0.000 on all three axes.
    for s in &mut signals {
        for i in 0..table.rows {
            if s.data.iter().all(|c| c[i] == 0.0) {
                s.data.iter_mut().for_each(|c| c[i] = f64::NAN);
            }
        }
    }
    Ok(SignalFile {
        file: file.to_string(),
        format: FileFormat::Qtsv,
        frames: table.rows,
        rate_hz: Some(rate),
        time: Some(time),
        items: Some(items),
        length_unit: Some("mm".to_string()),
        first_data_line: table.first_line,
        signals,
        header,
        events: Vec::new(),
    })
}
