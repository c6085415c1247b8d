//! Surgical what-ifs (method.md §11): move a muscle attachment (or a group's shared distal site)
//! in the child's segment frame, or transfer a muscle's distal attachment to another muscle's,
//! then rerun and compare with the baseline. The same moves drive the attachment-site
//! sensitivity study ([`super::sensitivity`]).
//!
//! Displacements are in mm along the ANATOMICAL directions of the attachment's segment frame of
//! the child (after scaling): anterior (+X), proximal (+Y), medial (+Z for the left leg, -Z for
//! the right), so that one value means the same on both sides. A moved attachment moves every
//! path point of the muscle that lies on that segment (the insertion and its via points there),
//! as the attachment region moves with its tendon.

use crate::anatomy::{SegmentKind, Side};
use crate::error::{Error, Result};
use crate::geom::{Vec3, mirror_z, v3};
use crate::model::database::{Database, DbPathPoint};
use crate::model::scaling::{ScaledLeg, ScaledModel, ScaledPoint};
use serde::{Deserialize, Serialize};

/// One change to the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Change {
    /// Move the attachment of `muscles` on `segment`.
    Move {
        /// Database muscle names, or the name of a shared distal site (`quadriceps tendon`).
        muscles: Vec<String>,
        /// The segment whose points move.
        segment: SegmentKind,
        /// Anterior, proximal, medial displacement, mm.
        displacement_mm: [f64; 3],
    },
    /// Replace the distal part of `muscle`'s path (every point after its proximal-most segment)
    /// by `to`'s, and drop its wrap: a tendon transfer to `to`'s insertion.
    Transfer {
        /// The transferred muscle.
        muscle: String,
        /// The muscle whose distal attachment it takes.
        to: String,
    },
}

/// A named what-if.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WhatIf {
    /// Short name.
    pub name: String,
    /// What it models, in words.
    pub description: String,
    /// The legs it applies to.
    pub sides: Vec<Side>,
    /// The changes.
    pub changes: Vec<Change>,
}

/// The built-in procedures for `side`: named surgical what-ifs.
pub fn procedures(side: Side) -> Vec<WhatIf> {
    vec![
        WhatIf {
            name: "anteromedial tibial tubercle transfer".into(),
            description: "Anteromedialisation of the tibial tubercle (Fulkerson-type osteotomy): \
                          the quadriceps' tibial insertion moved 12 mm anteriorly and 10 mm medially"
                .into(),
            sides: vec![side],
            changes: vec![Change::Move {
                muscles: vec!["quadriceps tendon".into()],
                segment: SegmentKind::Shank,
                displacement_mm: [12.0, 0.0, 10.0],
            }],
        },
        WhatIf {
            name: "rectus femoris transfer to the sartorius insertion".into(),
            description: "Distal rectus femoris transfer (as for stiff-knee gait): the rectus femoris detached from the quadriceps \
                          tendon and sutured to the sartorius, taking its path behind the knee axis to the pes anserinus"
                .into(),
            sides: vec![side],
            changes: vec![Change::Transfer { muscle: "rectus femoris".into(), to: "sartorius".into() }],
        },
    ]
}

/// The procedure called `name` for `side` (an error listing the procedures when there is none).
pub fn procedure(name: &str, side: Side) -> Result<WhatIf> {
    let all = procedures(side);
    let names = all.iter().map(|w| format!("\"{}\"", w.name)).collect::<Vec<_>>().join(", ");
    all.into_iter()
        .find(|w| w.name == name)
        .ok_or_else(|| Error::Setting(format!("no what-if procedure \"{name}\" (expected one of: {names})")))
}

