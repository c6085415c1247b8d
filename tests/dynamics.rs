#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Inverse-dynamics stage: filters against scipy, inertia tables, Newton–Euler physics
//! (statics, analytic free flight with convergence order, sign convention) and force plates.

mod common;

use kneeload::anatomy::SegmentKind;
use kneeload::dynamics::filter::{Run, ZeroLagFilter, filtfilt};
use kneeload::dynamics::inertia::{JENSEN_MASS_PERCENT, SegmentFractions, SegmentInertia, scale_fractions, segment_inertia};
use kneeload::dynamics::newton_euler::{
    ANKLE, Ground, HIP, KNEE, LegInertia, LegPose, NewtonEulerSettings, inverse_dynamics, rotation_log,
};
use kneeload::dynamics::plates::{PlateRecord, process_plates};
use kneeload::geom::{Mat3, Pose, Vec3};
use kneeload::kinetics::FootReaction;
use kneeload::settings::SegmentTable;
use kneeload::settings::{ButterworthSettings, CutoffConvention};
use kneeload::settings::{DoublePlate, PlateSettings};
use nalgebra::{Rotation3, Unit};
use std::f64::consts::PI;

const G: f64 = 9.81;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ---------------------------------------------------------------------------------------------
// Filter. Reference numbers: scipy 1.17.1, `scipy.signal.sosfiltfilt(butter(N, Wn, btype,
// output="sos", fs=fs), x)` with the default padding, computed once and committed.
// ---------------------------------------------------------------------------------------------

fn signal_lp(n: usize, fs: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * 3.0 * t).sin() + 0.5 * (2.0 * PI * 40.0 * t).sin() + 0.2 * (2.0 * PI * 0.7 * t).cos() + 0.01 * i as f64
        })
        .collect()
}

fn check_against(y: &[f64], reference: &[(usize, f64)], tol: f64) {
    for &(i, r) in reference {
        assert!(close(y[i], r, tol), "sample {i}: {} vs scipy {r}", y[i]);
    }
}

#[test]
fn low_pass_matches_scipy() {
    let f = ZeroLagFilter::new(ButterworthSettings::low_pass(2, 6.0), 100.0).unwrap();
    let sos = f.sections();
    let scipy_sos = [0.02785976611713602, 0.05571953223427204, 0.02785976611713602, 1.0, -1.475480443592646, 0.5869195080611902];
    assert_eq!(sos.len(), 1);
    for k in 0..6 {
        assert!(close(sos[0][k], scipy_sos[k], 1e-14), "coefficient {k}");
    }
    assert_eq!(f.min_len(), 10);
    let y = f.filter(&signal_lp(200, 100.0));
    assert!(y.unfiltered_runs.is_empty());
    check_against(
        &y.values,
        &[
            (0, 0.2003355237279806),
            (1, 0.38346602673694113),
            (2, 0.56167902269416),
            (9, 1.2092464009533075),
            (50, 0.3824636993281319),
            (100, 0.9382075219703722),
            (150, 1.6901773242444067),
            (190, 0.9324617151259512),
            (198, 1.2625240998672136),
            (199, 1.3418496385459433),
        ],
        1e-11,
    );
}

#[test]
fn emg_band_pass_matches_scipy() {
    let fs = 1000.0;
    let x: Vec<f64> = (0..500)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * 100.0 * t).sin() + (2.0 * PI * 5.0 * t).sin() + 0.3 * (2.0 * PI * 480.0 * t).sin()
        })
        .collect();
    let y = filtfilt(ButterworthSettings::emg_band_pass(), fs, &x).unwrap();
    check_against(
        &y.values,
        &[
            (0, -0.018421468206660352),
            (1, 0.5715098764680128),
            (2, 0.9203253216731719),
            (3, 0.930878158034917),
            (101, 0.5804943889572616),
            (253, 0.9406179388238003),
            (402, 0.9362063966048273),
            (497, -0.5978771228060775),
            (498, -0.4436066937396738),
            (499, -0.04707970930168212),
        ],
        1e-10,
    );
}

#[test]
fn odd_order_high_pass_matches_scipy() {
    let fs = 1000.0;
    let x: Vec<f64> = (0..300)
        .map(|i| {
            let t = i as f64 / fs;
            (2.0 * PI * 2.0 * t).cos() + 0.5 * (2.0 * PI * 60.0 * t).sin()
        })
        .collect();
    let f = ZeroLagFilter::new(ButterworthSettings::high_pass(3, 20.0), fs).unwrap();
    // A first-order section (b2 = a2 = 0) shortens scipy's padding to 3 × 4.
    assert_eq!(f.min_len(), 13);
    let y = f.filter(&x);
    check_against(
        &y.values,
        &[
            (0, -0.025969029055954163),
            (1, 0.16895166829266933),
            (2, 0.336735058225147),
            (150, 5.90128901933884e-06),
            (297, -0.41340403314121665),
            (298, -0.2800026837209159),
            (299, -0.09449164078153849),
        ],
        1e-10,
    );
}

#[test]
fn corrected_low_pass_matches_scipy_with_the_corrected_cutoff() {
    // scipy run with butter(2, 7.430884958470513 Hz): the double-pass corrected 6 Hz.
    let s = ButterworthSettings::low_pass(2, 6.0).with_cutoff(CutoffConvention::DoublePassCorrected);
    let y = filtfilt(s, 100.0, &signal_lp(200, 100.0)).unwrap();
    check_against(
        &y.values,
        &[
            (0, 0.1946503455217409),
            (1, 0.3875809775308935),
            (100, 0.9382011251553405),
            (198, 1.2771730200304239),
            (199, 1.3518912848389226),
        ],
        1e-10,
    );
}

