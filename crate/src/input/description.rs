//! The input description file `kneeload.json`: who the subject is, how the lab's axes point,
//! which file holds what, and how names in the files map to the model's roles.
//!
//! Example (the demo child's):
//! ```json
//! {
//!   "kneeload": 1,
//!   "subject": { "id": "demo-child", "mass_kg": 35.0, "height_m": 1.32, "age_years": 9, "sex": "male" },
//!   "lab": { "up": "+Z", "forward": "+Y" },
//!   "static": { "file": "static.txt", "format": "v3d", "length_unit": "m" },
//!   "motion": { "file": "motion.txt", "format": "v3d", "length_unit": "m", "rate_hz": 100 },
//!   "kinetics": { "file": "kinetics.txt", "format": "v3d", "rate_hz": 100, "signals": "v3d" },
//!   "landmarks": { "preset": "study" },
//!   "tracking": { "pelvis": ["SAC1", "SAC2", "SAC3"], "left_thigh": ["LTH1", "LTH2", "LTH3", "LTH4"] }
//! }
//! ```

use crate::anatomy::{JointKind, Side};
use crate::error::{Error, InputError, Result};
use crate::io::{FileFormat, ParseOptions, PlateBaseline};
use crate::settings::Settings;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The description format version this build reads.
pub const DESCRIPTION_VERSION: u32 = 1;

/// A whole description file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Description {
    /// Format version; must be 1.
    pub kneeload: u32,
    /// The subject.
    pub subject: SubjectInfo,
    /// Which lab axes point up and forward (each a signed axis or `"auto"`).
    pub lab: LabAxes,
    /// The static (standing) trial with the landmarks; all or some frames are averaged.
    #[serde(rename = "static")]
    pub static_trial: StaticFile,
    /// The motion trial: landmark or cluster-marker trajectories.
    pub motion: MotionFile,
    /// Joint kinetics exported by the lab (this or `force_plates`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kinetics: Option<KineticsFile>,
    /// Force plates, from which joint kinetics are computed by inverse dynamics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_plates: Option<PlatesFile>,
    /// Surface EMG, for the agreement analysis (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emg: Option<EmgFile>,
    /// How landmark roles are named in the files.
    #[serde(default)]
    pub landmarks: LandmarkNames,
    /// Markers that track each segment in the motion trial (technical clusters, CAST), keyed
    /// `pelvis`, `left_thigh`, `left_shank`, `left_foot`, `right_...`. A segment not listed is
    /// tracked by its own landmarks found in the motion file.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tracking: BTreeMap<String, Vec<String>>,
    /// The task the motion trial records: `squat`, `gait` or `auto` (default: detected from the
    /// motion, [`crate::input::detect::task`]).
    #[serde(default, skip_serializing_if = "TaskSetting::is_auto")]
    pub task: TaskSetting,
    /// Overrides of the model parameters (see [`Settings`]).
    #[serde(default)]
    pub settings: Settings,
}

/// The description's `task`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TaskSetting {
    /// Detected from the motion (default).
    #[default]
    Auto,
    /// A squat (the study's task).
    Squat,
    /// Walking.
    Gait,
}

impl TaskSetting {
    /// Whether the task is left to detection.
    pub fn is_auto(&self) -> bool {
        *self == TaskSetting::Auto
    }
}

/// Subject anthropometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectInfo {
    /// A label for reports (never sent anywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Body mass, kg (required; body weight = mass × g).
    pub mass_kg: f64,
    /// Standing height, m (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Age, years (optional; the paediatric segment table uses it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub age_years: Option<f64>,
    /// Sex (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sex: Option<Sex>,
}

/// Sex, as recorded by the lab.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sex {
    /// Male.
    Male,
    /// Female.
    Female,
}

