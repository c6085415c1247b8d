//! OpenSim MOT and STO tables (storage version 1, the OpenSim 4 style and the older SIMM
//! style header).
//!
//! ```text
//! subject01_walk1_grf.mot          <- optional name line
//! version=1                        <- key=value header lines
//! nRows=1501
//! nColumns=19
//! inDegrees=yes
//! endheader
//! time   ground_force_vx   ground_force_vy ...
//! 0      101.5119767       745.4661142 ...
//! ```
//!
//! Every column except `time` becomes a scalar [`Signal`] named by its column; the `time`
//! column (any case) fills [`SignalFile::time`]. Fields are separated by tabs (OpenSim pads the
//! numbers with spaces) or, on a line without tabs, by spaces. Free-text header lines (OpenSim's
//! "Units are S.I. units ...") are skipped. Values are kept as written (degrees stay degrees).

use super::text::{self, Sep, TableSpec};
use super::{FileFormat, Signal, SignalFile, WriteOptions};
use crate::error::InputError;
use std::collections::BTreeMap;

/// Header key of the name line (the first line when it is not `key=value`; `name X` in the
/// SIMM style).
pub const KEY_NAME: &str = "name";

/// SIMM-style header lines `datacolumns 19`, `datarows 9009`, `range 0 15.01`: kept in
/// `header` under these keys; `datacolumns` and `datarows` are checked like `nColumns` and
/// `nRows`.
const SIMM_KEYS: [&str; 3] = ["datacolumns", "datarows", "range"];

/// Header keys the writer computes itself rather than copying from `header`.
const COMPUTED_KEYS: [&str; 6] = ["name", "version", "nRows", "nColumns", "datarows", "datacolumns"];

/// Parse a MOT or STO file. `file` names the file in messages.
///
/// The result has `header` = the `key=value` lines (values trimmed), the name line under
/// [`KEY_NAME`] and SIMM-style `datarows` / `datacolumns` / `range` lines; `time` = the time
/// column (s), `None` when the file has none; `rate_hz` = the rate of the time column (Hz) when
/// it is uniformly spaced within the precision it is printed with (times printed to 4 decimals
/// at 600 Hz, 0, 0.0017, 0.0033 ..., count as uniform), the roundest rate that precision allows
/// (600, not 600.0000000003), else `None`; `items: None`; `length_unit: None`.
/// `nRows`/`datarows` and `nColumns`/`datacolumns` (time included) must match the table; times
/// must strictly increase.
pub fn parse(text: &str, file: &str) -> Result<SignalFile, InputError> {
    const EXPECTED: &str =
        "an OpenSim MOT/STO file: header lines, a line \"endheader\", the column names, then one row of numbers per time";
    text::not_empty(text, file, EXPECTED)?;
    let mut lines = text::lines(text);
    let mut header: BTreeMap<String, String> = BTreeMap::new();
    let mut header_row: BTreeMap<String, usize> = BTreeMap::new();
    let mut end = None;
    for (no, line) in lines.by_ref() {
        let line = line.trim();
        if line.eq_ignore_ascii_case("endheader") {
            end = Some(no);
            break;
        }
        let (key, value) = if let Some((k, v)) = line.split_once('=') {
            (k.trim(), v.trim())
        } else {
            let (word, rest) = line.split_once(char::is_whitespace).map_or((line, ""), |(w, r)| (w, r.trim()));
            if no == 1 && word == KEY_NAME && !rest.is_empty() {
                (KEY_NAME, rest)
            } else if no == 1 && !line.is_empty() {
                (KEY_NAME, line)
            } else if SIMM_KEYS.contains(&word) {
                (word, rest)
            } else {
                continue; // free text or a blank line
            }
        };
        if key.is_empty() {
            continue;
        }
        if let Some(first) = header_row.insert(key.to_string(), no) {
            return Err(InputError::row(
                file,
                no,
                format!("header key {} appears twice, in rows {first} and {no} (expected each key once)", text::quote(key)),
            ));
        }
        header.insert(key.to_string(), value.to_string());
    }
    let Some(end) = end else {
        return Err(InputError::file(
            file,
            format!("no \"endheader\" line (expected {EXPECTED}){}", text::looks_like(text, FileFormat::Mot)),
        ));
    };

    // Column names.
    let Some((names_row, names_line)) = lines.by_ref().find(|(_, l)| !text::is_blank(l)) else {
        return Err(InputError::file(
            file,
            format!("nothing after \"endheader\" in row {end} (expected the column names, then the numbers)"),
        ));
    };
    let names = text::header_fields(names_line, Sep::TabOrSpace);
    let mut column_of: BTreeMap<&str, usize> = BTreeMap::new();
    let mut time_col: Option<usize> = None;
    for (j, &name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(InputError::cell(file, names_row, j + 1, "empty column name (expected a name for every column)"));
        }
        if text::value(name).is_some() {
            return Err(InputError::cell(
                file,
                names_row,
                j + 1,
                format!(
                    "found the number {} where a column name was expected (the row after \"endheader\" names the columns)",
                    text::quote(name)
                ),
            ));
        }
        let is_time = name.eq_ignore_ascii_case("time");
        let previous = if is_time { time_col.replace(j) } else { column_of.insert(name, j) };
        if let Some(first) = previous {
            return Err(InputError::cell(
                file,
                names_row,
                j + 1,
                format!(
                    "column name {} appears twice, in columns {} and {} (expected unique column names)",
                    text::quote(name),
                    first + 1,
                    j + 1
                ),
            ));
        }
    }
    let width = names.len();
    for key in ["nColumns", "datacolumns"] {
        if let Some((row, n)) = declared_count(file, &header, &header_row, key)?.filter(|&(_, n)| n != width) {
            return Err(InputError::cell(
                file,
                row,
                1,
                format!("{key} is {n} but the column-name row (row {names_row}) has {width} columns (expected them to agree)"),
            ));
        }
    }

    let mut signals: Vec<Signal> = names
        .iter()
        .enumerate()
        .filter(|&(j, _)| Some(j) != time_col)
        .map(|(j, &name)| Signal {
            name: name.to_string(),
            kind: None,
            folder: None,
            source: None,
            components: vec![name.to_string()],
            columns: vec![j + 1],
            data: Vec::new(),
        })
        .collect();

    let layout = format!("{width} columns, as named in row {names_row}");
    let required = time_col.map(|j| [(j, "the time in s")]);
    let spec = TableSpec {
        file,
        width,
        sep: Sep::TabOrSpace,
        required: required.as_ref().map_or(&[], |r| r.as_slice()),
        layout: &layout,
        header_end: names_row,
        decimals_of: time_col,
        rows_hint: lines.rows_hint(width),
    };
    let mut table = text::read_table(lines, &spec)?;
    for key in ["nRows", "datarows"] {
        if let Some((row, n)) = declared_count(file, &header, &header_row, key)?.filter(|&(_, n)| n != table.rows) {
            return Err(InputError::cell(
                file,
                row,
                1,
                format!("{key} is {n} but the file has {}; expected them to agree", table.rows_text()),
            ));
        }
    }
    let time = match time_col {
        Some(j) => {
            text::check_increasing(file, &table.columns[j], table.first_line, j + 1)?;
            Some(std::mem::take(&mut table.columns[j]))
        }
        None => None,
    };
    table.move_into(&mut signals);
    Ok(SignalFile {
        file: file.to_string(),
        format: FileFormat::Mot,
        frames: table.rows,
        rate_hz: time.as_deref().and_then(|t| uniform_rate(t, table.max_decimals)),
        time,
        items: None,
        length_unit: None,
        first_data_line: table.first_line,
        signals,
        header,
        events: Vec::new(),
    })
}

