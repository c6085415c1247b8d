//! C3D, the gait labs' binary format (c3d.org), read with the `c3dio` crate.
//!
//! Why `c3dio`: pure Rust, it parses from a byte slice (the page hands the dropped file's bytes
//! over, no file system), it builds for wasm32 with no C toolchain, and it reads all three
//! processor types (Intel, DEC, SGI/MIPS), integer and float data, the FORCE_PLATFORM and
//! EVENT parameters; it also writes C3D, which the tests use to make their files. Its own
//! centre-of-pressure formula ignores the plate's orientation and its transducer offset, so the
//! plate mechanics are done here ([`plate_wrench`]); before it sees a file, the header and the
//! parameter section's placement are checked here, so that a truncated or foreign file gets a
//! precise message rather than whatever the parser trips on.
//!
//! One file, two readings, like Nexus's CSV (both on one clock: point frame `k` of the file at
//! `(first_frame - 1 + k) / point rate`, analog sample `j` at `(first_frame - 1) / point rate +
//! j / analog rate`):
//! - format `c3d`: the markers (POINT group), each a 3-component `TARGET` [`Signal`] named by
//!   its POINT:LABELS entry (a subject prefix `Name:` that all prefixed labels share dropped),
//!   in the file's POINT:UNITS ([`SignalFile::length_unit`]). A sample whose residual is
//!   negative (the C3D mark of an invalid point) or that is exactly (0, 0, 0) is a gap (NaN).
//!   Points a model wrote (those POINT:ANGLES, FORCES, MOMENTS, POWERS, SCALARS or REACTIONS
//!   name: Plug-in Gait's joint angles and kinetics) are not markers and are left out.
//! - format `c3d-analog`: the analog samples. Every plate of FORCE_PLATFORM as three signals,
//!   `FORCE:FPn`, `COFP:FPn` and `FREEMOMENT:FPn` (n from 1): the ground reaction ON THE
//!   SUBJECT (N), its centre of pressure on the plate's surface (m; `length_unit` is `m`) and
//!   the free moment about the plate's normal (N·m), in the file's lab frame; then every analog
//!   channel as a 1-component `ANALOG` signal named by ANALOG:LABELS, in ANALOG:UNITS (scaled
//!   by ANALOG:SCALE, GEN_SCALE and OFFSET as the file says): EMG is read from these.

use super::{FileFormat, ParseOptions, PlateBaseline, Signal, SignalFile};
use crate::error::InputError;
use crate::geom::Vec3;
use std::collections::BTreeMap;

/// What a C3D file is, for messages.
const EXPECTED: &str =
    "a C3D file (c3d.org): a 512-byte header block whose second byte is 80, a parameter section, then the 3D and analog data";

/// Processor type byte (parameter section, 4th byte) -> name.
fn processor_name(code: u8) -> Option<&'static str> {
    match code {
        84 => Some("Intel"),
        85 => Some("DEC"),
        86 => Some("SGI/MIPS"),
        _ => None,
    }
}

/// Whether `bytes` start like a C3D file, even a damaged one: the header's key byte (0x50)
/// after a parameter block number below 20, and a known processor type where the parameter
/// section should start, when the file reaches it. (Text never starts with a control byte.)
pub fn looks_like_c3d(bytes: &[u8]) -> bool {
    if bytes.len() < 2 || bytes[1] != 0x50 || !(2..20).contains(&bytes[0]) {
        return false;
    }
    let at = (bytes[0] as usize - 1) * 512 + 3;
    bytes.get(at).is_none_or(|c| processor_name(*c).is_some())
}

/// The header's 16-bit word `k` (1-based, as c3d.org numbers them) in the file's byte order.
fn word(bytes: &[u8], k: usize, big_endian: bool) -> u16 {
    let b = [bytes[2 * (k - 1)], bytes[2 * (k - 1) + 1]];
    if big_endian { u16::from_be_bytes(b) } else { u16::from_le_bytes(b) }
}

/// What the header says about the layout (checked against the file's length).
struct Layout {
    processor: &'static str,
    first_frame: usize,
    frames: usize,
    /// The events of the EVENT group, read here (c3dio indexes the header by them unchecked).
    events: Vec<super::FileEvent>,
    /// Byte offset of EVENT:USED's value and its type, to hide the events from c3dio.
    event_used: Option<(usize, i8)>,
    /// Points that are model outputs (POINT:ANGLES, FORCES, MOMENTS, POWERS ...), not markers.
    model_outputs: Vec<String>,
    /// Per force plate, its calibration matrix when it is TYPE 4 ([`ParameterFacts`]).
    cal_matrices: Vec<Option<[[f64; 6]; 6]>>,
}

/// Check the header block and the parameter section's placement; the number of frames the
/// header announces.
fn structure(bytes: &[u8], file: &str) -> Result<Layout, InputError> {
    let err = |m: String| InputError::file(file, m);
    if bytes.len() >= 2 && bytes.len() < 512 && bytes[1] != 0x50 {
        return Err(err(format!(
            "not a C3D file: the header's second byte is {}, expected 80 (0x50, the C3D key); expected {EXPECTED}",
            bytes[1]
        )));
    }
    if bytes.len() < 512 {
        return Err(err(format!("truncated: {} bytes, but {EXPECTED}", bytes.len())));
    }
    if bytes[1] != 0x50 {
        return Err(err(format!(
            "not a C3D file: the header's second byte is {}, expected 80 (0x50, the C3D key); expected {EXPECTED}",
            bytes[1]
        )));
    }
    let block = bytes[0] as usize;
    if block < 2 {
        return Err(err(format!(
            "wrong parameter block: the header's first byte puts the parameter \
             section at block {block}, expected 2 or later (block 1 is the header)"
        )));
    }
    let start = (block - 1) * 512;
    if bytes.len() < start + 4 {
        return Err(err(format!(
            "truncated: the parameter section should start at byte {} (block {block}), but the file has {} bytes",
            start + 1,
            bytes.len()
        )));
    }
    let code = bytes[start + 3];
    let processor = processor_name(code).ok_or_else(|| {
        err(format!(
            "wrong processor type {code} (parameter section, byte {}): expected 84 \
             (Intel), 85 (DEC) or 86 (SGI/MIPS); the file is damaged or not a C3D file",
            start + 4
        ))
    })?;
    let blocks = bytes[start + 2] as usize;
    if blocks == 0 {
        return Err(err(format!("wrong parameter block: the parameter section (byte {}) says it has 0 blocks", start + 3)));
    }
    if bytes.len() < start + blocks * 512 {
        return Err(err(format!(
            "truncated: the parameter section has {blocks} blocks of 512 bytes from byte {}, but the file ends after {} bytes",
            start + 1,
            bytes.len()
        )));
    }
    if block != 2 {
        return Err(err(format!(
            "wrong parameter block: the header puts the parameter section at block {block}; files \
             with it right after the header (block 2), as every current writer makes them, are read"
        )));
    }
    let big = code == 86;
    let points = word(bytes, 2, big) as usize;
    let analog_per_frame = word(bytes, 3, big) as usize;
    let first_frame = word(bytes, 4, big) as usize;
    let last_frame = word(bytes, 5, big) as usize;
    let data_block = word(bytes, 9, big) as usize;
    if first_frame == 0 || last_frame < first_frame {
        return Err(err(format!(
            "wrong header: frames {first_frame} to {last_frame} (header words 4 \
             and 5); expected a first frame from 1 and a last frame not before it"
        )));
    }
    if data_block < block + blocks {
        return Err(err(format!(
            "wrong data block: the header puts the data at block {data_block}, expected \
             block {} or later (after the parameter section, blocks {block} to {})",
            block + blocks,
            block + blocks - 1
        )));
    }
    let data_start = (data_block - 1) * 512;
    if bytes.len() < data_start {
        return Err(err(format!(
            "truncated: the data should start at block {data_block} (byte {}), but the file has {} bytes",
            data_start + 1,
            bytes.len()
        )));
    }
    let params = parameter_structure(&bytes[512..data_start], code, file)?;
    let channels = params.analog_used;
    let per_channel = word(bytes, 10, big) as usize;
    if channels > 0 && channels * per_channel != analog_per_frame {
        return Err(err(format!(
            "wrong parameter block: ANALOG:USED says {channels} channels of {per_channel} samples a frame \
             (header word 10), but the header's word 3 says {analog_per_frame} analog samples a frame"
        )));
    }
    // Events in the header: at most 18 (words 153-188 hold their times).
    if word(bytes, 150, big) == 12345 && word(bytes, 151, big) > 18 {
        return Err(err(format!("the header lists {} events, at most 18 fit in it (words 150-198)", word(bytes, 151, big))));
    }
    // The scale factor's sign says float (negative) or integer data: its sign bit sits in the
    // 4th byte for Intel, the 1st for SGI/MIPS and the 2nd for DEC.
    let sign_byte = match code {
        84 => bytes[15],
        86 => bytes[12],
        _ => bytes[13],
    };
    let float = sign_byte & 0x80 != 0;
    let frames = if last_frame >= first_frame { last_frame - first_frame + 1 } else { 0 };
    let per_frame = points * if float { 16 } else { 8 } + analog_per_frame * if float { 4 } else { 2 };
    if per_frame > 0 && bytes.len() < data_start + frames * per_frame {
        let held = (bytes.len() - data_start) / per_frame;
        return Err(err(format!(
            "truncated: the header announces {frames} frames (frames {first_frame} to \
             {last_frame}), the data section holds {held} ({} of the {} bytes they need)",
            bytes.len() - data_start,
            frames * per_frame
        )));
    }
    Ok(Layout {
        processor,
        first_frame: first_frame.max(1),
        frames,
        events: params.events,
        event_used: params.event_used.map(|(at, k)| (at + 512, k)),
        model_outputs: params.model_outputs,
        cal_matrices: params.cal_matrices,
    })
}

