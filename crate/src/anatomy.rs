//! Names a biomechanist recognises: sides, segments, joints and the study's 29 landmark roles
//! (method.md §3, Appendix B of the study).

use serde::{Deserialize, Serialize};
use std::fmt;

/// Body side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Left limb.
    Left,
    /// Right limb.
    Right,
}

impl Side {
    /// Both sides, left first (the order used in every output).
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// "left" / "right".
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    /// "L" / "R", the prefix labs use.
    pub fn letter(self) -> &'static str {
        match self {
            Side::Left => "L",
            Side::Right => "R",
        }
    }
    /// +1 for the right side, -1 for the left: the sign of a lateral offset along +Z.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }
    /// Index 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A segment of the lower-limb model, independent of side. The order is the kinematic chain
/// from proximal to distal, used to find where a muscle path crosses a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// Pelvis (shared by both legs).
    Pelvis,
    /// Thigh (femur).
    Thigh,
    /// Shank (tibia and fibula).
    Shank,
    /// Foot (rigid, toes included).
    Foot,
}

impl SegmentKind {
    /// Proximal to distal.
    pub const ALL: [SegmentKind; 4] = [SegmentKind::Pelvis, SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot];
    /// Position in the chain: pelvis 0, thigh 1, shank 2, foot 3.
    pub fn chain_index(self) -> usize {
        self as usize
    }
    /// Lower-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Pelvis => "pelvis",
            SegmentKind::Thigh => "thigh",
            SegmentKind::Shank => "shank",
            SegmentKind::Foot => "foot",
        }
    }
}

impl fmt::Display for SegmentKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One of the seven segments of a subject: the pelvis, or a limb segment of one side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Segment {
    /// Which segment.
    pub kind: SegmentKind,
    /// Its side; `None` for the pelvis.
    pub side: Option<Side>,
}

impl Segment {
    /// The pelvis.
    pub const PELVIS: Segment = Segment { kind: SegmentKind::Pelvis, side: None };
    /// All seven segments: pelvis, then left thigh, shank, foot, then right.
    pub const ALL: [Segment; 7] = [
        Segment::PELVIS,
        Segment { kind: SegmentKind::Thigh, side: Some(Side::Left) },
        Segment { kind: SegmentKind::Shank, side: Some(Side::Left) },
        Segment { kind: SegmentKind::Foot, side: Some(Side::Left) },
        Segment { kind: SegmentKind::Thigh, side: Some(Side::Right) },
        Segment { kind: SegmentKind::Shank, side: Some(Side::Right) },
        Segment { kind: SegmentKind::Foot, side: Some(Side::Right) },
    ];
    /// A limb segment (or the pelvis when `kind` is `Pelvis`).
    pub fn new(kind: SegmentKind, side: Side) -> Segment {
        match kind {
            SegmentKind::Pelvis => Segment::PELVIS,
            k => Segment { kind: k, side: Some(side) },
        }
    }
    /// Index into [`Segment::ALL`].
    pub fn index(self) -> usize {
        match self.side {
            None => 0,
            Some(s) => 1 + 3 * s.index() + (self.kind.chain_index() - 1),
        }
    }
    /// Name used in description files and messages: `pelvis`, `left_thigh`, ...
    pub fn key(self) -> String {
        match self.side {
            None => "pelvis".into(),
            Some(s) => format!("{}_{}", s.name(), self.kind.name()),
        }
    }
    /// Parse a [`Segment::key`].
    pub fn from_key(key: &str) -> Option<Segment> {
        Segment::ALL.into_iter().find(|s| s.key() == key)
    }
}

impl fmt::Display for Segment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.side {
            None => f.write_str("pelvis"),
            Some(s) => write!(f, "{} {}", s.name(), self.kind.name()),
        }
    }
}

/// A joint of one leg, proximal segment to distal segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Pelvis–thigh.
    Hip,
    /// Thigh–shank.
    Knee,
    /// Shank–foot.
    Ankle,
}

impl JointKind {
    /// Proximal to distal.
    pub const ALL: [JointKind; 3] = [JointKind::Hip, JointKind::Knee, JointKind::Ankle];
    /// The proximal segment.
    pub fn proximal(self) -> SegmentKind {
        match self {
            JointKind::Hip => SegmentKind::Pelvis,
            JointKind::Knee => SegmentKind::Thigh,
            JointKind::Ankle => SegmentKind::Shank,
        }
    }
    /// The distal segment.
    pub fn distal(self) -> SegmentKind {
        match self {
            JointKind::Hip => SegmentKind::Thigh,
            JointKind::Knee => SegmentKind::Shank,
            JointKind::Ankle => SegmentKind::Foot,
        }
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Hip => "hip",
            JointKind::Knee => "knee",
            JointKind::Ankle => "ankle",
        }
    }
    /// 0 hip, 1 knee, 2 ankle.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for JointKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A landmark role without its side: the study's Appendix B list (per side unless pelvic), plus
/// the hip joint centre for when a lab or a database supplies it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum LandmarkKind {
    /// 1st metatarsal head (foot).
    MT1,
    /// Navicular tuberosity (foot).
    NT,
    /// 5th metatarsal head (foot).
    MT5H,
    /// Base (tuberosity) of the 5th metatarsal (foot).
    MT5,
    /// Calcaneus, posterior (foot).
    CALC,
    /// Lateral malleolus (shank).
    LM,
    /// Medial malleolus (shank).
    MM,
    /// Tibial tuberosity (shank).
    TT,
    /// Fibular head (shank).
    FH,
    /// Lateral femoral epicondyle (thigh).
    LE,
    /// Medial femoral epicondyle (thigh).
    ME,
    /// Greater trochanter (thigh).
    GT,
    /// Hip joint centre, when given rather than estimated (pelvis and thigh).
    HJC,
    /// Anterior superior iliac spine (pelvis; one per side).
    ASIS,
    /// Posterior superior iliac spine (pelvis; one per side).
    PSIS,
    /// Sacrum (pelvis; single, no side).
    SACRUM,
}