/// A header count (`nRows=1501`): its row and value, `None` when the header lacks it.
fn declared_count(
    file: &str,
    header: &BTreeMap<String, String>,
    header_row: &BTreeMap<String, usize>,
    key: &str,
) -> Result<Option<(usize, usize)>, InputError> {
    let (Some(text), Some(&row)) = (header.get(key), header_row.get(key)) else { return Ok(None) };
    text.parse::<usize>()
        .map(|n| Some((row, n)))
        .map_err(|_| InputError::cell(file, row, 1, format!("{key} {} is not a whole number (expected a count)", text::quote(text))))
}

/// The sampling rate (Hz) of uniformly spaced times whose text has `decimals` decimals, `None`
/// when they are not uniform or there are fewer than 2.
///
/// Files print times rounded (OpenSim's example GRF: 4 decimals at 600 Hz, so the steps
/// alternate 0.0017 and 0.0016 s; its SIMM-style twin pads the same values to 8 decimals), each
/// off by up to `h`: half the last decimal that carries information (the fewer of the printed
/// decimals and those the values need), but at most a tenth of a step, so that a dropped or
/// doubled frame always shows. Times `t_i` fit a rate `r` when some offset puts every
/// `t_i - i / r` within `h` of it, that is when those residuals span at most `2h`.
///
/// The rate is `(n - 1) / (t_last - t_first)`, known to within `2h` of the span; the roundest
/// rate within that band that fits is reported (a lab sets 600 Hz, not 600.0000000003 or, from
/// 3 samples, 606). When none fits, the estimate itself, whose step may be off by `2h / span`
/// so that its residuals may span `4h`.
fn uniform_rate(time: &[f64], decimals: i64) -> Option<f64> {
    let n = time.len();
    if n < 2 {
        return None;
    }
    let span = time[n - 1] - time[0];
    if !span.is_finite() || span <= 0.0 {
        return None;
    }
    let step = span / (n - 1) as f64;
    let decimals = value_decimals(time).map_or(decimals, |d| d.min(decimals));
    let h = (0.5 * 10f64.powi(-(decimals.clamp(-300, 300) as i32))).min(step / 10.0);
    // Rounding of t_i - i * step itself: a few ulps of the largest time.
    let margin = 8.0 * f64::EPSILON * time[0].abs().max(time[n - 1].abs());
    let spread = |step: f64| {
        let (lo, hi) = time.iter().enumerate().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (i, &t)| {
            let r = t - i as f64 * step;
            (lo.min(r), hi.max(r))
        });
        hi - lo
    };
    let estimate = (n - 1) as f64 / span;
    let band = estimate * (2.0 * h + margin) / span;
    for digits in 0..9 {
        // The estimate rounded to 1, 2, 3 ... significant digits, through text so that 59.97
        // comes out as the f64 nearest 59.97.
        let Ok(rounded) = format!("{estimate:.digits$e}").parse::<f64>() else { continue };
        if (rounded - estimate).abs() <= band && spread(1.0 / rounded) <= 2.0 * h + margin {
            return Some(rounded);
        }
    }
    (spread(step) <= 4.0 * h + margin).then_some(estimate)
}