/// Amplitude of the forward-backward filtered sinusoid at `f` Hz, measured mid-series.
fn gain_at(s: ButterworthSettings, fs: f64, f: f64) -> f64 {
    let n = 4000;
    let x: Vec<f64> = (0..n).map(|i| (2.0 * PI * f * i as f64 / fs).sin()).collect();
    let y = filtfilt(s, fs, &x).unwrap().values;
    y[1000..3000].iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn cutoff_conventions_put_the_documented_attenuation_at_the_cutoff() {
    let fs = 100.0;
    let per_pass = gain_at(ButterworthSettings::low_pass(2, 6.0), fs, 6.0);
    assert!(close(per_pass, 0.5, 2e-3), "per-pass cutoff: zero-lag gain {per_pass}, expected -6 dB");
    let corrected = gain_at(ButterworthSettings::low_pass(2, 6.0).with_cutoff(CutoffConvention::DoublePassCorrected), fs, 6.0);
    assert!(close(corrected, 0.5f64.sqrt(), 2e-3), "corrected cutoff: zero-lag gain {corrected}, expected -3 dB");
    let hp = gain_at(ButterworthSettings::high_pass(2, 20.0).with_cutoff(CutoffConvention::DoublePassCorrected), 1000.0, 20.0);
    assert!(close(hp, 0.5f64.sqrt(), 2e-3), "corrected high-pass gain {hp}");
}

#[test]
fn shortest_run_matches_scipy_and_shorter_is_reported() {
    let x = [0.3, 1.2, -0.4, 2.2, 0.9, 1.7, -1.1, 0.5, 0.8, 1.9];
    let scipy = [
        0.25796149326680823,
        0.3906109646763002,
        0.5229937653141274,
        0.6526339791732536,
        0.7824169205672998,
        0.9253534589240462,
        1.103547702607779,
        1.3351526797968876,
        1.6195638470298628,
        1.9345086032565475,
    ];
    let f = ZeroLagFilter::new(ButterworthSettings::low_pass(2, 6.0), 100.0).unwrap();
    let y = f.filter(&x);
    assert!(y.unfiltered_runs.is_empty());
    for (v, r) in y.values.iter().zip(scipy) {
        assert!(close(*v, r, 1e-12));
    }
    // scipy refuses 9 samples ("must be greater than padlen, which is 9"): returned as is.
    let y = f.filter(&x[..9]);
    assert_eq!(y.values, x[..9].to_vec());
    assert_eq!(y.unfiltered_runs, vec![Run { start: 0, len: 9 }]);
}

#[test]
fn gaps_split_the_series_into_runs_filtered_separately() {
    let f = ZeroLagFilter::new(ButterworthSettings::low_pass(2, 6.0), 100.0).unwrap();
    let a = signal_lp(50, 100.0);
    let b = [1.0, 2.0, 3.0, 4.0, 5.0];
    let c: Vec<f64> = signal_lp(60, 100.0).iter().map(|v| 2.0 - v).collect();
    let mut x = a.clone();
    x.push(f64::NAN);
    x.extend_from_slice(&b);
    x.extend_from_slice(&[f64::NAN, f64::INFINITY]);
    x.extend_from_slice(&c);
    let y = f.filter(&x);
    let (ya, yc) = (f.filter(&a).values, f.filter(&c).values);
    assert_eq!(&y.values[..50], &ya[..]);
    assert!(y.values[50].is_nan());
    assert_eq!(&y.values[51..56], &b[..]);
    assert!(y.values[56].is_nan() && y.values[57] == f64::INFINITY);
    assert_eq!(&y.values[58..], &yc[..]);
    assert_eq!(y.unfiltered_runs, vec![Run { start: 51, len: 5 }]);
}

#[test]
fn invalid_filters_are_errors_not_panics() {
    assert!(ZeroLagFilter::new(ButterworthSettings::low_pass(2, 50.0), 100.0).is_err());
    assert!(ZeroLagFilter::new(ButterworthSettings::low_pass(0, 6.0), 100.0).is_err());
    assert!(ZeroLagFilter::new(ButterworthSettings::low_pass(2, 6.0), 0.0).is_err());
    assert!(ZeroLagFilter::new(ButterworthSettings::band_pass(2, 450.0, 40.0), 1000.0).is_err());
    assert!(ZeroLagFilter::new(ButterworthSettings::emg_band_pass().with_cutoff(CutoffConvention::DoublePassCorrected), 1000.0).is_err());
}

// ---------------------------------------------------------------------------------------------
// Inertia tables.
// ---------------------------------------------------------------------------------------------

#[test]
fn winter_fractions_are_table_4_1_and_agree_with_its_proximal_radii() {
    // Winter 2009 Table 4.1: mass, COM from proximal, rho about COM, rho about proximal end.
    let table = [
        (SegmentKind::Thigh, 0.100, 0.433, 0.323, 0.540),
        (SegmentKind::Shank, 0.0465, 0.433, 0.302, 0.528),
        (SegmentKind::Foot, 0.0145, 0.50, 0.475, 0.690),
    ];
    for (kind, m, c, k, k_prox) in table {
        let (f, note) = SegmentTable::Winter2009.fractions(kind, None).unwrap();
        assert!(note.is_none());
        assert_eq!((f.mass, f.com, f.k_ml, f.k_third), (m, c, k, k));
        // Parallel-axis theorem against the table's own proximal column (3-digit rounding).
        assert!(close((f.k_ml.powi(2) + f.com.powi(2)).sqrt(), k_prox, 2e-3), "{kind}");
    }
    assert_eq!(SegmentTable::Winter2009.fractions(SegmentKind::Thigh, None).unwrap().0.k_long, 0.149);
}

#[test]
fn de_leva_fractions_are_table_4() {
    let male = [
        (SegmentKind::Thigh, [0.1416, 0.4095, 0.329, 0.329, 0.149]),
        (SegmentKind::Shank, [0.0433, 0.4459, 0.255, 0.249, 0.103]),
        (SegmentKind::Foot, [0.0137, 0.4415, 0.257, 0.245, 0.124]),
    ];
    let female = [
        (SegmentKind::Thigh, [0.1478, 0.3612, 0.369, 0.364, 0.162]),
        (SegmentKind::Shank, [0.0481, 0.4416, 0.271, 0.267, 0.093]),
        (SegmentKind::Foot, [0.0129, 0.4014, 0.299, 0.279, 0.139]),
    ];
    for (table, rows) in [(SegmentTable::DeLeva1996Male, male), (SegmentTable::DeLeva1996Female, female)] {
        for (kind, [m, c, sag, trans, long]) in rows {
            let f = table.fractions(kind, Some(9.0)).unwrap().0;
            for (got, want) in [(f.mass, m), (f.com, c), (f.k_third, sag), (f.k_ml, trans), (f.k_long, long)] {
                assert!(close(got, want, 1e-12), "{table:?} {kind}: {got} vs {want}");
            }
        }
    }
}

#[test]
fn jensen_mass_fractions_follow_the_tabulated_ages() {
    let kinds = [SegmentKind::Thigh, SegmentKind::Shank, SegmentKind::Foot];
    let at = |k: SegmentKind, a: f64| SegmentTable::Jensen1989.fractions(k, Some(a)).unwrap();
    for (age, pct) in JENSEN_MASS_PERCENT {
        for (i, k) in kinds.into_iter().enumerate() {
            let (f, note) = at(k, age);
            assert!(close(f.mass, pct[i] / 100.0, 1e-12) && note.is_none(), "{k} at {age}");
        }
    }
    assert_eq!(JENSEN_MASS_PERCENT.map(|r| r.1[0]), [8.5, 11.0, 11.4]);
    assert_eq!(JENSEN_MASS_PERCENT.map(|r| r.1[1]), [4.6, 5.3, 4.8]);
    assert_eq!(JENSEN_MASS_PERCENT.map(|r| r.1[2]), [1.9, 2.1, 1.7]);
    // Linear between tabulated ages: 9 yr is half-way from 6 to 12.
    assert!(close(at(SegmentKind::Thigh, 9.0).0.mass, 0.0975, 1e-12));
    // The thigh fraction grows with age in the source (6 -> 12 -> 18 yr), so it must here.
    let mut last = 0.0;
    for a in (40..=200).map(|a| a as f64 / 10.0) {
        let m = at(SegmentKind::Thigh, a).0.mass;
        assert!(m >= last, "thigh fraction falls at {a} yr");
        last = m;
    }
    // Outside 6-18 yr: held at the end values, with a note.
    let (f, note) = at(SegmentKind::Foot, 4.0);
    assert!(close(f.mass, 0.019, 1e-12) && note.unwrap().contains("outside"));
    // Jensen's COM and gyration are Dempster/Winter's (documented).
    let (f, _) = at(SegmentKind::Shank, 10.0);
    let w = SegmentTable::Winter2009.fractions(SegmentKind::Shank, None).unwrap().0;
    assert_eq!((f.com, f.k_ml, f.k_third, f.k_long), (w.com, w.k_ml, w.k_third, w.k_long));
    // No age: Winter's adult fraction, said so.
    let (f, note) = SegmentTable::Jensen1989.fractions(SegmentKind::Thigh, None).unwrap();
    assert_eq!(f.mass, 0.100);
    assert!(note.unwrap().contains("no age"));
    assert!(SegmentTable::Jensen1989.fractions(SegmentKind::Thigh, Some(-3.0)).is_err());
    assert!(SegmentTable::Jensen1989.fractions(SegmentKind::Pelvis, Some(9.0)).is_err());
    assert_eq!(SegmentTable::default(), SegmentTable::Jensen1989);
}

#[test]
fn scaled_inertia_has_the_table_mass_com_and_radii() {
    let l = 0.36;
    let (s, _) =
        segment_inertia(SegmentTable::Winter2009, SegmentKind::Thigh, 35.0, None, &Vec3::zeros(), &Vec3::new(0.0, -l, 0.0)).unwrap();
    assert!(close(s.mass_kg, 3.5, 1e-12));
    assert!((s.com - Vec3::new(0.0, -0.433 * l, 0.0)).norm() < 1e-12);
    let m = 3.5;
    let expect = Mat3::from_diagonal(&Vec3::new(m * (0.323 * l).powi(2), m * (0.149 * l).powi(2), m * (0.323 * l).powi(2)));
    assert!((s.inertia - expect).norm() < 1e-12);
    // Foot along segment X, de Leva (heel -> toe): long axis X, flexion axis Z.
    let f = SegmentFractions { mass: 0.0137, com: 0.4415, k_long: 0.124, k_ml: 0.245, k_third: 0.257 };
    let heel = Vec3::new(-0.05, -0.04, 0.0);
    let toe = Vec3::new(0.15, -0.04, 0.0);
    let s = scale_fractions(&f, 35.0, &heel, &toe).unwrap();
    let (m, l): (f64, f64) = (0.0137 * 35.0, 0.2);
    assert!((s.com - Vec3::new(-0.05 + 0.4415 * 0.2, -0.04, 0.0)).norm() < 1e-12);
    let expect = Mat3::from_diagonal(&Vec3::new(m * (0.124 * l).powi(2), m * (0.257 * l).powi(2), m * (0.245 * l).powi(2)));
    assert!((s.inertia - expect).norm() < 1e-14);
    assert!(scale_fractions(&f, 0.0, &heel, &toe).is_err());
    assert!(scale_fractions(&f, 35.0, &heel, &heel).is_err());
}

// ---------------------------------------------------------------------------------------------
// Newton–Euler.
// ---------------------------------------------------------------------------------------------

/// A 9-year-old's leg (Jensen table, 35 kg), thigh 0.36 m, shank 0.33 m, foot 0.15 m AJC-toe.
fn child_leg() -> LegInertia {
    let t = SegmentTable::Jensen1989;
    let seg = |k, d: Vec3| segment_inertia(t, k, 35.0, Some(9.0), &Vec3::zeros(), &d).unwrap().0;
    LegInertia {
        thigh: seg(SegmentKind::Thigh, Vec3::new(0.0, -0.36, 0.0)),
        shank: seg(SegmentKind::Shank, Vec3::new(0.0, -0.33, 0.0)),
        foot: seg(SegmentKind::Foot, Vec3::new(0.15, -0.04, 0.0)),
    }
}

fn rot(axis: Vec3, angle: f64) -> Mat3 {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

/// A standing leg: slightly flexed and tilted poses, joint centres stacked.
fn standing_pose() -> LegPose {
    let hjc = Vec3::new(0.02, 0.75, 0.08);
    let r_th = rot(Vec3::new(0.2, 0.1, 1.0), 0.15);
    let kjc = hjc + r_th * Vec3::new(0.0, -0.36, 0.0);
    let r_sh = rot(Vec3::new(-0.1, 0.3, 1.0), -0.1);
    let ajc = kjc + r_sh * Vec3::new(0.0, -0.33, 0.0);
    let r_ft = rot(Vec3::new(0.0, 1.0, 0.2), 0.2);
    LegPose {
        thigh: Some(Pose { rot: r_th, origin: hjc }),
        shank: Some(Pose { rot: r_sh, origin: kjc }),
        foot: Some(Pose { rot: r_ft, origin: ajc }),
    }
}

fn lab_com(p: &Option<Pose>, s: &SegmentInertia) -> Vec3 {
    p.unwrap().point_to_parent(&s.com)
}

#[test]
fn statics_joint_loads_balance_the_ground_reaction_and_the_weights() {
    let leg = child_leg();
    let pose = standing_pose();
    let grf = FootReaction { force: Vec3::new(12.0, 171.0, -6.0), cop: Vec3::new(0.09, 0.0, 0.1), free_moment: Vec3::new(0.0, 0.8, 0.0) };
    let n = 8;
    let poses = vec![[pose, pose]; n];
    let ground = vec![[Ground::Free, Ground::Contact(grf)]; n];
    let out = inverse_dynamics(100.0, &poses, &ground, &[leg, leg], &NewtonEulerSettings::default()).unwrap();
    let g = Vec3::new(0.0, -G, 0.0);
    // What lies below each joint: (segment pose, inertia) for foot, shank, thigh.
    let segs = [(pose.foot, leg.foot), (pose.shank, leg.shank), (pose.thigh, leg.thigh)];
    let joints = [(ANKLE, pose.foot), (KNEE, pose.shank), (HIP, pose.thigh)];
    for f in 0..n {
        for (j, (joint, frame)) in joints.iter().enumerate() {
            let r_j = frame.unwrap().origin;
            // Statics of everything distal to the joint: the proximal segment's load balances
            // the ground reaction and the weights below.
            let mut force = -grf.force;
            let mut moment = -((grf.cop - r_j).cross(&grf.force) + grf.free_moment);
            for (p, s) in &segs[..=j] {
                force -= s.mass_kg * g;
                moment -= (lab_com(p, s) - r_j).cross(&(s.mass_kg * g));
            }
            let load = out.frames[f][1][*joint].unwrap();
            assert!((load.force - force).norm() < 1e-10, "joint {joint} force");
            assert!((load.moment - moment).norm() < 1e-9, "joint {joint} moment {} vs {}", load.moment, moment);
            // The free leg hangs: its loads carry only the weights below.
            let free = out.frames[f][0][*joint].unwrap();
            let w: f64 = segs[..=j].iter().map(|(_, s)| s.mass_kg).sum();
            assert!((free.force - Vec3::new(0.0, w * G, 0.0)).norm() < 1e-10);
        }
    }
}

#[test]
fn standing_knee_force_compresses_the_shank() {
    // A child of 35 kg standing still on both feet, each carrying half the body weight under
    // the ankle. The thigh pushes DOWN on the shank: in the lab and in the shank frame the
    // force's Y is negative (method.md §2: compression negative), of magnitude half the body
    // weight less the shank and foot weight.
    let leg = child_leg();
    let pose = standing_pose();
    let ajc = pose.foot.unwrap().origin;
    let grf = FootReaction { force: Vec3::new(0.0, 35.0 * G / 2.0, 0.0), cop: Vec3::new(ajc.x, 0.0, ajc.z), free_moment: Vec3::zeros() };
    let poses = vec![[pose, pose]; 5];
    let ground = vec![[Ground::Contact(grf), Ground::Contact(grf)]; 5];
    let out = inverse_dynamics(100.0, &poses, &ground, &[leg, leg], &NewtonEulerSettings::default()).unwrap();
    let knee = out.frames[2][1][KNEE].unwrap();
    let expected_y = -(35.0 * G / 2.0 - (leg.shank.mass_kg + leg.foot.mass_kg) * G);
    assert!(expected_y < -140.0);
    assert!(close(knee.force.y, expected_y, 1e-9), "knee Fy {} vs {expected_y}", knee.force.y);
    assert!(knee.force.x.abs() < 1e-9 && knee.force.z.abs() < 1e-9);
    let local = pose.shank.unwrap().vector_to_local(&knee.force);
    let cos_tilt = pose.shank.unwrap().rot[(1, 1)];
    assert!(local.y < 0.0 && close(local.y, cos_tilt * expected_y, 1e-9), "shank-frame Fy {}", local.y);
    // The ankle likewise: the shank pushes down on the foot.
    let ankle = out.frames[2][1][ANKLE].unwrap();
    assert!(close(ankle.force.y, -(35.0 * G / 2.0 - leg.foot.mass_kg * G), 1e-9));
}

/// Analytic motion of one segment: R(t) = Rz(a(t)) Rx(b(t)) R0, origin o(t); returns the pose,
/// the lab angular velocity and acceleration, and the acceleration of the local point `p`.
struct Motion {
    a: [f64; 3], // amplitude, angular frequency, phase of a(t) = A sin(w t + phi)
    b: [f64; 3], // b(t) = B cos(w t + phi)
    o: [f64; 6], // origin amplitudes (x, y, z) and angular frequencies
    o0: Vec3,
    r0: Mat3,
}

impl Motion {
    fn at(&self, t: f64, p: &Vec3) -> (Pose, Vec3, Vec3, Vec3) {
        let [aa, wa, pa] = self.a;
        let [bb, wb, pb] = self.b;
        let (a, ad, add) = (aa * (wa * t + pa).sin(), aa * wa * (wa * t + pa).cos(), -aa * wa * wa * (wa * t + pa).sin());
        let (b, bd, bdd) = (bb * (wb * t + pb).cos(), -bb * wb * (wb * t + pb).sin(), -bb * wb * wb * (wb * t + pb).cos());
        let rz = rot(Vec3::z(), a);
        let rx = rot(Vec3::x(), b);
        let r = rz * rx * self.r0;
        let xz = rz * Vec3::x();
        let w = ad * Vec3::z() + bd * xz;
        let al = add * Vec3::z() + bdd * xz + bd * ad * Vec3::z().cross(&xz);
        let [ox, oy, oz, wx, wy, wz] = self.o;
        let origin = self.o0 + Vec3::new(ox * (wx * t).sin(), oy * (wy * t).cos(), oz * (wz * t).sin());
        let o_acc = -Vec3::new(ox * wx * wx * (wx * t).sin(), oy * wy * wy * (wy * t).cos(), oz * wz * wz * (wz * t).sin());
        let rho = r * p;
        let acc = o_acc + al.cross(&rho) + w.cross(&w.cross(&rho));
        (Pose { rot: r, origin }, w, al, acc)
    }
}

fn motions() -> [Motion; 3] {
    // thigh, shank, foot: smooth swing-like motions of ~1 Hz.
    [
        Motion {
            a: [0.6, 5.0, 0.3],
            b: [0.2, 3.0, 0.1],
            o: [0.05, 0.04, 0.02, 4.0, 6.0, 3.0],
            o0: Vec3::new(0.0, 0.8, 0.1),
            r0: Mat3::identity(),
        },
        Motion {
            a: [0.9, 6.0, -0.5],
            b: [0.3, 4.0, 0.7],
            o: [0.15, 0.05, 0.03, 5.0, 7.0, 2.0],
            o0: Vec3::new(0.1, 0.45, 0.1),
            r0: rot(Vec3::y(), 0.2),
        },
        Motion {
            a: [0.7, 7.0, 1.1],
            b: [0.25, 5.0, -0.3],
            o: [0.2, 0.06, 0.02, 6.0, 5.0, 4.0],
            o0: Vec3::new(0.2, 0.1, 0.12),
            r0: rot(Vec3::y(), -0.1),
        },
    ]
}

/// Max over all frames of the error of the knee and hip loads against the exact momentum-rate
/// sums, for the motions sampled at `fs` over 1 s with no ground contact.
fn free_flight_error(fs: f64) -> (f64, f64) {
    let leg = child_leg();
    let segs = [leg.thigh, leg.shank, leg.foot];
    let ms = motions();
    let n = fs as usize + 1;
    let g = Vec3::new(0.0, -G, 0.0);
    let mut poses = Vec::with_capacity(n);
    let mut exact = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / fs;
        let k: Vec<_> = (0..3).map(|s| ms[s].at(t, &segs[s].com)).collect();
        let pose = LegPose { thigh: Some(k[0].0), shank: Some(k[1].0), foot: Some(k[2].0) };
        poses.push([pose, pose]);
        // Exact joint loads: the rate of change of linear and angular momentum of everything
        // distal to the joint, less gravity (no ground contact).
        let mut loads = [(Vec3::zeros(), Vec3::zeros()); 3];
        for (j, load) in loads.iter_mut().enumerate() {
            let r_j = k[j].0.origin;
            for s in j..3 {
                let (fr, w, al, acc) = k[s];
                let i_lab = fr.rot * segs[s].inertia * fr.rot.transpose();
                let c = fr.point_to_parent(&segs[s].com);
                let f = segs[s].mass_kg * (acc - g);
                load.0 += f;
                load.1 += i_lab * al + w.cross(&(i_lab * w)) + (c - r_j).cross(&f);
            }
        }
        exact.push(loads);
    }
    let ground = vec![[Ground::Free; 2]; n];
    let out = inverse_dynamics(fs, &poses, &ground, &[leg, leg], &NewtonEulerSettings::default()).unwrap();
    let (mut ef, mut em) = (0.0f64, 0.0f64);
    for (frame, ex) in out.frames.iter().zip(&exact) {
        for j in [HIP, KNEE, ANKLE] {
            for leg in frame {
                let l = leg[j].expect("all poses present");
                ef = ef.max((l.force - ex[j].0).norm());
                em = em.max((l.moment - ex[j].1).norm());
            }
        }
    }
    (ef, em)
}

#[test]
fn free_flight_loads_converge_at_second_order() {
    let e: Vec<(f64, f64)> = [100.0, 200.0, 400.0].into_iter().map(free_flight_error).collect();
    for w in e.windows(2) {
        let (rf, rm) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
        assert!((3.3..4.7).contains(&rf), "force error ratio {rf} ({:?})", e);
        assert!((3.3..4.7).contains(&rm), "moment error ratio {rm} ({:?})", e);
    }
    // At 400 Hz the loads (tens of N, a few N·m) are within a few per mille.
    assert!(e[2].0 < 0.1 && e[2].1 < 0.02, "{:?}", e);
}

#[test]
fn missing_poses_and_unknown_ground_give_none() {
    let leg = child_leg();
    let pose = standing_pose();
    let mut poses = vec![[pose, pose]; 20];
    poses[10][1].shank = None;
    poses[15][1].foot = None;
    let mut ground = vec![[Ground::Free; 2]; 20];
    ground[3][0] = Ground::Unknown;
    let out = inverse_dynamics(100.0, &poses, &ground, &[leg, leg], &NewtonEulerSettings::default()).unwrap();
    for f in 0..20 {
        let r = out.frames[f][1];
        // Every derivative at t needs the poses t-1..t+1.
        let shank_gap = (9..=11).contains(&f);
        let foot_gap = (14..=16).contains(&f);
        assert_eq!(r[ANKLE].is_none(), foot_gap, "ankle {f}");
        assert_eq!(r[KNEE].is_none(), foot_gap || shank_gap, "knee {f}");
        assert_eq!(r[HIP].is_none(), foot_gap || shank_gap, "hip {f}");
        let l = out.frames[f][0];
        assert_eq!(l.iter().all(|x| x.is_none()), f == 3, "left {f}");
        assert_eq!(l.iter().all(|x| x.is_some()), f != 3, "left {f}");
    }
    assert!(inverse_dynamics(100.0, &poses[..3], &ground[..3], &[leg, leg], &NewtonEulerSettings::default()).is_err());
    assert!(inverse_dynamics(100.0, &poses, &ground[..5], &[leg, leg], &NewtonEulerSettings::default()).is_err());
}

#[test]
fn rotation_log_recovers_axis_angles() {
    let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
    for angle in [1e-9, 1e-4, 0.1, 1.5, 2.9, 3.0, 3.1, 3.135, PI - 1e-6] {
        for axis in [axis, -axis, Vec3::x(), -Vec3::z(), Vec3::new(-0.9, 0.1, 0.2).normalize()] {
            let v = rotation_log(&rot(axis, angle));
            // Near a half turn the angle is limited by the skew part's precision (~1e-16 / sin θ).
            assert!((v - axis * angle).norm() < 1e-9 * angle.max(1.0), "{angle} about {axis}: {v}");
        }
    }
    assert_eq!(rotation_log(&Mat3::identity()), Vec3::zeros());
}

/// Not a rotation (a corrupt marker makes the fitted "rotation" garbage): an answer, at once,
/// never a hang (nalgebra's iterative `Rotation3::from_matrix` never converged on these).
#[test]
fn rotation_log_of_a_non_rotation_is_bounded() {
    for m in [
        Mat3::from_element(1e29),
        -Mat3::identity(),
        Mat3::from_diagonal(&Vec3::new(-1.0, -1.0, -5.0)),
        Mat3::from_element(f64::NAN),
        Mat3::zeros(),
    ] {
        let v = common::with_time_limit(10, move || rotation_log(&m));
        assert_eq!(v.len(), 3);
    }
}

// ---------------------------------------------------------------------------------------------
// Force plates.
// ---------------------------------------------------------------------------------------------

fn plate(name: &str, n: usize, f: impl Fn(f64) -> (Vec3, Vec3, Vec3)) -> PlateRecord {
    let rate = 1000.0;
    let mut p = PlateRecord {
        name: name.into(),
        sample_rate_hz: rate,
        start_time_s: 0.0,
        force: vec![],
        cop: vec![],
        free_moment: vec![],
        foot: None,
    };
    for i in 0..n {
        let (force, cop, t) = f(i as f64 / rate);
        p.force.push(force);
        p.cop.push(cop);
        p.free_moment.push(t);
    }
    p
}

fn frame_times(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / 100.0).collect()
}