/// A signed lab axis: `+X`, `-Y` ...
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LabAxis {
    /// +X
    #[serde(rename = "+X")]
    PosX,
    /// -X
    #[serde(rename = "-X")]
    NegX,
    /// +Y
    #[serde(rename = "+Y")]
    PosY,
    /// -Y
    #[serde(rename = "-Y")]
    NegY,
    /// +Z
    #[serde(rename = "+Z")]
    PosZ,
    /// -Z
    #[serde(rename = "-Z")]
    NegZ,
}

impl LabAxis {
    /// The six signed axes.
    pub const ALL: [LabAxis; 6] = [LabAxis::PosX, LabAxis::NegX, LabAxis::PosY, LabAxis::NegY, LabAxis::PosZ, LabAxis::NegZ];
    /// The signed axis of index 0..3 and sign.
    pub fn from_index_sign(i: usize, positive: bool) -> LabAxis {
        LabAxis::ALL[2 * i.min(2) + usize::from(!positive)]
    }
    /// The unit vector of the axis, lab frame.
    pub fn unit(self) -> crate::geom::Vec3 {
        let (i, s) = self.index_sign();
        let mut v = crate::geom::Vec3::zeros();
        v[i] = s;
        v
    }
    /// (axis index 0..3, sign).
    pub fn index_sign(self) -> (usize, f64) {
        match self {
            LabAxis::PosX => (0, 1.0),
            LabAxis::NegX => (0, -1.0),
            LabAxis::PosY => (1, 1.0),
            LabAxis::NegY => (1, -1.0),
            LabAxis::PosZ => (2, 1.0),
            LabAxis::NegZ => (2, -1.0),
        }
    }
    /// As written in files.
    pub fn name(self) -> &'static str {
        match self {
            LabAxis::PosX => "+X",
            LabAxis::NegX => "-X",
            LabAxis::PosY => "+Y",
            LabAxis::NegY => "-Y",
            LabAxis::PosZ => "+Z",
            LabAxis::NegZ => "-Z",
        }
    }
}

/// A stated lab axis, or `"auto"`: found from the data ([`crate::input::detect`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisSetting {
    /// This signed axis (checked against the data: a clear contradiction is refused).
    Axis(LabAxis),
    /// Detected from the force plates, the static trial or the motion.
    Auto,
}

impl AxisSetting {
    /// The stated axis, `None` for `auto`.
    pub fn stated(self) -> Option<LabAxis> {
        match self {
            AxisSetting::Axis(a) => Some(a),
            AxisSetting::Auto => None,
        }
    }
    /// As written in files.
    pub fn name(self) -> &'static str {
        match self {
            AxisSetting::Axis(a) => a.name(),
            AxisSetting::Auto => "auto",
        }
    }
}

impl From<LabAxis> for AxisSetting {
    fn from(a: LabAxis) -> Self {
        AxisSetting::Axis(a)
    }
}

impl Serialize for AxisSetting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for AxisSetting {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        const NAMES: [&str; 7] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z", "auto"];
        let s = String::deserialize(d)?;
        if s == "auto" {
            return Ok(AxisSetting::Auto);
        }
        LabAxis::ALL.into_iter().find(|a| a.name() == s).map(AxisSetting::Axis).ok_or_else(|| serde::de::Error::unknown_variant(&s, &NAMES))
    }
}

/// The lab's axes. The pipeline works in a canonical frame: X forward, Y up, Z to the
/// subject's right; the lab data are rotated into it on reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabAxes {
    /// The lab axis pointing up (against gravity), or `auto`.
    pub up: AxisSetting,
    /// The lab axis pointing in the subject's forward (walking/facing) direction, or `auto`.
    pub forward: AxisSetting,
}