/// The fewest decimals (at most 9) that every value is a whole multiple of, `None` when some
/// value needs more (for example times written with full precision).
fn value_decimals(values: &[f64]) -> Option<i64> {
    let mut most = 0;
    for &v in values {
        // Scaled values stay below 1e10, where an f64 still resolves 1e-5.
        let d = (0..=9).find(|&d| {
            let x = v * 10f64.powi(d);
            x.abs() < 1e10 && (x - x.round()).abs() < 1e-5
        })?;
        most = most.max(d);
    }
    Some(i64::from(most))
}

/// Write a MOT/STO file that [`parse`] reads back to the same columns, with full precision
/// (see [`write_with`]).
pub fn write(file: &SignalFile) -> String {
    write_with(file, &WriteOptions::default())
}

/// Write a MOT/STO file (storage version 1, tab separated, lines ending in `\n`).
///
/// Header: the name line (`header["name"]`, else `file.file`), `version` (from `header`, else
/// 1), `nRows`, `nColumns`, then the other `header` entries as `key=value` (SIMM-style
/// `datarows`/`datacolumns` are replaced by `nRows`/`nColumns`), then `endheader`. Columns:
/// `time` first when the file has times (or a rate: times `i / rate_hz`), then one column per
/// scalar signal named by the signal, and one per component of a multi-component signal named
/// `NAME_COMPONENT` (`ground_force_v` with X, Y, Z gives `ground_force_v_X` ..., which
/// [`SignalFile::vector3`] finds again). No time column when neither times nor a rate are
/// known. Gaps and non-finite values are written as `NaN`; a component shorter than `frames`
/// is padded with gaps. Tabs and line breaks in names become spaces.
pub fn write_with(file: &SignalFile, options: &WriteOptions) -> String {
    let times: Option<Vec<f64>> = match (&file.time, file.rate_hz) {
        (Some(t), _) => Some((0..file.frames).map(|i| text::sample(t, i)).collect()),
        (None, Some(rate)) => Some((0..file.frames).map(|i| i as f64 / rate).collect()),
        (None, None) => None,
    };
    let mut names: Vec<String> = Vec::new();
    if times.is_some() {
        names.push("time".to_string());
    }
    for s in &file.signals {
        for component in &s.components {
            let name = if s.components.len() == 1 { s.name.clone() } else { format!("{}_{component}", s.name) };
            names.push(text::clean(&name).into_owned());
        }
    }
    let mut columns: Vec<&[f64]> = times.as_deref().into_iter().collect();
    columns.extend(text::component_columns(&file.signals));

    let mut out = String::with_capacity((file.frames + 8) * (names.len() + 1) * 12);
    out.push_str(&text::clean(file.header.get(KEY_NAME).unwrap_or(&file.file)));
    out.push_str(&format!(
        "\nversion={}\nnRows={}\nnColumns={}\n",
        file.header.get("version").map_or("1".into(), |v| text::clean(v)),
        file.frames,
        names.len()
    ));
    for (k, v) in file.header.iter().filter(|(k, _)| !COMPUTED_KEYS.contains(&k.as_str())) {
        out.push_str(&format!("{}={}\n", text::clean(k), text::clean(v)));
    }
    out.push_str("endheader\n");
    out.push_str(&names.join("\t"));
    out.push('\n');
    for i in 0..file.frames {
        if let Some((first, rest)) = columns.split_first() {
            text::push_number(&mut out, text::sample(first, i), options.decimals, "NaN");
            text::push_samples(&mut out, rest, i, options.decimals, "NaN");
        }
        out.push('\n');
    }
    out
}
