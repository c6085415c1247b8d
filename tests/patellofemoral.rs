#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! The patellofemoral contact force (`LegFrame::patellofemoral_bw`, frames.csv's
//! `<side>_patellofemoral_bw`, the summary's `patellofemoral_bw` peak) recomputed here from the
//! frame's poses and muscle forces, from the mechanism's definition (method.md §7, §7b), on
//! the demo child: with the tendon, the femur's push on the point patella balancing each
//! quadriceps component's tendon pull and its ligament's, `|Σ f_i (u_q,i + r u_l,i)|`; with the
//! cylinder, what the wrapped tendons press on it, `|Σ f_i (u_1,i + u_2,i)|` with u_1, u_2 the
//! straight segments' directions away from the wrap (each term perpendicular to the axis, of
//! size `2 f sin(θ/2)` times the cosine of the path's helix angle).

mod common;

use common::{fixture, trial};
use kneeload::anatomy::{SegmentKind, Side};
use kneeload::geom::Vec3;
use kneeload::model::anatomical::joint_angles;
use kneeload::model::database::Database;
use kneeload::model::scaling::ScaledLeg;
use kneeload::pipeline::{self, Prepared, Results, leg_poses};
use kneeload::settings::{PatellaMechanism, Settings};

/// The demo child prepared and run with `patella`.
fn demo(patella: PatellaMechanism) -> (Prepared, Results, Database) {
    let t = trial(&fixture("demo-child"));
    let db = Database::default_database();
    let settings = Settings { patella, ..t.description.settings.clone() };
    let p = pipeline::prepare(&t.with_settings(settings.clone()), &db).unwrap();
    let r = pipeline::run_prepared(&p, &db, Default::default()).unwrap();
    (p, r, db)
}

/// A `[x, y]` table's value at `x`, linear between rows and held beyond the end rows.
fn interpolate(rows: &[[f64; 2]], x: f64) -> f64 {
    if x <= rows[0][0] {
        return rows[0][1];
    }
    for w in rows.windows(2) {
        if x <= w[1][0] {
            return w[0][1] + (w[1][1] - w[0][1]) * (x - w[0][0]) / (w[1][0] - w[0][0]);
        }
    }
    rows[rows.len() - 1][1]
}

/// A wrapping muscle's effective origin P (its last active point on the thigh or proximal) and
/// tibial insertion S, lab, m.
fn ends(leg: &ScaledLeg, p: &Prepared, f: usize, m: usize) -> (Vec3, Vec3) {
    let poses = leg_poses(&p.poses, f, leg.side).unwrap();
    let angles = joint_angles(&poses.pelvis, &poses.thigh, &poses.shank, &poses.foot);
    let pts: Vec<(SegmentKind, Vec3)> = leg.muscles[m]
        .points
        .iter()
        .filter(|pt| pt.active.as_ref().is_none_or(|r| r.contains(angles.of(r.joint))))
        .map(|pt| (pt.segment, poses.of(pt.segment).point_to_parent(&pt.local)))
        .collect();
    let k = pts.iter().rposition(|(s, _)| *s <= SegmentKind::Thigh).unwrap();
    (pts[k].1, pts[k + 1].1)
}

/// The leg's muscle forces in frame `f`, N (the results' 84 are left then right).
fn forces(r: &Results, f: usize, side: Side) -> &[f64] {
    let n = r.muscles.len() / 2;
    &r.frame_forces(f)[side.index() * n..(side.index() + 1) * n]
}

fn sampled(r: &Results) -> Vec<usize> {
    let n = r.frames.len();
    (0..n).step_by(n / 23).collect()
}