/// What [`parameter_structure`] finds.
struct ParameterFacts {
    analog_used: usize,
    events: Vec<super::FileEvent>,
    event_used: Option<(usize, i8)>,
    model_outputs: Vec<String>,
    /// Per force plate, its FORCE_PLATFORM:CAL_MATRIX when it is TYPE 4 (rows: Fx Fy Fz Mx My
    /// Mz; columns: its six channels).
    cal_matrices: Vec<Option<[[f64; 6]; 6]>>,
}

/// A 4-byte float of processor `code` (DEC floats are VAX F: words swapped, 4 times IEEE).
fn float_of(b: [u8; 4], code: u8) -> f32 {
    match code {
        86 => f32::from_be_bytes(b),
        85 => f32::from_le_bytes([b[2], b[3], b[0], b[1]]) / 4.0,
        _ => f32::from_le_bytes(b),
    }
}

/// Walk the parameter section `p` (blocks 2 .. data, as the parser reads it) record by record,
/// checking that every record lies inside it and that the parameters the parser relies on have
/// the shapes it expects; a precise message otherwise. (c3dio indexes these without checks.)
fn parameter_structure(p: &[u8], code: u8, file: &str) -> Result<ParameterFacts, InputError> {
    let big = code == 86;
    let bad =
        |at: usize, m: String| InputError::file(file, format!("wrong parameter block: {m} (parameter section, byte {})", 512 + at + 1));
    let u16_at = |i: usize| if big { u16::from_be_bytes([p[i], p[i + 1]]) } else { u16::from_le_bytes([p[i], p[i + 1]]) };
    let mut groups: BTreeMap<i16, String> = BTreeMap::new();
    // (group id, name) -> (type, dims, first data byte)
    let mut params: Vec<(i8, String, i8, Vec<usize>, usize)> = Vec::new();
    let mut index = 4;
    while index + 1 < p.len() {
        let id = p[index + 1] as i8;
        if id == 0 {
            break;
        }
        if p[index] == 0x80 || p[index + 1] == 0x80 {
            return Err(bad(index, "a record's name length or group number is -128".into()));
        }
        let n = (p[index] as i8).unsigned_abs() as usize;
        let name_end = index + 2 + n;
        if name_end + 2 > p.len() {
            return Err(bad(index, format!("a record's name ({n} characters) runs past the section's end")));
        }
        let name = String::from_utf8_lossy(&p[index + 2..name_end]).trim().to_ascii_uppercase();
        let next = u16_at(name_end) as usize + name_end;
        let mut i = name_end + 2;
        if id < 0 {
            if i >= p.len() || i + 1 + p[i] as usize > p.len() {
                return Err(bad(index, format!("group {name}'s description runs past the section's end")));
            }
            groups.insert(-(id as i16), name);
        } else {
            if i + 2 > p.len() {
                return Err(bad(index, format!("parameter {name} is cut off")));
            }
            let kind = p[i] as i8;
            let size = match kind {
                -1 | 1 => 1,
                2 => 2,
                4 => 4,
                other => {
                    return Err(bad(
                        i,
                        format!("parameter {name} has data type {other}, expected -1 (characters), 1 (bytes), 2 (integers) or 4 (floats)"),
                    ));
                }
            };
            let nd = p[i + 1] as usize;
            i += 2;
            if i + nd > p.len() {
                return Err(bad(i, format!("parameter {name}'s dimensions run past the section's end")));
            }
            let dims: Vec<usize> = p[i..i + nd].iter().map(|d| *d as usize).collect();
            i += nd;
            // Checked: a damaged record can claim up to 255 dimensions of 255; c3dio multiplies
            // the non-zero ones, so they must fit too.
            let fits = |ds: Vec<usize>| ds.into_iter().try_fold(size as usize, |a: usize, d| a.checked_mul(d)).filter(|l| *l <= p.len());
            let (Some(len), Some(_)) = (fits(dims.clone()), fits(dims.iter().copied().filter(|d| *d != 0).collect())) else {
                return Err(bad(i, format!("parameter {name}'s dimensions {dims:?} exceed the parameter section")));
            };
            if i + len + 1 > p.len() || i + len + 1 + p[i + len] as usize > p.len() {
                return Err(bad(i, format!("parameter {name}'s data ({len} bytes) run past the section's end")));
            }
            params.push((id, name, kind, dims, i));
        }
        index = next;
    }
    let count = |dims: &[usize]| dims.iter().product::<usize>();
    let find = |group: &str, name: &str| {
        params
            .iter()
            .find(|(g, n, ..)| n == name && groups.get(&(*g as i16)).is_some_and(|gn| gn == group))
            .map(|(_, _, k, d, at)| (*k, d.clone(), *at))
    };
    // An integer scalar (USED): its value, or an error when it has no element.
    let used = |group: &str| -> Result<Option<usize>, InputError> {
        match find(group, "USED") {
            None => Ok(None),
            Some((k, d, at)) => {
                if count(&d) == 0 || !(k == 2 || k == 1) {
                    return Err(bad(at, format!("{group}:USED holds no integer")));
                }
                Ok(Some(if k == 2 { u16_at(at) as i16 as usize } else { p[at] as usize }))
            }
        }
    };
    // Characters arrays (LABELS ...) count their entries in the last dimension.
    let entries = |d: &[usize], kind: i8| {
        if kind == -1 { if d.len() >= 2 { d[1..].iter().product() } else { usize::from(!d.is_empty()) } } else { count(d) }
    };
    used("POINT")?;
    for (group, name) in
        [("POINT", "RATE"), ("POINT", "SCALE"), ("ANALOG", "RATE"), ("ANALOG", "GEN_SCALE"), ("ANALOG", "BITS"), ("POINT", "FRAMES")]
    {
        if let Some((_, d, at)) = find(group, name)
            && count(&d) == 0
        {
            return Err(bad(at, format!("{group}:{name} holds no value")));
        }
    }
    if let Some(n) = used("ANALOG")?
        && n > 0
    {
        for name in ["SCALE", "OFFSET", "LABELS", "UNITS"] {
            if let Some((k, d, at)) = find("ANALOG", name)
                && entries(&d, k) < n
            {
                return Err(bad(at, format!("ANALOG:{name} has {} entries, but ANALOG:USED says {n} channels", entries(&d, k))));
            }
        }
    }
    let mut cal_matrices = Vec::new();
    if let Some(n) = used("FORCE_PLATFORM")?
        && n > 0
    {
        for (name, per) in [("TYPE", 1), ("CHANNEL", 6), ("CORNERS", 12), ("ORIGIN", 3)] {
            match find("FORCE_PLATFORM", name) {
                None => {
                    return Err(InputError::file(
                        file,
                        format!("wrong parameter block: FORCE_PLATFORM:USED says {n} plates, but FORCE_PLATFORM:{name} is missing"),
                    ));
                }
                Some((_, d, at)) if count(&d) < per * n => {
                    return Err(bad(
                        at,
                        format!("FORCE_PLATFORM:{name} has {} values, but FORCE_PLATFORM:USED says {n} plates ({per} each)", count(&d)),
                    ));
                }
                _ => {}
            }
        }
        let types = plate_types(find("FORCE_PLATFORM", "TYPE"), n, &u16_at, p, file)?;
        if types.contains(&3)
            && let Some((_, d, at)) = find("FORCE_PLATFORM", "CHANNEL")
            && d.first().is_none_or(|rows| *rows < 8)
        {
            return Err(bad(
                at,
                format!(
                    "FORCE_PLATFORM:CHANNEL has {d:?} dimensions, but a TYPE 3 plate needs \
                     8 channels (Fx12 Fx34 Fy14 Fy23 Fz1 Fz2 Fz3 Fz4): expected [8, {n}]"
                ),
            ));
        }
        cal_matrices = calibration_matrices(find("FORCE_PLATFORM", "CAL_MATRIX"), &types, code, p, file)?;
    }
    // Character arrays ([length, n]) as trimmed strings.
    let strings_of = |group: &str, name: &str| -> Vec<String> {
        match find(group, name) {
            Some((-1, d, at)) if d.len() == 2 => {
                (0..d[1]).map(|k| String::from_utf8_lossy(&p[at + k * d[0]..at + (k + 1) * d[0]]).trim().to_string()).collect()
            }
            Some((-1, d, at)) if d.len() == 1 => vec![String::from_utf8_lossy(&p[at..at + d[0]]).trim().to_string()],
            _ => Vec::new(),
        }
    };
    // The points that are a model's outputs, not markers (Plug-in Gait writes its joint angles,
    // forces, moments and powers as points, named in these parameters).
    let model_outputs: Vec<String> = ["ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"]
        .iter()
        .flat_map(|n| strings_of("POINT", n))
        .filter(|l| !l.is_empty())
        .collect();
    // Events: EVENT:USED of them, CONTEXTS and LABELS (characters, [length, n]) and TIMES
    // (floats, [2, n]: minutes and seconds).
    let mut events = Vec::new();
    let event_used = find("EVENT", "USED").map(|(k, _, at)| (at, k));
    if let Some(n) = used("EVENT")?
        && n > 0
    {
        let (contexts, labels) = (strings_of("EVENT", "CONTEXTS"), strings_of("EVENT", "LABELS"));
        let times: Vec<f64> = match find("EVENT", "TIMES") {
            Some((4, d, at)) if d.len() == 2 && d[0] == 2 => (0..d[1])
                .map(|k| {
                    let f = |j: usize| float_of([p[at + j], p[at + j + 1], p[at + j + 2], p[at + j + 3]], code) as f64;
                    60.0 * f(8 * k) + f(8 * k + 4)
                })
                .collect(),
            // One value per event, seconds: how some writers (c3dio among them) store it.
            Some((4, d, at)) if d.len() == 1 => {
                (0..d[0]).map(|k| float_of([p[at + 4 * k], p[at + 4 * k + 1], p[at + 4 * k + 2], p[at + 4 * k + 3]], code) as f64).collect()
            }
            _ => {
                return Err(InputError::file(
                    file,
                    format!("wrong parameter block: EVENT:USED says {n} events, but EVENT:TIMES is missing or not [2, n] floats"),
                ));
            }
        };
        if times.len() < n || labels.len() < n {
            return Err(InputError::file(
                file,
                format!(
                    "wrong parameter block: EVENT:USED says {n} events, but EVENT:TIMES has {} and EVENT:LABELS {}",
                    times.len(),
                    labels.len()
                ),
            ));
        }
        for k in 0..n {
            events.push(super::FileEvent {
                context: contexts.get(k).cloned().unwrap_or_default(),
                label: labels[k].clone(),
                time_s: times[k],
            });
        }
        events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }
    Ok(ParameterFacts { analog_used: used("ANALOG")?.unwrap_or(0), events, event_used, model_outputs, cal_matrices })
}

