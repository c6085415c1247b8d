//! From a description and its files to a [`Trial`]: every quantity in SI units, in the canonical
//! lab frame (X forward, Y up, Z to the subject's right), with landmark labels mapped to roles.
//!
//! Files are read through a [`FileSource`], so the same code serves the CLI (a folder on disk)
//! and the web page (files dropped into the browser).

pub mod checks;
pub mod description;
pub mod detect;
pub mod presets;
pub mod session;

use crate::anatomy::{JointKind, Landmark, Segment, SegmentKind, Side};
use crate::error::{Error, InputError, Result};
use crate::geom::{Mat3, Vec3};
use crate::io::{FileFormat, ParseOptions, SignalFile};
use crate::kinetics::{JointKinetics, JointLoad};
use description::{Description, ForceOn, LengthUnit, MomentConvention, PlateFoot};
use std::collections::BTreeMap;

/// Supplies the files a description names.
pub trait FileSource {
    /// The whole content of file `name` (as written in the description), as bytes.
    fn read_bytes(&self, name: &str) -> Result<Vec<u8>>;
    /// File `name` read as `format` (text formats checked to be UTF-8, C3D as bytes) with
    /// `options`. A source may keep what it parsed ([`ParsedCache`]: a session's shared static
    /// trial); by default it reads and parses every time.
    fn parse(&self, name: &str, format: FileFormat, options: ParseOptions) -> Result<SignalFile> {
        Ok(format.parse_bytes_with(&self.read_bytes(name)?, name, options)?)
    }
    /// The whole text of file `name`: its bytes, which must be UTF-8.
    fn read(&self, name: &str) -> Result<String> {
        Ok(crate::io::utf8(&self.read_bytes(name)?, name)?.to_string())
    }
}

/// A source that parses each (file, format) once and hands out copies: a session's trials in
/// one folder share one ([`crate::batch`]), so their common static trial is parsed once.
pub struct ParsedCache<'a> {
    inner: &'a (dyn FileSource + Sync),
    parsed: std::sync::Mutex<BTreeMap<(String, &'static str, ParseOptions), SignalFile>>,
}

impl<'a> ParsedCache<'a> {
    /// Around `inner`, empty.
    pub fn new(inner: &'a (dyn FileSource + Sync)) -> ParsedCache<'a> {
        ParsedCache { inner, parsed: std::sync::Mutex::new(BTreeMap::new()) }
    }
}

impl FileSource for ParsedCache<'_> {
    fn read_bytes(&self, name: &str) -> Result<Vec<u8>> {
        self.inner.read_bytes(name)
    }
    fn parse(&self, name: &str, format: FileFormat, options: ParseOptions) -> Result<SignalFile> {
        let key = (name.to_string(), format.name(), options);
        if let Some(f) = self.parsed.lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
            return Ok(f.clone());
        }
        // Parsed outside the lock: two threads may both parse a file, never wait on each other.
        let f = self.inner.parse(name, format, options)?;
        self.parsed.lock().unwrap_or_else(|p| p.into_inner()).insert(key, f.clone());
        Ok(f)
    }
}

/// A trial's files through `inner`, with each C3D file that the description reads both ways
/// (markers, and plates or EMG: labs record motion and plates in one file) parsed once.
struct TrialFiles<'a> {
    inner: &'a dyn FileSource,
    /// The C3D files read both ways.
    twice: Vec<String>,
    parsed: std::cell::RefCell<BTreeMap<String, std::rc::Rc<crate::io::c3d::Parsed>>>,
}

impl<'a> TrialFiles<'a> {
    fn new(inner: &'a dyn FileSource, desc: &Description) -> TrialFiles<'a> {
        let markers: Vec<&String> = [(&desc.static_trial.file, desc.static_trial.format), (&desc.motion.file, desc.motion.format)]
            .into_iter()
            .filter_map(|(f, format)| (format == FileFormat::C3d).then_some(f))
            .collect();
        let plates = desc.force_plates.iter().filter(|p| p.format == FileFormat::C3dAnalog).map(|p| &p.file);
        let emg = desc.emg.iter().filter(|e| e.format == description::EmgFormat::C3d).map(|e| &e.file);
        let mut twice: Vec<String> = Vec::new();
        for a in plates.chain(emg) {
            if markers.contains(&a) && !twice.contains(a) {
                twice.push(a.clone());
            }
        }
        TrialFiles { inner, twice, parsed: Default::default() }
    }
}

impl FileSource for TrialFiles<'_> {
    fn read_bytes(&self, name: &str) -> Result<Vec<u8>> {
        self.inner.read_bytes(name)
    }
    fn parse(&self, name: &str, format: FileFormat, options: ParseOptions) -> Result<SignalFile> {
        if !format.is_binary() || !self.twice.iter().any(|t| t == name) {
            return self.inner.parse(name, format, options);
        }
        let cached = self.parsed.borrow().get(name).cloned();
        let parsed = match cached {
            Some(p) => p,
            None => {
                let p = std::rc::Rc::new(crate::io::c3d::Parsed::new(&self.inner.read_bytes(name)?, name)?);
                self.parsed.borrow_mut().insert(name.to_string(), p.clone());
                p
            }
        };
        Ok(match format {
            FileFormat::C3dAnalog => parsed.analog(options)?,
            _ => parsed.markers(),
        })
    }
}

/// Files held in memory (the web page; tests).
#[derive(Clone, Debug, Default)]
pub struct MemorySource {
    /// File name -> text (the text exports).
    pub files: BTreeMap<String, String>,
    /// File name -> bytes (binary files: C3D).
    pub binary: BTreeMap<String, Vec<u8>>,
}

impl FileSource for MemorySource {
    fn read_bytes(&self, name: &str) -> Result<Vec<u8>> {
        if let Some(b) = self.binary.get(name) {
            return Ok(b.clone());
        }
        self.files.get(name).map(|t| t.clone().into_bytes()).ok_or_else(|| {
            let provided: Vec<String> = self.files.keys().chain(self.binary.keys()).cloned().collect();
            Error::Input(InputError::file(name, format!("file not provided (the description names it; provided: {})", provided.join(", "))))
        })
    }
}

/// Files in a folder on disk (the CLI).
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Debug)]
pub struct DirSource {
    /// The folder the description's file names are relative to.
    pub dir: std::path::PathBuf,
}

#[cfg(not(target_arch = "wasm32"))]
impl FileSource for DirSource {
    fn read_bytes(&self, name: &str) -> Result<Vec<u8>> {
        let path = self.dir.join(name);
        std::fs::read(&path).map_err(|e| Error::Input(InputError::file(&path.display().to_string(), format!("cannot read the file: {e}"))))
    }
}

/// The motion trial: marker trajectories at the motion rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The file the trajectories come from.
    pub file: String,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Time of each frame, s (first frame at the file's first time, 0 for Visual3D exports).
    pub time: Vec<f64>,
    /// Marker label -> position per frame, m, canonical lab frame; `NaN` components mark gaps.
    pub markers: BTreeMap<String, Vec<Vec3>>,
    /// Events the motion file marks (a C3D's foot strikes and foot offs), times on this clock.
    pub events: Vec<crate::io::FileEvent>,
}

