//! Native conveniences: read a description (a folder holding `kneeload.json`, or a file) and a
//! database file from disk.

use crate::error::{Error, InputError, Result};
use crate::input::{DirSource, Trial, load_trial};
use crate::model::database::Database;
use std::path::Path;

/// The description file an INPUT names: `INPUT/kneeload.json` for a folder, else INPUT itself.
pub fn description_path(input: &Path) -> std::path::PathBuf {
    if input.is_dir() { input.join("kneeload.json") } else { input.to_path_buf() }
}

/// Read a description and every file it names.
pub fn load_trial_path(input: &Path) -> Result<Trial> {
    let path = description_path(input);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Error::Input(InputError::file(&path.display().to_string(), format!("cannot read the description: {e}"))))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    load_trial(&text, &name, &DirSource { dir })
}

/// The database in `path`, or the built-in default.
pub fn load_database(path: Option<&Path>) -> Result<Database> {
    match path {
        None => Ok(Database::default_database()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| Error::Input(InputError::file(&p.display().to_string(), format!("cannot read the database: {e}"))))?;
            Database::from_json(&text, &p.display().to_string())
        }
    }
}

/// The files [`write_trial_c3d`] writes.
pub const C3D_TRIAL_FILES: [&str; 3] = ["static.c3d", "motion.c3d", "kneeload.json"];