/// The FORCE_PLATFORM:TYPE of each of the `n` plates, refused unless it is a type read here
/// (2, 3 or 4). `found` is the parameter's (type, dimensions, first data byte).
fn plate_types(
    found: Option<(i8, Vec<usize>, usize)>,
    n: usize,
    u16_at: &dyn Fn(usize) -> u16,
    p: &[u8],
    file: &str,
) -> Result<Vec<i16>, InputError> {
    let Some((kind, _, at)) = found else { return Ok(Vec::new()) };
    let types: Vec<i16> = (0..n).map(|k| if kind == 2 { u16_at(at + 2 * k) as i16 } else { p[at + k] as i8 as i16 }).collect();
    for (k, t) in types.iter().enumerate() {
        if !(2..=4).contains(t) {
            let what = match t {
                1 => "Fx Fy Fz, the centre of pressure and the free moment",
                5..=12 | 21 => "a vendor's extension of the C3D standard",
                _ => "not a C3D plate type",
            };
            return Err(InputError::file(
                file,
                format!(
                    "force plate {} is FORCE_PLATFORM:TYPE {t} ({what}): types 2 (Fx Fy Fz Mx My Mz), \
                     3 (Kistler's eight channels) and 4 (six channels and a CAL_MATRIX) are read; \
                     export this plate as one of those, or the plates as text (Visual3D, Nexus CSV)",
                    k + 1
                ),
            ));
        }
    }
    Ok(types)
}

/// The calibration matrix of each TYPE 4 plate (`None` for the others), read from
/// FORCE_PLATFORM:CAL_MATRIX: floats [6, 6, m], stored a column at a time (c3d.org: element
/// (1,1,1) first, (6,1,1) ends the first column). `m` is either every plate, or the TYPE 4
/// plates only, in order (writers do both); any other count is refused.
fn calibration_matrices(
    found: Option<(i8, Vec<usize>, usize)>,
    types: &[i16],
    code: u8,
    p: &[u8],
    file: &str,
) -> Result<Vec<Option<[[f64; 6]; 6]>>, InputError> {
    let calibrated: Vec<usize> = (0..types.len()).filter(|&k| types[k] == 4).collect();
    let Some(&first) = calibrated.first() else { return Ok(vec![None; types.len()]) };
    let Some((kind, dims, at)) = found else {
        return Err(InputError::file(
            file,
            format!(
                "force plate {} is FORCE_PLATFORM:TYPE 4, but FORCE_PLATFORM:CAL_MATRIX (its 6 x 6 calibration matrix) is missing",
                first + 1
            ),
        ));
    };
    let values = dims.iter().product::<usize>();
    if kind != 4 || dims.len() < 2 || dims[0] != 6 || dims[1] != 6 || values % 36 != 0 {
        return Err(InputError::file(
            file,
            format!(
                "wrong parameter block: FORCE_PLATFORM:CAL_MATRIX has type {kind} and dimensions {dims:?}, expected floats [6, 6, plates]"
            ),
        ));
    }
    let held = values / 36;
    let slot = |k: usize| {
        if held >= types.len() {
            Some(k)
        } else if held == calibrated.len() {
            calibrated.iter().position(|c| *c == k)
        } else {
            None
        }
    };
    let mut out = vec![None; types.len()];
    for &k in &calibrated {
        let Some(m) = slot(k) else {
            return Err(InputError::file(
                file,
                format!(
                    "wrong parameter block: FORCE_PLATFORM:CAL_MATRIX holds {held} \
                     matrices, expected one per plate ({}) or one per TYPE 4 plate ({})",
                    types.len(),
                    calibrated.len()
                ),
            ));
        };
        let mut c = [[0.0; 6]; 6];
        for (col, column) in (0..6).map(|col| (col, at + 4 * (36 * m + 6 * col))) {
            for (row, r) in c.iter_mut().enumerate() {
                let b = column + 4 * row;
                r[col] = float_of([p[b], p[b + 1], p[b + 2], p[b + 3]], code) as f64;
            }
        }
        if c.iter().flatten().any(|v| !v.is_finite()) || c.iter().flatten().all(|v| *v == 0.0) {
            return Err(InputError::file(
                file,
                format!("FORCE_PLATFORM:CAL_MATRIX of plate {}: the matrix is zero or not finite, expected the plate's calibration", k + 1),
            ));
        }
        out[k] = Some(c);
    }
    Ok(out)
}

/// The parser's error in plain words.
fn parse_error(e: c3dio::C3dParseError) -> String {
    use c3dio::C3dParseError as E;
    match e {
        E::InvalidProcessorType => "wrong processor type: expected 84 (Intel), 85 (DEC) or 86 (SGI/MIPS)".into(),
        E::InvalidParameterStartBlock
        | E::InvalidParametersOffset
        | E::InvalidParameterData
        | E::InvalidNextParameter
        | E::InvalidGroupId => {
            format!("wrong parameter block: the parameter section cannot be read ({e:?}); the file is damaged")
        }
        E::MissingGroup(g) | E::GroupNotFound(g) => format!("the parameter section has no {g} group"),
        E::MissingParameter(p) | E::RequiredParameterNotFound(p) => format!("the parameter section lacks {p}"),
        E::ParameterNotFound(g, p) => format!("the parameter section lacks {g}:{p}"),
        E::InsufficientBlocks(what) => format!("truncated: the file ends inside its {what} section"),
        E::NotEnoughData => "truncated: the data section is shorter than the header says".into(),
        E::AnalogBytesPerFrameMismatch | E::AnalogOffsetScaleMismatch | E::InsufficientAnalogOffsets => {
            format!(
                "wrong parameter block: the ANALOG parameters disagree with each other or with \
                 the header ({e:?}: channels, samples per frame, SCALE and OFFSET must match)"
            )
        }
        E::FrameRateMismatch(a, b) => format!("wrong parameter block: the header's frame rate {a} Hz and POINT:RATE {b} Hz disagree"),
        E::ScaleFactorMismatch(a, b) => format!("wrong parameter block: the header's scale factor {a} and POINT:SCALE {b} disagree"),
        E::NumFramesMismatch(a, b) => format!("wrong parameter block: the header's {a} frames and POINT:FRAMES {b} disagree"),
        E::InvalidData(p, what) => format!("wrong parameter block: {what} is malformed (dimensions {:?})", p.dimensions),
        E::InvalidParameterFormat(what) | E::InvalidParameterDimensions(what) | E::InvalidParameterType(what) => {
            format!("wrong parameter block: {what} is malformed")
        }
        other => format!("wrong parameter block: the file cannot be read as C3D ({other:?})"),
    }
}