impl Motion {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.time.len()
    }
}

/// One force plate's samples, SI units, canonical lab frame, force ON THE SUBJECT.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateSamples {
    /// Label for messages (`plate 1 (FP1)`).
    pub name: String,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Time of each sample, s, on the motion trial's clock.
    pub time: Vec<f64>,
    /// Ground reaction force on the subject, N.
    pub force: Vec<Vec3>,
    /// Centre of pressure, m.
    pub cop: Vec<Vec3>,
    /// Free moment, N·m (zero when the file has none).
    pub free_moment: Vec<Vec3>,
    /// Foot assignment requested by the description.
    pub foot: PlateFoot,
}

/// One EMG channel mapped to a model muscle.
#[derive(Clone, Debug, PartialEq)]
pub struct EmgChannel {
    /// The muscle's side.
    pub side: Side,
    /// The database muscle name it is compared with.
    pub muscle: String,
    /// The channel's name in the file.
    pub label: String,
    /// Raw samples (file units); NaN marks a gap.
    pub samples: Vec<f64>,
}

/// Surface EMG of a trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Emg {
    /// The file.
    pub file: String,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Time of each sample, s, on the motion trial's clock.
    pub time: Vec<f64>,
    /// The mapped channels.
    pub channels: Vec<EmgChannel>,
}

/// What an input flag is about ([`InputFlag`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InputFlagKind {
    /// The stated body mass disagrees with the force plates' mean vertical force (whole run).
    BodyMass,
    /// A marker moved further in one frame than a body can (frames flagged, out of the peaks).
    MarkerJump,
    /// A joint force or moment, or a plate force, beyond what walking or squatting can produce
    /// (frames flagged, out of the peaks).
    KineticsOutlier,
    /// A joint angle that never changes while the neighbouring segments move (whole run): a
    /// cluster that probably tracks the wrong segment.
    FrozenJoint,
}

impl InputFlagKind {
    /// Whether the flagged frames are left out of the peaks (their values are input errors).
    pub fn excludes_frames(self) -> bool {
        matches!(self, InputFlagKind::MarkerJump | InputFlagKind::KineticsOutlier)
    }
}

/// A problem with readable, consistent-looking input that does not stop the run but must be
/// seen: it is listed in `summary.json` (`input_flags`), the terminal summary and the page, and
/// its frames are marked in `frames.csv` (`input_outliers`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct InputFlag {
    /// What kind of problem.
    pub kind: InputFlagKind,
    /// The file, signal or marker concerned (`motion.trc: marker LKNE`).
    pub signal: String,
    /// Motion frames concerned, 0-based; empty when the flag is about the whole run.
    pub frames: Vec<usize>,
    /// In words, with the numbers that triggered it.
    pub message: String,
}

/// Everything the model needs, read and converted.
#[derive(Clone, Debug)]
pub struct Trial {
    /// The parsed description.
    pub description: Description,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Rotation taking lab vectors to the canonical frame (rows: forward, up, right).
    pub lab_to_canonical: Mat3,
    /// Static-trial landmarks, averaged, m, canonical frame.
    pub static_landmarks: BTreeMap<Landmark, Vec3>,
    /// The label each found landmark role had in the files.
    pub landmark_labels: BTreeMap<Landmark, String>,
    /// Every static-trial marker averaged (label -> position), m, canonical frame.
    pub static_markers: BTreeMap<String, Vec3>,
    /// The static trial's file name.
    pub static_file: String,
    /// The motion trial.
    pub motion: Motion,
    /// Markers tracking each segment, indexed as [`Segment::ALL`].
    pub tracking: [Vec<String>; 7],
    /// Joint kinetics at the motion frames, when the description gives them.
    pub kinetics: Option<JointKinetics>,
    /// Force plates, when the description gives them.
    pub plates: Option<Vec<PlateSamples>>,
    /// Surface EMG channels, when the description gives them.
    pub emg: Option<Emg>,
    /// Things the user should know (unit assumptions checked, axis claims that look wrong ...).
    pub warnings: Vec<String>,
    /// Input problems that flag frames or the run ([`InputFlag`]).
    pub input_flags: Vec<InputFlag>,
    /// The lab axes, landmark preset and task in force, stated or detected.
    pub detection: detect::Detection,
}

impl Trial {
    /// This trial with `settings` in force: a variant the model runs as it runs any trial (the
    /// settings travel with the trial, never beside it).
    pub fn with_settings(&self, settings: crate::settings::Settings) -> Trial {
        let mut t = self.clone();
        t.description.settings = settings;
        t
    }
}

/// The rotation from lab axes to the canonical frame (X forward, Y up, Z right).
pub fn lab_rotation(up: description::LabAxis, forward: description::LabAxis) -> Mat3 {
    let axis = |a: description::LabAxis| {
        let (i, s) = a.index_sign();
        let mut v = Vec3::zeros();
        v[i] = s;
        v
    };
    let f = axis(forward);
    let u = axis(up);
    let r = f.cross(&u);
    Mat3::from_rows(&[f.transpose(), u.transpose(), r.transpose()])
}