/// A length unit stated for a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// metres
    M,
    /// centimetres
    Cm,
    /// millimetres
    Mm,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn to_m(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Cm => 0.01,
            LengthUnit::Mm => 0.001,
        }
    }
    /// Parse a unit as files write it (`mm`, `m`, `cm`, any case).
    pub fn parse(s: &str) -> Option<LengthUnit> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "meters" | "metres" => Some(LengthUnit::M),
            "cm" => Some(LengthUnit::Cm),
            "mm" => Some(LengthUnit::Mm),
            _ => None,
        }
    }
    /// As written.
    pub fn name(self) -> &'static str {
        match self {
            LengthUnit::M => "m",
            LengthUnit::Cm => "cm",
            LengthUnit::Mm => "mm",
        }
    }
}

/// The static trial file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticFile {
    /// File name, relative to the description's folder.
    pub file: String,
    /// Its format.
    pub format: FileFormat,
    /// Its length unit, when the file does not state one (TRC files do).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_unit: Option<LengthUnit>,
    /// First and last frame (1-based, inclusive) to average; all frames when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<[usize; 2]>,
}

/// The motion trial file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionFile {
    /// File name, relative to the description's folder.
    pub file: String,
    /// Its format.
    pub format: FileFormat,
    /// Its length unit, when the file does not state one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_unit: Option<LengthUnit>,
    /// Sampling rate, Hz, when the file does not state one (Visual3D exports do not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

/// Whether exported moments are internal (the model's convention) or external.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MomentConvention {
    /// Net internal moment of the proximal on the distal segment (method.md §2). Default.
    #[default]
    Internal,
    /// External moments: the signs of forces and moments are flipped on reading.
    External,
}

/// A moment unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum MomentUnit {
    /// N·m (default).
    #[default]
    #[serde(rename = "N.m")]
    Nm,
    /// N·mm.
    #[serde(rename = "N.mm")]
    Nmm,
}

impl MomentUnit {
    /// N·m per unit.
    pub fn to_nm(self) -> f64 {
        match self {
            MomentUnit::Nm => 1.0,
            MomentUnit::Nmm => 0.001,
        }
    }
}

/// The joint kinetics file: net joint force and moment at each ankle, knee and hip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KineticsFile {
    /// File name, relative to the description's folder.
    pub file: String,
    /// Its format.
    pub format: FileFormat,
    /// Sampling rate, Hz, when the file does not state one. Must equal the motion rate (or the
    /// file's times must cover the motion frames; values are interpolated on time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Internal (default) or external moments.
    #[serde(default)]
    pub moments: MomentConvention,
    /// Unit of the moments.
    #[serde(default)]
    pub moment_unit: MomentUnit,
    /// Signal names: a preset (`"v3d"`: `LKNEE_FORCE`, `LKNEE_MOMENT` ...) or a map from
    /// `left_knee_force`, `left_knee_moment`, ... to signal references (`NAME` or `TYPE:NAME`).
    #[serde(default)]
    pub signals: KineticsSignals,
}

/// Kinetics signal names: a preset name or an explicit map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum KineticsSignals {
    /// A preset: `v3d` (`LANKLE_FORCE`, `LANKLE_MOMENT`, ... `RHIP_MOMENT`).
    Preset(String),
    /// Role (`left_knee_force`) -> signal reference.
    Map(BTreeMap<String, String>),
}

impl Default for KineticsSignals {
    fn default() -> Self {
        KineticsSignals::Preset("v3d".into())
    }
}

impl KineticsSignals {
    /// The roles a map must give: `left_ankle_force` ... `right_hip_moment`.
    pub fn roles() -> Vec<String> {
        let mut out = Vec::new();
        for side in Side::BOTH {
            for joint in JointKind::ALL {
                for q in ["force", "moment"] {
                    out.push(format!("{}_{}_{q}", side.name(), joint.name()));
                }
            }
        }
        out
    }