/// Parse with `c3dio`, after the checks above. Natively a panic inside the parser (a
/// malformed parameter section it does not guard against) becomes an error too.
fn read(bytes: &[u8], file: &str) -> Result<(c3dio::C3d, Layout), InputError> {
    let layout = structure(bytes, file)?;
    // The events are read above; c3dio would index the header by EVENT:USED unchecked, so it
    // gets a copy with no events (EVENT:USED 0, the header's event key cleared).
    let hidden;
    let bytes = match layout.event_used {
        Some((at, kind))
            if bytes[at..at + kind.unsigned_abs() as usize].iter().any(|b| *b != 0) || bytes[298..302].iter().any(|b| *b != 0) =>
        {
            let mut b = bytes.to_vec();
            b[at..at + kind.unsigned_abs() as usize].fill(0);
            b[298..302].fill(0);
            hidden = b;
            &hidden[..]
        }
        _ => bytes,
    };
    #[cfg(not(target_arch = "wasm32"))]
    let parsed = std::panic::catch_unwind(|| c3dio::C3d::from_bytes(bytes).map_err(Box::new)).map_err(|_| {
        InputError::file(
            file,
            "wrong parameter block: the parameter section is malformed (the C3D parser could not follow it); the file is damaged",
        )
    })?;
    #[cfg(target_arch = "wasm32")]
    let parsed = c3dio::C3d::from_bytes(bytes).map_err(Box::new);
    let c3d = parsed.map_err(|e| InputError::file(file, parse_error(*e)))?;
    Ok((c3d, layout))
}

/// Parse C3D `bytes` as `format` ([`FileFormat::C3d`]: markers; [`FileFormat::C3dAnalog`]:
/// plates and analog channels). `file` names the file in messages.
pub fn parse(bytes: &[u8], file: &str, format: FileFormat, options: ParseOptions) -> Result<SignalFile, InputError> {
    let parsed = Parsed::new(bytes, file)?;
    match format {
        FileFormat::C3dAnalog => parsed.analog(options),
        _ => Ok(parsed.markers()),
    }
}

/// A C3D file parsed once, to be read both ways (a trial whose motion and plates are one file).
pub struct Parsed {
    c3d: c3dio::C3d,
    layout: Layout,
    file: String,
    point_rate: f64,
    /// The file's first stored frame's time, s (frame 1 at 0).
    t0: f64,
}

impl Parsed {
    /// Check and parse C3D `bytes`; `file` names the file in messages.
    pub fn new(bytes: &[u8], file: &str) -> Result<Parsed, InputError> {
        let (c3d, layout) = read(bytes, file)?;
        let point_rate = c3d.points.frame_rate as f64;
        if !(point_rate.is_finite() && point_rate > 0.0) {
            return Err(InputError::file(
                file,
                format!("the 3D frame rate (header words 11-12, POINT:RATE) is {point_rate}, expected a positive rate in Hz"),
            ));
        }
        let frames = c3d.points.rows();
        let header_frames = layout.frames;
        if c3d.points.cols() > 0 && frames < header_frames {
            return Err(InputError::file(
                file,
                format!(
                    "truncated: the header announces {header_frames} frames (frames {} to {}), the data section holds {frames}",
                    layout.first_frame,
                    layout.first_frame + header_frames - 1
                ),
            ));
        }
        let t0 = (layout.first_frame - 1) as f64 / point_rate;
        Ok(Parsed { c3d, layout, file: file.to_string(), point_rate, t0 })
    }

    fn header(&self) -> BTreeMap<String, String> {
        BTreeMap::from([("PROCESSOR".to_string(), self.layout.processor.to_string())])
    }

    /// The file read as [`FileFormat::C3d`]: its markers.
    pub fn markers(&self) -> SignalFile {
        marker_file(&self.c3d, &self.file, self.point_rate, self.t0, &self.layout, self.header())
    }

    /// The file read as [`FileFormat::C3dAnalog`]: its plates and analog channels.
    pub fn analog(&self, options: ParseOptions) -> Result<SignalFile, InputError> {
        analog_file(&self.c3d, &self.file, self.t0, self.header(), &self.layout, options)
    }
}

/// The markers' label: as written, without a subject prefix (`Jo:LASI`) that every prefixed
/// label shares (Vicon writes one).
fn marker_labels(labels: &[String], count: usize) -> Vec<String> {
    let raw: Vec<String> = (0..count)
        .map(|m| labels.get(m).map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).unwrap_or_else(|| format!("POINT{}", m + 1)))
        .collect();
    let prefixes: Vec<&str> = raw.iter().filter_map(|l| l.split_once(':').map(|(p, _)| p)).collect();
    match prefixes.first() {
        Some(first) if prefixes.iter().all(|p| p == first) => {
            raw.iter().map(|l| l.strip_prefix(&format!("{first}:")).unwrap_or(l).to_string()).collect()
        }
        _ => raw,
    }
}

fn marker_file(c3d: &c3dio::C3d, file: &str, rate: f64, t0: f64, layout: &Layout, mut header: BTreeMap<String, String>) -> SignalFile {
    let p = &c3d.points;
    let frames = p.rows();
    let first_frame = layout.first_frame;
    let names = marker_labels(&p.labels, p.cols());
    let outputs: Vec<String> = marker_labels(&layout.model_outputs, layout.model_outputs.len());
    let markers: Vec<usize> = (0..p.cols()).filter(|m| !outputs.contains(&names[*m])).collect();
    if markers.len() < p.cols() {
        header.insert("MODEL_OUTPUT_POINTS".into(), (p.cols() - markers.len()).to_string());
    }
    let signals = markers
        .into_iter()
        .map(|m| {
            let mut data: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(frames)).collect();
            for f in 0..frames {
                let q = p[f][m];
                let gap = q.residual < 0.0 || q.point == [0.0, 0.0, 0.0] || q.point.iter().any(|v| !v.is_finite());
                for (c, d) in data.iter_mut().enumerate() {
                    d.push(if gap { f64::NAN } else { q.point[c] as f64 });
                }
            }
            Signal {
                name: names[m].clone(),
                kind: Some("TARGET".into()),
                folder: None,
                source: None,
                components: vec!["X".into(), "Y".into(), "Z".into()],
                columns: vec![m + 1; 3],
                data,
            }
        })
        .collect();
    let unit: String = p.units.iter().collect::<String>().trim().to_string();
    SignalFile {
        file: file.to_string(),
        format: FileFormat::C3d,
        frames,
        rate_hz: Some(rate),
        time: Some((0..frames).map(|f| t0 + f as f64 / rate).collect()),
        items: Some((0..frames).map(|f| (first_frame + f) as f64).collect()),
        length_unit: (!unit.is_empty()).then_some(unit),
        first_data_line: 1,
        signals,
        header,
        events: layout.events.clone(),
    }
}

/// Metres per unit of a C3D length unit (POINT:UNITS).
fn metres_per(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "mm" => Some(1e-3),
        "cm" => Some(1e-2),
        "m" => Some(1.0),
        _ => None,
    }
}

/// N·m per unit of an analog moment channel's unit (`Nmm`, `N.mm`, `N*mm`, `Nm` ...).
fn newton_metres_per(unit: &str) -> Option<f64> {
    let u: String = unit.trim().to_ascii_lowercase().chars().filter(|c| !matches!(c, '.' | '*' | ' ' | '·')).collect();
    match u.as_str() {
        "nmm" => Some(1e-3),
        "ncm" => Some(1e-2),
        "nm" => Some(1.0),
        _ => None,
    }
}

/// One plate's geometry, lab frame (m): the centre of its working surface, its axes
/// (columns x, y, z from FORCE_PLATFORM:CORNERS) and its transducer origin.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateGeometry {
    /// Centre of the working surface (the corners' mean), m.
    pub centre: Vec3,
    /// The plate's x, y and z axes in the lab (x from corners 2-3 to 1-4, y from 3-4 to 1-2, z = x × y).
    pub axes: crate::geom::Mat3,
    /// The transducer origin, m: `centre - axes · ORIGIN` (c3d.org: ORIGIN runs from the
    /// transducer origin to the surface centre, in plate axes), placed below the surface
    /// (away from the subject) whatever the sign of ORIGIN's z, which vendors write both ways.
    pub origin: Vec3,
}