/// Read a description and the files it names. The landmark preset, the lab axes and the task
/// are the stated ones checked against the data, or (`"auto"`) found from them
/// ([`detect`]); a stated value the data clearly contradict is refused with the field's path.
pub fn load_trial(description_text: &str, description_file: &str, source: &dyn FileSource) -> Result<Trial> {
    let desc = Description::from_json(description_text, description_file)?;
    let files = TrialFiles::new(source, &desc);
    let source: &dyn FileSource = &files;
    let mut warnings = Vec::new();

    // Static trial, averaged, in the lab frame (m).
    let st = &desc.static_trial;
    let (static_sf, static_unit, lab_static) = read_static(&desc, description_file, source)?;

    check_static_height(&desc, description_file, &static_sf, static_unit, &lab_static)?;
    let (preset, preset_detected, landmark_labels) = resolve_landmarks(&desc, description_file, &static_sf, &lab_static, &mut warnings)?;

    // Motion trial, in the lab frame (m).
    let mo = &desc.motion;
    let (motion_sf, motion_unit, rate, time, lab_motion) = read_motion(&desc, description_file, source)?;

    // Tracking markers per segment (the motion's length unit is checked with them, before the
    // lab axes are looked for in the motion).
    let tracking =
        tracking_markers(&desc, description_file, &landmark_labels, &lab_static, &lab_motion, &motion_sf, motion_unit, &mut warnings)?;

    // The plates' forces on the subject, lab frame, for the up axis (read again below with
    // every check; a force signal that cannot be read is reported there).
    let plates_sf = match &desc.force_plates {
        Some(p) => Some(source.parse(&p.file, p.format, p.parse_options())?),
        None => None,
    };
    let force_on_plate = desc.force_plates.as_ref().is_some_and(|p| p.force_on == ForceOn::Plate);
    let plate_forces = plate_forces(&desc, plates_sf.as_ref());

    // Lab axes and task: stated and checked, or detected.
    let data = detect::LabData {
        static_markers: &lab_static,
        landmarks: &landmark_labels,
        tracking: &desc.tracking,
        motion: &lab_motion,
        plate_forces: &plate_forces,
    };
    let (lab, task) = lab_and_task(&desc, description_file, &data, force_on_plate, &mut warnings)?;
    let rot = lab_rotation(lab.up, lab.forward);
    let static_markers: BTreeMap<String, Vec3> = lab_static.iter().map(|(k, p)| (k.clone(), rot * p)).collect();
    let markers: BTreeMap<String, Vec<Vec3>> = lab_motion.into_iter().map(|(k, t)| (k, t.iter().map(|p| rot * p).collect())).collect();

    let static_landmarks: BTreeMap<Landmark, Vec3> = landmark_labels.iter().map(|(role, label)| (*role, static_markers[label])).collect();
    let motion = Motion { file: mo.file.clone(), rate_hz: rate, time, markers, events: motion_sf.events.clone() };

    // Marker jumps, on the markers the model uses (tracking markers and landmarks).
    let settings = &desc.settings;
    let mut input_flags = Vec::new();
    let mut used: Vec<&str> = tracking.iter().flatten().map(String::as_str).chain(landmark_labels.values().map(String::as_str)).collect();
    used.sort_unstable();
    used.dedup();
    let spread = checks::filter_spread(rate, settings.marker_filter.cutoff_hz);
    input_flags.extend(checks::marker_jumps(&motion_sf, &motion.markers, &used, rate, &settings.input_checks, spread));
    let body_weight = desc.subject.mass_kg * settings.gravity;

    // Joint kinetics, then the force plates, each resampled to the motion's frames.
    let frames = TrialFrames { motion: &motion, rot, body_weight_n: body_weight, description_file };
    let kinetics = match &desc.kinetics {
        None => None,
        Some(k) => Some(read_kinetics(k, &desc, source, &frames, &mut input_flags)?),
    };

    let plates = match &desc.force_plates {
        None => None,
        Some(p) => {
            let sf = plates_sf.as_ref().expect("parsed above");
            Some(read_plates(p, sf, &desc, &frames, &tracking, spread, &mut input_flags, &mut warnings)?)
        }
    };

    let emg = match &desc.emg {
        None => None,
        Some(e) => Some(load_emg(e, desc.force_plates.as_ref(), source, description_file, frames.duration_s(), &mo.file)?),
    };

    let static_file = st.file.clone();

    Ok(Trial {
        mass_kg: desc.subject.mass_kg,
        description: desc,
        lab_to_canonical: rot,
        static_landmarks,
        landmark_labels,
        static_markers,
        static_file,
        motion,
        tracking,
        kinetics,
        plates,
        emg,
        warnings,
        input_flags,
        detection: detect::Detection { lab, landmark_preset: detect::PresetInfo::of_match(&preset, preset_detected), task },
    })
}

/// The static trial's length unit against the subject's size: its markers span, from the feet
/// to the pelvis (or the head), about half the body height (the largest extent along a lab axis:
/// the vertical one for a standing subject, known before the lab axes are).
fn check_static_height(
    desc: &Description,
    description_file: &str,
    static_sf: &SignalFile,
    static_unit: LengthUnit,
    lab_static: &BTreeMap<String, Vec3>,
) -> Result<()> {
    if let Some(extent) = vertical_extent(lab_static) {
        let (expected, against) = match desc.subject.height_m {
            Some(h) => (0.55 * h, format!("about half the subject's height of {h} m (subject.height_m)")),
            None => (0.5, "the half metre or more that markers from the feet to the pelvis span".to_string()),
        };
        let unit = static_unit;
        checks::length_unit(
            &[extent / expected],
            unit,
            &checks::unit_source(static_sf, "static.length_unit", unit),
            &format!("the markers of {} span a height of", desc.static_trial.file),
            &against,
            (extent, extent),
            description_file,
        )?;
    }
    Ok(())
}

/// The landmark roles' labels in the static trial: the preset (stated or detected), then the
/// description's overrides; a label without a valid averaged sample counts as missing (with a
/// warning), and every landmark the model needs and the trial lacks is reported at once.
fn resolve_landmarks(
    desc: &Description,
    description_file: &str,
    static_sf: &SignalFile,
    lab_static: &BTreeMap<String, Vec3>,
    warnings: &mut Vec<String>,
) -> Result<(detect::PresetMatch, bool, BTreeMap<Landmark, String>)> {
    let st = &desc.static_trial;
    let static_labels: Vec<String> = static_sf.signals.iter().filter(|s| s.data.len() == 3).map(|s| s.name.clone()).collect();
    let overrides: BTreeMap<Landmark, String> =
        desc.landmarks.names.iter().map(|(role, label)| (Landmark::from_name(role).expect("validated"), label.clone())).collect();
    let (preset, preset_detected) = detect::resolve_preset(&desc.landmarks.preset, &static_labels, &overrides, &st.file)
        .map_err(|m| Error::Input(InputError::file(description_file, m)))?;
    let mut landmark_labels = BTreeMap::new();
    let mut looked_for = preset.missing.clone();
    for (role, label) in &preset.found {
        if lab_static.contains_key(label) {
            landmark_labels.insert(*role, label.clone());
        } else {
            warnings.push(format!(
                "{}: landmark {role} (\"{label}\") has no valid sample in the averaged frames; it is treated as missing",
                st.file
            ));
            looked_for.insert(*role, label.clone());
        }
    }
    let hip_landmarks = desc.settings.hip_centre == crate::settings::HipCentreMethod::Landmarks;
    let missing = detect::missing_required(&landmark_labels, &looked_for, &static_labels, hip_landmarks);
    if !missing.is_empty() {
        return Err(Error::Data(detect::missing_message(&st.file, &preset.preset, &missing)));
    }
    Ok((preset, preset_detected, landmark_labels))
}