#[test]
fn constant_load_cop_is_reconstructed_exactly() {
    let force = Vec3::new(15.0, 400.0, -8.0);
    let cop = Vec3::new(0.3, 0.012, 0.2);
    let t = Vec3::new(0.0, 2.0, 0.0);
    let p = plate("FP1", 2001, |_| (force, cop, t));
    let times = frame_times(201);
    let feet = vec![[Some(Vec3::new(0.2, 0.08, -0.15)), Some(Vec3::new(0.31, 0.08, 0.21))]; 201];
    let out = process_plates(&[p], &times, &feet, &PlateSettings::default()).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    for f in 0..201 {
        assert!(out.frames[f][0].is_none() && !out.unknown[f][0] && !out.unknown[f][1]);
        let r = out.frames[f][1].expect("right foot on FP1");
        assert!((r.force - force).norm() < 1e-9, "{f}: {}", r.force);
        assert!((r.cop - cop).norm() < 1e-11, "{f}: {}", r.cop);
        assert!((r.free_moment - t).norm() < 1e-9, "{f}: {}", r.free_moment);
    }
}

#[test]
fn stepping_off_gives_no_force_below_the_threshold() {
    let cop = Vec3::new(0.25, 0.0, -0.1);
    // Loaded 0-1 s, then empty: the unloaded plate's COP is undefined (NaN).
    let p = plate("FP2", 2001, |t| {
        if t < 1.0 {
            (Vec3::new(-20.0, 300.0, 5.0), cop, Vec3::new(0.0, -1.0, 0.0))
        } else {
            (Vec3::new(0.3, 1.5, -0.2), Vec3::from_element(f64::NAN), Vec3::zeros())
        }
    });
    let times = frame_times(201);
    let feet = vec![[Some(Vec3::new(0.27, 0.07, -0.12)), Some(Vec3::new(0.0, 0.07, 0.3))]; 201];
    let s = PlateSettings::default();
    let out = process_plates(std::slice::from_ref(&p), &times, &feet, &s).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    // The same 10 Hz filter on the vertical force alone tells where it crosses 20 N.
    let fy: Vec<f64> = p.force.iter().map(|f| f.y).collect();
    let fy = filtfilt(s.filter, 1000.0, &fy).unwrap().values;
    let mut loaded = 0;
    for f in 0..201 {
        let above = fy[f * 10] >= s.contact_threshold_n;
        assert_eq!(out.frames[f][0].is_some(), above, "frame {f}");
        assert!(out.frames[f][1].is_none());
        if let Some(r) = out.frames[f][0] {
            loaded += 1;
            assert!((r.cop - cop).norm() < 1e-9, "frame {f}: COP {}", r.cop);
        }
    }
    assert!((95..=110).contains(&loaded), "{loaded} loaded frames");
    assert!(out.frames[120][0].is_none() && out.frames[80][0].is_some());
}