/// The wrench on the subject from a plate's force `f` and moment `m` about its transducer
/// origin (plate axes, N and N·m, as the plate measures them: the load the subject applies to
/// the plate): the ground reaction on the subject (lab, N), its centre of pressure on the
/// working surface (lab, m; NaN when the normal force is under 1 N) and the free moment about
/// the normal (lab, N·m).
///
/// The centre of pressure `P` is the point of the surface about which the moment has no
/// component in the surface: with `M_C` the moment about the surface centre `C` and `n` the
/// normal, `P = C + (n × M_C) / (n · F)` and the free moment `T = n (n · (M_C - (P - C) × F))`.
pub fn plate_wrench(g: &PlateGeometry, f: Vec3, m: Vec3) -> (Vec3, Vec3, Vec3) {
    let force = g.axes * f;
    let moment_o = g.axes * m;
    let n = g.axes.column(2).into_owned();
    let moment_c = moment_o + (g.origin - g.centre).cross(&force);
    let normal = n.dot(&force);
    if normal.abs() < 1.0 {
        return (-force, Vec3::repeat(f64::NAN), Vec3::zeros());
    }
    let s = n.cross(&moment_c) / normal;
    let free = n * n.dot(&(moment_c - s.cross(&force)));
    (-force, g.centre + s, -free)
}

/// The centre of a plate's working surface and its axes (columns x, y, z) from its four
/// corners in the C3D order (quadrants +x+y, -x+y, -x-y, +x-y); `None` when they span no surface.
fn surface(c: &[Vec3; 4]) -> Option<(Vec3, crate::geom::Mat3)> {
    let centre = (c[0] + c[1] + c[2] + c[3]) / 4.0;
    let x = (c[0] + c[3]) - (c[1] + c[2]);
    let y0 = (c[0] + c[1]) - (c[2] + c[3]);
    if x.norm() < 1e-6 || y0.norm() < 1e-6 {
        return None;
    }
    let x = x.normalize();
    let z = x.cross(&y0).normalize();
    Some((centre, crate::geom::Mat3::from_columns(&[x, z.cross(&x), z])))
}

/// The plate geometry of FORCE_PLATFORM entry `k`; `into` (±1) says whether the plate's z axis
/// points into the plate (away from the subject) or out of it, to place the transducer origin;
/// `offset` whether ORIGIN's x and y offset it in the plate's plane ([`plate_loads`]).
fn geometry(p: &c3dio::ForcePlatform, offset: bool, to_m: f64, into: f64, file: &str, k: usize) -> Result<PlateGeometry, InputError> {
    let c = p.corners.map(|c| Vec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * to_m);
    let (centre, axes) = surface(&c).ok_or_else(|| {
        InputError::file(
            file,
            format!(
                "FORCE_PLATFORM:CORNERS of plate {k}: the four corners do not span a \
                 surface (expected the corners of the plate's working surface, lab frame)"
            ),
        )
    })?;
    let z = axes.column(2).into_owned();
    let o = p.origin.iter().map(|v| *v as f64 * to_m).collect::<Vec<_>>();
    // The depth below the surface, on the side away from the subject.
    let in_plane = if offset { Vec3::new(o[0], o[1], 0.0) } else { Vec3::zeros() };
    let origin = centre - axes * in_plane + z * (into * o[2].abs());
    Ok(PlateGeometry { centre, axes, origin })
}

fn analog_file(
    c3d: &c3dio::C3d,
    file: &str,
    t0: f64,
    mut header: BTreeMap<String, String>,
    layout: &Layout,
    options: ParseOptions,
) -> Result<SignalFile, InputError> {
    let a = &c3d.analog;
    let rate = a.rate as f64;
    let samples = a.rows();
    if a.cols() == 0 || samples == 0 {
        return Err(InputError::file(
            file,
            "no analog data (ANALOG:USED is 0): this file has no force plates \
             or EMG to read as c3d-analog; read its markers with format \"c3d\"",
        ));
    }
    if !(rate.is_finite() && rate > 0.0) {
        return Err(InputError::file(file, format!("ANALOG:RATE is {rate}, expected a positive rate in Hz")));
    }
    let label_of = |ch: usize| {
        a.labels.get(ch).map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).unwrap_or_else(|| format!("channel {}", ch + 1))
    };
    let point_unit: String = c3d.points.units.iter().collect::<String>().trim().to_string();
    let mut signals = Vec::new();
    if !c3d.forces.is_empty() {
        let to_m = metres_per(&point_unit).ok_or_else(|| {
            InputError::file(
                file,
                format!("POINT:UNITS is \"{point_unit}\": the force plates' corners and origins are in it, expected mm, cm or m"),
            )
        })?;
        let per_frame = (a.samples_per_channel_per_frame as usize).max(1);
        let baseline = options.plate_baseline;
        let zero = c3d.forces.zero;
        let window = zero_window(zero, samples / per_frame, per_frame, samples, baseline, file)?;
        header.insert("FORCE_PLATFORM:ZERO".to_string(), format!("{} {}", zero[0], zero[1]));
        for (k, p) in c3d.forces.iter().enumerate() {
            let n = k + 1;
            let cal = layout.cal_matrices.get(k).copied().flatten();
            let PlateLoads { loads: fm, offset_origin: offset, baseline: note } =
                plate_loads(c3d, p, cal, to_m, window.as_ref(), baseline, file, n)?;
            header.insert(format!("FP{n}:BASELINE"), note);
            // The subject pushes into the plate: at the largest load the measured force points
            // along the plate's z or against it, and the transducer lies that way.
            let into = fm
                .iter()
                .map(|(f, _)| *f)
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .filter(|f| f.norm() > 20.0)
                .map_or(1.0, |f| f.z.signum());
            let g = geometry(p, offset, to_m, into, file, n)?;
            let mut force: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(samples)).collect();
            let mut cop: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(samples)).collect();
            let mut free: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(samples)).collect();
            for (f, m) in &fm {
                let (r, p, t) = plate_wrench(&g, *f, *m);
                for c in 0..3 {
                    force[c].push(r[c]);
                    cop[c].push(p[c]);
                    free[c].push(t[c]);
                }
            }
            let name = format!("FP{n}");
            let xyz = || vec!["X".to_string(), "Y".to_string(), "Z".to_string()];
            let cols: Vec<usize> = p.channels[..3].iter().map(|c| *c as usize).collect();
            for (kind, data) in [("FORCE", force), ("COFP", cop), ("FREEMOMENT", free)] {
                signals.push(Signal {
                    name: name.clone(),
                    kind: Some(kind.into()),
                    folder: None,
                    source: None,
                    components: xyz(),
                    columns: cols.clone(),
                    data,
                });
            }
        }
        header.insert("FORCE_PLATFORM:USED".to_string(), c3d.forces.len().to_string());
    }
    for ch in 0..a.cols() {
        signals.push(Signal {
            name: label_of(ch),
            kind: Some("ANALOG".into()),
            folder: None,
            source: None,
            components: vec![label_of(ch)],
            columns: vec![ch + 1],
            data: vec![(0..samples).map(|s| a[s][ch]).collect()],
        });
    }
    Ok(SignalFile {
        file: file.to_string(),
        format: FileFormat::C3dAnalog,
        frames: samples,
        rate_hz: Some(rate),
        time: Some((0..samples).map(|s| t0 + s as f64 / rate).collect()),
        items: None,
        length_unit: Some("m".into()),
        first_data_line: 1,
        signals,
        header,
        events: layout.events.clone(),
    })
}