/// Each segment's tracking markers: the description's list, kept to the markers both trials have
/// (at least three not on one line, the missing ones warned about, else refused:
/// `usable_tracking`), or else the landmarks on that segment; and the motion's length unit checked against the static trial's
/// on them (distances within a segment's cluster are the same in both).
#[allow(clippy::too_many_arguments)]
fn tracking_markers(
    desc: &Description,
    description_file: &str,
    landmark_labels: &BTreeMap<Landmark, String>,
    lab_static: &BTreeMap<String, Vec3>,
    lab_motion: &BTreeMap<String, Vec<Vec3>>,
    motion_sf: &SignalFile,
    motion_unit: LengthUnit,
    warnings: &mut Vec<String>,
) -> Result<[Vec<String>; 7]> {
    let (st, mo) = (&desc.static_trial, &desc.motion);
    checks::tracking_lists(&desc.tracking, description_file)?;
    let mut tracking: [Vec<String>; 7] = Default::default();
    for seg in Segment::ALL {
        let list = match desc.tracking.get(&seg.key()) {
            Some(list) => {
                let (kept, warning) = usable_tracking(seg, list, lab_static, lab_motion, &st.file, &mo.file, motion_sf)?;
                warnings.extend(warning);
                kept
            }
            None => landmark_labels
                .iter()
                .filter(|(l, lab)| tracks(**l, seg) && lab_motion.contains_key(*lab) && lab_static.contains_key(*lab))
                .map(|(_, lab)| lab.clone())
                .collect(),
        };
        tracking[seg.index()] = list;
    }

    // The motion's length unit against the static trial's: distances within each segment's
    // marker cluster are the same in both.
    let (ratios, lengths) = checks::cluster_ratios(lab_static, lab_motion, &tracking);
    let span = lengths.iter().fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    checks::length_unit(
        &ratios,
        motion_unit,
        &checks::unit_source(motion_sf, "motion.length_unit", motion_unit),
        &format!("distances between markers of one segment in {} are", mo.file),
        &format!("the same distances in the static trial {}", st.file),
        span,
        description_file,
    )?;
    Ok(tracking)
}

/// The lab's up and forward axes and the task: each as stated (and checked against the data,
/// a disagreement on the task is a warning) or detected, with the evidence.
fn lab_and_task(
    desc: &Description,
    description_file: &str,
    data: &detect::LabData,
    force_on_plate: bool,
    warnings: &mut Vec<String>,
) -> Result<(detect::LabInfo, detect::TaskInfo)> {
    let in_description = |m: String| Error::Input(InputError::file(description_file, m));
    let (up, up_detected, up_evidence) = detect::resolve_up(desc.lab.up, &data.up(), force_on_plate).map_err(in_description)?;
    let (walk, feet) = data.forward(up);
    let (forward, forward_detected, forward_evidence) =
        detect::resolve_forward(desc.lab.forward, walk, feet, up).map_err(in_description)?;
    let lab = detect::LabInfo { up, forward, up_detected, forward_detected, up_evidence, forward_evidence };
    let (found_task, task_evidence) = data.task(up);
    let task = match desc.task {
        description::TaskSetting::Auto => detect::TaskInfo { task: found_task, detected: true, evidence: task_evidence },
        stated => {
            let t = if stated == description::TaskSetting::Squat { detect::Task::Squat } else { detect::Task::Gait };
            if found_task != t && found_task != detect::Task::Other {
                warnings.push(format!("task: stated \"{}\", but the motion looks like {} ({task_evidence})", t.name(), found_task.name()));
            }
            detect::TaskInfo { task: t, detected: false, evidence: task_evidence }
        }
    };
    Ok((lab, task))
}

/// What the kinetics and plates are resampled to: the motion's frames, the lab-to-canonical
/// rotation, the body weight (N) the outlier checks compare with, and the description's file
/// name for messages.
struct TrialFrames<'a> {
    motion: &'a Motion,
    rot: Mat3,
    body_weight_n: f64,
    description_file: &'a str,
}

impl TrialFrames<'_> {
    /// The motion's duration, s.
    fn duration_s(&self) -> f64 {
        self.motion.time.last().copied().unwrap_or(0.0) - self.motion.time.first().copied().unwrap_or(0.0)
    }
}

/// The joint kinetics file, read, checked (its rate, duration and moment unit) and resampled to
/// the motion's frames in the canonical frame, internal moments in N·m; its outliers go to
/// `input_flags`.
fn read_kinetics(
    k: &description::KineticsFile,
    desc: &Description,
    source: &dyn FileSource,
    frames: &TrialFrames,
    input_flags: &mut Vec<InputFlag>,
) -> Result<JointKinetics> {
    let sf = source.parse(&k.file, k.format, ParseOptions::default())?;
    let krate = rate_of(&sf, k.rate_hz, frames.description_file, "kinetics.rate_hz")?;
    checks::record_duration(&sf, krate, frames.duration_s(), &frames.motion.file, "kinetics.rate_hz", frames.description_file)?;
    let ktime = times_of(&sf, krate)?;
    let mut refs: BTreeMap<(usize, usize, &str), String> = BTreeMap::new();
    let mut moments_nm = Vec::new();
    let sign = match k.moments {
        MomentConvention::Internal => 1.0,
        MomentConvention::External => -1.0,
    };
    let mut series: Vec<[[Option<JointLoad>; 3]; 2]> = vec![[[None; 3]; 2]; frames.motion.frames()];
    for side in Side::BOTH {
        for joint in JointKind::ALL {
            let fref = k.signals.reference(side, joint, "force")?;
            let mref = k.signals.reference(side, joint, "moment")?;
            let force = sf.vector3(&fref).map_err(|e| mapping_error(e, "kinetics", &fref, side, joint, "force"))?;
            let moment = sf.vector3(&mref).map_err(|e| mapping_error(e, "kinetics", &mref, side, joint, "moment"))?;
            moments_nm.extend(moment.iter().map(|m| m.norm() * k.moment_unit.to_nm()));
            refs.insert((side.index(), joint.index(), "force"), fref);
            refs.insert((side.index(), joint.index(), "moment"), mref);
            for (f, t) in frames.motion.time.iter().enumerate() {
                let fv = interpolate(&ktime, &force, *t);
                let mv = interpolate(&ktime, &moment, *t);
                if let (Some(fv), Some(mv)) = (fv, mv) {
                    series[f][side.index()][joint.index()] =
                        Some(JointLoad { force: frames.rot * fv * sign, moment: frames.rot * mv * (sign * k.moment_unit.to_nm()) });
                }
            }
        }
    }
    checks::moment_unit(&moments_nm, desc.subject.mass_kg, k.moment_unit, &k.file, frames.description_file)?;
    let names = |side: Side, joint: JointKind, q: &str| format!("the {side} {joint} {q} ({})", refs[&(side.index(), joint.index(), q)]);
    input_flags.extend(checks::kinetics_outliers(&series, frames.body_weight_n, &desc.settings.input_checks, &k.file, &names));
    Ok(JointKinetics { frames: series })
}

