//! The demo child: a physically consistent synthetic trial, made deterministically
//! (`kneeload demo --out fixtures/demo-child`).
//!
//! A 9-year-old boy, 1.32 m, 35 kg, performs 5 body-weight half squats (upright, descend to
//! about 85° knee flexion, hold about 1 s, ascend), feet flat on two force plates, hands behind
//! the neck. The generator:
//!
//! 1. defines the child's skeleton in anatomical segment frames (method.md §4): the 29 study
//!    landmarks are the default database's, expressed in its anatomical frames and scaled per
//!    segment and axis by child-to-adult factors (about 0.74; diagonal scaling keeps every frame
//!    rule exact), the hip centres are Harrington's from the scaled pelvis, the right navicular
//!    sits 6 mm lower (the over-pronated right foot), and technical clusters sit on the sacrum,
//!    thighs, shanks and feet;
//! 2. drives it with smooth kinematics: feet fixed on the plates (toe-out 7°), ankle
//!    dorsiflexion and knee flexion following a C² (quintic) squat profile per repetition (depth,
//!    timing and asymmetry varying from one repetition to the next), hip centres from the leg
//!    chain, the pelvis shifted 4-8 mm to the left and dropped 0.7-1.3° on the left at depth
//!    (the mild asymmetry: the left leg works harder), and the trunk (one rigid
//!    "upper body" with the pelvis) tilted at every instant so that the whole-body centre of mass
//!    stays over the mid-foot; knees are hinges at the knee centre, hips and ankles ball joints;
//! 3. computes the ground reactions from whole-body dynamics (ΣF = Σ m (a - g); the moment
//!    about the lab origin from every segment's momentum rate), giving each foot its share by
//!    the lever rule that the moment equation imposes, one common AP centre of pressure and equal
//!    free moments;
//! 4. computes each leg's joint kinetics bottom-up with exact kinematic derivatives (central
//!    differences of the exact motion with h = 1 ms), independently of the library's inverse
//!    dynamics;
//! 5. writes Visual3D ASCII exports in a lab frame with Z up and Y forward: `static.txt` (2 s
//!    standing, landmarks and cluster markers), `motion.txt` (100 Hz clusters, with a short
//!    occlusion of one thigh marker), `kinetics.txt` (the exact joint kinetics) and
//!    `forceplates.txt` (1000 Hz), with gait-lab-sized noise (markers 0.7 mm, force 1.5 N,
//!    centre of pressure 1 mm, free moment 0.05 N·m, all Gaussian, ChaCha8 seed 2392), and two
//!    descriptions: `kneeload.json` (joint kinetics) and `kneeload-plates.json` (force plates).

use crate::anatomy::{JointKind, Landmark, LandmarkKind, Segment, SegmentKind, Side};
use crate::dynamics::inertia::{SegmentInertia, segment_inertia};
use crate::error::{Error, Result};
use crate::geom::{Mat3, Pose, Vec3, mirror_z, unit};
use crate::io::{Signal, SignalFile};
use crate::settings::SegmentTable;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Body mass, kg.
pub const MASS_KG: f64 = 35.0;
/// Height, m.
pub const HEIGHT_M: f64 = 1.32;
/// Age, years.
pub const AGE_YEARS: f64 = 9.0;
/// Motion sampling rate, Hz.
pub const MOTION_HZ: f64 = 100.0;
/// Force-plate sampling rate, Hz.
pub const PLATE_HZ: f64 = 1000.0;
const G: f64 = 9.81;
const SEED: u64 = 2392;

/// Half the distance between the ankle centres, m.
const HALF_STANCE: f64 = 0.090;
/// Foot progression (toe-out) angle, rad.
const TOE_OUT: f64 = 7.0 * PI / 180.0;

/// Quiet standing before the first and after the last repetition, s.
const LEAD_IN: f64 = 1.0;
const TAIL: f64 = 1.0;

/// One repetition: relative depth; descent, hold, ascent and rest durations (s); and the
/// asymmetry at depth: the pelvis shifted towards the left (m) and dropped on the left (deg).
struct Rep {
    depth: f64,
    descent: f64,
    hold: f64,
    ascent: f64,
    rest: f64,
    shift_m: f64,
    obliquity_deg: f64,
}

impl Rep {
    fn duration(&self) -> f64 {
        self.descent + self.hold + self.ascent + self.rest
    }
}

/// The five repetitions, varying as a child's do from one to the next.
const REPS: [Rep; 5] = [
    Rep { depth: 0.95, descent: 1.20, hold: 1.00, ascent: 1.15, rest: 0.80, shift_m: 0.006, obliquity_deg: 1.0 },
    Rep { depth: 1.00, descent: 1.35, hold: 1.10, ascent: 1.25, rest: 0.90, shift_m: 0.005, obliquity_deg: 0.9 },
    Rep { depth: 0.89, descent: 1.10, hold: 0.90, ascent: 1.05, rest: 0.75, shift_m: 0.005, obliquity_deg: 0.9 },
    Rep { depth: 0.98, descent: 1.25, hold: 1.05, ascent: 1.30, rest: 0.85, shift_m: 0.008, obliquity_deg: 1.3 },
    Rep { depth: 0.93, descent: 1.15, hold: 0.95, ascent: 1.10, rest: 0.80, shift_m: 0.004, obliquity_deg: 0.7 },
];
/// Knee flexion and ankle dorsiflexion of the nominal leg chain at full depth, rad.
const KNEE_MAX: f64 = 87.0 * PI / 180.0;
const ANKLE_MAX: f64 = 27.0 * PI / 180.0;