/// One plate's force and moment per analog sample, as [`plate_wrench`] takes them (plate axes;
/// N and N·m about the transducer origin; the load the subject applies to the plate), from its
/// channels as its FORCE_PLATFORM:TYPE defines them, and whether the transducer origin is
/// offset from the surface centre in the plate's plane by ORIGIN's x and y (types 2 and 4) or
/// lies right below it (type 3, where ORIGIN's x and y are the sensors' spacing): [`PlateLoads`].
///
/// - Type 2: Fx Fy Fz (N) and Mx My Mz (N·mm or N·m by ANALOG:UNITS; no unit: N times
///   POINT:UNITS) about the transducer origin.
/// - Type 3 (Kistler): Fx12 Fx34 Fy14 Fy23 Fz1 Fz2 Fz3 Fz4 (N) from four sensors at plate
///   (a, b), (-a, b), (-a, -b), (a, -b), ORIGIN = (a, b, az0): F = (Fx12 + Fx34, Fy14 + Fy23,
///   Fz1 + Fz2 + Fz3 + Fz4), and about the sensors' centre Mx = b (Fz1 + Fz2 - Fz3 - Fz4),
///   My = a (-Fz1 + Fz2 + Fz3 - Fz4), Mz = b (Fx34 - Fx12) + a (Fy14 - Fy23).
/// - Type 4: six channels (any unit, V as a rule) that CAL_MATRIX turns into type 2's Fx Fy
///   Fz (N) and Mx My Mz (N times POINT:UNITS, as c3d.org has the matrix's moment rows scaled
///   to the file's length unit): `[F; M] = CAL_MATRIX · channels`.
///
/// The channels are ANALOG:SCALE'd and offset as c3dio reads them, then their mean over the
/// FORCE_PLATFORM:ZERO `window` is subtracted as `baseline` says ([`PlateBaseline`]), and
/// [`PlateLoads::baseline`] says what was done, for the file's header.
#[allow(clippy::too_many_arguments)]
fn plate_loads(
    c3d: &c3dio::C3d,
    p: &c3dio::ForcePlatform,
    cal: Option<[[f64; 6]; 6]>,
    to_m: f64,
    window: Option<&ZeroWindow>,
    baseline: PlateBaseline,
    file: &str,
    n: usize,
) -> Result<PlateLoads, InputError> {
    let a = &c3d.analog;
    let unit_of = |ch: usize| a.units.get(ch).map(|u| u.trim().to_string()).unwrap_or_default();
    let label_of = |ch: usize| {
        a.labels.get(ch).map(|l| l.trim().to_string()).filter(|l| !l.is_empty()).unwrap_or_else(|| format!("channel {}", ch + 1))
    };
    let kistler = p.plate_type == c3dio::ForcePlatformType::Type3;
    let ch: Vec<usize> = p.channels[..if kistler { 8 } else { 6 }].iter().map(|c| *c as usize).collect();
    if let Some(bad) = ch.iter().find(|c| **c == 0 || **c > a.cols()) {
        return Err(InputError::file(
            file,
            format!("FORCE_PLATFORM:CHANNEL of plate {n} names analog channel {bad}, but the file has channels 1 to {}", a.cols()),
        ));
    }
    // Which channels carry forces in N: all of a Kistler's, type 2's first three, none of type
    // 4's (its channels are the transducer's raw outputs; the matrix makes the units).
    let forces = match p.plate_type {
        c3dio::ForcePlatformType::Type3 => 8,
        c3dio::ForcePlatformType::Type2 => 3,
        _ => 0,
    };
    let mut scale = vec![1.0; ch.len()];
    for (i, c) in ch.iter().enumerate() {
        let unit = unit_of(c - 1);
        if i < forces {
            if !unit.is_empty() && !unit.eq_ignore_ascii_case("n") {
                return Err(InputError::file(
                    file,
                    format!("plate {n}'s force channel {} (\"{}\") is in \"{unit}\", expected N (ANALOG:UNITS)", c, label_of(c - 1)),
                ));
            }
        } else if p.plate_type == c3dio::ForcePlatformType::Type2 {
            scale[i] = if unit.is_empty() {
                to_m // no unit stated: moments in N times the length unit
            } else {
                newton_metres_per(&unit).ok_or_else(|| {
                    InputError::file(
                        file,
                        format!(
                            "plate {n}'s moment channel {} (\"{}\") is in \"{unit}\", expected N·mm or N·m (ANALOG:UNITS)",
                            c,
                            label_of(c - 1)
                        ),
                    )
                })?
            };
        }
    }
    let value = |s: usize, i: usize| a[s][ch[i] - 1] * scale[i];
    let samples = a.rows();
    let (sa, sb) = (p.origin[0] as f64 * to_m, p.origin[1] as f64 * to_m);
    if kistler && !(sa.abs() > 1e-4 && sb.abs() > 1e-4) {
        return Err(InputError::file(
            file,
            format!(
                "FORCE_PLATFORM:ORIGIN of plate {n} (TYPE 3) is ({}, {}, {}): expected \
                 a and b, half the sensors' spacing along the plate's x and y, and az0",
                p.origin[0], p.origin[1], p.origin[2]
            ),
        ));
    }
    if p.plate_type == c3dio::ForcePlatformType::Type4 && cal.is_none() {
        return Err(InputError::file(file, format!("force plate {n} is FORCE_PLATFORM:TYPE 4, but has no CAL_MATRIX")));
    }
    // The plate's force and moment from its channels (linear in them, so a baseline of the
    // channels is the baseline of the load).
    let load_of = |v: &[f64]| -> (Vec3, Vec3) {
        match p.plate_type {
            c3dio::ForcePlatformType::Type3 => (
                Vec3::new(v[0] + v[1], v[2] + v[3], v[4] + v[5] + v[6] + v[7]),
                Vec3::new(sb * (v[4] + v[5] - v[6] - v[7]), sa * (-v[4] + v[5] + v[6] - v[7]), sb * (v[1] - v[0]) + sa * (v[2] - v[3])),
            ),
            c3dio::ForcePlatformType::Type4 => {
                let cal = cal.as_ref().expect("checked above");
                let w: [f64; 6] = std::array::from_fn(|r| cal[r].iter().zip(v).map(|(c, x)| c * x).sum());
                (Vec3::new(w[0], w[1], w[2]), Vec3::new(w[3], w[4], w[5]) * to_m)
            }
            _ => (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])),
        }
    };
    let mut base = vec![0.0; ch.len()];
    let mut note = match baseline {
        PlateBaseline::Keep => "kept as stored (force_plates.baseline \"keep\")".to_string(),
        _ => "kept as stored (FORCE_PLATFORM:ZERO starts at 0: zeroed before recording)".to_string(),
    };
    if let Some(w) = window {
        for (i, b) in base.iter_mut().enumerate() {
            *b = w.rows.clone().map(|s| value(s, i)).sum::<f64>() / w.rows.len() as f64;
        }
        let normal = load_of(&base).0.z.abs();
        if baseline == PlateBaseline::Auto && (normal >= BASELINE_LOAD_N || normal.is_nan()) {
            return Err(InputError::file(
                file,
                format!(
                    "force plate {n}: its FORCE_PLATFORM:ZERO frames {} to {} carry {normal:.0} N of normal \
                     force, so they may not be its unloaded baseline (someone on the plate, or the plates \
                     zeroed already and ZERO left at its default): set force_plates.baseline to \"keep\" if the \
                     plates were zeroed before recording, or to \"subtract\" if that is the amplifiers' offset",
                    w.first, w.last
                ),
            ));
        }
        note = format!("subtracted: frames {} to {}, normal force {normal:.1} N", w.first, w.last);
    }
    let loads = (0..samples)
        .map(|s| {
            let v: [f64; 8] = std::array::from_fn(|i| if i < ch.len() { value(s, i) - base[i] } else { 0.0 });
            load_of(&v[..ch.len()])
        })
        .collect();
    Ok(PlateLoads { loads, offset_origin: !kistler, baseline: note })
}

/// What [`plate_loads`] reads from one plate's channels.
struct PlateLoads {
    /// Force and moment per analog sample (plate axes, N and N·m about the transducer origin).
    loads: Vec<(Vec3, Vec3)>,
    /// Whether the transducer origin is offset in the plate's plane by ORIGIN's x and y.
    offset_origin: bool,
    /// What was done with FORCE_PLATFORM:ZERO, for the file's header.
    baseline: String,
}

/// Normal force, N, under which [`PlateBaseline::Auto`] takes a C3D plate's
/// FORCE_PLATFORM:ZERO window for its amplifiers' offset (the gait events' contact threshold:
/// anything heavier may be a foot on the plate).
pub const BASELINE_LOAD_N: f64 = 20.0;

/// The 3D frames of a C3D file's FORCE_PLATFORM:ZERO and the analog samples they span.
#[derive(Clone, Debug)]
struct ZeroWindow {
    first: usize,
    last: usize,
    rows: std::ops::Range<usize>,
}

/// The ZERO window, `None` for `0 0` (no baseline) or when `baseline` is
/// [`PlateBaseline::Keep`]; a last frame past the file's end is clamped to it.
fn zero_window(
    zero: [u16; 2],
    frames: usize,
    per_frame: usize,
    samples: usize,
    baseline: PlateBaseline,
    file: &str,
) -> Result<Option<ZeroWindow>, InputError> {
    let (first, last) = (zero[0] as usize, zero[1] as usize);
    if baseline == PlateBaseline::Keep || first == 0 {
        return Ok(None);
    }
    if last < first || first > frames {
        return Err(InputError::file(
            file,
            format!(
                "FORCE_PLATFORM:ZERO is {first} {last}, but the file has 3D frames 1 to {frames}: expected the first and last \
                 frame of the plates' unloaded baseline (0 0 for none), or set force_plates.baseline to \"keep\" to ignore it"
            ),
        ));
    }
    let last = last.min(frames);
    let rows = (first - 1) * per_frame..(last * per_frame).min(samples);
    Ok(Some(ZeroWindow { first, last, rows }))
}