/// The force plates' samples, read and checked (rate, duration, centre-of-pressure unit, every
/// plate against the feet), in the canonical frame, forces on the subject (N, m, N·m); what the
/// checks flag goes to `input_flags` and `warnings`.
#[allow(clippy::too_many_arguments)]
fn read_plates(
    p: &description::PlatesFile,
    sf: &SignalFile,
    desc: &Description,
    frames: &TrialFrames,
    tracking: &[Vec<String>; 7],
    spread: usize,
    input_flags: &mut Vec<InputFlag>,
    warnings: &mut Vec<String>,
) -> Result<Vec<PlateSamples>> {
    let prate = rate_of(sf, p.rate_hz, frames.description_file, "force_plates.rate_hz")?;
    checks::record_duration(sf, prate, frames.duration_s(), &frames.motion.file, "force_plates.rate_hz", frames.description_file)?;
    let cop_scale = length_unit(sf, p.length_unit, frames.description_file, "force_plates.length_unit")?.to_m();
    let ptime: Vec<f64> = times_of(sf, prate)?.iter().map(|t| t + p.offset_s).collect();
    let sign = match p.force_on {
        ForceOn::Subject => 1.0,
        ForceOn::Plate => -1.0,
    };
    let mut out = Vec::new();
    let listed = p.signals(sf);
    if listed.is_empty() {
        return Err(Error::Input(InputError::file(
            &p.file,
            "holds no force plates (FORCE_PLATFORM:USED is 0 or absent): give the \
             trial's joint kinetics instead, or the file its lab's plate parameters",
        )));
    }
    for (i, ps) in listed.iter().enumerate() {
        let name = format!("plate {} ({})", i + 1, ps.force);
        let what = |e: InputError, field: &str, r: &str| {
            Error::Input(InputError { message: format!("force_plates.plates[{i}].{field} = \"{r}\": {}", e.message), ..e })
        };
        let force = sf.vector3(&ps.force).map_err(|e| what(e, "force", &ps.force))?;
        let cop = sf.vector3(&ps.cop).map_err(|e| what(e, "cop", &ps.cop))?;
        let free = match &ps.free_moment {
            Some(r) => sf.vector3(r).map_err(|e| what(e, "free_moment", r))?,
            None => vec![Vec3::zeros(); sf.frames],
        };
        // Unloaded plates often export NaN centres of pressure: keep them as NaN for
        // the plate processing to ignore, but a NaN force is a gap in the data.
        out.push(PlateSamples {
            name,
            rate_hz: prate,
            time: ptime.clone(),
            force: force.iter().map(|f| frames.rot * f * sign).collect(),
            cop: cop.iter().map(|c| frames.rot * c * cop_scale).collect(),
            free_moment: free.iter().map(|m| frames.rot * m * (sign * p.moment_unit.to_nm())).collect(),
            foot: ps.foot,
        });
    }
    // Each foot's centre per motion frame, once: the check asks at every loaded sample.
    let (motion, settings) = (frames.motion, &desc.settings);
    let centres = Side::BOTH.map(|side| foot_centres(motion, tracking, side));
    let feet = |side: Side, t: f64| {
        let f = motion.time.partition_point(|x| *x < t).min(motion.frames().saturating_sub(1));
        centres[side.index()].get(f).copied().flatten()
    };
    input_flags.extend(checks::plates(&out, &p.file, desc.subject.mass_kg, settings, &feet, warnings)?);
    input_flags.extend(checks::plate_outliers(&out, &p.file, &motion.time, frames.body_weight_n, &settings.input_checks, spread));
    Ok(out)
}

/// Read the EMG file a description names and map its channels to muscles.
fn load_emg(
    e: &description::EmgFile,
    plates: Option<&description::PlatesFile>,
    source: &dyn FileSource,
    description_file: &str,
    motion_duration: f64,
    motion_file: &str,
) -> Result<Emg> {
    use description::EmgFormat;
    // The EMG's channels do not depend on how plates are zeroed: a C3D file that also holds
    // the trial's plates is read as they are (one parse), any other leaves its plates as stored.
    let c3d = match plates {
        Some(p) if p.file == e.file => p.parse_options(),
        _ => ParseOptions { plate_baseline: crate::io::PlateBaseline::Keep },
    };
    let default = ParseOptions::default();
    let sf = match e.format {
        EmgFormat::V3d => source.parse(&e.file, FileFormat::V3d, default)?,
        EmgFormat::Mot => source.parse(&e.file, FileFormat::Mot, default)?,
        EmgFormat::Nexus => source.parse(&e.file, FileFormat::NexusDevices, default)?,
        EmgFormat::C3d => source.parse(&e.file, FileFormat::C3dAnalog, c3d)?,
        EmgFormat::Csv => csv_signals(&source.read(&e.file)?, &e.file)?,
    };
    let rate = rate_of(&sf, e.rate_hz, description_file, "emg.rate_hz")?;
    checks::record_duration(&sf, rate, motion_duration, motion_file, "emg.rate_hz", description_file)?;
    let time: Vec<f64> = times_of(&sf, rate)?.iter().map(|t| t + e.offset_s).collect();
    let mut channels = Vec::new();
    for (key, label) in &e.channels {
        let bad = |m: String| Error::Input(InputError::file(description_file, format!("emg.channels.{key}: {m}")));
        let (side, muscle) = match key.split_once(' ') {
            Some(("left", m)) => (Side::Left, m),
            Some(("right", m)) => (Side::Right, m),
            _ => return Err(bad("expected \"left <muscle>\" or \"right <muscle>\" (a database muscle name)".into())),
        };
        let samples = emg_channel(&sf, label).map_err(bad)?;
        channels.push(EmgChannel { side, muscle: muscle.to_string(), label: label.clone(), samples });
    }
    Ok(Emg { file: e.file.clone(), rate_hz: rate, time, channels })
}

/// An EMG channel's samples: a one-component signal named `label`, or a component named
/// `label` of a multi-component signal (Nexus writes each EMG device's channels as its
/// components), or `SIGNAL.COMPONENT`.
fn emg_channel(sf: &SignalFile, label: &str) -> std::result::Result<Vec<f64>, String> {
    if let Ok(s) = sf.find(label) {
        if s.data.len() == 1 {
            return Ok(s.data[0].clone());
        }
        return Err(format!("channel \"{label}\" has {} components ({}); name one of them", s.data.len(), s.components.join(", ")));
    }
    let hits: Vec<(&crate::io::Signal, usize)> = sf
        .signals
        .iter()
        .flat_map(|s| {
            s.components.iter().enumerate().filter(|(_, c)| *c == label || format!("{}.{c}", s.name) == label).map(move |(k, _)| (s, k))
        })
        .collect();
    match hits.as_slice() {
        [(s, k)] => Ok(s.data[*k].clone()),
        [] => Err(sf.find(label).err().map(|e| e.message).unwrap_or_default()),
        many => Err(format!(
            "channel \"{label}\" is a component of {} signals ({}); write SIGNAL.COMPONENT",
            many.len(),
            many.iter().map(|(s, _)| s.name.as_str()).collect::<Vec<_>>().join(", ")
        )),
    }
}