/// Total duration of the motion trial, s.
pub fn duration_s() -> f64 {
    LEAD_IN + REPS.iter().map(Rep::duration).sum::<f64>() + TAIL
}

// The generator's sines and cosines come from the `libm` crate, not the platform's maths
// library: the same bits natively and in the browser (wasm), so the page's demo child is the
// very bytes of fixtures/demo-child (the kinetics come from second differences with h = 1 ms,
// which turn a last-bit difference into a visible one).
fn sin(x: f64) -> f64 {
    libm::sin(x)
}
fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// Rotation by `angle` (rad) about canonical axis `axis` (0 X, 1 Y, 2 Z).
fn axis_rotation(axis: usize, angle: f64) -> Mat3 {
    let (s, c) = (sin(angle), cos(angle));
    match axis {
        0 => Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// C² smoothstep on [0, 1].
fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
}

/// Squat depth s(t) in [0, 1] (relative to the deepest repetition), and the repetition's
/// asymmetry at depth (pelvis shift to the left, m; left pelvic drop, deg).
fn phase(t: f64) -> (f64, f64, f64) {
    let mut u = t - LEAD_IN;
    for r in &REPS {
        if u < 0.0 {
            break;
        }
        if u < r.duration() {
            let s = r.depth
                * if u < r.descent {
                    smooth(u / r.descent)
                } else if u < r.descent + r.hold {
                    1.0
                } else if u < r.descent + r.hold + r.ascent {
                    1.0 - smooth((u - r.descent - r.hold) / r.ascent)
                } else {
                    0.0
                };
            return (s, r.shift_m, r.obliquity_deg);
        }
        u -= r.duration();
    }
    (0.0, 0.0, 0.0)
}

/// The child's skeleton: landmarks and clusters in anatomical segment frames (right side; the
/// left is the mirror image, except the right foot's over-pronation).
struct Skeleton {
    /// Thigh length HJC-KJC, m.
    thigh_l: f64,
    /// Shank length KJC-AJC, m.
    shank_l: f64,
    /// Ankle centre height above the floor with the foot flat, m.
    ankle_h: f64,
    pelvis: BTreeMap<Landmark, Vec3>,
    hjc_local: [Vec3; 2],
    right: BTreeMap<LandmarkKind, Vec3>,
    clusters: Vec<(Segment, String, Vec3)>,
    inertia: [[SegmentInertia; 3]; 2],
    upper_body: SegmentInertia,
}

/// Child-to-database scale factors per segment (X, Y, Z of the anatomical frames): a 9-year-old
/// of 1.32 m against gait2392's adult of 1.80 m.
const CHILD_FACTORS: [(SegmentKind, [f64; 3]); 4] = [
    (SegmentKind::Pelvis, [0.74, 0.74, 0.74]),
    (SegmentKind::Thigh, [0.74, 0.755, 0.74]),
    (SegmentKind::Shank, [0.72, 0.765, 0.72]),
    (SegmentKind::Foot, [0.76, 0.74, 0.74]),
];

fn factors(seg: SegmentKind) -> Vec3 {
    let f = CHILD_FACTORS.iter().find(|(s, _)| *s == seg).expect("every segment").1;
    Vec3::new(f[0], f[1], f[2])
}

/// The child's landmarks: the default database's, expressed in its anatomical frames (the
/// model's frame rules) and scaled by [`CHILD_FACTORS`]. Diagonal scaling keeps every frame rule
/// exact, so the child's frames built from these landmarks are the generator's segment frames.
fn skeleton() -> Result<Skeleton> {
    use LandmarkKind::*;
    let db = crate::model::database::Database::default_database();
    let db_lm = crate::model::scaling::database_landmarks(&db);
    let get = |l: Landmark| db_lm.get(&l).copied();
    let set = crate::model::anatomical::LandmarkSet { label: "demo generator", get: &get };
    let db_pelvis = crate::model::anatomical::pelvis(&set)?;
    let db_hjc = db_lm[&Landmark::new(HJC, Side::Right)];
    let db_leg = crate::model::anatomical::leg(&set, Side::Right, db_hjc)?;
    let frame_of = |seg: SegmentKind| match seg {
        SegmentKind::Pelvis => db_pelvis.frame,
        SegmentKind::Thigh => db_leg.thigh,
        SegmentKind::Shank => db_leg.shank,
        SegmentKind::Foot => db_leg.foot,
    };
    let child = |l: Landmark| -> Vec3 {
        let seg = l.kind.segment();
        frame_of(seg).point_to_local(&db_lm[&l]).component_mul(&factors(seg))
    };
    let mut pelvis = BTreeMap::new();
    for l in [
        Landmark::new(ASIS, Side::Left),
        Landmark::new(ASIS, Side::Right),
        Landmark::new(PSIS, Side::Left),
        Landmark::new(PSIS, Side::Right),
        Landmark::SACRUM,
    ] {
        pelvis.insert(l, child(l));
    }
    let pw = (pelvis[&Landmark::new(ASIS, Side::Right)] - pelvis[&Landmark::new(ASIS, Side::Left)]).norm();
    let mid_psis = (pelvis[&Landmark::new(PSIS, Side::Right)] + pelvis[&Landmark::new(PSIS, Side::Left)]) / 2.0;
    let pd = mid_psis.norm();
    // Harrington et al. 2007, as the model computes it.
    let hjc = |s: Side| Vec3::new(-0.24 * pd * 1e3 - 9.9, -0.30 * pw * 1e3 - 10.9, s.sign() * (0.33 * pw * 1e3 + 7.3)) / 1e3;
    let mut right = BTreeMap::new();
    for k in LandmarkKind::LIMB {
        right.insert(k, child(Landmark::new(k, Side::Right)));
    }
    let kjc = (right[&LE] + right[&ME]) / 2.0;
    let ajc = (right[&LM] + right[&MM]) / 2.0;
    let thigh_l = kjc.norm();
    let shank_l = ajc.norm();
    // The foot's lowest landmark sits 1 cm above the floor (skin over the heel and the
    // metatarsal heads).
    let lowest = [CALC, MT1, MT5H].iter().map(|k| right[k].y).fold(f64::INFINITY, f64::min);
    let ankle_h = 0.010 - lowest;
    let mut clusters = Vec::new();
    for side in Side::BOTH {
        let m = |p: Vec3| if side == Side::Left { mirror_z(&p) } else { p };
        let l = side.letter();
        let th = [(0.032, -0.120, 0.074), (-0.018, -0.122, 0.078), (0.030, -0.182, 0.070), (-0.020, -0.180, 0.073)];
        let sh = [(0.030, -0.110, 0.052), (-0.012, -0.112, 0.056), (0.028, -0.170, 0.046), (-0.014, -0.172, 0.049)];
        let ft = [(-0.062, -0.030, 0.004), (0.070, -0.008, -0.004), (0.040, -0.040, 0.040)];
        for (i, p) in th.iter().enumerate() {
            clusters.push((Segment::new(SegmentKind::Thigh, side), format!("{l}TH{}", i + 1), m(Vec3::new(p.0, p.1, p.2))));
        }
        for (i, p) in sh.iter().enumerate() {
            clusters.push((Segment::new(SegmentKind::Shank, side), format!("{l}SH{}", i + 1), m(Vec3::new(p.0, p.1, p.2))));
        }
        for (i, p) in ft.iter().enumerate() {
            clusters.push((Segment::new(SegmentKind::Foot, side), format!("{l}FT{}", i + 1), m(Vec3::new(p.0, p.1, p.2))));
        }
    }
    for (i, p) in [(-0.140, 0.030, -0.028), (-0.140, 0.032, 0.028), (-0.146, -0.015, 0.002)].iter().enumerate() {
        clusters.push((Segment::PELVIS, format!("SACR{}", i + 1), Vec3::new(p.0, p.1, p.2)));
    }
    // Segment inertia from the model's default paediatric table, so the library's inverse
    // dynamics and the generator agree on the body.
    let mut inertia = [[SegmentInertia { mass_kg: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros() }; 3]; 2];
    for side in Side::BOTH {
        let m = |p: Vec3| if side == Side::Left { mirror_z(&p) } else { p };
        let toe = m((right[&MT1] + right[&MT5H]) / 2.0);
        let segs = [
            (SegmentKind::Thigh, Vec3::zeros(), m(kjc)),
            (SegmentKind::Shank, Vec3::zeros(), m(ajc)),
            (SegmentKind::Foot, Vec3::zeros(), toe),
        ];
        for (i, (k, p, d)) in segs.iter().enumerate() {
            inertia[side.index()][i] = segment_inertia(SegmentTable::Jensen1989, *k, MASS_KG, Some(AGE_YEARS), p, d)?.0;
        }
    }
    let legs: f64 = inertia.iter().flatten().map(|s| s.mass_kg).sum();
    let ub_mass = MASS_KG - legs;
    // Pelvis, trunk, head and arms (hands behind the neck) as one rigid body; radii of gyration
    // about its centre of mass: 0.17 m about the transverse axes, 0.09 m about the long axis.
    let upper_body = SegmentInertia {
        mass_kg: ub_mass,
        com: Vec3::new(-0.035, 0.235, 0.0),
        inertia: Mat3::from_diagonal(&Vec3::new(0.17f64.powi(2), 0.09f64.powi(2), 0.17f64.powi(2))) * ub_mass,
    };
    Ok(Skeleton { thigh_l, shank_l, ankle_h, pelvis, hjc_local: [hjc(Side::Left), hjc(Side::Right)], right, clusters, inertia, upper_body })
}

impl Skeleton {
    /// A limb landmark of a side in its segment frame; the right foot is over-pronated
    /// (navicular 6 mm lower).
    fn limb(&self, k: LandmarkKind, side: Side) -> Vec3 {
        let p = self.right[&k];
        let p = if side == Side::Right && k == LandmarkKind::NT { p - Vec3::new(0.0, 0.006, 0.0) } else { p };
        if side == Side::Left { mirror_z(&p) } else { p }
    }
}

/// The seven segment poses (canonical lab frame) at one instant, indexed as [`Segment::ALL`].
type Poses = [Pose; 7];

/// Fixed foot poses on the floor.
fn foot_pose(sk: &Skeleton, side: Side) -> Pose {
    // Toe-out: the left foot turns to the left (-Z), the right to the right.
    let yaw = axis_rotation(1, side.sign() * -TOE_OUT);
    Pose { rot: yaw, origin: Vec3::new(0.0, sk.ankle_h, side.sign() * HALF_STANCE) }
}

/// Leg chain IK: thigh and shank frames from the hip centre, the fixed ankle centre and the
/// knee's forward direction; the knee is a hinge whose axis is normal to the leg plane.
fn leg_chain(sk: &Skeleton, hjc: Vec3, ajc: Vec3, side: Side) -> Result<(Pose, Pose)> {
    let (thigh_l, shank_l) = (sk.thigh_l, sk.shank_l);
    let d = ajc - hjc;
    let dn = d.norm();
    let u = d / dn;
    if dn >= thigh_l + shank_l {
        return Err(Error::Data("demo generator: the leg cannot reach the floor".into()));
    }
    let a = (thigh_l * thigh_l - shank_l * shank_l + dn * dn) / (2.0 * dn);
    let h = (thigh_l * thigh_l - a * a).sqrt();
    let fwd = Vec3::new(cos(TOE_OUT), 0.0, side.sign() * sin(TOE_OUT));
    let w = unit(&(fwd - u * u.dot(&fwd))).expect("forward not along the leg");
    let kjc = hjc + u * a + w * h;
    // Hinge axis, pointing to the right.
    let z = unit(&(ajc - kjc).cross(&(kjc - hjc))).expect("leg not straight");
    let ty = (hjc - kjc) / thigh_l;
    let sy = (kjc - ajc) / shank_l;
    Ok((Pose::from_axes(hjc, ty.cross(&z), ty, z), Pose::from_axes(kjc, sy.cross(&z), sy, z)))
}

/// Pose of the whole body at time `t` for a given pelvis tilt `tilt` (rad, anterior +).
fn body_at(sk: &Skeleton, t: f64, tilt: f64) -> Result<Poses> {
    let (s, shift, drop_deg) = phase(t);
    // Nominal sagittal leg chain for the mid-hip point.
    let th_a = ANKLE_MAX * s + 0.004 * sin(2.0 * PI * 0.31 * t);
    let th_k = KNEE_MAX * s;
    let lean = th_k - th_a;
    let mid_hjc = Vec3::new(
        sk.shank_l * sin(th_a) - sk.thigh_l * sin(lean),
        sk.ankle_h + sk.shank_l * cos(th_a) + sk.thigh_l * cos(lean) - 0.0007,
        -shift * s,
    );
    let obliquity = drop_deg.to_radians() * s;
    let rotation = 1.5f64.to_radians() * s;
    let rot = axis_rotation(2, -tilt) * axis_rotation(0, -obliquity) * axis_rotation(1, rotation);
    let hjc_mid_local = (sk.hjc_local[0] + sk.hjc_local[1]) / 2.0;
    let pelvis = Pose { rot, origin: mid_hjc - rot * hjc_mid_local };
    let mut poses = [Pose::identity(); 7];
    poses[0] = pelvis;
    for side in Side::BOTH {
        let foot = foot_pose(sk, side);
        let (thigh, shank) = leg_chain(sk, pelvis.point_to_parent(&sk.hjc_local[side.index()]), foot.origin, side)?;
        poses[Segment::new(SegmentKind::Thigh, side).index()] = thigh;
        poses[Segment::new(SegmentKind::Shank, side).index()] = shank;
        poses[Segment::new(SegmentKind::Foot, side).index()] = foot;
    }
    Ok(poses)
}

/// Whole-body centre of mass.
fn com(sk: &Skeleton, p: &Poses) -> Vec3 {
    let mut m = sk.upper_body.mass_kg;
    let mut c = p[0].point_to_parent(&sk.upper_body.com) * m;
    for side in Side::BOTH {
        for (i, k) in [SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot].iter().enumerate() {
            let si = &sk.inertia[side.index()][i];
            c += p[Segment::new(*k, side).index()].point_to_parent(&si.com) * si.mass_kg;
            m += si.mass_kg;
        }
    }
    c / m
}

/// The body at time `t`, with the pelvis tilt that keeps the centre of mass over the mid-foot
/// (found by the secant method to machine precision, so the motion stays smooth).
fn pose_at(sk: &Skeleton, t: f64) -> Result<Poses> {
    let target = 0.032 + 0.003 * sin(2.0 * PI * 0.23 * t + 0.7);
    let f = |tilt: f64| -> Result<f64> { Ok(com(sk, &body_at(sk, t, tilt)?).x - target) };
    let (mut a, mut b) = (0.0, 0.5);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    for _ in 0..60 {
        if fb == fa || fb.abs() < 1e-15 {
            break;
        }
        let c = b - fb * (b - a) / (fb - fa);
        a = b;
        fa = fb;
        b = c;
        fb = f(b)?;
    }
    if fb.abs() > 1e-12 {
        return Err(Error::Data(format!("demo generator: balance not found at t = {t:.3} s")));
    }
    body_at(sk, t, b)
}

/// Exact kinematic derivatives at `t` by central differences of the exact motion (h = 1 ms).
struct Derivs {
    /// Poses at t - h, t, t + h.
    near: [Poses; 3],
    /// Angular velocity per segment, lab, rad/s.
    omega: [Vec3; 7],
    /// Angular acceleration per segment, lab, rad/s².
    alpha: [Vec3; 7],
}

const H: f64 = 1e-3;

fn derivs(sk: &Skeleton, t: f64) -> Result<Derivs> {
    let p = [pose_at(sk, t - 2.0 * H)?, pose_at(sk, t - H)?, pose_at(sk, t)?, pose_at(sk, t + H)?, pose_at(sk, t + 2.0 * H)?];
    let mut omega = [Vec3::zeros(); 7];
    let mut alpha = [Vec3::zeros(); 7];
    for s in 0..7 {
        let w = |i: usize| crate::dynamics::newton_euler::rotation_log(&(p[i + 1][s].rot * p[i - 1][s].rot.transpose())) / (2.0 * H);
        omega[s] = w(2);
        alpha[s] = (w(3) - w(1)) / (2.0 * H);
    }
    Ok(Derivs { near: [p[1], p[2], p[3]], omega, alpha })
}

impl Derivs {
    /// Acceleration of a point fixed in segment `s` (lab).
    fn point_acc(&self, s: usize, local: &Vec3) -> Vec3 {
        let x = |i: usize| self.near[i][s].point_to_parent(local);
        (x(2) - x(1) * 2.0 + x(0)) / (H * H)
    }
}

/// The exact state at one instant: ground reactions and joint kinetics.
struct Instant {
    poses: Poses,
    /// Acceleration of the upper body's centre of mass (for the consistency check).
    ub_acc: Vec3,
    grf: [crate::kinetics::FootReaction; 2],
    kinetics: [[crate::kinetics::JointLoad; 3]; 2],
}

fn instant(sk: &Skeleton, t: f64) -> Result<Instant> {
    let d = derivs(sk, t)?;
    let g = Vec3::new(0.0, -G, 0.0);
    // Every segment: mass, COM (lab), linear acceleration, momentum-rate terms.
    struct Body {
        m: f64,
        c: Vec3,
        a: Vec3,
        dh: Vec3,
    }
    let mut bodies = Vec::with_capacity(7);
    let poses = d.near[1];
    let body = |s: usize, si: &SegmentInertia| -> Body {
        let f = &poses[s];
        let i_lab = f.rot * si.inertia * f.rot.transpose();
        let (w, al) = (d.omega[s], d.alpha[s]);
        Body { m: si.mass_kg, c: f.point_to_parent(&si.com), a: d.point_acc(s, &si.com), dh: i_lab * al + w.cross(&(i_lab * w)) }
    };
    bodies.push(body(0, &sk.upper_body));
    for side in Side::BOTH {
        for (i, k) in [SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot].iter().enumerate() {
            bodies.push(body(Segment::new(*k, side).index(), &sk.inertia[side.index()][i]));
        }
    }
    let f_tot: Vec3 = bodies.iter().map(|b| (b.a - g) * b.m).sum();
    let m_tot: Vec3 = bodies.iter().map(|b| b.c.cross(&((b.a - g) * b.m)) + b.dh).sum();
    // One effective centre of pressure on the floor (y = 0) and a common free moment:
    // c × F + 2 T ŷ = M about the lab origin.
    let z_eff = -m_tot.x / f_tot.y;
    let x_cop = m_tot.z / f_tot.y;
    let free = (m_tot.y - (z_eff * f_tot.x - x_cop * f_tot.z)) / 2.0;
    // Lever rule along the line of the two foot centre lines.
    let zc = |s: Side| foot_pose(sk, s).point_to_parent(&Vec3::new(0.04, 0.0, 0.0)).z;
    let (zl, zr) = (zc(Side::Left), zc(Side::Right));
    let r_left = (zr - z_eff) / (zr - zl);
    let mut grf = [crate::kinetics::FootReaction::default(); 2];
    for side in Side::BOTH {
        let share = if side == Side::Left { r_left } else { 1.0 - r_left };
        grf[side.index()] = crate::kinetics::FootReaction {
            force: f_tot * share,
            cop: Vec3::new(x_cop, 0.0, if side == Side::Left { zl } else { zr }),
            free_moment: Vec3::new(0.0, free, 0.0),
        };
    }
    // Bottom-up Newton-Euler per leg with the exact kinematics: the load the proximal segment
    // applies to the distal one at its origin (joint centre).
    let mut kinetics = [[crate::kinetics::JointLoad::default(); 3]; 2];
    for side in Side::BOTH {
        let base = 1 + 3 * side.index();
        let gr = &grf[side.index()];
        // Distal load on the current segment, at point `at`.
        let (mut fd, mut md, mut at) = (gr.force, gr.free_moment, gr.cop);
        for (k, joint) in [(2usize, JointKind::Ankle), (1, JointKind::Knee), (0, JointKind::Hip)] {
            let b = &bodies[base + k];
            let origin = poses[Segment::new(joint.distal(), side).index()].origin;
            // Σ F = m a: F_p + F_d + m g = m a.
            let fp = (b.a - g) * b.m - fd;
            // Σ M about the COM: (r_p - c) × F_p + M_p + (r_d - c) × F_d + M_d = dH.
            let mp = b.dh - (origin - b.c).cross(&fp) - (at - b.c).cross(&fd) - md;
            kinetics[side.index()][joint.index()] = crate::kinetics::JointLoad { force: fp, moment: mp };
            fd = -fp;
            md = -mp;
            at = origin;
        }
    }
    Ok(Instant { poses, grf, kinetics, ub_acc: d.point_acc(0, &sk.upper_body.com) })
}

/// The files [`generate`] makes, in its order (`kneeload demo` may replace a folder holding only
/// these).
pub const FILES: [&str; 8] =
    ["README.md", "emg.txt", "forceplates.txt", "kinetics.txt", "kneeload-plates.json", "kneeload.json", "motion.txt", "static.txt"];

/// The generated trial in memory: file name -> text.
pub fn generate() -> Result<BTreeMap<String, String>> {
    generate_with(true)
}

/// The joint-kinetics trial only (`kneeload.json`, `static.txt`, `motion.txt`, `kinetics.txt`,
/// `emg.txt`, `README.md`), byte for byte the same files as [`generate`]'s, about ten times faster: the
/// exact state is computed at the 100 Hz motion frames instead of every 1000 Hz plate sample
/// (the web page's "Load demo child").
pub fn generate_kinetics_trial() -> Result<BTreeMap<String, String>> {
    generate_with(false)
}

fn generate_with(plates_too: bool) -> Result<BTreeMap<String, String>> {
    let sk = skeleton()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SEED);
    let marker_noise = Normal::new(0.0, 0.0007).expect("valid");
    // Lab frame of the exports: Z up, Y forward, so X points to the subject's right.
    let to_lab = crate::input::lab_rotation(crate::input::description::LabAxis::PosZ, crate::input::description::LabAxis::PosY).transpose();
    let lab = |p: &Vec3| to_lab * p;
    let mut files = BTreeMap::new();

    // Static trial: 2 s of quiet standing.
    let n_static = 200;
    let standing = pose_at(&sk, 0.0)?;
    let mut stat: Vec<(String, String, Vec<Vec3>)> = Vec::new();
    let mut add_static = |name: String, kind: &str, p: Vec3, rng: &mut rand_chacha::ChaCha8Rng| {
        let samples = (0..n_static)
            .map(|_| lab(&(p + Vec3::new(marker_noise.sample(rng), marker_noise.sample(rng), marker_noise.sample(rng)))))
            .collect();
        stat.push((name, kind.to_string(), samples));
    };
    for l in Landmark::study29() {
        let seg = l.segment();
        let local = match l.side {
            Some(side) if seg.kind != SegmentKind::Pelvis => sk.limb(l.kind, side),
            _ => sk.pelvis[&l],
        };
        add_static(l.name(), "LANDMARK", standing[seg.index()].point_to_parent(&local), &mut rng);
    }
    for (seg, name, local) in &sk.clusters {
        add_static(name.clone(), "TARGET", standing[seg.index()].point_to_parent(local), &mut rng);
    }
    files.insert("static.txt".into(), v3d_text("static.c3d", n_static, stat));

    // Motion, kinetics and plates.
    let n = (duration_s() * MOTION_HZ).round() as usize + 1;
    let mut motion: Vec<(String, String, Vec<Vec3>)> =
        sk.clusters.iter().map(|(_, name, _)| (name.clone(), "TARGET".to_string(), Vec::with_capacity(n))).collect();
    let mut kin: Vec<(String, String, Vec<Vec3>)> = Vec::new();
    for side in Side::BOTH {
        for j in JointKind::ALL {
            for q in ["FORCE", "MOMENT"] {
                kin.push((
                    format!("{}{}_{q}", side.letter(), j.name().to_ascii_uppercase()),
                    "LINK_MODEL_BASED".into(),
                    Vec::with_capacity(n),
                ));
            }
        }
    }
    // The exact state at every plate sample; every 10th is a motion frame.
    let np = (duration_s() * PLATE_HZ).round() as usize + 1;
    let step = (PLATE_HZ / MOTION_HZ).round() as usize;
    let sample = |i: usize| instant(&sk, i as f64 / PLATE_HZ);
    let states: Vec<Instant> =
        if plates_too { (0..np).map(sample).collect::<Result<_>>()? } else { (0..n).map(|f| sample(f * step)).collect::<Result<_>>()? };
    for f in 0..n {
        let st = &states[if plates_too { f * step } else { f }];
        for ((seg, _, local), out) in sk.clusters.iter().zip(motion.iter_mut()) {
            let p = st.poses[seg.index()].point_to_parent(local);
            out.2.push(lab(&(p + Vec3::new(marker_noise.sample(&mut rng), marker_noise.sample(&mut rng), marker_noise.sample(&mut rng)))));
        }
        let mut k = 0;
        for side in Side::BOTH {
            for j in JointKind::ALL {
                let load = st.kinetics[side.index()][j.index()];
                kin[k].2.push(lab(&load.force));
                kin[k + 1].2.push(lab(&load.moment));
                k += 2;
            }
        }
    }
    // A short occlusion of one thigh-cluster marker (the other three keep the thigh tracked).
    if let Some(m) = motion.iter_mut().find(|m| m.0 == "RTH2") {
        for p in &mut m.2[640..662] {
            *p = Vec3::repeat(f64::NAN);
        }
    }
    files.insert("motion.txt".into(), v3d_text("squat.c3d", n, motion));
    files.insert("kinetics.txt".into(), v3d_text("squat.c3d", n, kin));
    // The synthetic EMG follows the generator's own joint moments, not the model (see
    // [`synthetic_emg`]).
    let frame_states: Vec<&Instant> = (0..n).map(|f| &states[if plates_too { f * step } else { f }]).collect();
    files.insert("emg.txt".into(), synthetic_emg(&frame_states, np)?);
    files.insert("kneeload.json".into(), description(false, true));
    files.insert("README.md".into(), readme());
    if !plates_too {
        return Ok(files);
    }

    let force_noise = Normal::new(0.0, 1.5).expect("valid");
    let cop_noise = Normal::new(0.0, 0.001).expect("valid");
    let tz_noise = Normal::new(0.0, 0.05).expect("valid");
    let mut plates: Vec<(String, String, Vec<Vec3>)> = Vec::new();
    for i in 1..=2 {
        for kind in ["FORCE", "COFP", "FREEMOMENT"] {
            plates.push((format!("FP{i}"), kind.into(), Vec::with_capacity(np)));
        }
    }
    for st in &states {
        for side in Side::BOTH {
            let r = &st.grf[side.index()];
            let base = 3 * side.index(); // plate 1 under the left foot, plate 2 under the right
            let nz = |d: &Normal<f64>, rng: &mut rand_chacha::ChaCha8Rng| Vec3::new(d.sample(rng), d.sample(rng), d.sample(rng));
            plates[base].2.push(lab(&(r.force + nz(&force_noise, &mut rng))));
            let mut c = r.cop + nz(&cop_noise, &mut rng);
            c.y = 0.0;
            plates[base + 1].2.push(lab(&c));
            plates[base + 2].2.push(lab(&(r.free_moment + Vec3::new(0.0, tz_noise.sample(&mut rng), 0.0))));
        }
    }
    files.insert("forceplates.txt".into(), v3d_text("squat.c3d", np, plates));
    files.insert("kneeload-plates.json".into(), description(true, true));
    Ok(files)
}