    /// A known preset, or a map giving every role and nothing else (as `path: message`), so
    /// that the description's error names the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        match self {
            KineticsSignals::Preset(p) if p == "v3d" => Ok(()),
            KineticsSignals::Preset(p) => Err(format!(
                "kinetics.signals: unknown preset \"{p}\" (expected \"v3d\", or a map from roles such as left_knee_moment to signal names)"
            )),
            KineticsSignals::Map(m) => {
                let roles = Self::roles();
                if let Some(k) = m.keys().find(|k| !roles.contains(k)) {
                    return Err(format!("kinetics.signals.{k}: unknown role (expected {} ... {})", roles[0], roles[roles.len() - 1]));
                }
                match roles.iter().find(|r| !m.contains_key(*r)) {
                    Some(r) => Err(format!("kinetics.signals: no entry \"{r}\" (every side, joint and force/moment needs one)")),
                    None => Ok(()),
                }
            }
        }
    }

    /// The signal reference for a side, joint and quantity (`force` / `moment`).
    pub fn reference(&self, side: Side, joint: JointKind, quantity: &str) -> Result<String> {
        match self {
            KineticsSignals::Preset(p) if p == "v3d" => {
                Ok(format!("{}{}_{}", side.letter(), joint.name().to_ascii_uppercase(), quantity.to_ascii_uppercase()))
            }
            KineticsSignals::Preset(p) => Err(Error::Setting(format!(
                "kinetics.signals: unknown preset \"{p}\" (expected \"v3d\", or a map from roles such as left_knee_moment to signal names)"
            ))),
            KineticsSignals::Map(m) => {
                let key = format!("{}_{}_{}", side.name(), joint.name(), quantity);
                m.get(&key).cloned().ok_or_else(|| {
                    Error::Setting(format!("kinetics.signals: no entry \"{key}\" (every side, joint and force/moment needs one)"))
                })
            }
        }
    }
}

/// Which force the plate signals give.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ForceOn {
    /// The ground reaction on the subject (default; vertical component positive up).
    #[default]
    Subject,
    /// The force the subject applies to the plate (signs flipped on reading).
    Plate,
}

/// Which foot a plate is under.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum PlateFoot {
    /// Found from the foot positions (default).
    #[default]
    Auto,
    /// Always the left foot.
    Left,
    /// Always the right foot.
    Right,
}

/// One plate's signals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSignals {
    /// Force signal (3 components, N), or the prefix of three scalar columns.
    pub force: String,
    /// Centre of pressure signal (3 components, the file's length unit).
    pub cop: String,
    /// Free moment signal (3 components, the moment unit); optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_moment: Option<String>,
    /// Foot assignment.
    #[serde(default)]
    pub foot: PlateFoot,
}

/// The force-plate file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatesFile {
    /// File name, relative to the description's folder.
    pub file: String,
    /// Its format.
    pub format: FileFormat,
    /// Sampling rate, Hz, when the file does not state one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Length unit of the centres of pressure, when the file does not state one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_unit: Option<LengthUnit>,
    /// Unit of the free moments.
    #[serde(default)]
    pub moment_unit: MomentUnit,
    /// Whether forces are on the subject (default) or on the plate.
    #[serde(default)]
    pub force_on: ForceOn,
    /// Time of the first plate sample relative to the first motion frame, s. Default 0.
    #[serde(default)]
    pub offset_s: f64,
    /// The plates. May be left out for a C3D file (format `c3d` or `c3d-analog`): every plate
    /// of its FORCE_PLATFORM parameters is then used, each foot found from the data.
    #[serde(default)]
    pub plates: Vec<PlateSignals>,
    /// A C3D file's FORCE_PLATFORM:ZERO baseline: `auto` (default: subtracted when it holds
    /// no load, refused otherwise), `subtract` or `keep` ([`PlateBaseline`]). Other formats
    /// hold loads already zeroed; there it must stay `auto`.
    #[serde(default, skip_serializing_if = "PlateBaseline::is_auto")]
    pub baseline: PlateBaseline,
}

impl PlatesFile {
    /// How the plate file is parsed.
    pub fn parse_options(&self) -> ParseOptions {
        ParseOptions { plate_baseline: self.baseline }
    }
}