/// The segment holding the distal attachment of `name` (a muscle or a shared distal site): the
/// segment of the last path point, the same for every muscle the name stands for.
pub fn distal_segment(db: &Database, name: &str) -> Result<SegmentKind> {
    let idx = resolve(db, name)?;
    let seg = |i: usize| db.muscles[i].path.last().expect("validated database: every path has points").segment;
    let first = seg(idx[0]);
    if idx.iter().any(|&i| seg(i) != first) {
        return Err(Error::Setting(format!("what-if: the muscles of \"{name}\" insert on different segments; move them one by one")));
    }
    Ok(first)
}

/// A what-if moving the distal attachment of `target` (a muscle or a shared distal site, as
/// [`resolve`] reads it) on its segment ([`distal_segment`]) by `displacement_mm`: anterior,
/// proximal, medial, mm, in the child's segment frame, on each of `sides` (at least one).
pub fn move_attachment(db: &Database, target: &str, sides: &[Side], displacement_mm: [f64; 3]) -> Result<WhatIf> {
    if sides.is_empty() {
        return Err(Error::Setting("what-if: choose at least one leg".into()));
    }
    if displacement_mm.iter().any(|v| !v.is_finite()) {
        return Err(Error::Setting("what-if: the displacement must be three numbers (mm anterior, proximal, medial)".into()));
    }
    let segment = distal_segment(db, target)?;
    let [a, p, m] = displacement_mm;
    let w = WhatIf {
        name: format!("{target} moved {a} mm anterior, {p} mm proximal, {m} mm medial"),
        description: format!(
            "The distal attachment of {target} on the {segment} moved {a} mm \
             anteriorly, {p} mm proximally and {m} mm medially (child's segment frame)"
        ),
        sides: sides.to_vec(),
        changes: vec![Change::Move { muscles: vec![target.to_string()], segment, displacement_mm }],
    };
    w.check_with(db).map_err(|m| Error::Setting(format!("what-if: {m}")))?;
    Ok(w)
}

/// The database muscle indices a name stands for: a muscle name or a shared distal site.
pub fn resolve(db: &Database, name: &str) -> Result<Vec<usize>> {
    let by_muscle: Vec<usize> = db.muscles.iter().enumerate().filter(|(_, m)| m.name == name).map(|(i, _)| i).collect();
    if !by_muscle.is_empty() {
        return Ok(by_muscle);
    }
    let by_site: Vec<usize> =
        db.muscles.iter().enumerate().filter(|(_, m)| m.distal_site.as_deref() == Some(name)).map(|(i, _)| i).collect();
    if by_site.is_empty() {
        let names = db.muscles.iter().map(|m| m.name.as_str()).chain(db.muscles.iter().filter_map(|m| m.distal_site.as_deref()));
        return Err(Error::Setting(format!(
            "what-if: \"{name}\" is neither a muscle nor a distal attachment site of the database{}",
            did_you_mean(name, names)
        )));
    }
    Ok(by_site)
}

/// How many near names an unknown name's message lists.
const NEAR_NAMES: usize = 5;

/// ` (did you mean "rectus femoris", ...?)`: up to [`NEAR_NAMES`] of `names` close to `name`
/// (one contains the other, ignoring case, or at most a third of its letters differ), closest
/// first; empty when none is close. A misspelt muscle is the usual cause.
fn did_you_mean<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> String {
    let key = name.trim().to_lowercase();
    let mut near: Vec<(usize, &str)> = Vec::new();
    for n in names {
        let low = n.to_lowercase();
        let d = edit_distance(&key, &low);
        let contains = !key.is_empty() && (low.contains(&key) || key.contains(&low));
        if (contains || d <= (key.chars().count() / 3).max(2)) && !near.iter().any(|(_, m)| *m == n) {
            near.push((if contains { 0 } else { d }, n));
        }
    }
    near.sort();
    near.truncate(NEAR_NAMES);
    if near.is_empty() {
        return String::new();
    }
    format!(" (did you mean {}?)", near.iter().map(|(_, n)| format!("\"{n}\"")).collect::<Vec<_>>().join(", "))
}