/// A Visual3D ASCII export of 3-component signals.
fn v3d_text(source: &str, frames: usize, signals: Vec<(String, String, Vec<Vec3>)>) -> String {
    let mut col = 2;
    let signals = signals
        .into_iter()
        .map(|(name, kind, v)| {
            let s = Signal {
                name,
                kind: Some(kind),
                folder: Some("ORIGINAL".into()),
                components: vec!["X".into(), "Y".into(), "Z".into()],
                columns: vec![col, col + 1, col + 2],
                data: (0..3).map(|a| v.iter().map(|p| p[a]).collect()).collect(),
                source: Some(source.to_string()),
            };
            col += 3;
            s
        })
        .collect();
    let file = SignalFile::v3d(source, frames, signals);
    crate::io::v3d::write_with(&file, &crate::io::WriteOptions { decimals: Some(6) })
}

/// The six right-leg muscles with sEMG in the study, their channel names and the amplitude (mV)
/// of their envelope at full activation.
const EMG_MUSCLES: [(&str, &str, f64); 6] = [
    ("vastus medialis", "EMG_RVM", 0.9),
    ("vastus lateralis", "EMG_RVL", 1.1),
    ("rectus femoris", "EMG_RRF", 0.7),
    ("gastrocnemius medial", "EMG_RGM", 0.8),
    ("gastrocnemius lateral", "EMG_RGL", 0.6),
    ("biceps femoris long head", "EMG_RBF", 0.5),
];