/// A CSV of channels: a header row of names, then numbers (a `time` column, any case, gives
/// the sample times).
fn csv_signals(text: &str, file: &str) -> Result<SignalFile> {
    let mut rdr = csv::ReaderBuilder::new().flexible(false).trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::Input(InputError::row(file, 1, format!("cannot read the header row: {e}"))))?
        .iter()
        .map(String::from)
        .collect();
    if headers.is_empty() || headers.iter().any(|h| h.is_empty()) {
        return Err(Error::Input(InputError::row(file, 1, "expected a header row naming every column")));
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
    for (r, rec) in rdr.records().enumerate() {
        let row = r + 2;
        let rec = rec.map_err(|e| Error::Input(InputError::row(file, row, format!("{e} (expected {} fields)", headers.len()))))?;
        for (c, cell) in rec.iter().enumerate() {
            let v = if cell.is_empty() || cell.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                cell.parse::<f64>().map_err(|_| {
                    Error::Input(InputError::cell(
                        file,
                        row,
                        c + 1,
                        format!("\"{cell}\" is not a number (expected a decimal number, or an empty cell / NaN for a gap)"),
                    ))
                })?
            };
            cols[c].push(v);
        }
    }
    let frames = cols.first().map_or(0, Vec::len);
    let time_col = headers.iter().position(|h| h.eq_ignore_ascii_case("time"));
    // The rate comes from the times: a gap or a step back would give a wrong or negative rate.
    if let Some(j) = time_col {
        for (i, w) in cols[j].windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(Error::Input(InputError::cell(
                    file,
                    i + 3,
                    j + 1,
                    format!("time {} s is not after the previous row's {} s (expected strictly increasing times)", w[1], w[0]),
                )));
            }
        }
        if cols[j].first().is_some_and(|t| t.is_nan()) {
            return Err(Error::Input(InputError::cell(
                file,
                2,
                j + 1,
                "found a gap where the time in s was expected (this column cannot have gaps)",
            )));
        }
    }
    let time = time_col.map(|i| cols[i].clone());
    let signals = headers
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != time_col)
        .map(|(i, h)| crate::io::Signal {
            name: h.clone(),
            kind: None,
            folder: None,
            components: vec![h.clone()],
            columns: vec![i + 1],
            data: vec![cols[i].clone()],
            source: None,
        })
        .collect();
    let rate_hz = time.as_ref().and_then(|t| (t.len() > 1).then(|| (t.len() - 1) as f64 / (t[t.len() - 1] - t[0])));
    Ok(SignalFile {
        file: file.to_string(),
        format: crate::io::FileFormat::Mot,
        frames,
        rate_hz,
        time,
        items: None,
        length_unit: None,
        first_data_line: 2,
        signals,
        header: BTreeMap::new(),
        events: Vec::new(),
    })
}

/// The static trial a description names: the parsed file, its length unit, and every marker
/// averaged over the chosen frames, lab frame, m (markers with no valid sample left out).
fn read_static(
    desc: &Description,
    description_file: &str,
    source: &dyn FileSource,
) -> Result<(SignalFile, LengthUnit, BTreeMap<String, Vec3>)> {
    let st = &desc.static_trial;
    let static_sf = source.parse(&st.file, st.format, ParseOptions::default())?;
    let static_unit = length_unit(&static_sf, st.length_unit, description_file, "static.length_unit")?;
    let static_scale = static_unit.to_m();
    checks::coordinates(&static_sf, static_scale, "static.length_unit")?;
    let frame_range = match st.frames {
        None => 0..static_sf.frames,
        Some([a, b]) => {
            if a < 1 || b < a || b > static_sf.frames {
                return Err(Error::Input(InputError::file(
                    description_file,
                    format!("static.frames: [{a}, {b}] is not a range of frames in {} (it has frames 1 to {})", st.file, static_sf.frames),
                )));
            }
            (a - 1)..b
        }
    };
    if frame_range.is_empty() {
        return Err(Error::Input(InputError::file(&st.file, "the static trial has no data rows")));
    }
    let mut lab_static = BTreeMap::new();
    for s in static_sf.signals.iter().filter(|s| s.data.len() == 3) {
        let mut sum = Vec3::zeros();
        let mut n = 0usize;
        for f in frame_range.clone() {
            let p = Vec3::new(s.data[0][f], s.data[1][f], s.data[2][f]);
            if p.iter().all(|x| x.is_finite()) {
                sum += p;
                n += 1;
            }
        }
        if n > 0 {
            lab_static.insert(s.name.clone(), (sum / n as f64) * static_scale);
        }
    }
    Ok((static_sf, static_unit, lab_static))
}

/// The motion trial a description names: the parsed file, its length unit, rate (Hz), frame
/// times (s) and marker trajectories, lab frame, m.
#[allow(clippy::type_complexity)]
fn read_motion(
    desc: &Description,
    description_file: &str,
    source: &dyn FileSource,
) -> Result<(SignalFile, LengthUnit, f64, Vec<f64>, BTreeMap<String, Vec<Vec3>>)> {
    let mo = &desc.motion;
    let motion_sf = source.parse(&mo.file, mo.format, ParseOptions::default())?;
    let motion_unit = length_unit(&motion_sf, mo.length_unit, description_file, "motion.length_unit")?;
    let motion_scale = motion_unit.to_m();
    checks::coordinates(&motion_sf, motion_scale, "motion.length_unit")?;
    let rate = rate_of(&motion_sf, mo.rate_hz, description_file, "motion.rate_hz")?;
    if motion_sf.frames < 3 {
        return Err(Error::Input(InputError::file(
            &mo.file,
            format!("the motion trial has {} frames; at least 3 are needed", motion_sf.frames),
        )));
    }
    let time = times_of(&motion_sf, rate)?;
    let mut lab_motion = BTreeMap::new();
    for s in motion_sf.signals.iter().filter(|s| s.data.len() == 3) {
        let traj: Vec<Vec3> = (0..motion_sf.frames).map(|f| Vec3::new(s.data[0][f], s.data[1][f], s.data[2][f]) * motion_scale).collect();
        lab_motion.insert(s.name.clone(), traj);
    }
    Ok((motion_sf, motion_unit, rate, time, lab_motion))
}

/// Each plate's force on the subject (`force_plates.force_on` applied), lab frame, N: for the up
/// axis only (a force signal that cannot be read is left out here and reported by the reader).
fn plate_forces(desc: &Description, sf: Option<&SignalFile>) -> Vec<Vec<Vec3>> {
    let (Some(p), Some(sf)) = (&desc.force_plates, sf) else { return Vec::new() };
    let sign = if p.force_on == ForceOn::Plate { -1.0 } else { 1.0 };
    p.signals(sf).iter().filter_map(|ps| sf.vector3(&ps.force).ok()).map(|v| v.iter().map(|f| f * sign).collect()).collect()
}

/// What the data of a description's files show, whatever the description states about the
/// lab axes, the preset and the task: for the page's form before a run. Entries are `None`
/// when the data cannot tell. Errors only for files that cannot be read.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Detected {
    /// `{up, forward, up_evidence, forward_evidence}`.
    pub lab: DetectedLab,
    /// The best preset for the static trial's labels, and the landmarks the model needs that it
    /// leaves missing.
    pub landmarks: DetectedLandmarks,
    /// The task, when up is known.
    pub task: Option<detect::Task>,
}

/// The lab axes the data show.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DetectedLab {
    /// Up, when found.
    pub up: Option<description::LabAxis>,
    /// Forward, when found.
    pub forward: Option<description::LabAxis>,
    /// The evidence (or why up cannot be told).
    pub up_evidence: Option<String>,
    /// The evidence (or why forward cannot be told).
    pub forward_evidence: Option<String>,
}