/// Levenshtein distance in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// An anatomical displacement (anterior, proximal, medial; m) as a vector in a `side` segment
/// frame.
pub fn anatomical(side: Side, anterior_proximal_medial: [f64; 3]) -> Vec3 {
    let [a, p, m] = anterior_proximal_medial;
    Vec3::new(a, p, -side.sign() * m)
}

/// Move the points of muscle `i` on `segment` by `d` (m, segment frame).
pub fn move_points(leg: &mut ScaledLeg, i: usize, segment: SegmentKind, d: &Vec3) -> Result<()> {
    let m = leg.muscles.iter_mut().find(|m| m.index == i).expect("every database muscle is scaled");
    let mut moved = 0;
    for p in m.points.iter_mut().filter(|p| p.segment == segment) {
        p.local += d;
        moved += 1;
    }
    if moved == 0 {
        return Err(Error::Data(format!("what-if: muscle {i} has no point on the {segment}")));
    }
    Ok(())
}

/// Apply a what-if's changes to the legs it names (checked first, [`WhatIf::check_with`]).
pub fn apply(model: &ScaledModel, db: &Database, w: &WhatIf) -> Result<ScaledModel> {
    w.check_with(db).map_err(|m| Error::Setting(format!("what-if \"{}\": {m}", w.name)))?;
    let mut out = model.clone();
    for side in &w.sides {
        let leg = &mut out.legs[side.index()];
        for c in &w.changes {
            match c {
                Change::Move { muscles, segment, displacement_mm } => {
                    let d = anatomical(*side, displacement_mm.map(|v| v / 1000.0));
                    for name in muscles {
                        for i in resolve(db, name)? {
                            move_points(leg, i, *segment, &d)?;
                        }
                    }
                }
                Change::Transfer { muscle, to } => {
                    let (mi, ti) = (single(db, muscle)?, single(db, to)?);
                    let target: Vec<ScaledPoint> = leg.muscles.iter().find(|m| m.index == ti).expect("scaled").points.clone();
                    let m = leg.muscles.iter_mut().find(|m| m.index == mi).expect("scaled");
                    let first = m.points[0].segment;
                    m.points.retain(|p| p.segment == first);
                    m.points.extend(target.into_iter().filter(|p| p.segment > first));
                    m.wraps = false;
                }
            }
        }
    }
    Ok(out)
}

fn single(db: &Database, name: &str) -> Result<usize> {
    db.muscles.iter().position(|m| m.name == name).ok_or_else(|| {
        Error::Setting(format!(
            "what-if: no muscle \"{name}\" in the database{}",
            did_you_mean(name, db.muscles.iter().map(|m| m.name.as_str()))
        ))
    })
}

/// The largest displacement a what-if may make, mm (the length of the anterior, proximal,
/// medial vector): osteotomies and transfers move attachments by millimetres to a few
/// centimetres; more is a unit slip (cm or m read as mm).
pub const MAX_DISPLACEMENT_MM: f64 = 50.0;