/// One plate to write ([`write()`]): its geometry and, per analog sample, the ground reaction on
/// the subject (lab, N), its centre of pressure (lab, m; NaN when unloaded) and the free moment
/// (lab, N·m).
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug)]
pub struct PlateRecord {
    /// The four corners of the working surface (lab, m), in the C3D order: plate quadrants
    /// (+x, +y), (-x, +y), (-x, -y), (+x, -y).
    pub corners: [Vec3; 4],
    /// Depth of the transducer origin below the surface centre, m.
    pub depth_m: f64,
    /// Ground reaction on the subject per analog sample, N.
    pub force: Vec<Vec3>,
    /// Centre of pressure per analog sample, m.
    pub cop: Vec<Vec3>,
    /// Free moment on the subject per analog sample, N·m.
    pub free_moment: Vec<Vec3>,
    /// How the file stores the plate's signals (its FORCE_PLATFORM:TYPE).
    pub output: PlateOutput,
}

/// A calibration matrix for [`PlateOutput::Calibrated`] (rows Fx Fy Fz in N/V, Mx My Mz in
/// N·mm/V; columns the six channels): made up, not a real plate's, with a strong diagonal and
/// 1-3 % cross-talk off it, so that a reader that ignores the off-diagonal terms or takes the
/// matrix transposed gets other loads.
#[cfg(not(target_arch = "wasm32"))]
pub const EXAMPLE_CALIBRATION: [[f64; 6]; 6] = [
    [500.0, 8.0, -5.0, 0.1, -0.2, 0.05],
    [-6.0, 505.0, 7.0, 0.2, 0.1, -0.1],
    [12.0, -9.0, 1000.0, 0.3, -0.3, 0.2],
    [1500.0, -2200.0, 900.0, 150_000.0, 2500.0, -1800.0],
    [-1900.0, 1300.0, -1100.0, 3000.0, 148_000.0, 2200.0],
    [800.0, -700.0, 600.0, -1500.0, 2000.0, 60_000.0],
];

/// How [`write()`] stores a plate: the FORCE_PLATFORM:TYPE and its channels (`plate_loads`
/// reads each back).
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug, Default, PartialEq)]
pub enum PlateOutput {
    /// Type 2: Fx Fy Fz (N) and Mx My Mz (N·mm) about the transducer origin.
    #[default]
    SixComponent,
    /// Type 3, a Kistler plate: its eight sensor channels (N), the sensors `a_m` and `b_m` (m)
    /// from the plate's centre along its x and y. The vertical load is shared among the four
    /// sensors with no twist between them, the horizontal loads equally in each pair.
    Kistler {
        /// Half the sensors' spacing along the plate's x, m.
        a_m: f64,
        /// Half the sensors' spacing along the plate's y, m.
        b_m: f64,
    },
    /// Type 4: six raw channels (V) that `cal` (FORCE_PLATFORM:CAL_MATRIX; rows Fx Fy Fz in N
    /// and Mx My Mz in N·mm per V) turns into type 2's wrench; `cal` must be invertible.
    Calibrated {
        /// The calibration matrix, `cal[row][column]` (boxed: 288 bytes).
        cal: Box<[[f64; 6]; 6]>,
    },
}

/// What [`write()`] puts in a C3D file.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug, Default)]
pub struct C3dRecord {
    /// 3D frame rate, Hz.
    pub point_rate_hz: f64,
    /// Markers: label and position per frame (lab, m; NaN = gap), written in mm as floats.
    pub markers: Vec<(String, Vec<Vec3>)>,
    /// Analog samples per 3D frame (every analog signal is at `point_rate_hz` times this).
    pub analog_per_frame: usize,
    /// Force plates, written as type 2 (Fx Fy Fz in N, Mx My Mz in N·mm about the transducer
    /// origin, plate axes; the load the subject applies to the plate).
    pub plates: Vec<PlateRecord>,
    /// Further analog channels (EMG): label, unit, samples at the analog rate.
    pub channels: Vec<(String, String, Vec<f64>)>,
    /// Events: context (`Left`, `Right`), label (`Foot Strike`, `Foot Off`), time (s, frame 1 at 0).
    pub events: Vec<(String, String, f64)>,
}

/// The plate geometry [`plate_wrench`] reads from a [`PlateRecord`]'s corners (the origin
/// `depth_m` below the surface, on the far side from `up`).
#[cfg(not(target_arch = "wasm32"))]
fn record_geometry(p: &PlateRecord) -> Result<PlateGeometry, String> {
    let (centre, axes) = surface(&p.corners).ok_or("a plate's four corners span no surface")?;
    let z = axes.column(2).into_owned();
    // The subject stands on the side the reaction pushes towards.
    let up = p.force.iter().copied().filter(|f| f.iter().all(|v| v.is_finite())).max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap_or(-z);
    let into = if up.dot(&z) > 0.0 { -z } else { z };
    Ok(PlateGeometry { centre, axes, origin: centre + into * p.depth_m })
}

