//! Readers and writers of the gait-lab text exports: Visual3D ASCII ([`v3d`]), OpenSim TRC
//! markers ([`trc`]) and OpenSim MOT/STO tables ([`mot`]); a reader of Qualisys TSV markers
//! ([`qtsv`]); Vicon Nexus CSV ([`nexus`]); C3D, the binary format ([`c3d`]).
//!
//! Every reader turns a whole file's text into a [`SignalFile`]: named signals with their
//! components and samples, exactly as the file holds them (no unit conversion, no resampling:
//! that belongs to [`crate::input`]). Gaps are `NaN`. Errors name the file, the 1-based row
//! (line) and column (field), and what was expected.

use crate::anatomy::Side;
use crate::error::InputError;
use crate::geom::Vec3;
use std::collections::BTreeMap;

pub mod c3d;
pub mod mot;
pub mod nexus;
pub mod qtsv;
pub mod trc;
pub mod v3d;

/// Which text format a file is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FileFormat {
    /// Visual3D ASCII export: 5 header rows (file, signal name, signal type, folder, `ITEM` +
    /// components), tab separated, one row per frame, the first column the frame number.
    V3d,
    /// OpenSim / Motion Analysis TRC marker file.
    Trc,
    /// OpenSim MOT or STO table (`endheader`, then a column-name row, then numbers).
    Mot,
    /// Qualisys Track Manager 3D TSV export (`NO_OF_FRAMES`, `FREQUENCY`, `MARKER_NAMES` ...
    /// header lines, then X Y Z per marker, mm).
    Qtsv,
    /// Vicon Nexus CSV export, its `Trajectories` section (the markers, mm).
    Nexus,
    /// Vicon Nexus CSV export, its `Devices` section (force plates, EMG).
    #[serde(rename = "nexus-devices")]
    NexusDevices,
    /// C3D (binary), its 3D points: the markers, in POINT:UNITS.
    C3d,
    /// C3D (binary), its analog samples: the force plates of FORCE_PLATFORM (no plate
    /// description needed) and every analog channel (EMG).
    #[serde(rename = "c3d-analog")]
    C3dAnalog,
}

/// What a C3D file's FORCE_PLATFORM:ZERO asks of its force-plate channels, and what KneeLoad
/// does with it (`force_plates.baseline`; method.md §3). ZERO names the first and last 3D
/// frames (1-based, from the file's first stored frame) over which each plate is unloaded, so
/// that the channels' mean over them is the amplifiers' offset, to be subtracted; `0 0` means
/// the plates are zeroed already. A baseline taken while someone stands on the plate would
/// subtract their weight, and a file zeroed by the lab's software may still say `1 10`: so the
/// default refuses to guess when the window holds a load.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlateBaseline {
    /// Subtract the ZERO window's mean when its normal force is under
    /// [`c3d::BASELINE_LOAD_N`] on every plate; refuse the file when it is not, naming the
    /// plate, the window and the force.
    #[default]
    Auto,
    /// Subtract the ZERO window's mean whatever it holds (the plates were not zeroed and the
    /// window is unloaded, whatever the offset's size).
    Subtract,
    /// Use the channels as stored (the plates were zeroed before recording; ZERO is ignored).
    Keep,
}

impl PlateBaseline {
    /// Whether it is the default, [`PlateBaseline::Auto`].
    pub fn is_auto(&self) -> bool {
        *self == PlateBaseline::Auto
    }

    /// Its name in a description.
    pub fn name(self) -> &'static str {
        match self {
            PlateBaseline::Auto => "auto",
            PlateBaseline::Subtract => "subtract",
            PlateBaseline::Keep => "keep",
        }
    }
}

/// How a file is read beyond its format: only C3D force plates have a choice today.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ParseOptions {
    /// What to do with a C3D file's FORCE_PLATFORM:ZERO (ignored by the other formats).
    pub plate_baseline: PlateBaseline,
}

impl FileFormat {
    /// Whether files of this format are binary (read as bytes, not text).
    pub fn is_binary(self) -> bool {
        matches!(self, FileFormat::C3d | FileFormat::C3dAnalog)
    }

    /// Parse a file's bytes in this format with the default [`ParseOptions`]: C3D as it is, the
    /// text formats after checking they are UTF-8. `file` is the name used in messages.
    pub fn parse_bytes(self, bytes: &[u8], file: &str) -> Result<SignalFile, InputError> {
        self.parse_bytes_with(bytes, file, ParseOptions::default())
    }

    /// [`FileFormat::parse_bytes`] with `options`.
    pub fn parse_bytes_with(self, bytes: &[u8], file: &str, options: ParseOptions) -> Result<SignalFile, InputError> {
        if self.is_binary() {
            return c3d::parse(bytes, file, self, options);
        }
        self.parse(utf8(bytes, file)?, file)
    }

    /// Parse a file's text in this format. `file` is the name used in messages. C3D is binary:
    /// use [`FileFormat::parse_bytes`] (text given here is refused).
    pub fn parse(self, text: &str, file: &str) -> Result<SignalFile, InputError> {
        match self {
            FileFormat::C3d | FileFormat::C3dAnalog => c3d::parse(text.as_bytes(), file, self, ParseOptions::default()),
            FileFormat::V3d => v3d::parse(text, file),
            FileFormat::Trc => trc::parse(text, file),
            FileFormat::Mot => mot::parse(text, file),
            FileFormat::Qtsv => qtsv::parse(text, file),
            FileFormat::Nexus | FileFormat::NexusDevices => nexus::parse(text, file, self),
        }
    }
    /// [`FileFormat::detect`] on a file's bytes: C3D by its header block, the text formats by
    /// their first lines (`None` for bytes that are neither).
    pub fn detect_bytes(bytes: &[u8]) -> Option<FileFormat> {
        if c3d::looks_like_c3d(bytes) {
            return Some(FileFormat::C3d);
        }
        std::str::from_utf8(bytes).ok().and_then(FileFormat::detect)
    }

    /// Guess a text's format from its header, for messages and for a default choice: TRC when
    /// the first line starts with `PathFileType`, Qualisys TSV when it starts with
    /// `NO_OF_FRAMES`, MOT/STO when a line `endheader` occurs within the first 200 lines,
    /// Visual3D when the 5th line starts with `ITEM`. `None` otherwise.
    pub fn detect(text: &str) -> Option<FileFormat> {
        if c3d::looks_like_c3d(text.as_bytes()) {
            return Some(FileFormat::C3d);
        }
        let mut fifth = "";
        for (no, line) in text::lines(text).take(200) {
            let first = text::first_field(line);
            if no == 1 && first == "PathFileType" {
                return Some(FileFormat::Trc);
            }
            if no == 1 && first == qtsv::FIRST_KEY {
                return Some(FileFormat::Qtsv);
            }
            if no == 1 && nexus::section_name(line).is_some() {
                return Some(if nexus::section_name(line) == Some("Devices") && !text.contains("\nTrajectories") {
                    FileFormat::NexusDevices
                } else {
                    FileFormat::Nexus
                });
            }
            if first.eq_ignore_ascii_case("endheader") {
                return Some(FileFormat::Mot);
            }
            if no == 5 {
                fifth = first;
            }
        }
        fifth.eq_ignore_ascii_case("ITEM").then_some(FileFormat::V3d)
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::V3d => "v3d",
            FileFormat::Trc => "trc",
            FileFormat::Mot => "mot",
            FileFormat::Qtsv => "qtsv",
            FileFormat::Nexus => "nexus",
            FileFormat::NexusDevices => "nexus-devices",
            FileFormat::C3d => "c3d",
            FileFormat::C3dAnalog => "c3d-analog",
        }
    }
}