/// The database with the what-if's changes as made on `side` of this child (displacements
/// converted back through that side's scaling into the database's own segment frames), so
/// that scaling it to this child reproduces the changed `side` exactly. Reused, a database
/// applies its changes to both legs.
pub fn modified_database(db: &Database, model: &ScaledModel, w: &WhatIf, side: Side) -> Result<Database> {
    let mut out = db.clone();
    let frames = model.database_frames;
    let leg = &model.legs[side.index()];
    for c in &w.changes {
        match c {
            Change::Move { muscles, segment, displacement_mm } => {
                // Child anatomical frame -> database anatomical frame (undo the scaling and,
                // on the left, the mirroring) -> database segment frame.
                let d_child = anatomical(side, displacement_mm.map(|v| v / 1000.0));
                let d_right = if side == Side::Left { mirror_z(&d_child) } else { d_child };
                let d_anat = match segment {
                    // The pelvis map's linear part carries displacements; on the left it acts on
                    // the mirrored database point.
                    SegmentKind::Pelvis => {
                        let inv = model
                            .pelvis_map
                            .linear
                            .try_inverse()
                            .ok_or_else(|| Error::Data("what-if: the pelvis map is singular".into()))?;
                        let d = inv * d_child;
                        if side == Side::Left { mirror_z(&d) } else { d }
                    }
                    _ => {
                        let f = leg.scale.of(*segment);
                        Vec3::new(d_right.x / f.x, d_right.y / f.y, d_right.z / f.z)
                    }
                };
                let in_pelvis = frames[segment.chain_index()].vector_to_parent(&d_anat);
                let d_seg = db.reference_posture.pose(*segment).vector_to_local(&in_pelvis);
                for name in muscles {
                    for i in resolve(db, name)? {
                        for p in out.muscles[i].path.iter_mut().filter(|p| p.segment == *segment) {
                            p.point = (v3(p.point) + d_seg).into();
                        }
                    }
                }
            }
            Change::Transfer { muscle, to } => {
                let (mi, ti) = (single(db, muscle)?, single(db, to)?);
                let target: Vec<DbPathPoint> = db.muscles[ti].path.clone();
                let m = &mut out.muscles[mi];
                let first = m.path[0].segment;
                m.path.retain(|p| p.segment == first);
                m.path.extend(target.into_iter().filter(|p| p.segment > first));
                m.wrap = None;
                m.distal_site = db.muscles[ti].distal_site.clone();
            }
        }
        let note = format!(" What-if \"{}\" applied ({side} side of the child it was made on).", w.name);
        for name in change_muscles(c) {
            for i in resolve(db, &name)? {
                if !out.muscles[i].source.ends_with(&note) {
                    out.muscles[i].source.push_str(&note);
                }
            }
        }
    }
    out.name = format!("{} + {}", db.name, w.name);
    out.validate("what-if database")?;
    Ok(out)
}

fn change_muscles(c: &Change) -> Vec<String> {
    match c {
        Change::Move { muscles, .. } => muscles.clone(),
        Change::Transfer { muscle, .. } => vec![muscle.clone()],
    }
}

impl WhatIf {
    /// Parse a what-if file; the first bad field is reported by its JSON path, then
    /// [`WhatIf::check`]'s problems (a leading UTF-8 BOM is skipped).
    pub fn from_json(text: &str, file: &str) -> Result<WhatIf> {
        let w: WhatIf = crate::error::parse_json(text).map_err(|p| Error::Input(p.into_input_error(file)))?;
        w.check().map_err(|m| Error::Input(crate::error::InputError::file(file, m)))?;
        Ok(w)
    }

    /// [`WhatIf::from_json`], then the names against the database in use
    /// ([`WhatIf::check_with`]), every problem reported as the file's: what the CLI's `whatif
    /// --file` reads.
    pub fn from_json_for(text: &str, file: &str, db: &Database) -> Result<WhatIf> {
        let w = WhatIf::from_json(text, file)?;
        w.check_with(db).map_err(|m| Error::Input(crate::error::InputError::file(file, m)))?;
        Ok(w)
    }