/// Synthetic raw sEMG at the plate rate for the study's six right-leg muscles, from the
/// generator's own activation model, independent of KneeLoad's: each muscle group is driven by
/// the generator's exact net moment at the joint it works at (its muscles' direction: the
/// direction the moment has at the deepest flexion, extension at the knee and hip and plantar
/// flexion at the ankle in this squat), normalised to the trial's largest, with a small resting
/// tone: activation `a = tone + gain · drive`, the vasti 0.55-0.60 and the rectus femoris 0.30
/// of the knee's drive, the gastrocnemii 0.30-0.35 of the ankle's, the biceps femoris 0.20 of
/// the hip's plus 0.10 of the knee flexion (the co-activation hamstrings show in squats). Then
/// as in surface recordings: advanced by a 40 ms electromechanical delay, raised to the power
/// 0.8 (a curvilinear EMG-force relation), times the muscle's amplitude, modulating
/// band-limited (20-450 Hz) Gaussian noise, plus a 10 µV noise floor. No muscle force of the
/// model is used, so the agreement analysis compares the optimisation's sharing among muscles
/// with an activation pattern made without it.
fn synthetic_emg(states: &[&Instant], samples: usize) -> Result<String> {
    let right = Side::Right.index();
    let seg = |k: SegmentKind| Segment::new(k, Side::Right).index();
    let (thigh, shank, foot) = (seg(SegmentKind::Thigh), seg(SegmentKind::Shank), seg(SegmentKind::Foot));
    // Net moments about each joint's flexion axis (the segments' Z, to the right).
    let about = |joint: JointKind, axis_of: usize| -> Vec<f64> {
        states.iter().map(|st| st.kinetics[right][joint.index()].moment.dot(&st.poses[axis_of].rot.column(2).into_owned())).collect()
    };
    let flexion: Vec<f64> =
        states.iter().map(|st| st.poses[thigh].rot.column(1).dot(&st.poses[shank].rot.column(1)).clamp(-1.0, 1.0).acos()).collect();
    let max_flexion = flexion.iter().cloned().fold(0.0, f64::max);
    let bottom = flexion.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |(i, _)| i);
    let drive = |m: Vec<f64>| -> Vec<f64> {
        let sign = m[bottom].signum();
        let peak = m.iter().map(|v| (v * sign).max(0.0)).fold(0.0, f64::max);
        m.iter().map(|v| if peak > 0.0 { (v * sign).max(0.0) / peak } else { 0.0 }).collect()
    };
    let (knee, hip, ankle) =
        (drive(about(JointKind::Knee, shank)), drive(about(JointKind::Hip, thigh)), drive(about(JointKind::Ankle, foot)));
    const TONE: f64 = 0.02;
    let activation = |muscle: &str, f: usize| -> f64 {
        TONE + match muscle {
            "vastus medialis" => 0.55 * knee[f],
            "vastus lateralis" => 0.60 * knee[f],
            "rectus femoris" => 0.30 * knee[f],
            "gastrocnemius medial" => 0.35 * ankle[f],
            "gastrocnemius lateral" => 0.30 * ankle[f],
            _ => 0.20 * hip[f] + 0.10 * flexion[f] / max_flexion,
        }
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SEED + 1);
    let white = Normal::new(0.0, 1.0).expect("valid");
    let band = crate::dynamics::filter::ZeroLagFilter::new(crate::settings::ButterworthSettings::band_pass(2, 20.0, 450.0), PLATE_HZ)?;
    let at = |series: &[f64], t: f64| -> f64 {
        let x = (t * MOTION_HZ).clamp(0.0, (series.len() - 1) as f64);
        let (i, f) = (x.floor() as usize, x.fract());
        if i + 1 < series.len() { series[i] * (1.0 - f) + series[i + 1] * f } else { series[i] }
    };
    let mut signals = Vec::new();
    for (k, (muscle, channel, amplitude)) in EMG_MUSCLES.iter().enumerate() {
        let activation: Vec<f64> = (0..states.len()).map(|f| activation(muscle, f)).collect();
        let carrier = band.filter(&(0..samples).map(|_| white.sample(&mut rng)).collect::<Vec<_>>()).values;
        let rms = (carrier.iter().map(|v| v * v).sum::<f64>() / samples as f64).sqrt();
        let values: Vec<f64> = (0..samples)
            .map(|j| {
                let t = j as f64 / PLATE_HZ;
                let env = amplitude * at(&activation, t + 0.040).max(0.0).powf(0.8);
                env * carrier[j] / rms + 0.010 * white.sample(&mut rng)
            })
            .collect();
        signals.push(Signal {
            name: channel.to_string(),
            kind: Some("ANALOG".into()),
            folder: Some("ORIGINAL".into()),
            components: vec!["X".into()],
            columns: vec![2 + k],
            data: vec![values],
            source: Some("squat.c3d".into()),
        });
    }
    let file = SignalFile::v3d("squat.c3d", samples, signals);
    Ok(crate::io::v3d::write_with(&file, &crate::io::WriteOptions { decimals: Some(5) }))
}