fn two_plates(overlap: bool) -> [PlateRecord; 2] {
    let a = plate("FP1", 1501, |_| (Vec3::new(10.0, 200.0, 3.0), Vec3::new(0.3, 0.0, -0.16), Vec3::new(0.0, 0.5, 0.0)));
    let b = plate("FP2", 1501, move |t| {
        if overlap && !(0.4..0.9).contains(&t) {
            (Vec3::zeros(), Vec3::from_element(f64::NAN), Vec3::zeros())
        } else {
            (Vec3::new(-6.0, 250.0, -4.0), Vec3::new(0.32, 0.01, 0.16), Vec3::new(0.0, -0.3, 0.0))
        }
    });
    [a, b]
}

#[test]
fn each_foot_gets_its_own_plate() {
    let plates = two_plates(false);
    let times = frame_times(151);
    let left = Some(Vec3::new(0.28, 0.07, -0.14));
    let right = Some(Vec3::new(0.33, 0.07, 0.14));
    for (feet, swap) in [([left, right], false), ([right, left], true)] {
        let out = process_plates(&plates, &times, &vec![feet; 151], &PlateSettings::default()).unwrap();
        assert!(out.warnings.is_empty(), "{:?}", out.warnings);
        let (l, r) = (out.frames[70][0].unwrap(), out.frames[70][1].unwrap());
        let (on_a, on_b) = if swap { (r, l) } else { (l, r) };
        assert!((on_a.force - Vec3::new(10.0, 200.0, 3.0)).norm() < 1e-9);
        assert!((on_b.force - Vec3::new(-6.0, 250.0, -4.0)).norm() < 1e-9);
        assert!((on_b.cop - Vec3::new(0.32, 0.01, 0.16)).norm() < 1e-11);
    }
}