/// A file's bytes as text, or an error naming the first byte (1-based) that is not UTF-8, with
/// a hint when the bytes are a C3D file.
pub fn utf8<'a>(bytes: &'a [u8], file: &str) -> Result<&'a str, InputError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let hint = if c3d::looks_like_c3d(bytes) { " (this is a C3D file: give its format as \"c3d\" or \"c3d-analog\")" } else { "" };
        InputError::file(file, format!("not UTF-8 text (byte {}){hint}; export the file as text (ASCII/UTF-8)", e.valid_up_to() + 1))
    })
}

/// Options for the writers ([`v3d::write_with`], [`trc::write_with`], [`mot::write_with`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Fixed number of decimals for sample values and times (like `{:.6}`), for compact,
    /// lab-like files. `None` (the default) writes the shortest text that reads back to the very
    /// same `f64`, so a round trip through a writer and its reader is exact. Frame numbers are
    /// always written in full.
    pub decimals: Option<usize>,
}

/// One named signal of a file, with one or more components.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// The signal's name as written in the file (`LKNEE_MOMENT`, `R.ASIS`, `ground_force_vx`).
    pub name: String,
    /// Visual3D signal type (`TARGET`, `LANDMARK`, `LINK_MODEL_BASED`, `FORCE`, `COFP`,
    /// `FREEMOMENT`, `ANALOG` ...); `None` for formats without types.
    pub kind: Option<String>,
    /// Visual3D signal folder (`ORIGINAL`, `PROCESSED` ...); `None` for other formats.
    pub folder: Option<String>,
    /// Visual3D source file of the signal (header row 1, for example `C:\data\squat01.c3d`);
    /// `None` when that cell is empty and for other formats.
    pub source: Option<String>,
    /// Component labels as written (`X`, `Y`, `Z`; for TRC `X1`...; for a MOT column its name).
    pub components: Vec<String>,
    /// 1-based file column of each component, for messages.
    pub columns: Vec<usize>,
    /// Samples: `data[component][frame]`. `NaN` marks a gap (an empty or `NaN` cell).
    pub data: Vec<Vec<f64>>,
}

/// A whole file, parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalFile {
    /// The file's name as given (used in every message).
    pub file: String,
    /// The format it was read as.
    pub format: FileFormat,
    /// Number of samples (data rows).
    pub frames: usize,
    /// Sampling rate stated by the file (TRC `DataRate`; MOT/STO: from the time column when it
    /// is uniformly spaced), Hz. `None` for Visual3D exports, whose rate the description gives.
    pub rate_hz: Option<f64>,
    /// Sample times, s, when the file has a time column (TRC `Time`, MOT/STO `time`).
    pub time: Option<Vec<f64>>,
    /// Frame numbers when the file has them (Visual3D `ITEM`, TRC `Frame#`).
    pub items: Option<Vec<f64>>,
    /// Length unit stated by the file (TRC `Units`, for example `mm`), as written.
    pub length_unit: Option<String>,
    /// 1-based line number of the first data row; data row `i` is line `first_data_line + i`.
    pub first_data_line: usize,
    /// The signals, in file order.
    pub signals: Vec<Signal>,
    /// Other header fields (MOT/STO `key=value` lines, TRC header fields), as written.
    pub header: BTreeMap<String, String>,
    /// Events the file marks (C3D's EVENT group: foot strikes and foot offs), in time order.
    pub events: Vec<FileEvent>,
}

/// An event a file marks, as the lab's software wrote it.
#[derive(Clone, Debug, PartialEq)]
pub struct FileEvent {
    /// Its context as written (`Left`, `Right`, `General`).
    pub context: String,
    /// Its label as written (`Foot Strike`, `Foot Off`).
    pub label: String,
    /// Its time, s, on the file's clock (frame 1 at 0 for C3D).
    pub time_s: f64,
}

/// Foot strike or foot off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The foot's first contact with the ground.
    FootStrike,
    /// The foot leaves the ground.
    FootOff,
}

impl EventKind {
    /// As written in files (`foot_strike`, `foot_off`).
    pub fn name(self) -> &'static str {
        match self {
            EventKind::FootStrike => "foot_strike",
            EventKind::FootOff => "foot_off",
        }
    }
}

impl FileEvent {
    /// A file's event as a foot event, when it is one: context `Left` / `Right` (or `L` / `R`),
    /// label `Foot Strike` (`Foot Contact`, `Heel Strike`) or `Foot Off` (`Toe Off`), any case.
    pub fn foot_event(&self) -> Option<(Side, EventKind, f64)> {
        let side = match self.context.trim().to_ascii_lowercase().as_str() {
            "left" | "l" => Side::Left,
            "right" | "r" => Side::Right,
            _ => return None,
        };
        let label: String = self.label.to_ascii_lowercase().chars().filter(|c| c.is_ascii_alphabetic()).collect();
        let kind = match label.as_str() {
            "footstrike" | "footcontact" | "heelstrike" | "initialcontact" => EventKind::FootStrike,
            "footoff" | "toeoff" => EventKind::FootOff,
            _ => return None,
        };
        self.time_s.is_finite().then_some((side, kind, self.time_s))
    }
}

impl SignalFile {
    /// A Visual3D-style file of `frames` rows numbered 1.. (`ITEM`), holding `signals`.
    pub fn v3d(file: &str, frames: usize, signals: Vec<Signal>) -> SignalFile {
        SignalFile {
            file: file.to_string(),
            format: FileFormat::V3d,
            frames,
            rate_hz: None,
            time: None,
            items: Some((1..=frames).map(|i| i as f64).collect()),
            length_unit: None,
            first_data_line: 6,
            signals,
            header: BTreeMap::new(),
            events: Vec::new(),
        }
    }

    /// The line number (1-based) of data row `frame` (0-based).
    pub fn line_of(&self, frame: usize) -> usize {
        self.first_data_line + frame
    }

