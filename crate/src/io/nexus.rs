//! Vicon Nexus CSV exports, comma separated, in sections separated by a blank line:
//!
//! ```text
//! Devices                                         section name
//! 1000                                            its sampling rate, Hz
//! ,,Force Plate #1 - Force,,,Force Plate #1 - CoP,,,Noraxon - EMG,,   a name over each group
//! Frame,Sub Frame,Fx,Fy,Fz,Cx,Cy,Cz,L_VL,R_VL     the components
//! ,,N,N,N,mm,mm,mm,V,V                            their units
//! 1,0,0.1,-0.3,2.5,210.4,300.2,0,0.0012,0.0009    data: frame, sub frame, values
//! ...
//!                                                 a blank line
//! Trajectories
//! 100
//! ,,Jo:LASI,,,Jo:RASI,,,
//! Frame,Sub Frame,X,Y,Z,X,Y,Z
//! ,,mm,mm,mm,mm,mm,mm
//! 1,,617.2,1055.3,170.8,639.6,812.1,172.4
//! ```
//!
//! Format `nexus` reads the `Trajectories` section (the markers, each a 3-component
//! [`Signal`] named without the `Subject:` prefix Nexus puts before marker labels); format
//! `nexus-devices` reads the `Devices` section (force plates, EMG: each group a [`Signal`] named as
//! written, with its components). Other sections (`Model Outputs`, `Joints`, `Segments` ...)
//! are skipped. An empty cell is a gap. Time is `(frame - 1) / trajectory rate + sub frame /
//! section rate`, so both sections of one export share a clock (frame 1 at 0 s); the
//! trajectory rate is the `Trajectories` section's, or for a file without one the devices'
//! rate over their sub frames per frame. [`SignalFile::length_unit`] is the section's length
//! unit (`mm` for trajectories, the CoP's for devices) when its units row states one.

use super::text::{self, Sep, TableSpec};
use super::{FileFormat, Signal, SignalFile};
use crate::error::InputError;
use std::collections::BTreeMap;

/// The section names Nexus writes.
pub const SECTIONS: [&str; 5] = ["Devices", "Trajectories", "Model Outputs", "Joints", "Segments"];

/// A section's name if `line` is a section's first line (its name alone, maybe with commas).
pub fn section_name(line: &str) -> Option<&'static str> {
    let first = line.split(',').next().unwrap_or("").trim().trim_start_matches('\u{feff}');
    let rest_empty = line.split(',').skip(1).all(|c| c.trim().is_empty());
    SECTIONS.iter().find(|s| first == **s && rest_empty).copied()
}

/// One section's lines: (name, the line number of its name, its lines after the name up to
/// the blank line that ends it).
struct Section<'a> {
    name: &'static str,
    row: usize,
    lines: Vec<(usize, &'a str)>,
}

fn sections(text: &str) -> Vec<Section<'_>> {
    let mut out: Vec<Section> = Vec::new();
    let mut open = false;
    for (no, line) in text::lines(text) {
        if text::is_blank(line) || line.split(',').all(|c| c.trim().is_empty()) {
            open = false;
            continue;
        }
        if !open && let Some(name) = section_name(line) {
            out.push(Section { name, row: no, lines: Vec::new() });
            open = true;
            continue;
        }
        if let Some(s) = out.last_mut().filter(|_| open) {
            s.lines.push((no, line));
        }
    }
    out
}