#[test]
fn one_foot_on_two_plates_is_summed_and_reported_or_refused() {
    let plates = two_plates(true);
    let times = frame_times(151);
    // The left foot straddles both plates; the right foot is far away.
    let feet = vec![[Some(Vec3::new(0.31, 0.07, 0.0)), Some(Vec3::new(-0.6, 0.07, 0.8))]; 151];
    let out = process_plates(&plates, &times, &feet, &PlateSettings::default()).unwrap();
    let doubled: Vec<&String> = out.warnings.iter().filter(|w| w.contains("same time")).collect();
    assert_eq!(doubled.len(), 1, "{:?}", out.warnings);
    assert!(doubled[0].contains("left") && doubled[0].contains("FP1") && doubled[0].contains("FP2") && doubled[0].contains(" s"));
    let (fa, ca, ta) = (Vec3::new(10.0, 200.0, 3.0), Vec3::new(0.3, 0.0, -0.16), Vec3::new(0.0, 0.5, 0.0));
    let (fb, cb, tb) = (Vec3::new(-6.0, 250.0, -4.0), Vec3::new(0.32, 0.01, 0.16), Vec3::new(0.0, -0.3, 0.0));
    // 0.25 s from FP2's load steps the 10 Hz filter's step response has settled to ~1e-6.
    let r = out.frames[65][0].unwrap();
    assert!((r.force - (fa + fb)).norm() < 1e-2, "{}", r.force);
    // The summed reaction has the summed moment about the origin, a COP on the
    // force-weighted surface and a vertical free moment.
    let m_sum = ca.cross(&fa) + ta + cb.cross(&fb) + tb;
    assert!((r.cop.cross(&r.force) + r.free_moment - m_sum).norm() < 1e-2);
    assert!(close(r.cop.y, (200.0 * 0.0 + 250.0 * 0.01) / 450.0, 1e-7));
    assert!(r.free_moment.x.abs() < 1e-12 && r.free_moment.z.abs() < 1e-12);
    // Explicitly: the plates' COPs weighted by vertical force, each slid along its force line
    // to the common plane (the plates' surfaces differ by 1 cm).
    let (h, fs) = (r.cop.y, fa + fb);
    let x = (ca.x * fa.y - ca.y * fa.x + cb.x * fb.y - cb.y * fb.x + h * fs.x) / fs.y;
    let z = (ca.z * fa.y - ca.y * fa.z + cb.z * fb.y - cb.y * fb.z + h * fs.z) / fs.y;
    assert!(close(r.cop.x, x, 1e-5) && close(r.cop.z, z, 1e-5), "{} vs {x}, {z}", r.cop);
    // Before the second plate is loaded only FP1 counts.
    assert!((out.frames[20][0].unwrap().force - fa).norm() < 1e-9);
    let s = PlateSettings { double_plate: DoublePlate::Error, ..PlateSettings::default() };
    let e = process_plates(&plates, &times, &feet, &s).unwrap_err().to_string();
    assert!(e.contains("left") && e.contains("FP1") && e.contains("FP2"), "{e}");
}