    /// Find a signal by reference: `NAME`, or `TYPE:NAME` to pick a Visual3D signal type (for
    /// example `COFP:FP1`). Names compare exactly; an ambiguous plain name is an error that lists
    /// the types to choose from.
    pub fn find(&self, reference: &str) -> Result<&Signal, InputError> {
        let (kind, name) = match reference.split_once(':') {
            Some((k, n)) if !k.is_empty() && self.signals.iter().any(|s| s.kind.as_deref() == Some(k)) => (Some(k), n),
            _ => (None, reference),
        };
        let hits: Vec<&Signal> =
            self.signals.iter().filter(|s| s.name == name && kind.is_none_or(|k| s.kind.as_deref() == Some(k))).collect();
        match hits.as_slice() {
            [one] => Ok(one),
            [] => Err(InputError::file(&self.file, format!("no signal named \"{reference}\" (expected one of: {})", self.signal_list(12)))),
            many => Err(InputError::file(
                &self.file,
                format!(
                    "signal name \"{name}\" is ambiguous: it appears with types {}; write TYPE:NAME, for example \"{}:{name}\"",
                    many.iter().map(|s| s.kind.clone().unwrap_or_default()).collect::<Vec<_>>().join(", "),
                    many[0].kind.clone().unwrap_or_default()
                ),
            )),
        }
    }

    /// Whether [`SignalFile::find`] or [`SignalFile::vector3`] would succeed for `reference`.
    pub fn has(&self, reference: &str) -> bool {
        self.vector3(reference).is_ok() || self.find(reference).is_ok()
    }

    /// A 3-component signal as vectors, one per frame (`NaN` components kept). The reference is
    /// a 3-component signal, or a prefix `P` of three scalar columns `Px`, `Py`, `Pz` (also
    /// `P_x` ..., `P.X` ..., case of the suffix ignored), as in OpenSim's `ground_force_v`.
    pub fn vector3(&self, reference: &str) -> Result<Vec<Vec3>, InputError> {
        // An ambiguous name is reported as such, not as a missing signal.
        if self.signals.iter().filter(|s| s.name == reference).count() > 1 {
            self.find(reference)?;
        }
        if let Ok(s) = self.find(reference) {
            if s.data.len() == 3 {
                return Ok(self.zip3([&s.data[0], &s.data[1], &s.data[2]]));
            }
            if s.data.len() != 1 {
                return Err(InputError::cell(
                    &self.file,
                    self.first_data_line.saturating_sub(1).max(1),
                    s.columns[0],
                    format!("signal \"{reference}\" has {} components; expected 3 (X, Y, Z)", s.data.len()),
                ));
            }
        }
        let mut cols = Vec::with_capacity(3);
        for axis in ["x", "y", "z"] {
            let found = self.signals.iter().find(|s| {
                s.data.len() == 1
                    && [format!("{reference}{axis}"), format!("{reference}_{axis}"), format!("{reference}.{axis}")]
                        .iter()
                        .any(|n| n.eq_ignore_ascii_case(&s.name))
            });
            match found {
                Some(s) => cols.push(&s.data[0]),
                None => {
                    return Err(InputError::file(
                        &self.file,
                        format!(
                            "no 3-component signal \"{reference}\" and no columns \"{reference}x\", \
                             \"{reference}y\", \"{reference}z\" (expected one of: {})",
                            self.signal_list(12)
                        ),
                    ));
                }
            }
        }
        Ok(self.zip3([cols[0], cols[1], cols[2]]))
    }

    /// The first `frames` samples of three components as vectors (a component shorter than
    /// `frames` panics, as indexing it would).
    fn zip3(&self, [x, y, z]: [&[f64]; 3]) -> Vec<Vec3> {
        let (x, y, z) = (&x[..self.frames], &y[..self.frames], &z[..self.frames]);
        x.iter().zip(y).zip(z).map(|((&x, &y), &z)| Vec3::new(x, y, z)).collect()
    }

    /// The reference of every signal, in file order: its name, or `TYPE:NAME` where the name
    /// occurs with several Visual3D types (what [`SignalFile::find`] accepts; for the page's
    /// mapping step).
    pub fn references(&self) -> Vec<String> {
        self.references_where(|_| true)
    }

    /// [`SignalFile::references`] of the signals with `n` components (3 for markers, forces,
    /// moments).
    pub fn references_with_components(&self, n: usize) -> Vec<String> {
        self.references_where(|s| s.data.len() == n)
    }

    fn references_where(&self, keep: impl Fn(&Signal) -> bool) -> Vec<String> {
        let mut names: Vec<String> = self
            .signals
            .iter()
            .filter(|s| keep(s))
            .map(|s| match &s.kind {
                Some(k) if self.signals.iter().filter(|o| o.name == s.name).count() > 1 => format!("{k}:{}", s.name),
                _ => s.name.clone(),
            })
            .collect();
        names.dedup();
        names
    }

    /// Up to `max` signal references, for messages.
    pub fn signal_list(&self, max: usize) -> String {
        let mut names = self.references();
        let more = names.len().saturating_sub(max);
        names.truncate(max);
        let mut s = names.join(", ");
        if more > 0 {
            s.push_str(&format!(" ... and {more} more"));
        }
        if s.is_empty() {
            s = "(the file has no signals)".into();
        }
        s
    }
}

/// Text helpers shared by the three readers and writers: line splitting, field splitting,
/// number cells, the data-row table and messages.
mod text {
    use super::FileFormat;
    use crate::error::InputError;
    use std::fmt::Write as _;