impl LandmarkKind {
    /// The twelve per-side limb landmarks of the study.
    pub const LIMB: [LandmarkKind; 12] = [
        LandmarkKind::MT1,
        LandmarkKind::NT,
        LandmarkKind::MT5H,
        LandmarkKind::MT5,
        LandmarkKind::CALC,
        LandmarkKind::LM,
        LandmarkKind::MM,
        LandmarkKind::TT,
        LandmarkKind::FH,
        LandmarkKind::LE,
        LandmarkKind::ME,
        LandmarkKind::GT,
    ];
    /// The segment the landmark is fixed to.
    pub fn segment(self) -> SegmentKind {
        use LandmarkKind::*;
        match self {
            MT1 | NT | MT5H | MT5 | CALC => SegmentKind::Foot,
            LM | MM | TT | FH => SegmentKind::Shank,
            LE | ME | GT => SegmentKind::Thigh,
            HJC | ASIS | PSIS | SACRUM => SegmentKind::Pelvis,
        }
    }
    /// Upper-case short name.
    pub fn name(self) -> &'static str {
        use LandmarkKind::*;
        match self {
            MT1 => "MT1",
            NT => "NT",
            MT5H => "MT5H",
            MT5 => "MT5",
            CALC => "CALC",
            LM => "LM",
            MM => "MM",
            TT => "TT",
            FH => "FH",
            LE => "LE",
            ME => "ME",
            GT => "GT",
            HJC => "HJC",
            ASIS => "ASIS",
            PSIS => "PSIS",
            SACRUM => "SACRUM",
        }
    }
    /// Anatomical description, for messages and the page.
    pub fn description(self) -> &'static str {
        use LandmarkKind::*;
        match self {
            MT1 => "1st metatarsal head",
            NT => "navicular tuberosity",
            MT5H => "5th metatarsal head",
            MT5 => "base of the 5th metatarsal",
            CALC => "calcaneus (posterior)",
            LM => "lateral malleolus",
            MM => "medial malleolus",
            TT => "tibial tuberosity",
            FH => "fibular head",
            LE => "lateral femoral epicondyle",
            ME => "medial femoral epicondyle",
            GT => "greater trochanter",
            HJC => "hip joint centre",
            ASIS => "anterior superior iliac spine",
            PSIS => "posterior superior iliac spine",
            SACRUM => "sacrum",
        }
    }
}

/// A landmark role of a subject: a kind and, except for the sacrum, a side. Its canonical name
/// (the study's) is the side letter followed by the kind: `LLE`, `RASIS`, `SACRUM`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Landmark {
    /// Which landmark.
    pub kind: LandmarkKind,
    /// Its side (`None` only for the sacrum).
    pub side: Option<Side>,
}

impl Landmark {
    /// A sided landmark.
    pub fn new(kind: LandmarkKind, side: Side) -> Landmark {
        Landmark { kind, side: if kind == LandmarkKind::SACRUM { None } else { Some(side) } }
    }
    /// The sacrum.
    pub const SACRUM: Landmark = Landmark { kind: LandmarkKind::SACRUM, side: None };

    /// The study's 29 landmarks: LASIS, RASIS, LPSIS, RPSIS, SACRUM, then the 12 limb
    /// landmarks of each side, left first.
    pub fn study29() -> Vec<Landmark> {
        let mut v = vec![
            Landmark::new(LandmarkKind::ASIS, Side::Left),
            Landmark::new(LandmarkKind::ASIS, Side::Right),
            Landmark::new(LandmarkKind::PSIS, Side::Left),
            Landmark::new(LandmarkKind::PSIS, Side::Right),
            Landmark::SACRUM,
        ];
        for side in Side::BOTH {
            for k in LandmarkKind::LIMB {
                v.push(Landmark::new(k, side));
            }
        }
        v
    }

    /// The canonical name: `LLE`, `RASIS`, `SACRUM`, `LHJC`.
    pub fn name(self) -> String {
        match self.side {
            None => self.kind.name().to_string(),
            Some(s) => format!("{}{}", s.letter(), self.kind.name()),
        }
    }

    /// Parse a canonical name.
    pub fn from_name(name: &str) -> Option<Landmark> {
        if name == "SACRUM" {
            return Some(Landmark::SACRUM);
        }
        let (side, rest) = match name.split_at_checked(1)? {
            ("L", r) => (Side::Left, r),
            ("R", r) => (Side::Right, r),
            _ => return None,
        };
        let kinds = LandmarkKind::LIMB.iter().chain(&[LandmarkKind::HJC, LandmarkKind::ASIS, LandmarkKind::PSIS]);
        kinds.copied().find(|k| k.name() == rest).map(|k| Landmark::new(k, side))
    }

    /// The subject segment the landmark is fixed to.
    pub fn segment(self) -> Segment {
        match (self.kind.segment(), self.side) {
            (SegmentKind::Pelvis, _) | (_, None) => Segment::PELVIS,
            (k, Some(s)) => Segment::new(k, s),
        }
    }
}

impl fmt::Display for Landmark {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_has_29_landmarks_with_round_trip_names() {
        let all = Landmark::study29();
        assert_eq!(all.len(), 29);
        for l in all {
            assert_eq!(Landmark::from_name(&l.name()), Some(l), "{l}");
        }
    }

    #[test]
    fn segment_indices_match_all() {
        for (i, s) in Segment::ALL.iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(Segment::from_key(&s.key()), Some(*s));
        }
    }
}