fn description(plates: bool, emg: bool) -> String {
    let mut d = serde_json::json!({
        "kneeload": 1,
        "subject": { "id": "demo-child", "mass_kg": MASS_KG, "height_m": HEIGHT_M, "age_years": AGE_YEARS, "sex": "male" },
        "lab": { "up": "+Z", "forward": "+Y" },
        "static": { "file": "static.txt", "format": "v3d", "length_unit": "m" },
        "motion": { "file": "motion.txt", "format": "v3d", "length_unit": "m", "rate_hz": MOTION_HZ },
        "landmarks": { "preset": "study" },
        "tracking": {
            "pelvis": ["SACR1", "SACR2", "SACR3"],
            "left_thigh": ["LTH1", "LTH2", "LTH3", "LTH4"],
            "left_shank": ["LSH1", "LSH2", "LSH3", "LSH4"],
            "left_foot": ["LFT1", "LFT2", "LFT3"],
            "right_thigh": ["RTH1", "RTH2", "RTH3", "RTH4"],
            "right_shank": ["RSH1", "RSH2", "RSH3", "RSH4"],
            "right_foot": ["RFT1", "RFT2", "RFT3"]
        }
    });
    if emg {
        let channels: serde_json::Map<String, serde_json::Value> =
            EMG_MUSCLES.iter().map(|(m, c, _)| (format!("right {m}"), serde_json::json!(c))).collect();
        d["emg"] = serde_json::json!({ "file": "emg.txt", "format": "v3d", "rate_hz": PLATE_HZ, "channels": channels });
    }
    if plates {
        d["force_plates"] = serde_json::json!({
            "file": "forceplates.txt", "format": "v3d", "rate_hz": PLATE_HZ, "length_unit": "m", "force_on": "subject",
            "plates": [
                { "force": "FORCE:FP1", "cop": "COFP:FP1", "free_moment": "FREEMOMENT:FP1" },
                { "force": "FORCE:FP2", "cop": "COFP:FP2", "free_moment": "FREEMOMENT:FP2" }
            ]
        });
    } else {
        d["kinetics"] = serde_json::json!({ "file": "kinetics.txt", "format": "v3d", "rate_hz": MOTION_HZ, "signals": "v3d" });
    }
    let mut s = serde_json::to_string_pretty(&d).expect("json");
    s.push('\n');
    s
}