/// The best landmark preset for a static trial.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DetectedLandmarks {
    /// Its name.
    pub preset: String,
    /// Roles whose labels the file has.
    pub matched: usize,
    /// Roles the preset names.
    pub of: usize,
    /// The landmarks the model needs that are missing with it.
    pub missing: Vec<detect::MissingLandmark>,
}

/// [`Detected`] for a description and its files (the description's own `lab`, `landmarks.preset`
/// and `task` are not used; its `landmarks.names` and `tracking` are).
pub fn detect_files(description_text: &str, description_file: &str, source: &dyn FileSource) -> Result<Detected> {
    let desc = Description::from_json(description_text, description_file)?;
    let files = TrialFiles::new(source, &desc);
    let source: &dyn FileSource = &files;
    let (static_sf, _, lab_static) = read_static(&desc, description_file, source)?;
    let (_, _, _, _, lab_motion) = read_motion(&desc, description_file, source)?;
    let plates_sf = match &desc.force_plates {
        Some(p) => Some(source.parse(&p.file, p.format, p.parse_options())?),
        None => None,
    };
    let forces = plate_forces(&desc, plates_sf.as_ref());
    let labels: Vec<String> = static_sf.signals.iter().filter(|s| s.data.len() == 3).map(|s| s.name.clone()).collect();
    let overrides: BTreeMap<Landmark, String> =
        desc.landmarks.names.iter().filter_map(|(r, l)| Some((Landmark::from_name(r)?, l.clone()))).collect();
    let preset = detect::best_preset(&labels, &overrides);
    let found: BTreeMap<Landmark, String> =
        preset.found.iter().filter(|(_, l)| lab_static.contains_key(*l)).map(|(r, l)| (*r, l.clone())).collect();
    let hip = desc.settings.hip_centre == crate::settings::HipCentreMethod::Landmarks;
    let missing = detect::missing_required(&found, &preset.missing, &labels, hip);
    let data = detect::LabData {
        static_markers: &lab_static,
        landmarks: &found,
        tracking: &desc.tracking,
        motion: &lab_motion,
        plate_forces: &forces,
    };
    let force_on_plate = desc.force_plates.as_ref().is_some_and(|p| p.force_on == ForceOn::Plate);
    let (up, up_evidence) = match detect::resolve_up(description::AxisSetting::Auto, &data.up(), force_on_plate) {
        Ok((a, _, e)) => (Some(a), Some(e)),
        Err(m) => (None, Some(m)),
    };
    let (forward, forward_evidence) = match up {
        None => (None, None),
        Some(up) => {
            let (walk, feet) = data.forward(up);
            match detect::resolve_forward(description::AxisSetting::Auto, walk, feet, up) {
                Ok((a, _, e)) => (Some(a), Some(e)),
                Err(m) => (None, Some(m)),
            }
        }
    };
    let task = up.map(|u| data.task(u).0);
    Ok(Detected {
        lab: DetectedLab { up, forward, up_evidence, forward_evidence },
        landmarks: DetectedLandmarks { preset: preset.preset.clone(), matched: preset.matched(), of: preset.of(), missing },
        task,
    })
}

/// Whether landmark `l` can track segment `seg` by default (it is fixed to it).
fn tracks(l: Landmark, seg: Segment) -> bool {
    l.kind != crate::anatomy::LandmarkKind::HJC && l.segment() == seg
}

fn mapping_error(e: InputError, section: &str, reference: &str, side: Side, joint: JointKind, q: &str) -> Error {
    Error::Input(InputError { message: format!("{section}: the {side} {joint} {q} (\"{reference}\"): {}", e.message), ..e })
}

/// A file's length unit: the file's own statement, else the description's, else the format's
/// definition (MOT/STO: metres), never a guess.
fn length_unit(sf: &SignalFile, given: Option<LengthUnit>, description_file: &str, field: &str) -> Result<LengthUnit> {
    let stated = match &sf.length_unit {
        Some(u) => Some(
            LengthUnit::parse(u)
                .ok_or_else(|| Error::Input(InputError::file(&sf.file, format!("unknown length unit \"{u}\" (expected mm, cm or m)"))))?,
        ),
        None => None,
    };
    match (stated, given) {
        (Some(s), Some(g)) if s != g => Err(Error::Input(InputError::file(
            description_file,
            format!("{field} is \"{}\" but {} states \"{}\"; remove one or make them agree", g.name(), sf.file, s.name()),
        ))),
        (Some(u), _) | (None, Some(u)) => Ok(u),
        // OpenSim's storage files (MOT/STO) are in SI units by the format's definition: their
        // lengths are metres. A description may still state another unit for one.
        (None, None) if sf.format == crate::io::FileFormat::Mot => Ok(LengthUnit::M),
        (None, None) => Err(Error::Input(InputError::file(
            description_file,
            format!("{field}: {} does not state its length unit; add \"length_unit\": \"m\" (or \"mm\", \"cm\")", sf.file),
        ))),
    }
}

/// Sampling rate: the file's own, else the description's; they must agree when both exist, and a
/// stated rate must agree with the file's own time column (TRC `DataRate` against `Time`).
fn rate_of(sf: &SignalFile, given: Option<f64>, description_file: &str, field: &str) -> Result<f64> {
    if let (Some(stated), Some(t)) = (sf.rate_hz, &sf.time)
        && t.len() > 2
    {
        // Over the whole record: times are often rounded (1/60 s written 0.017).
        let from_time = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
        if !(from_time.is_finite() && (from_time / stated - 1.0).abs() <= 0.01) {
            return Err(Error::Input(InputError::file(
                &sf.file,
                format!(
                    "the file states a rate of {} Hz, but its time column runs from {} to \
                     {} s over {} samples, i.e. {} Hz: correct the stated rate or the times",
                    crate::settings::number(stated),
                    t[0],
                    t[t.len() - 1],
                    t.len(),
                    crate::settings::number((from_time * 1000.0).round() / 1000.0)
                ),
            )));
        }
    }
    match (sf.rate_hz, given) {
        (Some(s), Some(g)) if (s - g).abs() > 1e-6 * g.max(1.0) => {
            Err(Error::Input(InputError::file(description_file, format!("{field} is {g} Hz but {} samples at {s} Hz", sf.file))))
        }
        (Some(r), _) | (None, Some(r)) => Ok(r),
        (None, None) => Err(Error::Input(InputError::file(
            description_file,
            format!("{field}: {} does not state its sampling rate; add \"rate_hz\"", sf.file),
        ))),
    }
}

