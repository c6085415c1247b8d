#![cfg(not(target_arch = "wasm32"))] // native: runs the CLI or reads files; the wasm tests are tests/web*.rs
//! Mirror symmetry: the demo child mirrored left-right (z -> -z in the canonical lab frame, left
//! and right labels swapped) gives the mirrored results: the new left leg is the old right leg.

mod common;

use common::{fixture, run, trial};
use kneeload::anatomy::{Landmark, Side};
use kneeload::geom::{Vec3, mirror_z};
use kneeload::input::Trial;
use kneeload::kinetics::JointLoad;
use kneeload::settings::PatellaMechanism;
use std::collections::BTreeMap;

/// Swap an L/R prefix when the other side's label exists (LTH1 <-> RTH1, LASIS <-> RASIS).
fn swap_label(name: &str, known: &dyn Fn(&str) -> bool) -> String {
    let swapped = match name.split_at_checked(1) {
        Some(("L", rest)) => format!("R{rest}"),
        Some(("R", rest)) => format!("L{rest}"),
        _ => return name.to_string(),
    };
    if known(&swapped) { swapped } else { name.to_string() }
}

/// A moment (pseudo-vector) under the reflection z -> -z.
fn mirror_moment(m: &Vec3) -> Vec3 {
    Vec3::new(-m.x, -m.y, m.z)
}

fn mirrored(t: &Trial) -> Trial {
    let mut m = t.clone();
    let known_static = |n: &str| t.static_markers.contains_key(n);
    m.static_markers = t.static_markers.iter().map(|(k, p)| (swap_label(k, &known_static), mirror_z(p))).collect();
    let known_motion = |n: &str| t.motion.markers.contains_key(n);
    m.motion.markers = t.motion.markers.iter().map(|(k, v)| (swap_label(k, &known_motion), v.iter().map(mirror_z).collect())).collect();
    let swap_side = |l: &Landmark| match l.side {
        Some(s) => Landmark::new(l.kind, if s == Side::Left { Side::Right } else { Side::Left }),
        None => *l,
    };
    m.static_landmarks = t.static_landmarks.iter().map(|(l, p)| (swap_side(l), mirror_z(p))).collect();
    m.landmark_labels = t.landmark_labels.iter().map(|(l, n)| (swap_side(l), swap_label(n, &known_static))).collect::<BTreeMap<_, _>>();
    for seg in kneeload::anatomy::Segment::ALL {
        let other = match seg.side {
            None => seg,
            Some(s) => kneeload::anatomy::Segment::new(seg.kind, if s == Side::Left { Side::Right } else { Side::Left }),
        };
        m.tracking[other.index()] = t.tracking[seg.index()].iter().map(|n| swap_label(n, &known_motion)).collect();
    }
    if let Some(k) = &mut m.kinetics {
        for (f, frame) in k.frames.iter_mut().enumerate() {
            let orig = &t.kinetics.as_ref().unwrap().frames[f];
            for s in 0..2 {
                for j in 0..3 {
                    frame[s][j] = orig[1 - s][j].map(|l| JointLoad { force: mirror_z(&l.force), moment: mirror_moment(&l.moment) });
                }
            }
        }
    }
    if let Some(plates) = &mut m.plates {
        for p in plates.iter_mut() {
            p.force = p.force.iter().map(mirror_z).collect();
            p.cop = p.cop.iter().map(mirror_z).collect();
            p.free_moment = p.free_moment.iter().map(mirror_moment).collect();
        }
    }
    m
}

fn check(path: &std::path::Path, patella: PatellaMechanism) {
    let mut t = trial(path);
    t.description.settings.patella = patella;
    let a = run(&t, None);
    let b = run(&mirrored(&t), None);
    let n = a.muscles.len() / 2;
    let mut worst_bw = 0.0f64;
    let mut worst_n = 0.0f64;
    for f in 0..a.frames.len() {
        for s in 0..2 {
            let (x, y) = (&a.frames[f][s], &b.frames[f][1 - s]);
            assert_eq!(x.status, y.status, "frame {f}");
            for j in 0..3 {
                for (u, v) in [(x.jcf[j].ap, y.jcf[j].ap), (x.jcf[j].dp, y.jcf[j].dp), (x.jcf[j].ml, y.jcf[j].ml)] {
                    worst_bw = worst_bw.max((u - v).abs());
                }
            }
            worst_bw = worst_bw.max((x.patellofemoral_bw - y.patellofemoral_bw).abs());
            assert!((x.knee_flexion_deg - y.knee_flexion_deg).abs() < 1e-8, "frame {f}: knee flexion");
            for i in 0..n {
                let fa = a.frame_forces(f)[s * n + i];
                let fb = b.frame_forces(f)[(1 - s) * n + i];
                worst_n = worst_n.max((fa - fb).abs());
            }
        }
    }
    assert!(worst_bw < 1e-6, "{}: mirrored contact forces differ by up to {worst_bw} xBW", path.display());
    assert!(worst_n < 1e-4, "{}: mirrored muscle forces differ by up to {worst_n} N", path.display());
}

#[test]
fn mirrored_demo_gives_mirrored_results_with_joint_kinetics() {
    check(&fixture("demo-child"), PatellaMechanism::Cylinder);
}

#[test]
fn mirrored_demo_gives_mirrored_results_with_force_plates() {
    check(&fixture("demo-child").join("kneeload-plates.json"), PatellaMechanism::Cylinder);
}

#[test]
fn mirrored_demo_gives_mirrored_results_with_the_patellar_tendon() {
    check(&fixture("demo-child"), PatellaMechanism::Tendon);
}