/// Write a loaded trial as C3D (`kneeload to-c3d`): `static.c3d` (the averaged static markers,
/// one frame), `motion.c3d` (the markers, the force plates as type 2 plates and the mapped EMG
/// channels as analog channels) and `kneeload.json` naming them, all in the canonical lab frame
/// (X forward, Y up, Z right; markers in mm). Each plate's surface is the rectangle its centres
/// of pressure span, 50 mm wider each way, at their mean height, the transducer 40 mm below;
/// the plates' samples and the EMG are taken on the motion's clock at the plates' rate, which
/// must be a whole multiple of the motion's; the motion's marked events (a C3D's) are kept.
/// `output` says how the plates are stored ([`PlateOutput`](crate::io::c3d::PlateOutput): type 2
/// as a rule; types 3 and 4 to check a reader of those). Returns the files written.
pub fn write_trial_c3d(trial: &Trial, dir: &Path, output: &crate::io::c3d::PlateOutput) -> Result<Vec<std::path::PathBuf>> {
    use crate::geom::Vec3;
    use crate::io::c3d::{C3dRecord, PlateRecord, write};
    let fail = |m: String| Error::Input(InputError::file(&dir.display().to_string(), m));
    std::fs::create_dir_all(dir).map_err(|e| fail(format!("cannot create the folder: {e}")))?;
    let mo = &trial.motion;
    let rate = mo.rate_hz;
    let t0 = mo.time.first().copied().unwrap_or(0.0);
    let analog_rate = trial.plates.as_ref().and_then(|p| p.first()).map(|p| p.rate_hz).or(trial.emg.as_ref().map(|e| e.rate_hz));
    let k = match analog_rate {
        None => 1,
        Some(a) => {
            let k = (a / rate).round();
            if k < 1.0 || (a / rate - k).abs() > 1e-6 {
                return Err(fail(format!(
                    "the plates' (or EMG's) rate {a} Hz is not a whole multiple of the \
                     motion's {rate} Hz: C3D keeps a whole number of analog samples per frame"
                )));
            }
            k as usize
        }
    };
    let samples = mo.frames() * k;
    let clock: Vec<f64> = (0..samples).map(|j| t0 + j as f64 / (rate * k as f64)).collect();
    // Linear interpolation of a sampled series onto the clock; outside it, within one motion
    // frame of its ends (a C3D frame's analog samples run to the next frame), the end sample
    // is held; further out NaN.
    let hold = 1.0 / rate + 1e-9;
    let resample = |time: &[f64], v: &[Vec3], clock: &[f64]| -> Vec<Vec3> {
        clock
            .iter()
            .map(|t| match (time.first(), time.last()) {
                (Some(a), _) if *t < *a => {
                    if a - t <= hold {
                        v[0]
                    } else {
                        Vec3::repeat(f64::NAN)
                    }
                }
                (_, Some(b)) if *t >= *b => {
                    if t - b <= hold {
                        v[time.len() - 1]
                    } else {
                        Vec3::repeat(f64::NAN)
                    }
                }
                (Some(_), Some(_)) => {
                    let j = time.partition_point(|x| x <= t);
                    let w = (t - time[j - 1]) / (time[j] - time[j - 1]);
                    if w < 1e-9 { v[j - 1] } else { v[j - 1] + (v[j] - v[j - 1]) * w }
                }
                _ => Vec3::repeat(f64::NAN),
            })
            .collect()
    };
    let mut plates = Vec::new();
    for p in trial.plates.iter().flatten() {
        let valid: Vec<&Vec3> = p.cop.iter().filter(|c| c.iter().all(|v| v.is_finite())).collect();
        if valid.is_empty() {
            return Err(fail(format!("{}: no valid centre of pressure, so no plate surface to write", p.name)));
        }
        let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
        for c in &valid {
            lo = lo.inf(c);
            hi = hi.sup(c);
        }
        let h = valid.iter().map(|c| c.y).sum::<f64>() / valid.len() as f64;
        let (x0, x1, z0, z1) = (lo.x - 0.05, hi.x + 0.05, lo.z - 0.05, hi.z + 0.05);
        // Plate x = lab X, plate y = lab Z, so plate z points down (C3D corner order).
        let corners = [Vec3::new(x1, h, z1), Vec3::new(x0, h, z1), Vec3::new(x0, h, z0), Vec3::new(x1, h, z0)];
        plates.push(PlateRecord {
            corners,
            depth_m: 0.04,
            force: resample(&p.time, &p.force, &clock),
            cop: resample(&p.time, &p.cop, &clock),
            free_moment: resample(&p.time, &p.free_moment, &clock),
            output: output.clone(),
        });
    }
    // EMG channels once each (several muscles may share one), in their file units.
    let mut channels: Vec<(String, String, Vec<f64>)> = Vec::new();
    for e in trial.emg.iter() {
        for c in &e.channels {
            if channels.iter().all(|(l, _, _)| *l != c.label) {
                let as3: Vec<Vec3> = c.samples.iter().map(|v| Vec3::new(*v, 0.0, 0.0)).collect();
                channels.push((c.label.clone(), "V".to_string(), resample(&e.time, &as3, &clock).iter().map(|v| v.x).collect()));
            }
        }
    }
    let motion = C3dRecord {
        point_rate_hz: rate,
        markers: mo.markers.iter().map(|(l, t)| (l.clone(), t.clone())).collect(),
        analog_per_frame: k,
        plates,
        channels,
        events: mo.events.iter().map(|e| (e.context.clone(), e.label.clone(), e.time_s)).collect(),
    };
    let statics = C3dRecord {
        point_rate_hz: rate,
        markers: trial.static_markers.iter().map(|(l, p)| (l.clone(), vec![*p])).collect(),
        analog_per_frame: 1,
        ..Default::default()
    };
    let [static_path, motion_path, desc_path] = C3D_TRIAL_FILES.map(|n| dir.join(n));
    write(&static_path, &statics).map_err(fail)?;
    write(&motion_path, &motion).map_err(fail)?;
    let mut d = trial.description.clone();
    use crate::input::description::{AxisSetting, LabAxis};
    d.lab.up = AxisSetting::Axis(LabAxis::PosY);
    d.lab.forward = AxisSetting::Axis(LabAxis::PosX);
    d.static_trial = crate::input::description::StaticFile {
        file: "static.c3d".into(),
        format: crate::io::FileFormat::C3d,
        length_unit: None,
        frames: None,
    };
    d.motion = crate::input::description::MotionFile {
        file: "motion.c3d".into(),
        format: crate::io::FileFormat::C3d,
        length_unit: None,
        rate_hz: None,
    };
    if let Some(p) = d.force_plates.as_mut() {
        p.file = "motion.c3d".into();
        p.format = crate::io::FileFormat::C3dAnalog;
        p.rate_hz = None;
        p.length_unit = None;
        p.moment_unit = Default::default();
        p.force_on = Default::default();
        p.offset_s = 0.0;
        for (n, ps) in p.plates.iter_mut().enumerate() {
            *ps = crate::input::description::PlateSignals {
                force: format!("FORCE:FP{}", n + 1),
                cop: format!("COFP:FP{}", n + 1),
                free_moment: Some(format!("FREEMOMENT:FP{}", n + 1)),
                foot: ps.foot,
            };
        }
    }
    if let Some(e) = d.emg.as_mut() {
        e.file = "motion.c3d".into();
        e.format = crate::input::description::EmgFormat::C3d;
        e.rate_hz = None;
        e.offset_s = 0.0;
    }
    let json = serde_json::to_string_pretty(&d).map_err(|e| fail(format!("cannot write the description: {e}")))?;
    std::fs::write(&desc_path, json + "\n").map_err(|e| fail(format!("cannot write {}: {e}", desc_path.display())))?;
    Ok(vec![static_path, motion_path, desc_path])
}