/// Write `record` as a C3D file (Intel, float data) at `path`: the documented writer the tests
/// and `kneeload to-c3d` use. Plates are written so that [`parse`] gives back their wrench.
#[cfg(not(target_arch = "wasm32"))]
pub fn write(path: &std::path::Path, record: &C3dRecord) -> Result<(), String> {
    use c3dio::{AnalogOffset, ForcePlatform, ForcePlatformType, MarkerPoint};
    let frames = record.markers.first().map_or_else(
        || {
            record.plates.first().map_or(0, |p| p.force.len()).max(record.channels.first().map_or(0, |c| c.2.len()))
                / record.analog_per_frame.max(1)
        },
        |m| m.1.len(),
    );
    if frames == 0 || frames > u16::MAX as usize {
        return Err(format!("a C3D file holds 1 to 65535 frames (here {frames})"));
    }
    let mut c3d = c3dio::C3dBuilder::new().build();
    // The writer numbers the groups the parts write into from the parameter table.
    for g in ["POINT", "ANALOG", "FORCE_PLATFORM", "EVENT", "EVENT_CONTEXT", "MANUFACTURER", "SEG"] {
        c3d.parameters.insert_group(g, String::new());
    }
    let p = &mut c3d.points;
    p.labels = record.markers.iter().map(|(l, _)| l.clone()).collect();
    p.descriptions = vec![String::new(); record.markers.len()];
    p.units = ['m', 'm', ' ', ' '];
    p.frame_rate = record.point_rate_hz as f32;
    p.scale_factor = 1.0;
    p.first_frame = 1;
    p.last_frame = frames as u16;
    p.format = c3dio::DataFormat::Float;
    let mut grid = grid::Grid::new(frames, record.markers.len());
    for (m, (_, track)) in record.markers.iter().enumerate() {
        for (f, q) in track.iter().enumerate().take(frames) {
            grid[f][m] = if q.iter().all(|v| v.is_finite()) {
                MarkerPoint { point: [(q.x * 1e3) as f32, (q.y * 1e3) as f32, (q.z * 1e3) as f32], residual: 0.5, cameras: [true; 7] }
            } else {
                MarkerPoint { point: [0.0; 3], residual: -1.0, cameras: [false; 7] }
            };
        }
    }
    p.points = grid;
    let k = record.analog_per_frame.max(1);
    let samples = frames * k;
    let mut columns: Vec<(String, String, Vec<f64>)> = Vec::new();
    let mut platforms = Vec::new();
    for (n, plate) in record.plates.iter().enumerate() {
        let g = record_geometry(plate)?;
        let to_plate = g.axes.transpose();
        let sensitivity = match &plate.output {
            PlateOutput::Calibrated { cal } => {
                let m = nalgebra::Matrix6::from_fn(|r, c| cal[r][c]);
                Some(m.try_inverse().ok_or("a type 4 plate's calibration matrix is singular")?)
            }
            _ => None,
        };
        let width = if matches!(plate.output, PlateOutput::Kistler { .. }) { 8 } else { 6 };
        let mut ch: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(samples)).collect();
        for s in 0..samples {
            let (grf, cop, free) = (plate.force.get(s).copied(), plate.cop.get(s).copied(), plate.free_moment.get(s).copied());
            let f = grf.filter(|f| f.iter().all(|v| v.is_finite())).map_or(Vec3::zeros(), |f| -f);
            let at = cop.filter(|c| c.iter().all(|v| v.is_finite())).unwrap_or(g.centre);
            let t = free.filter(|t| t.iter().all(|v| v.is_finite())).map_or(Vec3::zeros(), |t| -t);
            let m = (at - g.origin).cross(&f) + t;
            let (fp, mp) = (to_plate * f, to_plate * m * 1e3);
            let values: Vec<f64> = match (&plate.output, &sensitivity) {
                (PlateOutput::Kistler { a_m, b_m }, _) => {
                    // The split [`plate_loads`] sums back (moments in N·m about the sensors' centre).
                    let (a, b, m) = (*a_m, *b_m, mp / 1e3);
                    let (dx, dy) = (m.z / (4.0 * b), m.z / (4.0 * a));
                    let (mx, my) = (m.x / (4.0 * b), m.y / (4.0 * a));
                    let q = fp.z / 4.0;
                    vec![
                        fp.x / 2.0 - dx,
                        fp.x / 2.0 + dx,
                        fp.y / 2.0 + dy,
                        fp.y / 2.0 - dy,
                        q + mx - my,
                        q + mx + my,
                        q - mx + my,
                        q - mx - my,
                    ]
                }
                (_, Some(inverse)) => {
                    let raw = inverse * nalgebra::Vector6::new(fp.x, fp.y, fp.z, mp.x, mp.y, mp.z);
                    raw.iter().copied().collect()
                }
                _ => vec![fp.x, fp.y, fp.z, mp.x, mp.y, mp.z],
            };
            for (c, v) in ch.iter_mut().zip(values) {
                c.push(v);
            }
        }
        let first = columns.len();
        let names: &[(&str, &str)] = match plate.output {
            PlateOutput::SixComponent => &[("Fx", "N"), ("Fy", "N"), ("Fz", "N"), ("Mx", "Nmm"), ("My", "Nmm"), ("Mz", "Nmm")],
            PlateOutput::Kistler { .. } => &[
                ("Fx12_", "N"),
                ("Fx34_", "N"),
                ("Fy14_", "N"),
                ("Fy23_", "N"),
                ("Fz1_", "N"),
                ("Fz2_", "N"),
                ("Fz3_", "N"),
                ("Fz4_", "N"),
            ],
            PlateOutput::Calibrated { .. } => &[("Fx", "V"), ("Fy", "V"), ("Fz", "V"), ("Mx", "V"), ("My", "V"), ("Mz", "V")],
        };
        for (i, (name, unit)) in names.iter().enumerate() {
            columns.push((format!("{name}{}", n + 1), unit.to_string(), std::mem::take(&mut ch[i])));
        }
        let plate_type = match plate.output {
            PlateOutput::SixComponent => ForcePlatformType::Type2,
            PlateOutput::Kistler { .. } => ForcePlatformType::Type3,
            PlateOutput::Calibrated { .. } => ForcePlatformType::Type4,
        };
        let mut fp = ForcePlatform { plate_type, ..Default::default() };
        // c3dio writes its matrix's rows one after the other; c3d.org stores a column at a time.
        if let PlateOutput::Calibrated { cal } = &plate.output {
            fp.cal_matrix = Some(std::array::from_fn(|c| std::array::from_fn(|r| cal[r][c] as f32)));
        }
        for (i, c) in plate.corners.iter().enumerate() {
            fp.corners[i] = [(c.x * 1e3) as f32, (c.y * 1e3) as f32, (c.z * 1e3) as f32];
        }
        // c3d.org: ORIGIN runs from the transducer origin to the surface centre, plate axes.
        let o = to_plate * (g.centre - g.origin) * 1e3;
        *fp.origin = match plate.output {
            // Kistler: ORIGIN = (a, b, az0).
            PlateOutput::Kistler { a_m, b_m } => [(a_m * 1e3) as f32, (b_m * 1e3) as f32, o.z as f32],
            _ => [o.x as f32, o.y as f32, o.z as f32],
        };
        for i in 0..width {
            fp.channels[i] = (first + i + 1) as u8;
        }
        platforms.push(fp);
    }
    columns.extend(record.channels.iter().cloned());
    let a = &mut c3d.analog;
    a.labels = columns.iter().map(|c| c.0.clone()).collect();
    a.descriptions = vec![String::new(); columns.len()];
    a.units = columns.iter().map(|c| c.1.clone()).collect();
    a.scales = vec![1.0; columns.len()];
    a.offset = AnalogOffset::Signed(vec![0; columns.len()]);
    a.gen_scale = 1.0;
    a.rate = (record.point_rate_hz * k as f64) as f32;
    a.samples_per_channel_per_frame = k as u16;
    a.samples_per_frame = (k * columns.len()) as u16;
    a.bits = 16;
    let mut grid = grid::Grid::new(if columns.is_empty() { 0 } else { samples }, columns.len());
    for (c, (_, _, v)) in columns.iter().enumerate() {
        for s in 0..samples {
            grid[s][c] = v.get(s).copied().filter(|x| x.is_finite()).unwrap_or(0.0);
        }
    }
    a.analog = grid;
    c3d.forces.force_platforms = platforms;
    // The loads written are exact: no baseline to subtract (a squat starts on the plates).
    c3d.forces.zero = [0, 0];
    for (context, label, time) in &record.events {
        let mut e = c3dio::Event::new();
        e.context = context.clone();
        e.label = label.clone();
        e.time = *time as f32;
        e.display_flag = true;
        c3d.events.push(e);
    }
    c3d.write_path(path.to_path_buf()).map_err(|e| format!("{}: cannot write the C3D file: {e:?}", path.display()))?;
    // C3D files are whole 512-byte blocks; readers (c3dio's own) expect the last one padded.
    let mut bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() % 512 != 0 {
        bytes.resize(bytes.len().div_ceil(512) * 512, 0);
        std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level_plate() -> PlateGeometry {
        // Plate z pointing down into the floor (lab Z up), transducer origin 40 mm below the
        // surface centre at (0.2, 0.3, 0).
        let axes = crate::geom::Mat3::from_columns(&[Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.0, 0.0, -1.0)]);
        PlateGeometry { centre: Vec3::new(0.2, 0.3, 0.0), axes, origin: Vec3::new(0.2, 0.3, -0.04) }
    }

    #[test]
    fn a_vertical_push_off_centre_gives_its_point_and_no_free_moment() {
        // 600 N pushing straight down at lab (0.25, 0.28, 0): about the origin, M = r × F.
        let g = level_plate();
        let p = Vec3::new(0.25, 0.28, 0.0);
        let f_lab = Vec3::new(0.0, 0.0, -600.0);
        let m_lab = (p - g.origin).cross(&f_lab);
        let (f, m) = (g.axes.transpose() * f_lab, g.axes.transpose() * m_lab);
        let (grf, cop, free) = plate_wrench(&g, f, m);
        assert!((grf - Vec3::new(0.0, 0.0, 600.0)).norm() < 1e-9);
        assert!((cop - p).norm() < 1e-12, "{cop:?}");
        assert!(free.norm() < 1e-9);
    }

    #[test]
    fn a_sheared_twisted_push_gives_back_its_point_and_free_moment() {
        let g = level_plate();
        let p = Vec3::new(0.11, 0.42, 0.0);
        let f_lab = Vec3::new(80.0, -35.0, -700.0);
        let t_lab = Vec3::new(0.0, 0.0, 4.5);
        let m_lab = (p - g.origin).cross(&f_lab) + t_lab;
        let (grf, cop, free) = plate_wrench(&g, g.axes.transpose() * f_lab, g.axes.transpose() * m_lab);
        assert!((grf + f_lab).norm() < 1e-9);
        assert!((cop - p).norm() < 1e-12, "{cop:?}");
        assert!((free + t_lab).norm() < 1e-9, "{free:?}");
    }

    #[test]
    fn an_unloaded_plate_has_no_centre_of_pressure() {
        let (_, cop, free) = plate_wrench(&level_plate(), Vec3::new(0.1, 0.0, 0.3), Vec3::new(0.01, 0.0, 0.0));
        assert!(cop.iter().all(|v| v.is_nan()) && free == Vec3::zeros());
    }

    #[test]
    fn short_or_foreign_bytes_are_refused_with_what_is_wrong() {
        let mut short = [0u8; 100];
        short[..2].copy_from_slice(&[2, 0x50]);
        let e = parse(&short, "a.c3d", FileFormat::C3d, Default::default()).unwrap_err();
        assert!(e.message.contains("truncated: 100 bytes"), "{}", e.message);
        assert!(parse(&[0u8; 100], "a.c3d", FileFormat::C3d, Default::default()).unwrap_err().message.contains("not a C3D file"));
        let mut b = vec![0u8; 1024];
        b[0] = 2;
        b[1] = 0x41;
        assert!(parse(&b, "a.c3d", FileFormat::C3d, Default::default()).unwrap_err().message.contains("not a C3D file"));
        b[1] = 0x50;
        b[512 + 2] = 1;
        b[512 + 3] = 99;
        let e = parse(&b, "a.c3d", FileFormat::C3d, Default::default()).unwrap_err();
        assert!(e.message.contains("wrong processor type 99"), "{}", e.message);
    }
}