#[test]
fn with_the_tendon_the_patellofemoral_force_balances_each_tendon_and_its_ligament() {
    let (p, r, db) = demo(PatellaMechanism::Tendon);
    let block = db.patella.as_ref().unwrap();
    let bw = r.body_weight_n;
    let mut checked = 0;
    let mut zero = 0;
    for f in sampled(&r) {
        for side in Side::BOTH {
            let leg = &p.model.legs[side.index()];
            let lf = &r.frames[f][side.index()];
            assert!(lf.status.solved());
            let poses = leg_poses(&p.poses, f, side).unwrap();
            let knee = lf.knee_flexion_deg;
            let alpha = interpolate(&block.tendon_angle_deg, knee).to_radians();
            let ratio = interpolate(&block.force_ratio, knee);
            // The ligament keeps gait2392's extensor length scaled by the shank's length factor.
            let length = block.ligament_length_m * leg.scale.shank.y;
            let mut push = Vec3::zeros();
            let mut quadriceps = 0.0;
            for (m, force) in forces(&r, f, side).iter().enumerate().filter(|(m, _)| leg.muscles[*m].wraps) {
                let (origin, tibial) = ends(leg, &p, f, m);
                // The ligament inserts at its offset from the quadriceps' tibial point.
                let tuberosity = tibial + poses.shank.vector_to_parent(&leg.patella.as_ref().unwrap().insertion_offset);
                // The patella: up the ligament from the tuberosity, leaning anteriorly by α from
                // the shank's long axis in its sagittal plane.
                let patella = tuberosity + poses.shank.vector_to_parent(&Vec3::new(alpha.sin(), alpha.cos(), 0.0)) * length;
                let u_q = (origin - patella).normalize();
                let u_l = (tuberosity - patella).normalize();
                push -= (u_q + u_l * ratio) * *force;
                quadriceps += force;
            }
            let want = push.norm() / bw;
            assert!((lf.patellofemoral_bw - want).abs() < 1e-9 * want.max(1.0), "frame {f} {side}: {} vs {want}", lf.patellofemoral_bw);
            if quadriceps == 0.0 {
                assert_eq!(lf.patellofemoral_bw, 0.0, "frame {f} {side}: no quadriceps force, no patellofemoral force");
                zero += 1;
            }
            checked += 1;
        }
    }
    assert!(checked >= 40);
    // The squat's deep frames press the patella hard: more than the body weight at the summary's peak.
    let s = kneeload::report::summary(&r, 0.0);
    assert!(
        s.peaks.left.patellofemoral_bw > 1.0 && s.peaks.right.patellofemoral_bw > 1.0,
        "{:?}",
        (s.peaks.left.patellofemoral_bw, s.peaks.right.patellofemoral_bw)
    );
    println!("{checked} leg-frames checked, {zero} without quadriceps force");
}

#[test]
fn the_patellofemoral_force_is_zero_without_quadriceps_force() {
    // The demo's frames where a leg's quadriceps carry nothing (standing, if any), and the rule
    // itself: every such leg-frame has no patellofemoral force, both mechanisms.
    for mechanism in [PatellaMechanism::Tendon, PatellaMechanism::Cylinder] {
        let (p, r, _) = demo(mechanism);
        let mut seen = 0;
        for f in 0..r.frames.len() {
            for side in Side::BOTH {
                let leg = &p.model.legs[side.index()];
                let quadriceps: f64 = forces(&r, f, side).iter().zip(&leg.muscles).filter(|(_, m)| m.wraps).map(|(f, _)| f.abs()).sum();
                let pf = r.frames[f][side.index()].patellofemoral_bw;
                if quadriceps == 0.0 {
                    assert_eq!(pf, 0.0, "{mechanism:?} frame {f} {side}");
                    seen += 1;
                } else {
                    assert!(pf > 0.0, "{mechanism:?} frame {f} {side}: quadriceps {quadriceps} N but no patellofemoral force");
                }
            }
        }
        println!("{mechanism:?}: {seen} leg-frames without quadriceps force");
    }
}