#[test]
fn unassigned_plates_and_gaps_make_loads_unknown_and_are_reported() {
    let [a, mut b] = two_plates(false);
    for i in 500..530 {
        b.force[i] = Vec3::from_element(f64::NAN);
    }
    let times = frame_times(151);
    // Only the right foot is near FP2; nothing is near FP1.
    let feet = vec![[Some(Vec3::new(1.5, 0.07, -0.9)), Some(Vec3::new(0.33, 0.07, 0.14))]; 151];
    let out = process_plates(&[a, b], &times, &feet, &PlateSettings::default()).unwrap();
    assert!(out.warnings.iter().any(|w| w.contains("FP1") && w.contains("not assigned") && w.contains("0.000 s")), "{:?}", out.warnings);
    assert!(out.warnings.iter().any(|w| w.contains("FP2") && w.contains("gaps")), "{:?}", out.warnings);
    // FP1's unassigned load leaves both feet unknown, so every frame is unknown here.
    assert!(out.unknown.iter().all(|u| u[0] && u[1]));
    let g = out.ground();
    assert!(g.iter().all(|x| matches!(x, [Ground::Unknown, Ground::Unknown])));
    // Without FP1, only the frames touching the gap (samples 500-529) are unknown: 0.50-0.52 s.
    let [_, b] = &two_plates(false);
    let mut b = b.clone();
    for i in 500..530 {
        b.force[i] = Vec3::from_element(f64::NAN);
    }
    let out = process_plates(&[b], &times, &feet, &PlateSettings::default()).unwrap();
    for f in 0..151 {
        assert_eq!(out.unknown[f][1], (50..=52).contains(&f), "frame {f}");
        assert_eq!(out.frames[f][1].is_some(), !(50..=52).contains(&f), "frame {f}");
    }
}