    /// The lines of a file with their 1-based numbers, a leading UTF-8 BOM removed and the `\r`
    /// of CRLF line ends dropped. A text ending in a newline yields a last, empty line.
    pub(super) fn lines(text: &str) -> Lines<'_> {
        Lines { rest: Some(text.strip_prefix('\u{feff}').unwrap_or(text)), no: 0 }
    }

    /// The iterator of [`lines`].
    #[derive(Clone, Debug)]
    pub(super) struct Lines<'a> {
        /// The text after the last line taken (`None` once the last line is taken).
        rest: Option<&'a str>,
        /// The number of the last line taken.
        no: usize,
    }

    impl Lines<'_> {
        /// [`rows_hint`] for the lines still to come.
        pub(super) fn rows_hint(&self, width: usize) -> usize {
            self.rest.map_or(0, |rest| rows_hint_in(rest, width))
        }
    }

    impl<'a> Iterator for Lines<'a> {
        type Item = (usize, &'a str);
        fn next(&mut self) -> Option<(usize, &'a str)> {
            let rest = self.rest?;
            let line = match memchr::memchr(b'\n', rest.as_bytes()) {
                Some(end) => {
                    self.rest = Some(&rest[end + 1..]);
                    &rest[..end]
                }
                None => {
                    self.rest = None;
                    rest
                }
            };
            self.no += 1;
            Some((self.no, line.strip_suffix('\r').unwrap_or(line)))
        }
    }

    /// At most how many data rows of `width` fields `lines` lines of `bytes` bytes (line ends
    /// included) can hold, for [`TableSpec::rows_hint`]: no more than the lines, nor than one
    /// per `width` bytes (a row's separators and its line end).
    pub(super) fn rows_hint(lines: usize, bytes: usize, width: usize) -> usize {
        lines.min(bytes / width.max(1) + 1)
    }

    /// [`rows_hint`] for the lines of `text`.
    pub(super) fn rows_hint_in(text: &str, width: usize) -> usize {
        rows_hint(memchr::memchr_iter(b'\n', text.as_bytes()).count() + 1, text.len(), width)
    }

    /// A line holding nothing but spaces and tabs.
    pub(super) fn is_blank(line: &str) -> bool {
        // The first byte that is not ASCII white space decides, unless it starts a non-ASCII
        // character (which may be Unicode white space, as `str::trim` sees it).
        match line.bytes().find(|&b| !is_space(b)) {
            None => true,
            Some(b) if b.is_ascii() => false,
            Some(_) => line.trim().is_empty(),
        }
    }

    /// ASCII white space as `char::is_whitespace` (so `str::trim`) sees it: tab, line feed,
    /// vertical tab, form feed, carriage return and space.
    #[inline(always)]
    fn is_space(b: u8) -> bool {
        matches!(b, b'\t' | b'\n' | 0x0b | 0x0c | b'\r' | b' ')
    }

    /// The first tab-separated field of a line, trimmed.
    pub(super) fn first_field(line: &str) -> &str {
        line.split('\t').next().unwrap_or("").trim()
    }

    /// How fields are separated on a line.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub(super) enum Sep {
        /// Tabs only (Visual3D, TRC): empty fields are kept, they are gaps.
        Tab,
        /// Tabs when the line has one (OpenSim writes tabs between space-padded numbers), else
        /// runs of spaces.
        TabOrSpace,
        /// Commas (Vicon Nexus CSV): empty fields are kept, they are gaps.
        Comma,
    }

    /// The trimmed fields of a line (no allocation).
    pub(super) fn fields(line: &str, sep: Sep) -> Fields<'_> {
        match sep {
            Sep::Comma => Fields::Tab(line.split(',')),
            Sep::Tab => Fields::Tab(line.split('\t')),
            Sep::TabOrSpace if line.contains('\t') => Fields::Tab(line.split('\t')),
            Sep::TabOrSpace => Fields::Space(line.split_whitespace()),
        }
    }

    /// Iterator over a line's trimmed fields.
    pub(super) enum Fields<'a> {
        Tab(std::str::Split<'a, char>),
        Space(std::str::SplitWhitespace<'a>),
    }

    impl<'a> Iterator for Fields<'a> {
        type Item = &'a str;
        fn next(&mut self) -> Option<&'a str> {
            match self {
                Fields::Tab(f) => f.next().map(str::trim),
                Fields::Space(f) => f.next(),
            }
        }
    }

    /// The trimmed fields of a header line, trailing empty fields (trailing tabs) dropped.
    pub(super) fn header_fields(line: &str, sep: Sep) -> Vec<&str> {
        let mut f: Vec<&str> = fields(line, sep).collect();
        while f.last().is_some_and(|c| c.is_empty()) {
            f.pop();
        }
        f
    }

    /// A number cell: `Some(NaN)` for a gap (empty, or `NaN` in any case, with or without a
    /// sign), `Some(v)` for a finite decimal number, `None` for anything else (infinities
    /// included: no lab signal is infinite, so it is a broken export).
    pub(super) fn value(cell: &str) -> Option<f64> {
        if let (Some(v), end) = plain(cell.as_bytes(), 0)
            && end == cell.len()
        {
            return Some(v);
        }
        if cell.is_empty() || cell.trim_start_matches(['+', '-']).eq_ignore_ascii_case("nan") {
            return Some(f64::NAN);
        }
        cell.parse::<f64>().ok().filter(|v| v.is_finite())
    }

    /// A cell's text for a message: quoted, control characters escaped, long text cut.
    pub(super) fn quote(cell: &str) -> String {
        const MAX: usize = 40;
        let mut out = String::from("\"");
        for (i, c) in cell.chars().enumerate() {
            if i == MAX {
                out.push_str("...");
                break;
            }
            if c.is_control() {
                out.extend(c.escape_default());
            } else {
                out.push(c);
            }
        }
        out.push('"');
        out
    }

    /// The message for a data cell that is not a number.
    pub(super) fn not_a_number(file: &str, row: usize, column: usize, cell: &str) -> InputError {
        let comma = if cell.contains(',') && value(&cell.replace(',', ".")).is_some() {
            "; the decimal separator must be a point, not a comma"
        } else {
            ""
        };
        InputError::cell(
            file,
            row,
            column,
            format!("{} is not a number (expected a decimal number, or an empty cell / NaN for a gap{comma})", quote(cell)),
        )
    }

    /// " (this looks like a TRC file)" and the like, when `text` looks like another format.
    pub(super) fn looks_like(text: &str, expected: FileFormat) -> String {
        match FileFormat::detect(text) {
            Some(f) if f != expected => format!(
                "; this looks like a {} file",
                match f {
                    FileFormat::V3d => "Visual3D ASCII export",
                    FileFormat::Trc => "TRC marker",
                    FileFormat::Mot => "MOT/STO",
                    FileFormat::Qtsv => "Qualisys TSV",
                    FileFormat::Nexus | FileFormat::NexusDevices => "Vicon Nexus CSV",
                    FileFormat::C3d | FileFormat::C3dAnalog => "C3D",
                }
            ),
            _ => String::new(),
        }
    }

    /// An error when the text holds nothing but blanks (and a BOM).
    pub(super) fn not_empty(text: &str, file: &str, expected: &str) -> Result<(), InputError> {
        if is_blank(text.strip_prefix('\u{feff}').unwrap_or(text)) {
            return Err(InputError::file(file, format!("the file is empty (expected {expected})")));
        }
        Ok(())
    }

    /// The first `n` lines as tab-separated header rows ([`header_fields`]); an error when the
    /// text ends (or only blank lines follow) before row `n` has anything in it.
    pub(super) fn header_rows<'a>(
        lines: &mut (impl Iterator<Item = (usize, &'a str)> + Clone),
        n: usize,
        file: &str,
        expected: &str,
    ) -> Result<Vec<Vec<&'a str>>, InputError> {
        let rows: Vec<Vec<&str>> = lines.by_ref().take(n).map(|(_, l)| header_fields(l, Sep::Tab)).collect();
        let last_filled = rows.iter().rposition(|r| !r.is_empty()).map_or(0, |i| i + 1);
        if last_filled < n && lines.clone().all(|(_, l)| is_blank(l)) {
            return Err(InputError::file(file, format!("the file ends after row {last_filled}, inside the header (expected {expected})")));
        }
        Ok(rows)
    }

    /// The data rows of a file, column by column.
    pub(super) struct Table {
        /// `columns[field][row]`; gaps are NaN.
        pub columns: Vec<Vec<f64>>,
        /// Line number of the first data row.
        pub first_line: usize,
        /// Number of data rows.
        pub rows: usize,
        /// The most decimals any cell of `TableSpec::decimals_of` is printed with (exponent
        /// included: `1.5e-3` has 4), 0 without such a column.
        pub max_decimals: i64,
    }

    impl Table {
        /// "3 data rows (rows 7-9)", for count checks.
        pub(super) fn rows_text(&self) -> String {
            format!("{} data rows (rows {}-{})", self.rows, self.first_line, self.first_line + self.rows - 1)
        }

        /// Move each signal's columns (`Signal::columns`, 1-based) into its `data`.
        pub(super) fn move_into(&mut self, signals: &mut [super::Signal]) {
            for s in signals {
                s.data = s.columns.iter().map(|&c| std::mem::take(&mut self.columns[c - 1])).collect();
            }
        }
    }

    /// What the data rows of a file look like.
    pub(super) struct TableSpec<'a> {
        pub file: &'a str,
        /// Fields per row.
        pub width: usize,
        pub sep: Sep,
        /// 0-based fields that may not be gaps, with what they hold ("the frame number (ITEM)").
        pub required: &'a [(usize, &'a str)],
        /// The row layout for messages ("ITEM and 6 data columns, as in the header").
        pub layout: &'a str,
        /// Line number of the header's last row, for the message when there are no data.
        pub header_end: usize,
        /// 0-based field whose printed precision to measure (the time column).
        pub decimals_of: Option<usize>,
        /// At most how many data rows to reserve room for ([`rows_hint`]; 0 when unknown).
        pub rows_hint: usize,
    }

    /// Decimals a number cell is printed with: `0.0017` has 4, `2` has 0, `1.5e-3` has 4.
    fn decimals(cell: &str) -> i64 {
        let (mantissa, exponent) = match cell.find(['e', 'E']) {
            Some(i) => (&cell[..i], cell[i + 1..].parse::<i64>().unwrap_or(0)),
            None => (cell, 0),
        };
        let fraction = mantissa.find('.').map_or(0, |i| mantissa.len() - i - 1) as i64;
        fraction.saturating_sub(exponent)
    }

    /// Read the data rows: blank lines before the first row are skipped, blank lines at the end
    /// are allowed, a blank line between data rows is an error (it would shift every row
    /// number). Fields beyond `width` must be empty (trailing tabs); a short row is an error.
    pub(super) fn read_table<'a>(lines: impl Iterator<Item = (usize, &'a str)>, spec: &TableSpec<'_>) -> Result<Table, InputError> {
        let file = spec.file;
        let mut required = vec![false; spec.width];
        for &(j, _) in spec.required {
            required[j] = true;
        }
        let mut fill = Filler {
            spec,
            columns: vec![Vec::new(); spec.width],
            required,
            decimals_of: spec.decimals_of.unwrap_or(usize::MAX),
            max_decimals: 0,
        };
        let mut first_line = 0;
        let mut rows = 0;
        let mut blank_at: Option<usize> = None;
        for (no, line) in lines {
            if is_blank(line) {
                if rows > 0 && blank_at.is_none() {
                    blank_at = Some(no);
                }
                continue;
            }
            if let Some(b) = blank_at {
                return Err(InputError::row(
                    file,
                    b,
                    format!("blank line between data rows (row {no} holds more data; blank lines are allowed only at the end of the file)"),
                ));
            }
            if rows == 0 {
                first_line = no;
                for c in &mut fill.columns {
                    c.reserve_exact(spec.rows_hint);
                }
            }
            let count = match spec.sep {
                Sep::Tab => fill.separated_row(no, line, b'\t')?,
                Sep::Comma => fill.separated_row(no, line, b',')?,
                Sep::TabOrSpace if line.as_bytes().contains(&b'\t') => fill.separated_row(no, line, b'\t')?,
                Sep::TabOrSpace if line.is_ascii() => fill.spaced_row(no, line)?,
                Sep::TabOrSpace => {
                    // Non-ASCII text between the numbers (perhaps Unicode spaces, which
                    // `split_whitespace` separates fields at): field by field.
                    let mut count = 0;
                    for (j, cell) in fields(line, spec.sep).enumerate() {
                        count = j + 1;
                        fill.other_cell(no, j, cell)?;
                    }
                    count
                }
            };
            if count < spec.width {
                return Err(InputError::cell(
                    file,
                    no,
                    count + 1,
                    format!("the row ends after {count} fields (expected {} fields: {})", spec.width, spec.layout),
                ));
            }
            rows += 1;
        }
        if rows == 0 {
            return Err(InputError::file(
                file,
                format!("the file has no data rows (expected rows of numbers after the header, which ends at row {})", spec.header_end),
            ));
        }
        Ok(Table { columns: fill.columns, first_line, rows, max_decimals: fill.max_decimals })
    }

    /// Powers of ten that are exact `f64`s: 1e0 to 1e22.
    const POW10: [f64; 23] =
        [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22];

    /// Read a plain decimal number, `[+-]digits[.digits]` (at least one digit), from byte `i` of
    /// `b`: its value, and where the text that looks like one ends.
    ///
    /// The value is `Some` only where it is exactly what `str::parse::<f64>` gives: at most 19
    /// digits making a mantissa `m <= 2^53` and at most 22 decimals, so that `m` and `10^d` are
    /// exact `f64`s and `m / 10^d`, one correctly rounded division, is the correctly rounded
    /// value of the text (Clinger's fast path, which the standard library takes first too).
    /// Anything else (more digits, an exponent, `NaN`, text) is left to [`value`].
    #[inline(always)]
    pub(super) fn plain(b: &[u8], mut i: usize) -> (Option<f64>, usize) {
        let negative = b.get(i) == Some(&b'-');
        if negative || b.get(i) == Some(&b'+') {
            i += 1;
        }
        let first = i;
        let (mut i, mut m) = digits(b, i, 0);
        let mut count = i - first;
        let mut decimals = 0;
        if b.get(i) == Some(&b'.') {
            let point = i + 1;
            (i, m) = digits(b, point, m);
            decimals = i - point;
            count += decimals;
        }
        // The mantissa wraps beyond 19 digits: such cells are left to `value`.
        if count == 0 || count > 19 || decimals >= POW10.len() || m > 1 << 53 {
            return (None, i);
        }
        let v = m as f64 / POW10[decimals];
        (Some(if negative { -v } else { v }), i)
    }

    /// The run of digits `0`-`9` from byte `i` of `b`: where it ends, and `m` with the run's
    /// digits appended (`m * 10^n + run`, wrapping). Eight bytes at a time where the text has
    /// them.
    #[inline(always)]
    fn digits(b: &[u8], mut i: usize, mut m: u64) -> (usize, u64) {
        const ZEROS: u64 = 0x3030_3030_3030_3030;
        const TOP_BITS: u64 = 0x8080_8080_8080_8080;
        const POW10_INT: [u64; 9] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000];
        while let Some(chunk) = b.get(i..i + 8) {
            let x = u64::from_le_bytes(chunk.try_into().expect("8 bytes"));
            // The top bit of each byte that is not a digit: `x - '0'` borrows below '0', `x + 0x46`
            // reaches 0x80 above '9' (bytes past the first non-digit may be flagged wrongly, by
            // a carry or borrow, which does not matter).
            let not_digit = (x.wrapping_add(0x4646_4646_4646_4646) | x.wrapping_sub(ZEROS)) & TOP_BITS;
            let n = (not_digit.trailing_zeros() / 8) as usize;
            if n == 0 {
                return (i, m);
            }
            // The n digits' values in the top n bytes (the first digit lowest), zeros below.
            let v = x.wrapping_sub(ZEROS) << (64 - 8 * n);
            // Pairs, then quadruples, then all eight, as the standard library combines them.
            let v = v.wrapping_mul(10).wrapping_add(v >> 8);
            let v1 = (v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32));
            let v2 = ((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32));
            let run = u64::from((v1.wrapping_add(v2) >> 32) as u32);
            m = m.wrapping_mul(POW10_INT[n]).wrapping_add(run);
            i += n;
            if n < 8 {
                return (i, m);
            }
        }
        while let Some(&c) = b.get(i)
            && c.is_ascii_digit()
        {
            m = m.wrapping_mul(10).wrapping_add(u64::from(c - b'0'));
            i += 1;
        }
        (i, m)
    }

    /// The commonest cell, a plain decimal without white space or a plus sign (`617.247620`,
    /// `-0.0075`, `0`), from byte `i` of `b` right up to the separator `sep` or the end of `b`:
    /// its value and where it ends, as [`plain`] reads it. `None` for any other cell.
    #[inline(always)]
    fn bare(b: &[u8], mut i: usize, sep: u8) -> Option<(f64, usize)> {
        let negative = *b.get(i)? == b'-';
        i += usize::from(negative);
        // Integer parts are short: a digit at a time (faster here than 8 at a time).
        let first = i;
        let mut m: u64 = 0;
        while let Some(&c) = b.get(i) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        let mut count = i - first;
        let mut decimals = 0;
        if b.get(i) == Some(&b'.') {
            let point = i + 1;
            (i, m) = digits(b, point, m);
            decimals = i - point;
            count += decimals;
        }
        if count == 0 || count > 19 || decimals >= POW10.len() || m > 1 << 53 || b.get(i).is_some_and(|&c| c != sep) {
            return None;
        }
        let v = m as f64 / POW10[decimals];
        Some((if negative { -v } else { v }, i))
    }

    /// Any field of a row whose fields are separated by the ASCII byte `sep`, from byte `i` of
    /// `line`: the bounds of the trimmed cell (as `str::trim` trims it), where the field ends
    /// (the separator's index or the end of the line), and the cell's value when it is empty (a
    /// gap) or a plain decimal among ASCII white space ([`plain`]); `None` leaves it to
    /// [`value`].
    #[inline(never)]
    fn separated_field(line: &str, mut i: usize, sep: u8) -> (usize, usize, usize, Option<f64>) {
        let b = line.as_bytes();
        let n = b.len();
        let field = i;
        while i < n && b[i] != sep && is_space(b[i]) {
            i += 1;
        }
        let start = i;
        let (v, after) = plain(b, i);
        i = after;
        let end = i;
        while i < n && b[i] != sep && is_space(b[i]) {
            i += 1;
        }
        if i == n || b[i] == sep {
            return (start, end, i, if start == end { Some(f64::NAN) } else { v });
        }
        // Something else: the cell runs to the next separator. An ASCII byte never occurs
        // inside a multi-byte character, so `field` and the separator are character boundaries.
        i = memchr::memchr(sep, &b[i..]).map_or(n, |p| i + p);
        let raw = &line[field..i];
        let trimmed = raw.trim_start();
        let start = field + raw.len() - trimmed.len();
        (start, start + trimmed.trim_end().len(), i, None)
    }

    /// The columns [`read_table`] fills, and what their cells are checked against.
    struct Filler<'s, 'a> {
        spec: &'s TableSpec<'a>,
        columns: Vec<Vec<f64>>,
        /// Whether each field is one of `spec.required`.
        required: Vec<bool>,
        /// `spec.decimals_of`, `usize::MAX` for none.
        decimals_of: usize,
        max_decimals: i64,
    }

    impl Filler<'_, '_> {
        /// Cell `j` (0-based) of the row at line `no`: `line[start..end]`, trimmed; `fast` is
        /// its value when the scan read it on the way ([`plain`], or `NaN` for an empty cell).
        #[inline(always)]
        fn cell(&mut self, no: usize, j: usize, line: &str, start: usize, end: usize, fast: Option<f64>) -> Result<(), InputError> {
            if let Some(v) = fast
                && j < self.columns.len()
                && j != self.decimals_of
                && !(v.is_nan() && self.required[j])
            {
                self.columns[j].push(v);
                return Ok(());
            }
            self.other_cell(no, j, &line[start..end])
        }

        /// [`Filler::cell`] for a cell the scan did not read, or one that needs more than its
        /// value: beyond the last column, a gap in a required column, the column whose decimals
        /// are measured.
        #[inline(never)]
        fn other_cell(&mut self, no: usize, j: usize, cell: &str) -> Result<(), InputError> {
            let spec = self.spec;
            let file = spec.file;
            if j >= spec.width {
                if cell.is_empty() {
                    return Ok(());
                }
                return Err(InputError::cell(
                    file,
                    no,
                    j + 1,
                    format!("unexpected value {} after the last column (expected {} fields: {})", quote(cell), spec.width, spec.layout),
                ));
            }
            let v = value(cell).ok_or_else(|| not_a_number(file, no, j + 1, cell))?;
            if v.is_nan() && self.required[j] {
                let what = spec.required.iter().find(|r| r.0 == j).map_or("a number", |r| r.1);
                let found = if cell.is_empty() { "an empty cell".to_string() } else { quote(cell) };
                return Err(InputError::cell(
                    file,
                    no,
                    j + 1,
                    format!("found {found} where {what} was expected (this column cannot have gaps)"),
                ));
            }
            if j == self.decimals_of {
                self.max_decimals = self.max_decimals.max(decimals(cell));
            }
            self.columns[j].push(v);
            Ok(())
        }

        /// The cells of a row whose fields are separated by the ASCII byte `sep` (as
        /// `line.split(sep)`, each field trimmed as `str::trim` does); returns the number of
        /// fields. Fields are read byte by byte, [`bare`] first, then [`separated_field`].
        fn separated_row(&mut self, no: usize, line: &str, sep: u8) -> Result<usize, InputError> {
            let b = line.as_bytes();
            let mut i = 0;
            let mut j = 0;
            loop {
                if let Some((v, end)) = bare(b, i, sep) {
                    self.cell(no, j, line, i, end, Some(v))?;
                    i = end;
                } else {
                    let (start, end, after, fast) = separated_field(line, i, sep);
                    self.cell(no, j, line, start, end, fast)?;
                    i = after;
                }
                j += 1;
                if i == b.len() {
                    return Ok(j);
                }
                i += 1;
            }
        }

        /// The cells of an ASCII row whose fields are separated by runs of white space (as
        /// `line.split_whitespace()`); returns the number of fields.
        fn spaced_row(&mut self, no: usize, line: &str) -> Result<usize, InputError> {
            let b = line.as_bytes();
            let n = b.len();
            let mut i = 0;
            let mut j = 0;
            loop {
                while i < n && is_space(b[i]) {
                    i += 1;
                }
                if i == n {
                    return Ok(j);
                }
                let start = i;
                let (v, after) = plain(b, i);
                i = after;
                let fast = if i == n || is_space(b[i]) {
                    v
                } else {
                    while i < n && !is_space(b[i]) {
                        i += 1;
                    }
                    None
                };
                self.cell(no, j, line, start, i, fast)?;
                j += 1;
            }
        }
    }

    /// Check that times (s) strictly increase; `column` is the 1-based time column.
    pub(super) fn check_increasing(file: &str, time: &[f64], first_line: usize, column: usize) -> Result<(), InputError> {
        for (i, w) in time.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(InputError::cell(
                    file,
                    first_line + i + 1,
                    column,
                    format!("time {} s is not after the previous row's {} s (expected strictly increasing times)", w[1], w[0]),
                ));
            }
        }
        Ok(())
    }

    /// A header text for a writer: tabs and line breaks would break the layout, so they become
    /// spaces.
    pub(super) fn clean(s: &str) -> std::borrow::Cow<'_, str> {
        if s.contains(['\t', '\r', '\n']) { s.replace(['\t', '\r', '\n'], " ").into() } else { s.into() }
    }

    /// Append a number: `gap` for a non-finite value, `{:.d$}` with fixed decimals, else the
    /// shortest text that parses back to the same `f64` (exponent form for very small or large
    /// magnitudes, which `{}` would spell out in hundreds of digits).
    pub(super) fn push_number(out: &mut String, v: f64, decimals: Option<usize>, gap: &str) {
        if !v.is_finite() {
            out.push_str(gap);
            return;
        }
        // Writing into a String cannot fail.
        let _ = match decimals {
            Some(d) => write!(out, "{v:.d$}"),
            None if v != 0.0 && (v.abs() < 1e-5 || v.abs() >= 1e16) => write!(out, "{v:e}"),
            None => write!(out, "{v}"),
        };
    }

    /// Every component of every signal, in file order, as a column to write.
    pub(super) fn component_columns(signals: &[super::Signal]) -> Vec<&[f64]> {
        signals.iter().flat_map(|s| (0..s.components.len()).map(|c| s.data.get(c).map_or(&[][..], Vec::as_slice))).collect()
    }

    /// Sample `i` of a column, a gap past its end (writers take `frames` as the row count).
    pub(super) fn sample(column: &[f64], i: usize) -> f64 {
        column.get(i).copied().unwrap_or(f64::NAN)
    }

    /// Append sample `i` of each column, each after a tab.
    pub(super) fn push_samples(out: &mut String, columns: &[&[f64]], i: usize, decimals: Option<usize>, gap: &str) {
        for column in columns {
            out.push('\t');
            push_number(out, sample(column, i), decimals, gap);
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// [`value`] as it was before its fast path: the definition.
        fn reference_value(cell: &str) -> Option<f64> {
            if cell.is_empty() || cell.trim_start_matches(['+', '-']).eq_ignore_ascii_case("nan") {
                return Some(f64::NAN);
            }
            cell.parse::<f64>().ok().filter(|v| v.is_finite())
        }

        /// [`read_table`] as it was before its byte-level scan: the definition.
        fn reference_table<'a>(lines: impl Iterator<Item = (usize, &'a str)>, spec: &TableSpec<'_>) -> Result<Table, InputError> {
            let file = spec.file;
            let mut columns: Vec<Vec<f64>> = vec![Vec::new(); spec.width];
            let mut required = vec![false; spec.width];
            for &(j, _) in spec.required {
                required[j] = true;
            }
            let mut first_line = 0;
            let mut rows = 0;
            let mut blank_at: Option<usize> = None;
            let mut max_decimals = 0;
            let decimals_of = spec.decimals_of.unwrap_or(usize::MAX);
            for (no, line) in lines {
                if line.trim().is_empty() {
                    if rows > 0 && blank_at.is_none() {
                        blank_at = Some(no);
                    }
                    continue;
                }
                if let Some(b) = blank_at {
                    return Err(InputError::row(
                        file,
                        b,
                        format!(
                            "blank line between data rows (row {no} holds more data; blank lines are allowed only at the end of the file)"
                        ),
                    ));
                }
                if rows == 0 {
                    first_line = no;
                }
                let mut count = 0;
                for (j, cell) in fields(line, spec.sep).enumerate() {
                    count = j + 1;
                    if j >= spec.width {
                        if cell.is_empty() {
                            continue;
                        }
                        return Err(InputError::cell(
                            file,
                            no,
                            j + 1,
                            format!(
                                "unexpected value {} after the last column (expected {} fields: {})",
                                quote(cell),
                                spec.width,
                                spec.layout
                            ),
                        ));
                    }
                    let v = reference_value(cell).ok_or_else(|| not_a_number(file, no, j + 1, cell))?;
                    if v.is_nan() && required[j] {
                        let what = spec.required.iter().find(|r| r.0 == j).map_or("a number", |r| r.1);
                        let found = if cell.is_empty() { "an empty cell".to_string() } else { quote(cell) };
                        return Err(InputError::cell(
                            file,
                            no,
                            j + 1,
                            format!("found {found} where {what} was expected (this column cannot have gaps)"),
                        ));
                    }
                    if j == decimals_of {
                        max_decimals = max_decimals.max(decimals(cell));
                    }
                    columns[j].push(v);
                }
                if count < spec.width {
                    return Err(InputError::cell(
                        file,
                        no,
                        count + 1,
                        format!("the row ends after {count} fields (expected {} fields: {})", spec.width, spec.layout),
                    ));
                }
                rows += 1;
            }
            if rows == 0 {
                return Err(InputError::file(
                    file,
                    format!("the file has no data rows (expected rows of numbers after the header, which ends at row {})", spec.header_end),
                ));
            }
            Ok(Table { columns, first_line, rows, max_decimals })
        }

        /// A small deterministic generator (64-bit LCG, high bits).
        struct Lcg(u64);
        impl Lcg {
            fn next(&mut self) -> u64 {
                self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                self.0 >> 33
            }
            fn below(&mut self, n: usize) -> usize {
                (self.next() % n as u64) as usize
            }
        }

        fn same(a: Option<f64>, b: Option<f64>) -> bool {
            match (a, b) {
                (Some(x), Some(y)) => x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                (None, None) => true,
                _ => false,
            }
        }

        #[test]
        fn value_agrees_with_the_definition() {
            let cells = [
                "",
                "0",
                "-0",
                "+0",
                "-0.0",
                "0.000000",
                "-0.000000",
                "5.",
                ".5",
                "+.5",
                "-.5",
                ".",
                "-",
                "+",
                "+-1",
                "--1",
                "1.2.3",
                "00012",
                "1e5",
                "1E-3",
                "1.5e-3",
                "e5",
                "1e",
                "inf",
                "-inf",
                "+Infinity",
                "INF",
                "nan",
                "NaN",
                "-nan",
                "+-NaN",
                "--nan",
                "nan1",
                "1e400",
                "-1e400",
                "1e-400",
                "9007199254740992",
                "9007199254740993",
                "9007199254740991",
                "900719925474099.3",
                "1234567890123456789",
                "12345678901234567890",
                "0.0000000000000000000001",
                "0.00000000000000000000001",
                "0.1234567890123456789",
                "123456789012345678.9",
                "617.247620",
                "-88.909790",
                "101.5119767",
                "1,5",
                " 1",
                "1 ",
                "0x10",
                "١",
                "1\u{a0}",
            ];
            for c in cells {
                assert!(same(value(c), reference_value(c)), "{c:?}: {:?} vs {:?}", value(c), reference_value(c));
            }
            let mut r = Lcg(7);
            let alphabet = b"0123456789012345678901234567890123456789..--+eE ";
            for _ in 0..200_000 {
                let len = 1 + r.below(24);
                let s: String = (0..len).map(|_| alphabet[r.below(alphabet.len())] as char).collect();
                assert!(same(value(&s), reference_value(&s)), "{s:?}: {:?} vs {:?}", value(&s), reference_value(&s));
            }
            // Plain decimals of every length and point position, signs and leading zeros.
            for _ in 0..300_000 {
                let digits = 1 + r.below(20);
                let mut s = String::new();
                match r.below(3) {
                    0 => s.push('-'),
                    1 => s.push('+'),
                    _ => {}
                }
                let point = r.below(digits + 2);
                for k in 0..digits {
                    if k == point {
                        s.push('.');
                    }
                    let d = if r.below(8) == 0 { 9 } else { r.below(10) };
                    s.push((b'0' + d as u8) as char);
                }
                assert!(same(value(&s), reference_value(&s)), "{s:?}: {:?} vs {:?}", value(&s), reference_value(&s));
                // Followed by more text, as in a row (the 8-byte steps see past the number).
                for tail in ["\t", "\t1234567890", ",x", " 12345678901234567890", "e5"] {
                    let padded = format!("{s}{tail}");
                    let (v, end) = plain(padded.as_bytes(), 0);
                    let (alone, alone_end) = plain(s.as_bytes(), 0);
                    assert!(end == alone_end && same(v, alone), "{padded:?}");
                }
            }
        }

        #[test]
        fn is_blank_agrees_with_trim() {
            for l in ["", " ", "\t \r", "\u{a0}", " \u{a0} x", "\u{2003}\t", "\u{85}", "x", " 1", "\x0b\x0c", "\x1c", "é"] {
                assert_eq!(is_blank(l), l.trim().is_empty(), "{l:?}");
            }
        }

        #[test]
        fn read_table_agrees_with_the_definition() {
            let cells = [
                "1",
                "2.5",
                "-3.25",
                " 4 ",
                "  617.247620",
                "0.000000",
                "-0",
                "",
                " ",
                "NaN",
                "nan",
                "-NaN",
                "+-nan",
                "inf",
                "1e3",
                "1.5e-3",
                "1,5",
                "abc",
                "1 2",
                "\u{a0}7\u{a0}",
                "\u{2003}",
                "é",
                "\r",
                "\x0b8\x0c",
                "5.",
                ".5",
                ".",
                "-",
                "12345678901234567890",
                "0.00000000000000000000001",
                "9007199254740993",
                "\t",
                ",",
                "  ",
                "\t\t",
                "0.0017",
                "1E2",
            ];
            let mut r = Lcg(11);
            let mut checked = 0;
            for round in 0..20_000 {
                let sep = [Sep::Tab, Sep::Comma, Sep::TabOrSpace][round % 3];
                let width = 1 + r.below(4);
                let joiner = match sep {
                    Sep::Comma => ",",
                    Sep::Tab => "\t",
                    Sep::TabOrSpace if r.below(2) == 0 => "\t",
                    Sep::TabOrSpace => ["  ", " ", "\u{a0}", "\r "][r.below(4)],
                };
                let mut text = String::new();
                for _ in 0..r.below(5) {
                    let n = if r.below(4) == 0 { r.below(width + 3) } else { width };
                    let row: Vec<&str> = (0..n)
                        .map(|_| {
                            let common = [
                                "1",
                                "-2.5",
                                "0.017",
                                "  3.0",
                                "617.247620",
                                "-0.37898285",
                                "101.5119767",
                                "0.00000000",
                                "12345678.123456789",
                            ];
                            if r.below(3) == 0 { cells[r.below(cells.len())] } else { common[r.below(common.len())] }
                        })
                        .collect();
                    text.push_str(&row.join(joiner));
                    if r.below(6) == 0 {
                        text.push_str(joiner);
                    }
                    text.push('\n');
                    if r.below(10) == 0 {
                        text.push_str(["", " ", "\t", "\u{a0}"][r.below(4)]);
                        text.push('\n');
                    }
                }
                let required: Vec<(usize, &str)> = (0..width).filter(|_| r.below(3) == 0).map(|j| (j, "a required number")).collect();
                let spec = TableSpec {
                    file: "t.txt",
                    width,
                    sep,
                    required: &required,
                    layout: "the layout",
                    header_end: 3,
                    decimals_of: (r.below(2) == 0).then(|| r.below(width)),
                    rows_hint: r.below(4),
                };
                let new = read_table(lines(&text), &spec);
                let old = reference_table(lines(&text), &spec);
                match (&new, &old) {
                    (Ok(a), Ok(b)) => {
                        checked += 1;
                        assert_eq!((a.first_line, a.rows, a.max_decimals), (b.first_line, b.rows, b.max_decimals), "{text:?}");
                        let bits =
                            |t: &Table| t.columns.iter().map(|c| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>();
                        assert_eq!(bits(a), bits(b), "{text:?}");
                    }
                    (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{text:?}"),
                    _ => panic!("{text:?}: {:?} vs {:?}", new.as_ref().err(), old.as_ref().err()),
                }
            }
            assert!(checked > 1000, "only {checked} tables read without error");
        }
    }
}

/// A number as every CSV and table of KneeLoad writes it: `decimals` places, empty when not
/// finite, and no minus sign on a value that rounds to zero (that sign is round-off, and differs
/// between platforms' maths libraries: natively and in the browser).
pub fn fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// A number at full precision, as the CSVs write times: the shortest decimal text that reads
/// back to the same `f64` (Rust's `Display`: `1/120` is `0.008333333333333333`, never an
/// exponent), empty when not finite, `0` for `-0`.
pub fn exact(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    // `+ 0.0` turns -0 into +0 and leaves every other value as it is.
    format!("{}", v + 0.0)
}