impl PlatesFile {
    /// The plates' signals in `sf` (the file as parsed): those listed, or for a C3D file that
    /// lists none, every plate it holds (`FORCE:FPn`, `COFP:FPn`, `FREEMOMENT:FPn`).
    pub fn signals(&self, sf: &crate::io::SignalFile) -> Vec<PlateSignals> {
        if !self.plates.is_empty() || !self.format.is_binary() {
            return self.plates.clone();
        }
        super::presets::plates_in(sf)
    }
}

/// The surface EMG file: raw (unprocessed) signals, any unit (they are normalised).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmgFile {
    /// File name, relative to the description's folder.
    pub file: String,
    /// Its format: `v3d` (Visual3D ASCII, ANALOG signals), `mot`, `csv` (a header row of
    /// channel names, then one row per sample; a `time` column is used when present), `nexus`
    /// (a Vicon Nexus CSV export's Devices section) or `c3d` (a C3D file's analog channels).
    pub format: EmgFormat,
    /// Sampling rate, Hz, when the file does not state one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Time of the first EMG sample relative to the first motion frame, s. Default 0.
    #[serde(default)]
    pub offset_s: f64,
    /// Model muscle (`right vastus medialis`: side and database name) -> channel name.
    pub channels: BTreeMap<String, String>,
}

/// Formats an EMG file may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EmgFormat {
    /// Visual3D ASCII export.
    V3d,
    /// OpenSim MOT/STO.
    Mot,
    /// Comma-separated values with a header row.
    Csv,
    /// A Vicon Nexus CSV export's `Devices` section (each EMG channel a component of its
    /// device: name the channel `Device - EMG` ... as the file's reader lists it).
    Nexus,
    /// A C3D file's analog channels (ANALOG:LABELS).
    C3d,
}

/// Landmark naming: a preset plus per-role overrides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkNames {
    /// Preset: `study` (the study's names, LASIS ... RGT), `opensim-gait2392`, `plug-in-gait`,
    /// `cast-ior`, or `auto` (default: the preset naming most of the static trial's labels,
    /// [`crate::input::detect::best_preset`]).
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Role (canonical name, e.g. `LLE`) -> the name used in the files. Overrides the preset.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub names: BTreeMap<String, String>,
}

fn default_preset() -> String {
    crate::input::detect::AUTO.into()
}

impl Default for LandmarkNames {
    fn default() -> Self {
        LandmarkNames { preset: default_preset(), names: BTreeMap::new() }
    }
}

impl Description {
    /// Parse a description; the first bad field is reported by its JSON path. A leading UTF-8
    /// BOM is skipped, as in the data files.
    pub fn from_json(text: &str, file: &str) -> Result<Description> {
        let mut d: Description = crate::error::parse_json(text).map_err(|p| Error::Input(p.into_input_error(file)))?;
        // A C3D file's plates and EMG are its analog samples, whichever C3D name was given.
        if let Some(p) = d.force_plates.as_mut()
            && p.format == FileFormat::C3d
        {
            p.format = FileFormat::C3dAnalog;
        }
        d.validate(file)?;
        Ok(d)
    }