/// Parse the `Trajectories` section (format `nexus`) or the `Devices` section
/// (`nexus-devices`) of a Nexus CSV export. `file` names the file in messages.
pub fn parse(text: &str, file: &str, format: FileFormat) -> Result<SignalFile, InputError> {
    const EXPECTED: &str = "a Vicon Nexus CSV export: sections such as Trajectories and Devices, each its name, its rate, a \
                            row of names, a row of components (Frame, Sub Frame, X, Y, Z ...), a row of units, then the data";
    text::not_empty(text, file, EXPECTED)?;
    let want = if format == FileFormat::NexusDevices { "Devices" } else { "Trajectories" };
    let all = sections(text);
    if all.is_empty() {
        let (no, line) = text::lines(text).find(|(_, l)| !text::is_blank(l)).unwrap_or((1, ""));
        return Err(InputError::cell(
            file,
            no,
            1,
            format!(
                "found {} where a section name was expected ({}){}",
                text::quote(line.split(',').next().unwrap_or("")),
                SECTIONS.join(", "),
                text::looks_like(text, format)
            ),
        ));
    }
    let Some(section) = all.iter().find(|s| s.name == want) else {
        let have: Vec<&str> = all.iter().map(|s| s.name).collect();
        let hint = if format == FileFormat::NexusDevices {
            "export the devices (force plates, EMG) too, or read this file as format \"nexus\""
        } else {
            "export the trajectories too, or read this file as format \"nexus-devices\""
        };
        return Err(InputError::file(file, format!("has no {want} section (it has: {}); {hint}", have.join(", "))));
    };
    // The trajectory rate gives every section's frames their time.
    let rate_of = |s: &Section| -> Result<f64, InputError> {
        let (no, line) = s.lines.first().copied().ok_or_else(|| {
            InputError::row(
                file,
                s.row,
                format!("the {} section ends after its name (expected its sampling rate in Hz on the next row)", s.name),
            )
        })?;
        let cell = line.split(',').next().unwrap_or("").trim();
        cell.parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0).ok_or_else(|| {
            InputError::cell(
                file,
                no,
                1,
                format!("found {} where the {} section's sampling rate was expected (a positive number of Hz)", text::quote(cell), s.name),
            )
        })
    };
    let rate = rate_of(section)?;
    let header = |k: usize, what: &str| -> Result<(usize, Vec<&str>), InputError> {
        let (no, line) = section.lines.get(k).copied().ok_or_else(|| {
            InputError::row(
                file,
                section.lines.last().map_or(section.row, |l| l.0),
                format!("the {want} section ends before its {what} row (expected a rate, names, components and units rows, then data)"),
            )
        })?;
        Ok((no, line.split(',').map(str::trim).collect()))
    };
    let (names_row, names) = header(1, "names")?;
    let (comp_row, comps) = header(2, "components")?;
    let (units_row, units) = header(3, "units")?;
    if comps.first().copied() != Some("Frame") || comps.get(1).copied() != Some("Sub Frame") {
        return Err(InputError::cell(
            file,
            comp_row,
            1,
            format!(
                "found {} where \"Frame,Sub Frame\" was expected (the {want} section's components row starts with them)",
                text::quote(&comps[..comps.len().min(2)].join(","))
            ),
        ));
    }
    let mut width = comps.len();
    while width > 2 && comps[width - 1].is_empty() {
        width -= 1;
    }
    if width <= 2 {
        return Err(InputError::row(file, comp_row, format!("the {want} section has no signal columns after Frame and Sub Frame")));
    }
    // Groups: a name over the first column of each.
    let mut signals: Vec<Signal> = Vec::new();
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for (j, comp) in comps.iter().enumerate().take(width).skip(2) {
        let name = names.get(j).copied().unwrap_or("");
        if comp.is_empty() {
            return Err(InputError::cell(
                file,
                comp_row,
                j + 1,
                format!("empty component name in the {want} section (expected X, Y, Z, Fx ... over every data column)"),
            ));
        }
        if !name.is_empty() {
            let label = if format == FileFormat::Nexus { name.rsplit(':').next().unwrap_or(name).to_string() } else { name.to_string() };
            if let Some(first) = seen.insert(label.clone(), j + 1) {
                return Err(InputError::cell(
                    file,
                    names_row,
                    j + 1,
                    format!("{} appears twice, in columns {first} and {} (expected names to be unique)", text::quote(&label), j + 1),
                ));
            }
            signals.push(Signal {
                name: label,
                kind: None,
                folder: None,
                source: None,
                components: Vec::new(),
                columns: Vec::new(),
                data: Vec::new(),
            });
        } else if j == 2 {
            return Err(InputError::cell(
                file,
                names_row,
                3,
                format!("no name over the first signal column of the {want} section (expected a marker or device name)"),
            ));
        }
        let s = signals.last_mut().expect("the first column has a name");
        s.components.push(comp.to_string());
        s.columns.push(j + 1);
    }
    if format == FileFormat::Nexus
        && let Some(s) = signals.iter().find(|s| s.components.len() != 3)
    {
        return Err(InputError::cell(
            file,
            names_row,
            s.columns[0],
            format!("marker {} has {} columns (expected X, Y, Z)", text::quote(&s.name), s.components.len()),
        ));
    }
    // The length unit: the markers', or the first centre of pressure's.
    let length_unit = signals
        .iter()
        .find(|s| format == FileFormat::Nexus || s.name.ends_with("CoP") || s.components.first().is_some_and(|c| c == "Cx"))
        .and_then(|s| units.get(s.columns[0] - 1).copied())
        .filter(|u| !u.is_empty())
        .map(String::from);
    let layout = format!("Frame, Sub Frame and the {} columns of the components row (row {comp_row})", width - 2);
    let spec = TableSpec {
        file,
        width,
        sep: Sep::Comma,
        required: &[(0, "the frame number (Frame)")],
        layout: &layout,
        header_end: units_row,
        decimals_of: None,
        rows_hint: text::rows_hint(section.lines.len() - 4, section.lines[4..].iter().map(|(_, l)| l.len() + 1).sum(), width),
    };
    let mut table = text::read_table(section.lines[4..].iter().copied(), &spec)?;
    let frames = std::mem::take(&mut table.columns[0]);
    let sub: Vec<f64> = std::mem::take(&mut table.columns[1]).into_iter().map(|v| if v.is_nan() { 0.0 } else { v }).collect();
    let frame_rate = match all.iter().find(|s| s.name == "Trajectories") {
        Some(t) => rate_of(t)?,
        None => rate / (sub.iter().copied().fold(0.0, f64::max) + 1.0),
    };
    let time: Vec<f64> = frames.iter().zip(&sub).map(|(f, s)| (f - 1.0) / frame_rate + s / rate).collect();
    text::check_increasing(file, &time, table.first_line, 1)?;
    table.move_into(&mut signals);
    let mut head = BTreeMap::new();
    head.insert("SECTION".to_string(), want.to_string());
    for s in &signals {
        let u: Vec<&str> = s.columns.iter().map(|c| units.get(c - 1).copied().unwrap_or("")).collect();
        head.insert(format!("UNITS {}", s.name), u.join(","));
    }
    Ok(SignalFile {
        file: file.to_string(),
        format,
        frames: table.rows,
        rate_hz: Some(rate),
        time: Some(time),
        items: Some(frames),
        length_unit,
        first_data_line: table.first_line,
        signals,
        header: head,
        events: Vec::new(),
    })
}