fn readme() -> String {
    format!(
        "# The demo child (synthetic)\n\n\
Generated by `kneeload demo --out fixtures/demo-child` (crate/src/demo.rs documents every step); do not edit by hand.\n\n\
A 9-year-old boy, {HEIGHT_M} m, {MASS_KG} kg: 5 body-weight half squats (about 85 deg knee flexion, 1 s hold), feet on two\n\
force plates (FP1 left, FP2 right), hands behind the neck. Lab frame: Z up, Y forward (X to the right), metres.\n\n\
- static.txt: 2 s standing, the study's 29 landmarks (LANDMARK) and the cluster markers (TARGET), 100 Hz.\n\
- motion.txt: cluster markers on the sacrum, thighs, shanks and feet, 100 Hz, {:.1} s; marker RTH2 occluded for 22 frames.\n\
- kinetics.txt: the generator's exact net joint forces and moments (internal, proximal on distal, lab frame, about the joint centres).\n\
- forceplates.txt: ground reactions on the subject, centres of pressure and free moments, 1000 Hz.\n\
- emg.txt: raw sEMG of the right vastus medialis, vastus lateralis, rectus femoris, medial and lateral gastrocnemius and biceps\n\
  femoris (mV, 1000 Hz), synthesised from the generator's own activation model: each muscle driven by the exact net\n\
  moment at its joint (delay, EMG-force curvature, noise), no muscle force of KneeLoad's used.\n\
- kneeload.json uses the joint kinetics; kneeload-plates.json the force plates (inverse dynamics).\n\n\
Noise: markers 0.7 mm, forces 1.5 N, centres of pressure 1 mm, free moments 0.05 N·m (Gaussian, seed {SEED}).\n",
        duration_s()
    )
}

/// The generator's exact ground reactions and joint kinetics at time `t` (canonical lab frame),
/// and the whole-body check: the residual of the upper body's Newton equation when loaded by
/// both hips (N), which is zero for a consistent trial. For tests.
pub fn exact_state(t: f64) -> Result<([crate::kinetics::FootReaction; 2], [[crate::kinetics::JointLoad; 3]; 2], f64)> {
    let sk = skeleton()?;
    let st = instant(&sk, t)?;
    let a = st.ub_acc;
    let g = Vec3::new(0.0, -G, 0.0);
    // Hips: the thighs apply minus the hip loads to the pelvis.
    let f_hips = -(st.kinetics[0][0].force + st.kinetics[1][0].force);
    let residual = (f_hips + g * sk.upper_body.mass_kg - a * sk.upper_body.mass_kg).norm();
    Ok((st.grf, st.kinetics, residual))
}