    /// The checks that need no database, as `path: message` with the field's path in a what-if
    /// file (`changes[0].displacement_mm`): at least one leg, each once; at least one change;
    /// every displacement three finite numbers, not zero (that moves the attachment onto
    /// itself) and at most [`MAX_DISPLACEMENT_MM`] long; no muscle transferred to itself (its
    /// own insertion: nothing would change). A what-if that changes nothing would give a
    /// comparison of zeros that looks like a finding.
    pub fn check(&self) -> Result<(), String> {
        if self.sides.is_empty() {
            return Err("sides: expected at least one of \"left\", \"right\"".into());
        }
        for (i, side) in self.sides.iter().enumerate() {
            if let Some(j) = self.sides[..i].iter().position(|s| s == side) {
                return Err(format!("sides[{i}]: the {side} leg is listed twice (also sides[{j}]); list each leg once"));
            }
        }
        if self.changes.is_empty() {
            return Err("changes: expected at least one change (a move or a transfer)".into());
        }
        for (k, c) in self.changes.iter().enumerate() {
            match c {
                Change::Move { muscles, displacement_mm, .. } => {
                    if muscles.is_empty() {
                        return Err(format!("changes[{k}].muscles: expected at least one muscle or distal attachment site"));
                    }
                    let path = format!("changes[{k}].displacement_mm");
                    let n = crate::settings::number;
                    let shown = displacement_mm.map(n).join(", ");
                    if displacement_mm.iter().any(|v| !v.is_finite()) {
                        return Err(format!("{path}: [{shown}] is not three finite numbers (expected mm anterior, proximal, medial)"));
                    }
                    let length = displacement_mm.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if length == 0.0 {
                        return Err(format!(
                            "{path}: [{shown}] moves the attachment onto itself (expected a displacement other than zero)"
                        ));
                    }
                    if length > MAX_DISPLACEMENT_MM {
                        return Err(format!(
                            "{path}: [{shown}] is {} mm long; expected at most {} mm",
                            n((length * 1000.0).round() / 1000.0),
                            n(MAX_DISPLACEMENT_MM)
                        ));
                    }
                }
                Change::Transfer { muscle, to } => {
                    if muscle == to {
                        return Err(format!(
                            "changes[{k}].to: \"{to}\" is the transferred muscle itself (a transfer onto its own insertion changes nothing)"
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// [`WhatIf::check`], then the names against database `db`: every moved name a muscle or a
    /// distal attachment site with points on the segment, every transferred muscle and target a
    /// muscle (an unknown name's message lists the near names).
    pub fn check_with(&self, db: &Database) -> Result<(), String> {
        self.check()?;
        let strip = |e: Error| e.to_string().trim_start_matches("what-if: ").to_string();
        for (k, c) in self.changes.iter().enumerate() {
            match c {
                Change::Move { muscles, segment, .. } => {
                    for (j, name) in muscles.iter().enumerate() {
                        let idx = resolve(db, name).map_err(|e| format!("changes[{k}].muscles[{j}]: {}", strip(e)))?;
                        if let Some(&i) = idx.iter().find(|&&i| !db.muscles[i].path.iter().any(|p| p.segment == *segment)) {
                            return Err(format!("changes[{k}].segment: muscle \"{}\" has no point on the {segment}", db.muscles[i].name));
                        }
                    }
                }
                Change::Transfer { muscle, to } => {
                    single(db, muscle).map_err(|e| format!("changes[{k}].muscle: {}", strip(e)))?;
                    single(db, to).map_err(|e| format!("changes[{k}].to: {}", strip(e)))?;
                }
            }
        }
        Ok(())
    }
}

/// Baseline against what-if peaks for one side and outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeakChange {
    /// Side.
    pub side: Side,
    /// Outcome (a peak of the summary).
    pub outcome: String,
    /// Baseline value.
    pub baseline: f64,
    /// What-if value.
    pub modified: f64,
}

/// A what-if run beside its baseline.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The what-if.
    pub whatif: WhatIf,
    /// The baseline run.
    pub baseline: crate::pipeline::Results,
    /// The run with the changes.
    pub modified: crate::pipeline::Results,
    /// Peaks side by side.
    pub peaks: Vec<PeakChange>,
    /// The baseline scaled model (for saving the changed database).
    pub model: ScaledModel,
}

impl Comparison {
    /// The changed database as made on `side` (see [`modified_database`]).
    pub fn database(&self, db: &Database, side: Side) -> Result<Database> {
        modified_database(db, &self.model, &self.whatif, side)
    }

    /// The changed database as saved (`whatif_database.json`): made on the what-if's first leg.
    pub fn saved_database(&self, db: &Database) -> Result<Database> {
        let side = *self.whatif.sides.first().ok_or_else(|| Error::Setting("what-if: no leg to save the changes of".into()))?;
        self.database(db, side)
    }
}

/// Run the baseline and the what-if on the same prepared trial (with the settings it carries).
pub fn compare(trial: &crate::input::Trial, db: &Database, w: &WhatIf) -> Result<Comparison> {
    let prep = crate::pipeline::prepare(trial, db)?;
    let baseline = crate::pipeline::run_prepared(&prep, db, Default::default())?;
    let mut changed = prep.clone();
    changed.model = apply(&prep.model, db, w)?;
    let modified = crate::pipeline::run_prepared(&changed, db, Default::default())?;
    let (ob, om) = (baseline.input_outliers(), modified.input_outliers());
    let mut peaks = Vec::new();
    for side in Side::BOTH {
        let (b, m) = (&super::peaks::side_peaks(&baseline, side, &ob), &super::peaks::side_peaks(&modified, side, &om));
        for (name, x, y) in [
            ("knee_dp_bw", b.knee_dp_bw, m.knee_dp_bw),
            ("knee_ap_bw", b.knee_ap_bw, m.knee_ap_bw),
            ("knee_ml_bw", b.knee_ml_bw, m.knee_ml_bw),
            ("knee_total_bw", b.knee_total_bw, m.knee_total_bw),
            ("patellofemoral_bw", b.patellofemoral_bw, m.patellofemoral_bw),
            ("hip_total_bw", b.hip_total_bw, m.hip_total_bw),
            ("ankle_total_bw", b.ankle_total_bw, m.ankle_total_bw),
        ] {
            peaks.push(PeakChange { side, outcome: name.into(), baseline: x, modified: y });
        }
    }
    Ok(Comparison { whatif: w.clone(), baseline, modified, peaks, model: prep.model })
}

/// The peaks side by side as text records: header `side`, `outcome`, `baseline`, `whatif`,
/// `change` (what-if minus baseline), then one record per side and outcome (×BW, 3 decimals).
pub fn peak_records(c: &Comparison) -> Vec<Vec<String>> {
    let f = |v: f64| crate::io::fixed(v, 3);
    let mut out: Vec<Vec<String>> = vec![["side", "outcome", "baseline", "whatif", "change"].iter().map(|h| h.to_string()).collect()];
    for p in &c.peaks {
        out.push(vec![p.side.name().to_string(), p.outcome.clone(), f(p.baseline), f(p.modified), f(p.modified - p.baseline)]);
    }
    out
}

/// `whatif_comparison.csv`: time (s, full precision as in frames.csv); per side the knee contact
/// force components of the baseline, the what-if and their difference, ×BW.
pub fn comparison_csv(c: &Comparison) -> String {
    let mut w = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(Vec::new());
    let mut header = vec!["time_s".to_string()];
    for side in Side::BOTH {
        for comp in ["dp", "ap", "ml", "total"] {
            for which in ["baseline", "whatif", "difference"] {
                header.push(format!("{}_knee_{comp}_{which}_bw", side.name()));
            }
        }
    }
    w.write_record(&header).expect("in-memory CSV");
    let f = |v: f64| crate::io::fixed(v, 6);
    for (k, t) in c.baseline.time.iter().enumerate() {
        let mut row = vec![crate::io::exact(*t)];
        for side in Side::BOTH {
            let (b, m) = (&c.baseline.frames[k][side.index()].knee_jcf(), &c.modified.frames[k][side.index()].knee_jcf());
            for (x, y) in [(b.dp, m.dp), (b.ap, m.ap), (b.ml, m.ml), (b.total(), m.total())] {
                row.extend([f(x), f(y), f(y - x)]);
            }
        }
        w.write_record(&row).expect("in-memory CSV");
    }
    String::from_utf8(w.into_inner().expect("in-memory CSV")).expect("UTF-8")
}