#[test]
fn with_the_cylinder_the_patellofemoral_force_is_what_the_wrapped_tendons_press_on_it() {
    let (p, r, _) = demo(PatellaMechanism::Cylinder);
    let bw = r.body_weight_n;
    let mut wrapped = 0;
    for f in sampled(&r) {
        for side in Side::BOTH {
            let leg = &p.model.legs[side.index()];
            let lf = &r.frames[f][side.index()];
            // A frame whose cylinder was shrunk is flagged: its radius is not the leg's.
            if !lf.flags.is_empty() {
                continue;
            }
            let thigh = leg_poses(&p.poses, f, side).unwrap().thigh;
            let c = &leg.cylinder_in_thigh;
            let (centre, ez, ex) = (thigh.point_to_parent(&c.centre), thigh.vector_to_parent(&c.axis), thigh.vector_to_parent(&c.anterior));
            let ey = ez.cross(&ex);
            let radius = c.radius;
            let mut push = Vec3::zeros();
            for (m, force) in forces(&r, f, side).iter().enumerate().filter(|(m, _)| leg.muscles[*m].wraps) {
                let (origin, insertion) = ends(leg, &p, f, m);
                let polar = |v: Vec3| {
                    let d = v - centre;
                    (d.dot(&ex).hypot(d.dot(&ey)), d.dot(&ey).atan2(d.dot(&ex)), d.dot(&ez))
                };
                let ((rp, phi_p, zp), (rs, phi_s, zs)) = (polar(origin), polar(insertion));
                // Clockwise over the anterior side: the tangent points, then the arc between them.
                let phi_q = phi_p - (radius / rp).acos();
                let phi_t = phi_s + (radius / rs).acos();
                let theta = (phi_q - phi_t + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
                if theta <= 0.0 {
                    continue; // straight: nothing pressed
                }
                // On the unrolled cylinder the path is straight: the tangent points' heights split
                // the rise in proportion to the in-plane lengths.
                let (lp, ls) = ((rp * rp - radius * radius).sqrt(), (rs * rs - radius * radius).sqrt());
                let total = lp + radius * theta + ls;
                let at = |phi: f64, z: f64| centre + ex * (radius * phi.cos()) + ey * (radius * phi.sin()) + ez * z;
                let q = at(phi_q, zp + (zs - zp) * lp / total);
                let t = at(phi_t, zp + (zs - zp) * (lp + radius * theta) / total);
                let pressed = (origin - q).normalize() + (insertion - t).normalize();
                // Each wrap presses perpendicular to the axis with 2 sin(θ/2) per newton, times the
                // cosine of the helix's slope.
                let cos_helix = total / total.hypot(zs - zp);
                assert!(pressed.dot(&ez).abs() < 1e-9, "frame {f} {side} muscle {m}: an axial push");
                assert!((pressed.norm() - 2.0 * (theta / 2.0).sin() * cos_helix).abs() < 1e-9, "frame {f} {side} muscle {m}");
                push += pressed * *force;
                wrapped += 1;
            }
            let want = push.norm() / bw;
            assert!((lf.patellofemoral_bw - want).abs() < 1e-9 * want.max(1.0), "frame {f} {side}: {} vs {want}", lf.patellofemoral_bw);
        }
    }
    assert!(wrapped > 100, "{wrapped} wrapped muscle-frames");
}

#[test]
fn frames_csv_and_the_summary_carry_the_patellofemoral_force() {
    let (_, r, _) = demo(PatellaMechanism::Tendon);
    let csv = kneeload::report::frames_csv(&r);
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = reader.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    for side in Side::BOTH {
        let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
        let pf = col(&format!("{side}_patellofemoral_bw"));
        // Right after the side's contact force block.
        assert_eq!(pf, col(&format!("{side}_ankle_total_bw")) + 1);
        for f in sampled(&r) {
            let v: f64 = rows[f][pf].parse().unwrap();
            assert!((v - r.frames[f][side.index()].patellofemoral_bw).abs() <= 5e-7, "frame {f} {side}");
            assert_eq!(&rows[f][pf], format!("{:.6}", r.frames[f][side.index()].patellofemoral_bw));
        }
    }
    // The summary's peak is the largest over the frames the peaks count (all the demo's frames).
    let s = kneeload::report::summary(&r, 0.0);
    for (side, peak) in [(Side::Left, s.peaks.left.patellofemoral_bw), (Side::Right, s.peaks.right.patellofemoral_bw)] {
        let largest = r.frames.iter().map(|p| p[side.index()].patellofemoral_bw).fold(f64::MIN, f64::max);
        assert_eq!(peak, largest, "{side}");
    }
    let text = kneeload::report::summary_text(&s, None);
    assert!(text.contains("; patella: tendon (ligament ratio published); knee: hinge; kinetics: "), "{text}");
    assert!(text.lines().any(|l| l.starts_with("  patellofemoral total ")), "{text}");
    // The mechanism in words, with the database's sources.
    let info = &s.model.patella;
    assert_eq!(info.label, "tendon (patellar ligament, van Eijden 1985 angle; published force ratio)");
    assert!(
        info.description.contains("van Eijden 1985")
            && info.description.contains("a smooth curve drawn by KneeLoad through published values"),
        "{}",
        info.description
    );
    let json: serde_json::Value = serde_json::from_str(&kneeload::report::summary_json(&s)).unwrap();
    assert_eq!(json["model"]["patella"]["mechanism"], "tendon");
    assert_eq!(json["model"]["patella"]["force_ratio"], "published");
    assert_eq!(json["model"]["patella"]["ligament_length_m"].as_array().unwrap().len(), 2);
    let (_, cyl, _) = demo(PatellaMechanism::Cylinder);
    let s = kneeload::report::summary(&cyl, 0.0);
    let json: serde_json::Value = serde_json::from_str(&kneeload::report::summary_json(&s)).unwrap();
    assert_eq!(json["model"]["patella"]["mechanism"], "cylinder");
    assert!(json["model"]["patella"]["force_ratio"].is_null() && json["model"]["patella"]["ligament_length_m"].is_null());
    assert_eq!(s.model.patella.label, "cylinder (the study's)");
    assert!(kneeload::report::summary_text(&s, None).contains("; patella: cylinder; knee: hinge; kinetics: "));
}