#[test]
fn short_marker_gaps_are_filled_by_the_cubic_through_their_neighbours() {
    use kneeload::dynamics::filter::fill_gaps;
    use kneeload::geom::Vec3;
    // A cubic path is filled exactly (the interpolant is the cubic through four of its points).
    let path = |t: f64| Vec3::new(0.1 + 0.02 * t - 0.003 * t * t + 0.0001 * t * t * t, 0.9 - 0.001 * t * t, 0.05 * t);
    let truth: Vec<Vec3> = (0..60).map(|f| path(f as f64)).collect();
    let mut traj = truth.clone();
    let gap = Vec3::new(f64::NAN, f64::NAN, f64::NAN);
    for p in &mut traj[20..30] {
        *p = gap; // 10 frames: filled
    }
    for p in &mut traj[40..51] {
        *p = gap; // 11 frames: left
    }
    traj[0] = gap; // at the start: left
    traj[59] = gap; // at the end: left
    let filled = fill_gaps(&mut traj, 10);
    assert_eq!(filled, [(20, 29)]);
    for f in 20..30 {
        assert!((traj[f] - truth[f]).norm() < 1e-12, "frame {f}: {:?} vs {:?}", traj[f], truth[f]);
    }
    assert!(traj[45][0].is_nan() && traj[0][0].is_nan() && traj[59][0].is_nan());
    // One known sample on a side: the line. 0 turns filling off.
    let mut short = vec![Vec3::new(0.0, 0.0, 0.0), gap, gap, Vec3::new(3.0, 0.0, 0.0), Vec3::new(9.0, 0.0, 0.0)];
    assert_eq!(fill_gaps(&mut short.clone(), 0), []);
    assert_eq!(fill_gaps(&mut short, 10), [(1, 2)]);
    assert!((short[1][0] - 1.0).abs() < 1e-12 && (short[2][0] - 2.0).abs() < 1e-12);
}