/// Sample times: the file's time column, else from its frame numbers (frame 1 at t = 0, so
/// files exported over the same frames align by frame number, not by row), else from the row.
/// Times and frame numbers must increase strictly (refused with the row otherwise).
fn times_of(sf: &SignalFile, rate: f64) -> Result<Vec<f64>> {
    let increasing = |v: &[f64], what: &str| -> Result<()> {
        for i in 1..v.len() {
            if v[i].partial_cmp(&v[i - 1]) != Some(std::cmp::Ordering::Greater) {
                return Err(Error::Input(InputError::cell(
                    &sf.file,
                    sf.line_of(i),
                    1,
                    format!(
                        "{what} {} follows {} on the row before: {what}s must increase strictly (a repeated, reordered or spliced row)",
                        v[i],
                        v[i - 1]
                    ),
                )));
            }
        }
        Ok(())
    };
    if let Some(t) = &sf.time {
        increasing(t, "time")?;
        return Ok(t.clone());
    }
    Ok(match &sf.items {
        Some(items) if !items.is_empty() => {
            increasing(items, "frame number")?;
            items.iter().map(|i| (i - 1.0) / rate).collect()
        }
        _ => (0..sf.frames).map(|i| i as f64 / rate).collect(),
    })
}

/// How far the markers spread along the lab axis they spread most along (the vertical for a
/// standing subject), m; `None` with fewer than 3.
fn vertical_extent(markers: &BTreeMap<String, Vec3>) -> Option<f64> {
    (markers.len() >= 3).then(|| {
        (0..3)
            .map(|i| {
                let (lo, hi) = markers.values().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p[i]), b.max(p[i])));
                hi - lo
            })
            .fold(0.0, f64::max)
    })
}

/// The label of `labels` that `name` means: itself, else the one label equal to it but for
/// case (none when two labels are).
fn resolve_label<'a, T>(name: &'a str, labels: &'a BTreeMap<String, T>) -> Option<&'a str> {
    if labels.contains_key(name) {
        return Some(name);
    }
    let mut same = labels.keys().filter(|l| l.eq_ignore_ascii_case(name));
    match (same.next(), same.next()) {
        (Some(one), None) => Some(one.as_str()),
        _ => None,
    }
}

/// The markers of a stated tracking list that a trial has (in its static trial and its motion,
/// a label matched in another case when unambiguous): the segment is tracked by those when at
/// least three remain not on one line (a rigid fit needs three), with a warning naming the
/// missing ones; otherwise refused, the message naming every missing marker, why, and the
/// nearest labels the files have.
fn usable_tracking(
    seg: Segment,
    list: &[String],
    lab_static: &BTreeMap<String, Vec3>,
    lab_motion: &BTreeMap<String, Vec<Vec3>>,
    static_file: &str,
    motion_file: &str,
    motion_sf: &SignalFile,
) -> Result<(Vec<String>, Option<String>)> {
    let motion_labels: Vec<String> = lab_motion.keys().cloned().collect();
    let static_labels: Vec<String> = lab_static.keys().cloned().collect();
    let nearest =
        |name: &str, labels: &[String]| detect::nearest_label(name, labels).map_or(String::new(), |l| format!("; nearest label: \"{l}\""));
    let (mut kept, mut missing_motion, mut missing_static) = (Vec::new(), Vec::new(), Vec::new());
    for name in list {
        match (resolve_label(name, lab_motion), resolve_label(name, lab_static)) {
            (Some(m), Some(s)) if m == s => kept.push(m.to_string()),
            (None, _) => missing_motion.push(format!("\"{name}\"{}", nearest(name, &motion_labels))),
            (Some(_), _) => missing_static.push(format!("\"{name}\"{}", nearest(name, &static_labels))),
        }
    }
    if missing_motion.is_empty() && missing_static.is_empty() {
        return Ok((kept, None));
    }
    // Not on one line: some marker stands 5 mm or more off the line through two others.
    let pts: Vec<Vec3> = kept.iter().map(|l| lab_static[l]).collect();
    let n = pts.len();
    let spread = (0..n)
        .flat_map(|a| (a + 1..n).flat_map(move |b| (0..n).map(move |c| (a, b, c))))
        .filter(|(a, b, c)| c != a && c != b)
        .map(|(a, b, c)| {
            let ab = pts[b] - pts[a];
            if ab.norm() < 1e-9 { 0.0 } else { ab.cross(&(pts[c] - pts[a])).norm() / ab.norm() }
        })
        .fold(0.0, f64::max);
    let mut why = Vec::new();
    if !missing_motion.is_empty() {
        why.push(format!("not in the motion file {motion_file}: {}", missing_motion.join(", ")));
    }
    if !missing_static.is_empty() {
        why.push(format!("not in the static trial {static_file}, so not registered to the {seg} (CAST): {}", missing_static.join(", ")));
    }
    let key = seg.key();
    if kept.len() < 3 || spread < 0.005 {
        let file = if missing_motion.is_empty() { static_file } else { motion_file };
        return Err(Error::Input(InputError::file(
            file,
            format!(
                "tracking.{key}: marker(s) {}; the {seg} keeps {} ({}), and a segment \
                 needs at least 3 markers not on one line (the motion file has: {})",
                why.join("; marker(s) "),
                kept.len(),
                if kept.is_empty() { "none".to_string() } else { kept.join(", ") },
                motion_sf.signal_list(12)
            ),
        )));
    }
    let warning = format!(
        "tracking.{key}: the {seg} is tracked by {} of its {} markers ({}); marker(s) {}",
        kept.len(),
        list.len(),
        kept.join(", "),
        why.join("; marker(s) ")
    );
    Ok((kept, Some(warning)))
}

/// The centre of a foot's tracking markers (lab frame, m) in each motion frame; `None` in a
/// frame where none of them is seen.
fn foot_centres(motion: &Motion, tracking: &[Vec<String>; 7], side: Side) -> Vec<Option<Vec3>> {
    let seg = Segment::new(SegmentKind::Foot, side);
    let tracks: Vec<&Vec<Vec3>> = tracking[seg.index()].iter().filter_map(|m| motion.markers.get(m)).collect();
    (0..motion.frames())
        .map(|f| {
            let pts = tracks.iter().map(|tr| tr[f]).filter(|p| p.iter().all(|x| x.is_finite()));
            let (sum, n) = pts.fold((Vec3::zeros(), 0usize), |(a, n), p| (a + p, n + 1));
            (n > 0).then(|| sum / n as f64)
        })
        .collect()
}

/// Linear interpolation of a vector series at time `t`; `None` outside the series, at a gap, or
/// when `t` falls between samples one of which is a gap.
pub fn interpolate(time: &[f64], v: &[Vec3], t: f64) -> Option<Vec3> {
    let n = time.len();
    if n == 0 {
        return None;
    }
    let tol = 1e-9 * (1.0 + t.abs());
    if t < time[0] - tol || t > time[n - 1] + tol {
        return None;
    }
    let j = time.partition_point(|x| *x < t - tol);
    let ok = |p: &Vec3| p.iter().all(|x| x.is_finite());
    if j < n && (time[j] - t).abs() <= tol {
        return ok(&v[j]).then_some(v[j]);
    }
    if j == 0 || j >= n {
        return None;
    }
    let (a, b) = (&v[j - 1], &v[j]);
    if !(ok(a) && ok(b)) {
        return None;
    }
    let w = (t - time[j - 1]) / (time[j] - time[j - 1]);
    Some(a + (b - a) * w)
}

/// The segment kinds each side's leg needs, for messages.
pub const LEG_SEGMENTS: [SegmentKind; 3] = [SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot];