    /// Checks beyond the JSON shape.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |path: &str, msg: String| Error::Input(InputError::file(file, format!("{path}: {msg}")));
        if self.kneeload != DESCRIPTION_VERSION {
            return Err(bad("kneeload", format!("expected format version {DESCRIPTION_VERSION}, found {}", self.kneeload)));
        }
        let m = self.subject.mass_kg;
        if !(m.is_finite() && (5.0..=250.0).contains(&m)) {
            return Err(bad(
                "subject.mass_kg",
                format!("expected a body mass in kg between 5 and 250, found {}", crate::settings::number(m)),
            ));
        }
        if let Some(h) = self.subject.height_m
            && !(h.is_finite() && (0.5..=2.5).contains(&h))
        {
            return Err(bad(
                "subject.height_m",
                format!("expected a height in metres between 0.5 and 2.5, found {}", crate::settings::number(h)),
            ));
        }
        if let Some(a) = self.subject.age_years
            && !(a.is_finite() && (0.0..=120.0).contains(&a))
        {
            return Err(bad("subject.age_years", format!("expected an age in years, found {}", crate::settings::number(a))));
        }
        if let (Some(up), Some(forward)) = (self.lab.up.stated(), self.lab.forward.stated())
            && up.index_sign().0 == forward.index_sign().0
        {
            return Err(bad("lab", format!("up ({}) and forward ({}) must be different axes", up.name(), forward.name())));
        }
        for (path, r) in [("motion.rate_hz", self.motion.rate_hz), ("kinetics.rate_hz", self.kinetics.as_ref().and_then(|k| k.rate_hz))]
            .into_iter()
            .chain(std::iter::once(("force_plates.rate_hz", self.force_plates.as_ref().and_then(|p| p.rate_hz))))
            .chain(std::iter::once(("emg.rate_hz", self.emg.as_ref().and_then(|e| e.rate_hz))))
        {
            if let Some(r) = r
                && !(r.is_finite() && r > 0.0)
            {
                return Err(bad(path, format!("expected a positive sampling rate in Hz, found {}", crate::settings::number(r))));
            }
        }
        if self.kinetics.is_none() && self.force_plates.is_none() {
            return Err(bad("kinetics", "give joint kinetics (\"kinetics\") or force plates (\"force_plates\")".into()));
        }
        if let Some(k) = &self.kinetics {
            k.signals.check().map_err(|m| Error::Input(InputError::file(file, m)))?;
        }
        if let Some(p) = &self.force_plates {
            if p.plates.is_empty() && !p.format.is_binary() {
                return Err(bad("force_plates.plates", "expected at least one plate (only a C3D file describes its own plates)".into()));
            }
            if p.format.is_binary() && (p.force_on != ForceOn::Subject || p.moment_unit != MomentUnit::default() || p.length_unit.is_some())
            {
                return Err(bad(
                    "force_plates",
                    "a C3D file's plates are computed from its FORCE_PLATFORM calibration, on \
                     the subject, in N, m and N·m: remove force_on, moment_unit and length_unit"
                        .into(),
                ));
            }
            if !p.format.is_binary() && p.baseline != PlateBaseline::Auto {
                return Err(bad(
                    "force_plates.baseline",
                    format!(
                        "\"{}\" applies to a C3D file's FORCE_PLATFORM:ZERO; {} exports hold loads already zeroed: remove it",
                        p.baseline.name(),
                        p.format.name()
                    ),
                ));
            }
        }
        for (path, f) in [("static.format", self.static_trial.format), ("motion.format", self.motion.format)] {
            if f == FileFormat::C3dAnalog {
                return Err(bad(
                    path,
                    "\"c3d-analog\" is a C3D file's analog samples (plates, EMG); its markers are format \"c3d\"".into(),
                ));
            }
        }
        for key in self.tracking.keys() {
            if crate::anatomy::Segment::from_key(key).is_none() {
                return Err(bad(
                    &format!("tracking.{key}"),
                    "unknown segment; expected pelvis, left_thigh, left_shank, left_foot, right_thigh, right_shank or right_foot".into(),
                ));
            }
        }
        for role in self.landmarks.names.keys() {
            if crate::anatomy::Landmark::from_name(role).is_none() {
                return Err(bad(
                    &format!("landmarks.names.{role}"),
                    "unknown landmark role; expected a study name such as LLE, RASIS, SACRUM, LHJC".into(),
                ));
            }
        }
        // Every setting in its range ([`Settings::check`]), reported as this file's error.
        self.settings.check().map_err(|m| Error::Input(InputError::file(file, m)))?;
        Ok(())
    }
}
